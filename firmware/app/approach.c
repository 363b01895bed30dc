/* approach.c - see approach.h. BACKGROUND only (divides). Built for size
 * (cold), as the boards build the modules the tick never runs: a few
 * hundred instructions a millisecond at most. */
#include "firmware/app/approach.h"

#include <stddef.h>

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
    int32_t g2_low;        /* the way's Gamma^2 (Q16): below the lowest band, else APPROACH_G2_REST */
    bool rested;           /* the estimated part rested while held (a low point above lift-off) */
    bool unsure;           /* a set point inside a band, reached from above or after a bounce */
    bool came_down;        /* out of a bounce higher up (approach_poll: the table's speed reported) */
    uint32_t pairs_at;     /* the gates' pair count when it came down */
} approach_data;

static approach_data A;

/* the running set's bands (approach_use_bands), or NULL: none */
static const fw_bands *B;

__attribute__((cold)) void approach_use_bands(const fw_bands *bands)
{
    B = bands != NULL && bands->n_steps != 0 ? bands : NULL;
}

/* ---- the commissioning's bands (coeffs.h fw_bands) ---- */

/* The bands of the step nearest f_cHz, or NULL (a set without bands). */
__attribute__((cold)) static const fw_band *bands_at(uint32_t f_cHz)
{
    const fw_bands *b = B;
    if (!b) {
        return NULL;
    }
    uint32_t k = 0;
    if (b->f_step_cHz > 0 && f_cHz > (uint32_t)b->f_first_cHz) {
        k = (f_cHz - (uint32_t)b->f_first_cHz + (uint32_t)b->f_step_cHz / 2u) / (uint32_t)b->f_step_cHz;
    }
    return b->band[k < b->n_steps ? k : b->n_steps - 1u];
}

/* true if [lo, hi] (Gamma^2 Q16) meets a band of bd */
__attribute__((cold)) static bool meets_band(const fw_band *bd, int32_t lo, int32_t hi)
{
    for (unsigned j = 0; bd && j < FW_BAND_SLOTS && bd[j].kind != FW_BAND_NONE; j++) {
        if (lo < bd[j].hi_g2_q16 && hi >= bd[j].lo_g2_q16) {
            return true;
        }
    }
    return false;
}

/* Gamma^2 (Q16) of a platform amplitude (0.01 um) at f_cHz: A^2 in
 * 2^-48 m^2 = cum^2 2^48 / 10^16 (7555786 / 2^28, within 1e-7), times
 * the frequency's kw (transport.h) */
__attribute__((cold)) static int32_t g2_of_cum(uint32_t cum, uint32_t f_cHz)
{
    transport_state t;
    transport_init(&t, tick_coeffs(), f_cHz);
    uint64_t a = cum < 0xFFFFFu ? cum : 0xFFFFFu;
    uint64_t a2 = (a * a * 7555786u) >> 28;
    a2 = a2 < 0xFFFFFFFFu ? a2 : 0xFFFFFFFFu;
    uint64_t g2 = (a2 * (uint32_t)(t.kw_q24 > 0 ? t.kw_q24 : 0)) >> 24;
    return g2 < INT32_MAX ? (int32_t)g2 : INT32_MAX;
}

/* A new set point at set_g2 (Gamma^2 Q16) and f_cHz: up at once if it
 * lies in a band and the part may carry another motion (it comes from
 * above, or bounced since it last rested below the bands); true if the
 * path from the present point meets a band from above or after a bounce
 * (the way down is needed). Without bands: false, nothing changed. */
__attribute__((cold)) static bool set_point(int32_t set_g2, uint32_t f_cHz, bool *known)
{
    const fw_band *bd = bands_at(f_cHz);
    *known = bd != NULL;
    if (!bd) {
        return false;
    }
    tick_view v;
    tick_snapshot(&v);
    int32_t now = v.est.gamma2_q16;
    bool history = A.bounce_left != 0 || A.g2_bounce != 0;
    bool above = set_g2 < now;
    A.unsure = (above || history) && meets_band(bd, set_g2, set_g2);
    A.g2_low = bd[0].lo_g2_q16 - bd[0].lo_g2_q16 / 8; /* sorted: the lowest band's, less 1/8 */
    return (above || history) && meets_band(bd, above ? set_g2 : now, above ? now : set_g2);
}

