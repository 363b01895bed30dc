/* supervisor.c - see supervisor.h.
 *
 * Shared between BACKGROUND (commands) and TICK (checks, transitions):
 * every field below. BACKGROUND changes them only inside hal_irq_save()
 * sections, so the tick sees each command whole; the tick's own writes are
 * single words read by BACKGROUND under the same mask. */
#include "firmware/app/supervisor.h"

#include "hal/hal_adc.h"
#include "hal/hal_board.h"
#include "hal/hal_pwm.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/base/fixed.h"
#include "firmware/app/sensor_check.h"
#include "firmware/app/resonance.h"

/* Writers (firmware/tick/shared.h's rules):
 *   state      BACKGROUND (commands, under the mask) and TICK (transitions)
 *   latched    BACKGROUND (sup_set_flag, clear, under the mask) and TICK (faults)
 *   inputs     TICK (each tick); BACKGROUND only clears it, under the mask
 *   live       TICK (sup_slow_tick)
 *   setpoint (have_setpoint, v_dV, f_cHz, ramp_ms) and the limits in
 *   counts     BACKGROUND only, under the mask; TICK reads the limits
 * BACKGROUND reads several of them together only under the mask
 * (sup_get_status); a single read outside it (sup_outputs_off) is one
 * aligned access (an enum: a word, or a byte with short enums). */
typedef struct {
    /* state */
    sup_state state;
    uint16_t latched; /* SUP_FAULT_* latched, SUP_FLAG_* raised */
    uint16_t inputs;  /* fault inputs active in the last tick */
    uint16_t live;    /* non-latching live flags (sensor/model range), TICK */
    uint16_t motion;  /* SUP_FLAG_MOTION_LIMIT while capping, BACKGROUND */
    /* setpoint */
    bool have_setpoint;
    uint32_t v_dV, f_cHz, ramp_ms;
    /* tick-side limits, in ADC counts (no arithmetic in the tick): the bus
     * window [min, min + span], the current window [lo, lo + span] */
    uint32_t vbus_min_counts, vbus_span;
    uint32_t i_lo, i_span;
    uint16_t vbus_counts; /* the last tick's bus sample (Enable checks the reciprocal against it) */
    /* the identification sweep (BACKGROUND only): it holds the drive; the
     * user's setpoint kept aside meanwhile */
    bool sweep;
    bool saved_have;
    uint32_t saved_v_dV, saved_f_cHz, saved_ramp_ms;
} sup_data;

static sup_data sup;

/* ---- configuration -> limits ---- */

/* Limits in ADC counts, floored: a reading equal to the count is inside. */
typedef struct {
    uint64_t vmin, vmax, ilim;
} limit_counts;

static limit_counts counts_of(int32_t vmin_dV, int32_t vmax_dV, int32_t imax_mA)
{
    const hal_adc_scale *sc = hal_adc_scales();
    limit_counts c;
    c.vmin = (uint64_t)(uint32_t)vmin_dV * 100000u / sc->vbus_uV_per_count;
    c.vmax = (uint64_t)(uint32_t)vmax_dV * 100000u / sc->vbus_uV_per_count;
    c.ilim = (uint64_t)(uint32_t)imax_mA * 1000u / sc->current_uA_per_count;
    return c;
}

/* The largest current window half-width (counts) that keeps both rails
 * outside: zero - ilim >= 1 and zero + ilim <= HAL_ADC_MAX - 1. */
static uint64_t ilim_max(void)
{
    uint32_t z = hal_adc_scales()->current_zero_count;
    uint32_t up = HAL_ADC_MAX - 1u - z, down = z - 1u;
    return up < down ? up : down;
}

fw_status sup_limits_measurable(int32_t vbus_min_dV, int32_t vbus_max_dV, int32_t imax_mA)
{
    if (vbus_min_dV < 0 || vbus_max_dV < 0 || imax_mA < 0) {
        return FW_OUT_OF_RANGE;
    }
    limit_counts c = counts_of(vbus_min_dV, vbus_max_dV, imax_mA);
    /* bus: 0 counts must read as under-voltage, 4095 as over-voltage */
    if (c.vmin < 1u || c.vmax > HAL_ADC_MAX - 1u) {
        return FW_OUT_OF_RANGE;
    }
    if (c.ilim > ilim_max()) {
        return FW_OUT_OF_RANGE;
    }
    return FW_OK;
}

