/* resonance.c - see resonance.h. BACKGROUND only (divides): its state is
 * BACKGROUND's own, so no section of it is masked. */
#include "firmware/app/resonance.h"

#include "firmware/base/assert.h"
#include "firmware/app/sensor_check.h"
#include "firmware/app/supervisor.h"
#include "firmware/base/fixed.h"
#include "firmware/tick/tick.h"

#define ONE_Q30 ((int64_t)1 << 30)

static resonance_state R;
static uint32_t last_f_cHz; /* the drive frequency at the last poll (BACKGROUND only) */
/* The last valid tracked value, kept when the tracking is forgotten for an
 * unhealthy sensor (rail, noise, sign): the guard keeps protecting it if it
 * is below the set's (resonance_guard_cHz). BACKGROUND only; 0 none. */
static uint32_t hold_cHz;

/* The model's tabulated response at f (Q16.16 LSB_A per mV), interpolated
 * as observer.c does. */
static void model_at(const fw_coeffs *c, uint32_t f_cHz, int64_t *hr, int64_t *hi)
{
    uint32_t step = (uint32_t)c->resp_step_cHz;
    uint32_t i = f_cHz / step;
    uint32_t frac = ((f_cHz % step) << 16) / step;
    if (i >= FW_RESP_SIZE - 1) {
        i = FW_RESP_SIZE - 2;
        frac = 65536;
    }
    const int32_t *a = c->resp[i], *b = c->resp[i + 1];
    *hr = a[0] + ((((int64_t)b[0] - a[0]) * frac) >> 16);
    *hi = a[1] + ((((int64_t)b[1] - a[1]) * frac) >> 16);
}

/* Scales (r, i) down so both fit 15 bits (the ratio is all that counts). */
static int64_t clamp15(int64_t v)
{
    return v > 32768 ? 32768 : v < -32768 ? -32768 : v;
}

static void norm15(int64_t *r, int64_t *i)
{
    int64_t m = *r < 0 ? -*r : *r, t = *i < 0 ? -*i : *i;
    if (t > m) {
        m = t;
    }
    int sh = 0;
    while ((m >> sh) > 32767 && sh < 62) {
        sh++;
    }
    *r >>= sh;
    *i >>= sh;
}

/* (r, i) rotated by phi (Q30 rad, |phi| < 0.5): cos and sin by their
 * Taylor series to the 4th/5th power (error < 3e-4 at 0.5 rad). Inputs
 * below 2^15. */
static void rotate(int64_t *r, int64_t *i, int64_t phi)
{
    int64_t p2 = (phi * phi) >> 30, p3 = (p2 * phi) >> 30, p4 = (p2 * p2) >> 30, p5 = (p4 * phi) >> 30;
    int64_t cs = ONE_Q30 - p2 / 2 + p4 / 24, sn = phi - p3 / 6 + p5 / 120;
    int64_t nr = (*r * cs - *i * sn) >> 15, ni = (*r * sn + *i * cs) >> 15; /* Q15 more than the inputs */
    *r = nr;
    *i = ni;
}

bool resonance_estimate(const fw_coeffs *c, int32_t mr, int32_t mi, uint32_t f_cHz, uint32_t *out_cHz)
{
    FW_ASSERT(c != 0 && out_cHz != 0 && c->resp_step_cHz > 0 && c->tick_hz > 0);
    int64_t m = mr < 0 ? -(int64_t)mr : mr, t = mi < 0 ? -(int64_t)mi : mi;
    /* 2 m/s^2 of amplitude: the lock-in holds a quarter, with 5 more bits */
    if ((m > t ? m : t) < ((int64_t)2 * 4096 / 4) << 5 || f_cHz < 100u || c->mode[0].w <= 0) {
        return false;
    }
    int64_t hr, hi;
    model_at(c, f_cHz, &hr, &hi);
    int64_t m_r = mr, m_i = mi;
    norm15(&hr, &hi);
    norm15(&m_r, &m_i);
    /* the firmware's delay, 3 ticks: phi = 2 pi f 3 / tick_hz (Q30) */
    int64_t phi = (int64_t)(((uint64_t)f_cHz * 20239556557ull) / (100ull * c->tick_hz)); /* 3 * 2 pi * 2^30 */
    if (phi > ONE_Q30 / 2) {
        return false;
    }
    rotate(&hr, &hi, phi);
    rotate(&m_r, &m_i, phi);
    norm15(&hr, &hi);
    norm15(&m_r, &m_i);
    /* the denominators' phasors: D ~ (-Re H, Im H), below 2^15 (norm15;
     * the clamps state it where the analysis can see it) */
    int64_t dr0 = clamp15(-hr), di0 = clamp15(hi), dr1 = clamp15(-m_r), di1 = clamp15(m_i);
    /* a passive beam's D has a positive imaginary part (damping): a phase
     * outside (0, pi) is no mode's, a lying or mis-wired sensor */
    if (di1 <= 0 || di0 <= 0) {
        return false;
    }
    /* s = (w / w0)^2 in Q30; w in rad/s * 2^15 = f_cHz * 2 pi 2^15 / 100 */
    int64_t wf = (int64_t)(((uint64_t)f_cHz * 2058874u) / 1000u);
    int64_t rf = (wf << 30) / c->mode[0].w;
    if (rf >= 2 * ONE_Q30) {
        return false;
    }
    if (rf < 0) {
        return false;
    }
    int64_t s = (rf * rf) >> 30;          /* below 2^32 */
    int64_t a = di1 * dr0, b = di0 * dr1; /* below 2^30 each */
    int64_t den = a - ((b * (ONE_Q30 - s)) >> 30);
    /* by its magnitude, so that den != 0 is an interval's bound */
    int64_t aden = den < 0 ? -den : den;
    if (aden == 0) {
        return false;
    }
    int64_t x = (den < 0 ? -(a * s) : a * s) / aden; /* Q30 */
    if (x < ONE_Q30 / 4 || x > 9 * ONE_Q30 / 4) {
        return false;
    }
    uint64_t rho = fx_isqrt64((uint64_t)x << 30); /* Q30 */
    *out_cHz = (uint32_t)(((uint64_t)(uint32_t)c->resonance_cHz * rho + (1u << 29)) >> 30);
    return true;
}

