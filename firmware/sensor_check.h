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
 *     at 300 Hz), its mean magnitude above SENSOR_NOISE_FACTOR times what
 *     the configured noise gives.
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
 * capacitive part of the two beams (2 x 10 nF) is 4.7 mA peak, about one
 * count of the board's 5 mA current scale, and the motional part a fraction
 * of that: the current ADC, scaled for the over-current trip, can not
 * resolve the beam's motion, so no cross-check is made with it.
 *
 * DC offset: the accelerometer's zero drifts (+-100 m/s^2 at most). A DC
 * error in the measurement moves the observer's displacement by about
 * a / omega_1^2 (0.25 um per m/s^2), so the zero is tracked: a second-order
 * (proportional + integral) loop on the residual, sampled every fourth
 * tick, corner about 6 Hz (well below the lowest drive frequency, 60 Hz,
 * where the residual has almost nothing anyway: kappa makes the model
 * match), zero steady error for a ramp of the offset. The tracked offset is
 * folded into the zero the tick subtracts (0.01 count), so the tick pays
 * nothing for it. */
#ifndef FW_SENSOR_CHECK_H
#define FW_SENSOR_CHECK_H

#include <stdbool.h>
#include <stdint.h>

#include "fixed.h"

#define SENSOR_BAD_MS 20u        /* implausible this long (ms): sensor-fault */
#define SENSOR_GOOD_MS 200u      /* plausible this long, drive running: a clear is accepted */
#define SENSOR_NOISE_FACTOR 4    /* noise above 4x the configured level is a fault */
/* |measured / model| accepted, squared, Q30: 0.7^2 .. 1.3^2 */
#define SENSOR_RATIO2_MIN ((int64_t)(0.49 * (1 << 30)))
#define SENSOR_RATIO2_MAX ((int64_t)(1.69 * (1 << 30)))

/* Why the last fault was raised (for tests and diagnostics). */
typedef enum {
    SENSOR_OK = 0,
    SENSOR_BAD_RAIL = 1,
    SENSOR_BAD_NOISE = 2,
    SENSOR_BAD_GAIN = 3,         /* too small (flat, stuck) or too large */
    SENSOR_BAD_SIGN = 4,
} sensor_reason;

typedef struct {
    /* TICK (sensor_check_slow_tick) */
    int32_t dc_q8;               /* the tracked DC error of the measurement, LSB_A * 256 */
    int32_t dc_int;              /* its integral path: sum of residuals, LSB_A */
    int32_t r1, r2;              /* the last two decimated residuals, LSB_A */
    int32_t noise;               /* low-passed |second difference| of the residual, LSB_A */
    /* BACKGROUND, read by the tick */
    int32_t cc_per_q8;           /* 0.01 count per LSB_A * 256, Q32 (fx_mulhi) */
    /* BACKGROUND only */
    int32_t noise_limit;         /* noise above this (LSB_A) is a fault */
    bool was_on;
    bool faulted;
    uint32_t bad_ms, good_ms;
    sensor_reason reason, last_reason;
    int32_t ratio_r, ratio_i;    /* the last valid measured / model ratio, Q2.30 */
} sensor_check_state;

/* INIT / on a sensor mode change. */
void sensor_check_reset(sensor_check_state *sc);

/* TICK, every fourth tick (control.c's slot 3), while the sensor is on:
 * resid is the observer's last residual (LSB_A), ok whether the samples
 * since the last call were all usable (none at the rail). Updates the
 * offset tracker and the noise measure; returns the zero correction to add
 * to the configured zero, 0.01 count. No division; a few tens of
 * instructions. Residuals stay below 2^23 (|meas| < 2^25 / 4 at the
 * least sensor gain and any plausible motion), so nothing overflows; the
 * tracker saturates at +-2^30. */
static inline int32_t sensor_check_slow_tick(sensor_check_state *sc, int32_t resid, bool ok)
{
    if (ok) {
        /* P: 2^-8 per update (Q8: the residual itself), I: 2^-17 (the
         * sum >> 9 in Q8): natural frequency 2^-8.5 per update, damping 0.7 */
        sc->dc_int = fx_clamp(sc->dc_int + resid, -(1 << 30), 1 << 30);
        sc->dc_q8 = fx_clamp(sc->dc_q8 + resid + (sc->dc_int >> 9), -(1 << 30), 1 << 30);
        int32_t d2 = resid - 2 * sc->r1 + sc->r2;
        d2 = d2 < 0 ? -d2 : d2;
        sc->noise += (d2 - sc->noise) >> 8; /* 25.6 ms at 40 kHz */
        sc->r2 = sc->r1;
        sc->r1 = resid;
    }
    return fx_mulhi(sc->dc_q8, sc->cc_per_q8);
}

/* BACKGROUND, once a millisecond (app_poll), with the drive frequency:
 * runs observer_adapt (kappa moves only while the sensor is trusted), the
 * checks above, raises or re-raises SUP_FLAG_SENSOR_FAULT, and sets
 * control()->sensor_use. */
void sensor_check_poll(uint32_t f_cHz);

#endif
