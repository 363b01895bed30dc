/* test_bounds.c - the run-time check behind Frama-C EVA's remaining
 * alarms (tests/analysis/eva-alarms.txt): the ACSL state invariants of the
 * tick path (observer.h observer_tick / observer_lockin, drive.h
 * drive_tick, transport.h) hold, with a margin, in the worst cases
 * host-sim reaches: Vmax (300 V) near the resonance guard with and
 * without the sensor, sensor faults injected there (flat, rail, gain x1.4,
 * noise), and a plant 30 % heavier than the model at its own resonance
 * with the motion limit acting. Every tick's state is checked; the
 * largest magnitudes seen are printed against the ACSL bounds. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/tick/observer.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"

#define NOMINAL "model/params/chao2007.ini"
#define HEAVIER "tests/params/plant-heavier-30pct.ini"

/* the ACSL bounds (keep in step with the headers) */
#define B_X      (1L << 28)         /* observer x[i][*] */
#define B_CX     (1L << 26)         /* observer cx */
#define B_U      (1L << 23)         /* u_now, u_prev */
#define B_INNO   (1L << 27)         /* sensor_check_noise_tick's residual */
#define B_LOCKIN (1L << 29)         /* dm */
#define B_DU     (2013265920L)      /* du: 2^31 - 2^27 */
#define B_AMP    (469762048L)       /* 2^29 - 2^26: 458 V */
#define AMP_300V (300000L * 1024)   /* the largest amp supervisor.c programs (vmax_dV <= 3000) */
#define B_VEL    TRANSPORT_VEL_MAX  /* the part's vertical velocity */
#define B_RISE   TRANSPORT_RISE_MAX /* its height over the launch point */
#define B_VH     TRANSPORT_VH_MAX   /* the horizontal velocity it carries */
#define B_ZL     (1L << 28)         /* z_launch, a platform height */
#define B_KP     (1L << 29)         /* k_prev, g + z'' */
#define B_SPEED  (1L << 30)
#define MARGIN   4 /* the largest value seen must stay below bound / MARGIN */

typedef struct {
    long x, cx, u, inno, lockin, du, amp, vel, rise, vh, zl, kp, speed, y, ydot;
} maxima;

static long mag(long v)
{
    return v < 0 ? -v : v;
}

static void upd(long *m, long v)
{
    if (mag(v) > *m) {
        *m = mag(v);
    }
}

static void sample(maxima *m)
{
    const control_ctx *c = control();
    const observer_state *o = &c->obs;
    for (int i = 0; i < FW_MAX_MODES; i++) {
        for (int j = 0; j < 2; j++) {
            upd(&m->x, o->x[i][j]);
        }
    }
    upd(&m->cx, o->cx);
    upd(&m->y, o->y);
    upd(&m->ydot, o->ydot);
    upd(&m->u, o->u_now);
    upd(&m->u, o->u_prev);
    upd(&m->inno, o->innovation);
    for (int s = 0; s < 2; s++) {
        upd(&m->lockin, o->dm[s][0]);
        upd(&m->lockin, o->dm[s][1]);
        upd(&m->du, o->du[s]);
        assert_true(o->du[s] >= 0);
    }
    upd(&m->amp, c->drive.amp);
    upd(&m->amp, c->drive.amp_target);
    assert_true(c->drive.amp >= 0 && c->drive.amp_target >= 0 && c->drive.amp_step >= 0);
    assert_true(o->demod_shift >= OBSERVER_DEMOD_SHIFT_MIN && o->demod_shift <= OBSERVER_DEMOD_SHIFT_MAX);
    /* the part's state: within its bounds by code (a part beyond them lands) */
    upd(&m->vel, c->est.v_q8);
    upd(&m->rise, c->est.rise_q4);
    upd(&m->vh, c->est.vh_q8);
    upd(&m->zl, c->est.z_launch);
    upd(&m->kp, c->est.k_prev);
    assert_true(c->est.air_cycles <= 255u);
    assert_true(mag(c->est.v_q8) <= B_VEL && mag(c->est.rise_q4) <= B_RISE && mag(c->est.vh_q8) <= B_VH);
    upd(&m->speed, c->est.speed_q8);
    upd(&m->speed, c->est.speed_table_q8);
}

static void boot(const char *plant_params, int sensor)
{
    sim_options o;
    sim_default_options(&o);
    o.params = NOMINAL;
    o.plant_params = plant_params;
    o.sensor = sensor;
    o.plant.bus_V = 320; /* a bus above the largest Vmax (300 V) */
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
    /* Vmax at its row's largest, 300 V (it may not exceed the bus's lower limit) */
    assert_int_equal(cfg_set(CFG_VBUS_MAX_DV, 3300), FW_OK);
    assert_int_equal(cfg_set(CFG_VBUS_MIN_DV, 3000), FW_OK);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 3000), FW_OK);
    assert_int_equal(cfg_set(CFG_FMAX_CHZ, 31340), FW_OK); /* up to the guard, 313.5 Hz */
}

