/* supervisor.c - see supervisor.h.
 *
 * Shared between BACKGROUND (commands) and TICK (checks, transitions):
 * every field below. BACKGROUND changes them only inside hal_irq_save()
 * sections, so the tick sees each command whole; the tick's own writes are
 * single words read by BACKGROUND under the same mask. */
#include "supervisor.h"

#include "../hal/hal_adc.h"
#include "../hal/hal_board.h"
#include "../hal/hal_pwm.h"
#include "config.h"
#include "control.h"

/* Writers (firmware/shared.h's rules):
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
    uint16_t latched;           /* SUP_FAULT_* latched, SUP_FLAG_* raised */
    uint16_t inputs;            /* fault inputs active in the last tick */
    uint16_t live;              /* non-latching live flags (sensor/model range) */
    /* setpoint */
    bool have_setpoint;
    uint32_t v_dV, f_cHz, ramp_ms;
    /* tick-side limits, in ADC counts (no arithmetic in the tick): the bus
     * window [min, min + span], the current window [lo, lo + span] */
    uint32_t vbus_min_counts, vbus_span;
    uint32_t i_lo, i_span;
} sup_data;

static sup_data sup;

/* ---- configuration -> limits ---- */

void sup_apply_config(void)
{
    const hal_adc_scale *sc = hal_adc_scales();
    uint64_t vmin = (uint64_t)cfg_get(CFG_VBUS_MIN_DV) * 100000u / sc->vbus_uV_per_count;
    uint64_t vmax = (uint64_t)cfg_get(CFG_VBUS_MAX_DV) * 100000u / sc->vbus_uV_per_count;
    uint64_t ilim = (uint64_t)cfg_get(CFG_IMAX_MA) * 1000u / sc->current_uA_per_count;
    control_ctx *ctl = control();
    int32_t gain = cfg_get(CFG_SENSOR_GAIN); /* 0.001 count per (m/s^2) */
    /* LSB_A per 0.01 count: 2^12 / (gain / 1000) / 100, in Q16 */
    int32_t k = (int32_t)(((uint64_t)40960u << 16) / (uint32_t)gain);
    uint32_t m = hal_irq_save();
    if (vmin > HAL_ADC_MAX)
        vmin = HAL_ADC_MAX;
    if (vmax > HAL_ADC_MAX)
        vmax = HAL_ADC_MAX;
    if (ilim > HAL_ADC_MAX)
        ilim = HAL_ADC_MAX;
    sup.vbus_min_counts = (uint32_t)vmin;
    sup.vbus_span = (uint32_t)(vmax > vmin ? vmax - vmin : 0);
    /* a window beyond the ADC's range never trips on its own side */
    int32_t lo = (int32_t)sc->current_zero_count - (int32_t)ilim;
    sup.i_lo = (uint32_t)(lo < 0 ? 0 : lo);
    sup.i_span = (uint32_t)sc->current_zero_count + (uint32_t)ilim - sup.i_lo;
    ctl->sensor_on = cfg_get(CFG_SENSOR_MODE) == 1;
    ctl->sens_offset_cc = cfg_get(CFG_SENSOR_OFFSET);
    ctl->sens_k = k;
    hal_irq_restore(m);
}

bool sup_outputs_off(void)
{
    return sup.state == SUP_IDLE || sup.state == SUP_FAULT;
}

/* The guard: f must stay below guard * resonance (both from config and
 * model; the resonance is the model's FRF peak). */
static bool near_resonance(uint32_t f_cHz, int32_t guard_permille)
{
    uint64_t limit = (uint64_t)(uint32_t)control()->c->resonance_cHz * (uint32_t)guard_permille;
    return (uint64_t)f_cHz * 1000u >= limit;
}

static sup_reject validate(uint32_t v_dV, uint32_t f_cHz, uint32_t ramp_ms, int32_t vmax, int32_t fmin,
                           int32_t fmax, int32_t guard)
{
    if (v_dV > (uint32_t)vmax || f_cHz < (uint32_t)fmin || f_cHz > (uint32_t)fmax || ramp_ms > 60000u)
        return SUP_REJ_OUT_OF_RANGE;
    if (near_resonance(f_cHz, guard))
        return SUP_REJ_NEAR_RESONANCE;
    return SUP_OK;
}

