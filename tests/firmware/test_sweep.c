/* test_sweep.c - the identification sweep (firmware/app/sweep.h) on host-sim,
 * through CAN frames in virtual time (app_poll + ticks), with the stock
 * image (the built-in coefficients of model/params/chao2007.ini) on the
 * test plants of tests/params/plants/:
 *
 *  - the measured resonance within 0.5 % of the plant's FRF peak (the
 *    model's beam_resonance_hz of the plant's parameters), the whole sweep
 *    within 15 s of feeder time, the drive IDLE after, every point sent;
 *  - refusals: no sensor, while running, while sweeping, with a fault, bad
 *    fields, a bad length; each changes nothing;
 *  - aborts: Stop, a fault, a host timeout, the acceleration limit, the
 *    sensor at its rail: each ramps down (or, for a fault, turns the
 *    outputs off), ends IDLE (FAULT for the fault) with SweepResult's
 *    reason;
 *  - the analysis alone: the peak of an exact one-mode response from its
 *    points, the integer atan2 against libm.
 *
 * Each test prints the figures it asserts on. */
#include <complex.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/proto/protocol.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "model/beam.h"
#include "model/params.h"

#define NOMINAL "model/params/chao2007.ini"
enum { NODE = 1 };

static const char *const PLANTS[] = {
    "tests/params/plants/plant-260hz-heavy-damped.ini",   "tests/params/plants/plant-280hz-heavy-weak.ini",
    "tests/params/plants/plant-300hz-lightly-damped.ini", "tests/params/plants/plant-360hz-stiff-strong.ini",
    "tests/params/plants/plant-400hz-light-stiff.ini",
};

static void boot_opts(const char *plant_params, int sensor, double sensor_gain)
{
    sim_options o;
    sim_default_options(&o);
    o.params = NOMINAL;
    o.plant_params = plant_params;
    o.sensor = sensor;
    o.plant.noise_lsb = 1;
    if (sensor_gain > 0) {
        o.plant.sensor_gain = sensor_gain;
    }
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void boot(void)
{
    boot_opts(NULL, 1, 0);
}

/* The plant's FRF peak and its first undamped natural frequency (Hz). */
static double model_resonance_hz(const char *path, double *natural_hz)
{
    feeder_params p;
    char err[256];
    assert_int_equal(feeder_params_load(path, &p, err, sizeof err), 0);
    beam_model b;
    assert_int_equal(beam_build(&p, p.n_modes, &b), 0);
    *natural_hz = b.omega[0] / (2 * M_PI);
    return beam_resonance_hz(&b);
}

static sup_status status(void)
{
    sup_status s;
    sup_get_status(&s);
    return s;
}

static void run_ms(double ms)
{
    sim_run((uint64_t)llround(ms * control()->c->tick_hz / 1000.0));
}

static void inject(const proto_msg *m)
{
    hal_can_frame f;
    assert_int_equal(proto_encode(m, &f), 0);
    assert_true(sim_can_inject(&f));
}

static proto_msg sweep_msg(uint16_t f0, uint16_t f1, uint16_t step, uint8_t dwell4, uint8_t v_half)
{
    proto_msg m = {.cmd = PROTO_SWEEP_START, .node = NODE};
    m.u.sweep_start = (proto_sweep_start){f0, f1, step, dwell4, v_half};
    return m;
}

static proto_msg hb_request(void)
{
    proto_msg m = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = NODE};
    return m;
}

static proto_msg enable(unsigned run)
{
    proto_msg m = {.cmd = PROTO_ENABLE, .node = NODE};
    m.u.enable.run = (uint8_t)run;
    return m;
}

/* What the firmware sent since the last call, sorted by kind. */
typedef struct {
    int acks, rejects, points, results;
    uint8_t reject_cmd, reject_reason;
    uint8_t ack_cmd;
    proto_sweep_point pt[SWEEP_MAX_POINTS];
    proto_sweep_result result;
} seen;

static void take(seen *s)
{
    hal_can_frame f;
    while (sim_can_collect(&f)) {
        proto_msg m;
        assert_int_equal(proto_decode(&f, &m), FW_OK);
        switch (m.cmd) {
        case PROTO_COMMAND_ACK:
            s->acks++;
            s->ack_cmd = m.u.answer.command;
            break;
        case PROTO_COMMAND_REJECT:
            s->rejects++;
            s->reject_cmd = m.u.answer.command;
            s->reject_reason = m.u.answer.reason;
            break;
        case PROTO_SWEEP_POINT:
            if (s->points < SWEEP_MAX_POINTS) {
                s->pt[s->points] = m.u.sweep_point;
            }
            s->points++;
            break;
        case PROTO_SWEEP_RESULT:
            s->results++;
            s->result = m.u.sweep_result;
            break;
        default:
            break;
        }
    }
}

