/* test_control.c - the firmware's control loop on host-sim: what the
 * estimates must show, measured on the simulated feeder.
 *
 *  - observer amplitude against the true plant's over the frequency and
 *    voltage grid (nominal plant, no sensor);
 *  - with the plant's stiffness 5 % off: with the accelerometer within 1 %
 *    50 ms after the setpoint is reached, and worse without it;
 *  - estimated part speed against the true part's over the grid, 0 where
 *    the part never lifts off; distance and transients;
 *  - rejected commands change nothing (a twin run, tick for tick);
 *  - faults turn the outputs off within one tick, latch, and clear.
 * The drive's own figures: test_drive.c.
 *
 * Each test prints the figures it asserts on, so `make test` shows them. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "tests/firmware/control_sim.h"

static const double GRID_F[] = {60, 100, 150, 200, 250, 300};
static const double GRID_V[] = {50, 150, 230};

/* One grid point from rest: nominal plant, no sensor, run_s seconds; the
 * figures over the last window_s. */
static void grid_point(double volts, double hz, double run, double window_s, sim_figures *f)
{
    boot(NULL, 0, 40000, 1);
    start(volts, hz, 0);
    run_s(run);
    sim_figures_over(window_s, f);
}

/* ---- observer ----------------------------------------------------------- */

static void test_observer_amplitude_grid(void **unused)
{
    (void)unused;
    double worst = 0;
    printf("  observer amplitude, nominal plant, no sensor (last 0.2 s of 0.6 s):\n");
    printf("  %6s %5s %12s %12s %9s\n", "f Hz", "V", "true um", "observer um", "error %");
    for (size_t i = 0; i < sizeof GRID_F / sizeof GRID_F[0]; i++) {
        for (size_t j = 0; j < sizeof GRID_V / sizeof GRID_V[0]; j++) {
            sim_figures f;
            grid_point(GRID_V[j], GRID_F[i], 0.6, 0.2, &f);
            double e = rel(f.obs_amplitude, f.true_amplitude);
            printf("  %6.0f %5.0f %12.5f %12.5f %+9.4f\n", GRID_F[i], GRID_V[j], f.true_amplitude * 1e6,
                   f.obs_amplitude * 1e6, 100 * e);
            worst = fmax(worst, fabs(e));
            assert_true(fabs(e) < 0.005);
        }
    }
    printf("  worst %.4f %% (limit 0.5 %%)\n", 100 * worst);
}

static double mismatch_run(int sensor, double volts, double hz, double t_end, double *end_error, double *noise)
{
    boot(STIFFER, sensor, 40000, 1);
    start(volts, hz, 0);
    run_until_running(1.0);
    run_s(0.050);
    double w = 2 * M_PI * hz / control()->c->tick_hz;
    size_t win = (size_t)fmax((double)ticks_of(0.010), 2.0 * control()->c->tick_hz / hz);
    size_t tail = (size_t)ticks_of(0.2), cap = (size_t)ticks_of(t_end) + win;
    double *yt = malloc(cap * sizeof *yt), *yo = malloc(cap * sizeof *yo);
    assert_non_null(yt);
    assert_non_null(yo);
    size_t n = 0;
    while (sim_time() < t_end) {
        sim_run(1);
        sim_sample s;
        sim_sample_now(&s);
        yt[n] = s.tip_true;
        yo[n] = s.tip_obs;
        n++;
    }
    double worst = 0;
    for (size_t i = 0; i + win <= n; i += win) {
        double at = fundamental(yt + i, win, w, NULL), ao = fundamental(yo + i, win, w, NULL);
        worst = fmax(worst, fabs(rel(ao, at)));
    }
    size_t i0 = n - tail;
    double ro, at = fundamental(yt + i0, tail, w, NULL), ao = fundamental(yo + i0, tail, w, &ro);
    *end_error = rel(ao, at);
    *noise = ro / at; /* the observer's output about its own fitted sinusoid */
    free(yt);
    free(yo);
    return worst;
}