void sup_apply_config(void)
{
    const hal_adc_scale *sc = hal_adc_scales();
    limit_counts c = counts_of(cfg_get(CFG_VBUS_MIN_DV), cfg_get(CFG_VBUS_MAX_DV), cfg_get(CFG_IMAX_MA));
    /* config.c admits only measurable limits (sup_limits_measurable); should
     * one slip through, it is pulled inside the range, never onto the rail,
     * so a reading at the rail still trips */
    if (c.vmin < 1u) {
        c.vmin = 1u;
    }
    if (c.vmax > HAL_ADC_MAX - 1u) {
        c.vmax = HAL_ADC_MAX - 1u;
    }
    if (c.ilim > ilim_max()) {
        c.ilim = ilim_max();
    }
    control_ctx *ctl = control();
    int32_t gain = cfg_get(CFG_SENSOR_GAIN); /* 0.001 count per (m/s^2) */
    /* LSB_A per 0.01 count: 2^12 / (gain / 1000) / 100, in Q16 */
    int32_t k = (int32_t)(((uint64_t)40960u << 16) / (uint32_t)gain);
    uint32_t m = hal_irq_save();
    sup.vbus_min_counts = (uint32_t)c.vmin;
    sup.vbus_span = (uint32_t)(c.vmax > c.vmin ? c.vmax - c.vmin : 0);
    sup.i_lo = (uint32_t)sc->current_zero_count - (uint32_t)c.ilim;
    sup.i_span = 2u * (uint32_t)c.ilim;
    bool sensor_on = cfg_get(CFG_SENSOR_MODE) == 1;
    if (sensor_on != ctl->sensor_on) {
        /* what was learnt from (or about) the old sensor no longer holds */
        control_sensor_reset();
        sup.latched &= (uint16_t)~SUP_FLAG_SENSOR_RANGE;
    }
    ctl->sensor_on = sensor_on;
    ctl->sens_offset_cc = cfg_get(CFG_SENSOR_OFFSET);
    /* the zero in use keeps the tracked drift (sensor_check.h) */
    ctl->sens_zero_cc = control_sens_zero(ctl->sens_offset_cc, fx_mulhi(ctl->sc.dc_q4, ctl->sc.cc_per_q4));
    ctl->sens_k = k;
    hal_irq_restore(m);
}

bool sup_outputs_off(void)
{
    return sup.state == SUP_IDLE || sup.state == SUP_FAULT;
}

/* The guard: f must stay below guard * resonance. The resonance is the
 * tracked one when valid (resonance.h: the feeder's own, measured while
 * running with the accelerometer), else the active coefficient set's FRF
 * peak; never a parameter file's the feeder may not match. */
static bool near_resonance(uint32_t f_cHz, int32_t guard_permille)
{
    uint64_t limit = (uint64_t)resonance_guard_cHz() * (uint32_t)guard_permille;
    return (uint64_t)f_cHz * 1000u >= limit;
}

static fw_status validate(uint32_t v_dV, uint32_t f_cHz, uint32_t ramp_ms, int32_t vmax, int32_t fmin, int32_t fmax,
                          int32_t guard)
{
    if (v_dV > (uint32_t)vmax || f_cHz < (uint32_t)fmin || f_cHz > (uint32_t)fmax || ramp_ms > 60000u) {
        return FW_OUT_OF_RANGE;
    }
    if (near_resonance(f_cHz, guard)) {
        return FW_NEAR_RESONANCE;
    }
    return FW_OK;
}

fw_status sup_config_allowed(uint32_t index, int32_t value)
{
    if (!sup.have_setpoint) {
        return FW_OK;
    }
    int32_t vmax = cfg_get(CFG_VMAX_DV), fmin = cfg_get(CFG_FMIN_CHZ), fmax = cfg_get(CFG_FMAX_CHZ);
    int32_t guard = cfg_get(CFG_RES_GUARD_PERMILLE);
    if (index == CFG_VMAX_DV) {
        vmax = value;
    } else if (index == CFG_FMIN_CHZ) {
        fmin = value;
    } else if (index == CFG_FMAX_CHZ) {
        fmax = value;
    } else if (index == CFG_RES_GUARD_PERMILLE) {
        guard = value;
    } else {
        return FW_OK;
    }
    /* a running drive must stay within the limits; an idle setpoint is
     * simply re-validated at the next Enable */
    if (sup_outputs_off()) {
        return FW_OK;
    }
    return validate(sup.v_dV, sup.f_cHz, 0, vmax, fmin, fmax, guard) == FW_OK ? FW_OK : FW_WRONG_STATE;
}

/* ---- steering the drive (BACKGROUND, under the mask) ---- */

