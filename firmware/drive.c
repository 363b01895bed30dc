/* drive.c - see drive.h. */
#include "drive.h"

#include "fixed.h"

void drive_init(drive_state *d, uint32_t vbus_uV_per_count, int32_t vbus_nominal_mV)
{
    *d = (drive_state){0};
    d->vbus_k = (uint32_t)(((uint64_t)vbus_uV_per_count * 1024u + 500u) / 1000u);
    d->vbus_mV_f16 = vbus_nominal_mV * 16;
    d->vbus_recip = (int32_t)(((int64_t)1 << 35) / vbus_nominal_mV);
}

uint32_t drive_inc_for(uint32_t f_cHz, uint32_t tick_hz)
{
    /* f / tick * 2^32, rounded: within 4.7 uHz of f at 40 kHz */
    uint64_t den = (uint64_t)tick_hz * 100u;
    return (uint32_t)((((uint64_t)f_cHz << 32) + den / 2) / den);
}

uint32_t drive_freq_of(uint32_t inc, uint32_t tick_hz)
{
    return (uint32_t)(((uint64_t)inc * tick_hz * 100u + ((uint64_t)1 << 31)) >> 32);
}

void drive_zero(drive_state *d)
{
    d->amp = 0;
    d->amp_target = 0;
}

/* sine (and cosine, a quarter turn on) by table and linear interpolation:
 * 1024 entries, error < 5e-6 of full scale, below the Q1.15 rounding.
 * ph: 2^32 per turn. */
static inline void sincos_at(const fw_coeffs *c, uint32_t ph, int32_t *s, int32_t *co)
{
    uint32_t i = ph >> (32 - FW_SINE_BITS);
    int32_t frac = (int32_t)((ph >> (16 - FW_SINE_BITS)) & 0xFFFFu);
    uint32_t j = (i + FW_SINE_SIZE / 4) & (FW_SINE_SIZE - 1);
    int32_t s0 = c->sine[i], s1 = c->sine[i + 1], c0 = c->sine[j], c1 = c->sine[j + 1];
    *s = s0 + (((s1 - s0) * frac) >> 16);
    *co = c0 + (((c1 - c0) * frac) >> 16);
}

void drive_bus_tick(drive_state *d, uint16_t vbus_counts)
{
    int32_t vbus_mV = (int32_t)((vbus_counts * d->vbus_k) >> 10);
    d->vbus_mV_f16 += (vbus_mV - (d->vbus_mV_f16 >> 4)) * 4; /* x 4: every 4th tick */
    int32_t vbus_f = d->vbus_mV_f16 >> 4;
    if (vbus_f < 1000)
        vbus_f = 1000; /* no bus: keep the tracker finite; the supervisor trips */
    d->vbus_recip = fx_recip_step(d->vbus_recip, vbus_f, 5);
}

void drive_tick(drive_state *d, const fw_coeffs *c, hal_pwm_duty *out)
{
    /* ramps: at most one step per tick */
    if (d->amp != d->amp_target)
        fx_slew32(&d->amp, d->amp_target, d->amp_step);
    if (d->inc != d->inc_target)
        fx_slew32u(&d->inc, d->inc_target, d->inc_step);
    uint32_t ph = d->phase += d->inc;

    int32_t s, co;
    sincos_at(c, ph, &s, &co);
    d->sin_q15 = (int16_t)s;
    d->cos_q15 = (int16_t)co;
    /* amp (2^-10 mV) * sin (Q15) >> 25 = mV: the high word of amp * (s << 7) */
    d->v_mV = fx_mulhi(d->amp, s * 128);
    d->vq_mV = fx_mulhi(d->amp, co * 128);

    /* half the modulation: v / (2 Vbus) in Q0.16 = (v * 2^15) / Vbus: the
     * high word of (v << 12) * (2^35 / Vbus), for |v| below 524 V */
    int32_t half = fx_mulhi(d->v_mV * 4096, d->vbus_recip);
    if (half > 32767 || half < -32767) {
        d->clipped = true;
        half = half > 0 ? 32767 : -32767;
    }
    for (int b = 0; b < HAL_BEAMS; b++) {
        out->leg_a[b] = (uint16_t)(32768 + half);
        out->leg_b[b] = (uint16_t)(32768 - half);
    }
}
