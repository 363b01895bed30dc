/* test_coeff_set.c - the coefficient-set blob: what `feeder-model codegen
 * --blob` writes (model/codegen.c) is what the firmware reads back
 * (firmware/app/coeff_set.c) field for field, equal to the fw_coeffs host-sim
 * builds at run time from the same parameters; and every check of
 * coeff_set.h refuses a blob that breaks it, with its reason. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/coeff_set.h"
#include "firmware/store/coeff_bounds.h"
#include "firmware/store/config_store.h"
#include "host-sim/plant/coeffs_runtime.h"
#include "host-sim/hal/sim_hw.h"
#include "model/codegen.h"
#include "model/params.h"

_Static_assert((int)CG_BLOB_BYTES == (int)COEFF_SET_BYTES && (int)CG_BLOB_HEADER_BYTES == (int)COEFF_SET_HEADER_BYTES &&
                   (int)CG_BLOB_VERSION == (int)COEFF_SET_VERSION && CG_BLOB_MAGIC == COEFF_SET_MAGIC,
               "model/codegen.h and firmware/app/coeff_set.h disagree on the blob");

static feeder_params load(const char *path)
{
    feeder_params p;
    char err[256];
    if (feeder_params_load(path, &p, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        fail();
    }
    return p;
}

/* The blob and the run-time fw_coeffs of p at tick_hz. */
static void make_blob(const feeder_params *p, uint32_t tick_hz, int id_given, uint32_t id, uint8_t *blob, fw_coeffs *rt)
{
    /* the last parameter set's coefficients, kept (codegen takes ~1 s) */
    static codegen_coeffs c;
    static feeder_params last_p;
    static uint32_t last_tick;
    if (last_tick != tick_hz || memcmp(&last_p, p, sizeof *p) != 0) {
        codegen_options o;
        codegen_default_options(&o);
        o.tick_hz = tick_hz;
        char err[256];
        assert_int_equal(codegen_compute(p, &o, &c, NULL, err, sizeof err), 0);
        last_p = *p;
        last_tick = tick_hz;
    }
    codegen_blob(&c, id_given, id, blob);
    if (rt) {
        coeffs_convert(&c, rt);
    }
}

static void make(const feeder_params *p, uint32_t tick_hz, uint8_t *blob, fw_coeffs *rt)
{
    make_blob(p, tick_hz, 0, 0, blob, rt);
}

static uint32_t rd(const uint8_t *b, uint32_t off)
{
    return (uint32_t)b[off] | (uint32_t)b[off + 1] << 8 | (uint32_t)b[off + 2] << 16 | (uint32_t)b[off + 3] << 24;
}

static uint32_t make_with_id(const feeder_params *p, uint32_t tick_hz, uint32_t id, uint8_t *blob)
{
    make_blob(p, tick_hz, 1, id, blob, NULL);
    return rd(blob, 20);
}

static void wr(uint8_t *b, uint32_t off, uint32_t v)
{
    b[off] = (uint8_t)v;
    b[off + 1] = (uint8_t)(v >> 8);
    b[off + 2] = (uint8_t)(v >> 16);
    b[off + 3] = (uint8_t)(v >> 24);
}

/* payload word i */
static uint32_t pw_off(uint32_t i)
{
    return COEFF_SET_HEADER_BYTES + 4 * i;
}

/* The CRCs made right again after a change, so the check under test is
 * the one that fires. */
static void reseal(uint8_t *b)
{
    wr(b, 16, cfg_store_crc32(0, b + COEFF_SET_HEADER_BYTES, COEFF_SET_PAYLOAD_BYTES));
    wr(b, 28, cfg_store_crc32(0, b, 28));
}

static coeff_status check(const uint8_t *b, uint32_t len, uint32_t tick)
{
    coeff_src s;
    coeff_src_mem(&s, b, len);
    return coeff_blob_check(&s, tick, NULL);
}

