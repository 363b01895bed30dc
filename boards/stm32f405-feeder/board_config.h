/* board_config.h - the stm32f405-feeder board: pin-out, bridge timing, ADC
 * front end, interrupt priorities. The README has the schematic-level
 * description; the numbers live here, once. */
#ifndef FEEDER_BOARD_CONFIG_H
#define FEEDER_BOARD_CONFIG_H

#include <stdint.h>

#include "boards/stm32f4/regs_adc.h"
#include "boards/stm32f4/regs_gpio.h"

#define FEEDER_BOARD_NAME "stm32f405-feeder"

/* ---- clocks: 8 MHz crystal, PLL M=8 N=336 P=2 Q=7 -> 168 MHz ---- */
#define FEEDER_HSE_HZ   8000000u
#define FEEDER_PLL_M    8u
#define FEEDER_PLL_N    336u
#define FEEDER_PLL_P    2u
#define FEEDER_PLL_Q    7u
#define FEEDER_AHB_DIV  1u
#define FEEDER_APB1_DIV 4u /* 42 MHz: bxCAN, TIM2 (84 MHz) */
#define FEEDER_APB2_DIV 2u /* 84 MHz: ADC, TIM1/TIM8 (168 MHz) */

/* ---- bridges ----
 * TIM1 drives beam 0, TIM8 beam 1 (the STM32F405 has no TIM1_CH4N: a
 * fourth complementary pair with dead time needs the second advanced
 * timer). Channel 1 = leg A, channel 2 = leg B; CHx drives the leg's high
 * side, CHxN its low side, both active high. */
#define FEEDER_DEAD_TIME_NS 500u /* between one switch off and the other on */
#define FEEDER_MIN_PULSE_NS 250u /* shortest on-time a switch is given (else none) */

/* TIM1 (AF1): CH1 PA8, CH2 PA9, CH1N PB13, CH2N PB14, BKIN PB12 */
#define FEEDER_AF_TIM1 1u
/* TIM8 (AF3): CH1 PC6, CH2 PC7, CH1N PA7, CH2N PB0, BKIN PA6 */
#define FEEDER_AF_TIM8 3u

#define FEEDER_BKIN_TIM1_PORT GPIO_PORT_B
#define FEEDER_BKIN_TIM1_PIN  12u
#define FEEDER_BKIN_TIM8_PORT GPIO_PORT_A
#define FEEDER_BKIN_TIM8_PIN  6u
/* The break net (over-current comparators, emergency stop) is active low:
 * open-drain, pulled up; a trip pulls it low (BDTR.BKP = 0). */

/* ---- ADC1 injected group, triggered by TIM1 TRGO (update) ----
 * Four conversions: current, motion, bus voltage, current again. The two
 * current samples bracket the others; their mean is taken at the same
 * instant as the mean of motion and bus. */
#define FEEDER_ADC_CH_MOTION  10u        /* PC0 = ADC123_IN10 */
#define FEEDER_ADC_CH_VBUS    11u        /* PC1 = ADC123_IN11 */
#define FEEDER_ADC_CH_CURRENT 12u        /* PC2 = ADC123_IN12 */
#define FEEDER_ADC_SMP        ADC_SMP_15 /* 15 ADCCLK sampling: 0.71 us at 21 MHz */
#define FEEDER_ADC_SMP_CYCLES 15u
#define FEEDER_ADCCLK_MAX_HZ  36000000u /* datasheet, VDDA 2.4..3.6 V */

/* Front end: scales, ranges and default limits in board_analog.h (shared
 * with host-sim). */
#include "boards/stm32f405-feeder/board_analog.h"

/* ---- CAN1 (AF9): RX PB8, TX PB9 ---- */
#define FEEDER_AF_CAN1 9u

/* ---- the machine's digital I/O (hal_io.h; README "Machine I/O") ----
 * Inputs: 24 V inputs (IEC 61131-2 type 3) through an input stage whose
 * 3.3 V output is high while the terminal is energized; the pin's pull-down
 * holds an unfitted stage low. One EXTI line each (the pin numbers differ):
 * both edges, timed on TIM2's 1 MHz count in the EXTI interrupt.
 * Outputs: push-pull into a 24 V high-side switch (on = high), with a
 * pull-down on the switch's input so it is off while the MCU is in reset. */
#define FEEDER_IN_GATE1_PORT   GPIO_PORT_A /* PA0: EXTI0, the track-end part sensor */
#define FEEDER_IN_GATE1_PIN    0u
#define FEEDER_IN_GATE2_PORT   GPIO_PORT_A /* PA1: EXTI1, the second part sensor */
#define FEEDER_IN_GATE2_PIN    1u
#define FEEDER_IN_ENABLE_PORT  GPIO_PORT_C /* PC3: EXTI3, the machine's enable */
#define FEEDER_IN_ENABLE_PIN   3u
#define FEEDER_IN_RECIPE0_PORT GPIO_PORT_C /* PC4: EXTI4, recipe select bit 0 */
#define FEEDER_IN_RECIPE0_PIN  4u
#define FEEDER_IN_RECIPE1_PORT GPIO_PORT_C /* PC5: EXTI9_5, recipe select bit 1 */
#define FEEDER_IN_RECIPE1_PIN  5u
#define FEEDER_OUT_PORT        GPIO_PORT_C
#define FEEDER_OUT_READY_PIN   10u /* PC10: ready (on = no fault) */
#define FEEDER_OUT_HOPPER_PIN  11u /* PC11: the hopper */
/* An edge's time: TIM2's count (1 us) read at the EXTI interrupt's entry;
 * late by the entry (12 cycles) plus, at worst, one control tick that
 * preempts it (850 cycles, 5.1 us at 168 MHz) and the other input lines'
 * handling: 10 us stated (hal_io_info latency_us). */
#define FEEDER_IO_LATENCY_US   10u

/* ---- the tick's share of the CPU ----
 * The control tick (the ADC interrupt with its entry and return) takes
 * about 780 cycles, 850 at worst, in the register-level twin's count at
 * 168 MHz (make bench: bench-twin). A core clock giving a PWM period fewer
 * than this many cycles does not start the tick (hal_tick_start fails:
 * degraded, no drive): on the 16 MHz HSI of a PLL that did not lock a
 * 40 kHz period has 400 cycles, and the tick would take the whole CPU from
 * the main loop. */
#define FEEDER_TICK_MIN_CYCLES 2000u

/* ---- interrupt priorities (0 most urgent; faults stay at 0) ---- */
#define FEEDER_PRIO_TICK 1u /* ADC JEOC: the control tick */
#define FEEDER_PRIO_IO   2u /* EXTI: the digital inputs' edges, timed before CAN's work */
#define FEEDER_PRIO_CAN  4u

#endif
