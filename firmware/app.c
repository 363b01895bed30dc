/* app.c - see app.h. */
#include "firmware/app.h"

#include "firmware/base/deadline.h"
#include "hal/hal.h"
#include "firmware/app/coeff_set.h"
#include "firmware/store/coeff_store.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/proto/protocol.h"
#include "firmware/app/sensor_check.h"
#include "firmware/app/regulator.h"
#include "firmware/app/resonance.h"
#include "firmware/tick/shared.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"
#include "firmware/proto/transfer.h"
#include "firmware/app/update.h"

/* The watchdog outlasts the longest blocking call of the main loop (a
 * 16 KiB flash sector erase, <= 0.5 s), with margin; the tick's bound on
 * the main loop (APP_MAIN_LOOP_MAX_MS) lies between the two, so a stalled
 * main loop has its outputs cut by the tick before the reset. */
_Static_assert(APP_MAIN_LOOP_MAX_MS > 500u && APP_MAIN_LOOP_MAX_MS < APP_WATCHDOG_MS,
               "the main loop's bound: beyond a flash erase, within the watchdog");

static const fw_coeffs *coeffs = &fw_coeffs_default;

/* BACKGROUND only (the main loop's own state). */
typedef struct {
    uint32_t next_adapt;    /* BACKGROUND work paced in ticks (the tick is the firmware's clock) */
    uint32_t kicked_at;     /* app_ticks() at the last watchdog kick */
    uint32_t overruns_seen; /* hal_tick_overruns() at the last check */
    uint32_t reset_cause, fault_pc, fault_exception, clock_source;
    bool tick_running, watchdog_ok;
    uint32_t idle_us; /* no tick: hal_time_us() up to which the clock has moved */
} app_state;

static app_state A;

void app_use_coeffs(const fw_coeffs *c)
{
    coeffs = c;
}

static bool clock_degraded(uint32_t source)
{
    return source != HAL_CLOCK_CRYSTAL && source != HAL_CLOCK_FIXED;
}

/* The board's health into SUP_FLAG_DEGRADED: the persistent causes are
 * raised again after a ClearFaults, a tick overrun once per new one. */
static void check_health(void)
{
    uint32_t ov = hal_tick_overruns();
    protocol_stats ps;
    protocol_get_stats(&ps);
    bool degraded = !A.tick_running || !A.watchdog_ok || clock_degraded(A.clock_source) || !ps.can_started ||
                    ov != A.overruns_seen;
    A.overruns_seen = ov;
    if (degraded) {
        sup_set_flag(SUP_FLAG_DEGRADED, true);
    }
}

void app_init(void)
{
    A = (app_state){0};
    bool loaded = cfg_init();
    /* the newest activated stored coefficient set if it validates, else
     * the built-in one (coeff_set.h; DeviceInfo tells which) */
    control_init(coeff_set_boot(coeffs, 0));
    resonance_reset(); /* nothing tracked yet: the open loop */
    regulator_init();
    /* the coefficient-set upload's sink (TransferControl target 1) */
    transfer_register(TRANSFER_TARGET_COEFFS, &coeff_store_sink);
    /* the firmware update's sink: the image into the inactive slot (update.h) */
    transfer_register(TRANSFER_TARGET_IMAGE, &update_image_sink);
    sup_init();
    if (!loaded) {
        sup_set_flag(SUP_FLAG_CONFIG_RESET, true);
    }
    uint32_t fault_pc = 0;
    A.reset_cause = hal_reset_cause(&fault_pc);
    A.fault_pc = fault_pc;
    A.fault_exception = hal_fault_exception();
    A.clock_source = hal_clock_source();
    if (A.reset_cause == HAL_RESET_WATCHDOG || A.reset_cause == HAL_RESET_HARD_FAULT) {
        sup_set_flag(SUP_FLAG_RESET_FAULT, true);
    }
    sweep_init();
    protocol_init();
    update_init(); /* both slots read once: on trial, it must confirm itself */
    control_ctx *ctl = control();
    /* before the tick starts: it reads them from its first period */
    ctl->beat_limit = coeffs->tick_hz / 1000u * APP_MAIN_LOOP_MAX_MS;
    ctl->beat_deadline = ctl->beat_limit;
    A.watchdog_ok = hal_watchdog_start(APP_WATCHDOG_MS) == 0;
    /* No tick, no supervision: Enable is refused (app_outputs_allowed),
     * and the Heartbeat says degraded. */
    A.tick_running = hal_tick_start(coeffs->tick_hz, control_tick) == 0;
    A.idle_us = hal_time_us();
    check_health();
}

