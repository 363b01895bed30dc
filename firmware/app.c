/* app.c - see app.h: the composition root. The order the modules start
 * in, the hooks through which the lower ones reach what they need of the
 * higher (the configuration's rules, the supervisor's guard resonance, the
 * block transfer's sinks and its may-write predicate), and the main loop's
 * schedule (every pass, and the 1 ms work). Nothing below calls up into
 * it; it holds no state of its own but the schedule and the unique id. */
#include "firmware/app.h"

#include "hal/hal.h"
#include "firmware/app/approach.h"
#include "firmware/app/coeff_set.h"
#include "firmware/app/drive_limits.h"
#include "firmware/app/feed_rate.h"
#include "firmware/app/gate.h"
#include "firmware/app/health.h"
#include "firmware/app/io.h"
#include "firmware/app/limits.h"
#include "firmware/app/protocol.h"
#include "firmware/app/regulator.h"
#include "firmware/app/resonance.h"
#include "firmware/app/sensor_check.h"
#include "firmware/app/serial_addr.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"
#include "firmware/app/track_control.h"
#include "firmware/app/update.h"
#include "firmware/base/deadline.h"
#include "firmware/proto/transfer.h"
#include "firmware/store/coeff_store.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

/* The watchdog outlasts the longest blocking call of the main loop (a
 * 16 KiB flash sector erase, <= 0.5 s), with margin; the tick's bound on
 * the main loop (APP_MAIN_LOOP_MAX_MS) lies between the two, so a stalled
 * main loop has its outputs cut by the tick before the reset. */
_Static_assert(APP_MAIN_LOOP_MAX_MS > 500u && APP_MAIN_LOOP_MAX_MS < APP_WATCHDOG_MS,
               "the main loop's bound: beyond a flash erase, within the watchdog");

static const fw_coeffs *coeffs = &fw_coeffs_default;

/* BACKGROUND work paced in ticks (the tick is the firmware's clock). */
static uint32_t next_adapt;

void app_use_coeffs(const fw_coeffs *c)
{
    coeffs = c;
}

/* ---- the hooks ---- */

/* A parameter changed: the slew steps and the tick's limits follow it
 * (the sensor's zero keeps its tracked drift). */
static void config_applied(void)
{
    drive_limits_update();
    limits_apply(sensor_check_drift_cc());
}

static const cfg_hooks config_hooks = {
    .valid = limits_valid,
    .allowed = sup_config_allowed,
    .applied = config_applied,
};

static const sup_hooks supervisor_hooks = {
    .guard_cHz = resonance_guard_cHz,
};

/* The block transfer's sinks erase and program flash, which blocks and
 * needs the outputs off: only while the drive is IDLE. */
static bool transfer_may_write(void)
{
    return tick_state() == SUP_IDLE;
}

/* ---- start ---- */

/* The MCU's unique id, read once (hal_board_uid): DeviceInfo's serial and
 * NodeAssign's address (serial_addr.h). `used`: the twin's and QEMU's
 * tests read it in RAM, so the store must stay whatever the optimiser
 * sees. */
__attribute__((used)) static uint8_t app_uid_bytes[HAL_UID_BYTES];

const uint8_t *app_uid(void)
{
    return app_uid_bytes;
}

void app_init(void)
{
    next_adapt = 0;
    hal_board_uid(app_uid_bytes);
    serial_addr_init(app_uid_bytes);
    cfg_set_hooks(&config_hooks);
    bool loaded = cfg_init();
    io_init(); /* the machine's inputs as they are; outputs off (not ready) */
    /* the newest activated stored coefficient set if it validates, else
     * the built-in one (coeff_set.h; DeviceInfo tells which) */
    tick_init(coeff_set_boot(coeffs, 0), coeffs->tick_hz / 1000u * APP_MAIN_LOOP_MAX_MS);
    sensor_check_init();
    cfg_apply();       /* the limits into the tick: from its first period */
    resonance_reset(); /* nothing tracked yet: the open loop */
    regulator_init();
    approach_init();
    coeff_active_info set;
    coeff_set_active(&set);
    regulator_set_changed(set.set_id, set.crc);
    gate_init(); /* the gates' edges (io's consumer), the stored correction */
    feed_rate_init();
    /* the coefficient-set upload's sink (TransferControl target 1) */
    transfer_register(TRANSFER_TARGET_COEFFS, &coeff_store_sink);
    /* the firmware update's sink: the image into the inactive slot (update.h) */
    transfer_register(TRANSFER_TARGET_IMAGE, &update_image_sink);
    transfer_set_may_write(transfer_may_write);
    sup_init(&supervisor_hooks);
    track_control_init(); /* the track's sensors as they are: nothing full yet */
    if (!loaded) {
        sup_set_flag(SUP_FLAG_CONFIG_RESET, true);
    }
    health_init();
    sweep_init();
    protocol_init();
    update_init(); /* both slots read once: on trial, it must confirm itself */
#ifdef FW_TEST_STALL_BEFORE_WATCHDOG
    /* the test build of an image that hangs before its own watchdog start:
     * only the one the bootloader started before the jump can reset it */
    for (;;) {
    }
#endif
    bool watchdog_ok = hal_watchdog_start(APP_WATCHDOG_MS) == 0;
    /* No tick, no supervision: Enable is refused (tick_supervising), and
     * the Heartbeat says degraded. */
    bool tick_running = tick_start() == 0;
    health_started(watchdog_ok, tick_running);
    health_check(protocol_can_started());
}

/* ---- the schedule ---- */

void app_adapt_ms(void)
{
    /* the estimator's frequency factors; kappa and the sensor's
     * plausibility (the model comparison waits while a sweep runs) */
    uint32_t f_cHz = tick_adapt_frequency();
    sensor_check_poll(f_cHz, sweep_active(), resonance_model_freq_cHz(f_cHz));
    sup_motion_check(); /* the motion limit, every ms */
    sweep_poll();       /* the identification sweep (sweep.h), every ms */
    /* the tracked resonance, its guard and the closed loop */
    resonance_poll();
    approach_poll();  /* the part's history, the multi-motion flag */
    feed_rate_poll(); /* the gate count's outer loop, before the regulator takes its set point */
    regulator_poll();
}

/* The ready output: on while the firmware supervises (its tick runs, the
 * main loop keeps its bound), no fault is latched and no track sensor is
 * stuck; off at any fault, as it is off in reset or without power. The
 * track control (and the hopper) right after the inputs' edges. */
static void io_ms(void)
{
    io_poll();
    track_control_poll();
    gate_poll();
    track_control_status ts;
    track_control_get(&ts);
    bool ready = app_outputs_allowed() && tick_state() != SUP_FAULT && !ts.stuck;
    io_set_outputs(1u << HAL_IO_OUT_READY, ready ? 1u << HAL_IO_OUT_READY : 0u);
}

void app_poll(void)
{
    tick_idle_clock();     /* no tick (it could not start): the clock moves on */
    sensor_check_sample(); /* every pass: the zero tracker's residual samples */
    uint32_t now = tick_count();
    if (deadline_reached(now, next_adapt)) {
        next_adapt = now + tick_coeffs()->tick_hz / 1000u;
        app_adapt_ms();
        io_ms(); /* the digital inputs' edges, the ready output */
    }
    protocol_poll();
    health_check(protocol_can_started());
    update_poll(); /* BootCommand's reset, the self-confirmation */
    /* The tick's evidence that the main loop (command handling) runs. */
    tick_main_beat();
    health_kick();
}

bool app_outputs_allowed(void)
{
    return tick_supervising();
}