static void test_observer_mismatch(void **unused)
{
    (void)unused;
    printf("  plant stiffness +5 %%, accelerometer noise 1 LSB rms. Observer amplitude (fundamental) error:\n"
           "  worst 10 ms window from 50 ms after the setpoint to 0.6 s, and over the last 0.2 s (end);\n"
           "  noise: the rms of the observer's output about its fitted sinusoid, relative to the amplitude\n");
    printf("  %6s %5s %8s | %28s | %18s\n", "f Hz", "V", "a m/s^2", "sensor: worst / end / noise %",
           "no sensor: end %");
    double worst_on = 0, best_off = 1;
    for (size_t i = 0; i < sizeof GRID_F / sizeof GRID_F[0]; i++) {
        for (size_t j = 0; j < sizeof GRID_V / sizeof GRID_V[0]; j++) {
            double end_on, end_off, noise_on, noise_off;
            double on = mismatch_run(1, GRID_V[j], GRID_F[i], 0.6, &end_on, &noise_on);
            sim_figures f;
            sim_figures_over(0.2, &f);
            double accel = f.true_amplitude * pow(2 * M_PI * GRID_F[i], 2);
            mismatch_run(0, GRID_V[j], GRID_F[i], 0.6, &end_off, &noise_off);
            const char *note = accel >= 2     ? ""
                               : accel >= 0.5 ? "  (under 8 counts: noise-limited)"
                                              : "  (under 2 counts: kappa held, the model)";
            printf("  %6.0f %5.0f %8.2f | %8.3f / %+8.3f / %7.3f | %+18.3f%s\n", GRID_F[i], GRID_V[j], accel, 100 * on,
                   100 * end_on, 100 * noise_on, 100 * end_off, note);
            if (accel >= 2) {
                /* the requirement: within 1 % from 50 ms after the setpoint */
                assert_true(on < 0.01);
                worst_on = fmax(worst_on, on);
            } else if (accel >= 0.5) {
                /* 2..8 counts of signal against 1 count of noise: kappa's
                 * random error over its ~50 ms average is ~0.5 % */
                assert_true(fabs(end_on) < 0.02);
            } else {
                /* the sensor can not resolve the motion: kappa held at 1,
                 * the observer runs on the model, as without the sensor */
                assert_true(fabs(end_on - end_off) < 0.005);
                continue;
            }
            /* and the sensor is what makes it good */
            assert_true(fabs(end_off) > 0.05 && fabs(end_off) > 3 * fabs(end_on));
            best_off = fmin(best_off, fabs(end_off));
        }
    }
    printf("  with the sensor, at 2 m/s^2 (8 counts) or more: worst %.3f %% (limit 1 %%); without the sensor: "
           "at least %.3f %% off\n",
           100 * worst_on, 100 * best_off);
}

/* ---- transport estimator ----------------------------------------------- */

static void test_speed_grid(void **unused)
{
    (void)unused;
    printf("  part speed, nominal plant, no sensor (mean over the last 1 s of 2 s):\n");
    printf("  %6s %5s %11s %11s %9s %s\n", "f Hz", "V", "true mm/s", "est mm/s", "error", "");
    int moving = 0, still = 0;
    for (size_t i = 0; i < sizeof GRID_F / sizeof GRID_F[0]; i++) {
        for (size_t j = 0; j < sizeof GRID_V / sizeof GRID_V[0]; j++) {
            sim_figures f;
            grid_point(GRID_V[j], GRID_F[i], 2.0, 1.0, &f);
            double vt = f.true_speed * 1e3, ve = f.est_speed * 1e3;
            bool lifted = sim_plant()->separations > 0;
            printf("  %6.0f %5.0f %11.4f %11.4f %+9.4f %s\n", GRID_F[i], GRID_V[j], vt, ve, ve - vt,
                   lifted ? "" : "(never lifts off)");
            if (!lifted) {
                assert_true(ve == 0.0);
                assert_true(fabs(vt) < 1e-3);
                still++;
            } else if (vt > 1.0) {
                assert_true(fabs(ve - vt) <= fmax(0.05 * vt, 0.3));
                moving++;
            } else {
                assert_true(fabs(ve - vt) <= 0.3);
            }
        }
    }
    printf("  %d points moving over 1 mm/s within max(5 %%, 0.3 mm/s); %d points still, estimate 0\n", moving, still);
    assert_true(moving >= 3 && still >= 6);
}

/* The estimate during transients: a ramp up, a voltage step, a frequency
 * change; the estimated distance follows the true one throughout. */
