/* hal_board.c - hal_board_init(), hal_board_name() and the board's safe
 * state for the fault handlers. (hal_irq_save/restore, hal_system_reset:
 * stm32f4/core.c; hal_reset_cause: stm32f4/fault.c.) */
#include "boards/stm32f405-feeder/board_config.h"
#include "boards/stm32f4/clock.h"
#include "boards/stm32f4/early.h"
#include "boards/stm32f4/fault.h"
#include "boards/stm32f405-feeder/feeder.h"
#include "hal/hal_board.h"
#include "boards/stm32f4/regs_core.h"
#include "boards/stm32f4/regs_gpio.h"
#include "boards/stm32f4/regs_rcc.h"
#include "boards/stm32f4/regs_tim.h"
#include "boards/stm32f4/timebase.h"

static const stm32f4_clock_cfg clock_cfg = {
    .hse_hz = FEEDER_HSE_HZ,
    .pll_m = FEEDER_PLL_M,
    .pll_n = FEEDER_PLL_N,
    .pll_p = FEEDER_PLL_P,
    .pll_q = FEEDER_PLL_Q,
    .ahb_div = FEEDER_AHB_DIV,
    .apb1_div = FEEDER_APB1_DIV,
    .apb2_div = FEEDER_APB2_DIV,
};

/* Both bridges off: MOE = 0 puts every output at its idle level (OSSI = 1,
 * OISx = 0: all switches off) at once; the dead-time logic keeps the
 * switch-off clean (RM0090 17.3.11). A timer not yet clocked ignores the
 * write, and its pins are GPIO outputs held low then. */
STM32F4_EARLY void stm32f4_board_safe_outputs(void)
{
    reg_clr(&STM32F4_TIM1->BDTR, TIM_BDTR_MOE);
    reg_clr(&STM32F4_TIM8->BDTR, TIM_BDTR_MOE);
    /* the machine's outputs off: not ready, no hopper (hal_io.h) */
    reg_wr(&STM32F4_GPIO(FEEDER_OUT_PORT)->BSRR, ((1u << FEEDER_OUT_READY_PIN) | (1u << FEEDER_OUT_HOPPER_PIN)) << 16);
}

void hal_board_init(void)
{
    /* Before anything can reset again: why the last run ended. */
    stm32f4_reset_capture();

    /* A fallback (no crystal, or no PLL) is kept by clock.c and reported
     * through hal_clock_source(): the firmware raises SUP_FLAG_DEGRADED. */
    (void)stm32f4_clock_init(&clock_cfg, STM32F4_RCC, STM32F4_FLASH_REGS, STM32F4_PWR);
    const stm32f4_clocks *ck = stm32f4_clocks_get();

    /* Under a debugger halt the bridge timers stop (no effect otherwise). */
    reg_set(&STM32F4_DBGMCU->APB2_FZ, DBGMCU_APB2_FZ_TIM1_STOP | DBGMCU_APB2_FZ_TIM8_STOP);

    feeder_pins_init();
    stm32f4_timebase_init(ck->tim_apb1_hz);

    /* Clocks of the peripherals hal_tick_start() and hal_can_start()
     * configure. After any reset their registers are at reset values:
     * MOE = 0, outputs disabled. */
    reg_set(&STM32F4_RCC->APB2ENR, RCC_APB2ENR_TIM1EN | RCC_APB2ENR_TIM8EN | RCC_APB2ENR_ADC1EN);
    reg_set(&STM32F4_RCC->APB1ENR, RCC_APB1ENR_CAN1EN);
    (void)reg_rd(&STM32F4_RCC->APB1ENR);

    feeder_can_init();
    feeder_io_init();
}

/* The main loop keeps polling here: the register-level twin, which runs
 * this image, models no sleep mode (WFI), so a sleep would be code no
 * test executes. Empty, it vanishes in the link (LTO). */
void hal_board_idle(void)
{
}

uint32_t hal_clock_source(void)
{
    return stm32f4_clock_hal_source();
}

const char *hal_board_name(void)
{
    return FEEDER_BOARD_NAME;
}