static void assert_same(const fw_coeffs *a, const fw_coeffs *b)
{
    assert_int_equal(a->tick_hz, b->tick_hz);
    assert_int_equal(a->n_modes, b->n_modes);
    assert_memory_equal(a->mode, b->mode, sizeof a->mode);
    assert_int_equal(a->kd, b->kd);
    assert_int_equal(a->cl_q30, b->cl_q30);
    assert_memory_equal(a->resp, b->resp, sizeof a->resp);
    assert_int_equal(a->resp_step_cHz, b->resp_step_cHz);
    assert_int_equal(a->sin_alpha_q30, b->sin_alpha_q30);
    assert_int_equal(a->g_lsb_a, b->g_lsb_a);
    assert_int_equal(a->restitution_q15, b->restitution_q15);
    assert_int_equal(a->resonance_cHz, b->resonance_cHz);
    assert_int_equal(a->kw_ref_q24, b->kw_ref_q24);
    assert_int_equal(a->f_ref_cHz, b->f_ref_cHz);
    assert_int_equal(a->gamma2_max_q16, b->gamma2_max_q16);
    assert_int_equal(a->phi_index_scale, b->phi_index_scale);
    assert_int_equal(a->v_ref_um_s_q16, b->v_ref_um_s_q16);
    assert_memory_equal(a->phi, b->phi, sizeof a->phi);
    assert_memory_equal(a->sine, b->sine, sizeof a->sine);
    /* and nothing else: the whole struct (padding included: both zeroed first) */
    assert_memory_equal(a, b, sizeof *a);
}

static void roundtrip(const feeder_params *p, uint32_t tick)
{
    static uint8_t blob[COEFF_SET_BYTES];
    static fw_coeffs rt, fw;
    make(p, tick, blob, &rt);
    memset(&fw, 0, sizeof fw);
    coeff_src s;
    coeff_src_mem(&s, blob, sizeof blob);
    coeff_blob_info info;
    assert_int_equal(coeff_blob_parse(&s, tick, &fw, &info), COEFF_OK);
    assert_same(&fw, &rt);
    assert_int_equal(info.tick_hz, tick);
    assert_int_equal(info.resonance_cHz, (uint32_t)rt.resonance_cHz);
    assert_int_equal(info.crc, rd(blob, 16));
    assert_int_equal(info.set_id, info.crc); /* no --set-id: the CRC */
    /* the firmware's own serialisation of the same numbers: the same CRC */
    assert_int_equal(coeff_blob_payload_crc(&fw), info.crc);
    printf("  %u Hz tick, %u modes, resonance %.2f Hz: blob of %u bytes parsed back exactly (set 0x%08x)\n", tick,
           fw.n_modes, fw.resonance_cHz / 100.0, (unsigned)sizeof blob, info.set_id);
}

static void test_roundtrip(void **unused)
{
    (void)unused;
    feeder_params p = load("model/params/chao2007.ini");
    roundtrip(&p, 40000);
    roundtrip(&p, 20000);
    p.platform_kg *= 1.4; /* a heavier platform: another feeder */
    roundtrip(&p, 40000);
    feeder_params t = load("model/params/chao2007-table1.ini");
    roundtrip(&t, 50000);
}

/* A damped feeder: first-mode damping up to 0.5 generates a set the
 * firmware accepts (before, from zeta ~0.13, "kq = -2.27e9 does not fit
 * int32": the over-damped third mode is now left out). */
static void test_damped_generation(void **unused)
{
    (void)unused;
    static const double zeta[] = {0.13, 0.2, 0.3, 0.4, 0.5};
    static const uint32_t ticks[] = {20000, 40000, 50000};
    feeder_params p0 = load("model/params/chao2007.ini");
    for (size_t i = 0; i < sizeof zeta / sizeof zeta[0]; i++) {
        for (size_t t = 0; t < sizeof ticks / sizeof ticks[0]; t++) {
            feeder_params p = p0;
            /* zeta_1 = a / (2 w) + b w / 2, w the first mode's */
            codegen_options o;
            codegen_default_options(&o);
            o.tick_hz = ticks[t];
            static codegen_coeffs c;
            codegen_report rep;
            char err[256];
            assert_int_equal(codegen_compute(&p, &o, &c, &rep, err, sizeof err), 0);
            double w = rep.omega[0];
            p.rayleigh_b_s = (2 * zeta[i] - p.rayleigh_a_per_s / w) / w;
            if (codegen_compute(&p, &o, &c, &rep, err, sizeof err)) {
                fprintf(stderr, "zeta %.2f at %u Hz: %s\n", zeta[i], ticks[t], err);
                fail();
            }
            assert_true(rep.zeta[0] > 0.9 * zeta[i] && rep.zeta[0] < 1.1 * zeta[i]);
            static uint8_t blob[COEFF_SET_BYTES];
            codegen_blob(&c, 0, 0, blob);
            coeff_status st = check(blob, sizeof blob, ticks[t]);
            if (st != COEFF_OK) {
                fprintf(stderr, "zeta %.2f at %u Hz: the firmware refuses the set (%d)\n", zeta[i], ticks[t], st);
                fail();
            }
            if (t == 1) {
                printf("  first-mode zeta %.2f (rayleigh_b %.3g s): %u modes (%d left out), accepted\n", rep.zeta[0],
                       p.rayleigh_b_s, c.n_modes, rep.dropped_modes);
            }
        }
    }
}

