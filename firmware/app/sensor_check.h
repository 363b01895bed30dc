/* sensor_check.h - the accelerometer's plausibility and DC offset.
 *
 * A dead accelerometer must not be believed: with the drive running, the
 * lock-in's measured response (observer.h) is compared with the model's
 * own, H(f) u. The model and the tracked kappa explain a few per cent
 * (kappa follows a plant whose stiffness is off); a sensor whose response
 * is far outside that is wrong:
 *   flat or stuck (a constant reading: no response at the drive frequency),
 *   far too small or large (|measured / model| outside 0.7..1.3: a gain
 *     error beyond +-30 %),
 *   wrong sign (the ratio's real part negative: ~180 degrees off),
 *   at the ADC's rail,
 *   noise far above its configured level (CFG_SENSOR_NOISE): the residual
 *     measured - predicted, second-differenced at 10 kHz (which removes the
 *     drive-frequency part the model leaves: (2 pi f 4 / tick_hz)^2, 3.6 %
 *     at 300 Hz), its mean magnitude (low-passed over 64 ms) above
 *     SENSOR_NOISE_FACTOR times what the configured noise gives (a noise
 *     of 10 x the configured one is flagged in about 70 ms).
 * Any of these for SENSOR_BAD_MS raises SUP_FLAG_SENSOR_FAULT (about 30 ms
 * at 250 Hz: the lock-in's two stages of 6.4 ms, then the debounce), and
 * the observer runs on the model alone (as with sensor_mode 0; kappa back
 * to 1). The lock-in keeps demodulating the raw measurement, so the check
 * goes on while the sensor is excluded. A clear (sup_clear_faults) is
 * accepted only once the sensor has looked right for SENSOR_GOOD_MS with
 * the drive running; otherwise the flag is raised again at the next poll
 * (1 ms). Changing sensor_mode resets kappa and the check.
 *
 * Gain errors can only be told from the model's own error by another
 * measurement of the beam's motion. The bridge current is C dV/dt plus the
 * piezo's motional current theta * velocity; at 150 V / 250 Hz the
 * capacitive part of the two beams (2 x 10 nF) is 4.7 mA peak, about six
 * counts of the reference board's 0.81 mA current scale (board_analog.h),
 * and the motional part a fraction of that, below a count, in the supply
 * current of a bridge switching at 40 kHz: the current ADC, scaled for the
 * over-current trip, can not resolve the beam's motion, so no cross-check
 * is made with it.
 *
 * DC offset: the accelerometer's zero drifts (+-100 m/s^2 at most). A DC
 * error in the measurement moves the observer's displacement by about
 * a / omega_1^2 (0.25 um per m/s^2), so the zero is tracked: a second-order
 * (proportional 1/32 + integral 1/2048 per ms: about 3.5 Hz, damping 0.7)
 * loop in BACKGROUND on the mean residual, sampled on every main-loop pass
 * (well below the lowest drive frequency, 60 Hz, where the residual has
 * almost nothing anyway: kappa makes the model match), zero steady error
 * for a ramp of the offset. The tracked offset is folded into the zero the
 * tick subtracts (0.01 count), so the tick pays nothing for it; a stalled
 * main loop only pauses it.
 *
 * The measurement itself, the lock-in's input and the noise measure's sum
 * run in the tick (firmware/tick/sensor_fe.h); this module judges them,
 * BACKGROUND only, and hands its verdicts to the tick through tick.h
 * (tick_sensor_trust, tick_sensor_drift, tick_adapt_kappa). */
#ifndef FW_SENSOR_CHECK_H
#define FW_SENSOR_CHECK_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/fixed.h"

#define SENSOR_BAD_MS       20u  /* implausible this long (ms): sensor-fault */
#define SENSOR_GOOD_MS      200u /* plausible this long, drive running: a clear is accepted */
#define SENSOR_NOISE_FACTOR 4    /* noise above 4x the configured level is a fault */
/* |measured / model| accepted, squared, Q30: 0.7^2 .. 1.3^2 */
#define SENSOR_RATIO2_MIN   ((int64_t)(0.49 * (1 << 30)))
#define SENSOR_RATIO2_MAX   ((int64_t)(1.69 * (1 << 30)))

