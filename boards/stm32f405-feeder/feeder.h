/* feeder.h - what the board's modules offer each other (not the HAL). */
#ifndef FEEDER_FEEDER_H
#define FEEDER_FEEDER_H

#include <stdbool.h>
#include <stdint.h>

#include "boards/stm32f4/regs_adc.h"

/* pins.c. INIT: every pin of the board; the eight gate-driver inputs as
 * GPIO outputs driven low (all switches off) until the timers own them. */
void feeder_pins_init(void);
/* INIT, once the timers drive their outputs inactive: bridge pins and
 * break inputs to the timers' alternate functions. */
void feeder_pins_bridge_to_timers(void);
/* Any context: the break net is low (active) at either timer's input. */
bool feeder_break_input_active(void);

/* hal_adc.c. TICK: latch this period's conversions from the injected data
 * registers. */
void feeder_adc_capture(const stm32f4_adc_regs *adc);

/* io.c. INIT, after feeder_pins_init and the timebase: the inputs' EXTI
 * lines and interrupts (hal_io.h). */
void feeder_io_init(void);

/* hal_can.c. INIT: the CAN device, stopped. */
void feeder_can_init(void);

/* hal_tick.c. Any context: ticks whose function ran past the next
 * period's samples (a diagnostic; counts since hal_tick_start). */
uint32_t feeder_tick_overruns(void);

#endif