/* Sends m, runs 2 ms, returns what came back. */
static seen command(const proto_msg *m)
{
    seen s = {0};
    take(&s); /* drop what was there */
    memset(&s, 0, sizeof s);
    inject(m);
    run_ms(2);
    take(&s);
    return s;
}

/* Runs until the SweepResult (or limit_s), keeping the host alive with a
 * HeartbeatRequest every 200 ms if keep_alive; hook(t_ms) runs every 10 ms. */
static double run_sweep(seen *s, double limit_s, bool keep_alive, void (*hook)(double t_ms))
{
    double t = 0;
    while (s->results == 0 && t < limit_s * 1000) {
        if (keep_alive && fmod(t, 200) == 0) {
            proto_msg hb = hb_request();
            inject(&hb);
        }
        run_ms(10);
        t += 10;
        take(s);
        if (hook) {
            hook(t);
        }
    }
    return t / 1000;
}

static void expect_idle_and_unchanged(void)
{
    assert_int_equal(status().state, SUP_IDLE);
    assert_false(sweep_active());
    assert_false(sup_sweeping());
    assert_false(g_hw.enabled);
}

/* ---- the codec ---- */

static void test_codec_layout(void **unused)
{
    (void)unused;
    proto_msg m = sweep_msg(19800, 46200, 330, 30, 40), d;
    hal_can_frame f;
    assert_int_equal(proto_encode(&m, &f), 0);
    assert_int_equal(f.id, (NODE << 5) | 0x08);
    assert_int_equal(f.len, 8);
    static const uint8_t want_start[8] = {0x58, 0x4D, 0x78, 0xB4, 0x4A, 0x01, 30, 40};
    assert_memory_equal(f.data, want_start, 8);
    assert_int_equal(proto_decode(&f, &d), FW_OK);
    assert_memory_equal(&d.u.sweep_start, &m.u.sweep_start, sizeof m.u.sweep_start);

    proto_msg p = {.cmd = PROTO_SWEEP_POINT, .node = NODE};
    p.u.sweep_point = (proto_sweep_point){33000, 0xABCDEF, -9000, 40};
    assert_int_equal(proto_encode(&p, &f), 0);
    static const uint8_t want_point[8] = {0xE8, 0x80, 0xEF, 0xCD, 0xAB, 0xD8, 0xDC, 40};
    assert_memory_equal(f.data, want_point, 8);
    assert_int_equal(proto_decode(&f, &d), FW_OK);
    assert_int_equal(d.u.sweep_point.gain_10u, 0xABCDEF);
    assert_int_equal(d.u.sweep_point.phase_cdeg, -9000);
    p.u.sweep_point.gain_10u = 0x1000000; /* beyond 24 bits: refused, frame untouched */
    assert_int_equal(proto_encode(&p, &f), -1);

    proto_msg r = {.cmd = PROTO_SWEEP_RESULT, .node = NODE};
    r.u.sweep_result = (proto_sweep_result){2, 3, 28000, 1234, 81, -128};
    assert_int_equal(proto_encode(&r, &f), 0);
    static const uint8_t want_res[8] = {2, 3, 0x60, 0x6D, 0xD2, 0x04, 81, 0x80};
    assert_memory_equal(f.data, want_res, 8);
    assert_int_equal(proto_decode(&f, &d), FW_OK);
    assert_int_equal(d.u.sweep_result.cross_offset_dHz, -128);
    assert_int_equal(d.u.sweep_result.resonance_cHz, 28000);
    /* a SweepStart of 7 bytes */
    assert_int_equal(proto_encode(&m, &f), 0);
    f.len = 7;
    assert_int_equal(proto_decode(&f, &d), FW_BAD_LENGTH);
    printf("  SweepStart 0x08, SweepPoint 0x16, SweepResult 0x17: 8 bytes each, layouts as docs/protocol.md\n");
}

/* ---- the analysis alone ---- */

