/* tick.c - see tick.h: control_tick, and every section in which
 * BACKGROUND reads or changes the tick's state with the tick masked. */
#include "firmware/tick/tick.h"

#include "hal/hal_adc.h"
#include "hal/hal_board.h"
#include "hal/hal_pwm.h"
#include "hal/hal_tick.h"
#include "hal/hal_time.h"
#include "firmware/base/assert.h"
#include "firmware/base/deadline.h"
#include "firmware/base/fixed.h"
#include "firmware/tick/control.h"
#include "firmware/tick/shared.h"

/* The functions marked BACKGROUND_ONLY run in the background (INIT, the
 * 1 ms schedule, commands), never in control_tick: built for size as the
 * background's modules are (this folder is built for speed, for
 * control_tick). GCC's cold: optimised for size, placed apart. */
#define BACKGROUND_ONLY __attribute__((cold))

static control_ctx ctl;

control_ctx *control(void)
{
    return &ctl;
}

/* Forget what was learnt about the motion sensor: the observer's input
 * gain kappa back to 1, the lock-in's phasors, the rail flag. Under the
 * mask (or INIT). */
static void sensor_forget(void)
{
    observer_state *o = &ctl.obs;
    observer_reset_kappa(o);
    for (int st = 0; st < 2; st++) {
        o->dm[st][0] = o->dm[st][1] = 0;
        o->du[st] = 0;
    }
    o->demod_shift = OBSERVER_DEMOD_SHIFT_MIN;
    ctl.fe.at_rail = false;
    ctl.fe.meas_sum = 0;
    ctl.fe.meas_sum_ok = false; /* the next lock-in group starts whole */
}

BACKGROUND_ONLY void tick_init(const fw_coeffs *c, uint32_t main_loop_max)
{
    FW_ASSERT(c != 0 && c->tick_hz > 0 && c->n_modes >= 1 && c->n_modes <= FW_MAX_MODES && main_loop_max > 0);
    ctl = (control_ctx){0};
    ctl.c = c;
    /* the reciprocal starts from the bus as read now (0 before the first
     * conversion: then it settles once the bus is measured) */
    hal_adc_sample s;
    hal_adc_read(&s);
    drive_init(&ctl.drive, hal_adc_scales()->vbus_uV_per_count, s.vbus);
    observer_reset(&ctl.obs);
    transport_init(&ctl.est, c, (uint32_t)c->f_ref_cHz);
    guard_init(&ctl.guard, s.vbus);
    /* before the tick starts: it reads them from its first period */
    ctl.beat_limit = main_loop_max;
    ctl.beat_deadline = main_loop_max;
}

BACKGROUND_ONLY int tick_start(void)
{
    ctl.started = hal_tick_start(ctl.c->tick_hz, control_tick) == 0;
    ctl.idle_us = hal_time_us();
    return ctl.started ? 0 : -1;
}

void tick_idle_clock(void)
{
    if (ctl.started) {
        return;
    }
    uint32_t us_per_tick = 1000000u / ctl.c->tick_hz;
    uint32_t n = (hal_time_us() - ctl.idle_us) / us_per_tick;
    if (n) {
        ctl.idle_us += n * us_per_tick;
        shared_store(&ctl.ticks, ctl.ticks + n); /* no tick: BACKGROUND is the only writer */
    }
}

/* ---- the tick ---- */

/* The main loop missed its bound: the bridge off now, and for good (the
 * main loop stops kicking the watchdog once it sees main_stalled, so the
 * board resets; health.c). Rare: kept out of the tick's straight path. */
__attribute__((noinline, cold)) static void main_loop_stalled(void)
{
    hal_pwm_enable(false);
    ctl.outputs_on = false;
    drive_zero(&ctl.drive);
    shared_store_bool(&ctl.main_stalled, true);
}

