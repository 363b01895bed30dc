/* regulator.c - see regulator.h. BACKGROUND only (divides). */
#include "firmware/app/regulator.h"

#include "firmware/base/assert.h"
#include "firmware/app/approach.h"
#include "firmware/app/drive_limits.h"
#include "firmware/app/gate.h"
#include "firmware/app/resonance.h"
#include "firmware/app/sensor_check.h"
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
/* At the model envelope's edge this long, the frequency settled: the
 * sensor and the model disagree. The edge is reached only when the PI wants
 * more than the envelope for longer than its own settling (~16 ms); 100 ms
 * lets a disturbance of the plant (a bus sag, a stiffness step) pass. */
#define REG_EDGE_MS          100u

typedef enum { REG_RUN = 0, REG_IMPLAUSIBLE = 1, REG_DISAGREE = 2 } reg_verdict;

typedef struct {
    reg_mode mode;
    uint8_t flags;
    uint32_t setpoint, f_cHz, ramp_ms;
    int32_t amp; /* the voltage target, 2^-10 mV */
    uint32_t target_cum, measured_cum;
    uint32_t sat_ms;
    uint32_t implausible_ms;
    uint32_t edge_ms; /* at the model envelope's edge (REG_EDGE_MS) */
    bool reached;     /* the measured amplitude has been within 5 % of the target */
    bool was_on;      /* the drive has run since the loop started */
} reg_data;

static reg_data G;

/* The active set's speed table's strictly increasing prefix, cached and
 * dropped on every install (regulator_set_changed: coeff_set.c announces
 * each one; stored sets run in place from flash slots that are reused, so
 * an address alone names no set). Any other table is scanned each call. */
static struct {
    const fw_coeffs *of; /* 0: nothing cached */
    uint32_t top;
} P;

static uint32_t phi_top(const fw_coeffs *c)
{
    bool active = c == tick_coeffs();
    if (active && P.of == c) {
        return P.top;
    }
    uint32_t i = 0;
    while (i + 1 < FW_PHI_SIZE && c->phi[i + 1] > c->phi[i]) {
        i++;
    }
    if (active) {
        P.of = c;
        P.top = i;
    }
    return i;
}

