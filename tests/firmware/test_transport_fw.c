/* test_transport_fw.c - the firmware's transport estimator
 * (firmware/tick/transport.c):
 *  - its frequency factors (transport_set_frequency) over the whole
 *    configurable range, 1..500 Hz: f_ref / f in Q8.24 holds only down to
 *    f_ref / 128 (3.9 Hz); below, it used to wrap (and 1 / w, computed from
 *    it, with it), which Frama-C EVA found; and the speed's own format
 *    needs it below 45.8 (10.9 Hz);
 *  - the part, event by event (transport_part_tick), on an exact sinusoid
 *    fed as the observer would give it: separation, first landing and rest
 *    against the model's event-exact engine (model/transport.h), the
 *    carried horizontal velocity against the closed form; a bounce kept
 *    where it is stable and lost where it does not exist; the state within
 *    its bounds for any input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "firmware/tick/coeffs.h"
#include "firmware/tick/transport.h"
#include "model/transport.h"

static void check_at(uint32_t f_cHz)
{
    const fw_coeffs *c = &fw_coeffs_default;
    transport_state t;
    transport_init(&t, c, (uint32_t)c->f_ref_cHz);
    transport_set_frequency(&t, c, f_cHz);
    double f = f_cHz / 100.0, f_ref = c->f_ref_cHz / 100.0;
    /* 1 / w in Q0.31 within 1e-5 relative (near 500 Hz it is 1e6 LSB) */
    double inv_w = t.inv_w_q31 / 2147483648.0, want = 1.0 / (2 * M_PI * f);
    if (fabs(inv_w - want) > 1e-5 * want) {
        print_error("f %.2f Hz: 1/w %.9g s, want %.9g s\n", f, inv_w, want);
        fail();
    }
    /* f_ref / f: exact (to 2^-24) where Q8.24 holds it, else saturated,
     * never negative */
    double u = t.inv_u_q24 / 16777216.0, want_u = f_ref / f;
    assert_true(t.inv_u_q24 > 0);
    double u_max = t.inv_u_max_q24 / 16777216.0;
    assert_true(u_max > 32.0 && u_max < 64.0);
    if (want_u < u_max) {
        assert_true(fabs(u - want_u) <= 1.0 / 16777216.0 + 1e-12 * want_u);
    } else {
        assert_int_equal(t.inv_u_q24, t.inv_u_max_q24);
    }
    /* Gamma^2's factor: kw_ref (f / f_ref)^4, never negative */
    assert_true(t.kw_q24 >= 0);
}

static void test_low_frequencies(void **unused)
{
    (void)unused;
    /* 1 Hz (the configuration's fmin_cHz minimum) up to 5 Hz, every 0.01 Hz */
    for (uint32_t f = 100; f <= 500; f++) {
        check_at(f);
    }
}

static void test_whole_range(void **unused)
{
    (void)unused;
    for (uint32_t f = 100; f <= 50000; f += 7) {
        check_at(f);
    }
    check_at(50000);
    /* above f_ref (no configuration gets there, but the function takes
     * any value): Gamma's factor (f / f_ref)^4 left Q2.30 from 1.19 f_ref */
    for (uint32_t f = 50000; f <= 200000; f += 1000) {
        check_at(f);
    }
}

/* The speed v = v_ref * Phi * (f_ref / f) (Q8 um/s) over the whole Phi
 * table at low frequencies: with f_ref / f saturated only at Q8.24's 128,
 * v_ref * Phi_max * 128 passed 2^31 and the speed came out negative. */