/* The build's built-in set has the id codegen gives the same parameters. */
static void test_builtin_id(void **unused)
{
    (void)unused;
    feeder_params p = load("model/params/chao2007.ini");
    static uint8_t blob[COEFF_SET_BYTES];
    make(&p, fw_coeffs_default.tick_hz, blob, NULL);
    assert_int_equal(coeff_blob_payload_crc(&fw_coeffs_default), rd(blob, 16));
    /* and an explicit id goes into the header only */
    static uint8_t b2[COEFF_SET_BYTES];
    assert_int_equal(make_with_id(&p, 40000, 0xC0FFEEu, b2), 0xC0FFEEu);
    coeff_src s;
    coeff_src_mem(&s, b2, sizeof b2);
    coeff_blob_info info;
    assert_int_equal(coeff_blob_check(&s, 40000, &info), COEFF_OK);
    assert_int_equal(info.set_id, 0xC0FFEEu);
    assert_memory_equal(b2 + COEFF_SET_HEADER_BYTES, blob + COEFF_SET_HEADER_BYTES, COEFF_SET_PAYLOAD_BYTES);
}

/* One refusal: a fresh blob, changed by edit, resealed or not. */
typedef void (*edit_fn)(uint8_t *b);

static uint8_t good[COEFF_SET_BYTES];

static void refused(const char *what, edit_fn edit, int seal, coeff_status want)
{
    static uint8_t b[COEFF_SET_BYTES];
    memcpy(b, good, sizeof b);
    assert_int_equal(check(b, sizeof b, 40000), COEFF_OK);
    edit(b);
    if (seal) {
        reseal(b);
    }
    static fw_coeffs out, before;
    memset(&out, 0x5A, sizeof out);
    memcpy(&before, &out, sizeof out);
    coeff_status got = check(b, sizeof b, 40000);
    if (got != want) {
        fprintf(stderr, "%s: got %d, want %d\n", what, got, want);
    }
    assert_int_equal(got, want);
    printf("  refused (%2d): %s\n", (int)want, what);
}