/* Per-tick steps so the ramp takes ramp_ms but never beats the slew limits. */
static void program_ramp(drive_state *d, uint32_t tick_hz, int32_t amp_target, uint32_t inc_target, uint32_t ramp_ms)
{
    int32_t slew_v = cfg_get(CFG_SLEW_V_PER_S), slew_hz = cfg_get(CFG_SLEW_HZ_PER_S);
    /* V/s -> 2^-10 mV per tick; Hz/s -> increment per tick (2^32 tick_hz
     * per Hz/s, so at least 2.7 per tick at 1 Hz/s and 40 kHz) */
    int64_t amp_max = ((int64_t)slew_v * 1000 << DRIVE_AMP_SHIFT) / tick_hz;
    uint64_t inc_max = ((uint64_t)slew_hz << 32) / ((uint64_t)tick_hz * tick_hz);
    uint64_t ticks = (uint64_t)ramp_ms * tick_hz / 1000u;
    int64_t damp = (int64_t)amp_target - d->amp;
    uint64_t dinc = inc_target > d->inc ? inc_target - d->inc : d->inc - inc_target;
    int64_t amp_step = amp_max;
    uint64_t inc_step = inc_max;
    if (ticks > 0) {
        int64_t a = (damp < 0 ? -damp : damp) / (int64_t)ticks;
        uint64_t f = dinc / ticks;
        amp_step = a < amp_max ? a : amp_max;
        inc_step = f < inc_max ? f : inc_max;
    }
    d->amp_step = (int32_t)(amp_step > 0 ? amp_step : 1);
    d->inc_step = (uint32_t)(inc_step > 0 ? inc_step : 1);
    d->amp_target = amp_target;
    d->inc_target = inc_target;
}

static int32_t amp_of(uint32_t v_dV)
{
    return (int32_t)(v_dV * 100u) << DRIVE_AMP_SHIFT;
}

/* What refuses an Enable now: a latched fault, a fault input, the break,
 * a bus reciprocal still settling. Called inside the mask, so the answer
 * holds when the command commits. */
static bool enable_blocked(const control_ctx *ctl)
{
    return sup.state == SUP_FAULT || sup.inputs != 0 || hal_pwm_break_latched() ||
           !drive_recip_matches(&ctl->drive, sup.vbus_counts);
}

fw_status sup_set_drive(uint32_t voltage_dV, uint32_t freq_cHz, uint32_t ramp_ms)
{
    if (sup.sweep) {
        return FW_WRONG_STATE; /* the sweep holds the drive (BACKGROUND's own field) */
    }
    if (sup.state == SUP_FAULT) {
        return FW_FAULT_ACTIVE; /* early answer; re-checked under the mask */
    }
    fw_status r = validate(voltage_dV, freq_cHz, ramp_ms, cfg_get(CFG_VMAX_DV), cfg_get(CFG_FMIN_CHZ),
                           cfg_get(CFG_FMAX_CHZ), cfg_get(CFG_RES_GUARD_PERMILLE));
    if (r != FW_OK) {
        return r;
    }
    control_ctx *ctl = control();
    uint32_t inc = drive_inc_for(freq_cHz, ctl->c->tick_hz); /* divides: outside the mask */
    uint32_t m = hal_irq_save();
    /* a tick may have latched a fault since the check above */
    if (sup.state == SUP_FAULT) {
        hal_irq_restore(m);
        return FW_FAULT_ACTIVE;
    }
    /* the same setpoint again (the keep-alive) leaves a ramp in progress
     * alone: re-programming it would stretch it each time */
    bool same = sup.have_setpoint && sup.v_dV == voltage_dV && sup.f_cHz == freq_cHz;
    sup.have_setpoint = true;
    sup.v_dV = voltage_dV;
    sup.f_cHz = freq_cHz;
    sup.ramp_ms = ramp_ms;
    if ((sup.state == SUP_RAMPING || sup.state == SUP_RUNNING) && !same) {
        /* from the present value, over the ramp time given */
        program_ramp(&ctl->drive, ctl->c->tick_hz, amp_of(voltage_dV), inc, ramp_ms);
        sup.state = SUP_RAMPING;
    }
    hal_irq_restore(m);
    return FW_OK;
}

