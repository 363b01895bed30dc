/* sensor_check.c - see sensor_check.h. */
#include "firmware/app/sensor_check.h"

#include "hal/hal_board.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/tick/shared.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"

void sensor_check_reset(sensor_check_state *sc)
{
    int32_t cc = sc->cc_per_q4;
    *sc = (sensor_check_state){0};
    sc->cc_per_q4 = (int32_t)cc;
}

/* The limits for the configured sensor (BACKGROUND: divides). */
static void scale(sensor_check_state *sc)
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
    uint32_t m = hal_irq_save();
    sc->cc_per_q4 = (int32_t)cc;
    hal_irq_restore(m);
    sc->noise_limit = (int32_t)(lim > INT32_MAX ? INT32_MAX : lim);
}

/* Sensor state back to the model's (kappa 1, tracker and check cleared);
 * the sensor trusted again if on. */
static void restart(control_ctx *ctl, bool on)
{
    uint32_t m = hal_irq_save();
    observer_reset_kappa(&ctl->obs);
    sensor_check_reset(&ctl->sc);
    ctl->sc.was_on = on;
    ctl->sensor_use = on;
    ctl->obs.e_mask = on ? -1 : 0;
    hal_irq_restore(m);
    sup_set_flag(SUP_FLAG_SENSOR_FAULT, false);
}

/* The mean |second difference| since the last poll, low-passed. Updates
 * are the ticks with k & 3 == 2 (control.c). A gap of more than 64 updates
 * (a stalled main loop) is skipped: the sum could have wrapped. */
static void noise_update(control_ctx *ctl)
{
    sensor_check_state *sc = &ctl->sc;
    uint32_t m = hal_irq_save();
    uint32_t acc = sc->noise_acc, k = ctl->ticks;
    hal_irq_restore(m);
    uint32_t n = ((k + 2) >> 2) - ((sc->noise_ticks_last + 2) >> 2);
    uint32_t d = acc - sc->noise_acc_last;
    sc->noise_acc_last = acc;
    sc->noise_ticks_last = k;
    if (n == 0 || n > 64) {
        return;
    }
    uint32_t q = d / n;
    int32_t mean = (int32_t)(q > (uint32_t)INT32_MAX / 2 ? (uint32_t)INT32_MAX / 2 : q);
    int32_t nz = sc->noise + (mean - sc->noise) / 16;
    /* within the hull of the means [0, INT32_MAX / 2] (a first-order
     * filter); the clamp states it for Frama-C EVA, which widens the
     * filter's state (BACKGROUND: no tick cost) */
    sc->noise = nz < 0 ? 0 : nz > INT32_MAX / 2 ? INT32_MAX / 2 : nz;
}

void sensor_check_sample(void)
{
    control_ctx *ctl = control();
    sensor_check_state *sc = &ctl->sc;
    if (!ctl->sensor_on || ctl->sensor_at_rail) {
        return;
    }
    sc->res_sum += (int32_t)shared_load((const uint32_t *)&ctl->obs.innovation);
    sc->res_n++;
}

/* The zero tracker's per-ms update (sensor_check.h). */
static void track_zero(control_ctx *ctl)
{
    sensor_check_state *sc = &ctl->sc;
    if (sc->res_n == 0) {
        return;
    }
    int64_t mean = sc->res_sum / (int64_t)sc->res_n; /* LSB_A */
    sc->res_sum = 0;
    sc->res_n = 0;
    const int64_t lim = (int64_t)1 << 30;
    /* a residual's mean is below 2^26 (sensor_check_sample); clamped at the
     * tracker's own range, so the sum below can not overflow whatever the
     * sum above held (Frama-C EVA can not relate res_sum to res_n) */
    mean = mean > lim ? lim : mean < -lim ? -lim : mean;
    sc->dc_int += mean;
    sc->dc_int = sc->dc_int > lim ? lim : sc->dc_int < -lim ? -lim : sc->dc_int;
    /* Q4: P 1/32 is mean / 2, I 1/2048 is dc_int / 128 */
    int64_t dc = (int64_t)sc->dc_q4 + mean / 2 + sc->dc_int / 128;
    sc->dc_q4 = (int32_t)(dc > lim ? lim : dc < -lim ? -lim : dc);
    int32_t zero = control_sens_zero(ctl->sens_offset_cc, fx_mulhi(sc->dc_q4, sc->cc_per_q4));
    uint32_t m = hal_irq_save();
    ctl->sens_zero_cc = zero;
    hal_irq_restore(m);
}

