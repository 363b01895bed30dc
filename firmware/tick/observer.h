/* observer.h - the beam observer: the model's modes (up to FW_MAX_MODES),
 * decoupled, discretized exactly (zero-order hold: the bridge output is
 * constant over a PWM period) at the tick rate, run in fixed point
 * (coeffs.h: states p_r, q_r in LSB_Y, update matrices Q1.31), driven by the
 * applied voltage.
 *
 * With the accelerometer configured, its samples correct the observer two
 * ways:
 *  - the model's steady-state Kalman gains (from the model tool) pull the
 *    states towards each sample: transients, disturbances;
 *  - a complex input gain kappa makes the model's response at the drive
 *    frequency equal to the measured one. Constant gains alone can not do
 *    that: with a model whose stiffness is a few per cent off, they only
 *    trade the error between displacement and acceleration. A lock-in
 *    (synchronous demodulation of the measured acceleration and of the
 *    commanded voltage with the drive phase, two first-order low-passes
 *    updated every fourth tick, longer at lower drive frequencies) gives
 *    the measured response; the model's own steady response H(f),
 *    tabulated by the model tool, gives what it would predict; kappa follows their ratio (BACKGROUND, observer_adapt). The
 *    observer is driven by kappa_r u + kappa_i u_quadrature, so at the
 *    fixed point its innovation is zero and the two corrections do not
 *    fight.
 *
 * Timing (hal_tick.h): the voltage commanded in tick k is applied over
 * [t_(k+1), t_(k+2)]; the accelerometer sample of tick k is taken at t_k,
 * just before that period's voltage steps. So tick k corrects the estimate
 * of x(t_k) with the sample, outputs it, and predicts x(t_(k+1)) with the
 * voltage applied over [t_k, t_(k+1)] (commanded in tick k-1).
 *
 * Error: coefficient rounding (2^-31) moves the modes' frequency and
 * damping by < 1e-8 relative; the update truncates three high words per
 * state and tick (about -3 LSB_Y), through the slowest mode (time
 * constant ~310 ticks) a constant offset of about 3 nm: 2e-4 of a 16 um
 * amplitude, and no change of the amplitude itself. */
#ifndef FW_OBSERVER_H
#define FW_OBSERVER_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/tick/coeffs.h"
#include "firmware/tick/drive.h"

/* The lock-in's low-pass stages: 2^shift updates (every 4 ticks) each,
 * the shift chosen by observer_adapt for the drive frequency so that the
 * demodulation's ripple at twice the drive frequency, after both stages,
 * stays below 0.3 % of the phasor: a corner at most 0.11 f, i.e.
 * 2^shift >= tick_hz / (2.76 f). At 40 kHz: 64 (6.4 ms) from 227 Hz,
 * 128 from 114 Hz, 256 (25.6 ms) below; longer stages also average the
 * sensor's noise over more samples where the acceleration is weakest. */
#define OBSERVER_DEMOD_SHIFT_MIN 6
#define OBSERVER_DEMOD_SHIFT_MAX 9

typedef struct {
    int32_t x[FW_MAX_MODES][2]; /* (p, q) per mode: x(t_(k+1)) as predicted at the end of tick k */
    int32_t cx;                 /* C x of that prediction, LSB_A (the next tick's
                               predicted acceleration before its D u term) */
    int32_t u_now;              /* applied over [t_k, t_(k+1)], kappa applied, 2^-FW_U_SHIFT mV */
    int32_t u_prev;             /* applied over [t_(k-1), t_k], the same */
    /* outputs at t_k */
    int32_t y;          /* tip displacement along the beam normal, LSB_Y */
    int32_t ydot;       /* tip velocity, m/s * 2^21 */
    int32_t accel;      /* tip acceleration just after t_k, LSB_A */
    int32_t innovation; /* measured - predicted acceleration, LSB_A: the residual
                               (computed from meas even when it does not correct the
                               states, so the sensor can be checked while excluded) */
    int32_t e_mask;     /* -1: a measurement corrects the states; 0: the sensor is
                               excluded (BACKGROUND, sensor_check.c: one AND in the tick) */
    /* input gain kappa (Q2.30), set by observer_adapt */
    int32_t kappa_r, kappa_i;
    /* lock-in: measured acceleration (LSB_A) against sin/cos of the drive
     * phase, two low-pass stages; the commanded amplitude (mV * 128, i.e.
     * half the amplitude in mV * 256, as the demodulation halves) through
     * the same two stages; both with 5 more fraction bits (observer.c) */
    int32_t dm[2][2]; /* [stage][sin, cos] */
    int32_t du[2];
    int32_t demod_shift; /* OBSERVER_DEMOD_SHIFT_MIN..MAX (observer_adapt) */
} observer_state;

void observer_reset(observer_state *o);

/* TICK. d: the drive, after its tick (its command for the next period,
 * zero if on is false: the bridge is off). meas: the measured
 * acceleration at t_k (LSB_A): always gives the residual (innovation);
 * corrects the states only if have_meas and e_mask is set. */
