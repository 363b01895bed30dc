/* app.h - the firmware application: what a board's main() and host-sim
 * call (firmware/app.c, the composition root). Portable: sees the
 * hardware only through hal/.
 *
 *   int main(void) { hal_board_init(); app_init(); for (;;) app_poll(); }
 *
 * (firmware/main.c is exactly that, for the boards; host-sim drives the
 * same three entry points from its own loop.) */
#ifndef FW_APP_H
#define FW_APP_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/tick/tick.h"

/* The watchdog's timeout, and the tick's bound on the main loop: a main
 * loop (command handling, app_poll) that has not completed a pass for
 * APP_MAIN_LOOP_MAX_MS has its outputs turned off by the tick, at once and
 * for good; it then no longer kicks the watchdog, which resets the board
 * within APP_WATCHDOG_MS (the next boot reports SUP_FLAG_RESET_FAULT). A
 * tick that stops is caught the other way round: the main loop kicks only
 * when the tick has run (with its guard checks) since the last kick
 * (health.h), so the watchdog resets the board within APP_WATCHDOG_MS. The
 * bound is
 * beyond the main loop's longest blocking call (a flash sector erase,
 * <= 0.5 s). */
enum { APP_WATCHDOG_MS = 1500u, APP_MAIN_LOOP_MAX_MS = 750u };

/* INIT, before app_init: run on other coefficients than the build's
 * (host-sim, for another parameter file or tick rate). */
void app_use_coeffs(const fw_coeffs *c);

/* INIT. Loads the configuration (or defaults), initialises every module,
 * starts the watchdog, CAN and the tick (tick_start: control_tick at the
 * set's rate). Outputs stay off until an Enable command. */
void app_init(void);

/* BACKGROUND. One pass of the main loop: received CAN frames, periodic
 * messages (heartbeat, status), command timeout, deferred configuration
 * saves, the board's health (SUP_FLAG_DEGRADED: tick not started or
 * overrunning, clock fallback, watchdog or CAN set-up failed), the
 * main-loop heartbeat and the tick-alive watchdog kick. Returns promptly
 * (never waits on I/O). */
void app_poll(void);

/* BACKGROUND, app_poll's per-millisecond work (also the entry of the
 * Frama-C EVA harness, tests/analysis/eva/harness.c, which interleaves it
 * with ticks): the transport estimator's frequency factors, kappa and the
 * sensor check (sensor_check_poll), the motion limit (sup_motion_check),
 * the sweep, the tracked resonance and the closed loop. */
void app_adapt_ms(void);

/* After app_init (INIT or BACKGROUND): the MCU's unique id, HAL_UID_BYTES
 * (12) bytes as hal_board_uid gave it at app_init: the serial a node is
 * told apart by on a bus of feeders at one id. */
const uint8_t *app_uid(void);

/* BACKGROUND: may the outputs be enabled? False if the tick never started
 * (nothing would supervise them) or the tick has seen the main loop stall
 * (the reset is on its way): tick_supervising. protocol.c refuses Enable
 * then. */
bool app_outputs_allowed(void);

#endif