void regulator_set_changed(uint32_t set_id, uint32_t crc)
{
    (void)set_id;
    (void)crc;
    P.of = 0;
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

uint32_t regulator_speed_for_amp(const fw_coeffs *c, uint32_t a_cum, uint32_t f_cHz)
{
    FW_ASSERT(c != 0);
    if (a_cum == 0 || f_cHz < TRANSPORT_F_MIN_CHZ) {
        return 0;
    }
    transport_state t;
    transport_init(&t, c, f_cHz);
    /* A^2 in 2^-48 m^2: (a_cum 1e-8 m)^2 2^48 = a_cum^2 * 0.0281475 */
    uint64_t a2 = (uint64_t)a_cum * a_cum * 28147u / 1000000u;
    uint64_t g2 = t.kw_q24 > 0 ? (a2 * (uint32_t)t.kw_q24) >> 24 : 0; /* Gamma^2, Q16 */
    if (g2 <= 65536u) {
        return 0; /* below lift-off */
    }
    if (g2 >= (uint64_t)(uint32_t)c->gamma2_max_q16) {
        g2 = (uint32_t)c->gamma2_max_q16 - 1u; /* clamped to the table, as the estimator */
    }
    /* Phi by the table's linear interpolation, as transport_speed_tick */
    uint64_t pos = ((g2 - 65536u) * (uint32_t)c->phi_index_scale) >> 16; /* Q16 index */
    uint32_t idx = (uint32_t)(pos >> 16);
    if (idx + 1u >= FW_PHI_SIZE) {
        idx = FW_PHI_SIZE - 2u;
        pos = ((uint64_t)idx << 16) | 0xFFFFu;
    }
    /* Phi < 128 (coeff_bounds.h): Q8.24 and its steps fit 32 bits */
    int32_t p0 = (int32_t)c->phi[idx], p1 = (int32_t)c->phi[idx + 1];
    int32_t phi = p0 + (int32_t)(fx_mul64(p1 - p0, (int32_t)(pos & 0xFFFFu)) >> 16); /* Q8.24 */
    /* v = v_ref Phi f_ref / f, um/s; 0.01 mm/s = 10 um/s */
    int64_t v = fx_mul64(c->v_ref_um_s_q16, phi) >> 40; /* um/s */
    int64_t cmm = v * c->f_ref_cHz / ((int64_t)f_cHz * 10);
    return cmm <= 0 ? 0 : cmm > UINT16_MAX ? UINT16_MAX : (uint32_t)cmm;
}

int32_t regulator_model_amp(const fw_coeffs *c, uint32_t a_cum, uint32_t f_cHz)
{
    FW_ASSERT(c != 0);
    if (f_cHz < 100u || a_cum == 0) {
        return 0;
    }
    /* the tracked model once the plant changed (resonance.h) */
    uint32_t fe = c == tick_coeffs() ? resonance_model_freq_cHz(f_cHz) : f_cHz;
    int64_t hr, hi;
    observer_response_at(c, fe, &hr, &hi);
    /* |H| below 2^31 per component (a checked set's table): squares fit */
    uint64_t h = fx_isqrt64((uint64_t)(hr * hr) + (uint64_t)(hi * hi));
    if (h == 0) {
        return 0;
    }
    /* the amplitude per volt (0.01 um per V) is |H| * 94363.6 / f_cHz^2
     * (|H| / 2^16 LSB_A per mV, LSB_A 2^-12 m/s^2, A = a / (2 pi f)^2):
     * V (2^-10 mV) = A f^2 / |H| * 2^10 * 10^4 / 943636 (A f^2 < 2^47) */
    uint64_t q = (uint64_t)a_cum * f_cHz * f_cHz / h;
    /* saturated from the smallest q whose voltage passes INT32_MAX,
     * ceil(2^31 * 943636 / 10240000) */
    const uint64_t q_sat = (((uint64_t)1 << 31) * 943636u + 10240000u - 1u) / 10240000u;
    return q >= q_sat ? INT32_MAX : (int32_t)(q * 10240000u / 943636u);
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
    G.edge_ms = 0;
    G.reached = false;
    G.was_on = on;
    G.flags = 0;
    approach_begin(a_cum, G.measured_cum, f_cHz, on && mode == REG_SPEED); /* the way (approach.h) */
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
    P.of = 0;
}

void regulator_stop(void)
{
    G.mode = REG_OPEN_LOOP;
    approach_cancel();
    G.setpoint = 0;
    G.f_cHz = 0;
    G.target_cum = 0;
    G.flags &= (uint8_t) ~(REG_FLAG_SATURATED | REG_FLAG_SENSOR_FALLBACK | REG_FLAG_MODEL_DISAGREES);
    G.sat_ms = 0;
    G.edge_ms = 0;
}

/* x (2^-10 mV) within 2 ms of slew (ahead) of the applied amplitude and
 * within 0..vmax (applied and vmax at most 300 V, ahead 200 V: 32 bits). */
static int32_t drive_window(int32_t x, int32_t applied, int32_t ahead, int32_t vmax)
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

/* x within the model's envelope [lo, hi] (vm false: no model, no envelope);
 * below only once the loop has a gain to work with (not at start-up).
 * Called twice a poll: not inlined (32 bytes less; BACKGROUND, no tick
 * cost). */
__attribute__((noinline)) static int32_t envelope(int32_t x, bool vm, int32_t lo, int32_t hi, bool startup)
{
    if (!vm) {
        return x;
    }
    if (x > hi) {
        return hi;
    }
    return !startup && x < lo ? lo : x;
}

/* saturated: at the limit and more than 1 % short for REG_SAT_MS */
static void saturated_update(bool at_limit, bool short_of)
{
    if (at_limit && short_of) {
        G.sat_ms = G.sat_ms < REG_SAT_MS ? G.sat_ms + 1 : G.sat_ms;
    } else {
        G.sat_ms = 0;
    }
    if (G.sat_ms >= REG_SAT_MS) {
        G.flags |= REG_FLAG_SATURATED;
    } else {
        G.flags &= (uint8_t)~REG_FLAG_SATURATED;
    }
}

/* At the envelope's edge this ms (edge) or not: REG_DISAGREE once there
 * for REG_EDGE_MS on a plant whose resonance has not moved. */
static reg_verdict edge_verdict(bool edge)
{
    G.edge_ms = edge ? (G.edge_ms < REG_EDGE_MS ? G.edge_ms + 1 : G.edge_ms) : 0;
    if (G.edge_ms < REG_EDGE_MS) {
        G.flags &= (uint8_t)~REG_FLAG_MODEL_DISAGREES;
        return REG_RUN;
    }
    G.flags |= REG_FLAG_MODEL_DISAGREES;
    /* a moved resonance: the plant changed, the envelope follows its
     * tracked model and the loop holds at its edge; an unmoved one: the
     * magnitude the model does not explain is the sensor's */
    return resonance_plant_moved_cHz() > 0 ? REG_RUN : REG_DISAGREE;
}

/* REG_IMPLAUSIBLE: the sensor is not believed (REG_PLAUSIBLE_MIN_DV);
 * REG_DISAGREE: at the model envelope's edge for REG_EDGE_MS on a plant
 * whose resonance has not moved. */
static reg_verdict regulate(const sup_status *st)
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
        meas <= ((uint32_t)st->amplitude_cum - 1u) / 4u) { /* meas * 4 < amplitude, in 32 bits */
        if (++G.implausible_ms >= REG_IMPLAUSIBLE_MS) {
            return REG_IMPLAUSIBLE;
        }
    } else {
        G.implausible_ms = 0;
    }
    /* a speed's way there first (approach.h) */
    uint32_t set = approach_target_cum(G.target_cum);
    /* The voltages in 32 bits: applied and vmax at most 300 V (3.1e8), 2 ms
     * of slew at most 200 V (2.0e8), the envelope's low edge below the
     * model's voltage (an int32_t). What can exceed them, the PI's wish,
     * its output and the envelope's high edge, is saturated to 32 bits
     * (fx_sat64): every bound it meets is within them, so the outcome is
     * the same. */
    int32_t ahead = (int32_t)(drive_amp_per_ms() * 2); /* 2 ms of slew */
    int32_t vmax = drive_amp_of((uint32_t)cfg_get(CFG_VMAX_DV));
    int64_t x, p = 0;
    /* the model's voltage for the setpoint, and the envelope around it */
    int64_t vm = regulator_model_amp(c, set, f_cHz);
    int64_t env = vm * cfg_get(CFG_MODEL_ENVELOPE_PERMILLE) / 1000;
    int32_t lo = (int32_t)(vm - env), hi = fx_sat64(vm + env);
    bool startup = (set != 0 && meas <= (set - 1u) / 10u) || du <= 0; /* meas * 10 < set, in 32 bits */
    if (startup) {
        /* start-up: no gain measured yet; up at the slew limit */
        x = (int64_t)applied + ahead;
    } else {
        /* the voltage that gives the setpoint at the gain measured now
         * (du: the command through the lock-in, amp * 4) */
        int64_t vstar = (int64_t)du / 4 * set / meas;
        x = G.amp + ((vstar - G.amp) >> REG_I_SHIFT);
        p = (vstar - x) >> REG_P_SHIFT;
    }
    int32_t wanted = fx_sat64(x);
    int32_t v = envelope(wanted, vm > 0, lo, hi, startup);
    /* at the edge: the PI wants beyond it and the drive is there; judged
     * at the target frequency only (within 0.1 %: through a ramp the beam and the
     * lock-in lag the frequency, and the measured gain with them) */
    bool settled = (f_cHz > G.f_cHz ? f_cHz - G.f_cHz : G.f_cHz - f_cHz) * 1000u <= G.f_cHz; /* both <= fmax, 500 Hz */
    /* an envelope beyond vmax is vmax's business (saturated), not the
     * sensor's: the model itself says the setpoint is out of reach */
    bool edge = v != wanted && settled && lo < vmax && (v >= hi ? applied + ahead >= hi : applied - ahead <= lo);
    bool capped = (st->faults & SUP_FLAG_MOTION_LIMIT) != 0;
    if (capped && v > G.amp) {
        v = G.amp; /* frozen upwards while the motion limit caps */
    }
    /* anti-windup: never more than 2 ms of slew from the applied voltage */
    v = drive_window(v, applied, ahead, vmax);
    bool at_max = v >= vmax;
    G.amp = v;
    /* the output: the integral plus the proportional part, within the
     * same limits (the integral alone carries the state) */
    int32_t out = envelope(fx_sat64(v + p), vm > 0, lo, hi, startup);
    if (capped && out > v) {
        out = v;
    }
    out = drive_window(out, applied, ahead, vmax);
    (void)sup_regulate_amp(out);
    /* saturated: at the limit and more than 1 % short for REG_SAT_MS */
    saturated_update(at_max || capped, (uint64_t)meas * 100u < (uint64_t)set * 99u);
    if ((uint64_t)meas * 100u >= (uint64_t)set * 95u && (uint64_t)meas * 100u <= (uint64_t)set * 105u) {
        G.reached = true;
    }
    return edge_verdict(edge);
}