void control_tick(void)
{
    /* Nothing is checked here at run time (the period's budget): what the
     * tick relies on is proven instead. The state's bounds: Frama-C EVA
     * (tests/analysis/eva-alarms.txt, the ACSL preconditions of drive.h,
     * observer.h, transport.h, sensor_fe.h), checked on every tick by
     * tests/firmware/test_bounds.c; the coefficients: coeff_blob_check
     * before a stored set can run, tick_init's assertion for the built-in. */
    FW_PROVEN(ctl.c != 0 && ctl.c->n_modes >= 1 && ctl.c->n_modes <= FW_MAX_MODES, "tick_init, coeff_blob_check");
    hal_adc_sample s;
    hal_adc_read(&s);
    /* The main loop kicks the watchdog only when this has moved: the tick
     * ran, and its guard checks with it (guard_tick runs on every tick,
     * and BACKGROUND sees the count only once the tick has returned). A
     * plain store: one aligned word (shared.h), read by tick_count(). */
    uint32_t k = ++ctl.ticks;
    guard_tick(&ctl.guard, &s, &ctl.drive, &ctl.outputs_on);

    hal_pwm_duty duty;
    drive_tick(&ctl.drive, ctl.c, &duty);

    /* accelerometer, in LSB_A */
    bool rail = sensor_fe_rail(s.motion);
    bool use;
    int32_t meas = sensor_fe_measure(&ctl.fe, s.motion, rail, &use);
    FW_PROVEN(meas >= -(1 << 25) && meas <= (1 << 25), "EVA: sensor_fe_zero's clamp and the least gain");

    /* the lock-in and the sensor check see every usable sample; the
     * observer's states only a trusted sensor's (observer.h e_mask) */
    observer_tick(&ctl.obs, ctl.c, &ctl.drive, ctl.outputs_on, use, meas);
    ctl.fe.meas_sum += meas;
    ctl.fe.meas_sum_ok &= use;
    /* the part on the observer's platform; a drive cycle begins where the phase wrapped */
    transport_part_tick(&ctl.est, ctl.c, ctl.obs.y, ctl.obs.ydot, ctl.obs.accel, ctl.drive.phase < ctl.drive.inc);

    /* Slower work in turn, one piece per tick: each piece's filters are
     * scaled for its rate (a quarter of the tick's). The sensor's noise
     * measure (sensor_fe.h) sits in slot 1, where the Cortex-M4 budget has
     * room; its judgement and the zero tracker run in BACKGROUND. */
    switch (k & 3u) {
    case 0:
        if (ctl.fe.meas_sum_ok) { /* a group with a sample at the rail is skipped */
            observer_lockin(&ctl.obs, &ctl.drive, ctl.outputs_on, ctl.fe.meas_sum);
        }
        ctl.fe.meas_sum = 0;
        ctl.fe.meas_sum_ok = true;
        ctl.fe.at_rail = ctl.fe.on && rail;
        break;
    case 1:
        observer_lockin_out(&ctl.obs);
        transport_gamma_tick(&ctl.est, ctl.obs.y, ctl.obs.ydot);
        sensor_fe_noise_tick(&ctl.fe, ctl.obs.innovation);
        break;
    case 2: {
        transport_speed_tick(&ctl.est, ctl.c);
        /* here, not with the bus: slot 3 is the fullest */
        guard_slow_tick(&ctl.guard, ctl.fe.at_rail, ctl.est.out_of_table);
        /* the main loop's heartbeat must move within beat_limit ticks */
        uint32_t beat = shared_load(&ctl.main_beat);
        if (beat != ctl.beat_seen) {
            ctl.beat_seen = beat;
            ctl.beat_deadline = k + ctl.beat_limit;
        } else if (deadline_reached(k, ctl.beat_deadline)) {
            main_loop_stalled();
        }
        break;
    }
    default:
        drive_bus_tick(&ctl.drive, s.vbus);
        break;
    }
    hal_pwm_write(&duty);
}

/* ---- single words ---- */

uint32_t tick_count(void)
{
    return shared_load(&ctl.ticks);
}

const fw_coeffs *tick_coeffs(void)
{
    return ctl.c; /* one aligned pointer, written by BACKGROUND only */
}

sup_state tick_state(void)
{
    /* one aligned access (an enum: a word, or a byte with short enums) */
    return *(const volatile sup_state *)&ctl.guard.state;
}

bool tick_outputs_off(void)
{
    return guard_outputs_off(tick_state());
}

bool tick_started(void)
{
    return ctl.started;
}

bool tick_main_stalled(void)
{
    return shared_load_bool(&ctl.main_stalled);
}

bool tick_supervising(void)
{
    return ctl.started && !tick_main_stalled();
}

bool tick_sensor_at_rail(void)
{
    return shared_load_bool(&ctl.fe.at_rail);
}

/* ---- BACKGROUND's reads ---- */

