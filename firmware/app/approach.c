/* approach.c - see approach.h. BACKGROUND only (divides). Built for size
 * (cold), as the boards build the modules the tick never runs: a few
 * hundred instructions a millisecond at most. */
#include "firmware/app/approach.h"

#include "firmware/app/gate.h"
#include "firmware/app/supervisor.h"
#include "firmware/base/status.h"

typedef enum { WAY_DIRECT = 0, WAY_DOWN = 1, WAY_HOLD = 2 } way_phase;

/* Zero is the start-up state (nothing recent, no way in progress): the
 * counters count down to 0. */
typedef struct {
    way_phase phase;
    uint32_t low_cum;      /* the amplitude held at Gamma_low (the measured one when it got there) */
    uint32_t way_ms;       /* since the way began (approach_target_cum's calls: every ms) */
    uint32_t held_ms;      /* at Gamma_low */
    uint32_t rest_ms;      /* since the estimated part was last seen in the air (approach_poll) */
    int32_t g2_bounce;     /* the highest Gamma^2 (Q16) the estimated part bounced at; 0: none since it rested */
    uint32_t bounce_left;  /* ms left of APPROACH_MEMORY_MS since it last bounced */
    uint32_t differs_left; /* ms left of APPROACH_FLAG_HOLD_MS since its speed last differed from the table's */
} approach_data;

static approach_data A;

__attribute__((cold)) void approach_init(void)
{
    A = (approach_data){0};
}

__attribute__((cold)) void approach_begin(uint32_t set_cum, uint32_t meas_cum, bool way)
{
    A.phase = WAY_DIRECT;
    if (way && (A.bounce_left != 0 || A.g2_bounce != 0 || meas_cum > set_cum)) {
        A.way_ms = 0;
        A.phase = WAY_DOWN;
    }
}

__attribute__((cold)) void approach_cancel(void)
{
    A.phase = WAY_DIRECT;
}

__attribute__((cold)) uint32_t approach_target_cum(uint32_t set_cum)
{
    A.way_ms += A.way_ms < APPROACH_MAX_MS;
    A.held_ms += A.held_ms < APPROACH_HOLD_MS;
    if (A.phase == WAY_HOLD && A.held_ms >= APPROACH_HOLD_MS && A.rest_ms >= APPROACH_REST_MS) {
        A.phase = WAY_DIRECT; /* rested below the bounces: its past is gone */
        A.g2_bounce = 0;
    }
    if (A.way_ms >= APPROACH_MAX_MS) {
        A.phase = WAY_DIRECT; /* the part did not settle: climb anyway, the flag says what it does */
    }
    /* down: towards set_cum / 16 (Gamma below 0.5 for any set point of
     * the table, Gamma <= 8) at the slew limit, until Gamma_low */
    return A.phase == WAY_DIRECT ? set_cum : A.phase == WAY_DOWN ? set_cum / 16u : A.low_cum;
}

__attribute__((cold)) void approach_poll(void)
{
    tick_view v;
    tick_snapshot(&v);
    const transport_state *e = &v.est;
    bool on = v.state == SUP_RAMPING || v.state == SUP_RUNNING;
    bool bouncing = on && transport_bouncing(e);
    A.rest_ms = e->stage != TRANSPORT_STICK ? 0 : A.rest_ms + (A.rest_ms < APPROACH_REST_MS);
    int32_t g2 = e->gamma2_q16;
    if (A.phase == WAY_DOWN && g2 <= APPROACH_G2_REST) {
        /* held at the amplitude the observer has now (the lock-in's lags) */
        int32_t a = transport_amplitude_cum(e);
        A.low_cum = a > 0 ? (uint32_t)a : 1u;
        A.phase = WAY_HOLD;
        A.held_ms = 0;
    }
    if (!on || g2 < APPROACH_G2_REST) {
        A.g2_bounce = 0; /* at rest, or below the bounces: the part rests */
    }
    if (bouncing) {
        A.bounce_left = APPROACH_MEMORY_MS;
        A.g2_bounce = g2 > A.g2_bounce ? g2 : A.g2_bounce;
    } else if (A.bounce_left != 0) {
        A.bounce_left--;
    }
    /* another motion: a bounce carrying a speed unlike the table's (both
     * um/s Q8 within +-2^30: halved, the difference fits) */
    int32_t d = (e->vh_q8 >> 1) - (e->speed_table_q8 >> 1);
    int32_t tol = (e->speed_table_q8 >> (APPROACH_TOL_SHIFT + 1)) + APPROACH_TOL_CMM_S * 1280; /* Q8 um/s, halved */
    if (bouncing && (d > tol || d < -tol)) {
        A.differs_left = APPROACH_FLAG_HOLD_MS;
    } else if (A.differs_left != 0) {
        A.differs_left--;
    }
    /* undetermined: came down from a bounce higher up (by more than 1/8
     * of the present Gamma^2: below 8/9 of the bounce's), the estimate on the table */
    bool undetermined = on && !bouncing && A.g2_bounce > 0 && g2 < A.g2_bounce - A.g2_bounce / 9;
    /* the gates see another motion than the model's (gate.h) */
    bool flag = on && (A.differs_left != 0 || undetermined || gate_branch());
    sup_set_flag(SUP_FLAG_MULTI_MOTION, flag);
}
