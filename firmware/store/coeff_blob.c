/* coeff_blob.c - see coeff_blob.h. */
#include "firmware/store/coeff_blob.h"

#include <stddef.h>

#include "firmware/base/assert.h"
#include "firmware/base/bytes.h"
#include "firmware/base/crc32.h"
#include "firmware/store/coeff_bounds.h"
#include "firmware/store/coeff_loop.h"
#include "firmware/tick/tick.h"

/* The format's sizes are the firmware's (a change of either is a new
 * format version). */
_Static_assert((int)COEFF_SET_MODES == (int)FW_MAX_MODES && (int)COEFF_SET_RESP == (int)FW_RESP_SIZE &&
                   (int)COEFF_SET_PHI == (int)FW_PHI_SIZE,
               "the blob's sizes are the firmware's");
_Static_assert(COEFF_SET_BYTES % 4 == 0, "the blob is whole words");
_Static_assert(sizeof(fw_mode_coeffs) == (size_t)4 * COEFF_SET_MODE_WORDS, "a mode's words as in the blob");
_Static_assert((int)COEFF_SET_BAND_STEPS == (int)FW_BAND_STEPS && (int)COEFF_SET_BAND_SLOTS == (int)FW_BAND_SLOTS &&
                   (int)COEFF_BAND_STEPS_MAX == (int)FW_BAND_STEPS,
               "the bands' sizes are the firmware's");
_Static_assert(sizeof(fw_bands) == (size_t)4 * COEFF_SET_BAND_WORDS, "the bands' words as in the blob");
_Static_assert(offsetof(fw_coeffs, sine) % 4 == 0 && offsetof(fw_coeffs, resp) % 4 == 0, "word-aligned tables");

#define Q31_ONE ((int64_t)1 << 31)

/* The byte at p of the blob in s (0xFF beyond it). */
static uint8_t byte_at(const coeff_src *s, uint32_t p)
{
    if (p >= s->len) {
        return 0xFFu;
    }
    if (s->mem) {
        return s->mem[p];
    }
    if (p < COEFF_SET_HEADER_BYTES) {
        return s->header[p];
    }
    uint32_t i = (p - COEFF_SET_HEADER_BYTES) / 4u;
    return s->image[coeff_blob_image_off(i) + (p & 3u)];
}

void coeff_blob_read(const coeff_src *src, uint32_t offset, void *dst, uint32_t len)
{
    FW_ASSERT(src != 0 && (dst != 0 || len == 0));
    uint8_t *d = dst;
    for (uint32_t k = 0; k < len; k++) {
        d[k] = byte_at(src, offset + k);
    }
}

static uint32_t word_at(const coeff_src *s, uint32_t byte_off)
{
    uint8_t b[4];
    coeff_blob_read(s, byte_off, b, 4);
    return le_get32(b);
}

static uint32_t pw(const coeff_src *s, uint32_t word)
{
    return word_at(s, COEFF_SET_HEADER_BYTES + 4u * word);
}

static uint32_t crc_of(const coeff_src *s, uint32_t off, uint32_t len)
{
    uint8_t buf[64];
    uint32_t crc = 0;
    while (len > 0) {
        uint32_t n = len < sizeof buf ? len : (uint32_t)sizeof buf;
        coeff_blob_read(s, off, buf, n);
        crc = crc32_update(crc, buf, n);
        off += n;
        len -= n;
    }
    return crc;
}

void coeff_src_mem(coeff_src *src, const uint8_t *blob, uint32_t len)
{
    FW_ASSERT(blob != NULL || len == 0);
    *src = (coeff_src){.mem = blob, .len = len};
}

void coeff_src_stored(coeff_src *src, const uint8_t *header, const uint8_t *image)
{
    FW_ASSERT(header != NULL && image != NULL);
    uint32_t plen = le_get32(header + 12);
    *src = (coeff_src){.header = header,
                       .image = image,
                       .len = plen == COEFF_SET_V1_PAYLOAD_BYTES ? COEFF_SET_V1_BYTES : COEFF_SET_BYTES};
}