static void e_payload_bit(uint8_t *b)
{
    b[pw_off(500)] ^= 0x04;
}
static void e_header_bit(uint8_t *b)
{
    b[21] ^= 0x80;
}
static void e_magic(uint8_t *b)
{
    b[0] ^= 1;
}
static void e_version(uint8_t *b)
{
    wr(b, 4, 3);
}
static void e_len(uint8_t *b)
{
    wr(b, 12, COEFF_SET_PAYLOAD_BYTES - 4);
}
static void e_modes0(uint8_t *b)
{
    wr(b, pw_off(0), 0);
}
static void e_modes5(uint8_t *b)
{
    wr(b, pw_off(0), FW_MAX_MODES + 1);
}
static void e_unused_mode(uint8_t *b)
{
    uint32_t n = rd(b, pw_off(0));
    wr(b, pw_off(1 + COEFF_SET_MODE_WORDS * n + 4), 1); /* b1 of the first unused mode */
}
/* mode 0: a11 a12 a21 a22 at payload words 1..4 */
static void set_a(uint8_t *b, double a11, double a12, double a21, double a22)
{
    const double q = 2147483648.0;
    wr(b, pw_off(1), (uint32_t)(int32_t)(a11 * q));
    wr(b, pw_off(2), (uint32_t)(int32_t)(a12 * q));
    wr(b, pw_off(3), (uint32_t)(int32_t)(a21 * q));
    wr(b, pw_off(4), (uint32_t)(int32_t)(a22 * q));
}
static void e_a_eigen_big(uint8_t *b)
{
    set_a(b, 0.9, 0.5, 0.5, 0.9);
} /* |det| < 1, eigenvalue 1.4 */
static void e_a_rotation(uint8_t *b)
{
    set_a(b, 0.6, -0.8, 0.8, 0.6);
} /* |eigenvalues| = 1: no damping */
static void e_a_det(uint8_t *b)
{
    set_a(b, 0.99, 0.7, -0.7, 0.99);
} /* det 1.47, complex pair outside */
static void e_a_negone(uint8_t *b)
{
    set_a(b, -0.999, 0.0, 0.0, 0.5);
    wr(b, pw_off(1), 0x80000000u);
}
static void e_w_order(uint8_t *b)
{
    uint32_t w0 = rd(b, pw_off(1 + 6)), w1 = rd(b, pw_off(1 + COEFF_SET_MODE_WORDS + 6));
    wr(b, pw_off(1 + 6), w1);
    wr(b, pw_off(1 + COEFF_SET_MODE_WORDS + 6), w0);
}
static void e_kp_sign(uint8_t *b)
{
    wr(b, pw_off(1 + 7), 1000);
}
static void e_cl(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_KD + 1), 1u << 30);
}
static void e_resp(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_RESP + 77), 1u << 30);
}
static void e_resp_step(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_KD + 2), 0);
}
static void e_phi_big(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_PHI + 1000), 0x80000000u);
}
static void e_phi0(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_PHI), 5);
}
static void e_res(uint8_t *b)
{
    /* 3 x the first mode's frequency, in header and payload alike */
    uint32_t r = rd(b, pw_off(COEFF_SET_W_SCALARS + 3)) * 3;
    wr(b, pw_off(COEFF_SET_W_SCALARS + 3), r);
    wr(b, 24, r);
}
static void e_res_header(uint8_t *b)
{
    wr(b, 24, rd(b, 24) + 1);
}
static void e_gamma(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_SCALARS + 6), 65536);
}
static void e_scale(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_SCALARS + 7), rd(b, pw_off(COEFF_SET_W_SCALARS + 7)) * 2);
}
static void e_fref(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_SCALARS + 5), 0);
}
static void e_sin(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_SCALARS + 0), 0);
}
/* the defects the bounds close: each was accepted (COEFF_OK) before */
static void e_lp_negated(uint8_t *b)
{
    /* the first mode's Kalman gain lp negated, lq 0 (every A untouched and
     * stable): A (I - L C) has an eigenvalue of 1.0055 */
    wr(b, pw_off(1 + 9), (uint32_t)(-(int32_t)rd(b, pw_off(1 + 9))));
    wr(b, pw_off(1 + 10), 0);
}
static void e_b_zero(uint8_t *b)
{
    for (uint32_t r = 0; r < rd(b, pw_off(0)); r++) {
        wr(b, pw_off(1 + COEFF_SET_MODE_WORDS * r + 4), 0);
        wr(b, pw_off(1 + COEFF_SET_MODE_WORDS * r + 5), 0);
    }
}
static void e_b_huge(uint8_t *b)
{
    wr(b, pw_off(1 + 5), (1u << 30) + 1);
}
static void e_scale_2048(uint8_t *b)
{
    /* the index scale 1/2048 high: within the old 1/1024, and at
     * Gamma^2 = gamma2_max - 1 the tick's index would be 1023 (phi[1024]) */
    uint32_t sc = rd(b, pw_off(COEFF_SET_W_SCALARS + 7));
    wr(b, pw_off(COEFF_SET_W_SCALARS + 7), sc + sc / 2048 + 1);
}
static void e_kp_not_w(uint8_t *b)
{
    wr(b, pw_off(1 + 7), (uint32_t)((int32_t)rd(b, pw_off(1 + 7)) * 2));
}
static void e_kq_huge(uint8_t *b)
{
    wr(b, pw_off(1 + 8), (uint32_t)(int32_t)(-2147483647));
}
static void e_l_huge(uint8_t *b)
{
    wr(b, pw_off(1 + COEFF_SET_MODE_WORDS + 9), (1u << 29) + 1);
}
static void e_g_zero_ish(uint8_t *b)
{
    wr(b, pw_off(COEFF_SET_W_SCALARS + 1), 100);
}

