/* sensor_check.c - see sensor_check.h. BACKGROUND only. */
#include "firmware/app/sensor_check.h"

#include "firmware/app/supervisor.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

static sensor_check_state S;

#define SENSOR_NOISE_SHIFT 6 /* the noise statistic's filter: 1/64 per ms */

/* Everything judged so far forgotten; the sensor's scale kept. */
static void reset(void)
{
    int32_t cc = S.cc_per_q4;
    S = (sensor_check_state){0};
    S.cc_per_q4 = cc;
}

void sensor_check_init(void)
{
    S = (sensor_check_state){0};
}

const sensor_check_state *sensor_check_get(void)
{
    return &S;
}

int32_t sensor_check_drift_cc(void)
{
    return fx_mulhi(S.dc_q4, S.cc_per_q4);
}

/* The limits for the configured sensor (divides). */
static void scale(void)
{
    int64_t gain = cfg_get(CFG_SENSOR_GAIN); /* 0.001 count per m/s^2, >= 500 */
    /* 1 LSB_A = 2^-12 m/s^2 = gain / 4096000 count = gain / 40960 0.01
     * count; per LSB_A * 16, in Q32: gain * 2^32 / (40960 * 16) =
     * gain * 6553.6 (below 2^31 up to gain 327680, 328 counts per m/s^2:
     * a full scale of +-6 m/s^2, below any use here; clamped) */
    int64_t cc = gain * 32768 / 5;
    if (cc > INT32_MAX) {
        cc = INT32_MAX;
    }
    /* noise sigma (0.01 count) in LSB_A: sigma * 40960 / gain; the mean
     * |second difference| of white noise is sqrt(6) sqrt(2 / pi) = 1.954
     * sigma (2001 / 1024) */
    int64_t sigma = (int64_t)cfg_get(CFG_SENSOR_NOISE) * 40960 / gain;
    int64_t lim = sigma * 2001 / 1024 * SENSOR_NOISE_FACTOR;
    S.cc_per_q4 = (int32_t)cc;
    S.noise_limit = (int32_t)(lim > INT32_MAX ? INT32_MAX : lim);
}

/* Sensor state back to the model's (kappa 1, tracker and check cleared);
 * the sensor trusted again if on. */
static void restart(bool on)
{
    tick_sensor_trust(on, true);
    reset();
    S.was_on = on;
    sup_set_flag(SUP_FLAG_SENSOR_FAULT, false);
}

/* The mean |second difference| since the last poll, low-passed. n counts
 * the ticks with k & 3 == 2 since the last poll: as many as the noise
 * measure's updates (control_tick's slot 1), give or take one at the
 * ends. A gap of more than 64 updates (a stalled main loop) is skipped:
 * the sum could have wrapped. */
static void noise_update(const tick_view *v)
{
    uint32_t acc = v->noise_acc, k = v->ticks;
    uint32_t n = ((k + 2) >> 2) - ((S.noise_ticks_last + 2) >> 2);
    uint32_t d = acc - S.noise_acc_last;
    S.noise_acc_last = acc;
    S.noise_ticks_last = k;
    if (n == 0 || n > 64) {
        return;
    }
    uint32_t q = d / n;
    /* A first-order filter of 1/64 per ms (64 ms), its state with 6 bits
     * below LSB_A (a large sensor gain leaves the limit at a few dozen
     * LSB_A). Over 16 ms the statistic's spread at 5 counts of noise (83 %
     * of the limit) was 5.5 % of the limit: a false fault every 71 s
     * (make soak-noise); over 64 ms it is under 3 %. The means within
     * [0, INT32_MAX / 2], the state within their hull << 6 (prev - prev / 64
     * + mean <= top): unsigned, no overflow. The clamp on the state states
     * it for Frama-C EVA, which widens the filter's state (BACKGROUND: no
     * tick cost). */
    const uint64_t top = (uint64_t)(INT32_MAX / 2) << SENSOR_NOISE_SHIFT;
    uint32_t mean = q > (uint32_t)INT32_MAX / 2 ? (uint32_t)INT32_MAX / 2 : q;
    uint64_t prev = S.noise_q6 > top ? top : S.noise_q6;
    S.noise_q6 = prev - (prev >> SENSOR_NOISE_SHIFT) + mean;
    S.noise = (int32_t)((S.noise_q6 > top ? top : S.noise_q6) >> SENSOR_NOISE_SHIFT); /* <= INT32_MAX / 2 */
}

