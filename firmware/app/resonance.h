/* resonance.h - the tracked first resonance: where the feeder it is bolted
 * to resonates, from what the accelerometer's lock-in already measures.
 *
 * Mapping (derived for the dominant first mode). The beam's first mode is
 * m x'' + c x' + k x = b v, with Rayleigh damping C = a M + b K: in modal
 * terms 2 zeta w_n = a + b w_n^2, and with the model's a, b the stiffness
 * term dominates (a = 0.05/s against b w_n^2 ~ 260/s), so the modal damping
 * coefficient scales as w_n^2 whatever moved the resonance (mass or
 * stiffness). So D(f) = f_n^2 - f^2 + j q f_n^2 and
 *   tan(arg D) = q f_n^2 / (f_n^2 - f^2),   q = 2 pi b f  (the same q for
 *   model and feeder at the drive frequency f),
 * and the acceleration response H = -w^2 g / D (any gain g: the moment per
 * volt drops out, only the phase is used). Write s = f^2 / f0^2 (f0 the
 * model's first natural frequency, coeffs mode[0].w) and x = f1^2 / f0^2
 * (f1 the feeder's). The model's phase at f gives q = T0 (1 - s), the
 * measured phase T1 = q x / (x - s), so
 *   x = T1 s / (T1 - q),
 * with T = Di / Dr taken from the phasors (D ~ (-Re H, Im H) after the
 * digital delay is removed), so nothing is infinite at resonance:
 *   x = Di1 Dr0 s / (Di1 Dr0 - Di0 Dr1 (1 - s)).
 * The tracked resonance is the active set's FRF peak times sqrt(x) (the
 * peak is a fixed fraction of f_n for a given damping law).
 * The lock-in's phasor lags the true response by the firmware's own delay:
 * command to the bridge 1.5 ticks (one tick, then the zero-order hold's
 * half), the mean of four samples 1.5 ticks: 3 ticks, removed by rotating
 * both phasors (model table and measurement) by 2 pi f 3 / tick_hz.
 *
 * Error it allows: the single-mode assumption (the higher modes are
 * over-damped, at 2.7 and 9.5 kHz, and appear alike in model and
 * measurement: they cancel to first order), the rotation's Taylor series
 * (< 2e-4 rad up to 500 Hz at 20 kHz), the lock-in's ripple (0.3 %) and
 * 15-bit phasors (3e-5 rad): on host-sim's plants below 0.3 % at 250 Hz for
 * a feeder 15 % softer (tests/firmware/test_resonance.c prints it). A feeder
 * whose damping law differs from the model's (b off by a factor) is mapped
 * wrongly: the estimate is exact only for the model's damping; after
 * commissioning (a fitted set) it is.
 *
 * Valid (and used by the resonance guard) only after RESONANCE_VALID_MS
 * consecutive usable updates: the accelerometer on and healthy
 * (resonance_sensor_healthy), the outputs on, the measured
 * acceleration at least 2 m/s^2 (8 counts of the default sensor), the
 * frequency not ramping faster than 20 Hz/s, and a
 * plausible result (x in 1/4..9/4: f1 within 0.5..1.5 f0; a phase no
 * passive mode has, Im D <= 0, is refused). Filtered: 1/16 of
 * the error per ms update (16 ms time constant). Stays valid (the last
 * value) while the drive is off; forgotten when the sensor is switched
 * off (sensor_mode 0) or unhealthy (at its rail, sensor-fault; the guard
 * then keeps the last valid value if below the set's: resonance_guard_cHz).
 *
 * Who calls: resonance_poll from BACKGROUND (app_poll, every ms);
 * resonance_guard_cHz and resonance_get from BACKGROUND (the supervisor's
 * guard, the protocol). Nothing here runs in the tick. */
#ifndef FW_RESONANCE_H
#define FW_RESONANCE_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/app/supervisor.h"
#include "firmware/tick/tick.h"

#define RESONANCE_VALID_MS            100u
/* Updates pause while the frequency moves faster than this (20 Hz/s): the
 * beam (~10 ms) and the lock-in (~13 ms) lag the frequency, and the phase
 * measured would belong to where it was (at 200 Hz/s, 1.5 % low). */
#define RESONANCE_MAX_RAMP_CHZ_PER_MS 2u

typedef struct {
    uint32_t cHz;  /* tracked first resonance (FRF peak), 0.01 Hz; 0 = never measured */
    int64_t filt;  /* the filter's state, cHz << 16 */
    uint32_t good; /* consecutive usable updates, saturating at RESONANCE_VALID_MS */
    bool valid;
} resonance_state;

/* Pure: one estimate from a lock-in phasor (mr, mi: observer_state dm[1],
 * LSB_A << 5, real = against sin of the drive phase) at f_cHz with the
 * coefficient set c. Returns false (and *out untouched) if the phasor is
 * too weak (|M| below 2 m/s^2 of amplitude) or the result implausible. */
bool resonance_estimate(const fw_coeffs *c, int32_t mr, int32_t mi, uint32_t f_cHz, uint32_t *out_cHz);

/* BACKGROUND, every ms: takes the lock-in's phasor and the drive frequency
 * under the mask, updates the instance. */
void resonance_poll(void);

/* BACKGROUND: the accelerometer's samples can be trusted now: not at its
 * ADC rail, no SUP_FLAG_SENSOR_FAULT (the sensor check's plausibility, when
 * built with it). st: a status snapshot. */
bool resonance_sensor_healthy(const sup_status *st);

/* BACKGROUND: forget (sensor changed, another coefficient set), the held
 * value too. */
void resonance_reset(void);

/* BACKGROUND: a copy of the instance. */
void resonance_get(resonance_state *out);

/* BACKGROUND: the resonance the guard protects, cHz: the tracked one when
 * valid, else the active coefficient set's (tick_coeffs()->resonance_cHz),
 * or, if lower, the last valid tracked value before the sensor turned
 * unhealthy (held until resonance_reset: sensor_mode 0, a set switch,
 * reset): a sensor that fails near the resonance does not release the
 * guard to a set the feeder does not match. */
uint32_t resonance_guard_cHz(void);

/* The tracked resonance this far (1/1000) from the active set's: the
 * plant's stiffness changed (a gain error of the sensor leaves the phase,
 * and so the tracked resonance, alone); the tracker is within 0.5 % on a
 * commissioned feeder (tests/scenarios/closed-loop-280.scn). */
#define RESONANCE_PLANT_PERMILLE 15u

/* BACKGROUND: the tracked resonance if it is valid and
 * RESONANCE_PLANT_PERMILLE or more from the set's (the plant changed:
 * commission again), else 0. */
uint32_t resonance_plant_moved_cHz(void);

/* BACKGROUND (divides): the frequency at which the set's model responds as
 * the changed plant does at f_cHz: f * res_set / res_tracked once the plant
 * moved, else f. A stiffness change by s moves the resonance by sqrt(s),
 * and the tip acceleration per volt at f is then the set's at f / sqrt(s)
 * (x' = F / (s k - m w^2): the same force, the same mass; the damping
 * scales with the stiffness to first order): the tracked model. */
uint32_t resonance_model_freq_cHz(uint32_t f_cHz);

#endif