static void test_refusals(void **unused)
{
    (void)unused;
    feeder_params p = load("model/params/chao2007.ini");
    make(&p, 40000, good, NULL);
    refused("one payload bit flipped (CRC)", e_payload_bit, 0, COEFF_BAD_CRC);
    refused("one header bit flipped (header CRC)", e_header_bit, 0, COEFF_BAD_HEADER_CRC);
    refused("magic", e_magic, 1, COEFF_BAD_MAGIC);
    refused("format version 3", e_version, 1, COEFF_BAD_VERSION);
    refused("payload length", e_len, 1, COEFF_BAD_LENGTH);
    refused("0 modes", e_modes0, 1, COEFF_BAD_MODES);
    refused("5 modes", e_modes5, 1, COEFF_BAD_MODES);
    refused("an unused mode not zero", e_unused_mode, 1, COEFF_BAD_MODES);
    refused("update matrix with an eigenvalue 1.4 (|det| < 1)", e_a_eigen_big, 1, COEFF_BAD_MATRIX);
    refused("update matrix a rotation (|eigenvalues| = 1)", e_a_rotation, 1, COEFF_BAD_MATRIX);
    refused("update matrix with det 1.47", e_a_det, 1, COEFF_BAD_MATRIX);
    refused("update matrix entry -1.0 (-2^31)", e_a_negone, 1, COEFF_BAD_MATRIX);
    refused("mode frequencies not increasing", e_w_order, 1, COEFF_BAD_GAIN);
    refused("kp positive", e_kp_sign, 1, COEFF_BAD_GAIN);
    refused("C L = 1.0", e_cl, 1, COEFF_BAD_GAIN);
    refused("response table entry 2^30", e_resp, 1, COEFF_BAD_TABLE);
    refused("response step 0", e_resp_step, 1, COEFF_BAD_TABLE);
    refused("speed table entry 128.0", e_phi_big, 1, COEFF_BAD_TABLE);
    refused("speed table not 0 at lift-off", e_phi0, 1, COEFF_BAD_TABLE);
    refused("resonance 3 x the first mode", e_res, 1, COEFF_BAD_SCALAR);
    refused("header resonance not the payload's", e_res_header, 1, COEFF_BAD_SCALAR);
    refused("Gamma^2 max = 1.0", e_gamma, 1, COEFF_BAD_SCALAR);
    refused("speed-table index scale off", e_scale, 1, COEFF_BAD_SCALAR);
    refused("f_ref 0", e_fref, 1, COEFF_BAD_SCALAR);
    refused("sin(alpha) 0", e_sin, 1, COEFF_BAD_SCALAR);
    refused("lp negated, lq = 0: every A stable, A (I - L C) not", e_lp_negated, 1, COEFF_BAD_MATRIX);
    refused("b = 0 (every mode)", e_b_zero, 1, COEFF_BAD_GAIN);
    refused("b2 above 2^30", e_b_huge, 1, COEFF_BAD_GAIN);
    refused("speed-table index scale 1/2048 high (phi[1024])", e_scale_2048, 1, COEFF_BAD_SCALAR);
    refused("kp not the mode's -w^2", e_kp_not_w, 1, COEFF_BAD_GAIN);
    refused("kq -2^31 + 1 (zeta beyond 32)", e_kq_huge, 1, COEFF_BAD_GAIN);
    refused("lp above 2^29", e_l_huge, 1, COEFF_BAD_GAIN);
    refused("g 0.02 m/s^2", e_g_zero_ish, 1, COEFF_BAD_SCALAR);
    /* truncated, padded, empty */
    assert_int_equal(check(good, COEFF_SET_BYTES - 1, 40000), COEFF_BAD_LENGTH);
    assert_int_equal(check(good, COEFF_SET_BYTES - 4, 40000), COEFF_BAD_LENGTH);
    assert_int_equal(check(good, COEFF_SET_HEADER_BYTES, 40000), COEFF_BAD_LENGTH);
    assert_int_equal(check(good, 16, 40000), COEFF_BAD_LENGTH);
    assert_int_equal(check(good, 0, 40000), COEFF_BAD_LENGTH);
    /* another tick rate than the running one */
    assert_int_equal(check(good, sizeof good, 20000), COEFF_BAD_TICK);
    assert_int_equal(check(good, sizeof good, 40000), COEFF_OK);
}

/* ---- the multi-motion bands (coeff_bounds.h) ---- */

