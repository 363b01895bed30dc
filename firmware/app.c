/* app.c - see app.h. */
#include "app.h"

#include "../hal/hal.h"
#include "config.h"
#include "control.h"
#include "protocol.h"
#include "supervisor.h"

/* The watchdog outlasts the longest blocking call of the main loop (a
 * 16 KiB flash sector erase, <= 0.5 s), with margin. */
#define WATCHDOG_MS 1500u

static const fw_coeffs *coeffs = &fw_coeffs_default;

/* BACKGROUND work paced in ticks (the tick is the firmware's clock). */
static uint32_t next_adapt;

void app_use_coeffs(const fw_coeffs *c)
{
    coeffs = c;
}

void app_init(void)
{
    next_adapt = 0;
    bool loaded = cfg_init();
    control_init(coeffs);
    sup_init();
    if (!loaded)
        sup_set_flag(SUP_FLAG_CONFIG_RESET, true);
    uint32_t fault_addr = 0;
    uint32_t cause = hal_reset_cause(&fault_addr);
    if (cause == HAL_RESET_WATCHDOG || cause == HAL_RESET_HARD_FAULT)
        sup_set_flag(SUP_FLAG_RESET_FAULT, true);
    protocol_init();
    hal_watchdog_start(WATCHDOG_MS);
    hal_tick_start(coeffs->tick_hz, control_tick);
}

void app_poll(void)
{
    control_ctx *ctl = control();
    uint32_t now = app_ticks();
    if ((int32_t)(now - next_adapt) >= 0) {
        next_adapt = now + ctl->c->tick_hz / 1000u;
        uint32_t f_cHz = drive_freq_of(ctl->drive.inc, ctl->c->tick_hz);
        transport_set_frequency(&ctl->est, ctl->c, f_cHz);
        if (ctl->sensor_on)
            sup_set_flag(SUP_FLAG_SENSOR_RANGE, !observer_adapt(&ctl->obs, ctl->c, f_cHz));
        sup_motion_check(); /* the motion limit, every ms */
    }
    protocol_poll();
    hal_watchdog_kick();
}