static void test_speed_fits_at_low_frequencies(void **unused)
{
    (void)unused;
    const fw_coeffs *c = &fw_coeffs_default;
    const uint32_t fs[] = {100, 300, 546, 1000, 25000, 50000};
    for (unsigned k = 0; k < sizeof fs / sizeof fs[0]; k++) {
        transport_state t;
        transport_init(&t, c, fs[k]);
        for (int32_t g2 = 65536; g2 < c->gamma2_max_q16 + 4096; g2 += 97) {
            t.gamma2_q16 = g2;
            t.speed_q8 = 0;
            t.distance_acc = 0;
            transport_speed_tick(&t, c);
            int64_t v_q8 = t.distance_acc / TRANSPORT_SPEED_EVERY;
            if (v_q8 < 0) {
                print_error("f %.2f Hz, Gamma^2 %.4f: speed %lld (Q8 um/s) negative\n", fs[k] / 100.0, g2 / 65536.0,
                            (long long)v_q8);
                fail();
            }
        }
    }
}

/* ---- the part, event by event ------------------------------------------ */

/* A platform moving A sin(w t) along the beam normal, tick by tick, in the
 * observer's units: y (LSB_Y = 2^-38 m), ydot (m/s * 2^21), accel
 * (LSB_A = 2^-12 m/s^2). */
typedef struct {
    double A, w, h; /* m, rad/s, s */
    const fw_coeffs *c;
    double sin_a, cos_a, g;
} sine_platform;

static sine_platform platform(const fw_coeffs *c, double gamma, double f)
{
    sine_platform p;
    p.c = c;
    p.sin_a = c->sin_alpha_q30 / 1073741824.0;
    p.cos_a = sqrt(1 - p.sin_a * p.sin_a);
    p.g = c->g_lsb_a / 4096.0;
    p.w = 2 * M_PI * f;
    p.A = gamma * p.g / (p.w * p.w * p.sin_a);
    p.h = 1.0 / c->tick_hz;
    return p;
}

static void tick_at(transport_state *t, const sine_platform *p, long k)
{
    double th = p->w * p->h * (double)k;
    int32_t y = (int32_t)lround(p->A * sin(th) * 274877906944.0);            /* 2^38 */
    int32_t ydot = (int32_t)lround(p->A * p->w * cos(th) * 2097152.0);       /* 2^21 */
    int32_t accel = (int32_t)lround(-p->A * p->w * p->w * sin(th) * 4096.0); /* 2^12 */
    /* a drive cycle begins where the phase wraps */
    double cyc = p->w * p->h * (double)k / (2 * M_PI);
    bool wrap = floor(cyc) != floor(cyc - p->w * p->h / (2 * M_PI));
    transport_part_tick(t, p->c, y, ydot, accel, wrap);
}

/* The paper's part (e = 0.3) at Gamma = 1.098 (150 V / 250 Hz): one
 * separation, landing and rest a cycle, at the model's instants within a
 * tick; the carried velocity that of the separation; never a bounce. */
static void test_part_once_per_cycle(void **unused)
{
    (void)unused;
    const fw_coeffs *c = &fw_coeffs_default;
    const double gamma = 1.098, f = 250;
    sine_platform p = platform(c, gamma, f);
    transport_result r;
    transport_steady(p.A, f, asin(p.sin_a), c->restitution_q15 / 32768.0, p.g, &r);
    assert_true(r.settled && r.period_cycles == 1);
    transport_state t;
    transport_init(&t, c, 25000);
    long ticks_per_cycle = lround(c->tick_hz / f), seps = 0, rests = 0;
    double vh_want = p.cos_a * p.A * p.w * cos(asin(1 / gamma)) * 1e3; /* mm/s */
    double worst_sep = 0, worst_land = 0, worst_vh = 0, worst_rest = 0;
    transport_stage prev = t.stage;
    long sep_tick = -1;
    for (long k = 0; k < 100 * ticks_per_cycle; k++) {
        tick_at(&t, &p, k);
        double tk = (double)k * p.h, in_cycle = fmod(tk, 1 / f);
        if (prev == TRANSPORT_STICK && t.stage != TRANSPORT_STICK) {
            seps++;
            sep_tick = k;
            /* detected at the first tick past the separation */
            double late = in_cycle - r.t_separation;
            assert_true(late >= 0 && late < p.h + 1e-9);
            worst_sep = fmax(worst_sep, late);
            worst_vh = fmax(worst_vh, fabs(t.vh_q8 / 256e3 - vh_want));
        }
        if (prev == TRANSPORT_FLIGHT && t.stage != TRANSPORT_FLIGHT && sep_tick >= 0) {
            worst_land = fmax(worst_land, fabs(in_cycle - r.t_first_impact));
        }
        if (prev != TRANSPORT_STICK && t.stage == TRANSPORT_STICK) {
            rests++;
            /* the rebound tail cut at two ticks: up to 2 / (1 - e) ticks early */
            worst_rest = fmax(worst_rest, r.t_rest - in_cycle);
        }
        assert_false(transport_bouncing(&t));
        prev = t.stage;
    }
    printf("  Gamma 1.098, e 0.3: %ld separations, %ld rests in 100 cycles; separation up to %.2f ticks late, "
           "first landing within %.2f ticks, rest up to %.2f ticks early; carried %.4f mm/s (exact %.4f, "
           "worst %+.4f)\n",
           seps, rests, worst_sep / p.h, worst_land / p.h, worst_rest / p.h, t.vh_q8 / 256e3, vh_want, worst_vh);
    assert_int_equal(seps, 100);
    assert_int_equal(rests, 100);
    assert_true(worst_land < 1.0 * p.h);
    assert_true(worst_rest < 2.0 / (1 - 0.3) * p.h + p.h && worst_rest > -p.h);
    assert_true(worst_vh < 0.05); /* mm/s: the separation's instant within the tick (6 %) */
}

