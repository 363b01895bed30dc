/* edge_in.h - digital inputs timed at their edges (hal_io.h's inputs on an
 * STM32F4): each input a GPIO pin whose EXTI line fires on both edges; the
 * interrupt reads a free-running 1 MHz count (TIM2 on the reference
 * board: hal_time_us) and the pins' levels, and queues one edge per line
 * that fired; hal_io_edge_take drains the queue in BACKGROUND.
 *
 * The queue is single-producer (the edge interrupt: every EXTI vector the
 * inputs use has the same priority, so they never preempt each other),
 * single-consumer (BACKGROUND): the producer writes an entry, then the
 * head; the consumer reads the entry, then moves the tail; each index one
 * aligned word, so neither needs a mask. A full queue drops the new edge
 * and counts it; the next edge queued carries HAL_IO_EDGE_LOST.
 *
 * The interrupt clears a line's pending bit before it reads the pin, so an
 * edge after the read pends the line again and is seen: a pulse shorter
 * than the interrupt's latency shows as two edges of the same level (the
 * second read sees where the pin went back), never as none.
 *
 * The board gives its pins and the register blocks (drivers take the
 * pointers; the host tests give fake ones). */
#ifndef STM32F4_EDGE_IN_H
#define STM32F4_EDGE_IN_H

#include <stdbool.h>
#include <stdint.h>

#include "boards/stm32f4/regs_exti.h"
#include "boards/stm32f4/regs_gpio.h"
#include "hal/hal_io.h"

enum { STM32F4_EDGE_QUEUE = 64 }; /* a power of two, >= HAL_IO_EDGE_QUEUE_MIN */

typedef struct {
    uint8_t port; /* GPIO_PORT_*, or 0xFF: the board has no such input */
    uint8_t pin;  /* 0..15: its EXTI line; one port per line */
} stm32f4_edge_pin;

typedef struct {
    stm32f4_exti_regs *exti;
    stm32f4_syscfg_regs *syscfg;
    stm32f4_gpio_regs *gpio[9]; /* by port: those the pins use */
    const reg32 *clock_us;      /* the free-running 1 MHz count */
    stm32f4_edge_pin pin[HAL_IO_INPUTS];
} stm32f4_edge_in;

/* INIT, the GPIO ports' and SYSCFG's clocks on, the pins configured as
 * inputs. Selects each pin's port for its EXTI line, triggers on both
 * edges, clears what is pending, unmasks the lines. The EXTI interrupts
 * are the board's to enable (their priority below the tick's). */
void stm32f4_edge_in_init(const stm32f4_edge_in *e);

/* The EXTI lines the inputs use (bit n: line n). */
uint32_t stm32f4_edge_in_lines(const stm32f4_edge_in *e);

/* The edge interrupt (any of the inputs' EXTI vectors): queues an edge for
 * each input whose line is pending, at one time for all. */
void stm32f4_edge_in_isr(const stm32f4_edge_in *e);

/* Any context: the inputs' levels now (bit n: input n). */
uint32_t stm32f4_edge_in_levels(const stm32f4_edge_in *e);

/* The queue (any board of the family may fill it: qemu-netduinoplus2's
 * stand-in does). Producer: one interrupt context. */
void stm32f4_edge_push(uint32_t t_us, unsigned input, unsigned level);

/* For the host tests: empties the queue and the counters. */
void stm32f4_edge_reset(void);

#endif