/* The state invariant (Frama-C EVA, tests/analysis/eva-alarms.txt; gcc
 * ignores it): the modes' states below 2^28 LSB_Y (1 mm; the worst case
 * reached, 300 V near the resonance guard, is 2.6e7 < 2^25: test_bounds.c
 * in tests/firmware/), the predicted
 * acceleration cx below 2^26 LSB_A (16 400 m/s^2), the applied inputs
 * below 2^23 (|u| < 2^22 above), the measurement below 2^25 LSB_A
 * (config_params.h's least sensor gain). An interval domain can not prove
 * the induction step of a stable linear recursion (EVA widens it): the
 * call site's precondition alarm is that step, backed by the modes'
 * stability and the run-time check of test_bounds.c. */
/*@
    requires -268435456 <= o->x[0][0] <= 268435456;
    requires -268435456 <= o->x[0][1] <= 268435456;
    requires -268435456 <= o->x[1][0] <= 268435456;
    requires -268435456 <= o->x[1][1] <= 268435456;
    requires -268435456 <= o->x[2][0] <= 268435456;
    requires -268435456 <= o->x[2][1] <= 268435456;
    requires -268435456 <= o->x[3][0] <= 268435456;
    requires -268435456 <= o->x[3][1] <= 268435456;
    requires -67108864 <= o->cx <= 67108864;
    requires -8388608 <= o->u_now <= 8388608;
    requires -8388608 <= o->u_prev <= 8388608;
    requires -33554432 <= meas <= 33554432;
*/
void observer_tick(observer_state *o, const fw_coeffs *c, const drive_state *d, bool on, bool have_meas, int32_t meas);

/* TICK, every OBSERVER_LOCKIN_EVERY-th tick (the lock-in's low-passes are
 * scaled for that rate; control.c runs it in turn with other slow work):
 * feeds the sum of the last four measurements (LSB_A; the response table
 * is for their mean, coeffs.h) and this tick's command to the lock-in.
 * Every sample counts: the sensor's noise averages over all of them. */
#define OBSERVER_LOCKIN_EVERY 4
/* The invariant (EVA): the sum of four measurements below 2^27, the
 * drive's amplitude below 2^29 - 2^26 (drive_tick; 458 V), the stages
 * within the hull of their inputs (first-order low-passes): the
 * measurement's below 2^29 (|meas_sum * 8 * sin| >> 32), the command's
 * (4 amp) below 2^31 - 2^27. */
/*@ requires -134217728 <= meas_sum <= 134217728;
    requires 0 <= d->amp <= 469762048;
    requires -536870912 <= o->dm[0][0] <= 536870912;
    requires -536870912 <= o->dm[0][1] <= 536870912;
    requires 0 <= o->du[0] <= 2013265920;
    requires OBSERVER_DEMOD_SHIFT_MIN <= o->demod_shift <= OBSERVER_DEMOD_SHIFT_MAX;
*/
void observer_lockin(observer_state *o, const drive_state *d, bool on, int32_t meas_sum);

/* TICK, every OBSERVER_LOCKIN_EVERY-th tick, on another tick than
 * observer_lockin (the tick's slow work is spread over its slots): the
 * lock-in's second stages. */
/*@ requires -536870912 <= o->dm[0][0] <= 536870912;
    requires -536870912 <= o->dm[0][1] <= 536870912;
    requires 0 <= o->du[0] <= 2013265920;
    requires -536870912 <= o->dm[1][0] <= 536870912;
    requires -536870912 <= o->dm[1][1] <= 536870912;
    requires 0 <= o->du[1] <= 2013265920;
    requires OBSERVER_DEMOD_SHIFT_MIN <= o->demod_shift <= OBSERVER_DEMOD_SHIFT_MAX;
*/
void observer_lockin_out(observer_state *o);

/* BACKGROUND (divides): the set's tabulated steady response H(f) at f_cHz,
 * interpolated, Q16.16 LSB_A per mV (real, imaginary; fw_coeffs resp; the
 * table's last interval beyond its end). The model's own, kappa not
 * applied: what the closed loop's envelope (regulator.h) is centred on. */
void observer_response_at(const fw_coeffs *c, uint32_t f_cHz, int64_t *hr, int64_t *hi);

/* The lock-in's measured response against the model's own, H(f) u. */
typedef struct {
    bool valid;     /* the predicted acceleration is at least 0.5 m/s^2 */
    int32_t kr, ki; /* measured / predicted, Q2.30, each clamped to +-2 */
} observer_ratio;

/* BACKGROUND (divides; a few hundred instructions), about once a
 * millisecond while the sensor is on, with the drive frequency f_cHz:
 * computes the ratio measured / H(f) u into *r and, if move_kappa, moves
 * kappa an eighth of the way to it (a smoothing filter, not a loop: the
 * lock-in values do not depend on kappa). Holds kappa while the predicted
 * acceleration is below 0.5 m/s^2 (the ratio would be noise). A ratio
 * outside 0.5..1.4 in magnitude clamps kappa's target to that range
 * (sensor_check.h flags beyond +-30 % long before). */
void observer_adapt(observer_state *o, const fw_coeffs *c, uint32_t f_cHz, bool move_kappa, observer_ratio *r);

/* BACKGROUND, under the caller's mask or with the sensor excluded: kappa
 * back to the model's own (1). */
void observer_reset_kappa(observer_state *o);

#endif