void sensor_check_sample(void)
{
    int32_t r = 0;
    if (!tick_residual(&r)) {
        return;
    }
    S.res_sum += r;
    S.res_n++;
}

/* The zero tracker's per-ms update (sensor_check.h). */
static void track_zero(void)
{
    if (S.res_n == 0) {
        return;
    }
    int64_t mean = S.res_sum / (int64_t)S.res_n; /* LSB_A */
    S.res_sum = 0;
    S.res_n = 0;
    const int64_t lim = (int64_t)1 << 30;
    /* a residual's mean is below 2^26 (sensor_check_sample); clamped at the
     * tracker's own range, so the sum below can not overflow whatever the
     * sum above held (Frama-C EVA can not relate res_sum to res_n) */
    mean = mean > lim ? lim : mean < -lim ? -lim : mean;
    S.dc_int += mean;
    S.dc_int = S.dc_int > lim ? lim : S.dc_int < -lim ? -lim : S.dc_int;
    /* Q4: P 1/32 is mean / 2, I 1/2048 is dc_int / 128 */
    int64_t dc = (int64_t)S.dc_q4 + mean / 2 + S.dc_int / 128;
    S.dc_q4 = (int32_t)(dc > lim ? lim : dc < -lim ? -lim : dc);
    tick_sensor_drift(sensor_check_drift_cc());
}

/* |H(f)|^2 / |H(fm)|^2 in Q16 (the set's tabulated response): what
 * turns the ratio measured / H(f) u into measured / (the tracked model's
 * response) when the plant moved (fm: resonance_model_freq_cHz); 1 if fm
 * is f. Clamped to 1/256..256. */
static int64_t tracked_gain2_q16(uint32_t f_cHz, uint32_t fm_cHz)
{
    if (fm_cHz == f_cHz) {
        return 65536;
    }
    const fw_coeffs *c = tick_coeffs();
    int64_t ar, ai, br, bi;
    observer_response_at(c, f_cHz, &ar, &ai);
    observer_response_at(c, fm_cHz, &br, &bi);
    /* each component below 2^31 (a checked set's table) */
    uint64_t a2 = (uint64_t)(ar * ar) + (uint64_t)(ai * ai), b2 = (uint64_t)(br * br) + (uint64_t)(bi * bi);
    while (a2 > ((uint64_t)1 << 40) || b2 > ((uint64_t)1 << 40)) {
        a2 >>= 1;
        b2 >>= 1;
    }
    if (b2 == 0) {
        return 65536;
    }
    uint64_t g = (a2 << 16) / b2;
    return g < 256u ? 256 : g > ((uint64_t)1 << 24) ? ((int64_t)1 << 24) : (int64_t)g;
}

static bool ratio2_ok(int64_t mag2)
{
    return mag2 >= SENSOR_RATIO2_MIN && mag2 <= SENSOR_RATIO2_MAX;
}

static sensor_reason judge(bool rail, const observer_ratio *r, bool model_hold, int64_t g2_q16, bool *good)
{
    *good = false;
    if (rail) {
        return SENSOR_BAD_RAIL;
    }
    if (S.noise > S.noise_limit) {
        return SENSOR_BAD_NOISE;
    }
    /* The identification sweep (sweep.h) measures a feeder the model may
     * not match and crosses its resonance: measured / model is then far
     * from 1, and its sign flips between the two resonances. The rail and
     * the noise are judged; the model comparison waits for the sweep's
     * end and the lock-in's decay after it (model_hold; a dead or flat
     * sensor gives the sweep no peak: NoPeak). */
    /* With the outputs off (after a stop's ramp, before a start) the beam
     * rings down at its own natural frequency while the model's predicted
     * phasor is H(f) u at the drive frequency: their ratio says nothing
     * about the sensor (a 260 Hz feeder with twice the model's damping
     * showed 2.0 15 ms after IDLE, tests/firmware/test_commissioned.c). */
    if (!r->valid || model_hold || tick_outputs_off()) {
        return SENSOR_OK; /* too little motion to tell, or no model to tell it by */
    }
    if (r->kr < 0) {
        return SENSOR_BAD_SIGN;
    }
    int64_t mag2 = ((int64_t)(r->kr >> 15) * (r->kr >> 15) + (int64_t)(r->ki >> 15) * (r->ki >> 15));
    /* explained by the set's model, or, once the plant moved, by the
     * tracked one (mag2 < 2^33, g2 <= 2^24; a tracker's transient can only
     * widen what is accepted, never raise a fault the set's model clears) */
    if (!ratio2_ok(mag2) && !ratio2_ok(mag2 * g2_q16 >> 16)) { /* g2 1: the same test twice */
        return SENSOR_BAD_GAIN;
    }
    *good = true;
    return SENSOR_OK;
}