/* A bouncy part (e = 0.6) at Gamma = 1.0, below lift-off, started on the
 * period-1 bounce (the closed form, model/follow.h): it keeps bouncing,
 * once a cycle at the orbit's phase, and the estimate is the speed it
 * carries; at Gamma = 0.7 (below the orbit's existence, 0.785) the same
 * start dies out to rest, and the estimate is the table's (0). */
static void run_bounce(double gamma, long cycles, transport_state *t, long *impacts, double *phase_err)
{
    static fw_coeffs c;
    c = fw_coeffs_default;
    c.restitution_q15 = (int32_t)lround(0.6 * 32768);
    const double f = 250, e = c.restitution_q15 / 32768.0;
    sine_platform p = platform(&c, gamma, f);
    transport_init(t, &c, 25000);
    /* launched at the orbit's impact phase theta (cos theta = pi (1 - e) /
     * ((1 + e) Gamma)) with v+ = g T / 2, at the tick nearest it */
    double th = acos(fmin(1.0, M_PI * (1 - e) / ((1 + e) * fmax(gamma, 0.786))));
    long k0 = lround(th / (p.w * p.h));
    double vplus = p.g / f / 2;
    double thk = p.w * p.h * (double)k0;
    t->stage = TRANSPORT_IMPACT;
    t->z_launch = (int32_t)lround(p.A * sin(thk) * p.sin_a * 68719476736.0); /* LSB_Z = 2^-36 m */
    t->rise_q4 = 0;
    t->v_q8 = (int32_t)lround(vplus * p.h * 17592186044416.0); /* Q8 LSB_Z per tick: 2^44 */
    t->vh_q8 = 25 * 256000;                                    /* 25 mm/s carried */
    t->air_cycles = 0;
    *impacts = 0;
    *phase_err = 0;
    long ticks_per_cycle = lround(c.tick_hz / f);
    for (long k = k0 + 1; k < k0 + cycles * ticks_per_cycle; k++) {
        transport_stage before = t->stage;
        int32_t v_before = t->v_q8;
        tick_at(t, &p, k);
        if (t->stage == TRANSPORT_STICK) {
            return;
        }
        /* an impact turns the part's vertical velocity upwards */
        if (before != TRANSPORT_STICK && t->v_q8 > v_before + 1000) {
            (*impacts)++;
            double ph = fmod(p.w * p.h * (double)k, 2 * M_PI);
            if (k > k0 + 50 * ticks_per_cycle) {
                *phase_err = fmax(*phase_err, fabs(remainder(ph - th, 2 * M_PI)));
            }
        }
        /* the gamma and speed slots, as control.c runs them */
        if ((k & 3) == 1) {
            double thy = p.w * p.h * (double)k;
            transport_gamma_tick(t, (int32_t)lround(p.A * sin(thy) * 274877906944.0),
                                 (int32_t)lround(p.A * p.w * cos(thy) * 2097152.0));
        }
        if ((k & 3) == 2) {
            transport_speed_tick(t, &c);
        }
    }
}

