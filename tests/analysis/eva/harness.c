/* harness.c - Frama-C EVA's entry point for the tick path: the firmware
 * initialised as app_init() does (defaults, then every configuration
 * parameter set to any value its row allows, through cfg_set's checks),
 * then any sequence of ticks interleaved with the BACKGROUND work that
 * changes what the tick sees (a drive command, Enable/Stop, the
 * per-millisecond frequency factors and observer adaptation). Each
 * alarm EVA raises is listed in tests/analysis/eva-alarms.txt. */
#include "__fc_builtin.h"

#include "app.h"
#include "config.h"
#include "config_params.h"
#include "control.h"
#include "supervisor.h"

#define CFG_SET_ANY(index, name, unit, lo, hi, dflt) (void)cfg_set(index, Frama_C_interval(lo, hi));

int main(void)
{
    cfg_reset_defaults();
    control_init(&fw_coeffs_default);
    sup_init();
    CFG_PARAMS(CFG_SET_ANY)
    control_ctx *ctl = control();
    /* the loop: EVA widens it to any number of iterations */
    while (Frama_C_nondet(0, 1)) {
        switch (Frama_C_interval(0, 4)) {
        case 0:
            (void)sup_set_drive((uint32_t)Frama_C_interval(0, 3000), (uint32_t)Frama_C_interval(100, 50000),
                                (uint32_t)Frama_C_interval(0, 60000));
            break;
        case 1:
            (void)sup_enable(Frama_C_nondet(0, 1));
            break;
        case 2: {
            uint32_t f_cHz = drive_freq_of(ctl->drive.inc, ctl->c->tick_hz);
            transport_set_frequency(&ctl->est, ctl->c, f_cHz);
            if (ctl->sensor_on)
                (void)observer_adapt(&ctl->obs, ctl->c, f_cHz);
            break;
        }
        default:
            control_tick();
            break;
        }
    }
    return 0;
}
