/* transport.h - the part-transport estimator: from the observer's platform
 * motion, each tick, the throw number, the transport speed (mm/s), the
 * distance moved and the part's stage.
 *
 * The table. In steady sinusoidal motion the motion from rest has the
 * speed v = (g cot(alpha) / w) Phi(Gamma, e) (Gamma = w^2 A sin(alpha) /
 * g); the model tabulates Phi at build time. The amplitude comes from the
 * observer's displacement y and velocity ydot as A^2 = y^2 + (ydot / w)^2,
 * which is constant through a cycle for a sinusoid at the drive frequency
 * w and follows ramps and frequency changes without waiting for a cycle to
 * end; the table is indexed by Gamma^2, so no square root is needed.
 *
 * The part, event by event (transport_part_tick). A part that rests
 * forgets its past, so every motion that rests is the table's; but a part
 * that never rests keeps the horizontal velocity of its last separation
 * (no friction: the model's and the paper's impact leaves it unchanged),
 * and such a bounce can be stable where the table's motion is too
 * (model/follow.h; a part on the bouncy test plant, restitution 0.6, runs
 * at 25..33 mm/s at 250 Hz from 108 V, where the table says 0). Which one
 * the part keeps depends on its history, so the estimator follows one: the
 * model's three stages on the observer's platform motion, each tick:
 *   stick   until the platform accelerates down faster than g: then the
 *           part leaves with the platform's velocity, interpolated to the
 *           instant within the tick (the contact acceleration g + z''
 *           crossing zero, linear between the ticks);
 *   flight  ballistic, exact at the ticks (height over the launch point
 *           in Q4, vertical velocity in Q8: constant g, no integration
 *           error), the platform's height z = sin(alpha) y from the
 *           observer; horizontally it keeps its separation's velocity;
 *   impact  where the gap turns negative while the part closes on the
 *           platform: the instant within the tick from depth / closing
 *           speed (one CLZ and the best line for a reciprocal: 6.6 %
 *           of a tick at most), the relative
 *           velocity there reversed and scaled by e, the state carried to
 *           the tick; the part rests once its next rebound would last
 *           under two ticks (the tail left, 2 u / (G (1 - e)), is under
 *           2 / (1 - e) ticks: 125 us at e = 0.6, 40 kHz), on a platform
 *           that presses on it (g + z'' > 0).
 * The speed is the table's while the part rests (the motion from rest: the
 * table is exact for it, the start-up value, and the event model only
 * confirms which motion the part is on), and the horizontal velocity it
 * carries once it has been in the air for TRANSPORT_BOUNCE_CYCLES drive
 * cycles without resting (a bounce: exact, constant, whether above or
 * below the table's: a bounce caught on the way up carries less, and the
 * estimated part is caught where the part is once the observer follows the
 * ramp, docs/control.md, "the part estimator"). Motions that rest
 * after many cycles in the air carry nearly the table's speed either way
 * (they spend nearly the whole period bouncing at it). The result is
 * low-pass filtered (time constant 256 ticks, 6.4 ms at 40 kHz).
 *
 * Units of the part (transport_init sets the factors; tick_hz in
 * 20..50 kHz, codegen's range):
 *   LSB_Z = 4 LSB_Y = 2^-36 m: heights; z = (y * sin_alpha_q30) >> 32.
 *   Q8 LSB_Z per tick, per tick^2: velocities, accelerations (g per tick^2
 *   is 107 776 at 40 kHz: g to 1e-5).
 *   horizontal velocity: um/s Q8, the speed's unit. */
#ifndef FW_TRANSPORT_H
#define FW_TRANSPORT_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/tick/coeffs.h"

typedef enum { TRANSPORT_STICK = 0, TRANSPORT_FLIGHT = 1, TRANSPORT_IMPACT = 2 } transport_stage;

/* The part's bounds (its state stays within them by code: a part that
 * leaves them lands at once, TRANSPORT_STICK): its height over the launch
 * point within +-2^30 Q4 LSB_Z (0.98 mm; real flights are a few um, 70 um
 * at 300 V near the resonance, the platform's travel at 100 um of tip
 * amplitude 52 um) and its vertical
 * velocity within +-2^28 Q8 LSB_Z per tick (0.61 m/s at 40 kHz; the
 * platform's is below 0.15 m/s); the horizontal velocity it carries
 * within +-2^30 um/s Q8 (4.2 m/s), as the speed filter's input. */
#define TRANSPORT_RISE_MAX (1 << 30)
#define TRANSPORT_VEL_MAX  (1 << 28)
#define TRANSPORT_VH_MAX   (1 << 30)

/* Drive cycles begun in the air, without a rest, after which the part is
 * taken to be bouncing (its carried speed the estimate, not the table's). */
#define TRANSPORT_BOUNCE_CYCLES 3

/* 64 updates, every 4 ticks: 256 ticks (6.4 ms at 40 kHz) */
#define TRANSPORT_SPEED_FILTER_SHIFT 6

