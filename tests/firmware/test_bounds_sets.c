/* test_bounds_sets.c - the proof for every set the check accepts, not
 * the built-in one: at least 1000 random coefficient sets, drawn at the
 * edges of coeff_bounds.h and accepted by coeff_blob_check, each run by
 * the firmware on host-sim at a worst operating point (300 V, the largest
 * Vmax, just below the resonance guard at its default and at its largest,
 * with and without the sensor). Built with UBSan (signed overflow and
 * every other undefined behaviour abort: -fno-sanitize-recover), and every
 * tick's state is checked against its stated bound (observer.h,
 * transport.h: the ACSL invariants of tests/analysis/eva-alarms.txt).
 *
 * A draw keeps the mode frequencies, the update matrices and the
 * resonance (the plant's physics: host-sim's plant is the nominal one)
 * and moves every other field the tick reads: b to the largest the gain
 * check allows (or any below), the Kalman gains lp lq anywhere in their
 * range (the corrected-loop check decides), kq, kd, cl, the response
 * table, the geometry, g, e, kw, v_ref, Gamma's range and the index
 * scale at its edge, the speed table anywhere below 128. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/supervisor.h"
#include "firmware/base/bytes.h"
#include "firmware/base/crc32.h"
#include "firmware/store/coeff_blob.h"
#include "firmware/store/coeff_bounds.h"
#include "firmware/store/coeff_loop.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/tick/observer.h"
#include "host-sim/plant/sim.h"

#define SETS  1000
#define TICKS 4000 /* 0.1 s at 40 kHz: the first mode settles in 8 ms */

/* the stated bounds (observer.h, transport.h; test_bounds.c's) */
#define B_X      (1L << 28)
#define B_CX     (1L << 26)
#define B_U      (1L << 23)
#define B_INNO   (1L << 27)
#define B_LOCKIN (1L << 29)
#define B_DU     2013265920L
#define B_YDOT   (1L << 23) /* transport.h: COEFF_YDOT_ABS_MAX */
#define B_SPEED  (1L << 30)
#define B_ZL     (1L << 28)
#define B_KP     (1L << 29)

static uint64_t rng = 0x9E3779B97F4A7C15u;

static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

/* uniform in [lo, hi], or one of the two edges (a quarter of the draws each) */
static int64_t draw(int64_t lo, int64_t hi)
{
    uint32_t k = rnd() % 4;
    if (k == 0) {
        return lo;
    }
    if (k == 1) {
        return hi;
    }
    return lo + (int64_t)(((uint64_t)rnd() << 32 | rnd()) % (uint64_t)(hi - lo + 1));
}

static long mag(long v)
{
    return v < 0 ? -v : v;
}

typedef struct {
    long x, cx, u, inno, lockin, du, ydot, speed, zl, kp;
} maxima;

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
        upd(&m->x, o->x[i][0]);
        upd(&m->x, o->x[i][1]);
    }
    upd(&m->cx, o->cx);
    upd(&m->u, o->u_now);
    upd(&m->u, o->u_prev);
    upd(&m->inno, o->innovation);
    upd(&m->ydot, o->ydot);
    for (int s = 0; s < 2; s++) {
        upd(&m->lockin, o->dm[s][0]);
        upd(&m->lockin, o->dm[s][1]);
        upd(&m->du, o->du[s]);
    }
    upd(&m->speed, c->est.speed_q8);
    upd(&m->speed, c->est.speed_table_q8);
    upd(&m->zl, c->est.z_launch);
    upd(&m->kp, c->est.k_prev);
    assert_true(mag(c->est.v_q8) <= TRANSPORT_VEL_MAX && mag(c->est.rise_q4) <= TRANSPORT_RISE_MAX &&
                mag(c->est.vh_q8) <= TRANSPORT_VH_MAX);
}

