/* watchdog.c - hal_watchdog.h on the IWDG. */
#include <stdbool.h>
#include <stdint.h>

#include "hal_watchdog.h"
#include "iwdg.h"
#include "regs_core.h"

static bool started;

void hal_watchdog_start(uint32_t timeout_ms)
{
    uint32_t pr, rlr;
    /* "At least timeout_ms": computed at the fastest LSI. */
    (void)stm32f4_iwdg_config(timeout_ms, STM32F4_LSI_MAX_HZ, &pr, &rlr);
    /* Stopped while a debugger halts the core, so a breakpoint does not
     * reset the board (no effect without a debugger). */
    reg_set(&STM32F4_DBGMCU->APB1_FZ, DBGMCU_APB1_FZ_IWDG_STOP);
    (void)stm32f4_iwdg_start(STM32F4_IWDG, pr, rlr);
    started = true;
}

void hal_watchdog_kick(void)
{
    if (started)
        stm32f4_iwdg_kick(STM32F4_IWDG);
}
