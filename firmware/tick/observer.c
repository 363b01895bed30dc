/* observer.c - see observer.h. */
#include "firmware/tick/observer.h"

#include "firmware/base/assert.h"
#include "firmware/base/fixed.h"

#define ONE_Q30 (1 << 30)

void observer_reset(observer_state *o)
{
    *o = (observer_state){0};
    o->kappa_r = ONE_Q30;
    o->demod_shift = OBSERVER_DEMOD_SHIFT_MIN;
    o->e_mask = -1;
}

/* The lock-in's values carry LOCKIN_BITS more fraction bits than their
 * inputs: a stage can settle up to 2^(shift-1) units away from its input
 * (rounded increments), which must stay far below the weakest phasor used
 * (0.5 m/s^2: 0.2 % at the longest stages). Its input is the sum of
 * FW_LOCKIN_AVG = 4 samples (2 bits of the 5); |meas| < 2^25 (config.h's
 * least sensor gain), so the sum times 8 fits. */
#define LOCKIN_BITS 5
_Static_assert(FW_LOCKIN_AVG == 4 && OBSERVER_LOCKIN_EVERY == 4, "the lock-in's input is a sum of 4");

void observer_tick(observer_state *o, const fw_coeffs *c, const drive_state *d, bool on, bool have_meas, int32_t meas)
{
    const int32_t u = o->u_now;
    /* predicted acceleration at t_k^-: C x_k (from the last prediction)
     * plus the feedthrough of the voltage of the period before */
    int32_t pred = o->cx + (fx_mulhi(c->kd, o->u_prev) >> 1); /* FW_KD_SHIFT is 33 */
    int32_t r = meas - pred;
    o->innovation = r;
    int32_t e = have_meas ? r & o->e_mask : 0;
    /* after the correction: C (x + L e) + D u = pred + C L e + D (u - u_prev) */
    o->accel = pred + fx_mulhi(c->cl_q30, e) * 4 + (fx_mulhi(c->kd, u - o->u_prev) >> 1);

    /* One pass per mode: correct, output, predict, and C x of the
     * prediction for the next tick. The prediction truncates instead of
     * rounding (observer.h: a constant offset of about 3 nm). The states
     * stay far inside int32 (16 bits of headroom, coeffs.h): no saturation. */
    int32_t y = 0, yd = 0;
    int64_t cx = 0;
    const int32_t e16 = e * 16; /* the gains are per 2^-16 m/s^2 */
    int32_t(*x)[2] = o->x;
    for (const fw_mode_coeffs *m = c->mode, *end = m + c->n_modes; m < end; m++, x++) {
        /* correction (e = 0 without the sensor); FW_L_SHIFT is 32: the high word */
        int32_t p = fx_machi((*x)[0], m->lp, e16);
        int32_t q = fx_machi((*x)[1], m->lq, e16);
        y += p;
        yd = fx_machi(yd, m->w, q);
        /* Q1.31: half the result in the high words, then doubled */
        int32_t p1 = fx_machi(fx_machi(fx_mulhi(m->a11, p), m->a12, q), m->b1, u) * 2;
        int32_t q1 = fx_machi(fx_machi(fx_mulhi(m->a21, p), m->a22, q), m->b2, u) * 2;
        cx = fx_mac64(fx_mac64(cx, m->kp, p1), m->kq, q1);
        (*x)[0] = p1;
        (*x)[1] = q1;
    }
    o->y = y;
    o->ydot = yd;
    o->cx = (int32_t)(cx >> FW_K_SHIFT);
    o->u_prev = u;
    /* kappa is Q2.30 (x4), u in 2^-FW_U_SHIFT mV (x4): |u| < 2^22 */
    o->u_now = on ? fx_machi(fx_mulhi(o->kappa_r, d->v_mV), o->kappa_i, d->vq_mV) * (4 << FW_U_SHIFT) : 0;
}

/* The lock-in's first-order stages. The increments are rounded, not
 * truncated: truncation would leave a stage up to 2^shift units short of
 * its input, a bias in the phasor. */