static void test_part_keeps_a_bounce(void **unused)
{
    (void)unused;
    transport_state t;
    long impacts;
    double phase_err;
    run_bounce(1.0, 400, &t, &impacts, &phase_err);
    printf("  Gamma 1.0, e 0.6, from the period-1 bounce: %s after 400 cycles, %ld impacts, phase within %.3f rad "
           "of the orbit's; estimate %.3f mm/s (carried 25.000)\n",
           t.stage == TRANSPORT_STICK ? "at rest" : "bouncing", impacts, phase_err, t.speed_q8 / 256e3);
    assert_true(t.stage != TRANSPORT_STICK);
    assert_true(transport_bouncing(&t));
    assert_true(impacts >= 395 && impacts <= 400); /* once a cycle */
    assert_true(phase_err < 0.05);                 /* 2 ticks of 160 */
    assert_true(fabs(t.speed_q8 / 256e3 - 25.0) < 0.01);
    assert_true(fabs(t.speed_table_q8 / 256e3) < 0.01); /* the table: no lift-off at Gamma 1 */

    run_bounce(0.7, 400, &t, &impacts, &phase_err);
    printf("  Gamma 0.7 (below the bounce's 0.785), the same start: %s after %ld impacts\n",
           t.stage == TRANSPORT_STICK ? "at rest" : "bouncing", impacts);
    assert_true(t.stage == TRANSPORT_STICK);
    assert_false(transport_bouncing(&t));
    assert_true(impacts < 50);
}

/* Any input the observer's invariant allows, and beyond: the state stays
 * within its bounds (the part lands where it would leave them). */
static void test_part_bounds_any_input(void **unused)
{
    (void)unused;
    const fw_coeffs *c = &fw_coeffs_default;
    transport_state t;
    transport_init(&t, c, 25000);
    uint64_t rng = 88172645463325252ull;
    long air = 0;
    for (long k = 0; k < 2000000; k++) {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        int32_t y = (int32_t)(rng & 0x7FFFFFFF) - (1 << 30);
        int32_t ydot = (int32_t)((rng >> 31) & 0x3FFFFF) - (1 << 21);
        int32_t accel = (int32_t)((rng >> 8) & 0x3FFFFFFF) - (1 << 29);
        if (k & 1) { /* and a smooth, violent platform half the time */
            double th = (double)k * 0.05;
            y = (int32_t)(2e8 * sin(th));
            ydot = (int32_t)(1.9e6 * cos(th));
            accel = (int32_t)(-5e8 * sin(th));
        }
        transport_part_tick(&t, c, y, ydot, accel, (k % 800) == 0);
        air += t.stage != TRANSPORT_STICK;
        assert_true(t.rise_q4 >= -TRANSPORT_RISE_MAX && t.rise_q4 <= TRANSPORT_RISE_MAX);
        assert_true(t.v_q8 >= -TRANSPORT_VEL_MAX && t.v_q8 <= TRANSPORT_VEL_MAX);
        assert_true(t.vh_q8 >= -TRANSPORT_VH_MAX && t.vh_q8 <= TRANSPORT_VH_MAX);
        assert_true(t.air_cycles <= 255u);
    }
    assert_true(air > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_low_frequencies),
        cmocka_unit_test(test_whole_range),
        cmocka_unit_test(test_speed_fits_at_low_frequencies),
        cmocka_unit_test(test_part_once_per_cycle),
        cmocka_unit_test(test_part_keeps_a_bounce),
        cmocka_unit_test(test_part_bounds_any_input),
    };
    return cmocka_run_group_tests_name("transport_fw", tests, NULL, NULL);
}