/* No tick (hal_tick_start failed: the board can not run it): the
 * firmware's clock moves on with the microsecond clock instead, so the
 * board still answers, sends its Heartbeat (degraded) and kicks the
 * watchdog; Enable stays refused (app_outputs_allowed). Without it the
 * board would go mute and the watchdog, never kicked, reset it again and
 * again. */
static void idle_clock(void)
{
    uint32_t us_per_tick = 1000000u / coeffs->tick_hz;
    uint32_t n = (hal_time_us() - A.idle_us) / us_per_tick;
    if (n) {
        A.idle_us += n * us_per_tick;
        control_count_ticks_idle(n);
    }
}

/* The frequency-dependent factors, computed outside the mask (they
 * divide) on a copy, and stored under it so the tick never sees half of
 * them; the observer's inputs (its lock-in, written by the tick) are taken
 * under the mask too, so kappa comes from one consistent phasor. */
static void adapt(control_ctx *ctl)
{
    uint32_t f_cHz = drive_freq_of(shared_load(&ctl->drive.inc), ctl->c->tick_hz);
    uint32_t m = hal_irq_save();
    transport_state est = ctl->est;
    hal_irq_restore(m);
    transport_set_frequency(&est, ctl->c, f_cHz);
    m = hal_irq_save();
    ctl->est.inv_u_q24 = est.inv_u_q24;
    ctl->est.inv_w_q31 = est.inv_w_q31;
    ctl->est.kw_q24 = est.kw_q24;
    hal_irq_restore(m);
    /* kappa and the sensor's plausibility (sensor_check.h: it snapshots
     * the lock-in and writes kappa back under the mask) */
    sensor_check_poll(f_cHz);
}

void app_adapt_ms(void)
{
    adapt(control());
    sup_motion_check(); /* the motion limit, every ms */
    sweep_poll();       /* the identification sweep (sweep.h), every ms */
    /* the tracked resonance, its guard and the closed loop */
    resonance_poll();
    regulator_poll();
}

void app_poll(void)
{
    control_ctx *ctl = control();
    if (!A.tick_running) {
        idle_clock();
    }
    sensor_check_sample(); /* every pass: the zero tracker's residual samples */
    uint32_t now = app_ticks();
    if (deadline_reached(now, A.next_adapt)) {
        A.next_adapt = now + ctl->c->tick_hz / 1000u;
        app_adapt_ms();
    }
    protocol_poll();
    check_health();
    update_poll(); /* BootCommand's reset, the self-confirmation */
    /* The tick's evidence that the main loop (command handling) runs;
     * BACKGROUND is its only writer. */
    shared_store(&ctl->main_beat, ctl->main_beat + 1u);
    /* Tick-alive: kick only if the tick ran, with its checks, since the
     * last kick, and never again once the tick has seen this loop stall
     * (the reset then follows: outputs off, SUP_FLAG_RESET_FAULT). */
    uint32_t t = app_ticks();
    if (t != A.kicked_at && !shared_load_bool(&ctl->main_stalled)) {
        A.kicked_at = t;
        hal_watchdog_kick();
    }
}

bool app_outputs_allowed(void)
{
    return A.tick_running && !shared_load_bool(&control()->main_stalled);
}

void app_get_health(app_health *h)
{
    h->reset_cause = A.reset_cause;
    h->fault_pc = A.fault_pc;
    h->fault_exception = A.fault_exception;
    h->clock_source = A.clock_source;
    h->tick_running = A.tick_running;
    h->watchdog_ok = A.watchdog_ok;
    h->main_stalled = shared_load_bool(&control()->main_stalled);
    h->tick_overruns = hal_tick_overruns();
    h->tick_worst_ns = hal_tick_worst_ns();
    uint32_t hz = coeffs->tick_hz;
    h->uptime_s = hz ? app_ticks() / hz : 0;
}
