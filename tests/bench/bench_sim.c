/* bench_sim.c - make bench: the firmware's tick on the host, and host-sim's
 * speed against real time (target: one simulated second at 40 kHz in
 * under 10 ms with the plant, over 100x real time). Prints figures; asserts
 * nothing (a busy machine makes them slower, not wrong).
 *
 *   bench_sim [--seconds S]    simulated seconds per case (default 2) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void boot(int sensor, const char *plant_params)
{
    sim_options o;
    sim_default_options(&o);
    o.sensor = sensor;
    o.plant_params = plant_params;
    o.plant.noise_lsb = 1;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "bench_sim: %s\n", err);
        exit(1);
    }
}

/* control_tick alone (the board's ADC frozen at a running sample): the
 * best of five runs of n ticks. */
static void bench_tick(int sensor)
{
    boot(sensor, NULL);
    sup_set_drive(1500, 25000, 0);
    sup_enable(true);
    sim_run(40000); /* running, the estimator moving */
    const unsigned n = 2000000;
    double best = 1e9;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now_s();
        for (unsigned i = 0; i < n; i++) {
            g_hw.tick_fn();
        }
        double ns = (now_s() - t0) / n * 1e9;
        best = ns < best ? ns : best;
    }
    printf("control_tick on the host (sensor %s): %.1f ns per tick (best of 5 x %u)\n", sensor ? "on " : "off", best,
           n);
}

/* host-sim with the plant: ms of wall time per simulated second. */
static void bench_sim(const char *what, double volts, double hz, int sensor, const char *plant_params, double seconds)
{
    boot(sensor, plant_params);
    sup_set_drive((uint32_t)(volts * 10), (uint32_t)(hz * 100), 0);
    sup_enable(true);
    sim_run(8000); /* past the first 0.2 s of ramp */
    uint64_t ticks = (uint64_t)(seconds * 40000);
    double t0 = now_s();
    sim_run(ticks);
    double wall = now_s() - t0;
    double per_s = wall / seconds * 1e3;
    printf("host-sim %-34s %6.2f ms per simulated second, %6.1f ns per tick, %5.0fx real time, %llu impacts\n", what,
           per_s, wall / (double)ticks * 1e9, seconds / wall, (unsigned long long)sim_plant()->impacts);
}

int main(int argc, char **argv)
{
    double seconds = 2;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--seconds") && i + 1 < argc) {
            seconds = atof(argv[++i]);
            if (!(seconds > 0 && seconds < 1000)) {
                fprintf(stderr, "bench_sim: --seconds: expected a number in (0, 1000)\n");
                return 2;
            }
        } else {
            fprintf(stderr, "bench_sim: unknown argument '%s' (usage: bench_sim [--seconds S])\n", argv[i]);
            return 2;
        }
    }
    bench_tick(0);
    bench_tick(1);
    bench_sim("150 V 250 Hz, no sensor:", 150, 250, 0, NULL, seconds);
    bench_sim("150 V 250 Hz, accelerometer:", 150, 250, 1, NULL, seconds);
    bench_sim("230 V 250 Hz, accelerometer:", 230, 250, 1, NULL, seconds);
    bench_sim("230 V 300 Hz (Gamma 2.9), accel:", 230, 300, 1, NULL, seconds);
    bench_sim("150 V 250 Hz, stiffer plant, accel:", 150, 250, 1, "tests/params/plant-stiffer-5pct.ini", seconds);
    bench_sim("100 V 150 Hz (no lift-off), accel:", 100, 150, 1, NULL, seconds);
    printf("target: one simulated second at 40 kHz in under 10 ms with the plant (over 100x real time)\n");
    return 0;
}