/* The image offset of payload word i (the layout in coeff_blob.h). */
uint32_t coeff_blob_image_off(uint32_t i)
{
    static const uint16_t SCALARS[COEFF_SET_SCALAR_WORDS] = {
        offsetof(fw_coeffs, sin_alpha_q30),  offsetof(fw_coeffs, g_lsb_a),         offsetof(fw_coeffs, restitution_q15),
        offsetof(fw_coeffs, resonance_cHz),  offsetof(fw_coeffs, kw_ref_q24),      offsetof(fw_coeffs, f_ref_cHz),
        offsetof(fw_coeffs, gamma2_max_q16), offsetof(fw_coeffs, phi_index_scale), offsetof(fw_coeffs, v_ref_um_s_q16),
    };
    FW_ASSERT(i < COEFF_SET_PAYLOAD_WORDS);
    if (i == 0) {
        return offsetof(fw_coeffs, n_modes);
    }
    if (i < COEFF_SET_W_KD) {
        return (uint32_t)offsetof(fw_coeffs, mode) + 4u * (i - 1u);
    }
    if (i == COEFF_SET_W_KD) {
        return offsetof(fw_coeffs, kd);
    }
    if (i == COEFF_SET_W_KD + 1) {
        return offsetof(fw_coeffs, cl_q30);
    }
    if (i == COEFF_SET_W_KD + 2) {
        return offsetof(fw_coeffs, resp_step_cHz);
    }
    if (i < COEFF_SET_W_SCALARS) {
        return (uint32_t)offsetof(fw_coeffs, resp) + 4u * (i - COEFF_SET_W_RESP);
    }
    if (i < COEFF_SET_W_PHI) {
        return SCALARS[i - COEFF_SET_W_SCALARS];
    }
    if (i < COEFF_SET_W_BANDS) {
        return (uint32_t)offsetof(fw_coeffs, phi) + 4u * (i - COEFF_SET_W_PHI);
    }
    return (uint32_t)offsetof(fw_coeffs, bands) + 4u * (i - COEFF_SET_W_BANDS);
}

/* Jury's test for a 2x2 matrix in Q1.31: both eigenvalues strictly inside
 * the unit circle iff |det| < 1 and |trace| < 1 + det. det in Q2.62 (each
 * product < 2^62, their difference < 2^63), compared at Q1.31 (floored).
 * With a margin of STABLE_MARGIN = 2^-20: an undamped mode (|lambda| = 1,
 * e.g. a rotation that rounding put a hair inside) is refused; a real
 * one's |lambda|^2 = exp(-2 zeta omega h) is below 1 - 1e-5 even for
 * zeta = 0.001 at 50 Hz and a 50 kHz tick. */
#define STABLE_MARGIN ((int64_t)1 << 11)
static bool stable(int32_t a11, int32_t a12, int32_t a21, int32_t a22)
{
    if (a11 == INT32_MIN || a12 == INT32_MIN || a21 == INT32_MIN || a22 == INT32_MIN) {
        return false;
    }
    int64_t det = (int64_t)a11 * a22 - (int64_t)a12 * a21;
    int64_t det31 = det >> 31;
    int64_t tr = (int64_t)a11 + a22;
    if (tr < 0) {
        tr = -tr;
    }
    return det31 < Q31_ONE - STABLE_MARGIN && det31 > -(Q31_ONE - STABLE_MARGIN) &&
           tr < Q31_ONE + det31 - STABLE_MARGIN;
}