/* band word k of the payload */
static uint32_t bw(uint32_t k)
{
    return pw_off(COEFF_SET_W_BANDS + k);
}
/* step s's band j, word w (0 kind, 1 lo, 2 hi) */
static uint32_t bandw(uint32_t st, uint32_t j, uint32_t w)
{
    return bw(4 + 3 * (COEFF_SET_BAND_SLOTS * st + j) + w);
}
static void e_bands_steps5(uint8_t *b)
{
    wr(b, bw(0), 5);
}
static void e_bands_f0(uint8_t *b)
{
    wr(b, bw(1), 0);
}
static void e_bands_f_last(uint8_t *b)
{
    wr(b, bw(2), 100000); /* the second step beyond f_ref */
}
static void e_bands_step0(uint8_t *b)
{
    wr(b, bw(2), 0); /* two steps at one frequency */
}
static void e_bands_e(uint8_t *b)
{
    wr(b, bw(3), 32768);
}
static void e_bands_kind(uint8_t *b)
{
    wr(b, bandw(0, 0, 0), 3);
}
static void e_bands_lo_hi(uint8_t *b)
{
    wr(b, bandw(0, 0, 1), rd(b, bandw(0, 0, 2)));
}
static void e_bands_lo_min(uint8_t *b)
{
    wr(b, bandw(0, 0, 1), COEFF_BAND_G2_MIN - 1);
}
static void e_bands_hi_max(uint8_t *b)
{
    wr(b, bandw(0, 0, 2), rd(b, pw_off(COEFF_SET_W_SCALARS + 6)) + 1); /* beyond gamma2_max */
}
static void e_bands_unused(uint8_t *b)
{
    wr(b, bandw(0, COEFF_SET_BAND_SLOTS - 1, 1), 1000); /* an unused slot's lo */
}
static void e_bands_unused_step(uint8_t *b)
{
    wr(b, bandw(COEFF_SET_BAND_STEPS - 1, 0, 0), 1); /* a band in a step beyond n_steps */
}
static void e_bands_order(uint8_t *b)
{
    /* the second band below the first */
    wr(b, bandw(0, 1, 0), 1);
    wr(b, bandw(0, 1, 1), rd(b, bandw(0, 0, 1)) - 1);
    wr(b, bandw(0, 1, 2), rd(b, bandw(0, 0, 1)));
}
static void e_bands_none_f(uint8_t *b)
{
    /* no steps, but a frequency */
    for (uint32_t k = 0; k < COEFF_SET_BAND_WORDS; k++) {
        wr(b, bw(k), 0);
    }
    wr(b, bw(1), 25000);
}

/* A set with its bands (the paper's feeder, e = 0.3: a bounce beside the
 * table's motion from Gamma 1.69) at 250 and 300 Hz: accepted, read back
 * field for field; each band word out of its bounds refused; a version 1
 * blob (no bands) still accepted, its bands read as none. CPU: ~1 s (the
 * bands' search, 2 x 0.4 s). */
