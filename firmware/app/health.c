/* health.c - see health.h. */
#include "firmware/app/health.h"

#include "hal/hal.h"
#include "firmware/app/supervisor.h"
#include "firmware/tick/tick.h"

/* BACKGROUND only. */
typedef struct {
    uint32_t kicked_at;     /* tick_count() at the last watchdog kick */
    uint32_t overruns_seen; /* hal_tick_overruns() at the last check */
    uint32_t reset_cause, fault_pc, fault_exception, clock_source;
    bool tick_running, watchdog_ok;
} health_state;

static health_state H;

static bool clock_degraded(uint32_t source)
{
    return source != HAL_CLOCK_CRYSTAL && source != HAL_CLOCK_FIXED;
}

void health_init(void)
{
    H = (health_state){0};
    uint32_t fault_pc = 0;
    H.reset_cause = hal_reset_cause(&fault_pc);
    H.fault_pc = fault_pc;
    H.fault_exception = hal_fault_exception();
    H.clock_source = hal_clock_source();
    if (H.reset_cause == HAL_RESET_WATCHDOG || H.reset_cause == HAL_RESET_HARD_FAULT) {
        sup_set_flag(SUP_FLAG_RESET_FAULT, true);
    }
}

void health_started(bool watchdog_ok, bool tick_running)
{
    H.watchdog_ok = watchdog_ok;
    H.tick_running = tick_running;
}

void health_check(bool can_started)
{
    uint32_t ov = hal_tick_overruns();
    bool degraded = !H.tick_running || !H.watchdog_ok || clock_degraded(H.clock_source) || !can_started ||
                    ov != H.overruns_seen;
    H.overruns_seen = ov;
    if (degraded) {
        sup_set_flag(SUP_FLAG_DEGRADED, true);
    }
}

void health_kick(void)
{
    /* Tick-alive: kick only if the tick ran, with its checks, since the
     * last kick, and never again once the tick has seen this loop stall
     * (the reset then follows: outputs off, SUP_FLAG_RESET_FAULT). */
    uint32_t t = tick_count();
    if (t != H.kicked_at && !tick_main_stalled()) {
        H.kicked_at = t;
        hal_watchdog_kick();
    }
}

void health_get(health_info *h)
{
    h->reset_cause = H.reset_cause;
    h->fault_pc = H.fault_pc;
    h->fault_exception = H.fault_exception;
    h->clock_source = H.clock_source;
    h->tick_running = H.tick_running;
    h->watchdog_ok = H.watchdog_ok;
    h->main_stalled = tick_main_stalled();
    h->tick_overruns = hal_tick_overruns();
    h->tick_worst_ns = hal_tick_worst_ns();
    uint32_t hz = tick_coeffs()->tick_hz;
    h->uptime_s = hz ? tick_count() / hz : 0;
}
