/* test_sensor.c - the accelerometer's plausibility check and offset
 * tracking (firmware/app/sensor_check.h) on host-sim:
 *
 *  - a DC offset of the sensor, as a step or a drift over seconds, up to
 *    +-100 m/s^2, at 150 V / 250 Hz: Status amplitude within 1 % and the
 *    estimated speed within 5 % of the true part's, no sensor fault;
 *  - each failure (flat, stuck, rail, gain x1.4 and x0.6, wrong sign,
 *    noise far above the configured level) raises sensor-fault within
 *    100 ms; the estimate is then the model's (as accurate as with
 *    sensor_mode 0) and the status says model only;
 *  - no false alarm over the accuracy test's grid (1 LSB of noise), on the
 *    nominal plant (60 s at 150 V / 250 Hz, 20 s at the other points) and
 *    on the 5 % stiffer one (60 s, 10 s);
 *  - a clear while the sensor is still wrong keeps the flag; once the
 *    sensor is right again and the drive has run on it, a clear is
 *    accepted, kappa restarts at 1 and the sensor corrects the observer
 *    again; a sensor mode change resets kappa.
 *
 * Each test prints the figures it asserts on. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/store/config.h"
#include "firmware/app/sensor_check.h"
#include "firmware/tick/control.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

#define NOMINAL "model/params/chao2007.ini"
#define STIFFER "tests/params/plant-stiffer-5pct.ini"

static const double GRID_F[] = {60, 100, 150, 200, 250, 300};
static const double GRID_V[] = {50, 150, 230};

static void boot_part(const char *plant_params, int sensor, double noise_lsb, bool part)
{
    sim_options o;
    sim_default_options(&o);
    o.plant.no_part = !part;
    o.params = NOMINAL;
    o.plant_params = plant_params;
    o.sensor = sensor;
    o.plant.noise_lsb = noise_lsb;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void boot(const char *plant_params, int sensor, double noise_lsb)
{
    boot_part(plant_params, sensor, noise_lsb, true);
}

static void start(double volts, double hz)
{
    assert_int_equal(sup_set_drive((uint32_t)lround(volts * 10), (uint32_t)lround(hz * 100), 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
}

static void run_s(double seconds)
{
    sim_run((uint64_t)llround(seconds * control()->c->tick_hz));
}

static uint16_t faults(void)
{
    sup_status st;
    sup_get_status(&st);
    return st.faults;
}

static bool sensor_fault(void)
{
    return (faults() & SUP_FLAG_SENSOR_FAULT) != 0;
}

/* Runs seconds in 1 ms steps; the mean Status amplitude (m) over them,
 * and whether sensor-fault was seen. */
static double run_status_amplitude(double seconds, bool *flagged)
{
    uint64_t n = (uint64_t)llround(seconds * 1000);
    double sum = 0;
    for (uint64_t i = 0; i < n; i++) {
        sim_run(control()->c->tick_hz / 1000);
        sup_status st;
        sup_get_status(&st);
        sum += st.amplitude_cum * 1e-8;
        if (flagged && (st.faults & SUP_FLAG_SENSOR_FAULT)) {
            *flagged = true;
        }
    }
    return sum / (double)n;
}

static int inject(const char *kind, int nargs, double a, double b)
{
    double args[2] = {a, b};
    return sim_inject_sensor(kind, nargs, args);
}

/* ---- offset and drift --------------------------------------------------- */

typedef struct {
    const char *what;
    double offset, rate, duration; /* the offset at the start, its drift, how long it drifts */
} drift_case;