static void run(maxima *m, double volts, double hz, double seconds, const char *inject, double arg)
{
    assert_int_equal(sup_set_drive((uint32_t)(volts * 10 + 0.5), (uint32_t)(hz * 100 + 0.5), 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    uint32_t n = (uint32_t)(seconds * control()->c->tick_hz);
    for (uint32_t k = 0; k < n; k++) {
        if (inject && k == n / 3) {
            assert_int_equal(sim_inject_sensor(inject, arg != 0, &arg), 0);
        }
        sim_run(1);
        sample(m);
    }
}

static void check(const char *what, const maxima *m)
{
    printf("  %-44s |x| %9ld (2^28 %ld) |cx| %9ld (2^26) |u| %8ld (2^23) |resid| %9ld (2^27)\n"
           "  %-44s |dm| %10ld (2^29) du %10ld (%ld) amp %9ld (%ld) |v| %8ld (2^28) |speed| %9ld (2^30)\n",
           what, m->x, B_X, m->cx, m->u, m->inno, "", m->lockin, m->du, B_DU, m->amp, B_AMP, m->vel, m->speed);
    printf("  %-44s |y| %9ld |ydot| %8ld (transport.h: below 2^21)\n", "", m->y, m->ydot);
    printf("  %-44s part: |rise| %9ld (2^30) |vh| %9ld (2^30) |z_launch| %9ld (2^28) |k_prev| %9ld (2^29)\n", "",
           m->rise, m->vh, m->zl, m->kp);
    assert_true(m->x < B_X / MARGIN);
    assert_true(m->ydot < (1L << 21) / MARGIN);
    assert_true(m->cx < B_CX / MARGIN);
    assert_true(m->u < B_U / MARGIN);
    assert_true(m->inno < B_INNO / MARGIN);
    assert_true(m->lockin < B_LOCKIN / MARGIN);
    /* amp and du follow the command, not the plant: bounded by construction
     * (300 V at most), 65 % and 61 % of their bounds */
    assert_true(m->amp <= AMP_300V && AMP_300V < B_AMP);
    assert_true(m->du <= 4 * AMP_300V && 4 * AMP_300V < B_DU);
    /* the part's state is held within its bounds by the code (a part that
     * would leave them lands; sample() checks every tick): at 300 V near
     * the guard it flies up to 0.64 mm over its launch point, of 0.98 mm.
     * The bounds EVA takes from the observer hold with the margin. */
    assert_true(m->vel <= B_VEL && m->rise <= B_RISE && m->vh <= B_VH);
    assert_true(m->zl < B_ZL / MARGIN);
    assert_true(m->kp < B_KP / MARGIN);
    assert_true(m->speed < B_SPEED / MARGIN);
}

static void test_vmax_near_guard(void **unused)
{
    (void)unused;
    for (int sensor = 1; sensor >= 0; sensor--) {
        maxima m = {0};
        boot(NULL, sensor);
        run(&m, 300, 313.4, 1.0, NULL, 0);
        check(sensor ? "nominal, 300 V / 313.4 Hz, sensor" : "nominal, 300 V / 313.4 Hz, no sensor", &m);
    }
}

static void test_sensor_faults(void **unused)
{
    (void)unused;
    static const struct {
        const char *kind;
        double arg;
    } F[] = {{"flat", 0}, {"rail", 0}, {"stuck", 0}, {"gain", 1.4}, {"noise", 50}};
    for (size_t i = 0; i < sizeof F / sizeof F[0]; i++) {
        maxima m = {0};
        boot(NULL, 1);
        run(&m, 300, 313.4, 0.6, F[i].kind, F[i].arg);
        char what[64];
        snprintf(what, sizeof what, "300 V / 313.4 Hz, sensor %s %g", F[i].kind, F[i].arg);
        check(what, &m);
    }
}

/* The configuration's extreme: the resonance guard at its row's largest
 * (0.99 of the resonance, 326.7 Hz), the motion limit at its largest
 * (500 um, 5000 m/s^2), 300 V just below the guard. */
static void test_guard_at_its_limit(void **unused)
{
    (void)unused;
    for (int sensor = 1; sensor >= 0; sensor--) {
        maxima m = {0};
        boot(NULL, sensor);
        assert_int_equal(cfg_set(CFG_RES_GUARD_PERMILLE, 990), FW_OK);
        assert_int_equal(cfg_set(CFG_FMAX_CHZ, 50000), FW_OK);
        assert_int_equal(cfg_set(CFG_AMP_MAX_CUM, 50000), FW_OK);
        assert_int_equal(cfg_set(CFG_ACCEL_MAX, 5000), FW_OK);
        run(&m, 300, 326.6, 1.5, NULL, 0);
        check(sensor ? "guard 0.99, 300 V / 326.6 Hz, sensor" : "guard 0.99, 300 V / 326.6 Hz, no sensor", &m);
    }
}

static void test_heavier_plant(void **unused)
{
    (void)unused;
    maxima m = {0};
    boot(HEAVIER, 1);
    run(&m, 300, 293.6, 1.0, NULL, 0);
    check("30 % heavier, 300 V / 293.6 Hz, motion limit", &m);
}

int main(void)
{
    setvbuf(stdout, NULL, _IONBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vmax_near_guard),
        cmocka_unit_test(test_sensor_faults),
        cmocka_unit_test(test_guard_at_its_limit),
        cmocka_unit_test(test_heavier_plant),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