fw_status sup_enable(bool run)
{
    control_ctx *ctl = control();
    if (!run) {
        uint32_t m = hal_irq_save();
        if (sup.state == SUP_RAMPING || sup.state == SUP_RUNNING) {
            /* down at the slew limit: a stop is never stretched */
            program_ramp(&ctl->drive, ctl->c->tick_hz, 0, ctl->drive.inc, 0);
            sup.state = SUP_STOPPING;
        }
        hal_irq_restore(m);
        return FW_OK;
    }
    if (sup.sweep) {
        return FW_WRONG_STATE; /* the sweep holds the drive */
    }
    /* early answers (a command that can not succeed prepares nothing);
     * everything is checked again under the mask */
    if (enable_blocked(ctl)) {
        return FW_FAULT_ACTIVE;
    }
    if (!sup.have_setpoint) {
        return FW_NO_SETPOINT;
    }
    if (sup.state == SUP_RAMPING || sup.state == SUP_RUNNING) {
        return FW_OK;
    }
    /* the limits may have changed since the setpoint was accepted (the
     * configuration and the setpoint change only in BACKGROUND: this
     * answer still holds under the mask) */
    uint32_t v_dV = sup.v_dV, f_cHz = sup.f_cHz, ramp_ms = sup.ramp_ms;
    fw_status r = validate(v_dV, f_cHz, ramp_ms, cfg_get(CFG_VMAX_DV), cfg_get(CFG_FMIN_CHZ), cfg_get(CFG_FMAX_CHZ),
                           cfg_get(CFG_RES_GUARD_PERMILLE));
    if (r != FW_OK) {
        return r;
    }
    /* divides: outside the mask, whether or not it is used */
    uint32_t inc = drive_inc_for(f_cHz, ctl->c->tick_hz);
    transport_state est;
    transport_init(&est, ctl->c, f_cHz);
    uint32_t m = hal_irq_save();
    /* the tick may have run since the checks above: state, fault inputs,
     * the break and the bus are taken again, and the command commits
     * only on what holds now */
    if (enable_blocked(ctl)) {
        hal_irq_restore(m);
        return FW_FAULT_ACTIVE;
    }
    if (sup.state != SUP_IDLE && sup.state != SUP_STOPPING) {
        hal_irq_restore(m);
        return FW_OK; /* already ramping or running */
    }
    if (sup.state == SUP_IDLE) {
        /* at zero amplitude the frequency may be set at once; the phase
         * runs on continuously */
        ctl->drive.inc = inc;
        ctl->drive.inc_target = inc;
        est.distance_acc = ctl->est.distance_acc;
        ctl->est = est;
    }
    program_ramp(&ctl->drive, ctl->c->tick_hz, amp_of(v_dV), inc, ramp_ms);
    bool on = hal_pwm_enable(true);
    if (on) {
        ctl->outputs_on = true;
        sup.state = SUP_RAMPING;
    } else {
        drive_zero(&ctl->drive);
    }
    hal_irq_restore(m);
    return on ? FW_OK : FW_FAULT_ACTIVE;
}

fw_status sup_clear_faults(void)
{
    if (sup.inputs & ~SUP_FAULT_BREAK) {
        return FW_FAULT_ACTIVE;
    }
    if (hal_pwm_break_latched() && !hal_pwm_break_clear()) {
        return FW_FAULT_ACTIVE;
    }
    uint32_t m = hal_irq_save();
    /* a tick since the check may have seen a new fault input: then the
     * latched faults stay */
    if (sup.inputs & ~SUP_FAULT_BREAK) {
        hal_irq_restore(m);
        return FW_FAULT_ACTIVE;
    }
    sup.latched = 0;
    sup.inputs = 0;
    if (sup.state == SUP_FAULT) {
        sup.state = SUP_IDLE;
    }
    /* the sensor's learnt gain and flags start again with the faults */
    control_sensor_reset();
    hal_irq_restore(m);
    return FW_OK;
}

void sup_command_timeout(void)
{
    sup_enable(false);
    sup_set_flag(SUP_FLAG_CMD_TIMEOUT, true);
}

void sup_set_flag(uint16_t flag, bool on)
{
    uint32_t m = hal_irq_save();
    if (on) {
        sup.latched |= flag;
    } else {
        sup.latched &= (uint16_t)~flag;
    }
    hal_irq_restore(m);
}

/* ---- the motion limit (BACKGROUND, every ms) ---- */

#define MOTION_TRIP_PERMILLE 1150u /* trip 15 % beyond the limit */