static void test_offset_drift(void **unused)
{
    (void)unused;
    static const drift_case CASES[] = {
        {"step +100 m/s^2", 100, 0, 0},
        {"step -100 m/s^2", -100, 0, 0},
        {"drift 0 -> +100 m/s^2 over 5 s", 0, 20, 5},
        {"drift 0 -> -100 m/s^2 over 5 s", 0, -20, 5},
        {"drift -100 -> +100 m/s^2 over 2 s", -100, 100, 2},
    };
    printf("  150 V / 250 Hz, 1 LSB noise, accelerometer offset injected at 1 s; every 0.5 s window\n"
           "  from 0.1 s after the injection to 2 s after the drift ends: worst errors\n");
    printf("  %-36s %14s %14s %s\n", "offset", "amplitude %", "speed %", "");
    bool all_ok = true;
    for (size_t c = 0; c < sizeof CASES / sizeof CASES[0]; c++) {
        const drift_case *k = &CASES[c];
        boot(NULL, 1, 1);
        start(150, 250);
        run_s(1.0);
        assert_false(sensor_fault());
        assert_int_equal(inject("offset", 2, k->offset, k->rate), 0);
        run_s(0.1);
        double worst_a = 0, worst_v = 0;
        bool flagged = false;
        int windows = (int)((k->duration + 2.0) / 0.5);
        for (int w = 0; w < windows; w++) {
            if (sim_plant()->sensor.drift_m_s2_per_s != 0 && sim_time() >= 1.0 + k->duration - 1e-9) {
                assert_int_equal(inject("offset", 2, plant_sensor_offset_now(sim_plant()), 0), 0); /* it ends */
            }
            double amp = run_status_amplitude(0.5, &flagged);
            sim_figures f;
            sim_figures_over(0.5, &f);
            if (fabs(amp / f.true_amplitude - 1) > fabs(worst_a)) {
                worst_a = amp / f.true_amplitude - 1;
            }
            if (fabs(f.est_speed / f.true_speed - 1) > fabs(worst_v)) {
                worst_v = f.est_speed / f.true_speed - 1;
            }
        }
        printf("  %-36s %+14.3f %+14.3f %s\n", k->what, 100 * worst_a, 100 * worst_v, flagged ? "sensor-fault!" : "");
        all_ok &= !flagged && fabs(worst_a) < 0.01 && fabs(worst_v) < 0.05;
    }
    assert_true(all_ok);
}

/* ---- failures ----------------------------------------------------------- */

typedef struct {
    const char *kind;
    int nargs;
    double arg;
} failure;

static const failure FAILURES[] = {
    {"flat", 0, 0},   {"stuck", 0, 0}, {"rail", 0, 0},   {"gain", 1, 1.4},
    {"gain", 1, 0.6}, {"gain", 1, -1}, {"noise", 1, 10},
};

/* The no-sensor run's speed error (m/s) at 150 V / 250 Hz over 1 s after 1.5 s. */
static double no_sensor_speed_error(double *true_speed)
{
    boot(NULL, 0, 1);
    start(150, 250);
    run_s(2.5);
    sim_figures f;
    sim_figures_over(1.0, &f);
    *true_speed = f.true_speed;
    return fabs(f.est_speed - f.true_speed);
}

static void test_failures_detected(void **unused)
{
    (void)unused;
    double vt0, err0 = no_sensor_speed_error(&vt0);
    printf("  sensor_mode 0 at 150 V / 250 Hz: speed error %.4f mm/s of %.4f mm/s\n", err0 * 1e3, vt0 * 1e3);
    printf("  150 V / 250 Hz, 1 LSB noise, failure injected at 1.5 s (Heartbeat sensor-fault within 100 ms;\n"
           "  speed over 1 s from 0.5 s after the injection against the true part)\n");
    printf("  %-10s %11s %9s %9s %10s %10s %s\n", "failure", "detected ms", "true mm/s", "est mm/s", "error mm/s",
           "amplitude", "model only");
    bool all_ok = true;
    for (size_t i = 0; i < sizeof FAILURES / sizeof FAILURES[0]; i++) {
        const failure *k = &FAILURES[i];
        boot(NULL, 1, 1);
        start(150, 250);
        run_s(1.5);
        assert_false(sensor_fault());
        sup_status st;
        sup_get_status(&st);
        assert_false(st.model_only);
        assert_int_equal(inject(k->kind, k->nargs, k->arg, 0), 0);
        double t0 = sim_time(), t_det = -1;
        while (sim_time() - t0 < 0.2) {
            sim_run(40); /* 1 ms */
            if (sensor_fault()) {
                t_det = sim_time() - t0;
                break;
            }
        }
        run_s(0.5 - (sim_time() - t0));
        double amp = run_status_amplitude(1.0, NULL);
        sim_figures f;
        sim_figures_over(1.0, &f);
        sup_get_status(&st);
        char name[24];
        snprintf(name, sizeof name, k->nargs ? "%s %g" : "%s", k->kind, k->arg);
        double err = fabs(f.est_speed - f.true_speed);
        printf("  %-10s %11.1f %9.4f %9.4f %10.4f %+9.2f%% %s\n", name, t_det * 1e3, f.true_speed * 1e3,
               f.est_speed * 1e3, err * 1e3, 100 * (amp / f.true_amplitude - 1), st.model_only ? "yes" : "no");
        /* detected within 100 ms, still flagged, the model alone, as
         * accurate as the no-sensor run (its error, plus the part's own
         * variation between two runs: 0.5 % of the speed) */
        all_ok &= t_det >= 0 && t_det <= 0.100 && (st.faults & SUP_FLAG_SENSOR_FAULT) && st.model_only &&
                  err <= err0 + 0.005 * fabs(vt0);
    }
    assert_true(all_ok);
}

