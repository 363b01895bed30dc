/* pins.c - the board's pin-out (README "Pin-out"). */
#include <stddef.h>

#include "boards/stm32f405-feeder/board_config.h"
#include "boards/stm32f405-feeder/feeder.h"
#include "boards/stm32f4/gpio.h"
#include "boards/stm32f4/regs_rcc.h"
#include "hal/hal_io.h"

#define OUT(port_, pin_, af_)                                                                      \
    {                                                                                              \
        .port = (port_), .pin = (pin_), .mode = GPIO_MODE_AF, .af = (af_), .pull = GPIO_PULL_NONE, \
        .speed = GPIO_SPEED_FAST, .open_drain = false                                              \
    }

/* Gate-driver inputs: beam 0 on TIM1, beam 1 on TIM8; per beam leg A =
 * channel 1, leg B = channel 2; CHx = high side, CHxN = low side. */
static const gpio_pin bridge[8] = {
    OUT(GPIO_PORT_A, 8, FEEDER_AF_TIM1),  /* TIM1_CH1   beam 0 leg A high */
    OUT(GPIO_PORT_B, 13, FEEDER_AF_TIM1), /* TIM1_CH1N  beam 0 leg A low  */
    OUT(GPIO_PORT_A, 9, FEEDER_AF_TIM1),  /* TIM1_CH2   beam 0 leg B high */
    OUT(GPIO_PORT_B, 14, FEEDER_AF_TIM1), /* TIM1_CH2N  beam 0 leg B low  */
    OUT(GPIO_PORT_C, 6, FEEDER_AF_TIM8),  /* TIM8_CH1   beam 1 leg A high */
    OUT(GPIO_PORT_A, 7, FEEDER_AF_TIM8),  /* TIM8_CH1N  beam 1 leg A low  */
    OUT(GPIO_PORT_C, 7, FEEDER_AF_TIM8),  /* TIM8_CH2   beam 1 leg B high */
    OUT(GPIO_PORT_B, 0, FEEDER_AF_TIM8),  /* TIM8_CH2N  beam 1 leg B low  */
};

/* The break net (open drain, external pull-up) at both timers' inputs. */
static const gpio_pin brk[2] = {
    {.port = FEEDER_BKIN_TIM1_PORT,
     .pin = FEEDER_BKIN_TIM1_PIN,
     .mode = GPIO_MODE_AF,
     .af = FEEDER_AF_TIM1,
     .pull = GPIO_PULL_NONE,
     .speed = GPIO_SPEED_LOW},
    {.port = FEEDER_BKIN_TIM8_PORT,
     .pin = FEEDER_BKIN_TIM8_PIN,
     .mode = GPIO_MODE_AF,
     .af = FEEDER_AF_TIM8,
     .pull = GPIO_PULL_NONE,
     .speed = GPIO_SPEED_LOW},
};

static const gpio_pin analog[3] = {
    {.port = GPIO_PORT_C, .pin = 0, .mode = GPIO_MODE_ANALOG}, /* ADC123_IN10 motion */
    {.port = GPIO_PORT_C, .pin = 1, .mode = GPIO_MODE_ANALOG}, /* ADC123_IN11 bus voltage */
    {.port = GPIO_PORT_C, .pin = 2, .mode = GPIO_MODE_ANALOG}, /* ADC123_IN12 bridge current */
};

static const gpio_pin can[2] = {
    /* RX pulled up: recessive if the transceiver is unpowered. */
    {.port = GPIO_PORT_B,
     .pin = 8,
     .mode = GPIO_MODE_AF,
     .af = FEEDER_AF_CAN1,
     .pull = GPIO_PULL_UP,
     .speed = GPIO_SPEED_MEDIUM},
    {.port = GPIO_PORT_B,
     .pin = 9,
     .mode = GPIO_MODE_AF,
     .af = FEEDER_AF_CAN1,
     .pull = GPIO_PULL_NONE,
     .speed = GPIO_SPEED_MEDIUM},
};

