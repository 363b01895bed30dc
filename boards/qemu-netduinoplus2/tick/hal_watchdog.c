/* hal_watchdog.h in memory, counted by a clock of its own.
 *
 * QEMU 7.2 does not model the IWDG (its registers read 0 and ignore
 * writes; the key register's start command does nothing), so this board
 * counts the watchdog itself and, past the timeout, does what the IWDG
 * would: outputs off and a reset. Its state is the emulated IWDG's block
 * (qemu_board.h, qemu_iwdg at a fixed address), the chip's and not the
 * image's: the bootloader starts it before it starts an image, and this
 * image counts it from hal_board_init on, before it calls
 * hal_watchdog_start, which sets the timeout the application wants.
 *
 * Like the IWDG on its LSI, it has a clock of its own: SysTick at 1 kHz
 * while the control tick is TIM2 or not started yet (hal_tick.c), so a
 * tick interrupt that stops is caught too. When SysTick is the tick (the
 * fall-back, and after a reset: hal_tick.c), the tick is its clock, and
 * only a stuck main loop is caught. The reset goes through the common
 * fault path (stm32f4_fault_handler with exception number 0, which no CPU
 * exception has), because the IWDG's own trace, RCC_CSR.IWDGRSTF, does
 * not exist under QEMU: the next boot reports HAL_RESET_HARD_FAULT, which
 * the firmware treats as it treats HAL_RESET_WATCHDOG (SUP_FLAG_RESET_FAULT),
 * and the exception number 0 (Diag FaultException) tells the two apart.
 *
 * The timeout is virtual time, as everything under QEMU. */
#include <stdbool.h>
#include <stdint.h>

#include "boards/stm32f4/fault.h"
#include "hal/hal_tick.h"
#include "hal/hal_watchdog.h"
#include "boards/qemu-netduinoplus2/qemu_board.h"

#define QEMU_WDG_EXCEPTION 0u

static bool started; /* this image's hal_watchdog_start */

static bool running(void)
{
    return qemu_iwdg.magic == QEMU_IWDG_MAGIC;
}

void qemu_watchdog_arm(uint32_t clock_hz)
{
    qemu_iwdg.clock_hz = clock_hz;
    if (!running() || clock_hz == 0) {
        return;
    }
    uint64_t n = ((uint64_t)qemu_iwdg.timeout_ms * clock_hz + 999u) / 1000u;
    qemu_iwdg.count = 0;
    qemu_iwdg.limit = n == 0 ? 1u : (n > 0x7FFFFFFFu ? 0x7FFFFFFFu : (uint32_t)n);
    qemu_diag.watchdog_limit = qemu_iwdg.limit;
}

void qemu_watchdog_resume(void)
{
    if (!running()) {
        qemu_iwdg.clock_hz = 0;
        return;
    }
    qemu_systick_watchdog_clock(); /* its clock from now on */
    qemu_watchdog_arm(QEMU_WDG_CLOCK_HZ);
}

int hal_watchdog_start(uint32_t ms)
{
    if (started || ms == 0) {
        return -1; /* once per run, as hal_watchdog.h says */
    }
    started = true;
    qemu_iwdg.timeout_ms = ms;
    qemu_iwdg.magic = QEMU_IWDG_MAGIC;
    qemu_watchdog_arm(qemu_iwdg.clock_hz); /* 0 until a clock runs: then hal_tick_start arms it */
    return 0;
}

void hal_watchdog_kick(void)
{
    qemu_iwdg.count = 0;
}

void qemu_watchdog_count(void)
{
    if (!running()) {
        return;
    }
    uint32_t c = qemu_iwdg.count + 1u;
    qemu_iwdg.count = c;
    uint32_t lim = qemu_iwdg.limit;
    if (lim != 0 && c > lim) {
        stm32f4_fault_handler(0, QEMU_WDG_EXCEPTION); /* outputs off, record, reset */
    }
}