BACKGROUND_ONLY void tick_snapshot(tick_view *v)
{
    FW_ASSERT(v != 0);
    uint32_t m = hal_irq_save();
    const guard_state *g = &ctl.guard;
    v->state = g->state;
    v->latched = g->latched;
    v->inputs = g->inputs;
    v->live = g->live;
    v->amp = ctl.drive.amp;
    v->amp_target = ctl.drive.amp_target;
    v->inc = ctl.drive.inc;
    v->inc_target = ctl.drive.inc_target;
    v->bus_settled = drive_recip_matches(&ctl.drive, g->vbus_counts);
    v->outputs_on = ctl.outputs_on;
    v->sensor_on = ctl.fe.on;
    v->sensor_use = ctl.fe.use;
    v->sensor_at_rail = ctl.fe.at_rail;
    v->dm_s = ctl.obs.dm[1][0];
    v->dm_c = ctl.obs.dm[1][1];
    v->du = ctl.obs.du[1];
    v->ticks = ctl.ticks;
    v->noise_acc = ctl.fe.noise_acc;
    v->est = ctl.est;
    hal_irq_restore(m);
}

bool tick_residual(int32_t *r)
{
    FW_ASSERT(r != 0);
    if (!ctl.fe.on || tick_sensor_at_rail()) {
        return false;
    }
    *r = (int32_t)shared_load((const uint32_t *)&ctl.obs.innovation);
    return true;
}

void tick_main_beat(void)
{
    /* BACKGROUND is its only writer */
    shared_store(&ctl.main_beat, ctl.main_beat + 1u);
}

/* ---- BACKGROUND's commands ---- */

static bool running(sup_state st)
{
    return st == SUP_RAMPING || st == SUP_RUNNING;
}

/* Per-tick steps so the ramp takes ramp_ms but never beats the slew
 * limits. Under the mask: from the drive's values now. */
/* The ramp's invariant (drive.h, the tick's EVA precondition): every
 * amplitude target within [0, 2^29 - 2^26] (458 V; the configuration
 * allows 300 V). */
#define AMP_TARGET_MAX 469762048

BACKGROUND_ONLY static void program_ramp(int32_t amp_target, uint32_t inc_target, uint32_t ramp_ms,
                                         const tick_slew *slew)
{
    FW_ASSERT(slew != 0 && amp_target >= 0 && amp_target <= AMP_TARGET_MAX);
    drive_state *d = &ctl.drive;
    uint32_t tick_hz = ctl.c->tick_hz;
    uint64_t ticks = (uint64_t)ramp_ms * tick_hz / 1000u;
    int64_t damp = (int64_t)amp_target - d->amp;
    uint64_t dinc = inc_target > d->inc ? inc_target - d->inc : d->inc - inc_target;
    int64_t amp_step = slew->amp_max;
    uint64_t inc_step = slew->inc_max;
    if (ticks > 0) {
        int64_t a = (damp < 0 ? -damp : damp) / (int64_t)ticks;
        uint64_t f = dinc / ticks;
        amp_step = a < slew->amp_max ? a : slew->amp_max;
        inc_step = f < slew->inc_max ? f : slew->inc_max;
    }
    d->amp_step = (int32_t)(amp_step > 0 ? amp_step : 1);
    d->inc_step = (uint32_t)(inc_step > 0 ? inc_step : 1);
    d->amp_target = amp_target;
    d->inc_target = inc_target;
}

/* What refuses a start now: a latched fault, a fault input, the break, a
 * bus reciprocal still settling. Under the mask, so the answer holds when
 * the command commits. */
BACKGROUND_ONLY static bool start_blocked(void)
{
    const guard_state *g = &ctl.guard;
    return g->state == SUP_FAULT || g->inputs != 0 || hal_pwm_break_latched() ||
           !drive_recip_matches(&ctl.drive, g->vbus_counts);
}

BACKGROUND_ONLY fw_status tick_set_drive(bool same, int32_t amp, uint32_t inc, uint32_t ramp_ms, const tick_slew *slew)
{
    uint32_t m = hal_irq_save();
    /* a tick may have latched a fault since the caller's checks */
    if (ctl.guard.state == SUP_FAULT) {
        hal_irq_restore(m);
        return FW_FAULT_ACTIVE;
    }
    if (running(ctl.guard.state) && !same) {
        /* from the present value, over the ramp time given */
        program_ramp(amp, inc, ramp_ms, slew);
        ctl.guard.state = SUP_RAMPING;
    }
    hal_irq_restore(m);
    return FW_OK;
}