sup_reject sup_config_allowed(uint32_t index, int32_t value)
{
    if (!sup.have_setpoint)
        return SUP_OK;
    int32_t vmax = cfg_get(CFG_VMAX_DV), fmin = cfg_get(CFG_FMIN_CHZ), fmax = cfg_get(CFG_FMAX_CHZ);
    int32_t guard = cfg_get(CFG_RES_GUARD_PERMILLE);
    if (index == CFG_VMAX_DV)
        vmax = value;
    else if (index == CFG_FMIN_CHZ)
        fmin = value;
    else if (index == CFG_FMAX_CHZ)
        fmax = value;
    else if (index == CFG_RES_GUARD_PERMILLE)
        guard = value;
    else
        return SUP_OK;
    /* a running drive must stay within the limits; an idle setpoint is
     * simply re-validated at the next Enable */
    if (sup_outputs_off())
        return SUP_OK;
    return validate(sup.v_dV, sup.f_cHz, 0, vmax, fmin, fmax, guard) == SUP_OK ? SUP_OK : SUP_REJ_WRONG_STATE;
}

/* ---- steering the drive (BACKGROUND, under the mask) ---- */

/* Per-tick steps so the ramp takes ramp_ms but never beats the slew limits. */
static void program_ramp(drive_state *d, uint32_t tick_hz, int32_t amp_target, uint32_t inc_target,
                         uint32_t ramp_ms)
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

sup_reject sup_set_drive(uint32_t voltage_dV, uint32_t freq_cHz, uint32_t ramp_ms)
{
    if (sup.state == SUP_FAULT)
        return SUP_REJ_FAULT_ACTIVE;
    sup_reject r = validate(voltage_dV, freq_cHz, ramp_ms, cfg_get(CFG_VMAX_DV), cfg_get(CFG_FMIN_CHZ),
                            cfg_get(CFG_FMAX_CHZ), cfg_get(CFG_RES_GUARD_PERMILLE));
    if (r != SUP_OK)
        return r;
    control_ctx *ctl = control();
    uint32_t inc = drive_inc_for(freq_cHz, ctl->c->tick_hz);
    uint32_t m = hal_irq_save();
    sup.have_setpoint = true;
    sup.v_dV = voltage_dV;
    sup.f_cHz = freq_cHz;
    sup.ramp_ms = ramp_ms;
    if (sup.state == SUP_RAMPING || sup.state == SUP_RUNNING) {
        program_ramp(&ctl->drive, ctl->c->tick_hz, amp_of(voltage_dV), inc, ramp_ms);
        sup.state = SUP_RAMPING;
    }
    hal_irq_restore(m);
    return SUP_OK;
}

sup_reject sup_enable(bool run)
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
        return SUP_OK;
    }
    if (sup.state == SUP_FAULT || sup.inputs != 0 || hal_pwm_break_latched())
        return SUP_REJ_FAULT_ACTIVE;
    if (!sup.have_setpoint)
        return SUP_REJ_NO_SETPOINT;
    if (sup.state == SUP_RAMPING || sup.state == SUP_RUNNING)
        return SUP_OK;
    /* the limits may have changed since the setpoint was accepted */
    sup_reject r = validate(sup.v_dV, sup.f_cHz, sup.ramp_ms, cfg_get(CFG_VMAX_DV), cfg_get(CFG_FMIN_CHZ),
                            cfg_get(CFG_FMAX_CHZ), cfg_get(CFG_RES_GUARD_PERMILLE));
    if (r != SUP_OK)
        return r;
    uint32_t inc = drive_inc_for(sup.f_cHz, ctl->c->tick_hz);
    transport_state est;
    bool from_idle = sup.state == SUP_IDLE;
    if (from_idle)
        transport_init(&est, ctl->c, sup.f_cHz); /* divides: outside the mask */
    uint32_t m = hal_irq_save();
    if (from_idle) {
        /* at zero amplitude the frequency may be set at once; the phase
         * runs on continuously */
        ctl->drive.inc = inc;
        ctl->drive.inc_target = inc;
        est.distance_acc = ctl->est.distance_acc;
        ctl->est = est;
    }
    program_ramp(&ctl->drive, ctl->c->tick_hz, amp_of(sup.v_dV), inc, sup.ramp_ms);
    bool on = hal_pwm_enable(true);
    if (on) {
        ctl->outputs_on = true;
        sup.state = SUP_RAMPING;
    }
    hal_irq_restore(m);
    return on ? SUP_OK : SUP_REJ_FAULT_ACTIVE;
}