static void test_atan2_against_libm(void **unused)
{
    (void)unused;
    double worst = 0;
    for (int k = 0; k < 3600; k++) {
        double a = (k - 1800) * M_PI / 1800 + 0.0001;
        for (int s = 0; s < 3; s++) {
            double r = s == 0 ? 100 : s == 1 ? 3e6 : 5e11;
            int64_t x = llround(r * cos(a)), y = llround(r * sin(a));
            double want = atan2((double)y, (double)x) * 180 / M_PI;
            double got = sweep_atan2_cdeg(y, x) / 100.0;
            double e = fabs(remainder(got - want, 360));
            if (e > worst) {
                worst = e;
            }
        }
    }
    printf("  integer atan2: worst error %.4f deg over 10800 angles and radii 1e2..5e11\n", worst);
    assert_true(worst <= 0.011);
    assert_int_equal(sweep_atan2_cdeg(0, 0), 0);
    assert_int_equal(sweep_atan2_cdeg(0, -5), 18000);
}

/* One mode with c = a M + b K: the analysis finds its exact peak from
 * three points near it (1 / |H|^2 is quadratic in w^2). */
static void test_analysis_one_mode(void **unused)
{
    (void)unused;
    const double fn = 300.0, zeta_list[] = {0.025, 0.06, 0.12};
    for (int z = 0; z < 3; z++) {
        double zeta = zeta_list[z];
        double wn = 2 * M_PI * fn;
        double peak = fn * sqrt(1 - 2 * zeta * zeta); /* displacement peak */
        for (int off = 0; off < 4; off++) {
            sweep_point p[40];
            unsigned n = 0;
            for (double f = 240 + off * 0.77; f <= 360 && n < 40; f += 3.0) {
                double w = 2 * M_PI * f;
                double complex h = 1.0 / (wn * wn - w * w + 2 * I * zeta * wn * w); /* displacement per force */
                double complex a = -w * w * h; /* acceleration per static displacement */
                p[n].f_cHz = (uint16_t)lround(f * 100);
                p[n].gain_u = (uint32_t)lround(cabs(a) * 1e5); /* 0.1 m/s^2/V per unit */
                p[n].phase_cdeg = (int16_t)lround(carg(a) * 18000 / M_PI);
                n++;
            }
            sweep_result r;
            sweep_analyse(p, n, &r);
            assert_int_equal(r.status, SWEEP_DONE);
            /* the points are at rounded cHz: the exact peak of those */
            double e = r.resonance_cHz / 100.0 - peak;
            double cross = r.resonance_cHz / 100.0 + r.cross_offset_dHz / 10.0;
            if (off == 0) {
                printf("  one mode, zeta %.3f: peak %.3f Hz found %.2f (%+.3f %%); +90 deg crossing %.1f Hz "
                       "(natural %.1f)\n",
                       zeta, peak, r.resonance_cHz / 100.0, 100 * e / peak, cross, fn);
            }
            assert_true(fabs(e) <= 0.02);
            assert_true(fabs(cross - fn) <= 0.2 + 0.01 * fn * zeta * zeta * 10);
        }
    }
    /* a monotonic response has no peak inside: NO_PEAK, no resonance */
    sweep_point p[5];
    for (int i = 0; i < 5; i++) {
        p[i] = (sweep_point){(uint16_t)(20000 + 100 * i), (uint32_t)(100000 + 50000 * i), 17000};
    }
    sweep_result r;
    sweep_analyse(p, 5, &r);
    assert_int_equal(r.status, SWEEP_NO_PEAK);
    assert_int_equal(r.resonance_cHz, 0);
}

/* ---- on the test plants ---- */

