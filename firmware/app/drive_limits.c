/* drive_limits.c - see drive_limits.h. */
#include "firmware/app/drive_limits.h"

#include "firmware/base/assert.h"
#include "firmware/store/config.h"

typedef struct {
    tick_slew slew;
    uint32_t ticks_per_ms;
} drive_limits_state;

static drive_limits_state L;

void drive_limits_update(void)
{
    uint32_t tick_hz = tick_coeffs()->tick_hz;
    FW_ASSERT(tick_hz > 0);
    /* V/s -> 2^-10 mV per tick; Hz/s -> increment per tick (2^32 tick_hz
     * per Hz/s, so at least 2.7 per tick at 1 Hz/s and 40 kHz) */
    L.slew.amp_max = ((int64_t)cfg_get(CFG_SLEW_V_PER_S) * 1000 << DRIVE_AMP_SHIFT) / tick_hz;
    L.slew.inc_max = ((uint64_t)cfg_get(CFG_SLEW_HZ_PER_S) << 32) / ((uint64_t)tick_hz * tick_hz);
    L.ticks_per_ms = tick_hz / 1000u;
}

const tick_slew *drive_slew(void)
{
    return &L.slew;
}

int32_t drive_amp_step(void)
{
    return (int32_t)(L.slew.amp_max > 0 ? L.slew.amp_max : 1);
}

uint32_t drive_inc_step(void)
{
    return (uint32_t)(L.slew.inc_max > 0 ? L.slew.inc_max : 1);
}

int64_t drive_amp_per_ms(void)
{
    return L.slew.amp_max * (int64_t)L.ticks_per_ms;
}
