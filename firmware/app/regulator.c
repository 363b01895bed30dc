/* regulator.c - see regulator.h. BACKGROUND only (divides). */
#include "firmware/app/regulator.h"

#include "firmware/base/assert.h"
#include "firmware/app/approach.h"
#include "firmware/app/drive_limits.h"
#include "firmware/app/gate.h"
#include "firmware/app/resonance.h"
#include "firmware/base/fixed.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

#define REG_I_SHIFT          4   /* integral: 1/16 of the voltage error per ms */
#define REG_P_SHIFT          2   /* proportional: 1/4 of the voltage error, on top */
#define REG_SAT_MS           50u /* below the setpoint at the limit this long: saturated */
/* A sensor that shows under a quarter of the model's amplitude (the
 * observer's) at 40 V or more, for 20 ms, is not believed: a dead or
 * disconnected accelerometer would otherwise raise the drive to Vmax (the
 * motion limit, reading the same sensor, would not see it). The model's
 * amplitude is within 0.5..1.4 x kappa of any plausible feeder; the
 * lock-in's lag at the slew limit costs less than a factor 1.5 at 40 V. */
#define REG_PLAUSIBLE_MIN_DV 400u
#define REG_IMPLAUSIBLE_MS   20u

typedef struct {
    reg_mode mode;
    uint8_t flags;
    uint32_t setpoint, f_cHz, ramp_ms;
    int32_t amp; /* the voltage target, 2^-10 mV */
    uint32_t target_cum, measured_cum;
    uint32_t sat_ms;
    uint32_t implausible_ms;
    bool was_on; /* the drive has run since the loop started */
    /* the speed table's strictly increasing prefix, per coefficient set */
    const fw_coeffs *top_of;
    uint32_t top;
} reg_data;

static reg_data G;

static uint32_t phi_top(const fw_coeffs *c)
{
    if (G.top_of != c) {
        uint32_t i = 0;
        while (i + 1 < FW_PHI_SIZE && c->phi[i + 1] > c->phi[i]) {
            i++;
        }
        G.top = i;
        G.top_of = c;
    }
    return G.top;
}

