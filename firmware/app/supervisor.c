/* supervisor.c - see supervisor.h. BACKGROUND only: the tick's state is
 * read through tick_snapshot and changed through tick.h's commands. */
#include "firmware/app/supervisor.h"

#include "firmware/base/assert.h"
#include "hal/hal_pwm.h"
#include "firmware/app/drive_limits.h"
#include "firmware/app/gate.h"
#include "firmware/base/fixed.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

/* BACKGROUND only: the setpoint, the sweep's hold on the drive, the
 * motion limit's flag. */
typedef struct {
    const sup_hooks *h;
    bool have_setpoint;
    uint32_t v_dV, f_cHz, ramp_ms;
    uint16_t motion;   /* SUP_FLAG_MOTION_LIMIT while the motion limit caps the drive */
    uint32_t timeouts; /* sup_command_timeout calls */
    uint32_t gate;     /* the track's gate on the amplitude, 1/1000 (sup_track_gate) */
    bool likelier;     /* report the table's speed (sup_report_table) */
    /* the identification sweep: it holds the drive; the user's setpoint
     * kept aside meanwhile */
    bool sweep;
    bool saved_have;
    uint32_t saved_v_dV, saved_f_cHz, saved_ramp_ms;
} sup_data;

static sup_data sup;

void sup_init(const sup_hooks *h)
{
    FW_ASSERT(h != 0 && h->guard_cHz != 0);
    sup = (sup_data){.h = h, .gate = 1000};
}

/* The amplitude the drive runs at for v_dV: the setpoint through the
 * track's gate (1000: the setpoint itself; no rounding then). */
static int32_t gated_amp(uint32_t v_dV)
{
    int32_t a = drive_amp_of(v_dV);
    return sup.gate >= 1000u ? a : (int32_t)((int64_t)a * sup.gate / 1000);
}

uint32_t sup_timeouts(void)
{
    return sup.timeouts;
}

/* ---- validation ---- */

/* The guard: f must stay below guard * resonance. The resonance is the
 * tracked one when valid (resonance.h: the feeder's own, measured while
 * running with the accelerometer), else the active coefficient set's FRF
 * peak; never a parameter file's the feeder may not match. */
static bool near_resonance(uint32_t f_cHz, int32_t guard_permille)
{
    uint64_t limit = (uint64_t)sup.h->guard_cHz() * (uint32_t)guard_permille;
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

static fw_status validate_now(uint32_t v_dV, uint32_t f_cHz, uint32_t ramp_ms)
{
    return validate(v_dV, f_cHz, ramp_ms, cfg_get(CFG_VMAX_DV), cfg_get(CFG_FMIN_CHZ), cfg_get(CFG_FMAX_CHZ),
                    cfg_get(CFG_RES_GUARD_PERMILLE));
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
    if (tick_outputs_off()) {
        return FW_OK;
    }
    return validate(sup.v_dV, sup.f_cHz, 0, vmax, fmin, fmax, guard) == FW_OK ? FW_OK : FW_WRONG_STATE;
}

/* What refuses an Enable now, for the early answer (tick_start_drive
 * checks it again under the mask): a latched fault, a fault input, the
 * break, a bus reciprocal still settling. */
static bool start_blocked(void)
{
    tick_view v;
    tick_snapshot(&v);
    return v.state == SUP_FAULT || v.inputs != 0 || hal_pwm_break_latched() || !v.bus_settled;
}

/* ---- the commands ---- */

fw_status sup_set_drive(uint32_t voltage_dV, uint32_t freq_cHz, uint32_t ramp_ms)
{
    if (sup.sweep) {
        return FW_WRONG_STATE; /* the sweep holds the drive (BACKGROUND's own field) */
    }
    if (tick_state() == SUP_FAULT) {
        return FW_FAULT_ACTIVE; /* early answer; re-checked under the mask */
    }
    fw_status r = validate_now(voltage_dV, freq_cHz, ramp_ms);
    if (r != FW_OK) {
        return r;
    }
    uint32_t inc = drive_inc_for(freq_cHz, tick_coeffs()->tick_hz); /* divides: outside the mask */
    /* the same setpoint again (the keep-alive) leaves a ramp in progress
     * alone: re-programming it would stretch it each time */
    bool same = sup.have_setpoint && sup.v_dV == voltage_dV && sup.f_cHz == freq_cHz;
    r = tick_set_drive(same, gated_amp(voltage_dV), inc, ramp_ms, drive_slew());
    if (r != FW_OK) {
        return r;
    }
    sup.have_setpoint = true;
    sup.v_dV = voltage_dV;
    sup.f_cHz = freq_cHz;
    sup.ramp_ms = ramp_ms;
    return FW_OK;
}

fw_status sup_enable(bool run)
{
    if (!run) {
        tick_stop_drive(drive_slew());
        return FW_OK;
    }
    if (sup.sweep) {
        return FW_WRONG_STATE; /* the sweep holds the drive */
    }
    /* early answers (a command that can not succeed prepares nothing);
     * everything is checked again under the mask */
    if (start_blocked()) {
        return FW_FAULT_ACTIVE;
    }
    if (!sup.have_setpoint) {
        return FW_NO_SETPOINT;
    }
    sup_state st = tick_state();
    if (st == SUP_RAMPING || st == SUP_RUNNING) {
        return FW_OK;
    }
    /* the limits may have changed since the setpoint was accepted (the
     * configuration and the setpoint change only in BACKGROUND: this
     * answer still holds under the mask) */
    fw_status r = validate_now(sup.v_dV, sup.f_cHz, sup.ramp_ms);
    if (r != FW_OK) {
        return r;
    }
    /* divides: outside the mask, whether or not it is used */
    const fw_coeffs *c = tick_coeffs();
    uint32_t inc = drive_inc_for(sup.f_cHz, c->tick_hz);
    transport_state est;
    transport_init(&est, c, sup.f_cHz);
    return tick_start_drive(gated_amp(sup.v_dV), inc, sup.ramp_ms, &est, false, drive_slew());
}

fw_status sup_clear_faults(void)
{
    tick_view v;
    tick_snapshot(&v);
    if (v.inputs & ~SUP_FAULT_BREAK) {
        return FW_FAULT_ACTIVE;
    }
    if (hal_pwm_break_latched() && !hal_pwm_break_clear()) {
        return FW_FAULT_ACTIVE;
    }
    return tick_clear_faults();
}

void sup_command_timeout(void)
{
    sup.timeouts++;
    sup_enable(false);
    sup_set_flag(SUP_FLAG_CMD_TIMEOUT, true);
}

void sup_set_flag(uint16_t flag, bool on)
{
    tick_set_flag(flag, on);
}

void sup_report_table(bool on)
{
    sup.likelier = on;
}

/* ---- the motion limit (every ms) ---- */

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
     * 500 Hz gives 101); never 0, a divisor of the motion target */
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
static uint32_t motion_amplitude_cum(const tick_view *v, uint32_t f_cHz)
{
    int32_t a_cum = transport_amplitude_cum(&v->est);
    uint32_t a_model = a_cum > 0 ? (uint32_t)a_cum : 0;
    if (!v->sensor_on) {
        return a_model;
    }
    uint32_t a_meas = sup_measured_amp_cum(v->dm_s, v->dm_c, f_cHz);
    if ((v->latched | v->live) & SUP_FLAG_SENSOR_FAULT) {
        return a_meas > a_model ? a_meas : a_model;
    }
    return a_meas;
}

