/* observer.c - see observer.h. */
#include "observer.h"

#include "fixed.h"

#define ONE_Q30 (1 << 30)

void observer_reset(observer_state *o)
{
    *o = (observer_state){0};
    o->kappa_r = ONE_Q30;
}

/* acceleration of a set of modes with input u over the period at hand */
static int32_t accel_of(const observer_modes *m, const fw_coeffs *c, int32_t u)
{
    int64_t a = (int64_t)c->kd * u;
    for (uint32_t r = 0; r < c->n_modes; r++)
        a += (int64_t)c->kp[r] * m->p[r] + (int64_t)c->kq[r] * m->q[r];
    return (int32_t)(a >> c->k_shift);
}

/* x(t_(k+1)) = A x(t_k) + B u over [t_k, t_(k+1)]. Truncating instead of
 * rounding biases each step by -0.5 LSB_Y; through the slowest mode
 * (~300 ticks) that is a constant offset below 1 nm. The states stay far
 * inside int32 (16 bits of headroom, coeffs.h), so no saturation. */
static void predict(observer_modes *m, const fw_coeffs *c, int32_t u)
{
    for (uint32_t r = 0; r < c->n_modes; r++) {
        const int32_t *a = c->a[r], *b = c->b[r];
        int32_t p = m->p[r], q = m->q[r];
        m->p[r] = (int32_t)(((int64_t)a[0] * p + (int64_t)a[1] * q + (int64_t)b[0] * u) >> 30);
        m->q[r] = (int32_t)(((int64_t)a[2] * p + (int64_t)a[3] * q + (int64_t)b[1] * u) >> 30);
    }
}

/* Two first-order low-passes of x * sin and x * cos. The increments are
 * rounded, not truncated: truncation would leave the state up to 255 LSB
 * short of its input, a bias in the phasor. */
static void lowpass(int32_t st[2][2], int32_t x, int32_t s_q15, int32_t c_q15)
{
    const int32_t r = 1 << (OBSERVER_DEMOD_SHIFT - 1);
    int32_t in_s = (int32_t)(((int64_t)x * s_q15) >> 15), in_c = (int32_t)(((int64_t)x * c_q15) >> 15);
    st[0][0] += (in_s - st[0][0] + r) >> OBSERVER_DEMOD_SHIFT;
    st[0][1] += (in_c - st[0][1] + r) >> OBSERVER_DEMOD_SHIFT;
    st[1][0] += (st[0][0] - st[1][0] + r) >> OBSERVER_DEMOD_SHIFT;
    st[1][1] += (st[0][1] - st[1][1] + r) >> OBSERVER_DEMOD_SHIFT;
}

void observer_tick(observer_state *o, const fw_coeffs *c, int32_t u_next_mV, int32_t uq_next_mV, int32_t s_q15,
                   int32_t c_q15, bool have_meas, int32_t meas)
{
    const uint32_t n = c->n_modes;
    if (have_meas) {
        int32_t pred = accel_of(&o->x, c, o->u_prev_mV);
        int32_t e = meas - pred;
        o->innovation = e;
        for (uint32_t r = 0; r < n; r++) {
            o->x.p[r] += (int32_t)(((int64_t)c->lp[r] * e) >> c->l_shift);
            o->x.q[r] += (int32_t)(((int64_t)c->lq[r] * e) >> c->l_shift);
        }
        /* after the correction, without evaluating C x again */
        o->accel = pred + (int32_t)(((int64_t)c->cl_q30 * e) >> 30) +
                   (int32_t)(((int64_t)c->kd * (o->u_now_mV - o->u_prev_mV)) >> c->k_shift);
        lowpass(o->dm, meas, s_q15, c_q15);
        lowpass(o->du, u_next_mV << 8, s_q15, c_q15); /* mV * 256: resolution for the ratio */
    } else {
        o->innovation = 0;
        o->accel = accel_of(&o->x, c, o->u_now_mV);
    }
    int32_t y = 0;
    int64_t yd = 0;
    for (uint32_t r = 0; r < n; r++) {
        y += o->x.p[r];
        yd += (int64_t)c->w[r] * o->x.q[r];
    }
    o->y = y;
    o->ydot = yd;
    predict(&o->x, c, o->u_now_mV);
    o->u_prev_mV = o->u_now_mV;
    o->u_now_mV = (int32_t)(((int64_t)o->kappa_r * u_next_mV + (int64_t)o->kappa_i * uq_next_mV) >> 30);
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
    int64_t ur = o->du[1][0], ui = o->du[1][1]; /* mV * 256 */
    int64_t pr = (hr * ur - hi * ui) >> 24, pi = (hr * ui + hi * ur) >> 24;
    int64_t mr = o->dm[1][0], mi = o->dm[1][1];
    int64_t big = pr < 0 ? -pr : pr;
    int64_t t = pi < 0 ? -pi : pi;
    if (t > big)
        big = t;
    if (big < 32768) /* 0.5 m/s^2 */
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
