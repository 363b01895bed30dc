/* approach.c - see approach.h. BACKGROUND only (divides). */
#include "firmware/app/approach.h"

#include "firmware/app/supervisor.h"
#include "firmware/base/assert.h"
#include "firmware/base/status.h"

typedef enum { WAY_DIRECT = 0, WAY_DOWN = 1, WAY_HOLD = 2 } way_phase;

typedef struct {
    way_phase phase;
    uint32_t low_cum;             /* the amplitude of Gamma_low at the set point's frequency */
    uint32_t begun, held, rested; /* tick_count() at the way's start, the hold's, the last tick seen in the air */
    uint32_t hold_ticks, rest_ticks, max_ticks;
    /* the part's history (approach_poll) */
    const fw_coeffs *low_of;
    int32_t g2_low;    /* Gamma_low^2, Q16, for low_of */
    int32_t g2_bounce; /* the highest Gamma^2 the estimated part bounced at; 0: none since it rested below Gamma_low */
    uint32_t since_bounce_ms;
    uint32_t differs_ms; /* since the carried speed last differed from the table's */
} approach_data;

static approach_data A;

void approach_init(void)
{
    A = (approach_data){0};
    A.since_bounce_ms = APPROACH_MEMORY_MS;
    A.differs_ms = APPROACH_FLAG_HOLD_MS;
}

/* Gamma_low^2 (Q16) = (min(1, pi (1 - e) / (1 + e)) / 2)^2, e the set's. */
static int32_t gamma2_low(const fw_coeffs *c)
{
    if (A.low_of != c) {
        uint32_t e = c->restitution_q15 < 0 ? 0u : (uint32_t)c->restitution_q15;
        e = e > 32767u ? 32767u : e;
        uint32_t gb = (uint32_t)(205887ull * (32768u - e) / (32768u + e)); /* pi Q16 */
        uint32_t gl = (gb < 65536u ? gb : 65536u) / 2u;
        A.g2_low = (int32_t)((gl * gl) >> 16);
        A.low_of = c;
    }
    return A.g2_low;
}

/* The platform amplitude (0.01 um) of a throw number Gamma^2 (Q16) at f. */
static uint32_t amp_of_gamma2(const fw_coeffs *c, int32_t g2_q16, uint32_t f_cHz)
{
    transport_state t;
    transport_init(&t, c, f_cHz);
    if (t.kw_q24 <= 0) {
        return 0;
    }
    uint64_t a2 = ((uint64_t)(uint32_t)g2_q16 << 24) / (uint32_t)t.kw_q24; /* 2^-48 m^2 */
    t.amp2 = a2 > INT32_MAX ? INT32_MAX : (int32_t)a2;
    int32_t a = transport_amplitude_cum(&t);
    return a > 0 ? (uint32_t)a : 0u;
}

void approach_begin(const fw_coeffs *c, uint32_t f_cHz, uint32_t set_cum, uint32_t meas_cum, bool on)
{
    FW_ASSERT(c != 0);
    A.phase = WAY_DIRECT;
    bool undetermined = A.g2_bounce != 0;
    if (!on || !(A.since_bounce_ms < APPROACH_MEMORY_MS || undetermined || meas_cum > set_cum)) {
        return; /* from rest, or from below on a part that rests: straight there */
    }
    uint32_t low = amp_of_gamma2(c, gamma2_low(c), f_cHz);
    if (low == 0 || low >= set_cum) {
        return;
    }
    uint32_t per_ms = c->tick_hz / 1000u;
    A.low_cum = low;
    A.hold_ticks = APPROACH_HOLD_MS * per_ms;
    A.rest_ticks = APPROACH_REST_MS * per_ms;
    A.max_ticks = APPROACH_MAX_MS * per_ms;
    A.begun = tick_count();
    A.phase = WAY_DOWN;
}

void approach_cancel(void)
{
    A.phase = WAY_DIRECT;
}

uint32_t approach_target_cum(uint32_t set_cum, uint32_t meas_cum)
{
    uint32_t now = tick_count();
    if (A.phase == WAY_DOWN && meas_cum <= A.low_cum + A.low_cum / 8u) {
        A.phase = WAY_HOLD;
        A.held = now;
    }
    if (A.phase == WAY_HOLD && now - A.held >= A.hold_ticks && now - A.rested >= A.rest_ticks) {
        A.phase = WAY_DIRECT; /* rested below the bands: its past is gone */
        A.g2_bounce = 0;
    }
    if (A.phase != WAY_DIRECT && now - A.begun >= A.max_ticks) {
        A.phase = WAY_DIRECT; /* the part did not settle: climb anyway, the flag says what it does */
    }
    return A.phase == WAY_DIRECT ? set_cum : A.low_cum;
}

void approach_poll(void)
{
    tick_view v;
    tick_snapshot(&v);
    const transport_state *e = &v.est;
    bool on = v.state == SUP_RAMPING || v.state == SUP_RUNNING;
    bool bouncing = on && transport_bouncing(e);
    if (e->stage != TRANSPORT_STICK) {
        A.rested = v.ticks;
    }
    int32_t g2 = e->gamma2_q16;
    if (!on || g2 < gamma2_low(tick_coeffs())) {
        A.g2_bounce = 0; /* at rest, or below the bands: the part rests */
    }
    if (bouncing) {
        A.since_bounce_ms = 0;
        A.g2_bounce = g2 > A.g2_bounce ? g2 : A.g2_bounce;
    } else if (A.since_bounce_ms < APPROACH_MEMORY_MS) {
        A.since_bounce_ms++;
    }
    /* another motion: a bounce carrying a speed unlike the table's */
    int64_t d = (int64_t)e->vh_q8 - e->speed_table_q8;
    int64_t tol = (int64_t)e->speed_table_q8 * APPROACH_TOL_PCT / 100;
    int64_t tol_min = (int64_t)APPROACH_TOL_CMM_S * 10 * 256; /* um/s Q8 */
    tol = tol > tol_min ? tol : tol_min;
    if (bouncing && (d > tol || d < -tol)) {
        A.differs_ms = 0;
    } else if (A.differs_ms < APPROACH_FLAG_HOLD_MS) {
        A.differs_ms++;
    }
    /* undetermined: came down from a bounce higher up, the estimate on the table */
    bool undetermined = on && !bouncing && A.g2_bounce != 0 && (int64_t)g2 * 9 < (int64_t)A.g2_bounce * 8;
    bool flag = on && (A.differs_ms < APPROACH_FLAG_HOLD_MS || undetermined);
    if (flag != ((v.latched & SUP_FLAG_MULTI_MOTION) != 0)) {
        sup_set_flag(SUP_FLAG_MULTI_MOTION, flag);
    }
}
