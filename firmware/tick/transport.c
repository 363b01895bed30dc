/* transport.c - see transport.h. */
#include "firmware/tick/transport.h"

#include "firmware/base/assert.h"
#include "firmware/base/fixed.h"

/* 2^30 / (2 pi) */
#define INV_TWO_PI_Q30 170891319u

/* cold as transport_init: BACKGROUND, once a millisecond, built for size */
__attribute__((cold)) void transport_set_frequency(transport_state *t, const fw_coeffs *c, uint32_t f_cHz)
{
    FW_ASSERT(t != 0 && c != 0 && c->f_ref_cHz > 0);
    uint32_t f_ref = (uint32_t)c->f_ref_cHz;
    if (f_cHz < TRANSPORT_F_MIN_CHZ) {
        f_cHz = TRANSPORT_F_MIN_CHZ; /* below 1 Hz nothing moves; keep the factors finite */
    }
    /* f_ref / f in Q8.24, at most inv_u_max_q24 (transport_init: 128 - 2^-24,
     * and what keeps the speed v_ref * Phi * f_ref / f within 30 bits for
     * every Phi of the table; 45.8 here, so below 10.9 Hz) it saturates.
     * That changes no output: it only scales the speed, and there Gamma < 1
     * for any amplitude the estimator holds (below 2.9 mm, Gamma = 1 needs
     * f above 18 Hz), so the speed is 0 either way. */
    uint64_t inv_u = ((uint64_t)f_ref << 24) / f_cHz;
    t->inv_u_q24 = inv_u > (uint64_t)t->inv_u_max_q24 ? t->inv_u_max_q24 : (int32_t)inv_u;
    /* 1 / w = 100 / (2 pi f_cHz) s in Q0.31, straight from f (not through
     * the saturated f_ref / f): 0.16 s at 1 Hz, below 1 for f >= 0.16 Hz;
     * truncation error below 2^-31 s. */
    t->inv_w_q31 = (int32_t)(((uint64_t)INV_TWO_PI_Q30 * 200u) / f_cHz);
    /* kw = kw_ref (f / f_ref)^4, u = f / f_ref in Q2.30: u^4 must stay
     * below 2, so f is taken at most 1.125 f_ref (u^4 = 1.6; 562.5 Hz,
     * above any fmax_cHz the configuration allows) */
    uint32_t f_u = f_cHz > f_ref + f_ref / 8u ? f_ref + f_ref / 8u : f_cHz;
    int32_t u = (int32_t)(((uint64_t)f_u << 30) / f_ref);
    int32_t u2 = fx_mul(u, u, 30), u4 = fx_mul(u2, u2, 30);
    t->kw_q24 = fx_mul(c->kw_ref_q24, u4, 30);
}

/* for transport_init and transport_amplitude_cum (BACKGROUND both) */
static uint64_t isqrt64(uint64_t x)
{
    return fx_isqrt64(x);
}

/* cold: INIT/BACKGROUND, seldom (a start, a coefficient set): built for
 * size, as the boards build the modules the tick never runs */