__attribute__((cold)) void approach_init(void)
{
    A = (approach_data){0};
}

__attribute__((cold)) void approach_begin(uint32_t set_cum, uint32_t meas_cum, uint32_t f_cHz, bool way)
{
    A.phase = WAY_DIRECT;
    A.g2_low = APPROACH_G2_REST;
    bool known = false;
    bool cross = way && set_point(g2_of_cum(set_cum, f_cHz), f_cHz, &known);
    /* without bands: down on every way from above or after a bounce */
    if (known ? cross : way && (A.bounce_left != 0 || A.g2_bounce != 0 || meas_cum > set_cum)) {
        A.way_ms = 0;
        A.phase = WAY_DOWN;
    }
}

__attribute__((cold)) void approach_set_drive(uint32_t v_dV, uint32_t f_cHz)
{
    A.phase = WAY_DIRECT;
    sup_status st;
    sup_get_status(&st);
    tick_view v;
    tick_snapshot(&v);
    uint32_t f_now = drive_freq_of(v.inc, tick_coeffs()->tick_hz);
    if ((st.state != SUP_RAMPING && st.state != SUP_RUNNING) || st.voltage_dV == 0 || f_now == 0) {
        A.unsure = false;
        return;
    }
    /* the set point's Gamma^2 from the present one: the amplitude goes
     * with the voltage, Gamma^2 with A^2 f^4 (the response's change with
     * f neglected: a few % over a step; the live point decides once there) */
    /* SetDrive accepted: f_cHz <= 50000 < 2^16 and v_dV <= 3000 (fmax_cHz's
     * and vmax_dV's bounds, config_params.h), so both Q16 quotients are
     * 32-bit divisions; q <= 4, r <= 16 (Q16: 2^18, 2^20), q^2 <= 2^20,
     * q^4 and r^2 <= 2^24 */
    uint32_t q = (f_cHz << 16) / f_now, r = (v_dV << 16) / st.voltage_dV;
    q = q < (4u << 16) ? q : (4u << 16);
    r = r < (16u << 16) ? r : (16u << 16);
    uint32_t q2 = (uint32_t)(((uint64_t)q * q) >> 16);
    uint32_t q4 = (uint32_t)(((uint64_t)q2 * q2) >> 16), r2 = (uint32_t)(((uint64_t)r * r) >> 16);
    uint64_t g2 = ((((uint64_t)(uint32_t)(v.est.gamma2_q16 > 0 ? v.est.gamma2_q16 : 0) * r2) >> 16) * q4) >> 16;
    bool known;
    (void)set_point(g2 < INT32_MAX ? (int32_t)g2 : INT32_MAX, f_cHz, &known);
}

__attribute__((cold)) void approach_cancel(void)
{
    A.phase = WAY_DIRECT;
}

__attribute__((cold)) uint32_t approach_target_cum(uint32_t set_cum)
{
    A.way_ms += A.way_ms < APPROACH_MAX_MS;
    A.held_ms += A.held_ms < APPROACH_HOLD_MS;
    /* rested below the bounces: its past is gone (above lift-off, the
     * lowest band's floor: a rest once a cycle is rest enough) */
    bool rested = A.rest_ms >= APPROACH_REST_MS || (A.g2_low > 65536 && A.rested);
    if (A.phase == WAY_HOLD && A.held_ms >= APPROACH_HOLD_MS && rested) {
        A.phase = WAY_DIRECT;
        A.g2_bounce = 0;
        A.unsure = false;
    }
    if (A.way_ms >= APPROACH_MAX_MS) {
        A.phase = WAY_DIRECT; /* the part did not settle: climb anyway, the flag says what it does */
    }
    /* down: towards set_cum / 16 (Gamma below 0.5 for any set point of
     * the table, Gamma <= 8) at the slew limit, until Gamma_low */
    return A.phase == WAY_DIRECT ? set_cum : A.phase == WAY_DOWN ? set_cum / 16u : A.low_cum;
}