/* The limit in 0.01 um at f_cHz: min(amp_max, accel_max / w^2). */
static uint32_t motion_limit_cum(uint32_t f_cHz)
{
    uint32_t amax = (uint32_t)cfg_get(CFG_AMP_MAX_CUM);
    if (f_cHz == 0) {
        return amax > 0 ? amax : 1;
    }
    /* A = a / (2 pi f)^2: in 0.01 um, a in m/s^2, f in 0.01 Hz:
     * A = a * 1e8 * 1e4 / (4 pi^2 f_cHz^2); 1e12 / (4 pi^2) = 25330295910 */
    uint64_t w2 = (uint64_t)f_cHz * f_cHz;
    uint64_t acc = (uint64_t)(uint32_t)cfg_get(CFG_ACCEL_MAX) * 25330295910ull / w2;
    uint32_t lim = acc < amax ? (uint32_t)acc : amax;
    /* >= 100 for any configuration (amp_max_cum >= 100; accel_max >= 10 at
     * 500 Hz gives 101); never 0, a divisor of motion_target */
    return lim > 0 ? lim : 1;
}

/* The platform amplitude the accelerometer measures, 0.01 um: the
 * lock-in's fundamental |dm| (LSB_A = 2^-12 m/s^2, times 8: 5 fraction
 * bits, halved by the demodulation) over w^2:
 * A = |dm| / 8 / 4096 / (2 pi f)^2 m = |dm| * 773020 / f_cHz^2 (0.01 um;
 * 1e12 / (4 pi^2) / 32768 = 773020.3). */
uint32_t sup_measured_amp_cum(int32_t dm_s, int32_t dm_c, uint32_t f_cHz)
{
    /* each square below 2^62, their sum below 2^63: unsigned */
    uint64_t r = fx_isqrt64((uint64_t)((int64_t)dm_s * dm_s) + (uint64_t)((int64_t)dm_c * dm_c));
    if (f_cHz < 100u) {
        f_cHz = 100u;
    }
    uint64_t a = r * 773020u / ((uint64_t)f_cHz * f_cHz);
    return a > UINT32_MAX ? UINT32_MAX : (uint32_t)a;
}

/* The amplitude the motion limit judges, 0.01 um: measured by the
 * accelerometer when it is on (the real platform, whatever the model
 * says), else the observer's model; with the sensor judged implausible
 * (sensor_check.h), which may be a plant far from the model as well as a
 * bad sensor, the larger of the two. */
static uint32_t motion_amplitude_cum(bool sensor, const transport_state *est, int32_t dm_s, int32_t dm_c,
                                     uint32_t f_cHz)
{
    int32_t a_cum = transport_amplitude_cum(est);
    uint32_t a_model = a_cum > 0 ? (uint32_t)a_cum : 0;
    if (!sensor) {
        return a_model;
    }
    uint32_t a_meas = sup_measured_amp_cum(dm_s, dm_c, f_cHz);
    if ((sup.latched | sup.live) & SUP_FLAG_SENSOR_FAULT) {
        return a_meas > a_model ? a_meas : a_model;
    }
    return a_meas;
}

/* The next amplitude target under the limit lim for amplitude a (both
 * 0.01 um; a <= lim * MOTION_TRIP_PERMILLE / 1000): t the present target
 * (2^-10 mV), set the setpoint's, amp the applied amplitude. Updates
 * sup.motion (whether the limit is acting). */
/*@ requires 0 <= t <= 469762048;
    requires 0 <= set <= 469762048;
    requires 0 <= amp <= 469762048;
    requires lim >= 1;
*/
static int32_t motion_target(int32_t t, int32_t set, int32_t amp, uint32_t a, uint32_t lim)
{
    if (a > lim) {
        if (!sup.motion) {
            /* first time over: stop the ramp where the drive is, cut in
             * proportion (the amplitude is proportional to the drive) */
            sup.motion = SUP_FLAG_MOTION_LIMIT;
            return (int32_t)((int64_t)amp * lim / a);
        }
        /* then integral: 1/16 of the relative excess per ms (the amplitude
         * lags the drive by the beam's ~9 ms and the lock-in's ~13 ms) */
        return t - (int32_t)((int64_t)t * (a - lim) / a / 16);
    }
    if (!sup.motion) {
        return t;
    }
    /* back up towards the setpoint, as far as the limit allows */
    int64_t up = (int64_t)t * (lim - a) / lim / 16 + 1;
    if (t + up >= set) {
        sup.motion = 0;
        return set;
    }
    return t + (int32_t)up;
}

static bool drive_running(sup_state st)
{
    return st == SUP_RAMPING || st == SUP_RUNNING || st == SUP_STOPPING;
}