/* The checks of coeff_set.h, in groups. */
static coeff_status check_header(const coeff_src *s, uint32_t tick_hz, uint32_t *crc)
{
    if (s->len < COEFF_SET_HEADER_BYTES) {
        return COEFF_BAD_LENGTH;
    }
    if (word_at(s, 0) != COEFF_SET_MAGIC) {
        return COEFF_BAD_MAGIC;
    }
    uint32_t version = word_at(s, 4);
    if (version != COEFF_SET_VERSION && version != COEFF_SET_VERSION_NO_BANDS) {
        return COEFF_BAD_VERSION;
    }
    if (crc_of(s, 0, 28) != word_at(s, 28)) {
        return COEFF_BAD_HEADER_CRC;
    }
    /* version 1: the same payload without the bands */
    uint32_t plen = version == COEFF_SET_VERSION ? COEFF_SET_PAYLOAD_BYTES : COEFF_SET_V1_PAYLOAD_BYTES;
    if (word_at(s, 12) != plen || s->len != COEFF_SET_HEADER_BYTES + plen) {
        return COEFF_BAD_LENGTH;
    }
    *crc = crc_of(s, COEFF_SET_HEADER_BYTES, plen);
    if (*crc != word_at(s, 16)) {
        return COEFF_BAD_CRC;
    }
    return word_at(s, 8) == tick_hz ? COEFF_OK : COEFF_BAD_TICK;
}

static void read_mode(const coeff_src *s, uint32_t r, int32_t m[COEFF_SET_MODE_WORDS])
{
    for (uint32_t k = 0; k < COEFF_SET_MODE_WORDS; k++) {
        m[k] = (int32_t)pw(s, 1 + COEFF_SET_MODE_WORDS * r + k);
    }
}

static bool in_range(int64_t v, int64_t lo, int64_t hi)
{
    return v >= lo && v <= hi;
}

static int64_t mag64(int64_t v)
{
    return v < 0 ? -v : v;
}

/* One used mode's gains within coeff_bounds.h: b bounded (the first
 * mode's not 0), w in range, kp the mode's own stiffness (-w^2 / 2^34),
 * kq its damping (0 .. 2 ZETA_MAX |kp|), lp lq bounded. */
static bool mode_gains_ok(const int32_t m[COEFF_SET_MODE_WORDS], uint32_t r)
{
    if (mag64(m[4]) > COEFF_B_ABS_MAX || mag64(m[5]) > COEFF_B_ABS_MAX) {
        return false;
    }
    if (r == 0 && (mag64(m[4]) < COEFF_B1_MODE0_ABS_MIN || mag64(m[5]) < COEFF_B2_MODE0_ABS_MIN)) {
        return false;
    }
    if (!in_range(m[6], COEFF_W_MIN, COEFF_W_MAX)) {
        return false;
    }
    int64_t kp_want = -(int64_t)(((uint64_t)(uint32_t)m[6] * (uint32_t)m[6]) >> 34);
    if (m[7] >= 0 || mag64((int64_t)m[7] - kp_want) > COEFF_KP_TOL) {
        return false;
    }
    if (m[8] > 0 || m[8] < COEFF_KQ_MIN || mag64(m[8]) > (int64_t)2 * COEFF_ZETA_MAX * mag64(m[7])) {
        return false;
    }
    return mag64(m[9]) <= COEFF_L_ABS_MAX && mag64(m[10]) <= COEFF_L_ABS_MAX;
}

