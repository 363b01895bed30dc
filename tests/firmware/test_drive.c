/* test_drive.c - the firmware's drive on host-sim, measured on the simulated
 * feeder: THD, frequency, identical beams, phase continuity, slews,
 * independence of the bus voltage. The estimates, rejects and faults:
 * test_control.c. Each test prints the figures it asserts on. */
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

/* ---- drive -------------------------------------------------------------- */

/* The DFT of x[0..n) at bin k (n / cycles samples per cycle). */
static double dft_mag(const double *x, size_t n, double cycles_per_n)
{
    double re = 0, im = 0;
    for (size_t i = 0; i < n; i++) {
        double ph = 2 * M_PI * cycles_per_n * (double)i / (double)n;
        re += x[i] * cos(ph);
        im -= x[i] * sin(ph);
    }
    return 2 * hypot(re, im) / (double)n;
}

static double thd_at(uint32_t pwm_counts, double *fund)
{
    sim_options o;
    sim_default_options(&o);
    o.sensor = 0;
    o.pwm_counts = pwm_counts;
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);
    start(150, 250, 0);
    run_until_running(1.0);
    run_s(0.05);
    enum { PERIODS = 50 };
    size_t n = (size_t)ticks_of(PERIODS / 250.0);
    double *v = malloc(n * sizeof *v);
    assert_non_null(v);
    for (size_t i = 0; i < n; i++) {
        sim_run(1);
        sim_sample s;
        sim_sample_now(&s);
        v[i] = s.v_beam[0];
    }
    *fund = dft_mag(v, n, PERIODS);
    double h2 = 0;
    for (int k = 2; k * 250 < 20000; k++) {
        double m = dft_mag(v, n, PERIODS * k);
        h2 += m * m;
    }
    free(v);
    return sqrt(h2) / *fund;
}

static void test_drive_thd(void **unused)
{
    (void)unused;
    double fund, fund_q;
    double thd = thd_at(0, &fund);
    double thd_q = thd_at(2100, &fund_q);
    printf("  150 V at 250 Hz, 50 periods, harmonics 2..79: fundamental %.4f V, THD %.5f %% (exact duties), "
           "%.5f %% (2100-count timer)\n",
           fund, 100 * thd, 100 * thd_q);
    assert_true(fabs(fund - 150) < 0.15);
    assert_true(thd < 0.001);
    assert_true(thd_q < 0.001);
}

/* Frequency of the output: a least-squares line through its rising zero
 * crossings (each interpolated between ticks). */
static double measure_freq(double seconds, double *phase_rms_s)
{
    uint64_t n = ticks_of(seconds);
    double h = 1.0 / control()->c->tick_hz, prev = 0;
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    double *tc = malloc(sizeof(double) * (size_t)(seconds * 400 + 10));
    assert_non_null(tc);
    size_t m = 0;
    for (uint64_t k = 0; k < n; k++) {
        sim_run(1);
        sim_sample s;
        sim_sample_now(&s);
        double v = s.v_beam[0];
        if (k > 0 && prev < 0 && v >= 0) {
            tc[m++] = sim_time() - h * v / (v - prev);
        }
        prev = v;
    }
    for (size_t i = 0; i < m; i++) {
        sx += (double)i;
        sy += tc[i];
        sxx += (double)i * (double)i;
        sxy += (double)i * tc[i];
    }
    double period = ((double)m * sxy - sx * sy) / ((double)m * sxx - sx * sx);
    double t0 = (sy - period * sx) / (double)m, r2 = 0;
    for (size_t i = 0; i < m; i++) {
        double r = tc[i] - (t0 + period * (double)i);
        r2 += r * r;
    }
    *phase_rms_s = sqrt(r2 / (double)m);
    free(tc);
    return 1.0 / period;
}