void sup_motion_check(void)
{
    control_ctx *ctl = control();
    uint32_t m = hal_irq_save();
    sup_state st = sup.state;
    transport_state est = ctl->est;
    uint32_t inc = ctl->drive.inc;
    int32_t dm_s = ctl->obs.dm[1][0], dm_c = ctl->obs.dm[1][1];
    bool sensor = ctl->sensor_on;
    hal_irq_restore(m);
    if (!drive_running(st)) {
        sup.motion = 0;
        return;
    }
    uint32_t f_cHz = drive_freq_of(inc, ctl->c->tick_hz);
    uint32_t lim = motion_limit_cum(f_cHz);
    uint32_t a = motion_amplitude_cum(sensor, &est, dm_s, dm_c, f_cHz);
    int64_t slew = ((int64_t)cfg_get(CFG_SLEW_V_PER_S) * 1000 << DRIVE_AMP_SHIFT) / ctl->c->tick_hz;
    int32_t step = (int32_t)(slew > 0 ? slew : 1);
    m = hal_irq_save();
    /* the state may have moved on since the snapshot: act only if it still
     * drives */
    if (drive_running(sup.state)) {
        drive_state *d = &ctl->drive;
        if ((uint64_t)a * 1000u > (uint64_t)lim * MOTION_TRIP_PERMILLE) {
            hal_pwm_enable(false);
            ctl->outputs_on = false;
            drive_zero(d);
            sup.latched |= SUP_FAULT_OVERTRAVEL;
            sup.state = SUP_FAULT;
            sup.motion = 0;
        } else {
            int32_t set = sup.state == SUP_STOPPING ? 0 : amp_of(sup.v_dV);
            int32_t t = motion_target(d->amp_target, set, d->amp, a, lim);
            if (t != d->amp_target) {
                d->amp_target = t < set ? t : set;
                d->amp_step = step;
                if (sup.state == SUP_RUNNING) {
                    sup.state = SUP_RAMPING;
                }
            }
        }
    }
    hal_irq_restore(m);
}

/* ---- for the closed loop and the tracked guard (regulator.c) ---- */

fw_status sup_regulate_amp(int32_t amp)
{
    control_ctx *ctl = control();
    int32_t vmax = amp_of((uint32_t)cfg_get(CFG_VMAX_DV));
    if (amp < 0) {
        amp = 0;
    }
    if (amp > vmax) {
        amp = vmax;
    }
    int64_t slew = ((int64_t)cfg_get(CFG_SLEW_V_PER_S) * 1000 << DRIVE_AMP_SHIFT) / ctl->c->tick_hz;
    int32_t step = (int32_t)(slew > 0 ? slew : 1);
    /* the setpoint in 0.1 V, rounded up: the motion limit caps at it */
    uint32_t v_dV = (uint32_t)(((int64_t)amp + (100 << DRIVE_AMP_SHIFT) - 1) / (100 << DRIVE_AMP_SHIFT));
    uint32_t m = hal_irq_save();
    if (sup.sweep || (sup.state != SUP_RAMPING && sup.state != SUP_RUNNING)) {
        hal_irq_restore(m);
        return FW_WRONG_STATE;
    }
    sup.v_dV = v_dV;
    /* the motion limit, while capping, owns the target (it only lowers it) */
    if (!sup.motion && ctl->drive.amp_target != amp) {
        /* a trim the slew covers within the ms is regulation, not a ramp:
         * the state stays RUNNING (the tick reaches it at once) */
        int32_t d = amp - ctl->drive.amp;
        if (d < 0) {
            d = -d;
        }
        if ((int64_t)d > slew * (int64_t)(ctl->c->tick_hz / 1000u)) {
            sup.state = SUP_RAMPING;
        }
        ctl->drive.amp_target = amp;
        ctl->drive.amp_step = step;
    }
    hal_irq_restore(m);
    return FW_OK;
}

bool sup_guard_limit(void)
{
    control_ctx *ctl = control();
    uint64_t lim = (uint64_t)resonance_guard_cHz() * (uint32_t)cfg_get(CFG_RES_GUARD_PERMILLE) / 1000u;
    if (lim < 2u) {
        return false;
    }
    uint32_t inc_lim = drive_inc_for((uint32_t)lim - 1u, ctl->c->tick_hz); /* strictly below */
    uint32_t f_set = sup.f_cHz;                                            /* BACKGROUND is its only writer */
    uint32_t inc_set = drive_inc_for(f_set, ctl->c->tick_hz);
    uint32_t want = inc_set < inc_lim ? inc_set : inc_lim;
    bool limited = (uint64_t)f_set * 1000u >= lim * 1000u;
    uint64_t inc_max = ((uint64_t)cfg_get(CFG_SLEW_HZ_PER_S) << 32) / ((uint64_t)ctl->c->tick_hz * ctl->c->tick_hz);
    uint32_t m = hal_irq_save();
    /* a sweep crosses the resonance on purpose, at its low voltage */
    if (!sup.sweep && (sup.state == SUP_RAMPING || sup.state == SUP_RUNNING)) {
        /* held below the guard, and back up towards
         * the setpoint as far as the guard allows should the tracked
         * resonance move up again; a target the guard does not touch (a
         * SetDrive's own ramp) is left alone */
        bool clamp = ctl->drive.inc_target > inc_lim || (limited && ctl->drive.inc_target != want);
        if (clamp) {
            ctl->drive.inc_target = want;
            /* away from the resonance at the slew limit; a ramp still below
             * the guard keeps its programmed rate, it just ends there */
            if (ctl->drive.inc > inc_lim) {
                ctl->drive.inc_step = (uint32_t)(inc_max > 0 ? inc_max : 1);
            }
            if (sup.state == SUP_RUNNING) {
                sup.state = SUP_RAMPING;
            }
            limited = true;
        }
    } else {
        limited = false;
    }
    hal_irq_restore(m);
    return limited;
}