static void test_speed_transients(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    start(230, 250, 0);
    double worst_mm = 0;
    sup_status st;
    for (int ms = 0; ms < 3000; ms += 50) {
        if (ms == 1000) {
            assert_int_equal(sup_set_drive(1500, 25000, 500), FW_OK); /* down over 0.5 s */
        }
        if (ms == 2000) {
            assert_int_equal(sup_set_drive(1800, 27000, 0), FW_OK); /* frequency up at the slew limit */
        }
        run_s(0.050);
        sup_get_status(&st);
        double est_mm = st.distance_um * 1e-3, true_mm = plant_part_x(sim_plant()) * 1e3;
        double err = fabs(est_mm - true_mm);
        worst_mm = fmax(worst_mm, err);
        assert_true(err <= 0.05 * true_mm + 0.05);
    }
    double true_mm = plant_part_x(sim_plant()) * 1e3;
    printf("  ramps and changes over 3 s: true distance %.3f mm, estimated %.3f mm, worst gap %.3f mm\n", true_mm,
           st.distance_um * 1e-3, worst_mm);
    /* and the speed while the frequency changes is between the two steady values */
    sim_figures f;
    sim_figures_over(0.3, &f);
    printf("  at 180 V 270 Hz: true %.3f mm/s, estimated %.3f mm/s\n", f.true_speed * 1e3, f.est_speed * 1e3);
    assert_true(fabs(f.est_speed - f.true_speed) <= fmax(0.05 * f.true_speed, 0.3e-3));
}

/* The estimated stage against the true part's, tick by tick. */
static void test_stage_estimate(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    start(230, 250, 0);
    run_s(1.0);
    uint64_t n = ticks_of(0.2), agree = 0, flight_true = 0, flight_est = 0;
    for (uint64_t k = 0; k < n; k++) {
        sim_run(1);
        sim_sample s;
        sim_sample_now(&s);
        bool est_air = s.stage_est != TRANSPORT_STICK;
        bool true_air = s.stage_true != PART_STICK;
        agree += est_air == true_air;
        flight_true += true_air;
        flight_est += est_air;
    }
    double a = (double)agree / (double)n;
    printf("  230 V 250 Hz: in the air %.1f %% (true) / %.1f %% (estimated); stages agree in %.2f %% of ticks\n",
           100.0 * (double)flight_true / (double)n, 100.0 * (double)flight_est / (double)n, 100 * a);
    assert_true(a > 0.95); /* tick resolution: lift-off a tick late, rest a few ticks early */
    assert_true(flight_true > n / 2);
}

/* ---- rejected commands change nothing ------------------------------------ */

/* Everything a command could touch: settings, status, drive, duties. */
typedef struct {
    int32_t cfg[CFG_COUNT];
    sup_status st;
    drive_state drive;
    hal_pwm_duty pending;
    bool enabled;
} snapshot;

static void snap(snapshot *s)
{
    memset(s, 0, sizeof *s);
    for (int i = 0; i < CFG_COUNT; i++) {
        s->cfg[i] = cfg_get((cfg_index)i);
    }
    sup_get_status(&s->st);
    s->drive = control()->drive;
    s->pending = g_hw.pending;
    s->enabled = g_hw.enabled;
}

static void assert_same(const snapshot *a, const snapshot *b)
{
    assert_memory_equal(a->cfg, b->cfg, sizeof a->cfg);
    assert_memory_equal(&a->st, &b->st, sizeof a->st);
    assert_memory_equal(&a->drive, &b->drive, sizeof a->drive);
    assert_memory_equal(&a->pending, &b->pending, sizeof a->pending);
    assert_true(a->enabled == b->enabled);
}

/* The bad commands, each with the reason it must get. Running at 150 V,
 * 250 Hz with f_max raised to 400 Hz (so the resonance guard is what stops
 * 320 Hz). */
