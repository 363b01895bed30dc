/* drive.h - the synchronous sinusoidal drive of both beams.
 *
 * One phase accumulator (Q32.32 turns per tick, so 2^-64 turn resolution;
 * the frequency resolution is tick_hz / 2^64, far below 0.01 Hz) drives
 * both beams in phase from the same sine sample. Amplitude and frequency
 * move towards their targets by a bounded step per tick (no steps in
 * either); changing the frequency changes only the increment, so the phase
 * stays continuous. The duty is the commanded voltage divided by the
 * measured bus voltage, through a reciprocal tracked by one Newton step per
 * tick, so the output does not depend on bus sag and the tick never
 * divides.
 *
 * Each full bridge is driven bipolar: leg A at 1/2 + v / (2 Vbus), leg B at
 * 1/2 - v / (2 Vbus), so the piezo sees v. */
#ifndef FW_DRIVE_H
#define FW_DRIVE_H

#include <stdbool.h>
#include <stdint.h>

#include "../hal/hal_pwm.h"
#include "coeffs.h"

/* Amplitudes are held in 2^-10 mV (about 1 uV): int32 covers +-2097 V. */
#define DRIVE_AMP_SHIFT 10

typedef struct {
    /* ramped state (TICK) */
    uint64_t phase;             /* Q32.32 turns */
    uint64_t inc;               /* Q32.32 turns per tick, applied now */
    int32_t amp;                /* 2^-10 mV, applied now */
    /* targets and per-tick steps (written by the supervisor) */
    uint64_t inc_target, inc_step;
    int32_t amp_target, amp_step;
    /* bus voltage */
    int32_t vbus_mV_f16;        /* filtered bus voltage, mV * 16 */
    int32_t vbus_recip;         /* 2^40 / vbus_mV, Newton-tracked */
    uint32_t vbus_k;            /* counts -> mV: (counts * k) >> 10 */
    /* this tick's output */
    int32_t v_mV;               /* commanded voltage across each piezo */
    int32_t vq_mV;              /* its quadrature: amp * cos(phase) */
    int16_t sin_q15, cos_q15;   /* of the phase, for synchronous demodulation */
    bool clipped;               /* |v| needed more than the bus */
} drive_state;

/* INIT. vbus_uV_per_count: the board's bus scale; vbus_nominal_mV: the
 * first guess of the reciprocal (the tracker converges from within 2x). */
void drive_init(drive_state *d, uint32_t vbus_uV_per_count, int32_t vbus_nominal_mV);

/* TICK. Advances ramps and phase, computes the output for the next PWM
 * period from the bus sample; writes the duties into *out. */
void drive_tick(drive_state *d, const fw_coeffs *c, uint16_t vbus_counts, hal_pwm_duty *out);

/* TICK: sets the amplitude at once to zero (outputs going off). */
void drive_zero(drive_state *d);

/* The per-tick increment for f_cHz (BACKGROUND: divides). */
uint64_t drive_inc_for(uint32_t f_cHz, uint32_t tick_hz);

/* The frequency (cHz, rounded) of an increment (BACKGROUND: divides). */
uint32_t drive_freq_of(uint64_t inc, uint32_t tick_hz);

/* Any: at the targets. */
static inline bool drive_settled(const drive_state *d)
{
    return d->amp == d->amp_target && d->inc == d->inc_target;
}

#endif
