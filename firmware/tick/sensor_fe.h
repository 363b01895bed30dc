/* sensor_fe.h - the accelerometer's front end in the tick: its sample in
 * LSB_A, the lock-in's input sums, the rail flag and the noise measure.
 * What is judged of them (plausibility, the zero tracker) is BACKGROUND's
 * (firmware/app/sensor_check.h); the results come back through tick.h
 * (tick_sensor_trust, tick_sensor_drift, tick_configure).
 *
 * Measurement: a (LSB_A) = ((counts * 100 - zero) * k) >> 16, zero = the
 * configured offset plus the tracked drift (0.01 count, sensor_fe_zero),
 * k = 2^12 / (gain / 1000) / 100 in Q16 (LSB_A per 0.01 count). A sample
 * at either ADC rail is not used.
 *
 * Noise: the observer's residual, decimated by 4 (control_tick's slot 1),
 * second-differenced (which removes the drive-frequency part the model
 * leaves), |d2| summed free-running: BACKGROUND takes differences of the
 * sum (sensor_check.c). About 12 instructions.
 *
 * Writers (shared.h's rules): on, offset_cc, k, zero_cc, use: BACKGROUND
 * (tick.c, under the mask); at_rail, meas_sum, meas_sum_ok, r1, r2,
 * noise_acc: TICK (BACKGROUND reads at_rail as one byte, noise_acc under
 * the mask). All inline: the tick pays no call. */
#ifndef FW_SENSOR_FE_H
#define FW_SENSOR_FE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_adc.h"
#include "firmware/base/fixed.h"

typedef struct {
    bool on;           /* sensor_mode 1: an accelerometer is configured */
    int32_t offset_cc; /* the configured zero, 0.01 count */
    int32_t zero_cc;   /* the zero in use: sensor_fe_zero(offset_cc, the tracked drift) */
    int32_t k;         /* LSB_A per 0.01 count, Q16 */
    bool use;          /* its samples correct the observer (false while SUP_FLAG_SENSOR_FAULT) */
    bool at_rail;      /* a sample of the last lock-in group was at an ADC rail */
    /* the lock-in's input: the sum of the samples since its last update,
     * and whether all of them were usable */
    int32_t meas_sum;
    bool meas_sum_ok;
    /* the noise measure */
    int32_t r1, r2;     /* the last two decimated residuals, LSB_A */
    uint32_t noise_acc; /* sum of |second difference| of the residual, LSB_A (wraps) */
} sensor_fe_state;

/* BACKGROUND: the zero in use (0.01 count), the configured offset plus
 * the tracked drift, kept within the ADC's range (a zero outside it has
 * every reading on one side: no use). Then the tick's measurement,
 * (counts * 100 - zero) * k >> 16 with k at most 40960 * 2^16 / 500 (the
 * least sensor gain), stays below 2^25 LSB_A (observer.h's invariant;
 * Frama-C EVA proves it). */
static inline int32_t sensor_fe_zero(int32_t offset_cc, int32_t drift_cc)
{
    int32_t z = offset_cc + drift_cc;
    return z < 0 ? 0 : z > (int32_t)HAL_ADC_MAX * 100 ? (int32_t)HAL_ADC_MAX * 100 : z;
}

/* TICK: the sample's acceleration in LSB_A (0 if not usable: no sensor,
 * or at a rail); *use: usable. */
static inline int32_t sensor_fe_measure(const sensor_fe_state *fe, uint16_t motion, bool rail, bool *use)
{
    *use = fe->on && !rail;
    return *use ? (int32_t)(fx_mul64((int32_t)motion * 100 - fe->zero_cc, fe->k) >> 16) : 0;
}

/* TICK: a sample at either rail of the ADC. */
static inline bool sensor_fe_rail(uint16_t motion)
{
    return motion == 0 || motion >= HAL_ADC_MAX;
}

/* The invariant (Frama-C EVA; gcc ignores it): the residuals below 2^27
 * (|meas| < 2^25, |cx| < 2^26: observer_tick's invariant). */
/*@ requires -134217728 <= resid <= 134217728;
    requires -134217728 <= fe->r1 <= 134217728;
    requires -134217728 <= fe->r2 <= 134217728;
*/
static inline void sensor_fe_noise_tick(sensor_fe_state *fe, int32_t resid)
{
    int32_t d2 = resid - 2 * fe->r1 + fe->r2;
    fe->r2 = fe->r1;
    fe->r1 = resid;
    fe->noise_acc += (uint32_t)(d2 < 0 ? -d2 : d2);
}

#endif