BACKGROUND_ONLY fw_status tick_start_drive(int32_t amp, uint32_t inc, uint32_t ramp_ms, const transport_state *est,
                                           bool idle_only, const tick_slew *slew)
{
    uint32_t m = hal_irq_save();
    /* the tick may have run since the caller's checks: state, fault
     * inputs, the break and the bus are taken again, and the command
     * commits only on what holds now */
    sup_state st = ctl.guard.state;
    if (start_blocked() || (idle_only && st != SUP_IDLE)) {
        fw_status r = !idle_only || st == SUP_IDLE || st == SUP_FAULT ? FW_FAULT_ACTIVE : FW_WRONG_STATE;
        hal_irq_restore(m);
        return r;
    }
    if (st != SUP_IDLE && st != SUP_STOPPING) {
        hal_irq_restore(m);
        return FW_OK; /* already ramping or running */
    }
    if (st == SUP_IDLE) {
        /* at zero amplitude the frequency may be set at once, and the
         * phase starts at 0: the drive rises from a zero crossing of the
         * sine, so a start from IDLE is the same whatever ran before (the
         * part's motion at a point with more than one depends on the
         * phase its drive began at) */
        ctl.drive.phase = 0;
        ctl.drive.inc = inc;
        ctl.drive.inc_target = inc;
        int64_t distance = ctl.est.distance_acc;
        ctl.est = *est;
        ctl.est.distance_acc = distance;
    }
    program_ramp(amp, inc, ramp_ms, slew);
    bool on = hal_pwm_enable(true);
    if (on) {
        ctl.outputs_on = true;
        ctl.guard.state = SUP_RAMPING;
    } else {
        drive_zero(&ctl.drive);
    }
    hal_irq_restore(m);
    return on ? FW_OK : FW_FAULT_ACTIVE;
}

BACKGROUND_ONLY void tick_stop_drive(const tick_slew *slew)
{
    uint32_t m = hal_irq_save();
    if (running(ctl.guard.state)) {
        /* down at the slew limit: a stop is never stretched */
        program_ramp(0, ctl.drive.inc, 0, slew);
        ctl.guard.state = SUP_STOPPING;
    }
    hal_irq_restore(m);
}

BACKGROUND_ONLY fw_status tick_sweep_step(uint32_t inc, const tick_slew *slew)
{
    uint32_t m = hal_irq_save();
    if (!running(ctl.guard.state)) {
        hal_irq_restore(m);
        return FW_WRONG_STATE;
    }
    /* the amplitude target as it is (the motion limit may be cutting it) */
    program_ramp(ctl.drive.amp_target, inc, 0, slew);
    ctl.guard.state = SUP_RAMPING;
    hal_irq_restore(m);
    return FW_OK;
}

BACKGROUND_ONLY fw_status tick_clear_faults(void)
{
    uint32_t m = hal_irq_save();
    /* a tick since the caller's check may have seen a new fault input:
     * then the latched faults stay */
    if (ctl.guard.inputs & ~SUP_FAULT_BREAK) {
        hal_irq_restore(m);
        return FW_FAULT_ACTIVE;
    }
    ctl.guard.latched = 0;
    ctl.guard.inputs = 0;
    if (ctl.guard.state == SUP_FAULT) {
        ctl.guard.state = SUP_IDLE;
    }
    /* the sensor's learnt gain and flags start again with the faults */
    sensor_forget();
    hal_irq_restore(m);
    return FW_OK;
}

BACKGROUND_ONLY void tick_set_flag(uint16_t flag, bool on)
{
    uint32_t m = hal_irq_save();
    if (on) {
        ctl.guard.latched |= flag;
    } else {
        ctl.guard.latched &= (uint16_t)~flag;
    }
    hal_irq_restore(m);
}

/* The next amplitude target under the limit lim for amplitude a (both
 * 0.01 um; a <= lim * the trip fraction): t the present target (2^-10 mV),
 * set the setpoint's, amp the applied amplitude. Updates *capping
 * (whether the limit is acting). */