static sensor_reason judge(const sensor_check_state *sc, bool rail, const observer_ratio *r, bool *good)
{
    *good = false;
    if (rail) {
        return SENSOR_BAD_RAIL;
    }
    if (sc->noise > sc->noise_limit) {
        return SENSOR_BAD_NOISE;
    }
    /* The identification sweep (sweep.h) measures a feeder the model may
     * not match and crosses its resonance: measured / model is then far
     * from 1, and its sign flips between the two resonances. The rail and
     * the noise are judged; the model comparison waits for the sweep's
     * end and the lock-in's decay after it (sweep_active(); a dead or
     * flat sensor gives the sweep no peak: NoPeak). */
    /* With the outputs off (after a stop's ramp, before a start) the beam
     * rings down at its own natural frequency while the model's predicted
     * phasor is H(f) u at the drive frequency: their ratio says nothing
     * about the sensor (a 260 Hz feeder with twice the model's damping
     * showed 2.0 15 ms after IDLE, tests/firmware/test_commissioned.c). */
    if (!r->valid || sweep_active() || sup_outputs_off()) {
        return SENSOR_OK; /* too little motion to tell, or no model to tell it by */
    }
    if (r->kr < 0) {
        return SENSOR_BAD_SIGN;
    }
    int64_t mag2 = ((int64_t)(r->kr >> 15) * (r->kr >> 15) + (int64_t)(r->ki >> 15) * (r->ki >> 15));
    if (mag2 < SENSOR_RATIO2_MIN || mag2 > SENSOR_RATIO2_MAX) {
        return SENSOR_BAD_GAIN;
    }
    *good = true;
    return SENSOR_OK;
}

void sensor_check_poll(uint32_t f_cHz)
{
    control_ctx *ctl = control();
    sensor_check_state *sc = &ctl->sc;
    bool on = ctl->sensor_on;
    if (on != sc->was_on) {
        restart(ctl, on);
    }
    if (!on) {
        return;
    }
    scale(sc);
    track_zero(ctl);
    /* the lock-in as one snapshot; what observer_adapt writes (kappa, the
     * stage length: BACKGROUND is their only writer) back under the mask */
    uint32_t m = hal_irq_save();
    observer_state obs = ctl->obs;
    hal_irq_restore(m);
    observer_ratio r;
    observer_adapt(&obs, ctl->c, f_cHz, !sc->faulted, &r);
    m = hal_irq_save();
    ctl->obs.demod_shift = obs.demod_shift;
    ctl->obs.kappa_r = obs.kappa_r;
    ctl->obs.kappa_i = obs.kappa_i;
    hal_irq_restore(m);
    if (r.valid) {
        sc->ratio_r = r.kr;
        sc->ratio_i = r.ki;
    }
    noise_update(ctl);
    bool good;
    sensor_reason why = judge(sc, ctl->sensor_at_rail, &r, &good);
    /* good only with the drive running: at rest a dead sensor looks like a still beam */
    good = good && !sup_outputs_off();
    sc->reason = why;
    uint32_t good_before = sc->good_ms; /* a clear restarts the lock-in (control_sensor_reset) */
    sc->bad_ms = why != SENSOR_OK ? (sc->bad_ms < UINT32_MAX ? sc->bad_ms + 1 : sc->bad_ms) : 0;
    sc->good_ms = good ? (sc->good_ms < UINT32_MAX ? sc->good_ms + 1 : sc->good_ms) : 0;
    if (!sc->faulted) {
        if (sc->bad_ms >= SENSOR_BAD_MS) {
            m = hal_irq_save();
            ctl->sensor_use = false;
            ctl->obs.e_mask = 0;
            observer_reset_kappa(&ctl->obs);
            hal_irq_restore(m);
            sc->faulted = true;
            sc->last_reason = why;
            sc->good_ms = 0;
            sup_set_flag(SUP_FLAG_SENSOR_FAULT, true);
        }
        return;
    }
    sup_status st;
    sup_get_status(&st);
    if (st.faults & SUP_FLAG_SENSOR_FAULT) {
        return; /* not cleared */
    }
    if (good_before >= SENSOR_GOOD_MS) {
        /* cleared, and the sensor agrees again: trusted, kappa from 1 */
        m = hal_irq_save();
        observer_reset_kappa(&ctl->obs);
        ctl->sensor_use = true;
        ctl->obs.e_mask = -1;
        hal_irq_restore(m);
        sc->faulted = false;
        sc->bad_ms = 0;
    } else {
        sup_set_flag(SUP_FLAG_SENSOR_FAULT, true); /* cleared too early: still wrong */
    }
}

bool sensor_check_phase_ok(void)
{
    const sensor_check_state *sc = &control()->sc;
    /* the rail, noise and a flipped sign make the phase meaningless; a
     * magnitude the model does not explain does not: it is as likely the
     * feeder's difference from the model (the resonance it is tracked
     * for) as the sensor's gain, and a flat or stuck sensor has no
     * phasor to speak of (the tracker's own amplitude threshold) */
    if (sc->reason != SENSOR_OK && sc->reason != SENSOR_BAD_GAIN) {
        return false;
    }
    return !sc->faulted || sc->last_reason == SENSOR_BAD_GAIN;
}
