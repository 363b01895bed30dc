/* guard.h - the tick's fault checks and the drive's state transitions:
 * what control_tick runs first, so a fault turns the outputs off in the
 * tick that sees it.
 *
 * Each tick: the break latch, the bridge current and the bus voltage
 * against their windows (two-sided windows as one unsigned compare each,
 * limits in ADC counts: no arithmetic here); an input while the drive is
 * on (RAMPING, RUNNING, STOPPING) turns the bridge off, zeroes the drive,
 * latches the input's bit and enters FAULT. RAMPING becomes RUNNING at the
 * targets; STOPPING becomes IDLE at zero amplitude (the bridge off). Every
 * fourth tick the live flags (sensor at its rail, the throw number beyond
 * the speed table).
 *
 * The state machine's other transitions are BACKGROUND's commands, made
 * under the mask in tick.c (tick.h); the windows come from the
 * configuration through tick_configure. Writers (shared.h's rules):
 *   state    TICK (the transitions above) and BACKGROUND (tick.c, masked)
 *   latched  TICK (faults) and BACKGROUND (tick_set_flag, tick_clear_faults)
 *   inputs   TICK, each tick; BACKGROUND only clears it (masked)
 *   live     TICK (guard_slow_tick)
 *   the windows: BACKGROUND (tick_configure, masked); TICK reads them
 *   vbus_counts: TICK; BACKGROUND reads it masked (Enable's bus check) */
#ifndef FW_GUARD_H
#define FW_GUARD_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_adc.h"
#include "firmware/base/status.h"
#include "firmware/tick/drive.h"

typedef struct {
    sup_state state;
    uint16_t latched; /* SUP_FAULT_* latched, SUP_FLAG_* raised */
    uint16_t inputs;  /* fault inputs active in the last tick */
    uint16_t live;    /* non-latching live flags (sensor/model range) */
    /* the bus window [min, min + span] and the current window
     * [lo, lo + span], ADC counts */
    uint32_t vbus_min_counts, vbus_span;
    uint32_t i_lo, i_span;
    uint16_t vbus_counts; /* the last tick's bus sample */
} guard_state;

/* INIT: IDLE, nothing latched, the bus as read now; the windows closed
 * (every reading trips) until tick_configure opens them. */
void guard_init(guard_state *g, uint16_t vbus_counts);

/* TICK, first in control_tick, with this tick's samples. Turns the
 * outputs off (hal_pwm_enable(false), *outputs_on false, the drive
 * zeroed) on a fault and at the end of a stop. */
void guard_tick(guard_state *g, const hal_adc_sample *s, drive_state *d, bool *outputs_on);

/* TICK, every fourth tick (control_tick's slot 2): the live flags. */
static inline void guard_slow_tick(guard_state *g, bool sensor_at_rail, bool out_of_table)
{
    g->live = (uint16_t)((sensor_at_rail ? SUP_FLAG_SENSOR_RANGE : 0) | (out_of_table ? SUP_FLAG_MODEL_RANGE : 0));
}

/* Any (one aligned read): the gate drivers are off (IDLE, FAULT). */
static inline bool guard_outputs_off(sup_state st)
{
    return st == SUP_IDLE || st == SUP_FAULT;
}

/* Any: the drive is on (RAMPING, RUNNING, STOPPING). */
static inline bool guard_driving(sup_state st)
{
    return st == SUP_RAMPING || st == SUP_RUNNING || st == SUP_STOPPING;
}

#endif