/*@ requires 0 <= t <= 469762048;
    requires 0 <= set <= 469762048;
    requires 0 <= amp <= 469762048;
    requires lim >= 1;
*/
BACKGROUND_ONLY static int32_t motion_target(int32_t t, int32_t set, int32_t amp, uint32_t a, uint32_t lim,
                                             uint16_t *capping)
{
    if (a > lim) {
        if (!*capping) {
            /* first time over: stop the ramp where the drive is, cut in
             * proportion (the amplitude is proportional to the drive) */
            *capping = SUP_FLAG_MOTION_LIMIT;
            return (int32_t)((int64_t)amp * lim / a);
        }
        /* then integral: 1/16 of the relative excess per ms (the amplitude
         * lags the drive by the beam's ~9 ms and the lock-in's ~13 ms) */
        return t - (int32_t)((int64_t)t * (a - lim) / a / 16);
    }
    if (!*capping) {
        return t;
    }
    /* back up towards the setpoint, as far as the limit allows */
    int64_t up = (int64_t)t * (lim - a) / lim / 16 + 1;
    if (t + up >= set) {
        *capping = 0;
        return set;
    }
    return t + (int32_t)up;
}

BACKGROUND_ONLY bool tick_motion_limit(uint32_t a, uint32_t lim, uint32_t trip_permille, int32_t set, int32_t step,
                                       uint16_t *capping)
{
    FW_ASSERT(capping != 0 && lim >= 1 && set >= 0 && set <= AMP_TARGET_MAX && step >= 1);
    bool tripped = false;
    uint32_t m = hal_irq_save();
    /* the state may have moved on since the caller's snapshot: act only if
     * it still drives */
    sup_state st = ctl.guard.state;
    if (guard_driving(st)) {
        drive_state *d = &ctl.drive;
        if ((uint64_t)a * 1000u > (uint64_t)lim * trip_permille) {
            hal_pwm_enable(false);
            ctl.outputs_on = false;
            drive_zero(d);
            ctl.guard.latched |= SUP_FAULT_OVERTRAVEL;
            ctl.guard.state = SUP_FAULT;
            *capping = 0;
            tripped = true;
        } else {
            if (st == SUP_STOPPING) {
                set = 0;
            }
            int32_t t = motion_target(d->amp_target, set, d->amp, a, lim, capping);
            if (t != d->amp_target) {
                d->amp_target = t < set ? t : set;
                d->amp_step = step;
                if (st == SUP_RUNNING) {
                    ctl.guard.state = SUP_RAMPING;
                }
            }
        }
    }
    hal_irq_restore(m);
    return tripped;
}

BACKGROUND_ONLY bool tick_guard_clamp(uint32_t inc_lim, uint32_t inc_set, bool limited, uint32_t inc_max, bool sweep)
{
    FW_ASSERT(inc_max >= 1);
    uint32_t want = inc_set < inc_lim ? inc_set : inc_lim;
    uint32_t m = hal_irq_save();
    drive_state *d = &ctl.drive;
    /* a sweep crosses the resonance on purpose, at its low voltage */
    if (!sweep && running(ctl.guard.state)) {
        /* held below the guard, and back up towards the setpoint as far as
         * the guard allows should the tracked resonance move up again; a
         * target the guard does not touch (a SetDrive's own ramp) is left
         * alone */
        bool clamp = d->inc_target > inc_lim || (limited && d->inc_target != want);
        if (clamp) {
            d->inc_target = want;
            /* away from the resonance at the slew limit; a ramp still below
             * the guard keeps its programmed rate, it just ends there */
            if (d->inc > inc_lim) {
                d->inc_step = inc_max;
            }
            if (ctl.guard.state == SUP_RUNNING) {
                ctl.guard.state = SUP_RAMPING;
            }
            limited = true;
        }
    } else {
        limited = false;
    }
    hal_irq_restore(m);
    return limited;
}

BACKGROUND_ONLY fw_status tick_regulate(int32_t amp, int32_t step, int64_t trim, bool capping)
{
    FW_ASSERT(amp >= 0 && amp <= AMP_TARGET_MAX && step >= 1);
    uint32_t m = hal_irq_save();
    if (!running(ctl.guard.state)) {
        hal_irq_restore(m);
        return FW_WRONG_STATE;
    }
    drive_state *d = &ctl.drive;
    /* the motion limit, while capping, owns the target (it only lowers it) */
    if (!capping && d->amp_target != amp) {
        /* a trim the slew covers within the ms is regulation, not a ramp:
         * the state stays RUNNING (the tick reaches it at once) */
        int32_t dv = amp - d->amp;
        if (dv < 0) {
            dv = -dv;
        }
        if ((int64_t)dv > trim) {
            ctl.guard.state = SUP_RAMPING;
        }
        d->amp_target = amp;
        d->amp_step = step;
    }
    hal_irq_restore(m);
    return FW_OK;
}