typedef struct {
    /* frequency-dependent factors (transport_set_frequency) */
    int32_t inv_u_q24;     /* f_ref / f, Q8.24, saturated at inv_u_max_q24 */
    int32_t inv_u_max_q24; /* the largest f_ref / f the speed's format holds (transport_init) */
    int32_t inv_w_q31;     /* 1 / w (s), Q0.31 */
    int32_t kw_q24;        /* Gamma^2 factor, Q8.24 */
    /* the part's factors (transport_init: tick_hz and alpha) */
    int32_t kg_q25;  /* LSB_A -> Q8 LSB_Z per tick^2: ((a << 7) * kg) >> 32 */
    int32_t g2_q8;   /* g, Q8 LSB_Z per tick^2 */
    int32_t kvz_q23; /* ydot (m/s * 2^21) -> vertical Q8 LSB_Z per tick: (((ydot << 7) * k) >> 32) << 2 */
    int32_t kvh_q16; /* ydot -> horizontal um/s Q8: (ydot * k) >> 16 */
    int32_t kah_q16; /* accel (LSB_A) -> horizontal um/s Q8 per tick: (a * k) >> 16 */
    /* outputs */
    int32_t amp2;           /* A^2, 2^-48 m^2 */
    int32_t gamma2_q16;     /* Gamma^2, Q16.16 */
    int32_t speed_q8;       /* um/s, Q8, filtered: the estimate */
    int32_t speed_table_q8; /* um/s, Q8, filtered: the table's, for the cross-check */
    int64_t distance_acc;   /* sum of the unfiltered estimate (Q8 um/s) over ticks (4 per update) */
    bool out_of_table;      /* Gamma beyond the table (clamped) */
    /* the part (transport_part_tick) */
    transport_stage stage;
    int32_t z_launch;    /* the platform's height at the last launch, LSB_Z */
    int32_t rise_q4;     /* the part's height over z_launch, Q4 LSB_Z */
    int32_t v_q8;        /* its vertical velocity, Q8 LSB_Z per tick */
    int32_t vh_q8;       /* its horizontal velocity since the last separation, um/s Q8 */
    int32_t k_prev;      /* the last tick's g + z'' (LSB_A): the separation's instant */
    uint32_t air_cycles; /* drive cycles begun since the last separation (saturates at 255) */
} transport_state;

/* The lowest frequency the factors are computed for (0.01 Hz): lower
 * ones (the configuration allows fmin_cHz = 100) are taken as this. */
#define TRANSPORT_F_MIN_CHZ 100u

/* INIT/BACKGROUND (divides; scans the Phi table once, FW_PHI_SIZE
 * entries, for inv_u_max_q24). f_cHz: the drive frequency now. */
void transport_init(transport_state *t, const fw_coeffs *c, uint32_t f_cHz);

/* BACKGROUND (divides), about once a millisecond: the factors that depend
 * on the drive frequency. During a ramp (at most a few hundred Hz/s) they
 * lag the frequency by under a millisecond, a relative error below 1e-3
 * in Gamma^2. Each is one word, written whole. After transport_init.
 * f_cHz: any value (below TRANSPORT_F_MIN_CHZ taken as it; Gamma's
 * factor taken at 1.125 f_ref above that, beyond any fmax_cHz);
 * c->f_ref_cHz in 8..2^30. */
void transport_set_frequency(transport_state *t, const fw_coeffs *c, uint32_t f_cHz);

/* TICK: the part, one tick on, from the observer's platform motion at
 * t_k: y (LSB_Y), ydot (m/s * 2^21), accel (LSB_A); new_cycle: a drive
 * cycle began this tick. Bounded: no loop; no division (the instants
 * within the tick by a reciprocal's Newton step). */
/* The invariants (Frama-C EVA; gcc ignores them): the part's state is
 * kept within its bounds by the code (TRANSPORT_RISE_MAX, _VEL_MAX,
 * _VH_MAX: a part beyond them lands); z_launch is a platform height,
 * |y sin(alpha) / 4| < 2^28; the inputs come from the observer, bounded
 * by observer_tick's invariant (ydot below 2^23: coeff_bounds.h's
 * COEFF_YDOT_ABS_MAX for any accepted set, accel below 2^29). */
/*@ requires -TRANSPORT_RISE_MAX <= t->rise_q4 <= TRANSPORT_RISE_MAX;
    requires -TRANSPORT_VEL_MAX <= t->v_q8 <= TRANSPORT_VEL_MAX;
    requires -TRANSPORT_VH_MAX <= t->vh_q8 <= TRANSPORT_VH_MAX;
    requires -268435456 <= t->z_launch <= 268435456;
    requires -536870912 <= t->k_prev <= 536870912;
    requires t->air_cycles <= 255;
    requires -1073741824 <= y <= 1073741824;
    requires -8388608 <= ydot <= 8388608;
    requires -536870912 <= accel <= 536870912;
*/
void transport_part_tick(transport_state *t, const fw_coeffs *c, int32_t y, int32_t ydot, int32_t accel,
                         bool new_cycle);

/* The part has been in the air TRANSPORT_BOUNCE_CYCLES drive cycles
 * without resting: it bounces, at its carried speed (any context: one
 * snapshot). */
static inline bool transport_bouncing(const transport_state *t)
{
    return t->stage != TRANSPORT_STICK && t->air_cycles >= TRANSPORT_BOUNCE_CYCLES;
}

/* TICK, every TRANSPORT_SPEED_EVERY-th tick, in two halves on
 * consecutive ticks (in turn with other slow work, control.c): the throw
 * number from the observer's displacement y (LSB_Y) and velocity ydot
 * (m/s * 2^21), then the speed and distance from it. */
#define TRANSPORT_SPEED_EVERY 4
void transport_gamma_tick(transport_state *t, int32_t y, int32_t ydot);
/*@ requires -1073741824 <= t->speed_q8 <= 1073741824;
    requires -1073741824 <= t->speed_table_q8 <= 1073741824;
    requires -TRANSPORT_VH_MAX <= t->vh_q8 <= TRANSPORT_VH_MAX;
*/
void transport_speed_tick(transport_state *t, const fw_coeffs *c);

/* BACKGROUND helpers (divide). */
int32_t transport_speed_cmm_s(const transport_state *t); /* 0.01 mm/s */
int32_t transport_distance_um(const transport_state *t, uint32_t tick_hz);
int32_t transport_amplitude_cum(const transport_state *t); /* 0.01 um */

#endif