/* b scaled by f (Q16) within its range */
static int32_t scale_b(int32_t b, uint32_t f_q16)
{
    int64_t v = ((int64_t)b * f_q16) >> 16;
    return (int32_t)(v > COEFF_B_ABS_MAX ? COEFF_B_ABS_MAX : v < -COEFF_B_ABS_MAX ? -COEFF_B_ABS_MAX : v);
}

/* the largest factor (Q16, up to 8) on a mode's b the gain check allows */
static uint32_t b_edge(const fw_mode_coeffs *m0)
{
    uint32_t lo = 0, hi = 8u << 16;
    while (hi - lo > 1) {
        uint32_t mid = (lo + hi) / 2;
        fw_mode_coeffs m = *m0;
        m.b1 = scale_b(m0->b1, mid);
        m.b2 = scale_b(m0->b2, mid);
        if (coeff_mode_state_bound(&m.a11) != 0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

static void random_set(const fw_coeffs *base, fw_coeffs *c)
{
    static uint32_t edges[FW_MAX_MODES];
    static const fw_coeffs *edges_of;
    if (edges_of != base) { /* A is the base's: its b edges once */
        for (uint32_t r = 0; r < base->n_modes; r++) {
            edges[r] = b_edge(&base->mode[r]);
        }
        edges_of = base;
    }
    *c = *base;
    for (uint32_t r = 0; r < c->n_modes; r++) {
        fw_mode_coeffs *m = &c->mode[r];
        uint32_t edge = edges[r];
        uint32_t f = rnd() % 2 ? edge : (uint32_t)(rnd() % (edge + 1));
        m->b1 = scale_b(base->mode[r].b1, f);
        m->b2 = scale_b(base->mode[r].b2, f);
        if (rnd() % 2) {
            m->lp = (int32_t)draw(-COEFF_L_ABS_MAX, COEFF_L_ABS_MAX);
            m->lq = (int32_t)draw(-COEFF_L_ABS_MAX, COEFF_L_ABS_MAX);
        } else { /* near the model's: 0..3 x */
            m->lp = (int32_t)(((int64_t)m->lp * (rnd() % 3073)) >> 10);
            m->lq = (int32_t)(((int64_t)m->lq * (rnd() % 3073)) >> 10);
        }
        int64_t kq_min = -2LL * COEFF_ZETA_MAX * mag(m->kp);
        if (rnd() % 4 == 0) { /* anywhere in its range (mostly refused: C x's bound) */
            m->kq = (int32_t)draw(kq_min < COEFF_KQ_MIN ? COEFF_KQ_MIN : kq_min, 0);
        } else { /* 0..4 x the model's damping */
            m->kq = (int32_t)(((int64_t)m->kq * (rnd() % 4097)) >> 10);
        }
    }
    c->kd = (int32_t)draw(-COEFF_KD_ABS_MAX, COEFF_KD_ABS_MAX);
    c->cl_q30 = (int32_t)draw(COEFF_CL_MIN, COEFF_CL_MAX);
    for (int i = 0; i < FW_RESP_SIZE; i++) {
        c->resp[i][0] = (int32_t)draw(-COEFF_RESP_ABS_MAX, COEFF_RESP_ABS_MAX);
        c->resp[i][1] = (int32_t)draw(-COEFF_RESP_ABS_MAX, COEFF_RESP_ABS_MAX);
    }
    c->sin_alpha_q30 = (int32_t)draw(COEFF_SIN_MIN, COEFF_SIN_MAX);
    c->g_lsb_a = (int32_t)draw(COEFF_G_MIN, COEFF_G_MAX);
    c->restitution_q15 = (int32_t)draw(COEFF_E_MIN, COEFF_E_MAX);
    c->kw_ref_q24 = (int32_t)draw(COEFF_KW_MIN, COEFF_KW_MAX);
    c->v_ref_um_s_q16 = (int32_t)draw(COEFF_VREF_MIN, COEFF_VREF_MAX);
    c->gamma2_max_q16 = (int32_t)draw(COEFF_G2MAX_MIN, COEFF_G2MAX_MAX);
    /* the index scale at its edge: the largest whose top index is 1022 */
    uint64_t want = (uint64_t)(FW_PHI_SIZE - 1) << 32;
    c->phi_index_scale = (int32_t)((want - 1) / (uint64_t)(c->gamma2_max_q16 - 1 - 65536));
    for (int i = 1; i < FW_PHI_SIZE; i++) {
        c->phi[i] = (uint32_t)draw(0, COEFF_PHI_MAX);
    }
    c->phi[0] = 0;
}

/* c as a blob (coeff_blob.h's layout), checked as the firmware would */
static coeff_status check_set(const fw_coeffs *c)
{
    static uint8_t b[COEFF_SET_BYTES];
    for (uint32_t i = 0; i < COEFF_SET_PAYLOAD_WORDS; i++) {
        le_put32(b + COEFF_SET_HEADER_BYTES + 4 * i, coeff_blob_payload_word(c, i));
    }
    uint32_t crc = crc32_update(0, b + COEFF_SET_HEADER_BYTES, COEFF_SET_PAYLOAD_BYTES);
    le_put32(b + 0, COEFF_SET_MAGIC);
    le_put32(b + 4, COEFF_SET_VERSION);
    le_put32(b + 8, c->tick_hz);
    le_put32(b + 12, COEFF_SET_PAYLOAD_BYTES);
    le_put32(b + 16, crc);
    le_put32(b + 20, crc);
    le_put32(b + 24, (uint32_t)c->resonance_cHz);
    le_put32(b + 28, crc32_update(0, b, 28));
    coeff_src s;
    coeff_src_mem(&s, b, sizeof b);
    return coeff_blob_check(&s, c->tick_hz, NULL);
}

static void configure(int point)
{
    assert_int_equal(cfg_set(CFG_VBUS_MAX_DV, 3300), FW_OK);
    assert_int_equal(cfg_set(CFG_VBUS_MIN_DV, 3000), FW_OK);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 3000), FW_OK);
    assert_int_equal(cfg_set(CFG_SENSOR_MODE, point % 2), FW_OK);
    if (point / 2) { /* the guard at its row's largest, the motion limit too */
        assert_int_equal(cfg_set(CFG_RES_GUARD_PERMILLE, 990), FW_OK);
        assert_int_equal(cfg_set(CFG_FMAX_CHZ, 50000), FW_OK);
        assert_int_equal(cfg_set(CFG_AMP_MAX_CUM, 50000), FW_OK);
        assert_int_equal(cfg_set(CFG_ACCEL_MAX, 5000), FW_OK);
    } else {
        assert_int_equal(cfg_set(CFG_FMAX_CHZ, 31340), FW_OK);
    }
}

/* Run the set installed at one worst point (configure's) for TICKS ticks
 * at drive_dV just below the guard, and fail unless every state stays
 * inside its stated bound; the maxima are merged into all. */
static void run_checked(int set_no, int point, int32_t drive_dV, maxima *all)
{
    configure(point);
    assert_int_equal(sup_set_drive(drive_dV, point / 2 ? 32660 : 31340, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    maxima m = {0};
    for (int k = 0; k < TICKS; k++) {
        sim_run(1);
        sample(&m);
    }
    assert_true(sup_enable(false) == FW_OK);
    long *a = &all->x, *b = &m.x;
    for (size_t i = 0; i < sizeof m / sizeof(long); i++) {
        a[i] = b[i] > a[i] ? b[i] : a[i];
    }
    if (m.x >= B_X || m.cx >= B_CX || m.u >= B_U || m.inno >= B_INNO || m.lockin >= B_LOCKIN || m.du > B_DU ||
        m.ydot >= B_YDOT || m.speed >= B_SPEED || m.zl >= B_ZL || m.kp >= B_KP) {
        fprintf(stderr,
                "set %d (point %d, %d dV): |x| %ld |cx| %ld |u| %ld |resid| %ld |dm| %ld du %ld |ydot| %ld"
                " |speed| %ld |z_launch| %ld |k_prev| %ld\n",
                set_no, point, (int)drive_dV, m.x, m.cx, m.u, m.inno, m.lockin, m.du, m.ydot, m.speed, m.zl, m.kp);
        fail();
    }
}

static void sim_start(void)
{
    sim_options o;
    sim_default_options(&o);
    o.plant.bus_V = 320;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void test_random_accepted_sets(void **unused)
{
    (void)unused;
    sim_start();
    static fw_coeffs base, set;
    base = *control()->c;
    assert_int_equal(check_set(&base), COEFF_OK);
    maxima all = {0};
    int accepted = 0, drawn = 0, refused[16] = {0};
    while (accepted < SETS) {
        random_set(&base, &set);
        drawn++;
        coeff_status st = check_set(&set);
        if (st != COEFF_OK) {
            refused[st & 15]++;
            continue;
        }
        accepted++;
        assert_int_equal(sim_use_coeffs(&set), 0);
        int point = accepted % 4;
        if (getenv("BOUNDS_SETS_TRACE")) {
            printf("  set %d, point %d: b1 %d b2 %d lp %d lq %d kq %d\n", accepted, point, set.mode[0].b1,
                   set.mode[0].b2, set.mode[0].lp, set.mode[0].lq, set.mode[0].kq);
        }
        /* 300 V just below the guard: 0.95 (313.4 Hz) or 0.99 (326.6 Hz) */
        run_checked(accepted, point, 3000, &all);
    }
    printf("  %d sets drawn, %d accepted and run (0.1 s each at 300 V below the guard, sensor on/off); refused:"
           " matrix %d gain %d table %d scalar %d\n",
           drawn, accepted, refused[COEFF_BAD_MATRIX], refused[COEFF_BAD_GAIN], refused[COEFF_BAD_TABLE],
           refused[COEFF_BAD_SCALAR]);
    printf("  largest: |x| %ld (2^28 %ld) |cx| %ld (2^26) |u| %ld (2^23) |resid| %ld (2^27) |dm| %ld (2^29)\n"
           "           du %ld (%ld) |ydot| %ld (2^23) |speed| %ld (2^30) |z_launch| %ld (2^28) |k_prev| %ld (2^29)\n",
           all.x, B_X, all.cx, all.u, all.inno, all.lockin, all.du, B_DU, all.ydot, all.speed, all.zl, all.kp);
}

/* The review's case: the built-in set with every mode's Kalman gain lp
 * doubled and lq = 0. It was said to pass its 2^28 bound at 250 V near
 * the resonance and then overflow int32. The corrected-loop check now
 * judges it (its A (I - L C) is stable: radius 0.982, so it is accepted);
 * accepted or not, a set the check lets through must keep every state
 * inside its bound at every worst point, at 250 V and at 300 V. */
static void test_review_set_lp_doubled(void **unused)
{
    (void)unused;
    sim_start();
    static fw_coeffs set;
    set = *control()->c;
    for (int i = 0; i < FW_MAX_MODES; i++) {
        set.mode[i].lp *= 2;
        set.mode[i].lq = 0;
    }
    coeff_status st = check_set(&set);
    printf("  lp doubled, lq = 0: check %s\n", st == COEFF_OK ? "accepts it" : "refuses it");
    if (st != COEFF_OK) {
        return;
    }
    assert_int_equal(sim_use_coeffs(&set), 0);
    maxima all = {0};
    for (int point = 0; point < 4; point++) {
        run_checked(0, point, 2500, &all);
        run_checked(0, point, 3000, &all);
    }
    printf("  largest: |x| %ld (2^28 %ld) |u| %ld (2^23) |resid| %ld (2^27) |ydot| %ld (2^23)\n", all.x, B_X, all.u,
           all.inno, all.ydot);
}

int main(void)
{
    setvbuf(stdout, NULL, _IONBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_accepted_sets),
        cmocka_unit_test(test_review_set_lp_doubled),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