void sup_get_status(sup_status *s)
{
    control_ctx *ctl = control();
    uint32_t m = hal_irq_save();
    sup_data d = sup;
    int32_t amp = ctl->drive.amp, amp_t = ctl->drive.amp_target;
    uint32_t inc = ctl->drive.inc;
    bool bus_settled = drive_recip_matches(&ctl->drive, sup.vbus_counts);
    transport_state est = ctl->est;
    hal_irq_restore(m);
    uint32_t tick = ctl->c->tick_hz;
    s->state = d.state;
    s->faults = (uint16_t)(d.latched | d.inputs | d.live | d.motion | (bus_settled ? 0 : SUP_FLAG_BUS_SETTLING));
    s->voltage_dV = (uint16_t)((amp >> DRIVE_AMP_SHIFT) / 100);
    s->freq_cHz = drive_freq_of(inc, tick);
    s->target_voltage_dV = (uint16_t)((amp_t >> DRIVE_AMP_SHIFT) / 100);
    s->target_freq_cHz = d.f_cHz;
    s->amplitude_cum = transport_amplitude_cum(&est);
    s->speed_cmm_s = transport_speed_cmm_s(&est);
    s->distance_um = transport_distance_um(&est, tick);
    s->part_stage = (uint8_t)est.stage;
    s->model_only = !ctl->sensor_use;
    int32_t g2 = est.gamma2_q16 > 0 ? est.gamma2_q16 : 0;
    /* Gamma in Q8.8 = sqrt(Gamma^2 Q16) */
    uint32_t x = (uint32_t)g2, r = 0;
    for (uint32_t bit = 1u << 30; bit; bit >>= 2) {
        if (x >= r + bit) {
            x -= r + bit;
            r = (r >> 1) + bit;
        } else {
            r >>= 1;
        }
    }
    s->throw_number_q8 = (uint16_t)(r > 0xFFFF ? 0xFFFF : r);
}

void sup_init(void)
{
    sup = (sup_data){0};
    sup.state = SUP_IDLE;
    hal_adc_sample s;
    hal_adc_read(&s); /* the bus as control_init saw it */
    sup.vbus_counts = s.vbus;
    sup_apply_config();
}

/* ---- the tick ---- */

void sup_tick(const hal_adc_sample *s)
{
    control_ctx *ctl = control();
    /* two-sided windows as one unsigned compare each */
    uint32_t in = hal_pwm_break_latched() ? SUP_FAULT_BREAK : 0;
    if ((uint32_t)(s->current - sup.i_lo) > sup.i_span) {
        in |= SUP_FAULT_OVERCURRENT;
    }
    if ((uint32_t)(s->vbus - sup.vbus_min_counts) > sup.vbus_span) { /* below wraps to huge */
        in |= s->vbus < sup.vbus_min_counts ? SUP_FAULT_BUS_LOW : SUP_FAULT_BUS_HIGH;
    }
    sup.inputs = (uint16_t)in;
    sup.vbus_counts = s->vbus;
    sup_state st = sup.state;
    if (st == SUP_IDLE || st == SUP_FAULT) {
        return;
    }
    if (in) {
        hal_pwm_enable(false);
        ctl->outputs_on = false;
        drive_zero(&ctl->drive);
        sup.latched |= (uint16_t)in;
        sup.state = SUP_FAULT;
    } else if (st == SUP_RAMPING) {
        if (drive_settled(&ctl->drive)) {
            sup.state = SUP_RUNNING;
        }
    } else if (st == SUP_STOPPING && ctl->drive.amp == 0) {
        hal_pwm_enable(false);
        ctl->outputs_on = false;
        sup.state = SUP_IDLE;
    }
}

