/* observer.c - see observer.h. */
#include "observer.h"

#include "fixed.h"

#define ONE_Q30 (1 << 30)

void observer_reset(observer_state *o)
{
    *o = (observer_state){0};
    o->kappa_r = ONE_Q30;
}

/* Two first-order low-passes of x * sin and x * cos. The increments are
 * rounded, not truncated: truncation would leave the state up to 255 LSB
 * short of its input, a bias in the phasor. */
static void lowpass(int32_t st[2][2], int32_t x, int32_t s_q15, int32_t c_q15)
{
    const int32_t r = 1 << (OBSERVER_DEMOD_SHIFT - 1);
    /* x * s >> 16: half scale, the same for both phasors of the ratio */
    int32_t in_s = fx_mulhi(x, s_q15 << 16), in_c = fx_mulhi(x, c_q15 << 16);
    st[0][0] += (in_s - st[0][0] + r) >> OBSERVER_DEMOD_SHIFT;
    st[0][1] += (in_c - st[0][1] + r) >> OBSERVER_DEMOD_SHIFT;
    st[1][0] += (st[0][0] - st[1][0] + r) >> OBSERVER_DEMOD_SHIFT;
    st[1][1] += (st[0][1] - st[1][1] + r) >> OBSERVER_DEMOD_SHIFT;
}

void observer_tick(observer_state *o, const fw_coeffs *c, const drive_state *d, bool on, bool have_meas,
                   int32_t meas)
{
    const int32_t u = o->u_now_mV;
    /* predicted acceleration at t_k^-: C x_k (from the last prediction)
     * plus the feedthrough of the voltage of the period before */
    int32_t pred = o->cx + fx_mulhi(c->kd, o->u_prev_mV) * 2; /* FW_KD_SHIFT is 31 */
    int32_t e = have_meas ? meas - pred : 0;
    o->innovation = e;
    /* after the correction: C (x + L e) + D u = pred + C L e + D (u - u_prev) */
    o->accel = pred + fx_mulhi(c->cl_q30, e) * 4 + fx_mulhi(c->kd, u - o->u_prev_mV) * 2;

    /* One pass per mode: correct, output, predict, and C x of the
     * prediction for the next tick. The prediction truncates instead of
     * rounding: -0.5 LSB_Y per step, through the slowest mode (~300 ticks)
     * a constant offset below 1 nm. The states stay far inside int32 (16
     * bits of headroom, coeffs.h): no saturation. */
    int32_t y = 0, yd = 0;
    int64_t cx = 0;
    const int32_t e16 = e << 4; /* the gains are per 2^-16 m/s^2 */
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
    o->u_prev_mV = u;
    o->u_now_mV = on ? fx_machi(fx_mulhi(o->kappa_r, d->v_mV), o->kappa_i, d->vq_mV) * 4 : 0; /* Q2.30 */
}

void observer_lockin(observer_state *o, const drive_state *d, bool on, int32_t meas)
{
    lowpass(o->dm, meas, d->sin_q15, d->cos_q15);
    /* the command's phasor against the drive phase is its amplitude
     * (real): low-passed like the measurement, so ramps lag alike */
    const int32_t rd = 1 << (OBSERVER_DEMOD_SHIFT - 1);
    int32_t amp_mV = on ? d->amp >> DRIVE_AMP_SHIFT : 0;
    o->du[0] += (amp_mV * 128 - o->du[0] + rd) >> OBSERVER_DEMOD_SHIFT;
    o->du[1] += (o->du[0] - o->du[1] + rd) >> OBSERVER_DEMOD_SHIFT;
}

/* The tabulated response at f, interpolated (Q16.16 LSB_A per mV). */
static void response_at(const fw_coeffs *c, uint32_t f_cHz, int64_t *hr, int64_t *hi)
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

bool observer_adapt(observer_state *o, const fw_coeffs *c, uint32_t f_cHz)
{
    /* predicted phasor P = H U (LSB_A, from Q16 H times mV) */
    int64_t hr, hi;
    response_at(c, f_cHz, &hr, &hi);
    /* P = H U with U = du / 128 (the phasor of amp sin is amp; the
     * demodulation halves it, and the lock-in's products are halved once
     * more (x s >> 16), as is the measured phasor) */
    int64_t u = o->du[1];
    int64_t pr = (hr * u) >> 25, pi = (hi * u) >> 25;
    int64_t mr = o->dm[1][0], mi = o->dm[1][1];
    int64_t big = pr < 0 ? -pr : pr;
    int64_t t = pi < 0 ? -pi : pi;
    if (t > big)
        big = t;
    if (big < 1024) /* 0.5 m/s^2 (the lock-in holds half amplitudes, halved again) */
        return true;
    /* kappa = M / P, with both scaled to ~2^15 so the products fit */
    int sh = 0;
    while ((big >> sh) > 32767)
        sh++;
    mr >>= sh, mi >>= sh, pr >>= sh, pi >>= sh;
    int64_t den = pr * pr + pi * pi;
    int64_t kr = ((mr * pr + mi * pi) * ONE_Q30) / den;
    int64_t ki = ((mi * pr - mr * pi) * ONE_Q30) / den;
    bool ok = true;
    int64_t mag2 = (kr * kr + ki * ki) >> 30;
    if (mag2 < ONE_Q30 / 4 || mag2 > 2 * (int64_t)ONE_Q30) {
        ok = false;
        kr = kr < ONE_Q30 / 2 ? ONE_Q30 / 2 : kr > 2 * (int64_t)ONE_Q30 - 1 ? 2 * (int64_t)ONE_Q30 - 1 : kr;
        ki = 0;
    }
    o->kappa_r += (int32_t)((kr - o->kappa_r) >> 2);
    o->kappa_i += (int32_t)((ki - o->kappa_i) >> 2);
    return ok;
}
