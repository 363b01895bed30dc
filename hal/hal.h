/* hal.h - the hardware abstraction layer: everything the firmware knows of
 * the hardware. One header per peripheral; this one includes them all.
 *
 * Implemented by each board (boards/<board>/) and by the Linux simulator
 * (host-sim/). The firmware (firmware/) includes only these headers.
 *
 * Contexts. A function's contract names the contexts that may call it:
 *   TICK        the control tick: the PWM-period interrupt that runs
 *               control_tick(); highest priority, must not block.
 *   ISR         other interrupt handlers (CAN, UART) inside the HAL.
 *   BACKGROUND  the main loop (app_poll()), preemptible by TICK and ISR.
 *   INIT        before hal_tick_start(), interrupts not yet running.
 * Nothing callable from TICK blocks or loops unboundedly.
 *
 * Units are in names or stated: _hz, _us, _ms, _mV, _mA, Q formats.
 *
 * Results. A call that can fail is marked HAL_MUST_CHECK (in hal_common.h,
 * which every HAL header includes): the compiler refuses a caller that
 * drops the result (-Werror), and the firmware turns each failure into a
 * fault or SUP_FLAG_DEGRADED (app.c, protocol.c, config_store.c). */
#ifndef HAL_H
#define HAL_H

#include "hal/hal_adc.h"
#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "hal/hal_cset_nvm.h"
#include "hal/hal_image.h"
#include "hal/hal_io.h"
#include "hal/hal_nvm.h"
#include "hal/hal_pwm.h"
#include "hal/hal_tick.h"
#include "hal/hal_time.h"
#include "hal/hal_watchdog.h"

#endif
