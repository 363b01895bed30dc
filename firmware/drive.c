/* drive.c - see drive.h. */
#include "drive.h"

#include "fixed.h"

void drive_init(drive_state *d, uint32_t vbus_uV_per_count, int32_t vbus_nominal_mV)
{
    *d = (drive_state){0};
    d->vbus_k = (uint32_t)(((uint64_t)vbus_uV_per_count * 1024u + 500u) / 1000u);
    d->vbus_mV_f16 = vbus_nominal_mV * 16;
    d->vbus_recip = (int32_t)(((int64_t)1 << 40) / vbus_nominal_mV);
}

uint64_t drive_inc_for(uint32_t f_cHz, uint32_t tick_hz)
{
    /* f / tick * 2^64 = f_cHz * (2^64 / (100 tick)); the constant's
     * truncation is below 1e-12 relative. */
    uint64_t k = UINT64_MAX / ((uint64_t)tick_hz * 100u);
    return (uint64_t)f_cHz * k;
}

uint32_t drive_freq_of(uint64_t inc, uint32_t tick_hz)
{
    uint64_t k = UINT64_MAX / ((uint64_t)tick_hz * 100u);
    return (uint32_t)((inc + k / 2) / k);
}

void drive_zero(drive_state *d)
{
    d->amp = 0;
    d->amp_target = 0;
}

/* sine by table and linear interpolation: 1024 entries, error < 5e-6 of
 * full scale, below the Q1.15 rounding. ph: 2^32 per turn. */
static int32_t sine_at(const fw_coeffs *c, uint32_t ph)
{
    uint32_t i = ph >> (32 - FW_SINE_BITS);
    int32_t frac = (int32_t)((ph >> (16 - FW_SINE_BITS)) & 0xFFFFu);
    int32_t s0 = c->sine[i], s1 = c->sine[i + 1];
    return s0 + (((s1 - s0) * frac) >> 16);
}

void drive_tick(drive_state *d, const fw_coeffs *c, uint16_t vbus_counts, hal_pwm_duty *out)
{
    /* ramps: at most one step per tick */
    fx_slew32(&d->amp, d->amp_target, d->amp_step);
    fx_slew64u(&d->inc, d->inc_target, d->inc_step);
    d->phase += d->inc;

    uint32_t ph = (uint32_t)(d->phase >> 32);
    int32_t s = sine_at(c, ph), co = sine_at(c, ph + 0x40000000u);
    d->sin_q15 = (int16_t)s;
    d->cos_q15 = (int16_t)co;
    d->v_mV = (int32_t)(((int64_t)d->amp * s) >> (15 + DRIVE_AMP_SHIFT));
    d->vq_mV = (int32_t)(((int64_t)d->amp * co) >> (15 + DRIVE_AMP_SHIFT));

    /* bus: filter (16 ticks), reciprocal by one Newton step */
    int32_t vbus_mV = (int32_t)((vbus_counts * d->vbus_k) >> 10);
    d->vbus_mV_f16 += vbus_mV - (d->vbus_mV_f16 >> 4);
    int32_t vbus_f = d->vbus_mV_f16 >> 4;
    if (vbus_f < 1000)
        vbus_f = 1000; /* no bus: keep the tracker finite; the supervisor trips */
    d->vbus_recip = fx_recip_step(d->vbus_recip, vbus_f, 10);

    /* half the modulation: v / (2 Vbus) in Q0.16 = (v * 2^40 / Vbus) >> 25 */
    int32_t half = (int32_t)(((int64_t)d->v_mV * d->vbus_recip) >> 25);
    d->clipped = half > 32767 || half < -32767;
    half = fx_clamp(half, -32767, 32767);
    for (int b = 0; b < HAL_BEAMS; b++) {
        out->leg_a[b] = (uint16_t)(32768 + half);
        out->leg_b[b] = (uint16_t)(32768 - half);
    }
}
