/* sweep.h - the identification sweep (commissioning's first step): a stepped sine
 * from F0 to F1 at a low voltage; at each step the accelerometer's
 * response phasor against the drive, from the lock-in the observer already
 * runs (observer_state dm, du); the first resonance from the points.
 *
 * BACKGROUND only: sweep_start from the CAN handler, sweep_poll from
 * app_poll's 1 ms slot. Nothing runs in the tick: the sweep drives the
 * beam through the supervisor (sup_sweep_begin/step/end: its ramps,
 * states, faults, motion limit and command timeout) and reads the lock-in
 * the tick keeps anyway.
 *
 * Defaults (a request field of 0), from the active coefficients'
 * resonance R (fw_coeffs resonance_cHz, 330 Hz built in):
 *   F0 = 0.6 R, F1 = 1.4 R, step = R / 100, voltage 20 V (at most
 *   CFG_SWEEP_VMAX_DV), dwell 120 ms after the step's frequency ramp.
 * The dwell: after a step the beam's response settles with its slowest
 * time constant 1 / (zeta w) = 2 / (a + b w^2) (Rayleigh damping): 12 ms
 * for the built-in set at 330 Hz, 25 ms for a feeder with half the damping
 * at 260 Hz (the slowest the test plants have); the lock-in then follows
 * through two first-order stages of 2^shift updates of 4 ticks
 * (observer.h: 6.4 ms each above 227 Hz, 12.8 ms below). The lock-in's
 * output is averaged over the second half of the dwell (at most 40 ms:
 * its ripple at twice the drive frequency, up to 0.3 % of the phasor,
 * averages out; so does the sensor's noise). At 120 ms the window starts
 * 60 ms after the step, 2.4 of the slowest beam constant plus 5 lock-in
 * constants: the point then carries a few per cent of the previous
 * point's difference, which shifts the measured peak by a few per cent of
 * a step (< 0.05 % of R), not its value.
 * The step: 1 % of R is a fifth of the narrowest half-power width
 * (2 zeta R, zeta >= 0.028 on the plants) so three points span the peak.
 * The frequency ramp between points: step / CFG_SLEW_HZ_PER_S (16.5 ms at
 * 3.3 Hz and 200 Hz/s). Whole sweep at the defaults: 81 points x 136.5 ms
 * = 11.1 s, plus 20 ms up and 20 ms down: within 15 s.
 *
 * Conventions of the measured points:
 *   gain   |a| / |v|: the platform's acceleration amplitude along the beam
 *          normal (m/s^2) per volt of drive amplitude;
 *   phase  of the acceleration against the drive voltage, degrees in
 *          (-180, 180], corrected for the firmware's own delays (the
 *          command is applied 1.5 periods after the tick that computes it,
 *          the lock-in's input is the mean of 4 samples 1.5 periods before
 *          its reference: 3 periods, 360 f 3 / tick_hz degrees). The
 *          acceleration leads the displacement by 180 deg: far below the
 *          resonance the phase is near 180 (displacement in phase with the
 *          drive), it falls through +90 where the displacement crosses
 *          -90 (the undamped natural frequency) and towards 0 above.
 * The resonance reported is the peak of the displacement response
 * |a| / (w^2 |v|) (what the model's resonance is: the FRF peak; with
 * Rayleigh damping 1 / |H|^2 is exactly a quadratic in w^2 for one mode, so
 * a parabola in f^2 through the three points around the largest gives the
 * peak between them); the phase's -90 deg crossing of the displacement
 * (+90 of the acceleration), interpolated between the points beside it,
 * is reported beside it (CrossOffset: it lies above the peak by about
 * zeta^2 R). */
#ifndef FW_SWEEP_H
#define FW_SWEEP_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/app/supervisor.h"

enum {
    SWEEP_MAX_POINTS = 128,
    SWEEP_MIN_POINTS = 3,
    SWEEP_DEFAULT_V_DV = 200,
    SWEEP_DEFAULT_DWELL_MS = 120,
    SWEEP_AVG_MAX_MS = 40, /* the lock-in averaged over the dwell's second half, at most this */
    SWEEP_QUIET_MS = 150,  /* after the drive is off: the lock-in's phasors decay (4 stage
                                   lengths of 2 x 12.8 ms below 0.5 m/s^2 from a 20 V peak), then
                                   SweepResult; the sensor check waits as long (sensor_check.c) */
};

