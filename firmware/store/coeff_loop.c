/* coeff_loop.c - see coeff_loop.h. */
#include "firmware/store/coeff_loop.h"

#include <stddef.h>

#include "firmware/base/assert.h"
#include "firmware/store/coeff_bounds.h"

enum { DIM = 2 * COEFF_LOOP_MODES, MANT_BITS = 29 };

/* a matrix value = m[i][j] 2^e, |m| < 2^MANT_BITS */
typedef struct {
    int32_t m[DIM][DIM];
    int32_t e;
} bfp;

/* BACKGROUND only, one check at a time: not on the stack */
static bfp X, Y;

static int64_t mag(int64_t v)
{
    return v < 0 ? -v : v;
}

/* the shift that brings big below 2^MANT_BITS */
static int32_t shift_for(int64_t big)
{
    int32_t s = 0;
    while ((big >> s) >= ((int64_t)1 << MANT_BITS)) {
        s++;
    }
    return s;
}

/* The loop matrix's entry (i, j) in 2^-31 (below 2^43): A_ij - (A L)_i C_j,
 * al already shifted by s1 (see below). */
static int64_t loop_entry(const int32_t m[][COEFF_LOOP_WORDS], const int64_t *al, const int32_t *k, int32_t s1,
                          uint32_t i, uint32_t j)
{
    int64_t aij = i / 2 == j / 2 ? m[i / 2][2 * (i % 2) + (j % 2)] : 0;
    return aij - ((al[i] * k[j]) >> (50 - s1));
}

/* (x x)_ij: products below 2^58, sums of 8 below 2^61 */
static int64_t sq_entry(const bfp *x, uint32_t d, uint32_t i, uint32_t j)
{
    int64_t s = 0;
    for (uint32_t k = 0; k < d; k++) {
        s += (int64_t)x->m[i][k] * x->m[k][j];
    }
    return s;
}

/* y = x x, renormalised (two passes: the largest entry, then the
 * mantissas). false if it is zero. */
static bool square(const bfp *x, bfp *y, uint32_t d)
{
    int64_t big = 0;
    for (uint32_t i = 0; i < d; i++) {
        for (uint32_t j = 0; j < d; j++) {
            int64_t v = mag(sq_entry(x, d, i, j));
            big = v > big ? v : big;
        }
    }
    int32_t s = shift_for(big);
    for (uint32_t i = 0; i < d; i++) {
        for (uint32_t j = 0; j < d; j++) {
            y->m[i][j] = (int32_t)(sq_entry(x, d, i, j) >> s);
        }
    }
    y->e = 2 * x->e + s;
    return big != 0;
}

/* X = A - (A L) C in block floating point (the corrected loop the
 * observer iterates with the sensor on); false if it is zero. */
static bool loop_matrix(const int32_t m[][COEFF_LOOP_WORDS], uint32_t n, bfp *x)
{
    const uint32_t d = 2 * n;
    /* A L (A Q1.31 times l, |l| <= 2^29): |a l| < 2^60, two of them
     * < 2^61; real value al 2^-59 (l in 2^-28 LSB_Y per LSB_A: e 16 >> 32) */
    int64_t al[DIM];
    int32_t k[DIM];
    for (size_t r = 0; r < n; r++) {
        const int32_t *w = m[r];
        al[2 * r] = (int64_t)w[0] * w[9] + (int64_t)w[1] * w[10];
        al[2 * r + 1] = (int64_t)w[2] * w[9] + (int64_t)w[3] * w[10];
        k[2 * r] = w[7]; /* C: k 2^-22 LSB_A per LSB_Y */
        k[2 * r + 1] = w[8];
    }
    /* al below 2^31 (shifted by s1 <= 30): al k < 2^62, in units of
     * 2^(s1 - 81); A's entries in 2^-31: the product shifted right by
     * 50 - s1 (at least 20) */
    int64_t big = 0;
    for (uint32_t i = 0; i < d; i++) {
        big = mag(al[i]) > big ? mag(al[i]) : big;
    }
    int32_t s1 = 0;
    while ((big >> s1) >= ((int64_t)1 << 31)) {
        s1++;
    }
    for (uint32_t i = 0; i < d; i++) {
        al[i] >>= s1;
    }
    big = 0;
    for (uint32_t i = 0; i < d; i++) {
        for (uint32_t j = 0; j < d; j++) {
            int64_t v = mag(loop_entry(m, al, k, s1, i, j));
            big = v > big ? v : big;
        }
    }
    if (big == 0) {
        return false;
    }
    int32_t s = shift_for(big);
    for (uint32_t i = 0; i < d; i++) {
        for (uint32_t j = 0; j < d; j++) {
            x->m[i][j] = (int32_t)(loop_entry(m, al, k, s1, i, j) >> s);
        }
    }
    x->e = -31 + s;
    return true;
}