void sup_motion_check(void)
{
    tick_view v;
    tick_snapshot(&v);
    if (v.state != SUP_RAMPING && v.state != SUP_RUNNING && v.state != SUP_STOPPING) {
        sup.motion = 0;
        return;
    }
    uint32_t f_cHz = drive_freq_of(v.inc, tick_coeffs()->tick_hz);
    uint32_t lim = motion_limit_cum(f_cHz);
    uint32_t a = motion_amplitude_cum(&v, f_cHz);
    int32_t set = sup.sweep ? drive_amp_of(sup.v_dV) : gated_amp(sup.v_dV);
    (void)tick_motion_limit(a, lim, MOTION_TRIP_PERMILLE, set, drive_amp_step(), &sup.motion);
}

/* ---- for the closed loop and the tracked guard (regulator.c) ---- */

fw_status sup_regulate_amp(int32_t amp)
{
    int32_t vmax = drive_amp_of((uint32_t)cfg_get(CFG_VMAX_DV));
    if (amp < 0) {
        amp = 0;
    }
    if (amp > vmax) {
        amp = vmax;
    }
    if (sup.sweep || sup.gate < 1000u) {
        return FW_WRONG_STATE; /* the sweep, or the track, holds the amplitude */
    }
    fw_status r = tick_regulate(amp, drive_amp_step(), drive_amp_per_ms(), sup.motion != 0);
    if (r == FW_OK) {
        /* the setpoint in 0.1 V, rounded up: the motion limit caps at it */
        sup.v_dV = drive_dv_up(amp);
    }
    return r;
}

/* ---- the track's gate (track.c) ---- */

void sup_track_gate(uint32_t permille)
{
    FW_ASSERT(permille <= 1000u);
    if (permille == sup.gate) {
        return;
    }
    bool down = permille < sup.gate;
    sup.gate = permille;
    if (sup.sweep || !sup.have_setpoint) {
        return; /* the sweep's own voltage; no setpoint: the next one is gated */
    }
    /* a running drive ramps at the amplitude slew; anything else (IDLE,
     * STOPPING, FAULT: tick_regulate refuses) starts gated at its next
     * Enable. Down is always allowed; up, the motion limit owns the target
     * while it caps (it then rises towards the gated setpoint itself). */
    (void)tick_regulate(gated_amp(sup.v_dV), drive_amp_step(), drive_amp_per_ms(), !down && sup.motion != 0);
}

bool sup_track_gated(void)
{
    return sup.gate < 1000u;
}