static int send_bad_commands(void)
{
    static const struct {
        uint32_t v, f, r;
        fw_status want;
    } bad[] = {
        {2501, 25000, 0, FW_OUT_OF_RANGE},     /* over Vmax */
        {1500, 5999, 0, FW_OUT_OF_RANGE},      /* under f_min */
        {1500, 40001, 0, FW_OUT_OF_RANGE},     /* over f_max */
        {1500, 32000, 0, FW_NEAR_RESONANCE},   /* at the resonance guard */
        {1500, 33000, 0, FW_NEAR_RESONANCE},   /* at the resonance */
        {1500, 25000, 60001, FW_OUT_OF_RANGE}, /* ramp too long */
        {UINT32_MAX, UINT32_MAX, UINT32_MAX, FW_OUT_OF_RANGE},
    };
    snapshot a, b;
    int n = 0;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snap(&a);
        assert_int_equal(sup_set_drive(bad[i].v, bad[i].f, bad[i].r), bad[i].want);
        snap(&b);
        assert_same(&a, &b);
        n++;
    }
    /* settings that would no longer admit the running setpoint, or are out of range */
    static const struct {
        uint32_t idx;
        int32_t value;
        fw_status want;
    } cfg[] = {
        {CFG_VMAX_DV, 1000, FW_WRONG_STATE},   /* below the running 150 V */
        {CFG_FMAX_CHZ, 20000, FW_WRONG_STATE}, /* below the running 250 Hz */
        {CFG_FMIN_CHZ, 26000, FW_WRONG_STATE}, {CFG_RES_GUARD_PERMILLE, 700, FW_WRONG_STATE},
        {CFG_VMAX_DV, -1, FW_OUT_OF_RANGE},    {CFG_SLEW_V_PER_S, 0, FW_OUT_OF_RANGE},
        {CFG_SENSOR_MODE, 2, FW_OUT_OF_RANGE}, {CFG_COUNT, 0, FW_UNKNOWN_COMMAND},
    };
    for (size_t i = 0; i < sizeof cfg / sizeof cfg[0]; i++) {
        snap(&a);
        assert_int_equal(cfg_set(cfg[i].idx, cfg[i].value), cfg[i].want);
        snap(&b);
        assert_same(&a, &b);
        n++;
    }
    snap(&a);
    assert_int_equal(cfg_save(), FW_WRONG_STATE); /* flash writes only with the outputs off */
    snap(&b);
    assert_same(&a, &b);
    return n + 1;
}

/* Records every tick's duties over the run; with_bad sends the bad
 * commands at 0.4 s. */
static void twin_run(bool with_bad, hal_pwm_duty *rec, size_t n, int *sent)
{
    boot(NULL, 0, 40000, 1);
    assert_int_equal(cfg_set(CFG_FMAX_CHZ, 40000), FW_OK);
    start(150, 250, 0);
    for (size_t k = 0; k < n; k++) {
        if (with_bad && k == (size_t)ticks_of(0.4)) {
            *sent = send_bad_commands();
        }
        sim_run(1);
        rec[k] = g_hw.pending;
    }
}

static void test_rejects_change_nothing(void **unused)
{
    (void)unused;
    size_t n = (size_t)ticks_of(0.8);
    hal_pwm_duty *a = calloc(n, sizeof *a), *b = calloc(n, sizeof *b);
    assert_non_null(a);
    assert_non_null(b);
    int sent = 0;
    twin_run(false, a, n, &sent);
    sim_figures fa;
    sim_figures_over(0.2, &fa);
    twin_run(true, b, n, &sent);
    sim_figures fb;
    sim_figures_over(0.2, &fb);
    assert_memory_equal(a, b, n * sizeof *a);
    assert_true(fa.true_distance == fb.true_distance);
    printf("  %d rejected commands while running: every snapshot unchanged, and %zu ticks of duties identical "
           "to a run without them\n",
           sent, n);
    free(a);
    free(b);
}

/* Rejections in other states: before a setpoint, in FAULT. */
static void test_rejects_by_state(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    snapshot a, b;
    snap(&a);
    assert_int_equal(sup_enable(true), FW_NO_SETPOINT);
    snap(&b);
    assert_same(&a, &b);
    start(100, 200, 0);
    run_s(0.2);
    sim_set_break(true);
    sim_run(1);
    sim_set_break(false);
    sim_run(10);
    snap(&a);
    assert_int_equal(a.st.state, SUP_FAULT);
    assert_int_equal(sup_set_drive(1000, 20000, 0), FW_FAULT_ACTIVE);
    assert_int_equal(sup_enable(true), FW_FAULT_ACTIVE);
    snap(&b);
    assert_same(&a, &b);
    printf("  Enable without a setpoint: no-setpoint; SetDrive and Enable in FAULT: fault-active; nothing changed\n");
}

/* ---- faults -------------------------------------------------------------- */

typedef struct {
    const char *name;
    void (*inject)(bool on);
    uint16_t bit;
    bool hardware; /* the comparator acts before software */
} fault_case;

static void inj_break(bool on)
{
    sim_set_break(on);
}
static void inj_overcurrent(bool on)
{
    sim_set_overcurrent(on ? 1.6 : 0.0); /* over the 1.5 A software limit, inside the ADC's 1.65 A */
}
static void inj_hard_overcurrent(bool on)
{
    sim_set_overcurrent(on ? 8.0 : 0.0);
}
static void inj_sag(bool on)
{
    sim_set_bus_sag(on ? 0.2 : 0.0); /* 300 V -> 240 V, under the 260 V minimum */
}
static void inj_surge(bool on)
{
    sim_set_bus_sag(on ? -0.08 : 0.0); /* 324 V, over the 320 V maximum, inside the ADC's 333 V */
}