/* Why the last fault was raised (for tests and diagnostics). */
typedef enum {
    SENSOR_OK = 0,
    SENSOR_BAD_RAIL = 1,
    SENSOR_BAD_NOISE = 2,
    SENSOR_BAD_GAIN = 3, /* too small (flat, stuck) or too large */
    SENSOR_BAD_SIGN = 4,
} sensor_reason;

typedef struct {
    int32_t dc_q4;   /* the tracked DC error of the measurement, LSB_A * 16 */
    int64_t dc_int;  /* its integral path: sum of the per-ms mean residuals, LSB_A */
    int64_t res_sum; /* residual samples since the last poll (sensor_check_sample) */
    uint32_t res_n;
    int32_t cc_per_q4;   /* 0.01 count per LSB_A * 16, Q32 (fx_mulhi) */
    int32_t noise;       /* mean |second difference|, low-passed (64 ms), LSB_A */
    uint64_t noise_q6;   /* its filter's state, LSB_A / 64 */
    int32_t noise_limit; /* noise above this (LSB_A) is a fault */
    uint32_t noise_acc_last, noise_ticks_last;
    bool was_on;
    bool faulted;
    uint32_t bad_ms, good_ms;
    sensor_reason reason, last_reason;
    int32_t ratio_r, ratio_i; /* the last valid measured / model ratio, Q2.30 */
} sensor_check_state;

/* INIT: nothing judged yet (the sensor's scale comes with the first poll). */
void sensor_check_init(void);

/* BACKGROUND, on every main-loop pass (app_poll): one sample of the
 * observer's residual (tick_residual) for the zero tracker. The passes are
 * not locked to the drive, so their mean is the residual's DC. Residuals
 * stay below 2^26 (|meas| < 2^25, config_params.h): the int64 sums do not
 * overflow; the tracker saturates at +-2^30. */
void sensor_check_sample(void);

/* BACKGROUND, once a millisecond (app_poll), with the drive frequency:
 * runs observer_adapt (tick_adapt_kappa: kappa moves only while the sensor
 * is trusted and the drive is at its setpoint, RUNNING: the lock-in's
 * ratio is against the model's STEADY response H(f) u, which a ramp's
 * measured phasor lags, the model's own transient having the lag already:
 * adapted during a start at the slew limit, kappa pulled the observer 2 %
 * off the 300 Hz test plant's motion, enough to put the estimated part on
 * another bounce than the part's), the checks above, raises or re-raises
 * SUP_FLAG_SENSOR_FAULT, and tells the tick whether to use the sensor.
 * model_hold: the model comparison waits (an identification sweep runs or
 * ends, sweep_active(): the rail and the noise are judged alone).
 * model_f_cHz: where the set's model responds as the plant does now
 * (resonance_model_freq_cHz: f_cHz, or the tracked model's once the
 * plant's resonance moved): the gain is judged against that response. A
 * sensor-fault raised for its gain (SENSOR_BAD_GAIN) on a plant that has
 * since moved is withdrawn once the tracked model explains the sensor for
 * SENSOR_GOOD_MS: the plant changed, not the sensor. */
void sensor_check_poll(uint32_t f_cHz, bool model_hold, uint32_t model_f_cHz);

/* BACKGROUND: the closed loop found the sensor's magnitude at odds with
 * the model beyond its envelope on a plant whose resonance has not moved
 * (regulator.h): a gain error the +-30 % window let through. Raised as
 * a sensor-fault of reason SENSOR_BAD_GAIN, as the check's own (the
 * estimate on the model alone; cleared as any). Nothing if the sensor is
 * off or already judged faulty. */
void sensor_check_blame_gain(void);

/* BACKGROUND: may the lock-in's phase be believed? False while the
 * sensor is at its rail, too noisy or of the wrong sign (judged now, or the
 * cause of a raised sensor-fault); true for a magnitude alone beyond
 * +-30 % of the model's, which the resonance tracker (resonance.h) needs
 * on a feeder the model does not match. */
bool sensor_check_phase_ok(void);

/* BACKGROUND: the tracked drift of the sensor's zero, 0.01 count (what
 * the tick's zero holds beyond the configured offset: limits_apply). */
int32_t sensor_check_drift_cc(void);

/* Any: the check's state (for tests and diagnostics). */
const sensor_check_state *sensor_check_get(void);

#endif
