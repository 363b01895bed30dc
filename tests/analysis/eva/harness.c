/* harness.c - Frama-C EVA's entry point for the tick path: the firmware
 * initialised as app_init() does (defaults, then every configuration
 * parameter set to any value its row allows, through cfg_set's checks),
 * then any sequence of ticks (control_tick, the real one) interleaved with
 * the BACKGROUND work that changes what the tick reads, each the real
 * code, not a copy:
 *   - a drive command (sup_set_drive: any voltage, frequency, ramp),
 *     Enable/Stop (sup_enable), ClearFaults, the command timeout;
 *   - a configuration change at run time (cfg_set: any parameter, any
 *     value its row allows; the hooks app_init registers: limits_apply,
 *     the slew steps, the sensor's scale);
 *   - app_poll's per-pass sensor sample (sensor_check_sample) and its
 *     per-millisecond work (app_adapt_ms, app.h: the transport estimator's
 *     frequency factors, kappa through observer_adapt and the sensor check,
 *     the motion limit).
 * app_poll itself is not called: the rest of it is CAN I/O and the
 * watchdog, which write nothing the tick reads but main_beat (a counter
 * the tick compares for equality only). Each alarm EVA raises is listed,
 * with its reason, in tests/analysis/eva-alarms.txt. */
#include "__fc_builtin.h"

#include "firmware/app.h"
#include "firmware/app/drive_limits.h"
#include "firmware/app/limits.h"
#include "firmware/app/resonance.h"
#include "firmware/app/sensor_check.h"
#include "firmware/app/supervisor.h"
#include "firmware/store/config.h"
#include "firmware/store/config_params.h"

#define CFG_SET_ANY(index, name, unit, lo, hi, dflt) (void)cfg_set(index, Frama_C_interval(lo, hi));
#define CFG_CASE(index, name, unit, lo, hi, dflt)       \
    case index:                                         \
        (void)cfg_set(index, Frama_C_interval(lo, hi)); \
        break;

static void cfg_set_any(void)
{
    switch (Frama_C_interval(0, CFG_COUNT - 1)) {
        CFG_PARAMS(CFG_CASE)
    default:
        break;
    }
}

/* app_init's wiring of the configuration and the supervisor (app.c) */
static void config_applied(void)
{
    drive_limits_update();
    limits_apply(sensor_check_drift_cc());
}

static const cfg_hooks config_hooks = {limits_valid, sup_config_allowed, config_applied};
static const sup_hooks supervisor_hooks = {resonance_guard_cHz};

int main(void)
{
    cfg_set_hooks(&config_hooks);
    cfg_reset_defaults();
    tick_init(&fw_coeffs_default, 30000u);
    sensor_check_init();
    cfg_apply();
    resonance_reset();
    sup_init(&supervisor_hooks);
    CFG_PARAMS(CFG_SET_ANY)
    /* the loop: EVA widens it to any number of iterations */
    while (Frama_C_nondet(0, 1)) {
        switch (Frama_C_interval(0, 7)) {
        case 0:
            (void)sup_set_drive((uint32_t)Frama_C_interval(0, 3000), (uint32_t)Frama_C_interval(100, 50000),
                                (uint32_t)Frama_C_interval(0, 60000));
            break;
        case 1:
            (void)sup_enable(Frama_C_nondet(0, 1));
            break;
        case 2:
            if (Frama_C_nondet(0, 1)) {
                (void)sup_clear_faults();
            } else {
                sup_command_timeout();
            }
            break;
        case 3:
            cfg_set_any();
            break;
        case 4:
            sensor_check_sample();
            break;
        case 5:
            app_adapt_ms();
            break;
        default:
            control_tick();
            break;
        }
    }
    return 0;
}