static void test_bands(void **unused)
{
    (void)unused;
    feeder_params p = load("model/params/chao2007.ini");
    static codegen_coeffs c;
    codegen_options o;
    codegen_default_options(&o);
    char err[256];
    assert_int_equal(codegen_compute(&p, &o, &c, NULL, err, sizeof err), 0);
    bands_options bo;
    bands_default_options(&bo);
    bo.f_lo_hz = 250;
    bo.f_hi_hz = 300;
    bo.n_steps = 2;
    assert_int_equal(codegen_add_bands(&p, &bo, &c, err, sizeof err), 0);
    assert_int_equal(c.bands.n_steps, 2);
    assert_int_equal(c.bands.band[0][0].kind, CG_BAND_BOUNCE);
    /* from the period-1 bounce's threshold, pi 0.7 / 1.3 = 1.692 (Gamma^2 2.862), less a grid step */
    double lo = c.bands.band[0][0].lo_g2_q16 / 65536.0;
    printf("  bands at 250 Hz:");
    for (int j = 0; j < CG_BAND_SLOTS && c.bands.band[0][j].kind; j++) {
        printf(" kind %d Gamma^2 %.3f..%.3f", c.bands.band[0][j].kind, c.bands.band[0][j].lo_g2_q16 / 65536.0,
               c.bands.band[0][j].hi_g2_q16 / 65536.0);
    }
    printf("\n");
    assert_true(lo > 2.75 && lo <= 2.862);
    codegen_blob(&c, 0, 0, good);
    assert_int_equal(check(good, sizeof good, 40000), COEFF_OK);
    static fw_coeffs out, rt;
    coeffs_convert(&c, &rt);
    coeff_src s;
    coeff_src_mem(&s, good, sizeof good);
    assert_int_equal(coeff_blob_parse(&s, 40000, &out, NULL), COEFF_OK);
    assert_memory_equal(&out.bands, &rt.bands, sizeof out.bands);
    refused("bands: 5 steps", e_bands_steps5, 1, COEFF_BAD_BANDS);
    refused("bands: first step at 0 Hz", e_bands_f0, 1, COEFF_BAD_BANDS);
    refused("bands: last step beyond f_ref", e_bands_f_last, 1, COEFF_BAD_BANDS);
    refused("bands: two steps 0 Hz apart", e_bands_step0, 1, COEFF_BAD_BANDS);
    refused("bands: restitution 1.0", e_bands_e, 1, COEFF_BAD_BANDS);
    refused("bands: kind 3", e_bands_kind, 1, COEFF_BAD_BANDS);
    refused("bands: lo = hi", e_bands_lo_hi, 1, COEFF_BAD_BANDS);
    refused("bands: lo below Gamma^2 0.01", e_bands_lo_min, 1, COEFF_BAD_BANDS);
    refused("bands: hi beyond gamma2_max", e_bands_hi_max, 1, COEFF_BAD_BANDS);
    refused("bands: an unused slot not 0", e_bands_unused, 1, COEFF_BAD_BANDS);
    refused("bands: a band in a step beyond n_steps", e_bands_unused_step, 1, COEFF_BAD_BANDS);
    refused("bands: not sorted by lo", e_bands_order, 1, COEFF_BAD_BANDS);
    refused("bands: no steps but a frequency", e_bands_none_f, 1, COEFF_BAD_BANDS);
    /* version 1: the same without the bands */
    static uint8_t v1[COEFF_SET_V1_BYTES];
    memcpy(v1, good, sizeof v1);
    wr(v1, 4, COEFF_SET_VERSION_NO_BANDS);
    wr(v1, 12, COEFF_SET_V1_PAYLOAD_BYTES);
    wr(v1, 16, cfg_store_crc32(0, v1 + COEFF_SET_HEADER_BYTES, COEFF_SET_V1_PAYLOAD_BYTES));
    wr(v1, 28, cfg_store_crc32(0, v1, 28));
    assert_int_equal(check(v1, sizeof v1, 40000), COEFF_OK);
    assert_int_equal(check(v1, sizeof v1 + 4, 40000), COEFF_BAD_LENGTH);
    assert_int_equal(check(good, COEFF_SET_V1_BYTES, 40000), COEFF_BAD_LENGTH); /* a v2 header, v1 bytes */
    coeff_src_mem(&s, v1, sizeof v1);
    memset(&out, 0x5A, sizeof out);
    assert_int_equal(coeff_blob_parse(&s, 40000, &out, NULL), COEFF_OK);
    assert_int_equal(out.bands.n_steps, 0);
    assert_int_equal(out.bands.band[0][0].kind, 0);
    printf("  a version 1 blob (%u bytes, no bands): accepted, no bands\n", (unsigned)sizeof v1);
    /* the plain set back for the tests after */
    feeder_params q = load("model/params/chao2007.ini");
    make(&q, 40000, good, NULL);
}

/* A refusal by parse leaves the check-only path's promise: check never
 * writes; parse writes only a buffer the caller does not run. */
static void test_parse_refusal_no_check_write(void **unused)
{
    (void)unused;
    static uint8_t b[COEFF_SET_BYTES];
    memcpy(b, good, sizeof b);
    b[pw_off(2000)] ^= 1;
    coeff_src s;
    coeff_src_mem(&s, b, sizeof b);
    static fw_coeffs out, before;
    memset(&out, 0x77, sizeof out);
    before = out;
    assert_int_equal(coeff_blob_parse(&s, 40000, &out, NULL), COEFF_BAD_CRC);
    assert_memory_equal(&out, &before, sizeof out); /* a CRC refusal comes before any field */
}

int main(void)
{
    sim_hw_reset(false); /* links the board (the firmware library needs its hal) */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip),  cmocka_unit_test(test_damped_generation),
        cmocka_unit_test(test_builtin_id), cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_bands),      cmocka_unit_test(test_parse_refusal_no_check_write),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