static void test_drive_frequency(void **unused)
{
    (void)unused;
    static const struct {
        uint32_t tick_hz;
        double f;
    } cases[] = {{40000, 250.00}, {40000, 123.45}, {40000, 60.01}, {20000, 299.99}, {50000, 187.77}, {25000, 250.03}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        boot(NULL, 0, cases[i].tick_hz, 1);
        start(100, cases[i].f, 0);
        run_until_running(1.0);
        double jitter;
        double f = measure_freq(1.0, &jitter);
        printf("  tick %5u Hz: set %7.2f Hz, measured %10.5f Hz (error %+.5f Hz), zero-crossing jitter %.3f us\n",
               cases[i].tick_hz, cases[i].f, f, f - cases[i].f, jitter * 1e6);
        assert_true(fabs(f - cases[i].f) < 0.01);
    }
}

/* Both beams from one sample; identical through ramps, changes, stops. */
static void test_beams_identical(void **unused)
{
    (void)unused;
    sim_options o;
    sim_default_options(&o);
    o.pwm_counts = 2100;
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);
    start(200, 240, 100);
    double rms = 0;
    uint64_t n = 0;
    for (int step = 0; step < 4; step++) {
        if (step == 1) {
            assert_int_equal(sup_set_drive(120, 21000, 0), FW_OK);
        }
        if (step == 2) {
            assert_int_equal(sup_set_drive(2300, 30000, 50), FW_OK);
        }
        if (step == 3) {
            assert_int_equal(sup_enable(false), FW_OK);
        }
        for (uint64_t k = 0; k < ticks_of(0.3); k++) {
            sim_run(1);
            sim_sample s;
            sim_sample_now(&s);
            rms += s.v_beam[0] * s.v_beam[0];
            n++;
            assert_true(s.v_beam[0] == s.v_beam[1]);
        }
    }
    sim_figures f;
    sim_figures_over(0.1, &f);
    printf("  1.2 s of ramps, changes and a stop (rms %.1f V): largest difference between the beams %.3g V\n",
           sqrt(rms / (double)n), f.max_beam_diff);
    assert_true(f.max_beam_diff == 0.0);
}

/* A frequency change moves only the increment: the phase advances by the
 * increment every tick, and the output never jumps by more than the
 * sinusoid's own slope allows. */
static void test_phase_continuity(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    start(200, 200, 0);
    run_until_running(1.0);
    assert_int_equal(sup_set_drive(2000, 26000, 0), FW_OK); /* 200 -> 260 Hz at the slew limit */
    const drive_state *d = &control()->drive;
    uint32_t phase = d->phase, inc = d->inc;
    double prev_v = NAN, worst_ratio = 0;
    uint32_t inc_first = inc, max_dinc = 0;
    for (uint64_t k = 0; k < ticks_of(0.5); k++) {
        sim_run(1);
        /* the phase moved by this tick's increment, which moved by at most a step */
        assert_true(d->phase - phase == d->inc);
        uint32_t dinc = d->inc > inc ? d->inc - inc : inc - d->inc;
        max_dinc = dinc > max_dinc ? dinc : max_dinc;
        assert_true(dinc <= d->inc_step);
        phase = d->phase;
        inc = d->inc;
        sim_sample s;
        sim_sample_now(&s);
        if (!isnan(prev_v)) {
            double f = (double)d->inc * control()->c->tick_hz / 4294967296.0;
            double slope = 2 * M_PI * f * 200.0 / control()->c->tick_hz; /* V per tick at most */
            worst_ratio = fmax(worst_ratio, fabs(s.v_cmd - prev_v) / slope);
        }
        prev_v = s.v_cmd;
    }
    sup_status st;
    sup_get_status(&st);
    printf("  200 -> 260 Hz: increment %u -> %u, largest change per tick %u; largest output step %.4f of the "
           "sinusoid's slope; now %.2f Hz\n",
           inc_first, inc, max_dinc, worst_ratio, st.freq_cHz / 100.0);
    assert_int_equal(st.freq_cHz, 26000);
    assert_true(worst_ratio < 1.001);
}

/* Amplitude and frequency ramp at their slew limits, and a longer ramp_ms
 * stretches them. */