static coeff_status check_modes(const coeff_src *s)
{
    uint32_t n = pw(s, 0);
    if (n < 1 || n > FW_MAX_MODES) {
        return COEFF_BAD_MODES;
    }
    int32_t w_prev = 0;
    uint64_t cx_max = 0, ydot_max = 0;
    int32_t used[FW_MAX_MODES][COEFF_SET_MODE_WORDS];
    for (uint32_t r = 0; r < FW_MAX_MODES; r++) {
        int32_t *m = used[r];
        read_mode(s, r, m);
        if (r >= n) {
            for (uint32_t k = 0; k < COEFF_SET_MODE_WORDS; k++) {
                if (m[k] != 0) {
                    return COEFF_BAD_MODES;
                }
            }
            continue;
        }
        if (!stable(m[0], m[1], m[2], m[3])) {
            return COEFF_BAD_MATRIX;
        }
        /* w increasing; the gains within their bounds */
        if (m[6] <= w_prev || !mode_gains_ok(m, r)) {
            return COEFF_BAD_GAIN;
        }
        /* its states within 2^28, C x within 2^26 (observer.h): the sum
         * over the modes of (|kp| + |kq|) |x|max 2^-22, and ydot within
         * 2^23 (transport.h): of w |x|max 2^-32 */
        uint32_t xmax = coeff_mode_state_bound(m);
        cx_max += ((uint64_t)(mag64(m[7]) + mag64(m[8])) * xmax) >> 22; /* < 2^33 2^28 */
        ydot_max += ((uint64_t)(uint32_t)m[6] * xmax) >> 32;
        if (xmax == 0 || cx_max > COEFF_CX_ABS_MAX || ydot_max > COEFF_YDOT_ABS_MAX) {
            return COEFF_BAD_GAIN;
        }
        w_prev = m[6];
    }
    /* with the sensor on the observer iterates A (I - L C), not A */
    if (!coeff_loop_stable((const int32_t(*)[COEFF_LOOP_WORDS])used, n)) {
        return COEFF_BAD_MATRIX;
    }
    return COEFF_OK;
}

static coeff_status check_tables(const coeff_src *s)
{
    int32_t cl = (int32_t)pw(s, COEFF_SET_W_KD + 1), step = (int32_t)pw(s, COEFF_SET_W_KD + 2);
    int32_t f_ref = (int32_t)pw(s, COEFF_SET_W_SCALARS + 5);
    int32_t kd = (int32_t)pw(s, COEFF_SET_W_KD);
    if (!in_range(cl, COEFF_CL_MIN, COEFF_CL_MAX) || mag64(kd) > COEFF_KD_ABS_MAX) {
        return COEFF_BAD_GAIN;
    }
    for (uint32_t i = 0; i < 2 * FW_RESP_SIZE; i++) {
        int32_t v = (int32_t)pw(s, COEFF_SET_W_RESP + i);
        if (mag64(v) > COEFF_RESP_ABS_MAX) {
            return COEFF_BAD_TABLE;
        }
    }
    int64_t reach = (int64_t)step * (FW_RESP_SIZE - 1) - f_ref;
    if (step <= 0 || mag64(reach) > COEFF_RESP_REACH_CHZ) {
        return COEFF_BAD_TABLE;
    }
    for (uint32_t i = 0; i < FW_PHI_SIZE; i++) {
        uint32_t v = pw(s, COEFF_SET_W_PHI + i);
        if (v > COEFF_PHI_MAX || (i == 0 && v != 0)) {
            return COEFF_BAD_TABLE;
        }
    }
    return COEFF_OK;
}

/* sin_alpha g e res kw f_ref g2max scale v_ref, payload order */
enum { SC_SIN, SC_G, SC_E, SC_RES, SC_KW, SC_FREF, SC_G2MAX, SC_SCALE, SC_VREF, SC_N };

/* The resonance: 10 Hz..f_ref, within 0.5..2 x the first mode's natural
 * frequency (w = omega 2^15, omega = 2 pi f: 2 pi 2^15 / 100 = 2058.874
 * per cHz), and the header's copy equal. */
static bool resonance_plausible(const coeff_src *s, int32_t res, int32_t f_ref)
{
    int32_t w1 = (int32_t)pw(s, 1 + 6);
    uint64_t w_of_res_k = (uint64_t)(uint32_t)res * 2058874u, w1_k = (uint64_t)(uint32_t)w1 * 1000u; /* x 1000 */
    return res >= COEFF_RES_MIN && res <= f_ref && 2u * w1_k >= w_of_res_k && w1_k <= 2u * w_of_res_k &&
           word_at(s, 24) == (uint32_t)res;
}