static inline int32_t stage(int32_t st, int32_t in, int32_t sh)
{
    return st + ((in - st + (1 << (sh - 1))) >> sh);
}

void observer_lockin(observer_state *o, const drive_state *d, bool on, int32_t meas_sum)
{
    const int32_t sh = o->demod_shift;
    /* (mean << LOCKIN_BITS) * sin >> 16: half scale, the same for both
     * phasors of the ratio; meas_sum is the sum of 4 samples */
    int32_t x = meas_sum * (1 << (LOCKIN_BITS - 2));
    o->dm[0][0] = stage(o->dm[0][0], fx_mulhi(x, d->sin_q15 * 65536), sh);
    o->dm[0][1] = stage(o->dm[0][1], fx_mulhi(x, d->cos_q15 * 65536), sh);
    /* the command's phasor against the drive phase is its amplitude
     * (real): low-passed like the measurement, so ramps lag alike.
     * mV * 128 << LOCKIN_BITS = amp (2^-10 mV) << 2; below 2^31 up to 524 V */
    _Static_assert(DRIVE_AMP_SHIFT + 2 == 7 + LOCKIN_BITS, "the command's lock-in scale");
    o->du[0] = stage(o->du[0], on ? d->amp * 4 : 0, sh);
}

void observer_lockin_out(observer_state *o)
{
    const int32_t sh = o->demod_shift;
    o->dm[1][0] = stage(o->dm[1][0], o->dm[0][0], sh);
    o->dm[1][1] = stage(o->dm[1][1], o->dm[0][1], sh);
    o->du[1] = stage(o->du[1], o->du[0], sh);
}

void observer_response_at(const fw_coeffs *c, uint32_t f_cHz, int64_t *hr, int64_t *hi)
{
    uint32_t i = f_cHz / (uint32_t)c->resp_step_cHz;
    uint32_t frac = ((f_cHz % (uint32_t)c->resp_step_cHz) << 16) / (uint32_t)c->resp_step_cHz;
    if (i >= FW_RESP_SIZE - 1) {
        i = FW_RESP_SIZE - 2;
        frac = 65536;
    }
    const int32_t *a = c->resp[i], *b = c->resp[i + 1];
    *hr = a[0] + ((((int64_t)b[0] - a[0]) * frac) >> 16);
    *hi = a[1] + ((((int64_t)b[1] - a[1]) * frac) >> 16);
}

/* The lock-in's stage length for f (observer.h): the least shift with
 * 2^shift >= tick_hz / (2.76 f), i.e. 2^shift * 276 f_cHz >= tick_hz * 10^4. */
static int32_t demod_shift_for(uint32_t tick_hz, uint32_t f_cHz)
{
    int32_t sh = OBSERVER_DEMOD_SHIFT_MIN;
    while (sh < OBSERVER_DEMOD_SHIFT_MAX && ((uint64_t)276u * f_cHz << sh) < (uint64_t)tick_hz * 10000u) {
        sh++;
    }
    return sh;
}

static inline int64_t clamp64(int64_t v, int64_t lim)
{
    return v < -lim ? -lim : v > lim ? lim : v;
}

void observer_reset_kappa(observer_state *o)
{
    o->kappa_r = ONE_Q30;
    o->kappa_i = 0;
}

/* kappa = M / P (Q2.30), for |M| <= 2 |P| per component and the larger
 * part of P, big, at least 2^14: P scaled to below 2^15 (M then below
 * 2^16), so (mr pr + mi pi) < 2^33 and times 2^30 fits; den >= 2^28.
 * False only if den were 0 (never: big >> sh >= 2^14). */
static bool ratio_of(int64_t big, int64_t mr, int64_t mi, int64_t pr, int64_t pi, int64_t *kr, int64_t *ki)
{
    int sh = 0;
    while ((big >> sh) > 32767) {
        sh++;
    }
    mr >>= sh, mi >>= sh, pr >>= sh, pi >>= sh;
    /* the ranges just established (|P| parts <= 32767, |M| parts <=
     * 2 |P|), restated as clamps that change nothing, for Frama-C EVA,
     * which can not relate them to the loop above (BACKGROUND: free) */
    pr = clamp64(pr, 32767), pi = clamp64(pi, 32767);
    mr = clamp64(mr, 65535), mi = clamp64(mi, 65535);
    int64_t den = pr * pr + pi * pi;
    if (den == 0) {
        return false;
    }
    *kr = ((mr * pr + mi * pi) * ONE_Q30) / den;
    *ki = ((mi * pr - mr * pi) * ONE_Q30) / den;
    return true;
}