/* A memory of ms milliseconds: restarted while now, else counted down to 0. */
__attribute__((cold)) static uint32_t countdown(uint32_t left, bool now, uint32_t ms)
{
    return now ? ms : left - (left != 0);
}

/* came_down: out of a bounce higher up. Only a pair timed since then
 * judges the estimate: one from before timed the motion the part left (the
 * gates count as measuring for 3 travel times after their last pair). */
static void report_likelier(bool came_down)
{
    if (came_down && !A.came_down) {
        A.pairs_at = gate_pairs();
    }
    A.came_down = came_down;
    sup_report_table(came_down && !(gate_measuring() && gate_pairs() != A.pairs_at));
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
    const fw_band *bd = bands_at(drive_freq_of(v.inc, tick_coeffs()->tick_hz));
    /* below every band (or, without bands, Gamma 0.5) the motion is one */
    int32_t floor_g2 = bd ? bd[0].lo_g2_q16 : APPROACH_G2_REST;
    if (A.phase == WAY_DOWN && g2 <= (A.g2_low > 0 ? A.g2_low : APPROACH_G2_REST)) {
        /* held at the amplitude the observer has now (the lock-in's lags) */
        int32_t a = transport_amplitude_cum(e);
        A.low_cum = a > 0 ? (uint32_t)a : 1u;
        A.phase = WAY_HOLD;
        A.held_ms = 0;
        A.rested = false;
    }
    A.rested = A.rested || (A.phase == WAY_HOLD && e->stage == TRANSPORT_STICK);
    if (!on || g2 < floor_g2) {
        A.g2_bounce = 0; /* at rest, or below the bounces: the part rests */
        A.unsure = false;
    }
    A.bounce_left = countdown(A.bounce_left, bouncing, APPROACH_MEMORY_MS);
    if (bouncing) {
        A.g2_bounce = g2 > A.g2_bounce ? g2 : A.g2_bounce;
    }
    /* another motion: a bounce carrying a speed unlike the table's (both
     * um/s Q8 within +-2^30: halved, the difference fits) */
    int32_t d = (e->vh_q8 >> 1) - (e->speed_table_q8 >> 1);
    int32_t tol = (e->speed_table_q8 >> (APPROACH_TOL_SHIFT + 1)) + APPROACH_TOL_CMM_S * 1280; /* Q8 um/s, halved */
    A.differs_left = countdown(A.differs_left, bouncing && (d > tol || d < -tol), APPROACH_FLAG_HOLD_MS);
    /* undetermined: came down from a bounce higher up (by more than 1/8
     * of the present Gamma^2: below 8/9 of the bounce's), the estimate on the table */
    bool undetermined = on && !bouncing && A.g2_bounce > 0 && g2 < A.g2_bounce - A.g2_bounce / 9;
    /* with bands: only inside one (elsewhere the motion is one), and a set
     * point inside one at once (set_point); the gates seeing another motion
     * than the model's (gate.h) anywhere */
    bool inside = bd == NULL || meets_band(bd, g2, g2);
    bool flag = on && (A.differs_left != 0 || (undetermined && inside) || A.unsure || gate_branch());
    sup_set_flag(SUP_FLAG_MULTI_MOTION, flag);
    /* came down out of a bounce higher up, the estimated part bouncing or
     * not: the table's (the likelier motion) is reported, until a pair
     * timed since then judges the estimate (gate.h) */
    report_likelier(on && inside && A.g2_bounce - A.g2_bounce / 9 > g2);
}
