/* fixed.h - fixed-point helpers for the tick.
 *
 * Right shifts of negative values are arithmetic (GCC and Clang define it
 * so; C11 leaves it to the implementation): a >> n is floor(a / 2^n).
 * Products of two int32 go through int64 (one SMULL on a Cortex-M4). */
#ifndef FW_FIXED_H
#define FW_FIXED_H

#include <stdint.h>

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
    if (*x < target)
        *x = (target - *x > step) ? *x + step : target;
    else if (*x > target)
        *x = (*x - target > step) ? *x - step : target;
}

static inline void fx_slew64u(uint64_t *x, uint64_t target, uint64_t step)
{
    if (*x < target)
        *x = (target - *x > step) ? *x + step : target;
    else if (*x > target)
        *x = (*x - target > step) ? *x - step : target;
}

/* One Newton step towards the reciprocal: r' = r (2 - x r), where x r is
 * 1.0 at (x * r) >> xr_shift = 2^30. Converges quadratically for
 * 0 < x r < 2; tracks a slowly moving x with one step per tick, so the
 * tick never divides. */
static inline int32_t fx_recip_step(int32_t r, int32_t x, int xr_shift)
{
    int64_t xr = ((int64_t)x * r) >> xr_shift;         /* ~ 2^30 */
    int64_t t = ((int64_t)1 << 31) - xr;               /* 2 - x r, Q30 */
    return fx_sat64(((int64_t)r * t) >> 30);
}

#endif
