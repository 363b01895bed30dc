/* limits.h - the configuration's trip limits and sensor scale in the
 * tick's units: the bus and current windows in ADC counts, the
 * accelerometer's Q16 gain, taken to the tick (tick_configure) whenever a
 * parameter changes.
 *
 * The windows must end strictly inside the ADC's range, so a reading at
 * either rail is always outside them (bus: 4095 is over-voltage, 0 under;
 * current: both rails are over-current): limits_valid refuses a
 * configuration whose limits the board's ADC can not measure (the
 * configuration's check, config.h), and limits_apply pulls one that slipped
 * through inside the range, never onto the rail.
 *
 * BACKGROUND (divides); limits_valid any context. */
#ifndef FW_LIMITS_H
#define FW_LIMITS_H

#include <stdint.h>

#include "firmware/base/status.h"

/* Any: can the board's ADC measure these limits? FW_OK if the bus window
 * ends strictly inside the ADC's range (at least 1 count, at most
 * HAL_ADC_MAX - 1) and the current window too on both sides of the zero;
 * else FW_OUT_OF_RANGE (also for a negative value). */
fw_status limits_measurable(int32_t vbus_min_dV, int32_t vbus_max_dV, int32_t imax_mA);

/* Any: the application's rules on a whole candidate configuration v
 * (CFG_COUNT values, config.h's hook): the trip limits measurable. */
fw_status limits_valid(const int32_t *v);

/* BACKGROUND: the configuration in effect into the tick (tick_configure):
 * the windows, the sensor's mode, offset and gain, with drift_cc the
 * tracked drift of its zero (sensor_check_drift_cc). */
void limits_apply(int32_t drift_cc);

#endif