/* ||X^N||_inf < 1/2 for N = 2^LOG2_N, by squaring (X and Y both used). */
static bool power_below_half(bfp *x, bfp *y, uint32_t d)
{
    /* stop early once clearly growing or gone */
    for (uint32_t step = 0; step < COEFF_LOOP_LOG2_N; step++) {
        if (!square(x, y, d)) {
            return true; /* nilpotent */
        }
        bfp *t = x;
        x = y;
        y = t;
        if (x->e > 64) {
            return false; /* growing: far beyond 1 */
        }
        if (x->e < -(MANT_BITS + 4 + 64)) {
            return true; /* below 2^-64 */
        }
    }
    /* ||x||_inf = max row sum |m| 2^e (< 2^32 2^e) against 1/2 */
    int64_t row_max = 0;
    for (uint32_t i = 0; i < d; i++) {
        int64_t sum = 0;
        for (uint32_t j = 0; j < d; j++) {
            sum += mag(x->m[i][j]);
        }
        row_max = sum > row_max ? sum : row_max;
    }
    /* row_max 2^e < 2^-1 <=> row_max < 2^(-1 - e) */
    int32_t lim = -1 - x->e;
    if (lim <= 0) {
        return false;
    }
    return lim >= 40 || row_max < ((int64_t)1 << lim);
}

bool coeff_loop_stable(const int32_t m[][COEFF_LOOP_WORDS], uint32_t n)
{
    FW_ASSERT(m != 0 && n >= 1 && n <= COEFF_LOOP_MODES);
    if (!loop_matrix(m, n, &X)) {
        return true; /* the zero matrix */
    }
    return power_below_half(&X, &Y, 2 * n);
}

/* ---- one mode's gain from the input to its states ---- */

uint32_t coeff_mode_state_bound(const int32_t *m)
{
    FW_ASSERT(m != 0);
    /* T = sum_j ||A^j||_inf, A^j iterated in Q30 (|entries| <= 2^31 while
     * they decay; a growing one is refused), each norm rounded up into T
     * (Q16); the truncations of 2^17 products add under 2^-13 of T, the
     * tail after 2^-20 under 2^-20 / (1 - rho) of it: 1/256 covers both */
    int64_t p[2][2] = {{1 << 30, 0}, {0, 1 << 30}};
    uint64_t t = 0;
    bool settled = false;
    for (uint32_t j = 0; j < COEFF_GAIN_STEPS_MAX; j++) {
        int64_t r0 = mag(p[0][0]) + mag(p[0][1]), r1 = mag(p[1][0]) + mag(p[1][1]);
        int64_t n = r0 > r1 ? r0 : r1; /* Q30 */
        if (n > ((int64_t)1 << 32)) {
            return 0; /* a transient beyond 4: no near-rotation */
        }
        t += ((uint64_t)n + (1u << 14) - 1u) >> 14;
        if (n < (1 << 10)) {
            settled = true;
            break;
        }
        int64_t q[2][2];
        for (size_t a = 0; a < 2; a++) {
            for (size_t b = 0; b < 2; b++) {
                q[a][b] = ((int64_t)m[2 * a] * p[0][b] + (int64_t)m[2 * a + 1] * p[1][b]) >> 31;
            }
        }
        for (uint32_t a = 0; a < 2; a++) {
            for (uint32_t b = 0; b < 2; b++) {
                p[a][b] = q[a][b];
            }
        }
    }
    if (!settled) {
        return 0;
    }
    t += (t >> 8) + 1u; /* t < 2^17 2^18 = 2^35 */
    /* The drive is a sine of slowly ramped amplitude U (drive.c): the
     * states' peak is the response's peak |H| U, which for a mode (a
     * damped rotation in the normalised p, q) is T max|b| 2^-31 / 2 (the
     * sine is half of its resonant exponential): <= 2^28 (the observer's
     * state bound). T b U 2^-32 = t b8 U 2^(8 - 16 - 32) <= 2^28 <=>
     * t b8 <= 2^68 / U */
    uint64_t b = (uint64_t)(mag(m[4]) > mag(m[5]) ? mag(m[4]) : mag(m[5]));
    uint64_t b8 = (b + 255u) >> 8; /* at most 2^22 */
    if (t * b8 > ((uint64_t)1 << 63) / COEFF_U_ABS_MAX * 32u) {
        return 0;
    }
    /* the bound itself: t b8 U 2^-40 (t b8 < 2^68 / U: the product fits
     * after the shift by 20) */
    uint64_t x = (((t * b8) >> 20) * COEFF_U_ABS_MAX >> 20) + 1u;
    return x > ((uint64_t)1 << 28) ? (uint32_t)1 << 28 : (uint32_t)x;
}