/* The machine's inputs: the input stage drives them; the pull-down holds
 * an unfitted one low. The outputs: driven low (off) before they become
 * outputs. */
static const gpio_pin io_in[HAL_IO_INPUTS] = {
    {.port = FEEDER_IN_GATE1_PORT, .pin = FEEDER_IN_GATE1_PIN, .mode = GPIO_MODE_INPUT, .pull = GPIO_PULL_DOWN},
    {.port = FEEDER_IN_GATE2_PORT, .pin = FEEDER_IN_GATE2_PIN, .mode = GPIO_MODE_INPUT, .pull = GPIO_PULL_DOWN},
    {.port = FEEDER_IN_ENABLE_PORT, .pin = FEEDER_IN_ENABLE_PIN, .mode = GPIO_MODE_INPUT, .pull = GPIO_PULL_DOWN},
    {.port = FEEDER_IN_RECIPE0_PORT, .pin = FEEDER_IN_RECIPE0_PIN, .mode = GPIO_MODE_INPUT, .pull = GPIO_PULL_DOWN},
    {.port = FEEDER_IN_RECIPE1_PORT, .pin = FEEDER_IN_RECIPE1_PIN, .mode = GPIO_MODE_INPUT, .pull = GPIO_PULL_DOWN},
};
static const gpio_pin io_out[HAL_IO_OUTPUTS] = {
    {.port = FEEDER_OUT_PORT, .pin = FEEDER_OUT_READY_PIN, .mode = GPIO_MODE_OUTPUT, .speed = GPIO_SPEED_LOW},
    {.port = FEEDER_OUT_PORT, .pin = FEEDER_OUT_HOPPER_PIN, .mode = GPIO_MODE_OUTPUT, .speed = GPIO_SPEED_LOW},
};

void feeder_pins_init(void)
{
    reg_set(&STM32F4_RCC->AHB1ENR,
            RCC_AHB1ENR_GPIOAEN | RCC_AHB1ENR_GPIOBEN | RCC_AHB1ENR_GPIOCEN | RCC_AHB1ENR_GPIOHEN);
    (void)reg_rd(&STM32F4_RCC->AHB1ENR);

    /* From reset the gate-driver inputs float (inputs) and the drivers'
     * pull-downs hold them off; drive them low now. Level first, then the
     * mode, so the pin never drives high. */
    for (size_t i = 0; i < 8; i++) {
        gpio_pin p = bridge[i];
        gpio_write(p.port, p.pin, false);
        p.mode = GPIO_MODE_OUTPUT;
        p.af = 0;
        gpio_configure(&p);
    }
    for (size_t i = 0; i < 2; i++) {
        gpio_pin p = brk[i];
        p.mode = GPIO_MODE_INPUT; /* readable as a GPIO until the timers take it */
        gpio_configure(&p);
    }
    for (size_t i = 0; i < 3; i++) {
        gpio_configure(&analog[i]);
    }
    for (size_t i = 0; i < 2; i++) {
        gpio_configure(&can[i]);
    }
    for (size_t i = 0; i < HAL_IO_INPUTS; i++) {
        gpio_configure(&io_in[i]);
    }
    for (size_t i = 0; i < HAL_IO_OUTPUTS; i++) {
        gpio_write(io_out[i].port, io_out[i].pin, false);
        gpio_configure(&io_out[i]);
    }
}

void feeder_pins_bridge_to_timers(void)
{
    for (size_t i = 0; i < 2; i++) {
        gpio_configure(&brk[i]);
    }
    for (size_t i = 0; i < 8; i++) {
        gpio_configure(&bridge[i]);
    }
}

bool feeder_break_input_active(void)
{
    /* IDR reads the pin in alternate-function mode too (RM0090 8.3.10). */
    return !gpio_read(FEEDER_BKIN_TIM1_PORT, FEEDER_BKIN_TIM1_PIN) ||
           !gpio_read(FEEDER_BKIN_TIM8_PORT, FEEDER_BKIN_TIM8_PIN);
}
