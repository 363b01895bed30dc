/* health.h - what the firmware knows of the board's health: why the
 * last run ended, the clock, whether the tick and the watchdog started,
 * tick overruns; the SUP_FLAG_DEGRADED flag they raise; and the watchdog's
 * kick, which proves both the tick and the main loop alive.
 *
 * The watchdog (APP_WATCHDOG_MS) is kicked only when the tick count has
 * moved since the last kick (the tick ran, with its guard checks) and the
 * tick has not seen the main loop stall: a stopped tick or a stalled main
 * loop both end in a watchdog reset (the next boot reports
 * SUP_FLAG_RESET_FAULT).
 *
 * Who calls: health_init, health_started INIT; the rest BACKGROUND. */
#ifndef FW_HEALTH_H
#define FW_HEALTH_H

#include <stdbool.h>
#include <stdint.h>

/* The board's health (the Diag message's pages). */
typedef struct {
    uint32_t reset_cause;     /* HAL_RESET_* of the reset before this run */
    uint32_t fault_pc;        /* the faulting PC for HAL_RESET_HARD_FAULT, else 0 */
    uint32_t fault_exception; /* hal_fault_exception(): HAL_FAULT_NONE if none */
    uint32_t clock_source;    /* HAL_CLOCK_* */
    bool tick_running;        /* tick_start succeeded */
    bool watchdog_ok;         /* hal_watchdog_start succeeded */
    bool main_stalled;        /* the tick saw the main loop miss its bound */
    uint32_t tick_overruns;   /* hal_tick_overruns() */
    uint32_t tick_worst_ns;   /* hal_tick_worst_ns(): 0 if not measured */
    uint32_t uptime_s;        /* since tick_init, in ticks (wraps with tick_count) */
} health_info;

/* INIT, after sup_init: reads the reset cause and the clock once (a
 * watchdog or CPU fault raises SUP_FLAG_RESET_FAULT). */
void health_init(void);

/* INIT: whether the watchdog and the tick started. */
void health_started(bool watchdog_ok, bool tick_running);

/* BACKGROUND, every main-loop pass: SUP_FLAG_DEGRADED raised while the
 * tick is not running, the watchdog or CAN (can_started) did not start,
 * the clock fell back; and once per new tick overrun. Persistent causes
 * are raised again after a ClearFaults. */
void health_check(bool can_started);

/* BACKGROUND, every main-loop pass (after command handling): the
 * watchdog's kick, if the tick ran since the last one and the main loop
 * was not given up on. */
void health_kick(void);

/* BACKGROUND. */
void health_get(health_info *h);

#endif
