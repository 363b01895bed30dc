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
 * The coefficient set is any the check accepts (coeff_blob.c), not the
 * built-in one: every field the tick reads any value in its range of
 * firmware/store/coeff_bounds.h (the check's relations between fields,
 * e.g. the corrected loop's stability, are what the remaining alarms'
 * reasons rest on, eva-alarms.txt).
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
#include "firmware/store/coeff_bounds.h"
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

/* any set coeff_blob_check accepts, field by field (its tick rate and
 * sine table the firmware's own, as coeff_blob_check_image requires) */
static fw_coeffs any_set;

static void any_coeffs(void)
{
    any_set = fw_coeffs_default;
    any_set.n_modes = (uint32_t)Frama_C_interval(1, FW_MAX_MODES);
    for (int r = 0; r < FW_MAX_MODES; r++) {
        fw_mode_coeffs *m = &any_set.mode[r];
        m->a11 = Frama_C_interval(COEFF_A_MIN, COEFF_A_MAX);
        m->a12 = Frama_C_interval(COEFF_A_MIN, COEFF_A_MAX);
        m->a21 = Frama_C_interval(COEFF_A_MIN, COEFF_A_MAX);
        m->a22 = Frama_C_interval(COEFF_A_MIN, COEFF_A_MAX);
        m->b1 = Frama_C_interval(-COEFF_B_ABS_MAX, COEFF_B_ABS_MAX);
        m->b2 = Frama_C_interval(-COEFF_B_ABS_MAX, COEFF_B_ABS_MAX);
        m->w = Frama_C_interval(COEFF_W_MIN, COEFF_W_MAX);
        m->kp = Frama_C_interval(-(1 << 28), -1); /* -w^2 / 2^34, w < 2^31 */
        m->kq = Frama_C_interval(COEFF_KQ_MIN, 0);
        m->lp = Frama_C_interval(-COEFF_L_ABS_MAX, COEFF_L_ABS_MAX);
        m->lq = Frama_C_interval(-COEFF_L_ABS_MAX, COEFF_L_ABS_MAX);
    }
    any_set.kd = Frama_C_interval(-COEFF_KD_ABS_MAX, COEFF_KD_ABS_MAX);
    any_set.cl_q30 = Frama_C_interval(COEFF_CL_MIN, COEFF_CL_MAX);
    for (int i = 0; i < FW_RESP_SIZE; i++) {
        any_set.resp[i][0] = Frama_C_interval(-COEFF_RESP_ABS_MAX, COEFF_RESP_ABS_MAX);
        any_set.resp[i][1] = Frama_C_interval(-COEFF_RESP_ABS_MAX, COEFF_RESP_ABS_MAX);
    }
    /* f_ref up to Nyquist, the response table's step reaching it */
    any_set.f_ref_cHz = Frama_C_interval(COEFF_FREF_MIN, 50 * (int32_t)any_set.tick_hz);
    any_set.resp_step_cHz = Frama_C_interval(1, (50 * (int32_t)any_set.tick_hz + COEFF_RESP_REACH_CHZ) /
                                                    (FW_RESP_SIZE - 1));
    any_set.sin_alpha_q30 = Frama_C_interval(COEFF_SIN_MIN, COEFF_SIN_MAX);
    any_set.g_lsb_a = Frama_C_interval(COEFF_G_MIN, COEFF_G_MAX);
    any_set.restitution_q15 = Frama_C_interval(COEFF_E_MIN, COEFF_E_MAX);
    any_set.resonance_cHz = Frama_C_interval(COEFF_RES_MIN, 50 * (int32_t)any_set.tick_hz);
    any_set.kw_ref_q24 = Frama_C_interval(COEFF_KW_MIN, COEFF_KW_MAX);
    any_set.gamma2_max_q16 = Frama_C_interval(COEFF_G2MAX_MIN, COEFF_G2MAX_MAX);
    any_set.phi_index_scale = Frama_C_interval(COEFF_SCALE_MIN, COEFF_SCALE_MAX);
    any_set.v_ref_um_s_q16 = Frama_C_interval(COEFF_VREF_MIN, COEFF_VREF_MAX);
    any_set.phi[0] = 0;
    for (int i = 1; i < FW_PHI_SIZE; i++) {
        any_set.phi[i] = (uint32_t)Frama_C_interval(0, (int)COEFF_PHI_MAX);
    }
}

int main(void)
{
    cfg_set_hooks(&config_hooks);
    cfg_reset_defaults();
    any_coeffs();
    tick_init(&any_set, 30000u);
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