static void test_faults_off_within_one_tick(void **unused)
{
    (void)unused;
    static const fault_case cases[] = {
        {"break input", inj_break, SUP_FAULT_BREAK, true},
        {"over-current 1.6 A", inj_overcurrent, SUP_FAULT_OVERCURRENT, false},
        {"over-current 8 A", inj_hard_overcurrent, SUP_FAULT_BREAK, true},
        {"bus sag to 240 V", inj_sag, SUP_FAULT_BUS_LOW, false},
        {"bus surge to 324 V", inj_surge, SUP_FAULT_BUS_HIGH, false},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const fault_case *fc = &cases[i];
        boot(NULL, 0, 40000, 1);
        start(150, 250, 0);
        run_s(0.3);
        sim_sample s;
        sim_sample_now(&s);
        assert_true(s.outputs_on);
        /* the fault appears at the next tick's sampling instant */
        fc->inject(true);
        sim_run(1);
        sim_sample_now(&s);
        sup_status st;
        sup_get_status(&st);
        /* in the tick that saw it: state FAULT, gate drivers off, no
         * voltage applied over the following period, duties at rest */
        assert_int_equal(st.state, SUP_FAULT);
        assert_true(st.faults & fc->bit);
        assert_false(g_hw.enabled);
        assert_false(s.outputs_on);
        assert_true(s.v_beam[0] == 0 && s.v_beam[1] == 0);
        assert_int_equal(g_hw.pending.leg_a[0], g_hw.pending.leg_b[0]);
        /* latched: the input goes away, the fault stays */
        fc->inject(false);
        sim_run(ticks_of(0.05));
        sup_get_status(&st);
        assert_int_equal(st.state, SUP_FAULT);
        assert_int_equal(sup_enable(true), FW_FAULT_ACTIVE);
        /* clear: IDLE, then it runs again */
        assert_int_equal(sup_clear_faults(), FW_OK);
        sup_get_status(&st);
        assert_int_equal(st.state, SUP_IDLE);
        assert_int_equal(st.faults & SUP_FAULT_LATCHING, 0);
        assert_int_equal(sup_enable(true), FW_OK);
        run_s(0.3);
        sup_get_status(&st);
        assert_int_equal(st.state, SUP_RUNNING);
        printf("  %-20s off in the tick that sampled it (%s), latched, cleared, running again\n", fc->name,
               fc->hardware ? "hardware break, then software" : "software");
    }
}

/* A fault input still active refuses the clear. */
static void test_clear_refused_while_active(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    start(150, 250, 0);
    run_s(0.1);
    sim_set_bus_sag(0.3);
    sim_run(5);
    assert_int_equal(sup_clear_faults(), FW_FAULT_ACTIVE);
    sup_status st;
    sup_get_status(&st);
    assert_int_equal(st.state, SUP_FAULT);
    sim_set_bus_sag(0);
    sim_run(40);
    assert_int_equal(sup_clear_faults(), FW_OK);
    sup_get_status(&st);
    assert_int_equal(st.state, SUP_IDLE);
    printf("  clear while the bus is still low: fault-active; after it recovers: idle\n");
}

/* Stop ramps down at the slew limit, then IDLE with the outputs off. */
static void test_stop_ramps_down(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    start(200, 250, 0);
    run_until_running(1.0);
    assert_int_equal(sup_enable(false), FW_OK);
    double t0 = sim_time();
    sup_status st;
    do {
        sim_run(1);
        sup_get_status(&st);
    } while (st.state == SUP_STOPPING && sim_time() - t0 < 1);
    double t = sim_time() - t0;
    printf("  stop from 200 V at 1000 V/s: idle after %.4f s, outputs off\n", t);
    assert_int_equal(st.state, SUP_IDLE);
    assert_false(g_hw.enabled);
    assert_true(fabs(t - 0.2) < 0.001);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_observer_amplitude_grid),
        cmocka_unit_test(test_observer_mismatch),
        cmocka_unit_test(test_speed_grid),
        cmocka_unit_test(test_speed_transients),
        cmocka_unit_test(test_stage_estimate),
        cmocka_unit_test(test_rejects_change_nothing),
        cmocka_unit_test(test_rejects_by_state),
        cmocka_unit_test(test_faults_off_within_one_tick),
        cmocka_unit_test(test_clear_refused_while_active),
        cmocka_unit_test(test_stop_ramps_down),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