bool regulator_amp_for_speed(const fw_coeffs *c, uint32_t speed_cmm_s, uint32_t f_cHz, uint32_t *amp_cum)
{
    FW_ASSERT(c != 0 && amp_cum != 0);
    if (speed_cmm_s == 0 || f_cHz < 100u || c->v_ref_um_s_q16 <= 0 || c->phi_index_scale <= 0) {
        return false;
    }
    /* Phi (Q8.24) = v f / (f_ref v_ref) */
    uint64_t num = (uint64_t)speed_cmm_s * 10u * f_cHz; /* um/s * cHz, below 2^36 */
    uint64_t den = ((uint64_t)(uint32_t)c->f_ref_cHz * (uint32_t)c->v_ref_um_s_q16) >> 16;
    if (den == 0) {
        return false;
    }
    uint64_t phi = (num << 24) / den;
    uint32_t top = phi_top(c);
    if (top == 0 || phi > c->phi[top] || phi <= c->phi[0]) {
        return false;
    }
    /* the last entry at or below phi: phi[lo] <= phi < phi[hi] */
    uint32_t lo = 0, hi = top;
    while (hi - lo > 1) {
        uint32_t mid = (lo + hi) / 2;
        if (c->phi[mid] <= phi) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    uint64_t frac = ((phi - c->phi[lo]) << 16) / (c->phi[hi] - c->phi[lo]);
    uint64_t pos = ((uint64_t)lo << 16) + frac;                        /* Q16 index */
    uint64_t g2 = 65536u + (pos << 16) / (uint32_t)c->phi_index_scale; /* Gamma^2, Q16 */
    transport_state t;
    transport_init(&t, c, f_cHz);
    if (t.kw_q24 <= 0) {
        return false;
    }
    uint64_t a2 = (g2 << 24) / (uint32_t)t.kw_q24; /* 2^-48 m^2 */
    if (a2 > INT32_MAX) {
        return false;
    }
    t.amp2 = (int32_t)a2;
    int32_t a = transport_amplitude_cum(&t);
    if (a <= 0) {
        return false;
    }
    *amp_cum = (uint32_t)a;
    return true;
}

/* The loop holds what the accelerometer measures: it needs one the
 * plausibility check believes in every respect (a magnitude the model
 * can not explain may be the sensor's gain: then no closed loop), where
 * the resonance tracker needs only its phase (resonance_sensor_healthy). */
static bool sensor_usable(const sup_status *st)
{
    tick_view v;
    tick_snapshot(&v);
    return v.sensor_on && resonance_sensor_healthy(st) && !(st->faults & SUP_FLAG_SENSOR_FAULT);
}

static fw_status start(reg_mode mode, uint32_t setpoint, uint32_t f_cHz, uint32_t ramp_ms)
{
    sup_status st;
    sup_get_status(&st);
    if (st.state == SUP_FAULT) {
        return FW_FAULT_ACTIVE;
    }
    if (!sensor_usable(&st)) {
        return FW_WRONG_STATE;
    }
    uint32_t a_cum = setpoint;
    if (mode == REG_SPEED && !regulator_amp_for_speed(tick_coeffs(), gate_model_speed(setpoint), f_cHz, &a_cum)) {
        return FW_OUT_OF_RANGE;
    }
    if (a_cum == 0 || a_cum > (uint32_t)cfg_get(CFG_AMP_MAX_CUM)) {
        return FW_OUT_OF_RANGE;
    }
    if (G.mode == mode && G.setpoint == setpoint && G.f_cHz == f_cHz && G.ramp_ms == ramp_ms) {
        return FW_OK; /* the keep-alive: a ramp in progress goes on */
    }
    bool on = st.state == SUP_RAMPING || st.state == SUP_RUNNING;
    /* the voltage in effect (0 from IDLE: the loop raises it once running) */
    uint32_t v_dV = on ? st.voltage_dV : 0;
    fw_status r = sup_set_drive(v_dV, f_cHz, ramp_ms);
    if (r != FW_OK) {
        return r;
    }
    tick_view v;
    tick_snapshot(&v);
    int32_t amp = v.amp;
    G.mode = mode;
    G.setpoint = setpoint;
    G.f_cHz = f_cHz;
    G.ramp_ms = ramp_ms;
    G.amp = on ? amp : 0;
    G.target_cum = a_cum;
    G.sat_ms = 0;
    G.implausible_ms = 0;
    G.was_on = on;
    G.flags = 0;
    approach_begin(a_cum, G.measured_cum, on && mode == REG_SPEED); /* the way (approach.h) */
    return FW_OK;
}

fw_status regulator_set_speed(uint32_t speed_cmm_s, uint32_t f_cHz, uint32_t ramp_ms)
{
    return start(REG_SPEED, speed_cmm_s, f_cHz, ramp_ms);
}

fw_status regulator_set_amplitude(uint32_t amp_cum, uint32_t f_cHz, uint32_t ramp_ms)
{
    return start(REG_AMPLITUDE, amp_cum, f_cHz, ramp_ms);
}

bool regulator_trim_speed(uint32_t speed_cmm_s)
{
    uint32_t a;
    if (G.mode != REG_SPEED || !regulator_amp_for_speed(tick_coeffs(), gate_model_speed(speed_cmm_s), G.f_cHz, &a) ||
        a > (uint32_t)cfg_get(CFG_AMP_MAX_CUM)) {
        return false;
    }
    G.setpoint = speed_cmm_s;
    return true;
}

void regulator_init(void)
{
    G = (reg_data){0};
}

void regulator_stop(void)
{
    G.mode = REG_OPEN_LOOP;
    approach_cancel();
    G.setpoint = 0;
    G.f_cHz = 0;
    G.target_cum = 0;
    G.flags &= (uint8_t) ~(REG_FLAG_SATURATED | REG_FLAG_SENSOR_FALLBACK);
    G.sat_ms = 0;
}

/* x (2^-10 mV) within 2 ms of slew (ahead) of the applied amplitude and
 * within 0..vmax. */
static int64_t drive_window(int64_t x, int64_t applied, int64_t ahead, int64_t vmax)
{
    if (x > applied + ahead) {
        x = applied + ahead;
    }
    if (x < applied - ahead) {
        x = applied - ahead;
    }
    if (x > vmax) {
        x = vmax;
    }
    return x < 0 ? 0 : x;
}

/* Returns false if the sensor is not believed (REG_PLAUSIBLE_MIN_DV). */
static bool regulate(const sup_status *st)
{
    tick_view tv;
    tick_snapshot(&tv);
    int32_t dm_s = tv.dm_s, dm_c = tv.dm_c, du = tv.du;
    int32_t applied = tv.amp;
    const fw_coeffs *c = tick_coeffs();
    uint32_t f_cHz = drive_freq_of(tv.inc, c->tick_hz);
    /* the amplitude to hold at the frequency applied now (a speed's
     * amplitude moves with the frequency through a ramp) */
    if (G.mode == REG_SPEED) {
        uint32_t a;
        if (regulator_amp_for_speed(c, gate_model_speed(G.setpoint), f_cHz, &a)) {
            G.target_cum = a;
        }
    }
    uint32_t meas = sup_measured_amp_cum(dm_s, dm_c, f_cHz);
    G.measured_cum = meas;
    if (st->voltage_dV >= REG_PLAUSIBLE_MIN_DV && st->amplitude_cum > 0 &&
        (uint64_t)meas * 4u < (uint64_t)(uint32_t)st->amplitude_cum) {
        if (++G.implausible_ms >= REG_IMPLAUSIBLE_MS) {
            return false;
        }
    } else {
        G.implausible_ms = 0;
    }
    /* a speed's way there first (approach.h) */
    uint32_t set = approach_target_cum(G.target_cum);
    int64_t ahead = drive_amp_per_ms() * 2; /* 2 ms of slew */
    int64_t vmax = (int64_t)cfg_get(CFG_VMAX_DV) * 100 << DRIVE_AMP_SHIFT;
    int64_t v = G.amp, p = 0;
    if ((uint64_t)meas * 10u < set || du <= 0) {
        /* start-up: no gain measured yet; up at the slew limit */
        v = (int64_t)applied + ahead;
    } else {
        /* the voltage that gives the setpoint at the gain measured now
         * (du: the command through the lock-in, amp * 4) */
        int64_t vstar = (int64_t)du / 4 * set / meas;
        v += (vstar - v) >> REG_I_SHIFT;
        p = (vstar - v) >> REG_P_SHIFT;
    }
    bool capped = (st->faults & SUP_FLAG_MOTION_LIMIT) != 0;
    if (capped && v > G.amp) {
        v = G.amp; /* frozen upwards while the motion limit caps */
    }
    /* anti-windup: never more than 2 ms of slew from the applied voltage */
    v = drive_window(v, applied, ahead, vmax);
    bool at_max = v >= vmax;
    G.amp = (int32_t)v;
    /* the output: the integral plus the proportional part, within the
     * same limits (the integral alone carries the state) */
    int64_t out = v + p;
    if (capped && out > v) {
        out = v;
    }
    out = drive_window(out, applied, ahead, vmax);
    (void)sup_regulate_amp((int32_t)out);
    /* saturated: at the limit and more than 1 % short for REG_SAT_MS */
    bool short_of = (uint64_t)meas * 100u < (uint64_t)set * 99u;
    if ((at_max || capped) && short_of) {
        if (G.sat_ms < REG_SAT_MS) {
            G.sat_ms++;
        }
    } else if (!short_of || !(at_max || capped)) {
        G.sat_ms = 0;
    }
    if (G.sat_ms >= REG_SAT_MS) {
        G.flags |= REG_FLAG_SATURATED;
    } else {
        G.flags &= (uint8_t)~REG_FLAG_SATURATED;
    }
    return true;
}

void regulator_poll(void)
{
    bool guard = sup_guard_limit();
    if (G.mode == REG_OPEN_LOOP) {
        /* the accelerometer's amplitude for StatusExt, in open loop too */
        tick_view v;
        tick_snapshot(&v);
        G.measured_cum = v.sensor_on
                             ? sup_measured_amp_cum(v.dm_s, v.dm_c, drive_freq_of(v.inc, tick_coeffs()->tick_hz))
                             : 0;
    }
    resonance_state rs;
    resonance_get(&rs);
    G.flags = (uint8_t)((G.flags & ~(REG_FLAG_GUARD_LIMITED | REG_FLAG_TRACKED_VALID)) |
                        (guard ? REG_FLAG_GUARD_LIMITED : 0u) | (rs.valid ? REG_FLAG_TRACKED_VALID : 0u));
    if (G.mode == REG_OPEN_LOOP) {
        return;
    }
    sup_status st;
    sup_get_status(&st);
    bool on = st.state == SUP_RAMPING || st.state == SUP_RUNNING;
    if (!on) {
        if (G.was_on || st.state == SUP_FAULT) {
            regulator_stop(); /* stopped, faulted: the loop ends with the run */
        }
        return;
    }
    G.was_on = true;
    if (st.target_freq_cHz != G.f_cHz) {
        /* someone else set the drive (a SetDrive not through the protocol,
         * a sweep): the loop lets go */
        regulator_stop();
        return;
    }
    if (!sensor_usable(&st)) {
        /* open loop, holding the voltage in effect */
        regulator_stop();
        G.flags |= REG_FLAG_SENSOR_FALLBACK;
        return;
    }
    if (!regulate(&st)) {
        /* the sensor is not believed: open loop, holding the voltage */
        regulator_stop();
        G.flags |= REG_FLAG_SENSOR_FALLBACK;
    }
}

void regulator_get(reg_status *s)
{
    s->mode = G.mode;
    s->flags = G.flags;
    s->setpoint = G.setpoint;
    s->target_cum = G.target_cum;
    s->measured_cum = G.measured_cum;
    s->resonance_cHz = resonance_guard_cHz();
}