bool sup_guard_limit(void)
{
    uint32_t tick_hz = tick_coeffs()->tick_hz;
    uint64_t lim = (uint64_t)sup.h->guard_cHz() * (uint32_t)cfg_get(CFG_RES_GUARD_PERMILLE) / 1000u;
    if (lim < 2u) {
        return false;
    }
    uint32_t inc_lim = drive_inc_for((uint32_t)lim - 1u, tick_hz); /* strictly below */
    uint32_t inc_set = drive_inc_for(sup.f_cHz, tick_hz);
    bool limited = (uint64_t)sup.f_cHz * 1000u >= lim * 1000u;
    return tick_guard_clamp(inc_lim, inc_set, limited, drive_inc_step(), sup.sweep);
}

void sup_get_status(sup_status *s)
{
    tick_view v;
    tick_snapshot(&v);
    uint32_t tick = tick_coeffs()->tick_hz;
    s->state = v.state;
    s->faults = (uint16_t)(v.latched | v.inputs | v.live | sup.motion | (v.bus_settled ? 0 : SUP_FLAG_BUS_SETTLING));
    s->voltage_dV = (uint16_t)drive_dv_of(v.amp);
    s->freq_cHz = drive_freq_of(v.inc, tick);
    s->target_voltage_dV = (uint16_t)drive_dv_of(v.amp_target);
    s->target_freq_cHz = sup.f_cHz;
    /* outputs off (IDLE, FAULT): nothing drives the beam, the estimate is
     * 0 (the observer's state at rest is the sensor's noise through the
     * model, 0.15..6 um at 1 LSB; and a ring-down after a stop has no part
     * moving it: the estimator's speed is its settled one) */
    bool off = v.state == SUP_IDLE || v.state == SUP_FAULT;
    s->amplitude_cum = off ? 0 : transport_amplitude_cum(&v.est);
    /* the estimate as users read it: the likelier motion's while the
     * motion is undetermined (sup_report_table), corrected by the gates */
    if (sup.likelier) {
        v.est.speed_q8 = v.est.speed_table_q8;
    }
    s->speed_cmm_s = off ? 0 : gate_corrected(transport_speed_cmm_s(&v.est));
    s->distance_um = transport_distance_um(&v.est, tick);
    s->part_stage = (uint8_t)v.est.stage;
    s->model_only = !v.sensor_use;
    int32_t g2 = v.est.gamma2_q16 > 0 ? v.est.gamma2_q16 : 0;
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

/* ---- the identification sweep's drive (sweep.c; supervisor.h) ---- */

static bool sweep_freq_ok(uint32_t f_cHz)
{
    return f_cHz >= (uint32_t)cfg_get(CFG_FMIN_CHZ) && f_cHz <= SUP_SWEEP_FMAX_CHZ;
}

fw_status sup_sweep_begin(uint32_t v_dV, uint32_t f_cHz)
{
    if (v_dV == 0 || v_dV > (uint32_t)cfg_get(CFG_SWEEP_VMAX_DV) || !sweep_freq_ok(f_cHz)) {
        return FW_OUT_OF_RANGE;
    }
    if (sup.sweep) {
        return FW_WRONG_STATE;
    }
    if (start_blocked()) {
        return FW_FAULT_ACTIVE;
    }
    if (tick_state() != SUP_IDLE) {
        return FW_WRONG_STATE;
    }
    /* divides: outside the mask */
    const fw_coeffs *c = tick_coeffs();
    uint32_t inc = drive_inc_for(f_cHz, c->tick_hz);
    transport_state est;
    transport_init(&est, c, f_cHz);
    /* as sup_enable: what the tick may have changed is taken again */
    fw_status r = tick_start_drive(drive_amp_of(v_dV), inc, 0, &est, true, drive_slew());
    if (r != FW_OK) {
        return r;
    }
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
    return FW_OK;
}

fw_status sup_sweep_step(uint32_t f_cHz)
{
    if (!sweep_freq_ok(f_cHz)) {
        return FW_OUT_OF_RANGE;
    }
    if (!sup.sweep) {
        return FW_WRONG_STATE;
    }
    uint32_t inc = drive_inc_for(f_cHz, tick_coeffs()->tick_hz); /* divides: outside the mask */
    fw_status r = tick_sweep_step(inc, drive_slew());
    if (r == FW_OK) {
        sup.f_cHz = f_cHz;
    }
    return r;
}

void sup_sweep_end(void)
{
    if (!sup.sweep) {
        return;
    }
    tick_stop_drive(drive_slew());
    sup.have_setpoint = sup.saved_have;
    sup.v_dV = sup.saved_v_dV;
    sup.f_cHz = sup.saved_f_cHz;
    sup.ramp_ms = sup.saved_ramp_ms;
    sup.sweep = false;
}

bool sup_sweeping(void)
{
    return sup.sweep;
}

bool sup_setpoint(uint32_t *voltage_dV, uint32_t *freq_cHz)
{
    FW_ASSERT(voltage_dV != 0 && freq_cHz != 0);
    bool have = sup.sweep ? sup.saved_have : sup.have_setpoint;
    *voltage_dV = sup.sweep ? sup.saved_v_dV : sup.v_dV;
    *freq_cHz = sup.sweep ? sup.saved_f_cHz : sup.f_cHz;
    return have;
}