bool resonance_sensor_healthy(const sup_status *st)
{
    /* at the ADC rail (the live flag; SUP_FLAG_SENSOR_RANGE's latched half
     * also says "kappa out of range", i.e. the model is off, which is
     * exactly when tracking matters) */
    if (tick_sensor_at_rail()) {
        return false;
    }
    /* a sensor-fault for the magnitude alone (the feeder far from the
     * model: what tracking is for) leaves the phase good; rail, noise or
     * sign do not (sensor_check.h) */
    if (!sensor_check_phase_ok()) {
        return false;
    }
    (void)st;
    return true;
}

/* forget the tracking; hold_cHz stays */
static void forget(void)
{
    R = (resonance_state){0};
}

void resonance_reset(void)
{
    forget();
    hold_cHz = 0;
}

void resonance_poll(void)
{
    tick_view v;
    tick_snapshot(&v);
    int32_t mr = v.dm_s, mi = v.dm_c;
    uint32_t inc = v.inc;
    bool on = v.outputs_on, sensor = v.sensor_on;
    const fw_coeffs *c = tick_coeffs();
    sup_status st;
    sup_get_status(&st);
    if (!sensor) {
        resonance_reset();
        return;
    }
    if (!resonance_sensor_healthy(&st)) {
        /* near a feeder's resonance, far from the model, the sensor check's noise
         * check can fail on the model's residual: the value measured until
         * then still bounds the guard (a 300 Hz feeder, stock image, had its
         * ramp released towards the resonance; tests/firmware/test_commissioned.c) */
        if (R.valid) {
            hold_cHz = R.cHz;
        }
        forget();
        return;
    }
    uint32_t f_cHz = drive_freq_of(inc, c->tick_hz);
    /* a fast frequency ramp (over RESONANCE_MAX_RAMP_CHZ_PER_MS) leaves the
     * beam and the lock-in behind the frequency: no update meanwhile */
    uint32_t df = f_cHz > last_f_cHz ? f_cHz - last_f_cHz : last_f_cHz - f_cHz;
    last_f_cHz = f_cHz;
    uint32_t est = 0;
    /* the track's hold ramps the amplitude down as a stop does: the
     * lock-in's decaying phasor is no measurement (supervisor.h) */
    if (!on || st.state == SUP_STOPPING || sup_track_gated() || df > RESONANCE_MAX_RAMP_CHZ_PER_MS ||
        !resonance_estimate(c, mr, mi, f_cHz, &est)) {
        /* not measurable now: the last value stands, the count restarts */
        R.good = 0;
        return;
    }
    resonance_state r;
    resonance_get(&r);
    /* a filter of estimates below 2^32 cHz stays in their hull: the clamp
     * states it for the analysis and changes nothing */
    if (r.filt < 0) {
        r.filt = 0;
    }
    if (r.filt > ((int64_t)UINT32_MAX << 16)) {
        r.filt = (int64_t)UINT32_MAX << 16;
    }
    if (r.good == 0 && !r.valid) {
        r.filt = (int64_t)est << 16;
    } else {
        r.filt += (((int64_t)est << 16) - r.filt) / 16;
    }
    if (r.good < RESONANCE_VALID_MS) {
        r.good++;
    }
    if (r.good >= RESONANCE_VALID_MS) {
        r.valid = true;
    }
    r.cHz = (uint32_t)((r.filt + (1 << 15)) >> 16);
    R = r;
}

void resonance_get(resonance_state *out)
{
    *out = R;
}

uint32_t resonance_guard_cHz(void)
{
    resonance_state r;
    resonance_get(&r);
    uint32_t set = (uint32_t)tick_coeffs()->resonance_cHz;
    if (r.valid) {
        return r.cHz;
    }
    return hold_cHz != 0 && hold_cHz < set ? hold_cHz : set;
}

uint32_t resonance_plant_moved_cHz(void)
{
    const fw_coeffs *c = tick_coeffs();
    if (!R.valid || R.cHz == 0 || c->resonance_cHz <= 0) {
        return 0;
    }
    uint64_t set = (uint32_t)c->resonance_cHz;
    uint64_t d = R.cHz > set ? R.cHz - set : set - R.cHz;
    return d * 1000u >= set * RESONANCE_PLANT_PERMILLE ? R.cHz : 0;
}

uint32_t resonance_model_freq_cHz(uint32_t f_cHz)
{
    uint32_t moved = resonance_plant_moved_cHz();
    if (moved == 0) {
        return f_cHz;
    }
    uint64_t fe = (uint64_t)f_cHz * (uint32_t)tick_coeffs()->resonance_cHz / moved;
    return fe > UINT32_MAX ? UINT32_MAX : (uint32_t)fe;
}
