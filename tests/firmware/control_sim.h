/* control_sim.h - the control loop tests' common part (test_control.c,
 * test_drive.c): the simulated feeder booted on a plant, a drive command,
 * runs in seconds of feeder time, and the fundamental of a sampled
 * signal. Static inline: each program takes what it uses. Include after
 * <cmocka.h>. */
#ifndef TESTS_FIRMWARE_CONTROL_SIM_H
#define TESTS_FIRMWARE_CONTROL_SIM_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

#define NOMINAL "model/params/chao2007.ini"
#define STIFFER "tests/params/plant-stiffer-5pct.ini"

static inline void boot(const char *plant_params, int sensor, uint32_t tick_hz, double noise_lsb)
{
    sim_options o;
    sim_default_options(&o);
    o.params = NOMINAL;
    o.plant_params = plant_params;
    o.sensor = sensor;
    o.tick_hz = tick_hz;
    o.plant.noise_lsb = noise_lsb;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static inline void start(double volts, double hz, double ramp_ms)
{
    assert_int_equal(sup_set_drive((uint32_t)lround(volts * 10), (uint32_t)lround(hz * 100), (uint32_t)lround(ramp_ms)),
                     FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
}

static inline uint64_t ticks_of(double seconds)
{
    return (uint64_t)llround(seconds * control()->c->tick_hz);
}

static inline void run_s(double seconds)
{
    sim_run(ticks_of(seconds));
}

/* Runs until the drive reaches its setpoint (RUNNING); the time it took. */
static inline double run_until_running(double cap_s)
{
    double t0 = sim_time();
    sup_status st;
    for (;;) {
        sup_get_status(&st);
        if (st.state == SUP_RUNNING) {
            return sim_time() - t0;
        }
        if (sim_time() - t0 > cap_s) {
            fail_msg("not RUNNING after %.3f s (state %d)", cap_s, st.state);
        }
        sim_run(40);
    }
}

static inline double rel(double got, double want)
{
    return (got - want) / want;
}

/* The fundamental's amplitude of x[0..n) sampled every tick, at w rad per
 * tick: a least-squares fit of c + a sin + b cos (over whole periods or
 * more, the terms are nearly orthogonal; the 3x3 normal equations make it
 * exact for any length). Noise does not inflate it, as it does a
 * peak-to-peak figure. */
static inline double fundamental(const double *x, size_t n, double w, double *resid_rms)
{
    double m[3][4] = {{0}};
    for (size_t i = 0; i < n; i++) {
        double f[3] = {1, sin(w * (double)i), cos(w * (double)i)};
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                m[r][c] += f[r] * f[c];
            }
            m[r][3] += f[r] * x[i];
        }
    }
    for (int p = 0; p < 3; p++) { /* Gauss-Jordan; the matrix is positive definite */
        for (int r = 0; r < 3; r++) {
            if (r == p) {
                continue;
            }
            double k = m[r][p] / m[p][p];
            for (int c = 0; c < 4; c++) {
                m[r][c] -= k * m[p][c];
            }
        }
    }
    double c0 = m[0][3] / m[0][0], a = m[1][3] / m[1][1], b = m[2][3] / m[2][2];
    if (resid_rms) {
        double r2 = 0;
        for (size_t i = 0; i < n; i++) {
            double d = x[i] - (c0 + a * sin(w * (double)i) + b * cos(w * (double)i));
            r2 += d * d;
        }
        *resid_rms = sqrt(r2 / (double)n);
    }
    return hypot(a, b);
}

/* The observer's amplitude error (fundamental) in consecutive windows of
 * 10 ms or two periods, whichever is longer, from 50 ms after the
 * setpoint is reached to t_end; returns the worst, and the error over the
 * last 0.2 s in *end_error, the observer's noise (rms residual of its fit,
 * relative to the amplitude) in *noise. */

#endif
