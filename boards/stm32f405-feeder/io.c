/* io.c - hal_io.h on the reference board (README "Machine I/O"): five
 * inputs timed at their edges by EXTI (boards/stm32f4/edge_in.h), two
 * outputs on PC10/PC11; and hal_board_uid, the chip's 96-bit id. */
#include "boards/stm32f405-feeder/board_config.h"
#include "boards/stm32f405-feeder/feeder.h"
#include "boards/stm32f4/edge_in.h"
#include "boards/stm32f4/irqn.h"
#include "boards/stm32f4/nvic.h"
#include "boards/stm32f4/regs_rcc.h"
#include "boards/stm32f4/regs_tim.h"
#include "hal/hal_board.h"
#include "hal/hal_io.h"

static const stm32f4_edge_in inputs = {
    .exti = STM32F4_EXTI,
    .syscfg = STM32F4_SYSCFG,
    .gpio = {[GPIO_PORT_A] = STM32F4_GPIO(GPIO_PORT_A), [GPIO_PORT_C] = STM32F4_GPIO(GPIO_PORT_C)},
    .clock_us = &STM32F4_TIM2->CNT, /* hal_time_us (timebase.c) */
    .pin =
        {
            [HAL_IO_IN_GATE1] = {FEEDER_IN_GATE1_PORT, FEEDER_IN_GATE1_PIN},
            [HAL_IO_IN_GATE2] = {FEEDER_IN_GATE2_PORT, FEEDER_IN_GATE2_PIN},
            [HAL_IO_IN_ENABLE] = {FEEDER_IN_ENABLE_PORT, FEEDER_IN_ENABLE_PIN},
            [HAL_IO_IN_RECIPE0] = {FEEDER_IN_RECIPE0_PORT, FEEDER_IN_RECIPE0_PIN},
            [HAL_IO_IN_RECIPE1] = {FEEDER_IN_RECIPE1_PORT, FEEDER_IN_RECIPE1_PIN},
        },
};

/* the EXTI vectors of the lines above (PA0, PA1, PC3, PC4, PC5) */
static const uint8_t IO_IRQS[] = {IRQN_EXTI0, IRQN_EXTI1, IRQN_EXTI3, IRQN_EXTI4, IRQN_EXTI9_5};

void feeder_io_init(void)
{
    reg_set(&STM32F4_RCC->APB2ENR, RCC_APB2ENR_SYSCFGEN);
    (void)reg_rd(&STM32F4_RCC->APB2ENR);
    stm32f4_edge_in_init(&inputs);
    for (unsigned i = 0; i < sizeof IO_IRQS; i++) {
        nvic_clear_pending(IO_IRQS[i]);
        nvic_set_priority(IO_IRQS[i], FEEDER_PRIO_IO);
        nvic_enable(IO_IRQS[i]);
    }
}

/* One handler for every line: each pass takes all that pend. */
void EXTI0_IRQHandler(void)
{
    stm32f4_edge_in_isr(&inputs);
}
void EXTI1_IRQHandler(void)
{
    stm32f4_edge_in_isr(&inputs);
}
void EXTI3_IRQHandler(void)
{
    stm32f4_edge_in_isr(&inputs);
}
void EXTI4_IRQHandler(void)
{
    stm32f4_edge_in_isr(&inputs);
}
void EXTI9_5_IRQHandler(void)
{
    stm32f4_edge_in_isr(&inputs);
}

uint32_t hal_io_inputs(void)
{
    return stm32f4_edge_in_levels(&inputs);
}

#define OUT_BIT(pin) (1u << (pin))

void hal_io_set_outputs(uint32_t mask, uint32_t levels)
{
    uint32_t set = 0, reset = 0;
    static const uint8_t PINS[HAL_IO_OUTPUTS] = {FEEDER_OUT_READY_PIN, FEEDER_OUT_HOPPER_PIN};
    for (unsigned i = 0; i < HAL_IO_OUTPUTS; i++) {
        if ((mask >> i) & 1u) {
            if ((levels >> i) & 1u) {
                set |= OUT_BIT(PINS[i]);
            } else {
                reset |= OUT_BIT(PINS[i]);
            }
        }
    }
    /* one write: both outputs change at once, atomically (BSRR) */
    if (set | reset) {
        reg_wr(&STM32F4_GPIO(FEEDER_OUT_PORT)->BSRR, set | (reset << 16));
    }
}

uint32_t hal_io_outputs(void)
{
    uint32_t odr = reg_rd(&STM32F4_GPIO(FEEDER_OUT_PORT)->ODR);
    return ((odr >> FEEDER_OUT_READY_PIN) & 1u) << HAL_IO_OUT_READY | ((odr >> FEEDER_OUT_HOPPER_PIN) & 1u)
                                                                          << HAL_IO_OUT_HOPPER;
}

void hal_io_get_info(hal_io_info *info)
{
    *info = (hal_io_info){.inputs = HAL_IO_INPUTS_MASK,
                          .outputs = HAL_IO_OUTPUTS_MASK,
                          .resolution_us = 1,
                          .latency_us = FEEDER_IO_LATENCY_US,
                          .queue = STM32F4_EDGE_QUEUE};
}

void hal_board_uid(uint8_t uid[HAL_UID_BYTES])
{
    const reg32 *w = STM32F4_PERIPH(const reg32, STM32F4_UID_BASE);
    for (unsigned i = 0; i < 3; i++) {
        uint32_t v = reg_rd(&w[i]);
        for (unsigned b = 0; b < 4; b++) {
            uid[4 * i + b] = (uint8_t)(v >> (8 * b));
        }
    }
}