static coeff_status check_scalars(const coeff_src *s, uint32_t tick_hz)
{
    int32_t sc[SC_N];
    for (uint32_t k = 0; k < SC_N; k++) {
        sc[k] = (int32_t)pw(s, COEFF_SET_W_SCALARS + k);
    }
    if (!in_range(sc[SC_SIN], COEFF_SIN_MIN, COEFF_SIN_MAX) || !in_range(sc[SC_G], COEFF_G_MIN, COEFF_G_MAX) ||
        !in_range(sc[SC_E], COEFF_E_MIN, COEFF_E_MAX) || !in_range(sc[SC_KW], COEFF_KW_MIN, COEFF_KW_MAX) ||
        !in_range(sc[SC_VREF], COEFF_VREF_MIN, COEFF_VREF_MAX)) {
        return COEFF_BAD_SCALAR;
    }
    if (!in_range(sc[SC_FREF], COEFF_FREF_MIN, COEFF_FREF_MAX) || (uint32_t)sc[SC_FREF] > 50u * tick_hz) {
        return COEFF_BAD_SCALAR;
    }
    if (!resonance_plausible(s, sc[SC_RES], sc[SC_FREF])) {
        return COEFF_BAD_SCALAR;
    }
    if (!in_range(sc[SC_G2MAX], COEFF_G2MAX_MIN, COEFF_G2MAX_MAX) ||
        !in_range(sc[SC_SCALE], COEFF_SCALE_MIN, COEFF_SCALE_MAX)) {
        return COEFF_BAD_SCALAR;
    }
    /* scale = (FW_PHI_SIZE - 1) / (gamma2_max - 1) in Q16. Exact where it
     * matters: the largest Gamma^2 the tick indexes with, gamma2_max - 1
     * (transport_speed_tick), gives an index of at most FW_PHI_SIZE - 2
     * (it reads idx + 1), i.e. (gamma2_max - 1 - 65536) scale <
     * (FW_PHI_SIZE - 1) 2^32; and the product is within 1/1024 of that
     * (the table spans the range it claims) */
    uint64_t prod = (uint64_t)(uint32_t)sc[SC_SCALE] * (uint32_t)(sc[SC_G2MAX] - 65536),
             top = (uint64_t)(uint32_t)sc[SC_SCALE] * (uint32_t)(sc[SC_G2MAX] - 1 - 65536),
             want = (uint64_t)(FW_PHI_SIZE - 1) << 32;
    if (top >= want || prod > want + (want >> COEFF_SCALE_TOL_LOG2) || prod < want - (want >> COEFF_SCALE_TOL_LOG2)) {
        return COEFF_BAD_SCALAR;
    }
    return COEFF_OK;
}

/* Band word k (0..COEFF_SET_BAND_WORDS - 1) of s; a version 1 blob has
 * none (all 0). */
static int32_t band_word(const coeff_src *s, uint32_t k)
{
    return s->len == COEFF_SET_BYTES ? (int32_t)pw(s, COEFF_SET_W_BANDS + k) : 0;
}