/* ---- no false alarms ---------------------------------------------------- */

/* 60 s at 150 V / 250 Hz, other_s at every other grid point (the beam
 * alone runs at ~9 ms per simulated second, each boot costs 0.2 s: 60 s
 * at all 18 points of the nominal grid is ~10 s of make test) */
static void no_false_alarm(const char *plant_params, const char *name, double other_s)
{
    int points = 0;
    double total = 0, rmin = 10, rmax = 0, nmax = 0;
    for (size_t i = 0; i < sizeof GRID_F / sizeof GRID_F[0]; i++) {
        for (size_t j = 0; j < sizeof GRID_V / sizeof GRID_V[0]; j++) {
            double secs = GRID_F[i] == 250 && GRID_V[j] == 150 ? 60 : other_s;
            boot_part(plant_params, 1, 1, false); /* the beam alone: the part does not move it */
            start(GRID_V[j], GRID_F[i]);
            bool flagged = false;
            for (double t = 0; t < secs && !flagged; t += 0.01) {
                sim_run(400);
                flagged = sensor_fault();
                const sensor_check_state *sc = sensor_check_get();
                if (t > 0.5 && (sc->ratio_r || sc->ratio_i)) { /* after the ramp; where the ratio is known */
                    double r = hypot(sc->ratio_r, sc->ratio_i) * 0x1p-30;
                    rmin = fmin(rmin, r);
                    rmax = fmax(rmax, r);
                    nmax = fmax(nmax, (double)sc->noise / sc->noise_limit);
                }
            }
            if (flagged) {
                printf("  %s: false sensor-fault at %.0f Hz / %.0f V after %.3f s (ratio %.3f%+.3fi, noise %d)\n", name,
                       GRID_F[i], GRID_V[j], sim_time(), sensor_check_get()->ratio_r * 0x1p-30,
                       sensor_check_get()->ratio_i * 0x1p-30, sensor_check_get()->noise);
            }
            assert_false(flagged);
            points++;
            total += secs;
        }
    }
    printf("  %s plant, 1 LSB noise: no sensor-fault at %d grid points (%.0f s simulated); |measured / model|\n"
           "  %.3f..%.3f (limits 0.7..1.3), noise measure at most %.2f of its limit\n",
           name, points, total, rmin, rmax, nmax);
}

static void test_no_false_alarm_nominal(void **unused)
{
    (void)unused;
    no_false_alarm(NULL, "nominal", 60); /* 60 s at every grid point: a false alarm stops a line */
}

static void test_no_false_alarm_stiffer(void **unused)
{
    (void)unused;
    no_false_alarm(STIFFER, "5 % stiffer", 10);
}

/* ---- clearing ----------------------------------------------------------- */