/* The request as SweepStart carries it (0: the default). */
typedef struct {
    uint16_t f0_cHz, f1_cHz; /* 0.01 Hz; F0 >= f_min, F0 < F1 */
    uint16_t step_cHz;       /* 0.01 Hz; 3..128 points from F0 to F1 */
    uint8_t dwell_4ms;       /* settling per point after its ramp, 4 ms (4..1020 ms) */
    uint8_t voltage_500mV;   /* 0.5 V, at most CFG_SWEEP_VMAX_DV */
} sweep_request;

/* SweepResult.Status */
enum { SWEEP_DONE = 0, SWEEP_NO_PEAK = 1, SWEEP_ABORTED = 2 };

/* SweepResult.Reason (SWEEP_ABORTED) */
enum {
    SWEEP_REASON_NONE = 0,
    SWEEP_REASON_STOP = 1,        /* Enable with Run = 0 */
    SWEEP_REASON_FAULT = 2,       /* a latched fault (Heartbeat Faults says which) */
    SWEEP_REASON_TIMEOUT = 3,     /* the command timeout: no keep-alive from the host */
    SWEEP_REASON_ACCEL_LIMIT = 4, /* the motion limit capped the drive or tripped (overtravel) */
    SWEEP_REASON_SENSOR = 5,      /* the accelerometer at its rail or implausible */
};

/* One measured point. */
typedef struct {
    uint16_t f_cHz;
    uint32_t gain_u;    /* 1e-6 m/s^2 per V */
    int16_t phase_cdeg; /* 0.01 deg, (-18000, 18000] */
} sweep_point;

typedef struct {
    uint8_t status;          /* SWEEP_DONE / NO_PEAK / ABORTED */
    uint8_t reason;          /* SWEEP_REASON_* */
    uint16_t resonance_cHz;  /* the displacement response's peak, 0.01 Hz (0: none) */
    uint16_t peak_gain_mg;   /* the acceleration gain at the peak's point, 0.001 m/s^2/V */
    uint8_t points;          /* points measured */
    int8_t cross_offset_dHz; /* the -90 deg crossing minus resonance, 0.1 Hz; -128: none */
} sweep_result;

/* INIT. */
void sweep_init(void);

/* BACKGROUND (the CAN handler). Validates and starts. Refused, nothing
 * changed: FW_OUT_OF_RANGE (a field: F0 below f_min, F0 >= F1,
 * points outside 3..128, voltage above CFG_SWEEP_VMAX_DV),
 * FW_NO_SENSOR (sensor_mode is not 1), FW_WRONG_STATE (a sweep
 * or the drive is running), FW_FAULT_ACTIVE (a fault, the sensor
 * fault flag (sensor_check.h) not cleared, or the outputs not supervised:
 * tick_supervising). While the sweep runs the sensor check judges the
 * rail and the noise only: the model comparison can not hold on a feeder
 * the model does not match (sensor_check.c). */
fw_status sweep_start(const sweep_request *req);

/* BACKGROUND, once per millisecond (app_poll): watches the drive (an
 * abort on Stop, fault, command timeout, motion limit, sensor), measures
 * each point once its dwell is over and sends it (SweepPoint), steps on,
 * and at the end ramps down and, SWEEP_QUIET_MS after the drive is IDLE
 * (or FAULT), sends SweepResult. Bounded: one point per call. */
void sweep_poll(void);

/* Any (BACKGROUND state): a sweep is running or ending. */
bool sweep_active(void);

/* BACKGROUND: the last result (status SWEEP_ABORTED, reason NONE, 0
 * points before any sweep ended) and the points of the last sweep. */
void sweep_last_result(sweep_result *r);
unsigned sweep_points(const sweep_point **p);

/* Pure, any: the resonance from n points (increasing frequency), as the
 * sweep computes it at its end (status SWEEP_DONE or SWEEP_NO_PEAK).
 * Exposed for the tests. */
void sweep_analyse(const sweep_point *p, unsigned n, sweep_result *r);

/* Pure, any: atan2(y, x) in 0.01 deg, (-18000, 18000] (CORDIC, 20
 * iterations; error < 0.01 deg). atan2(0, 0) = 0. */
int32_t sweep_atan2_cdeg(int64_t y, int64_t x);

#endif