/* The bands as coeff_bounds.h says: every word the background reads. */
static coeff_status check_bands(const coeff_src *s)
{
    uint32_t n = (uint32_t)band_word(s, 0);
    int32_t f0 = band_word(s, 1), step = band_word(s, 2), e = band_word(s, 3);
    int32_t f_ref = (int32_t)pw(s, COEFF_SET_W_SCALARS + 5), g2max = (int32_t)pw(s, COEFF_SET_W_SCALARS + 6);
    if (n > COEFF_BAND_STEPS_MAX) {
        return COEFF_BAD_BANDS;
    }
    if (n == 0 ? (f0 | step | e) != 0
               : !in_range(f0, COEFF_FREF_MIN, f_ref) || !in_range(e, COEFF_E_MIN, COEFF_E_MAX) || step < 0 ||
                     (step == 0 && n > 1) || (int64_t)f0 + (int64_t)step * (n - 1) > f_ref) {
        return COEFF_BAD_BANDS;
    }
    for (uint32_t k = 0; k < COEFF_SET_BAND_STEPS; k++) {
        int32_t prev_lo = 0;
        bool unused = k >= n;
        for (uint32_t j = 0; j < COEFF_SET_BAND_SLOTS; j++) {
            uint32_t w = 4u + 3u * (COEFF_SET_BAND_SLOTS * k + j);
            int32_t kind = band_word(s, w), lo = band_word(s, w + 1), hi = band_word(s, w + 2);
            if (kind == 0 || unused) {
                unused = true; /* the rest of the step unused too */
                if ((kind | lo | hi) != 0) {
                    return COEFF_BAD_BANDS;
                }
                continue;
            }
            if (!in_range(kind, 1, COEFF_BAND_KIND_MAX) || lo < COEFF_BAND_G2_MIN || lo < prev_lo || hi <= lo ||
                hi > g2max) {
                return COEFF_BAD_BANDS;
            }
            prev_lo = lo;
        }
    }
    return COEFF_OK;
}

/* A checked blob into out (the sine table the firmware's own). */
static void fill(const coeff_src *s, uint32_t tick_hz, fw_coeffs *out)
{
    out->tick_hz = tick_hz;
    out->n_modes = pw(s, 0);
    for (uint32_t r = 0; r < FW_MAX_MODES; r++) {
        int32_t m[COEFF_SET_MODE_WORDS];
        read_mode(s, r, m);
        out->mode[r] = (fw_mode_coeffs){m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10]};
    }
    out->kd = (int32_t)pw(s, COEFF_SET_W_KD);
    out->cl_q30 = (int32_t)pw(s, COEFF_SET_W_KD + 1);
    out->resp_step_cHz = (int32_t)pw(s, COEFF_SET_W_KD + 2);
    for (uint32_t i = 0; i < FW_RESP_SIZE; i++) {
        out->resp[i][0] = (int32_t)pw(s, COEFF_SET_W_RESP + 2 * i);
        out->resp[i][1] = (int32_t)pw(s, COEFF_SET_W_RESP + 2 * i + 1);
    }
    int32_t sc[SC_N];
    for (uint32_t k = 0; k < SC_N; k++) {
        sc[k] = (int32_t)pw(s, COEFF_SET_W_SCALARS + k);
    }
    out->sin_alpha_q30 = sc[SC_SIN];
    out->g_lsb_a = sc[SC_G];
    out->restitution_q15 = sc[SC_E];
    out->resonance_cHz = sc[SC_RES];
    out->kw_ref_q24 = sc[SC_KW];
    out->f_ref_cHz = sc[SC_FREF];
    out->gamma2_max_q16 = sc[SC_G2MAX];
    out->phi_index_scale = sc[SC_SCALE];
    out->v_ref_um_s_q16 = sc[SC_VREF];
    for (uint32_t i = 0; i < FW_PHI_SIZE; i++) {
        out->phi[i] = pw(s, COEFF_SET_W_PHI + i);
    }
    int32_t *b = (int32_t *)(void *)&out->bands;
    for (uint32_t k = 0; k < COEFF_SET_BAND_WORDS; k++) {
        b[k] = band_word(s, k);
    }
    for (uint32_t i = 0; i < FW_SINE_SIZE + 1; i++) {
        out->sine[i] = fw_coeffs_default.sine[i];
    }
}

static coeff_status run(const coeff_src *s, uint32_t tick_hz, fw_coeffs *out, coeff_blob_info *info)
{
    uint32_t crc = 0;
    coeff_status st = check_header(s, tick_hz, &crc);
    if (st == COEFF_OK) {
        st = check_modes(s);
    }
    if (st == COEFF_OK) {
        st = check_scalars(s, tick_hz);
    }
    if (st == COEFF_OK) {
        st = check_tables(s); /* after f_ref's own check */
    }
    if (st == COEFF_OK) {
        st = check_bands(s); /* after f_ref's and gamma2_max's */
    }
    if (st != COEFF_OK) {
        return st;
    }
    if (out) {
        fill(s, tick_hz, out);
    }
    if (info) {
        *info = (coeff_blob_info){tick_hz, word_at(s, 20), crc, pw(s, COEFF_SET_W_SCALARS + SC_RES),
                                  s->len == COEFF_SET_BYTES};
    }
    return COEFF_OK;
}

