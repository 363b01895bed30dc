/* app.h - the firmware application: what a board's main() and host-sim
 * call. Portable: sees the hardware only through hal/.
 *
 *   int main(void) { hal_board_init(); app_init(); for (;;) app_poll(); }
 *
 * (firmware/main.c is exactly that, for the boards; host-sim drives the
 * same three entry points from its own loop.) */
#ifndef FW_APP_H
#define FW_APP_H

#include <stdint.h>

#include "coeffs.h"

/* INIT, before app_init: run on other coefficients than the build's
 * (host-sim, for another parameter file or tick rate). */
void app_use_coeffs(const fw_coeffs *c);

/* INIT. Loads the configuration (or defaults), initialises every module,
 * starts the watchdog, CAN and the tick (hal_tick_start with control_tick).
 * Outputs stay off until an Enable command. */
void app_init(void);

/* BACKGROUND. One pass of the main loop: received CAN frames, periodic
 * messages (heartbeat, status), command timeout, deferred configuration
 * saves, the watchdog. Returns promptly (never waits on I/O). */
void app_poll(void);

/* TICK: the entry the board's PWM-period interrupt calls, once per period.
 * Reads the ADC samples, advances the drive, updates the observer and the
 * part-transport estimator, runs the supervisor's checks, writes the
 * duties. Fixed-point only, no division, bounded, never blocks. */
void control_tick(void);

/* Ticks since app_init (wraps after 2^32; at 40 kHz, 29.8 hours). Any. */
uint32_t app_ticks(void);

#endif
