/* fixed.h - fixed-point helpers for the tick.
 *
 * Right shifts of negative values are arithmetic (GCC and Clang define it
 * so; C11 leaves it to the implementation): a >> n is floor(a / 2^n).
 * Products of two int32 go through int64 (one SMULL on a Cortex-M4). */
#ifndef FW_FIXED_H
#define FW_FIXED_H

#include <stdint.h>

#include "firmware/base/assert.h"

/* The 32 x 32 -> 64 product and multiply-accumulate: one SMULL / SMLAL
 * on a Cortex-M4. GCC, seeing a loop-invariant operand, sometimes widens
 * it to 64 bits and emits a three-instruction 64 x 64 multiply instead, so
 * on ARM they are written out; elsewhere (host-sim) plain C. The results
 * are the same. */
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_7M__)
static inline int64_t fx_mul64(int32_t a, int32_t b)
{
    uint32_t lo;
    int32_t hi;
    __asm__("smull %0, %1, %2, %3" : "=r"(lo), "=r"(hi) : "r"(a), "r"(b));
    return (int64_t)(((uint64_t)(uint32_t)hi << 32) | lo);
}

static inline int64_t fx_mac64(int64_t acc, int32_t a, int32_t b)
{
    uint32_t lo = (uint32_t)acc;
    int32_t hi = (int32_t)(acc >> 32);
    __asm__("smlal %0, %1, %2, %3" : "+r"(lo), "+r"(hi) : "r"(a), "r"(b));
    return (int64_t)(((uint64_t)(uint32_t)hi << 32) | lo);
}

/* (a * b) >> 32: one SMMUL */
static inline int32_t fx_mulhi(int32_t a, int32_t b)
{
    int32_t r;
    __asm__("smmul %0, %1, %2" : "=r"(r) : "r"(a), "r"(b));
    return r;
}

/* acc + ((a * b) >> 32): one SMMLA */
static inline int32_t fx_machi(int32_t acc, int32_t a, int32_t b)
{
    int32_t r;
    __asm__("smmla %0, %1, %2, %3" : "=r"(r) : "r"(a), "r"(b), "r"(acc));
    return r;
}
#else
static inline int64_t fx_mul64(int32_t a, int32_t b)
{
    return (int64_t)a * (int64_t)b;
}

static inline int64_t fx_mac64(int64_t acc, int32_t a, int32_t b)
{
    return acc + (int64_t)a * (int64_t)b;
}

static inline int32_t fx_mulhi(int32_t a, int32_t b)
{
    return (int32_t)(((int64_t)a * (int64_t)b) >> 32);
}

static inline int32_t fx_machi(int32_t acc, int32_t a, int32_t b)
{
    return acc + (int32_t)(((int64_t)a * (int64_t)b) >> 32);
}
#endif

/* (a * b) >> s, rounded to nearest (s >= 1) */
static inline int32_t fx_mul(int32_t a, int32_t b, int s)
{
    return (int32_t)(((int64_t)a * b + ((int64_t)1 << (s - 1))) >> s);
}

static inline int32_t fx_clamp(int32_t v, int32_t lo, int32_t hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static inline int32_t fx_sat64(int64_t v)
{
    return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int32_t)v;
}

/* Moves *x towards target by at most step (step >= 0). */
static inline void fx_slew32(int32_t *x, int32_t target, int32_t step)
{
    if (*x < target) {
        *x = (target - *x > step) ? *x + step : target;
    } else if (*x > target) {
        *x = (*x - target > step) ? *x - step : target;
    }
}

static inline void fx_slew32u(uint32_t *x, uint32_t target, uint32_t step)
{
    if (*x < target) {
        *x = (target - *x > step) ? *x + step : target;
    } else if (*x > target) {
        *x = (*x - target > step) ? *x - step : target;
    }
}

/* The reciprocal by Newton's iteration, for a tick that never divides.
 * Fixed point: r is a reciprocal of x when (x * r) >> xr_shift = 2^30
 * ("x r = 1.0"). Both x and r are positive.
 *
 * fx_recip_seed(x, s): a first guess from the position of x's leading one
 * (one CLZ on a Cortex-M4): for x in [2^k, 2^(k+1)), r = 0.75 * 2^(30+s-k),
 * so x r lies in [0.75, 1.5): within 50 % of the reciprocal, from which four
 * Newton steps reach 1.5e-5 (errors 0.5, 0.25, 0.063, 0.0039, 1.5e-5).
 * Saturates at INT32_MAX where the guess does not fit (x below 2^(s+1)).
 * x >= 1. */
static inline int32_t fx_recip_seed(int32_t x, int xr_shift)
{
    int k = 31 - __builtin_clz((uint32_t)(x > 0 ? x : 1));
    int sh = 30 + xr_shift - k - 2; /* 3 << sh = 0.75 * 2^(30+s-k) */
    if (sh > 29) {
        return INT32_MAX;
    }
    return (int32_t)(3u << sh);
}

/* x r in the fixed point above, as int64: 2^30 is 1.0. */
static inline int64_t fx_recip_xr(int32_t r, int32_t x, int xr_shift)
{
    return ((int64_t)x * r) >> xr_shift;
}

/* The Newton step for x r already computed and known to lie in
 * [0.75, 1.5] (xr in [3 * 2^28, 3 * 2^29]): 2 - x r is then in
 * [0.5, 1.25], r' in (0, 1.25 r]: no saturation needed. */
static inline int32_t fx_recip_newton(int32_t r, int32_t xr)
{
    FW_PROVEN(xr >= (3 << 28) && xr <= (3 << 29), "the caller reseeds outside: drive_bus_tick");
    return (int32_t)(fx_mul64(r, (int32_t)(0x80000000u - (uint32_t)xr)) >> 30);
}

/* One Newton step: r' = r (2 - x r). Converges quadratically for
 * 0 < x r < 2; the caller reseeds (fx_recip_seed) when x r is outside
 * [0.75, 1.5], so it is only ever used within 50 %. It can not overflow
 * from any start: x r is saturated to [0, 2], 2 - x r to [2^-30, 2], the
 * result to [1, INT32_MAX], so it is never negative or zero. r, x > 0. */
static inline int32_t fx_recip_step(int32_t r, int32_t x, int xr_shift)
{
    int64_t xr = fx_recip_xr(r, x, xr_shift); /* ~ 2^30 */
    if (xr > ((int64_t)1 << 31) - 1) {
        xr = ((int64_t)1 << 31) - 1;
    }
    if (xr < 0) {
        xr = 0;
    }
    int64_t t = ((int64_t)1 << 31) - xr; /* 2 - x r, Q30, in [1, 2^31] */
    int64_t r2 = ((int64_t)r * t) >> 30;
    return r2 > INT32_MAX ? INT32_MAX : r2 < 1 ? 1 : (int32_t)r2;
}

/* floor(sqrt(x)), bit by bit: 32 iterations, no division. BACKGROUND
 * (about 200 instructions: not for the tick). Out of line (fixed.c): six
 * modules call it, one copy in the image. */
uint64_t fx_isqrt64(uint64_t x);

#endif