__attribute__((cold)) void transport_init(transport_state *t, const fw_coeffs *c, uint32_t f_cHz)
{
    FW_ASSERT(t != 0 && c != 0 && c->f_ref_cHz > 0 && c->tick_hz > 0); /* a checked set's (coeff_blob.h) */
    *t = (transport_state){0};
    /* the largest f_ref / f for which v_ref * Phi_max * (f_ref / f) (Q8
     * um/s, transport_speed_tick) stays below 2^30, the speed filters'
     * bound (transport.h), for any set the check accepts */
    uint32_t phi_max = 1;
    for (int i = 0; i < FW_PHI_SIZE; i++) {
        if (c->phi[i] > phi_max) {
            phi_max = c->phi[i];
        }
    }
    uint64_t v_max_q8 = (uint64_t)fx_mulhi(c->v_ref_um_s_q16, (int32_t)phi_max) + 1u;
    uint64_t lim = ((uint64_t)1 << 54) / v_max_q8;
    t->inv_u_max_q24 = lim > (uint64_t)INT32_MAX ? INT32_MAX : (int32_t)lim;
    /* The part's factors (tick_hz in 20..50 kHz, codegen's range). An
     * acceleration a (LSB_A = 2^-12 m/s^2) moves a * 2^-12 / tick_hz^2 m
     * per tick^2, a * 2^32 / tick_hz^2 in Q8 LSB_Z (2^-44 m): kg = 2^57 /
     * tick_hz^2 (9.0e7 at 40 kHz) in Q25, for a below 2^23 LSB_A. */
    uint64_t tick = c->tick_hz;
    t->kg_q25 = (int32_t)(((uint64_t)1 << 57) / (tick * tick));
    t->g2_q8 = fx_mulhi(c->g_lsb_a << 7, t->kg_q25);
    /* ydot (2^-21 m/s) vertical: sin(alpha) ydot 2^-21 / tick_hz m per
     * tick, sin(alpha) ydot 2^23 / tick_hz in Q8 LSB_Z: k = sin_q30 2^16 /
     * tick_hz in Q23 (4.6e8 at 15 deg, 40 kHz) */
    t->kvz_q23 = (int32_t)(((uint64_t)(uint32_t)c->sin_alpha_q30 << 16) / tick);
    /* horizontal: cos(alpha) ydot 2^-21 m/s = cos(alpha) ydot 1e6 * 256 /
     * 2^21 um/s Q8: k = cos 8000000 in Q16; the acceleration per tick,
     * cos(alpha) a 2^-12 / tick_hz m/s = cos(alpha) a 62500 / tick_hz
     * um/s Q8: k = cos 62500 * 2^16 / tick_hz in Q16 */
    uint64_t s = (uint32_t)c->sin_alpha_q30;
    uint64_t cos_q30 = isqrt64(((uint64_t)1 << 60) - s * s);
    if (cos_q30 > ((uint64_t)1 << 30)) {
        cos_q30 = (uint64_t)1 << 30; /* (never: s is positive; for EVA, which loses the root's bound) */
    }
    t->kvh_q16 = (int32_t)((cos_q30 * 8000000u) >> 30);
    t->kah_q16 = (int32_t)(((cos_q30 * 4096000000u) / tick) >> 30);
    transport_set_frequency(t, c, f_cHz);
    t->stage = TRANSPORT_STICK;
}

/* n / x in Q16 for 0 <= n <= x, x > 0, without a division: x = m 2^k
 * with m in [1, 2) (one CLZ), 1 / m from the line 1.4571 - m / 2 (the
 * best line: within 6.1 %; 6.6 % with the truncations). For the instants
 * within a tick, where 7 % of a tick is 0.06 mm/s of a separation's
 * horizontal velocity (0.2 % of a bounce's) and 0.3 % of an impact's. */
__attribute__((noinline)) static int32_t frac_q16(int32_t n, int32_t x)
{
    int sh = __builtin_clz((uint32_t)x) - 1;                    /* x << sh in [2^30, 2^31) */
    uint32_t m = (uint32_t)x << sh;                             /* m in Q30 */
    int32_t r = 1564530960 - (int32_t)((m >> 1) & 0x3FFFFFFFu); /* 1 / m, Q30 (the mask: a no-op, for EVA) */
    uint32_t q = (uint32_t)(((uint64_t)((uint32_t)n << sh) * (uint32_t)r) >> 44); /* Q30 * Q30 -> Q16 */
    return q < 65536u ? (int32_t)q : 65536;
}

/* The platform's vertical velocity, Q8 LSB_Z per tick (ydot below 2^23,
 * the bound coeff_bounds.h gives any accepted set: below 2^29 at 40 kHz,
 * 15 deg). (ydot 2^7 k) >> 30 rather than (ydot 2^9 k) >> 32: 2 LSB of a
 * Q8 velocity, nothing. */
static inline int32_t platform_vz(const transport_state *t, int32_t ydot)
{
    return fx_mulhi(ydot * 128, t->kvz_q23) * 4;
}

/* The part leaves the platform (stick -> flight), the contact acceleration
 * k having crossed zero since the last tick's k_prev: tau of a tick ago,
 * k taken linear between the ticks. Vertically it starts at the tick with
 * the platform's velocity (to second order: both fall at g in between);
 * horizontally it keeps the platform's velocity at the crossing, the
 * tick's less the horizontal acceleration over tau (at -g cot(alpha) a
 * tick is 0.9 mm/s at 40 kHz: 2 to 4 % of a bounce's speed). */
