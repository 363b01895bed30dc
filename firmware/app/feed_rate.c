/* feed_rate.c - see feed_rate.h. BACKGROUND only (divides). */
#include "firmware/app/feed_rate.h"

#include "firmware/app/gate.h"
#include "firmware/app/io.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/base/assert.h"
#include "hal/hal_time.h"

typedef struct {
    bool active, counting, ref;
    uint32_t set_cpm, f_cHz, ramp_ms;
    uint32_t speed_cmm; /* asked of the regulator */
    uint32_t t0_us, n0;
    int32_t n_err_milli;
    uint32_t every, sat_ms;
    bool saturated;
} feed_rate_data;

static feed_rate_data R;

void feed_rate_init(void)
{
    R = (feed_rate_data){0};
}

/* 0.01 mm/s for rate_cpm at pitch_dmm, plus n_err over T_i */
static uint32_t speed_for(uint32_t rate_cpm, uint32_t p_dmm, int32_t n_err_milli)
{
    /* rate_cpm / 6000 parts/s * p_dmm / 10 mm * 100 = rate_cpm p_dmm / 600;
     * n_err / T_i parts/s: n_err_milli / 1000 / T_i * p_dmm * 10 */
    int64_t v = (int64_t)rate_cpm * p_dmm / 600 + (int64_t)n_err_milli * p_dmm / (100 * (int64_t)FEED_RATE_TI_S);
    return v < 1 ? 1u : (uint32_t)v;
}

fw_status feed_rate_set(uint32_t rate_cpm, uint32_t f_cHz, uint32_t ramp_ms)
{
    if (rate_cpm == 0 || rate_cpm > FEED_RATE_MAX_CPM) {
        return FW_OUT_OF_RANGE;
    }
    io_stats io;
    io_get_stats(&io);
    uint32_t p = gate_pitch_dmm();
    if (!(io.present & (1u << HAL_IO_IN_GATE1)) || p == 0) {
        return FW_WRONG_STATE;
    }
    if (R.active && R.set_cpm == rate_cpm && R.f_cHz == f_cHz && R.ramp_ms == ramp_ms) {
        return FW_OK; /* the keep-alive */
    }
    uint32_t v = speed_for(rate_cpm, p, 0);
    fw_status r = regulator_set_speed(v, f_cHz, ramp_ms);
    if (r != FW_OK) {
        return r;
    }
    R = (feed_rate_data){.active = true, .set_cpm = rate_cpm, .f_cHz = f_cHz, .ramp_ms = ramp_ms, .speed_cmm = v};
    return FW_OK;
}

void feed_rate_poll(void)
{
    if (!R.active) {
        return;
    }
    reg_status rs;
    regulator_get(&rs);
    if (rs.mode != REG_SPEED || rs.setpoint != R.speed_cmm) {
        R.active = false; /* another set point, a stop, a fault */
        return;
    }
    if (++R.every < FEED_RATE_EVERY_MS) {
        return;
    }
    R.every = 0;
    sup_status st;
    sup_get_status(&st);
    uint32_t last_us;
    uint32_t n = gate_count(&last_us);
    bool on = st.state == SUP_RUNNING || st.state == SUP_RAMPING;
    bool inner_sat = (rs.flags & REG_FLAG_SATURATED) != 0;
    if (!R.counting) {
        /* the count begins at the first passage seen with the drive on */
        if (on && R.ref && n != R.n0) {
            R.counting = true;
            R.t0_us = last_us;
        }
        R.n0 = n;
        R.ref = on;
        R.saturated = inner_sat;
        return;
    }
    uint32_t now = hal_time_us();
    /* parts due since t0, 1/1000: R dt / 60 s, below 2^32 (R <= 60000,
     * dt < 2^32 us: 4.3e7) */
    uint32_t due = (uint32_t)((uint64_t)R.set_cpm * (now - R.t0_us) / 6000000u);
    int64_t owed = (int64_t)due - (int64_t)(n - R.n0) * 1000;
    int32_t lim = (int32_t)(R.set_cpm * (FEED_RATE_TI_S * 1000u) / 12000u); /* R T_i / 120 parts, milli */
    bool held = false;
    if (inner_sat && owed > R.n_err_milli) {
        owed = R.n_err_milli; /* anti-windup: owe no more while the inner loop can not give it */
        held = true;
    }
    if (owed > lim || owed < -lim) {
        owed = owed > lim ? lim : -lim;
        held = true;
    }
    if (held) {
        /* forget what was not delivered: the count's origin moves; the
         * parts counted at the new origin, 1/1000, are due - owed, within
         * 0..due + lim (owed is held only below the unheld one, or at -lim) */
        uint32_t n_at = due - (uint32_t)(int32_t)owed;
        R.n0 = n - n_at / 1000u;
        R.t0_us = now - (uint32_t)((uint64_t)(n_at % 1000u) * 6000000u / R.set_cpm);
    }
    R.n_err_milli = (int32_t)owed;
    uint32_t p = gate_pitch_dmm();
    uint32_t v = speed_for(R.set_cpm, p ? p : 1u, R.n_err_milli);
    bool ok = regulator_trim_speed(v);
    if (ok) {
        R.speed_cmm = v;
    }
    if (!ok || inner_sat || held) {
        R.sat_ms = R.sat_ms + FEED_RATE_EVERY_MS < FEED_RATE_SAT_MS ? R.sat_ms + FEED_RATE_EVERY_MS : FEED_RATE_SAT_MS;
    } else {
        R.sat_ms = 0;
    }
    R.saturated = R.sat_ms >= FEED_RATE_SAT_MS;
}

void feed_rate_get(feed_rate_status *s)
{
    FW_ASSERT(s != 0);
    s->flags = (uint8_t)((R.active ? FEED_RATE_ACTIVE : 0u) | (R.active && R.saturated ? FEED_RATE_SATURATED : 0u) |
                         (R.active && R.counting ? FEED_RATE_COUNTING : 0u) | (gate_branch() ? FEED_RATE_BRANCH : 0u) |
                         (gate_measuring() ? FEED_RATE_MEASURING : 0u));
    s->set_cpm = R.active ? R.set_cpm : 0;
    s->speed_cmm = R.active ? R.speed_cmm : 0;
    s->n_err_milli = R.active ? R.n_err_milli : 0;
}