static void test_ramps_within_slew(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    assert_int_equal(cfg_set(CFG_SLEW_V_PER_S, 500), FW_OK);
    assert_int_equal(cfg_set(CFG_SLEW_HZ_PER_S, 100), FW_OK);
    start(200, 200, 0);
    const drive_state *d = &control()->drive;
    double tick = 1.0 / control()->c->tick_hz;
    double amp_per_tick = 500.0 * tick, hz_per_tick = 100.0 * tick;
    double v_prev = 0, f_prev = 200, worst_v = 0, worst_f = 0;
    double t_up = -1, t_f = -1, t_long = -1;
    double t0 = sim_time();
    for (uint64_t k = 0; k < ticks_of(2.6); k++) {
        if (k == ticks_of(0.6)) {
            assert_int_equal(sup_set_drive(2000, 25000, 0), FW_OK); /* +50 Hz at 100 Hz/s: 0.5 s */
        }
        if (k == ticks_of(1.3)) {
            assert_int_equal(sup_set_drive(1000, 25000, 1000), FW_OK); /* -100 V over 1 s (slew allows 0.2 s) */
        }
        sim_run(1);
        double v = d->amp / 1024.0 / 1000.0;
        double f = (double)d->inc * control()->c->tick_hz / 4294967296.0;
        worst_v = fmax(worst_v, fabs(v - v_prev) / amp_per_tick);
        worst_f = fmax(worst_f, fabs(f - f_prev) / hz_per_tick);
        if (t_up < 0 && v >= 200) {
            t_up = sim_time() - t0;
        }
        if (t_f < 0 && f >= 250 - 1e-6) {
            t_f = sim_time() - t0 - 0.6;
        }
        if (k > ticks_of(1.3) && t_long < 0 && v <= 100) {
            t_long = sim_time() - t0 - 1.3;
        }
        v_prev = v;
        f_prev = f;
    }
    printf("  500 V/s, 100 Hz/s: 0 -> 200 V in %.4f s (0.4), 200 -> 250 Hz in %.4f s (0.5), 200 -> 100 V with "
           "ramp 1000 ms in %.4f s; steepest steps %.4f and %.4f of the limits\n",
           t_up, t_f, t_long, worst_v, worst_f);
    assert_true(worst_v <= 1.0 + 1e-9 && worst_f <= 1.0 + 1e-6);
    assert_true(fabs(t_up - 0.4) < 0.001 && fabs(t_f - 0.5) < 0.002 && fabs(t_long - 1.0) < 0.002);
}

/* The output amplitude does not follow the bus: 15 % sag (still within
 * the bus window) leaves it within 0.2 %. */
static void test_bus_sag_compensated(void **unused)
{
    (void)unused;
    boot(NULL, 0, 40000, 1);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 2000), FW_OK); /* Vmax may not exceed the bus minimum */
    assert_int_equal(cfg_set(CFG_VBUS_MIN_DV, 2200), FW_OK);
    start(150, 250, 0);
    run_until_running(1.0);
    run_s(0.1);
    double a[2];
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            sim_set_bus_sag(0.15);
            run_s(0.05);
        }
        double mx = 0;
        for (uint64_t k = 0; k < ticks_of(0.02); k++) {
            sim_run(1);
            sim_sample s;
            sim_sample_now(&s);
            mx = fmax(mx, fabs(s.v_beam[0]));
        }
        a[pass] = mx;
    }
    sup_status st;
    sup_get_status(&st);
    printf("  bus 300 V -> 255 V: output peak %.3f V -> %.3f V (%+.4f %%)\n", a[0], a[1], 100 * rel(a[1], a[0]));
    assert_int_equal(st.state, SUP_RUNNING);
    assert_true(fabs(rel(a[1], a[0])) < 0.002);
    assert_true(fabs(a[0] - 150) < 0.3);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_drive_thd),         cmocka_unit_test(test_drive_frequency),
        cmocka_unit_test(test_beams_identical),   cmocka_unit_test(test_phase_continuity),
        cmocka_unit_test(test_ramps_within_slew), cmocka_unit_test(test_bus_sag_compensated),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