static void test_clear_needs_a_good_sensor(void **unused)
{
    (void)unused;
    boot(NULL, 1, 1);
    start(150, 250);
    run_s(1.0);
    double kappa_before = control()->obs.kappa_r * 0x1p-30;
    assert_int_equal(inject("gain", 1, 1.4, 0), 0);
    run_s(0.2);
    assert_true(sensor_fault());
    /* kappa back to the model's at once */
    assert_int_equal(control()->obs.kappa_r, 1 << 30);
    assert_int_equal(control()->obs.kappa_i, 0);
    /* a clear while the sensor is still wrong: the flag stays */
    assert_int_equal(sup_clear_faults(), FW_OK);
    run_s(0.002);
    assert_true(sensor_fault());
    /* the sensor right again, but cleared before it has been seen right
     * for long enough: still flagged */
    assert_int_equal(inject("ok", 0, 0, 0), 0);
    run_s(0.05);
    assert_int_equal(sup_clear_faults(), FW_OK);
    run_s(0.002);
    assert_true(sensor_fault());
    sup_status st;
    sup_get_status(&st);
    assert_true(st.model_only);
    /* after a while of agreement a clear is accepted: the sensor corrects
     * the observer again, kappa from 1 */
    run_s(0.5);
    assert_int_equal(sup_clear_faults(), FW_OK);
    run_s(0.002);
    assert_false(sensor_fault());
    sup_get_status(&st);
    assert_false(st.model_only);
    run_s(1.0);
    assert_false(sensor_fault());
    double kappa_after = control()->obs.kappa_r * 0x1p-30;
    printf("  gain x1.4 flagged, clear refused while wrong and 50 ms after it is right, accepted after 0.5 s;\n"
           "  kappa %.4f before, 1 at the fault, %.4f 1 s after the clear\n",
           kappa_before, kappa_after);
    assert_true(fabs(kappa_after - kappa_before) < 0.02);
}

static void test_clear_resets_kappa(void **unused)
{
    (void)unused;
    boot(STIFFER, 1, 1);
    start(150, 250);
    run_s(1.0);
    double k = control()->obs.kappa_r * 0x1p-30;
    assert_true(fabs(k - 1) > 0.01);
    assert_int_equal(sup_clear_faults(), FW_OK);
    int32_t at_clear = control()->obs.kappa_r;
    run_s(0.3);
    double again = control()->obs.kappa_r * 0x1p-30;
    printf("  kappa %.4f on the 5 %% stiffer plant; a clear sets it to %.4f; 0.3 s later %.4f\n", k, at_clear * 0x1p-30,
           again);
    assert_int_equal(at_clear, 1 << 30);
    assert_true(fabs(again - k) < 0.01);
    assert_false(sensor_fault());
}

static void test_mode_change_resets_kappa(void **unused)
{
    (void)unused;
    /* a 5 % stiffer plant moves kappa away from 1 */
    boot(STIFFER, 1, 1);
    start(150, 250);
    run_s(1.0);
    double k = control()->obs.kappa_r * 0x1p-30;
    assert_true(fabs(k - 1) > 0.01);
    assert_int_equal(cfg_set(CFG_SENSOR_MODE, 0), FW_OK);
    run_s(0.002);
    printf("  kappa %.4f on the 5 %% stiffer plant; after sensor_mode 0: %.4f\n", k, control()->obs.kappa_r * 0x1p-30);
    assert_int_equal(control()->obs.kappa_r, 1 << 30);
    assert_int_equal(control()->obs.kappa_i, 0);
}

/* The QEMU board's motion input: a constant mid-scale from the start. */
static void test_flat_from_boot(void **unused)
{
    (void)unused;
    boot(NULL, 1, 0);
    assert_int_equal(inject("flat", 0, 0, 0), 0);
    start(150, 250);
    run_s(0.4);
    sup_status st;
    sup_get_status(&st);
    sim_figures f;
    sim_figures_over(0.1, &f);
    printf("  flat sensor from boot, 150 V / 250 Hz: sensor-fault %s, Status amplitude %.3f um (true %.3f um)\n",
           st.faults & SUP_FLAG_SENSOR_FAULT ? "raised" : "not raised", st.amplitude_cum * 1e-2,
           f.true_amplitude * 1e6);
    assert_true(st.faults & SUP_FLAG_SENSOR_FAULT);
    assert_true(st.model_only);
    assert_true(fabs(st.amplitude_cum * 1e-8 / f.true_amplitude - 1) < 0.01);
}