BACKGROUND_ONLY void tick_configure(const tick_config *cfg)
{
    /* k at most 40960 * 2^16 / 500 (the least gain): the measurement's
     * bound (sensor_fe.h) */
    FW_ASSERT(cfg != 0 && cfg->sensor_k >= 0 && cfg->sensor_k <= (int32_t)(((uint64_t)40960u << 16) / 500u));
    uint32_t m = hal_irq_save();
    guard_state *g = &ctl.guard;
    g->vbus_min_counts = cfg->vbus_min_counts;
    g->vbus_span = cfg->vbus_span;
    g->i_lo = cfg->i_lo;
    g->i_span = cfg->i_span;
    if (cfg->sensor_on != ctl.fe.on) {
        /* what was learnt from (or about) the old sensor no longer holds */
        sensor_forget();
        g->latched &= (uint16_t)~SUP_FLAG_SENSOR_RANGE;
    }
    ctl.fe.on = cfg->sensor_on;
    ctl.fe.offset_cc = cfg->sensor_offset_cc;
    /* the zero in use keeps the tracked drift (sensor_check.h) */
    ctl.fe.zero_cc = sensor_fe_zero(cfg->sensor_offset_cc, cfg->sensor_drift_cc);
    ctl.fe.k = cfg->sensor_k;
    hal_irq_restore(m);
}

BACKGROUND_ONLY void tick_install(const fw_coeffs *c, const transport_state *est)
{
    FW_ASSERT(c != 0 && est != 0 && c->tick_hz == ctl.c->tick_hz && tick_state() == SUP_IDLE);
    uint32_t m = hal_irq_save();
    ctl.c = c;
    ctl.est = *est;
    observer_reset(&ctl.obs);
    sensor_forget();
    hal_irq_restore(m);
}

BACKGROUND_ONLY void tick_sensor_drift(int32_t drift_cc)
{
    int32_t zero = sensor_fe_zero(ctl.fe.offset_cc, drift_cc); /* offset_cc: BACKGROUND's own word */
    uint32_t m = hal_irq_save();
    ctl.fe.zero_cc = zero;
    hal_irq_restore(m);
}

BACKGROUND_ONLY void tick_sensor_trust(bool use, bool restart)
{
    uint32_t m = hal_irq_save();
    observer_reset_kappa(&ctl.obs);
    if (restart) {
        ctl.fe.r1 = ctl.fe.r2 = 0;
        ctl.fe.noise_acc = 0;
    }
    ctl.fe.use = use;
    ctl.obs.e_mask = use ? -1 : 0;
    hal_irq_restore(m);
}

/* ---- BACKGROUND's adjusters ---- */

/* The frequency-dependent factors, computed outside the mask (they
 * divide) on a copy, and stored under it so the tick never sees half of
 * them. */
BACKGROUND_ONLY uint32_t tick_adapt_frequency(void)
{
    uint32_t f_cHz = drive_freq_of(shared_load(&ctl.drive.inc), ctl.c->tick_hz);
    uint32_t m = hal_irq_save();
    transport_state est = ctl.est;
    hal_irq_restore(m);
    transport_set_frequency(&est, ctl.c, f_cHz);
    m = hal_irq_save();
    ctl.est.inv_u_q24 = est.inv_u_q24;
    ctl.est.inv_w_q31 = est.inv_w_q31;
    ctl.est.kw_q24 = est.kw_q24;
    hal_irq_restore(m);
    return f_cHz;
}

/* The observer's inputs (its lock-in, written by the tick) are taken
 * under the mask, so kappa comes from one consistent phasor; what
 * observer_adapt writes (kappa, the stage length: BACKGROUND is their only
 * writer) goes back under it. */
BACKGROUND_ONLY void tick_adapt_kappa(uint32_t f_cHz, bool move_kappa, observer_ratio *r)
{
    FW_ASSERT(r != 0);
    uint32_t m = hal_irq_save();
    observer_state obs = ctl.obs;
    hal_irq_restore(m);
    observer_adapt(&obs, ctl.c, f_cHz, move_kappa, r);
    m = hal_irq_save();
    ctl.obs.demod_shift = obs.demod_shift;
    ctl.obs.kappa_r = obs.kappa_r;
    ctl.obs.kappa_i = obs.kappa_i;
    hal_irq_restore(m);
}