/* The sensor is not followed any more: open loop at the model's voltage
 * for the setpoint at the target frequency (the drive ramps there at the
 * slew limit), flagged. The voltage in effect if the model has none, or if
 * the loop never reached its setpoint (a sensor judged wrong within the
 * first ms of a start: what the model's voltage would do to this feeder
 * has not been seen, and on a plant far from the model, one not
 * commissioned, it may be several times the amplitude asked for). */
static void fallback(uint8_t why)
{
    const fw_coeffs *c = tick_coeffs();
    uint32_t a = G.target_cum, f = G.f_cHz;
    if (G.mode == REG_SPEED) {
        (void)regulator_amp_for_speed(c, G.setpoint, f, &a);
    }
    int32_t vm = G.reached ? regulator_model_amp(c, a, f) : 0;
    regulator_stop();
    if (vm > 0) {
        (void)sup_regulate_amp(vm);
    }
    if (why & REG_FLAG_MODEL_DISAGREES) {
        sensor_check_blame_gain(); /* the estimate on the model too */
    }
    G.flags |= (uint8_t)(REG_FLAG_SENSOR_FALLBACK | why);
}

void regulator_poll(void)
{
    bool guard = sup_guard_limit();
    if (G.mode == REG_OPEN_LOOP) {
        /* the accelerometer's amplitude for StatusExt, in open loop too;
         * none without the sensor or a drive frequency (at rest the lock-in
         * at 0 Hz measures nothing: its noise over f^2 clips) */
        tick_view v;
        tick_snapshot(&v);
        uint32_t f = drive_freq_of(v.inc, tick_coeffs()->tick_hz);
        G.measured_cum = v.sensor_on && !tick_outputs_off() && f >= 100u ? sup_measured_amp_cum(v.dm_s, v.dm_c, f)
                                                                         : REG_MEAS_NONE;
    }
    resonance_state rs;
    resonance_get(&rs);
    bool moved = resonance_plant_moved_cHz() > 0;
    G.flags = (uint8_t)((G.flags & ~(REG_FLAG_GUARD_LIMITED | REG_FLAG_TRACKED_VALID | REG_FLAG_PLANT_CHANGED)) |
                        (guard ? REG_FLAG_GUARD_LIMITED : 0u) | (rs.valid ? REG_FLAG_TRACKED_VALID : 0u) |
                        (moved ? REG_FLAG_PLANT_CHANGED : 0u));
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
    if (sup_track_gated()) {
        /* the track holds the drive (supervisor.h): the loop keeps its
         * mode and setpoint and waits; it takes over from the applied
         * amplitude (the start-up path) once the gate opens */
        G.sat_ms = 0;
        G.flags &= (uint8_t)~REG_FLAG_SATURATED;
        return;
    }
    if (!sensor_usable(&st)) {
        fallback(0); /* judged faulty, or switched off */
        return;
    }
    reg_verdict r = regulate(&st);
    if (r != REG_RUN) {
        fallback(r == REG_DISAGREE ? REG_FLAG_MODEL_DISAGREES : 0);
    }
}

int32_t regulator_reported_speed(const sup_status *st)
{
    if (!(G.flags & REG_FLAG_PLANT_CHANGED) || !(st->state == SUP_RAMPING || st->state == SUP_RUNNING)) {
        return st->speed_cmm_s;
    }
    /* the plant changed: the estimator's model is the set's, which the
     * plant no longer is; its speed table is still the part's: the speed
     * at the amplitude measured (sensor trusted) or else at the tracked
     * model's amplitude for the voltage applied */
    const fw_coeffs *c = tick_coeffs();
    uint32_t f = st->freq_cHz, a = 0;
    if (!st->model_only && G.measured_cum != REG_MEAS_NONE) {
        a = G.measured_cum;
    } else {
        int32_t per = regulator_model_amp(c, 10000u, f); /* 100 um */
        tick_view v;
        tick_snapshot(&v);
        a = per > 0 && v.amp > 0 ? (uint32_t)((int64_t)v.amp * 10000 / per) : 0;
    }
    return (int32_t)regulator_speed_for_amp(c, a, f);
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