coeff_status coeff_blob_check(const coeff_src *src, uint32_t tick_hz, coeff_blob_info *info)
{
    FW_ASSERT(src != 0 && (src->mem != 0 || (src->header != 0 && src->image != 0)));
    return run(src, tick_hz, NULL, info);
}

coeff_status coeff_blob_parse(const coeff_src *src, uint32_t tick_hz, fw_coeffs *out, coeff_blob_info *info)
{
    FW_ASSERT(src != 0 && (src->mem != 0 || (src->header != 0 && src->image != 0)));
    return run(src, tick_hz, out, info);
}

/* ---- the payload of a fw_coeffs (for the built-in set's CRC) ---- */

uint32_t coeff_blob_payload_word(const fw_coeffs *c, uint32_t i)
{
    FW_ASSERT(c != 0);
    if (i == 0) {
        return c->n_modes;
    }
    if (i < COEFF_SET_W_KD) {
        const fw_mode_coeffs *m = &c->mode[(i - 1) / COEFF_SET_MODE_WORDS];
        const int32_t v[COEFF_SET_MODE_WORDS] = {m->a11, m->a12, m->a21, m->a22, m->b1, m->b2,
                                                 m->w,   m->kp,  m->kq,  m->lp,  m->lq};
        return (uint32_t)v[(i - 1) % COEFF_SET_MODE_WORDS];
    }
    if (i < COEFF_SET_W_RESP) {
        const int32_t v[3] = {c->kd, c->cl_q30, c->resp_step_cHz};
        return (uint32_t)v[i - COEFF_SET_W_KD];
    }
    if (i < COEFF_SET_W_SCALARS) {
        return (uint32_t)c->resp[(i - COEFF_SET_W_RESP) / 2][(i - COEFF_SET_W_RESP) % 2];
    }
    if (i < COEFF_SET_W_PHI) {
        const int32_t v[9] = {c->sin_alpha_q30, c->g_lsb_a,        c->restitution_q15, c->resonance_cHz, c->kw_ref_q24,
                              c->f_ref_cHz,     c->gamma2_max_q16, c->phi_index_scale, c->v_ref_um_s_q16};
        return (uint32_t)v[i - COEFF_SET_W_SCALARS];
    }
    if (i < COEFF_SET_W_BANDS) {
        return c->phi[i - COEFF_SET_W_PHI];
    }
    if (i < COEFF_SET_PAYLOAD_WORDS) {
        const int32_t *b = (const int32_t *)(const void *)&c->bands;
        return (uint32_t)b[i - COEFF_SET_W_BANDS];
    }
    return 0;
}

uint32_t coeff_blob_payload_crc(const fw_coeffs *c)
{
    uint32_t crc = 0;
    for (uint32_t i = 0; i < COEFF_SET_PAYLOAD_WORDS; i++) {
        uint32_t v = coeff_blob_payload_word(c, i);
        uint8_t b[4];
        le_put32(b, v);
        crc = crc32_update(crc, b, 4);
    }
    return crc;
}

coeff_status coeff_blob_check_image(const fw_coeffs *img, uint32_t tick_hz)
{
    if (!img || img->tick_hz != tick_hz) {
        return COEFF_BAD_TICK;
    }
    for (uint32_t i = 0; i < FW_SINE_SIZE + 1; i++) {
        if (img->sine[i] != fw_coeffs_default.sine[i]) {
            return COEFF_BAD_TABLE;
        }
    }
    return COEFF_OK;
}