static void test_inject_rejects_bad_arguments(void **unused)
{
    (void)unused;
    boot(NULL, 1, 0);
    plant_sensor_fault before = sim_plant()->sensor;
    assert_int_equal(inject("wobbly", 0, 0, 0), -1);
    assert_int_equal(inject("gain", 0, 0, 0), -1);
    assert_int_equal(inject("noise", 1, -1, 0), -1);
    assert_int_equal(inject("flat", 1, 1, 0), -1);
    assert_memory_equal(&before, &sim_plant()->sensor, sizeof before);
}

/* The noise check at 5 LSB of noise (83 % of its threshold: 4 times the
 * configured sensor_noise_ccount, 1.5 counts rms; the statistic is the
 * mean |second difference| of the residual, low-passed over 64 ms), at
 * every grid point, the beam driven: SENSOR_SOAK_S seconds per point
 * (default 5 in make test: 90 s of feeder time, under 1 s of CPU; `make
 * soak-noise` runs 600, about 1 min of CPU). Prints the statistic's
 * largest value, mean and spread against its limit and any false
 * sensor-fault; asserts none, and that the statistic never reached its
 * limit (low-passed over 16 ms it reached 1.024 within 5 s per point and
 * latched a false sensor-fault at every point after 71 s). */
static void test_noise_soak(void **unused)
{
    (void)unused;
    const char *env = getenv("SENSOR_SOAK_S");
    double secs = env ? atof(env) : 5.0;
    double lsb = getenv("SENSOR_SOAK_LSB") ? atof(getenv("SENSOR_SOAK_LSB")) : 5.0;
    int points = 0, false_alarms = 0;
    double total = 0, nmax = 0, sum = 0, sum2 = 0, nsamples = 0;
    for (size_t i = 0; i < sizeof GRID_F / sizeof GRID_F[0]; i++) {
        for (size_t j = 0; j < sizeof GRID_V / sizeof GRID_V[0]; j++) {
            boot_part(NULL, 1, lsb, false);
            start(GRID_V[j], GRID_F[i]);
            double pmax = 0, t_flag = -1;
            for (double t = 0; t < secs; t += 0.01) {
                sim_run(400);
                const sensor_check_state *sc = sensor_check_get();
                if (t > 0.5) {
                    double q = (double)sc->noise / sc->noise_limit;
                    pmax = fmax(pmax, q);
                    sum += q;
                    sum2 += q * q;
                    nsamples++;
                }
                if (sensor_fault()) {
                    t_flag = t;
                    break;
                }
            }
            printf("  %5.0f Hz %5.0f V: noise statistic at most %.3f of its limit%s", GRID_F[i], GRID_V[j], pmax,
                   t_flag >= 0 ? "" : "\n");
            if (t_flag >= 0) {
                printf(", FALSE sensor-fault after %.2f s (reason %d)\n", t_flag, (int)sensor_check_get()->last_reason);
                false_alarms++;
            }
            nmax = fmax(nmax, pmax);
            points++;
            total += t_flag >= 0 ? t_flag : secs;
        }
    }
    double mean = nsamples > 0 ? sum / nsamples : 0;
    double sd = nsamples > 1 ? sqrt(fmax(0, sum2 / nsamples - mean * mean)) : 0;
    printf("  %.1f LSB of noise, %.0f s per point: %d false sensor-faults at %d grid points (%.0f s simulated); "
           "statistic at most %.3f of its limit, mean %.3f, sd %.4f (every 10 ms)\n",
           lsb, secs, false_alarms, points, total, nmax, mean, sd);
    assert_int_equal(false_alarms, 0);
    assert_true(nmax < 1.0);
}

int main(void)
{
    setvbuf(stdout, NULL, _IONBF, 0);
    if (getenv("TEST_FILTER")) {
        cmocka_set_test_filter(getenv("TEST_FILTER"));
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_offset_drift),
        cmocka_unit_test(test_failures_detected),
        cmocka_unit_test(test_flat_from_boot),
        cmocka_unit_test(test_clear_needs_a_good_sensor),
        cmocka_unit_test(test_clear_resets_kappa),
        cmocka_unit_test(test_mode_change_resets_kappa),
        cmocka_unit_test(test_inject_rejects_bad_arguments),
        cmocka_unit_test(test_no_false_alarm_nominal),
        cmocka_unit_test(test_no_false_alarm_stiffer),
        cmocka_unit_test(test_noise_soak),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
