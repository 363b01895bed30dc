/* gate.h - the parts counted and timed at the light gates, and the part
 * estimator corrected by them.
 *
 * Events. Every debounced edge of the two part sensors (io.h: GATE1 at the
 * track's end, GATE2 upstream of it, gate_dist_dmm apart) reaches
 * gate_edge, in the 1 ms background (io_poll), with its time. A part's
 * passage is its leading edge (the sensor becomes blocked).
 *
 * Parts per minute: over the GATE1 passages of the last GATE_WINDOW_S
 * (30 s) seconds, at most the last GATE_RING (32): (n - 1) intervals over
 * the time from the first to the last of them (0 with fewer than two, or
 * none in the window).
 *
 * The measured speed. Each GATE2 passage is kept (time, and the model's
 * estimated distance then, uncorrected) in a queue of GATE_PENDING; each
 * GATE1 passage is paired with the one of them whose travel time is
 * closest to the expected one, T_exp:
 *   - with the pitch known (rate_pitch_dmm, else the pitch measured so
 *     far): T_exp = gap d / pitch, gap the interval to the previous GATE1
 *     passage (parts keep their spacing between the gates);
 *   - else the last accepted travel time; else d over the corrected
 *     estimate (the first part: the model's error decides then).
 * A pair is accepted only within +-min(T_exp / 5, gap / 2) of T_exp: a
 * wrong neighbour is one gap off. Older queued passages are dropped (a
 * part lost between the gates), a GATE1 passage with no partner is left
 * unpaired (a part added, or the parts that stood between the gates at the
 * start). A passage whose sensor stays blocked for more than 3/4 of the
 * gap (a queue standing over the gate: parts touching) is not used, nor
 * one with IO_EDGE_LOST.
 *
 * The correction. The ratio r = d / (the model's distance over the same
 * interval) is the effective transport factor; the factor k follows it
 * with time constant gate_tau_s (per accepted pair: k += (r - k) dt / tau,
 * dt the time since the last, at most tau), clamped to [1/B, B], B =
 * gate_bound_permille / 1000: the bound is the widest the commissioned
 * model allows, a parameter whose default 1.5 covers a part restitution
 * anywhere in 0..0.6 on a set of 0.3 (the speed at 150 V / 250 Hz runs
 * from 0.73 to 1.37 of the set's over that range). k is applied where the
 * estimate is read (gate_corrected: Status, the regulator's set point),
 * never in the tick. It is the parameter gate_corr (1/10000; written to
 * the configuration as it changes, so `save` stores it); a write of the
 * parameter from outside (SetParam, a restore) is taken as the new k; a
 * new coefficient set (another tick_coeffs()) resets it to 1.
 *
 * The gate's branch. When r lies beyond the bound (outside [1/B, B]) on
 * GATE_BRANCH_PAIRS consecutive accepted pairs that agree within 1/8, the
 * part is on another motion than the model's (a bounce): the reported
 * speed is the gate's (the last pairs' mean), k is not moved past the
 * bound, and gate_branch() is true (the multi-motion flag, approach.c).
 * It ends when a pair falls within the bound again, or no pair has been
 * accepted for the longer of 10 s and three travel times.
 *
 * Contexts: gate_init INIT; the rest BACKGROUND. */
#ifndef FW_GATE_H
#define FW_GATE_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/app/io.h"

enum {
    GATE_WINDOW_S = 30,
    GATE_RING = 32,
    GATE_PENDING = 16,
    GATE_BRANCH_PAIRS = 3,
};

typedef struct {
    uint32_t passages[2]; /* leading edges, GATE1 and GATE2, since init */
    uint32_t pairs;       /* accepted pairs */
    uint32_t rejected;    /* GATE1 passages not paired */
    uint32_t per_min_c;   /* parts per minute at GATE1, 0.01 */
    int32_t speed_cmm_s;  /* the gates' speed (last accepted pairs' mean), 0.01 mm/s; -1 none */
    uint32_t pitch_dmm;   /* the pitch in use, 0.1 mm (parameter or measured; 0 unknown) */
    uint32_t corr_e4;     /* k, 1/10000 */
    bool branch;          /* the gate's branch */
    bool measuring;       /* a pair accepted within the stale time */
} gate_status;

/* INIT, after cfg_init and io_init: k from the configuration; registers
 * gate_edge with io (io_set_consumer). */
void gate_init(void);

/* BACKGROUND (io_poll's consumer). */
void gate_edge(void *ctx, const io_edge *e);

/* BACKGROUND, every ms: the coefficient set's change, the stale branch,
 * the configuration's copy of k. */
void gate_poll(void);

/* BACKGROUND: the estimate read by users, 0.01 mm/s: the model's times k,
 * or in the gate's branch the gate's speed. */
int32_t gate_corrected(int32_t model_cmm_s);

/* BACKGROUND: the model speed (uncorrected) that means a true speed
 * (0.01 mm/s): v / k. */
uint32_t gate_model_speed(uint32_t true_cmm_s);

bool gate_branch(void);

/* BACKGROUND: gate_status' measuring and pitch_dmm, without the rest. */
bool gate_measuring(void);
/* BACKGROUND: the pairs accepted so far (wraps). */
uint32_t gate_pairs(void);
uint32_t gate_pitch_dmm(void);

/* BACKGROUND: the time of the latest GATE1 passage (hal_time_us) and the
 * count so far (the feed-rate loop's measure). */
uint32_t gate_count(uint32_t *last_us);

void gate_get(gate_status *s);

#endif
