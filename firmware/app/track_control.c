/* track_control.c - see track_control.h. BACKGROUND only. */
#include "firmware/app/track_control.h"

#include "firmware/app/io.h"
#include "firmware/app/supervisor.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

enum { GATES = 2 };

typedef struct {
    uint8_t level[GATES];     /* the debounced levels seen at the last poll */
    uint32_t held_ms[GATES];  /* how long each has held its level (saturates) */
    uint32_t stuck_ms[GATES]; /* blocked while the drive is on (saturates) */
    uint8_t mode;
    bool full, stuck, hopper;
    uint32_t full_events, stuck_events;
} track_data;

static track_data T;

static const uint8_t GATE_IN[GATES] = {HAL_IO_IN_GATE1, HAL_IO_IN_GATE2};

void track_control_init(void)
{
    T = (track_data){0};
    for (unsigned g = 0; g < GATES; g++) {
        T.level[g] = io_level(GATE_IN[g]) ? 1u : 0u;
    }
    T.mode = (uint8_t)cfg_get(CFG_TRACK_MODE);
}

/* x + 1 if up, saturating */
static uint32_t sat_inc(uint32_t x, bool up)
{
    return x + (up && x != UINT32_MAX);
}

/* The gates' timers from their debounced levels; on: the drive is on. */
static void timers(bool on)
{
    for (unsigned g = 0; g < GATES; g++) {
        uint8_t l = io_level(GATE_IN[g]) ? 1u : 0u;
        /* a debounced edge restarts the timer: a gap or a part shorter
         * than it never completes it */
        T.held_ms[g] = l != T.level[g] ? 0u : sat_inc(T.held_ms[g], true);
        T.level[g] = l;
        T.stuck_ms[g] = l ? sat_inc(T.stuck_ms[g], on) : 0u;
    }
}

/* Full or free by mode: hi is the sensor that says full (GATE2 in mode
 * 2), GATE1 the one that says free. */
static bool judge_full(uint32_t mode, unsigned hi)
{
    if (mode == 0u) {
        return false;
    }
    if (!T.full) {
        return T.level[hi] && T.held_ms[hi] >= (uint32_t)cfg_get(CFG_TRACK_ON_MS);
    }
    return !(!T.level[0] && T.held_ms[0] >= (uint32_t)cfg_get(CFG_TRACK_OFF_MS));
}

/* A sensor in use (GATE1; GATE2 too in mode 2) blocked too long with
 * the drive on. */
static bool judge_stuck(uint32_t mode, unsigned hi)
{
    uint32_t lim = (uint32_t)cfg_get(CFG_TRACK_STUCK_MS);
    bool stuck = false;
    for (unsigned g = 0; mode != 0u && lim != 0u && g <= hi; g++) {
        stuck |= T.stuck_ms[g] >= lim;
    }
    return stuck;
}

/* The hopper on GATE1 with its own timers. */
static bool hopper(bool allowed)
{
    if (!allowed) {
        return false;
    }
    if (!T.hopper) {
        return !T.level[0] && T.held_ms[0] >= (uint32_t)cfg_get(CFG_HOPPER_ON_MS);
    }
    return !(T.level[0] && T.held_ms[0] >= (uint32_t)cfg_get(CFG_HOPPER_OFF_MS));
}

void track_control_poll(void)
{
    sup_state st = tick_state();
    bool on = st == SUP_RAMPING || st == SUP_RUNNING;
    timers(on);
    uint32_t mode = (uint32_t)cfg_get(CFG_TRACK_MODE);
    unsigned hi = mode == 2u ? 1u : 0u;
    bool was_full = T.full;
    T.full = judge_full(mode, hi);
    bool stuck = judge_stuck(mode, hi);
    T.stuck_events += stuck && !T.stuck;
    T.stuck = stuck;
    T.full |= stuck; /* a jam at the sensor must not be fed more parts */
    T.full_events += T.full && !was_full;
    T.mode = (uint8_t)mode;
    sup_track_gate(T.full ? (uint32_t)cfg_get(CFG_TRACK_LOW_PERMILLE) : 1000u);
    T.hopper = hopper(mode != 0u && on && !stuck);
    io_set_outputs(1u << HAL_IO_OUT_HOPPER, (uint32_t)T.hopper << HAL_IO_OUT_HOPPER);
}

void track_control_get(track_control_status *s)
{
    *s = (track_control_status){
        .mode = T.mode,
        .full = T.full,
        .stuck = T.stuck,
        .hopper = T.hopper,
        .full_events = T.full_events,
        .stuck_events = T.stuck_events,
    };
}