void sup_slow_tick(void)
{
    control_ctx *ctl = control();
    sup.live = (uint16_t)((ctl->sensor_at_rail ? SUP_FLAG_SENSOR_RANGE : 0) |
                          (ctl->est.out_of_table ? SUP_FLAG_MODEL_RANGE : 0));
}

/* ---- the identification sweep's drive (sweep.c; supervisor.h) ---- */

static bool sweep_freq_ok(uint32_t f_cHz)
{
    return f_cHz >= (uint32_t)cfg_get(CFG_FMIN_CHZ) && f_cHz <= SUP_SWEEP_FMAX_CHZ;
}

fw_status sup_sweep_begin(uint32_t v_dV, uint32_t f_cHz)
{
    control_ctx *ctl = control();
    if (v_dV == 0 || v_dV > (uint32_t)cfg_get(CFG_SWEEP_VMAX_DV) || !sweep_freq_ok(f_cHz)) {
        return FW_OUT_OF_RANGE;
    }
    if (sup.sweep) {
        return FW_WRONG_STATE;
    }
    if (enable_blocked(ctl)) {
        return FW_FAULT_ACTIVE;
    }
    if (sup.state != SUP_IDLE) {
        return FW_WRONG_STATE;
    }
    /* divides: outside the mask */
    uint32_t inc = drive_inc_for(f_cHz, ctl->c->tick_hz);
    transport_state est;
    transport_init(&est, ctl->c, f_cHz);
    uint32_t m = hal_irq_save();
    /* as sup_enable: what the tick may have changed is taken again */
    if (enable_blocked(ctl) || sup.state != SUP_IDLE) {
        fw_status r = sup.state == SUP_IDLE || sup.state == SUP_FAULT ? FW_FAULT_ACTIVE : FW_WRONG_STATE;
        hal_irq_restore(m);
        return r;
    }
    ctl->drive.inc = inc;
    ctl->drive.inc_target = inc;
    est.distance_acc = ctl->est.distance_acc;
    ctl->est = est;
    program_ramp(&ctl->drive, ctl->c->tick_hz, amp_of(v_dV), inc, 0);
    bool on = hal_pwm_enable(true);
    if (on) {
        sup.saved_have = sup.have_setpoint;
        sup.saved_v_dV = sup.v_dV;
        sup.saved_f_cHz = sup.f_cHz;
        sup.saved_ramp_ms = sup.ramp_ms;
        /* the motion limit and the config checks read the drive's setpoint */
        sup.have_setpoint = true;
        sup.v_dV = v_dV;
        sup.f_cHz = f_cHz;
        sup.ramp_ms = 0;
        sup.sweep = true;
        ctl->outputs_on = true;
        sup.state = SUP_RAMPING;
    } else {
        drive_zero(&ctl->drive);
    }
    hal_irq_restore(m);
    return on ? FW_OK : FW_FAULT_ACTIVE;
}

fw_status sup_sweep_step(uint32_t f_cHz)
{
    if (!sweep_freq_ok(f_cHz)) {
        return FW_OUT_OF_RANGE;
    }
    control_ctx *ctl = control();
    uint32_t inc = drive_inc_for(f_cHz, ctl->c->tick_hz); /* divides: outside the mask */
    uint32_t m = hal_irq_save();
    if (!sup.sweep || (sup.state != SUP_RAMPING && sup.state != SUP_RUNNING)) {
        hal_irq_restore(m);
        return FW_WRONG_STATE;
    }
    sup.f_cHz = f_cHz;
    /* the amplitude target as it is (the motion limit may be cutting it) */
    program_ramp(&ctl->drive, ctl->c->tick_hz, ctl->drive.amp_target, inc, 0);
    sup.state = SUP_RAMPING;
    hal_irq_restore(m);
    return FW_OK;
}

void sup_sweep_end(void)
{
    if (!sup.sweep) {
        return;
    }
    control_ctx *ctl = control();
    uint32_t m = hal_irq_save();
    if (sup.state == SUP_RAMPING || sup.state == SUP_RUNNING) {
        program_ramp(&ctl->drive, ctl->c->tick_hz, 0, ctl->drive.inc, 0);
        sup.state = SUP_STOPPING;
    }
    sup.have_setpoint = sup.saved_have;
    sup.v_dV = sup.saved_v_dV;
    sup.f_cHz = sup.saved_f_cHz;
    sup.ramp_ms = sup.saved_ramp_ms;
    sup.sweep = false;
    hal_irq_restore(m);
}

bool sup_sweeping(void)
{
    return sup.sweep;
}