static void separate(transport_state *t, const fw_coeffs *c, int32_t y, int32_t ydot, int32_t accel, int32_t k,
                     int32_t k_prev)
{
    int32_t tau = k_prev > 0 ? frac_q16(-k, k_prev - k) : 0;
    int32_t vh = (int32_t)(fx_mul64(ydot, t->kvh_q16) >> 16);
    int32_t ah = (int32_t)(fx_mul64(accel, t->kah_q16) >> 16);
    vh -= (int32_t)(fx_mul64(ah, tau) >> 16);
    t->vh_q8 = fx_clamp(vh, -TRANSPORT_VH_MAX, TRANSPORT_VH_MAX);
    t->z_launch = fx_mulhi(y, c->sin_alpha_q30);
    t->rise_q4 = 0;
    t->v_q8 = fx_clamp(platform_vz(t, ydot), -TRANSPORT_VEL_MAX, TRANSPORT_VEL_MAX);
    t->air_cycles = 0;
    t->stage = TRANSPORT_FLIGHT;
}

/* The gap turned negative this tick (depth = -gap LSB_Z): an impact if the
 * part closes on the platform, else rounding while it rises (the part is
 * put on the surface). The impact's instant within the tick from depth /
 * closing speed; there the relative velocity is reversed and scaled by e,
 * then carried to the tick under the relative acceleration -G; a rebound
 * that would last under two ticks (2 u / G < 2) is a rest. Returns the
 * new vertical velocity (the caller checks the bounds). */
static int32_t land(transport_state *t, const fw_coeffs *c, int32_t z, int32_t ydot, int32_t k, int32_t v,
                    int32_t depth)
{
    int32_t vz = platform_vz(t, ydot);
    int32_t vrel = v - vz;
    t->z_launch = z;
    t->rise_q4 = 0;
    if (vrel >= 0) {
        return v; /* rising from it: no landing (a landing closes the gap) */
    }
    /* g + z'' per tick^2 (Q8); k held to +-2^23 LSB_A (2048 m/s^2) */
    int32_t g_rel = fx_mulhi(fx_clamp(k, -(1 << 23), 1 << 23) * 128, t->kg_q25);
    int32_t s = -vrel;
    int32_t tau = depth < (s >> 8) ? frac_q16(depth * 256, s) : 65536;
    int32_t gt = (int32_t)(fx_mul64(g_rel, tau) >> 16);
    int32_t vc = vrel + gt; /* at the crossing */
    int32_t u = (int32_t)(fx_mul64(vc < 0 ? -vc : 0, c->restitution_q15) >> 15);
    if (g_rel > 0 && u < g_rel) {
        t->stage = TRANSPORT_STICK; /* at rest: the rebound tail is under 2 / (1 - e) ticks */
        return 0;
    }
    t->stage = TRANSPORT_IMPACT;
    t->rise_q4 = (int32_t)(fx_mul64(u - (gt >> 1), tau) >> 20); /* u tau - G tau^2 / 2, Q8 -> Q4 */
    /* saturated: with ydot up to 2^23 (coeff_bounds.h) and sin(alpha)
     * near 1, vz reaches 1.8e9 (the caller lands anything beyond
     * TRANSPORT_VEL_MAX) */
    return fx_sat64((int64_t)vz + (u - gt));
}

void transport_part_tick(transport_state *t, const fw_coeffs *c, int32_t y, int32_t ydot, int32_t accel, bool new_cycle)
{
    /* the contact acceleration g + z'' (LSB_A; z'' = sin(alpha) accel) */
    int32_t k = c->g_lsb_a + fx_mulhi(accel * 4, c->sin_alpha_q30);
    int32_t k_prev = t->k_prev;
    t->k_prev = k;
    if (t->stage == TRANSPORT_STICK) {
        if (k < 0) {
            separate(t, c, y, ydot, accel, k, k_prev);
        }
        return;
    }
    int32_t z = fx_mulhi(y, c->sin_alpha_q30); /* LSB_Z */
    if (new_cycle && t->air_cycles < 255u) {
        t->air_cycles++;
    }
    /* ballistic, exact at the ticks for constant g (the height's Q4 drops
     * under 1/16 LSB_Z a tick: 1 pm) */
    int32_t rise = t->rise_q4 + ((t->v_q8 - (t->g2_q8 >> 1)) >> 4);
    int32_t v = t->v_q8 - t->g2_q8;
    int32_t gap = t->z_launch - z + (rise >> 4);
    if (gap < 0) {
        v = land(t, c, z, ydot, k, v, -gap);
        if (t->stage == TRANSPORT_STICK) {
            return;
        }
        rise = t->rise_q4;
    }
    if (rise > TRANSPORT_RISE_MAX || rise < -TRANSPORT_RISE_MAX || v > TRANSPORT_VEL_MAX || v < -TRANSPORT_VEL_MAX) {
        /* no real part flies so far from the platform: the estimated
         * motion is far off (a misconfigured sensor zero, say). Land the
         * estimate; it also keeps the state within its bounds. */
        t->stage = TRANSPORT_STICK;
        t->rise_q4 = 0;
        t->v_q8 = 0;
        return;
    }
    t->rise_q4 = rise;
    t->v_q8 = v;
}

