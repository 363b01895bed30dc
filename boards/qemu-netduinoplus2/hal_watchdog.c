/* hal_watchdog.h in memory, counted by the control tick.
 *
 * QEMU 7.2 does not model the IWDG (its registers read 0 and ignore
 * writes; the key register's start command does nothing), so this board
 * counts the watchdog itself: the tick checks how many ticks have passed
 * since the main loop's last kick, and past the timeout it does what the
 * IWDG would: outputs off and a reset. The reset goes through the common
 * fault path (stm32f4_fault_handler with exception number 0, which no CPU
 * exception has), because the IWDG's own trace, RCC_CSR.IWDGRSTF, does
 * not exist under QEMU: the next boot reports HAL_RESET_HARD_FAULT, which
 * the firmware treats as it treats HAL_RESET_WATCHDOG (SUP_FLAG_RESET_FAULT),
 * and stm32f4_last_fault()->exception == 0 tells the two apart.
 *
 * The timeout is counted in ticks, so it is virtual time (as everything
 * under QEMU), and it only runs while the tick does. */
#include <stdbool.h>
#include <stdint.h>

#include "fault.h"
#include "hal_tick.h"
#include "hal_watchdog.h"
#include "qemu_board.h"

#define QEMU_WDG_EXCEPTION 0u

static uint32_t timeout_ms;
static bool started;
static volatile uint32_t limit_ticks;    /* 0: not counting yet */
static volatile uint32_t last_kick;      /* tick count at the last kick */
static volatile uint32_t now_ticks;

void qemu_watchdog_arm(uint32_t tick_hz)
{
    if (!started || tick_hz == 0)
        return;
    uint64_t n = ((uint64_t)timeout_ms * tick_hz + 999u) / 1000u;
    last_kick = now_ticks;
    limit_ticks = n == 0 ? 1u : (n > 0x7FFFFFFFu ? 0x7FFFFFFFu : (uint32_t)n);
    qemu_diag.watchdog_limit = limit_ticks;
}

int hal_watchdog_start(uint32_t ms)
{
    if (started || ms == 0)
        return -1;                       /* the IWDG can not be reconfigured either */
    timeout_ms = ms;
    started = true;
    qemu_watchdog_arm(hal_tick_hz());
    return 0;
}

void hal_watchdog_kick(void)
{
    last_kick = now_ticks;
}

void qemu_watchdog_tick(uint32_t ticks)
{
    now_ticks = ticks;
    uint32_t lim = limit_ticks;
    if (lim != 0 && ticks - last_kick > lim)
        stm32f4_fault_handler(0, QEMU_WDG_EXCEPTION);   /* outputs off, record, reset */
}
