/* hal_board.c - hal_board_init(), hal_board_name() and the board's safe
 * state. (hal_irq_save/restore, hal_system_reset: stm32f4/core.c;
 * hal_reset_cause: stm32f4/fault.c, which reads RCC_CSR: 0 under
 * QEMU, so a reset without a fault record reports HAL_RESET_OTHER.) */
#include "boards/stm32f4/early.h"
#include "boards/stm32f4/fault.h"
#include "hal/hal_board.h"
#include "boards/qemu-netduinoplus2/qemu_board.h"

/* The outputs are memory: off is a store (the fault handlers' rule: no
 * waits, no locks). */
STM32F4_EARLY void stm32f4_board_safe_outputs(void)
{
    qemu_pwm_on = false;
}

void hal_board_init(void)
{
    /* Before anything can reset again: why the last run ended. */
    stm32f4_reset_capture();

    /* No clock set-up: QEMU does not model the RCC (every register reads
     * 0, so the ready bits never come), and its clocks are fixed anyway
     * (qemu_board.h). boards/stm32f4/clock.c would give up after
     * its bounded waits and stay on the HSI; skipping it saves those. */

    qemu_diag.magic = QEMU_DIAG_MAGIC;
    /* a watchdog the bootloader started counts from here (qemu_board.h) */
    qemu_watchdog_resume();
    qemu_nvm_init();
    qemu_cset_init();
    qemu_timebase_init();
    qemu_can_init();
}

/* Sleeps until the next interrupt (WFI), as an idle Cortex-M does: the
 * tick's (TIM2, or SysTick on the fall-back) every period, SysTick's 1 kHz
 * watchdog clock, USART1's. Under QEMU, a sleeping core gives the host's
 * core back (with -icount sleep=on, virtual time then follows the host's
 * clock) and lets QEMU's I/O thread hand the serial line's next byte over
 * at once. Without a tick (it could not start) the main loop keeps
 * polling: its clock is then hal_time_us() (tick_idle_clock). */
void hal_board_idle(void)
{
    if (qemu_diag.tick_source != QEMU_TICK_NONE) {
        __asm volatile("wfi" ::: "memory");
    }
}

/* QEMU's clocks are fixed (see above): nothing to fall back from. */
uint32_t hal_clock_source(void)
{
    return HAL_CLOCK_FIXED;
}

const char *hal_board_name(void)
{
    return QEMU_BOARD_NAME;
}