void observer_adapt(observer_state *o, const fw_coeffs *c, uint32_t f_cHz, bool move_kappa, observer_ratio *r)
{
    FW_ASSERT(o != 0 && c != 0 && r != 0 && c->resp_step_cHz > 0); /* a checked set's (coeff_blob.h) */
    r->valid = false;
    r->kr = ONE_Q30;
    r->ki = 0;
    o->demod_shift = demod_shift_for(c->tick_hz, f_cHz);
    /* predicted phasor P = H U (LSB_A, from Q16 H times mV) */
    int64_t hr, hi;
    observer_response_at(c, f_cHz, &hr, &hi);
    /* P = H U with U = du / 128 (the phasor of amp sin is amp; the
     * demodulation halves it, and the lock-in's products are halved once
     * more (x s >> 16), as is the measured phasor); both carry LOCKIN_BITS */
    int64_t u = o->du[1];
    int64_t pr = (hr * u) >> 25, pi = (hi * u) >> 25;
    int64_t mr = o->dm[1][0], mi = o->dm[1][1];
    int64_t big = pr < 0 ? -pr : pr;
    int64_t t = pi < 0 ? -pi : pi;
    if (t > big) {
        big = t;
    }
    /* 0.5 m/s^2 of amplitude (2 counts of the default sensor): the
     * lock-in holds quarter amplitudes, so 512 LSB_A */
    if (big < (512 << LOCKIN_BITS)) {
        return;
    }
    /* A measured phasor more than twice the predicted one in either
     * component is beyond any ratio accepted below (and would overflow
     * the products): out of range at once. */
    int64_t bigm = mr < 0 ? -mr : mr;
    t = mi < 0 ? -mi : mi;
    if (t > bigm) {
        bigm = t;
    }
    int64_t kr = ONE_Q30, ki = 0;
    if (bigm > 2 * big) {
        kr = 2 * (int64_t)ONE_Q30; /* clamped below */
        ki = 0;
    } else if (!ratio_of(big, mr, mi, pr, pi, &kr, &ki)) {
        return;
    }
    /* the ratio as measured, for the sensor check (kr, ki within +-2 as
     * above: |M| <= 2 |P| per component bounds them) */
    const int64_t two = 2 * (int64_t)ONE_Q30 - 1;
    r->valid = true;
    r->kr = (int32_t)(kr < -two ? -two : kr > two ? two : kr);
    r->ki = (int32_t)(ki < -two ? -two : ki > two ? two : ki);
    if (!move_kappa) {
        return;
    }
    /* kappa's target from the clamped ratio: the same target as from the
     * raw one (a part beyond +-2 makes |kappa|^2 > 2, clamped below
     * either way), and kr - kappa_r then fits 32 bits for EVA too */
    kr = r->kr;
    ki = r->ki;
    /* |kappa|^2 in Q30, from 15-bit-shifted parts (|kappa| < 3: no overflow) */
    int64_t mag2 = (kr >> 15) * (kr >> 15) + (ki >> 15) * (ki >> 15);
    if (mag2 < ONE_Q30 / 4 || mag2 > 2 * (int64_t)ONE_Q30) {
        kr = kr < ONE_Q30 / 2 ? ONE_Q30 / 2 : kr > two ? two : kr;
        ki = 0;
    }
    /* kappa stays within the hull of its targets (+-2); the clamp states
     * it for EVA, which widens the filter */
    o->kappa_r = (int32_t)clamp64(o->kappa_r + ((kr - o->kappa_r) >> 3), two);
    o->kappa_i = (int32_t)clamp64(o->kappa_i + ((ki - o->kappa_i) >> 3), two);
}
