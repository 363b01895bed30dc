/* drive_limits.h - the drive's limits in the tick's units: the slew
 * limits (slew_V_per_s, slew_Hz_per_s) as steps per tick, computed once
 * per configuration change instead of at every command, and the
 * conversions between the configuration's 0.1 V and the drive's
 * amplitude (2^-10 mV, drive.h).
 *
 *   amplitude step  slew_V_per_s * 1000 * 2^10 / tick_hz (2^-10 mV per
 *                   tick; 20 at 1 V/s and 50 kHz, the least)
 *   increment step  slew_Hz_per_s * 2^32 / tick_hz^2 (at least 1.7 at
 *                   1 Hz/s and 50 kHz)
 * Both are at least 1 for every configuration the limits admit; the
 * getters below floor them at 1 all the same.
 *
 * BACKGROUND (drive_limits_update divides); the conversions any context. */
#ifndef FW_DRIVE_LIMITS_H
#define FW_DRIVE_LIMITS_H

#include <stdint.h>

#include "firmware/tick/tick.h"

/* BACKGROUND: after a configuration change, and at INIT after tick_init
 * (the tick rate is the running set's). */
void drive_limits_update(void);

/* BACKGROUND: the slew limits per tick, as of the last update. */
const tick_slew *drive_slew(void);

/* BACKGROUND: the amplitude's step per tick (2^-10 mV, >= 1) and the
 * increment's (>= 1), as the ramps use them. */
int32_t drive_amp_step(void);
uint32_t drive_inc_step(void);

/* BACKGROUND: the amplitude's slew over one millisecond, 2^-10 mV. */
int64_t drive_amp_per_ms(void);

/* Any: 0.1 V (0..3000) as the drive's amplitude, 2^-10 mV. */
static inline int32_t drive_amp_of(uint32_t v_dV)
{
    return (int32_t)(v_dV * 100u) << DRIVE_AMP_SHIFT;
}

/* Any: an amplitude (2^-10 mV, >= 0) in 0.1 V, rounded down. */
static inline uint32_t drive_dv_of(int32_t amp)
{
    return (uint32_t)((amp >> DRIVE_AMP_SHIFT) / 100);
}

/* Any: an amplitude (2^-10 mV, >= 0) in 0.1 V, rounded up. */
static inline uint32_t drive_dv_up(int32_t amp)
{
    return (uint32_t)(((int64_t)amp + (100 << DRIVE_AMP_SHIFT) - 1) / (100 << DRIVE_AMP_SHIFT));
}

#endif
