/* hal_tick.h - the control tick: one interrupt per PWM period.
 *
 * The board runs the bridge PWM at tick_hz and, at each period's update
 * event, (1) starts the ADC conversions of hal_adc.h, (2) latches the duties
 * written during the previous tick into the PWM (so a duty written in tick k
 * is applied for the whole period that starts at tick k+1), (3) calls the
 * registered function once the ADC samples are ready. */
#ifndef HAL_TICK_H
#define HAL_TICK_H

#include <stdint.h>

enum { HAL_TICK_HZ_MIN = 20000, HAL_TICK_HZ_MAX = 50000 };

typedef void (*hal_tick_fn)(void);

/* INIT. Starts the PWM timebase at tick_hz (HAL_TICK_HZ_MIN..MAX) with the
 * outputs disabled, and calls fn from TICK context every period from then
 * on. Returns 0, or -1 if tick_hz is not supported (nothing started). */
int hal_tick_start(uint32_t tick_hz, hal_tick_fn fn);

/* The rate actually running (may differ from the request by the timer's
 * resolution; the firmware's coefficients are for the requested one).
 * Any context. */
uint32_t hal_tick_hz(void);

#endif
