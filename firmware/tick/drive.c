/* drive.c - see drive.h. */
#include "firmware/tick/drive.h"

#include "firmware/base/assert.h"
#include "firmware/base/fixed.h"

/* The reciprocal tracker's floor: no bus reads as 1 V (the supervisor
 * trips on it; the tracker stays finite). */
#define VBUS_FLOOR_MV 1000

void drive_init(drive_state *d, uint32_t vbus_uV_per_count, uint16_t vbus_counts)
{
    FW_ASSERT(d != 0 && vbus_uV_per_count > 0);
    *d = (drive_state){0};
    d->vbus_k = (uint32_t)(((uint64_t)vbus_uV_per_count * 1024u + 500u) / 1000u);
    int32_t mv = (int32_t)((vbus_counts * d->vbus_k) >> 10);
    if (mv < VBUS_FLOOR_MV) {
        mv = VBUS_FLOOR_MV;
    }
    d->vbus_mV_f16 = mv * 16;
    d->vbus_recip = (int32_t)(((int64_t)1 << 35) / mv);
    /* exact for a bus that is there; no bus yet: settle once it is read */
    d->bus_settled = (int32_t)((vbus_counts * d->vbus_k) >> 10) >= VBUS_FLOOR_MV;
    d->vbus_recip_out = d->bus_settled ? d->vbus_recip : 0;
}

uint32_t drive_inc_for(uint32_t f_cHz, uint32_t tick_hz)
{
    FW_ASSERT(tick_hz > 0);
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
 * 256 entries, error < (2 pi / 256)^2 / 8 = 7.5e-5 of full scale (2.5
 * Q1.15 steps, plus half a step of the table's rounding): six times below
 * the bridge's duty resolution (one count in 2100: TIM1 centre-aligned at
 * 40 kHz from 168 MHz, bridge_pwm.c),
 * so the beams see the same duties as with a finer table; 512 B of flash
 * where 1024 entries took 2 KiB. ph: 2^32 per turn. */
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
    int32_t vbus_mV = (int32_t)((vbus_counts * d->vbus_k) >> 10); /* 0..333 V: < 2^19 */
    int32_t f = d->vbus_mV_f16 >> 4;
    int32_t dv = vbus_mV - f;
    if (dv > (f >> 4) || -dv > (f >> 4)) {
        /* a step: follow it at once, and hold the duties until settled */
        d->vbus_mV_f16 = vbus_mV * 16;
    } else {
        d->vbus_mV_f16 += dv * 4; /* x 4: every 4th tick */
    }
    int32_t vbus_f = d->vbus_mV_f16 >> 4;
    if (vbus_f < VBUS_FLOOR_MV) {
        vbus_f = VBUS_FLOOR_MV;
    }
    int32_t r = d->vbus_recip;
    int64_t xr = fx_recip_xr(r, vbus_f, 5);
    /* outside [0.75, 1.5]: too far for Newton's iteration, reseed (the
     * seed's x r is in [0.75, 1.5): the next updates step from there; no
     * more work in this one than a step) */
    if (xr < (3 << 28) || xr > (3 << 29)) {
        r = fx_recip_seed(vbus_f, 5);
    } else {
        r = fx_recip_newton(r, (int32_t)xr);
    }
    d->vbus_recip = r;
    /* settled: the reciprocal agrees with this very reading within 2^-7
     * (0.8 %), and there is a bus (a reading under 1 V is not one) */
    int64_t e = fx_recip_xr(r, vbus_mV, 5) - (1 << 30);
    bool ok = vbus_mV >= VBUS_FLOOR_MV && e < (1 << 23) && e > -(1 << 23);
    d->bus_settled = ok;
    d->vbus_recip_out = ok ? r : 0;
}

bool drive_recip_matches(const drive_state *d, uint16_t vbus_counts)
{
    int32_t mv = (int32_t)((vbus_counts * d->vbus_k) >> 10);
    int64_t e = fx_recip_xr(d->vbus_recip, mv, 5) - (1 << 30);
    return d->bus_settled && mv >= VBUS_FLOOR_MV && e < (1 << 23) && e > -(1 << 23);
}

void drive_tick(drive_state *d, const fw_coeffs *c, hal_pwm_duty *out)
{
    /* ramps: at most one step per tick */
    if (d->amp != d->amp_target) {
        fx_slew32(&d->amp, d->amp_target, d->amp_step);
    }
    if (d->inc != d->inc_target) {
        fx_slew32u(&d->inc, d->inc_target, d->inc_step);
    }
    uint32_t ph = d->phase += d->inc;

    int32_t s, co;
    sincos_at(c, ph, &s, &co);
    d->sin_q15 = (int16_t)s;
    d->cos_q15 = (int16_t)co;
    /* amp (2^-10 mV) * sin (Q15) >> 25 = mV: the high word of amp * (s << 7) */
    d->v_mV = fx_mulhi(d->amp, s * 128);
    d->vq_mV = fx_mulhi(d->amp, co * 128);

    /* half the modulation: v / (2 Vbus) in Q0.16 = (v * 2^15) / Vbus: the
     * high word of (v << 12) * (2^35 / Vbus), for |v| below 524 V; 0 (50 %
     * duties) while the bus reciprocal settles */
    int32_t half = fx_mulhi(d->v_mV * 4096, d->vbus_recip_out); /* 0 until settled */
    if (half > 32767 || half < -32767) {
        d->clipped = true;
        half = half > 0 ? 32767 : -32767;
    }
    for (int b = 0; b < HAL_BEAMS; b++) {
        out->leg_a[b] = (uint16_t)(32768 + half);
        out->leg_b[b] = (uint16_t)(32768 - half);
    }
}