sup_reject sup_clear_faults(void)
{
    if (sup.inputs & ~SUP_FAULT_BREAK)
        return SUP_REJ_FAULT_ACTIVE;
    if (hal_pwm_break_latched() && !hal_pwm_break_clear())
        return SUP_REJ_FAULT_ACTIVE;
    uint32_t m = hal_irq_save();
    sup.latched = 0;
    sup.inputs = 0;
    if (sup.state == SUP_FAULT)
        sup.state = SUP_IDLE;
    hal_irq_restore(m);
    return SUP_OK;
}

void sup_command_timeout(void)
{
    sup_enable(false);
    sup_set_flag(SUP_FLAG_CMD_TIMEOUT, true);
}

void sup_set_flag(uint16_t flag, bool on)
{
    uint32_t m = hal_irq_save();
    if (on)
        sup.latched |= flag;
    else
        sup.latched &= (uint16_t)~flag;
    hal_irq_restore(m);
}

void sup_get_status(sup_status *s)
{
    control_ctx *ctl = control();
    uint32_t m = hal_irq_save();
    sup_data d = sup;
    int32_t amp = ctl->drive.amp, amp_t = ctl->drive.amp_target;
    uint32_t inc = ctl->drive.inc;
    transport_state est = ctl->est;
    hal_irq_restore(m);
    uint32_t tick = ctl->c->tick_hz;
    s->state = d.state;
    s->faults = (uint16_t)(d.latched | d.inputs | d.live);
    s->voltage_dV = (uint16_t)((amp >> DRIVE_AMP_SHIFT) / 100);
    s->freq_cHz = drive_freq_of(inc, tick);
    s->target_voltage_dV = (uint16_t)((amp_t >> DRIVE_AMP_SHIFT) / 100);
    s->target_freq_cHz = d.f_cHz;
    s->amplitude_cum = transport_amplitude_cum(&est);
    s->speed_cmm_s = transport_speed_cmm_s(&est);
    s->distance_um = transport_distance_um(&est, tick);
    s->part_stage = (uint8_t)est.stage;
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
    sup_apply_config();
}

/* ---- the tick ---- */

void sup_tick(const hal_adc_sample *s)
{
    control_ctx *ctl = control();
    /* two-sided windows as one unsigned compare each */
    uint32_t in = hal_pwm_break_latched() ? SUP_FAULT_BREAK : 0;
    if ((uint32_t)(s->current - sup.i_lo) > sup.i_span)
        in |= SUP_FAULT_OVERCURRENT;
    if ((uint32_t)(s->vbus - sup.vbus_min_counts) > sup.vbus_span) /* below wraps to huge */
        in |= s->vbus < sup.vbus_min_counts ? SUP_FAULT_BUS_LOW : SUP_FAULT_BUS_HIGH;
    sup.inputs = (uint16_t)in;
    sup_state st = sup.state;
    if (st == SUP_IDLE || st == SUP_FAULT)
        return;
    if (in) {
        hal_pwm_enable(false);
        ctl->outputs_on = false;
        drive_zero(&ctl->drive);
        sup.latched |= (uint16_t)in;
        sup.state = SUP_FAULT;
    } else if (st == SUP_RAMPING) {
        if (drive_settled(&ctl->drive))
            sup.state = SUP_RUNNING;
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