/* The sensor judged faulty: the observer on the model alone, the flag up. */
static void latch(sensor_reason why)
{
    tick_sensor_trust(false, false);
    S.faulted = true;
    S.last_reason = why;
    S.good_ms = 0;
    sup_set_flag(SUP_FLAG_SENSOR_FAULT, true);
}

void sensor_check_blame_gain(void)
{
    tick_view v;
    tick_snapshot(&v);
    if (v.sensor_on && !S.faulted) {
        latch(SENSOR_BAD_GAIN);
    }
}

void sensor_check_poll(uint32_t f_cHz, bool model_hold, uint32_t model_f_cHz)
{
    tick_view v;
    tick_snapshot(&v);
    bool on = v.sensor_on;
    if (on != S.was_on) {
        restart(on);
    }
    if (!on) {
        return;
    }
    scale();
    track_zero();
    observer_ratio r;
    /* kappa at the setpoint only (sensor_check.h) */
    tick_adapt_kappa(f_cHz, !S.faulted && v.state == SUP_RUNNING, &r);
    if (r.valid) {
        S.ratio_r = r.kr;
        S.ratio_i = r.ki;
    }
    /* the noise sum and the tick count as they are now (after a restart
     * reset the sum) */
    tick_snapshot(&v);
    noise_update(&v);
    bool good;
    bool moved = model_f_cHz != f_cHz;
    sensor_reason why = judge(v.sensor_at_rail, &r, model_hold, tracked_gain2_q16(f_cHz, model_f_cHz), &good);
    /* good only with the drive running: at rest a dead sensor looks like a still beam */
    good = good && !tick_outputs_off();
    S.reason = why;
    uint32_t good_before = S.good_ms; /* a clear restarts the lock-in (tick_clear_faults) */
    S.bad_ms = why != SENSOR_OK ? (S.bad_ms < UINT32_MAX ? S.bad_ms + 1 : S.bad_ms) : 0;
    S.good_ms = good ? (S.good_ms < UINT32_MAX ? S.good_ms + 1 : S.good_ms) : 0;
    if (!S.faulted) {
        if (S.bad_ms >= SENSOR_BAD_MS) {
            latch(why);
        }
        return;
    }
    /* a magnitude the set's model did not explain, on a plant whose
     * resonance has since moved, that the tracked model does explain: the
     * plant changed, not the sensor (plant-changed, regulator.h) */
    bool plant = S.last_reason == SENSOR_BAD_GAIN && moved && good_before >= SENSOR_GOOD_MS;
    if (!plant) {
        sup_status st;
        sup_get_status(&st);
        if (st.faults & SUP_FLAG_SENSOR_FAULT) {
            return; /* not cleared */
        }
        if (good_before < SENSOR_GOOD_MS) {
            sup_set_flag(SUP_FLAG_SENSOR_FAULT, true); /* cleared too early: still wrong */
            return;
        }
    }
    /* cleared and the sensor agrees again, or the plant changed: trusted,
     * kappa from 1, the flag down (already, if cleared: only this module
     * raises it, and in BACKGROUND, as here) */
    tick_sensor_trust(true, false);
    S.faulted = false;
    S.bad_ms = 0;
    sup_set_flag(SUP_FLAG_SENSOR_FAULT, false);
}

bool sensor_check_phase_ok(void)
{
    /* the rail, noise and a flipped sign make the phase meaningless; a
     * magnitude the model does not explain does not: it is as likely the
     * feeder's difference from the model (the resonance it is tracked
     * for) as the sensor's gain, and a flat or stuck sensor has no
     * phasor to speak of (the tracker's own amplitude threshold) */
    if (S.reason != SENSOR_OK && S.reason != SENSOR_BAD_GAIN) {
        return false;
    }
    return !S.faulted || S.last_reason == SENSOR_BAD_GAIN;
}