static void sweep_plant(const char *plant_file, double *err_pct, double *secs)
{
    boot_opts(plant_file, 1, 0);
    double fn;
    double want = model_resonance_hz(plant_file ? plant_file : NOMINAL, &fn);
    run_ms(50);
    proto_msg m = sweep_msg(0, 0, 0, 0, 0);
    seen s = command(&m);
    assert_int_equal(s.rejects, 0);
    assert_int_equal(s.acks, 1);
    assert_true(sweep_active());
    double t = 0.002 + run_sweep(&s, 20, true, NULL);
    assert_int_equal(s.results, 1);
    assert_int_equal(s.result.status, SWEEP_DONE);
    assert_int_equal(s.result.points, 81);
    assert_int_equal(s.points, 81);
    /* every point as it was measured: increasing frequency, the sweep's voltage */
    for (int i = 1; i < s.points; i++) {
        assert_true(s.pt[i].freq_cHz > s.pt[i - 1].freq_cHz);
    }
    assert_int_equal(s.pt[0].voltage_500mV, 40);
    double got = s.result.resonance_cHz / 100.0;
    *err_pct = 100 * (got - want) / want;
    *secs = t;
    /* the phase's +90 deg crossing: the natural frequency, if the phase is
     * the beam's (the firmware's own delays removed) */
    assert_true(s.result.cross_offset_dHz != -128);
    double cross = got + s.result.cross_offset_dHz / 10.0;
    printf("  %-48s FRF peak %7.2f Hz, measured %7.2f Hz (%+.3f %%), peak gain %.3f m/s^2/V; "
           "+90 deg at %.1f Hz (natural %.2f Hz, %+.2f %%); sweep %.2f s\n",
           plant_file ? plant_file : NOMINAL, want, got, *err_pct, s.result.peak_gain_mg / 1000.0, cross, fn,
           100 * (cross - fn) / fn, t);
    assert_true(fabs(*err_pct) <= 0.5);
    assert_true(fabs(cross - fn) <= 0.005 * fn);
    assert_true(t <= 15.0);
    /* the drive IDLE after, outputs off, the user's state back */
    expect_idle_and_unchanged();
}

static void test_sweep_on_plants(void **unused)
{
    (void)unused;
    double worst = 0, worst_t = 0;
    for (size_t k = 0; k < sizeof PLANTS / sizeof PLANTS[0]; k++) {
        double e, t;
        sweep_plant(PLANTS[k], &e, &t);
        if (fabs(e) > worst) {
            worst = fabs(e);
        }
        if (t > worst_t) {
            worst_t = t;
        }
    }
    printf("  worst resonance error %.3f %% (limit 0.5 %%), longest sweep %.2f s (limit 15 s)\n", worst, worst_t);
}

/* ---- refusals ---- */

static void expect_refused(const proto_msg *m, fw_status why)
{
    sup_status before = status();
    seen s = command(m);
    assert_int_equal(s.rejects, 1);
    assert_int_equal(s.acks, 0);
    assert_int_equal(s.reject_cmd, m->cmd);
    assert_int_equal(s.reject_reason, why);
    sup_status after = status();
    assert_int_equal(after.state, before.state);
    assert_int_equal(after.target_voltage_dV, before.target_voltage_dV);
}