void transport_gamma_tick(transport_state *t, int32_t y, int32_t ydot)
{
    /* A^2 = y^2 + (ydot / w)^2 in 2^-48 m^2, from components in 2^-30 m
     * (ydot is m/s * 2^21, below 2^23 for any accepted set (coeff_bounds.h):
     * shifted to 2^29, times 1/w in Q0.31, >> 32 and times 4 gives 2^-30
     * m, to 4 LSB: 4 nm); amplitudes below 2.9 mm keep A^2 within 31 bits */
    int32_t y30 = y >> 8;
    int32_t z30 = fx_mulhi(ydot * 256, t->inv_w_q31) * 4;
    int32_t a2 = (int32_t)((uint64_t)(fx_mul64(y30, y30) + fx_mul64(z30, z30)) >> 12);
    t->amp2 = a2;
    int64_t g2l = fx_mul64(a2, t->kw_q24) >> 24;
    int32_t g2 = g2l > INT32_MAX ? INT32_MAX : (int32_t)g2l;
    t->gamma2_q16 = g2;
}

void transport_speed_tick(transport_state *t, const fw_coeffs *c)
{
    int32_t g2 = t->gamma2_q16;
    /* Phi by linear interpolation in Gamma^2 (clamped to the table) */
    int32_t phi = 0;
    t->out_of_table = g2 >= c->gamma2_max_q16;
    if (g2 > 65536) {
        if (t->out_of_table) {
            g2 = c->gamma2_max_q16 - 1;
        }
        uint32_t pos = (uint32_t)(fx_mul64(g2 - 65536, c->phi_index_scale) >> 16); /* Q16 index */
        uint32_t idx = pos >> 16;
        int32_t frac = (int32_t)(pos & 0xFFFFu);
        int32_t p0 = (int32_t)c->phi[idx], p1 = (int32_t)c->phi[idx + 1]; /* Phi < 128: Q8.24 fits */
        phi = p0 + (int32_t)(fx_mul64(p1 - p0, frac) >> 16);
    }
    /* v = v_ref * Phi * (f_ref / f): um/s in Q8 */
    int32_t v_ref_q8 = fx_mulhi(c->v_ref_um_s_q16, phi);
    int32_t v_q8 = (int32_t)(fx_mul64(v_ref_q8, t->inv_u_q24) >> 24);
    t->speed_table_q8 += (v_q8 - t->speed_table_q8) >> TRANSPORT_SPEED_FILTER_SHIFT;
    /* a bouncing part carries its own speed; else the table's motion */
    int32_t v_est = transport_bouncing(t) ? t->vh_q8 : v_q8;
    t->speed_q8 += (v_est - t->speed_q8) >> TRANSPORT_SPEED_FILTER_SHIFT;
    /* the distance from the unfiltered speed: the filter's lag would
     * otherwise cost tau * (change in speed) of distance for good */
    t->distance_acc += v_est * (int64_t)TRANSPORT_SPEED_EVERY;
}

int32_t transport_speed_cmm_s(const transport_state *t)
{
    /* Q8 um/s -> 0.01 mm/s = 10 um/s */
    return (int32_t)(((int64_t)t->speed_q8 + 1280) / 2560);
}

/* BACKGROUND helpers, cold (built for size) as transport_init */
__attribute__((cold)) int32_t transport_distance_um(const transport_state *t, uint32_t tick_hz)
{
    return fx_sat64(t->distance_acc / ((int64_t)256 * tick_hz));
}

__attribute__((cold)) int32_t transport_amplitude_cum(const transport_state *t)
{
    /* sqrt(A^2 * 2^16): A^2 in 2^-48 m^2, so the root is A in 2^-32 m */
    uint64_t r = isqrt64((uint64_t)(t->amp2 > 0 ? t->amp2 : 0) << 16);
    /* 0.01 um = 1e-8 m: A * 1e8 / 2^32 */
    return (int32_t)((r * 100000000u + ((uint64_t)1 << 31)) >> 32);
}
