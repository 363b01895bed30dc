/* hal_watchdog.h - an independent watchdog: if not kicked within its
 * timeout the MCU resets (and the bridge outputs go off with it). */
#ifndef HAL_WATCHDOG_H
#define HAL_WATCHDOG_H

#include <stdint.h>

/* INIT. Starts the watchdog with a timeout of at least timeout_ms (it can
 * not be stopped once started). */
void hal_watchdog_start(uint32_t timeout_ms);

/* BACKGROUND. Restarts the timeout. Kicked from the main loop only, so a
 * stuck main loop resets the board even while the tick keeps running. */
void hal_watchdog_kick(void);

#endif