static void test_refusals(void **unused)
{
    (void)unused;
    boot();
    run_ms(50);
    /* bad fields */
    proto_msg bad[] = {
        sweep_msg(30000, 29000, 100, 0, 0), /* F0 above F1 */
        sweep_msg(5000, 30000, 100, 0, 0),  /* F0 below f_min (60 Hz) */
        sweep_msg(20000, 40000, 10, 0, 0),  /* 2001 points */
        sweep_msg(30000, 30100, 100, 0, 0), /* 2 points */
        sweep_msg(0, 0, 0, 0, 81),          /* 40.5 V, above sweep_vmax_dV (40 V) */
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        expect_refused(&bad[k], FW_OUT_OF_RANGE);
        expect_idle_and_unchanged();
    }
    /* a bad length */
    hal_can_frame f;
    proto_msg ok = sweep_msg(30000, 34000, 500, 25, 40);
    assert_int_equal(proto_encode(&ok, &f), 0);
    f.len = 6;
    assert_true(sim_can_inject(&f));
    run_ms(2);
    seen s = {0};
    take(&s);
    assert_int_equal(s.rejects, 1);
    assert_int_equal(s.reject_reason, FW_BAD_LENGTH);
    expect_idle_and_unchanged();
    printf("  refused out-of-range: F0 > F1, F0 < f_min, 2001 points, 2 points, 40.5 V; bad-length: 6 bytes\n");

    /* while running */
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_ms(300);
    assert_int_equal(status().state, SUP_RUNNING);
    expect_refused(&ok, FW_WRONG_STATE);
    assert_false(sweep_active());
    assert_int_equal(status().target_voltage_dV, 1500);
    sup_enable(false);
    run_ms(300);
    assert_int_equal(status().state, SUP_IDLE);

    /* while sweeping: the second refused, the first goes on; SetDrive and
     * Enable refused too (the sweep holds the drive) */
    s = command(&ok);
    assert_int_equal(s.acks, 1);
    run_ms(100);
    expect_refused(&ok, FW_WRONG_STATE);
    proto_msg sd = {.cmd = PROTO_SET_DRIVE, .node = NODE};
    sd.u.set_drive = (proto_set_drive){1000, 20000, 0};
    expect_refused(&sd, FW_WRONG_STATE);
    proto_msg en = enable(PROTO_RUN_START);
    expect_refused(&en, FW_WRONG_STATE);
    assert_true(sweep_active());
    s = (seen){0};
    run_sweep(&s, 5, true, NULL);
    assert_int_equal(s.result.status, SWEEP_DONE);
    expect_idle_and_unchanged();
    /* the user's setpoint is back: Enable runs 150 V / 250 Hz again */
    assert_int_equal(sup_enable(true), FW_OK);
    run_ms(300);
    assert_int_equal(status().target_voltage_dV, 1500);
    assert_int_equal(status().target_freq_cHz, 25000);
    sup_enable(false);
    run_ms(300);
    printf("  refused wrong-state: while running, while sweeping (SweepStart, SetDrive, Enable); "
           "the setpoint before the sweep back after it\n");

    /* with a fault */
    sim_set_overcurrent(5.0);
    assert_int_equal(sup_set_drive(500, 20000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_ms(5);
    assert_int_equal(status().state, SUP_FAULT);
    sim_set_overcurrent(0);
    run_ms(2);
    expect_refused(&ok, FW_FAULT_ACTIVE);
    assert_false(sweep_active());
    printf("  refused fault-active with a latched fault\n");

    /* without the sensor */
    boot_opts(NULL, 0, 0);
    run_ms(50);
    expect_refused(&ok, FW_NO_SENSOR);
    expect_idle_and_unchanged();
    printf("  refused no-sensor with sensor_mode 0\n");
}

/* ---- aborts ---- */

/* A narrow sweep over the nominal resonance (300..360 Hz, 2 Hz, 100 ms):
 * 31 points, 3.5 s. */
static proto_msg narrow(void)
{
    return sweep_msg(30000, 36000, 200, 25, 40);
}

static int abort_at_ms;
static void (*abort_action)(void);
static void abort_hook(double t_ms)
{
    if (abort_action && t_ms >= abort_at_ms) {
        abort_action();
        abort_action = NULL;
    }
}

static void do_stop(void)
{
    proto_msg m = enable(PROTO_RUN_STOP);
    inject(&m);
}

static void do_fault(void)
{
    sim_set_overcurrent(5.0);
}

static seen abort_case(void (*action)(void), bool keep_alive, const char *what, uint8_t reason)
{
    proto_msg m = narrow();
    seen s = command(&m);
    assert_int_equal(s.acks, 1);
    abort_at_ms = 1500;
    abort_action = action;
    double t = run_sweep(&s, 8, keep_alive, action ? abort_hook : NULL);
    assert_int_equal(s.results, 1);
    printf("  %-32s SweepResult status %u reason %u after %2d points, %.2f s; state %d\n", what, s.result.status,
           s.result.reason, s.result.points, t, status().state);
    assert_int_equal(s.result.status, SWEEP_ABORTED);
    assert_int_equal(s.result.reason, reason);
    assert_true(s.result.points > 3 && s.result.points < 31);
    assert_int_equal(s.points, s.result.points);
    assert_false(sweep_active());
    assert_false(sup_sweeping());
    assert_false(g_hw.enabled);
    return s;
}

static void test_aborts(void **unused)
{
    (void)unused;
    boot();
    run_ms(50);
    abort_case(do_stop, true, "Stop (Enable 0) at 1.5 s:", SWEEP_REASON_STOP);
    assert_int_equal(status().state, SUP_IDLE);

    abort_case(do_fault, true, "over-current at 1.5 s:", SWEEP_REASON_FAULT);
    assert_int_equal(status().state, SUP_FAULT);
    sim_set_overcurrent(0);
    run_ms(2);
    assert_int_equal(sup_clear_faults(), FW_OK);

    /* no keep-alive: the command timeout (1 s) ramps it down */
    abort_case(NULL, false, "host silent (timeout 1 s):", SWEEP_REASON_TIMEOUT);
    assert_int_equal(status().state, SUP_IDLE);
    assert_true(status().faults & SUP_FLAG_CMD_TIMEOUT);
    assert_int_equal(sup_clear_faults(), FW_OK);

    /* the acceleration limit: 20 m/s^2, which the nominal beam passes
     * near its resonance at 20 V (34 m/s^2) */
    assert_int_equal(cfg_set(CFG_ACCEL_MAX, 20), FW_OK);
    abort_case(NULL, true, "accel_max_m_s2 20:", SWEEP_REASON_ACCEL_LIMIT);
    assert_int_equal(status().state, SUP_IDLE);
    assert_int_equal(cfg_set(CFG_ACCEL_MAX, 400), FW_OK);

    /* the sensor at its rail: a sensor of 100 counts per m/s^2 (configured
     * so) clips at 20 m/s^2 */
    boot_opts(NULL, 1, 100.0);
    assert_int_equal(cfg_set(CFG_SENSOR_GAIN, 100000), FW_OK);
    run_ms(50);
    abort_case(NULL, true, "sensor at its rail:", SWEEP_REASON_SENSOR);
    assert_int_equal(status().state, SUP_IDLE);

    /* a dead sensor (1/1000 of its gain: its noise only) while the sensor
     * check leaves the model comparison to the sweep's end: no peak, no
     * resonance reported */
    boot_opts(NULL, 1, 0.004);
    run_ms(50);
    proto_msg m = narrow();
    seen s = command(&m);
    assert_int_equal(s.acks, 1);
    run_sweep(&s, 8, true, NULL);
    printf("  dead sensor (gain / 1000):       SweepResult status %u, resonance %.2f Hz, peak gain %.4f m/s^2/V, "
           "%u points; state %d\n",
           s.result.status, s.result.resonance_cHz / 100.0, s.result.peak_gain_mg / 1000.0, s.result.points,
           status().state);
    assert_int_equal(s.result.status, SWEEP_NO_PEAK);
    assert_int_equal(s.result.resonance_cHz, 0);
    assert_int_equal(status().state, SUP_IDLE);
}

/* ---- a tick inside the start ---- */

static uint32_t rng = 99;
static unsigned rnd(unsigned n)
{
    rng = rng * 1664525u + 1013904223u;
    return (rng >> 8) % n;
}
static unsigned hook_ticks;
static bool hook_on;
static void tick_hook(void)
{
    if (hook_on && rnd(2)) {
        hook_ticks++;
        sim_run_tick_interrupt();
    }
}

/* 400 SweepStarts from IDLE with a fault input appearing at a random
 * moment, a tick run at each interrupt-enable point of the start's path
 * with probability 1/2: never the outputs on with a fault latched, and an
 * accepted start always drives (or has since faulted). */
static void test_tick_inside_start(void **unused)
{
    (void)unused;
    boot();
    assert_int_equal(cfg_set(CFG_CMD_TIMEOUT_MS, 0), FW_OK);
    g_hw.irq_hook = tick_hook;
    unsigned accepted = 0, refused = 0;
    for (int it = 0; it < 400; it++) {
        sim_set_overcurrent(0);
        sim_run(2);
        sup_clear_faults();
        sim_run(1);
        int fault = rnd(3);
        if (fault == 1) {
            sim_set_overcurrent(1.6);
        }
        sweep_request q = {30000, 31000, 500, 5, 40};
        hook_on = true;
        fw_status r = sweep_start(&q);
        hook_on = false;
        sup_status st = status();
        bool on = g_hw.enabled;
        if (on && (st.state == SUP_FAULT || (st.faults & SUP_FAULT_LATCHING))) {
            fail_msg("iteration %d: outputs on with state %d, faults 0x%04x", it, st.state, st.faults);
        }
        if (r == FW_OK) {
            accepted++;
            assert_true(sweep_active());
            assert_true(st.state == SUP_RAMPING || st.state == SUP_RUNNING || st.state == SUP_FAULT);
        } else {
            refused++;
            assert_false(sweep_active());
            assert_false(sup_sweeping());
        }
        /* end it (Stop, or the fault) and let it finish */
        sup_enable(false);
        for (int k = 0; k < 400 && sweep_active(); k++) {
            run_ms(1);
        }
        assert_false(sweep_active());
        assert_false(sup_sweeping());
    }
    g_hw.irq_hook = NULL;
    printf("  400 SweepStarts with ticks inside (%u ticks; %u accepted, %u refused): never outputs on with a "
           "fault latched; every accepted start drives, every refused one left nothing\n",
           hook_ticks, accepted, refused);
    assert_true(hook_ticks > 200 && accepted > 50 && refused > 50);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_codec_layout),
        cmocka_unit_test(test_atan2_against_libm),
        cmocka_unit_test(test_analysis_one_mode),
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_aborts),
        cmocka_unit_test(test_tick_inside_start),
        cmocka_unit_test(test_sweep_on_plants),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
