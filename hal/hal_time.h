/* hal_time.h - a monotonic microsecond clock (free-running, wraps at
 * 2^32 us = 71.6 minutes: compare with unsigned differences).
 *
 * The firmware times its periodic work in ticks (control_tick counts
 * them); this clock is for diagnostics and for the boards' drivers. Under
 * emulation or in host-sim's virtual time it follows the simulated time. */
#ifndef HAL_TIME_H
#define HAL_TIME_H

#include <stdint.h>

/* Any context. */
uint32_t hal_time_us(void);

#endif
