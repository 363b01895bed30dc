/* hal_io.h - the machine's digital I/O: the part-presence sensors at the
 * track (light gates), the machine's enable, two recipe-select inputs,
 * and two outputs (ready, the hopper).
 *
 * Levels are the terminal's, never inverted by the HAL: an input is 1
 * while it is energized (24 V on its terminal: the sensor's output on), 0
 * otherwise, an unwired input included (the input stage pulls it down).
 * Part sensors are to be wired dark-on (output on while a part blocks the
 * beam), so 1 = a part under the gate. An output at 1 is switched on (24 V
 * on its terminal); every output is 0 from reset, after hal_board_init,
 * and whenever the board is in reset or its fault handler ran, so a dead
 * controller reads as not ready and runs no hopper (the ready output is
 * therefore fail-safe: on means ready, off means fault or no power).
 *
 * Edges. The board watches every input and records each transition it
 * sees, raw (no filtering: chatter shows as more edges), with its time on
 * the hal_time_us() clock, into a queue of at least HAL_IO_EDGE_QUEUE_MIN
 * edges that BACKGROUND drains with hal_io_edge_take(). A part's passage
 * at a gate is a pair of edges: the leading edge (0 -> 1, the part reaches
 * the beam) and the trailing edge (1 -> 0, its tail leaves it); the
 * firmware pairs and debounces them (firmware/app/io.h: chatter from a
 * part vibrating at the beam's edge, a contact that bounces), so nothing
 * of a gate event runs in the tick. Where the board takes the edge and how
 * exactly it times it is the board's (hal_io_info: the resolution and the
 * worst latency of the timestamp; each board's README has its pins):
 *   stm32f405-feeder  EXTI on both edges; the EXTI interrupt (below the
 *                     tick) reads TIM2's 1 MHz count: 1 us, late by at
 *                     most the interrupt's entry plus one tick (the tick
 *                     preempts it), 10 us stated
 *   host-sim          the track simulation's exact crossing time, rounded
 *                     down to the us
 *   qemu-netduinoplus2  no GPIO under QEMU: a stand-in register the tests
 *                     write over the SLCAN line; timed on TIM5 (1 us) when
 *                     the write is handled
 * An edge whose level equals the previous one's (a pulse shorter than the
 * board could see both of its transitions) is still an edge: something
 * happened. When the queue is full a new edge is dropped and counted
 * (hal_io_edges_lost); the next edge taken carries HAL_IO_EDGE_LOST, and
 * hal_io_inputs() gives the levels now, so the firmware resynchronises.
 *
 * Contexts: hal_io_inputs, hal_io_outputs, hal_io_edges_lost: any;
 * hal_io_edge_take, hal_io_set_outputs, hal_io_info: BACKGROUND only (one
 * consumer: firmware/app/io.c). None blocks; none is called from TICK by
 * the firmware. */
#ifndef HAL_IO_H
#define HAL_IO_H

#include <stdbool.h>
#include <stdint.h>

/* The inputs (bit n of hal_io_inputs() is input n). */
enum {
    HAL_IO_IN_GATE1 = 0,   /* the part sensor at the track's end (track full when it stays blocked) */
    HAL_IO_IN_GATE2 = 1,   /* a second part sensor upstream of it (level control; with GATE1, the speed) */
    HAL_IO_IN_ENABLE = 2,  /* the machine's enable */
    HAL_IO_IN_RECIPE0 = 3, /* recipe select, bit 0 (optional) */
    HAL_IO_IN_RECIPE1 = 4, /* recipe select, bit 1 (optional) */
    HAL_IO_INPUTS = 5,
};
#define HAL_IO_INPUTS_MASK 0x1Fu

/* The outputs (bit n of hal_io_set_outputs' masks is output n). */
enum {
    HAL_IO_OUT_READY = 0,  /* on: the feeder is ready (no fault); off: fault, reset or no power */
    HAL_IO_OUT_HOPPER = 1, /* on: the hopper (the bowl's feeder) runs */
    HAL_IO_OUTPUTS = 2,
};
#define HAL_IO_OUTPUTS_MASK 0x03u

/* Every board's edge queue holds at least this many edges (32 edges: 16
 * passages, 16 s of a gate at 60 parts/min with the background stalled). */
enum { HAL_IO_EDGE_QUEUE_MIN = 32 };

#define HAL_IO_EDGE_LOST 0x01u /* edges were lost (queue full) before this one */

typedef struct {
    uint32_t t_us; /* hal_time_us() at the transition (hal_io_info: resolution, latency) */
    uint8_t input; /* HAL_IO_IN_* */
    uint8_t level; /* the input's level just after it: 0 or 1 */
    uint8_t flags; /* HAL_IO_EDGE_* */
} hal_io_edge;

typedef struct {
    uint32_t inputs;        /* bit n: input n exists on this board (a terminal, a stand-in) */
    uint32_t outputs;       /* bit n: output n exists */
    uint32_t resolution_us; /* an edge's t_us is a multiple of this (>= 1) */
    uint32_t latency_us;    /* and at most this late (the edge happened in [t_us - latency_us, t_us]) */
    uint32_t queue;         /* the edge queue's depth (>= HAL_IO_EDGE_QUEUE_MIN) */
} hal_io_info;

/* Any context. The inputs' levels now (bit n: input n; 0 for an input the
 * board does not have). */
uint32_t hal_io_inputs(void);

/* BACKGROUND. The oldest edge not yet taken into *e: true, or false if
 * there is none (*e untouched). Edges of all inputs come in the order the
 * board saw them. */
bool hal_io_edge_take(hal_io_edge *e);

/* Any context. Edges dropped because the queue was full, since
 * hal_board_init (wraps). */
uint32_t hal_io_edges_lost(void);

/* BACKGROUND. Sets the outputs in mask (HAL_IO_OUTPUTS_MASK bits; others
 * ignored) to the bits of levels; the others keep their level. Effective
 * at once (one register write on a board). */
void hal_io_set_outputs(uint32_t mask, uint32_t levels);

/* Any context. The outputs as driven now. */
uint32_t hal_io_outputs(void);

/* BACKGROUND (after hal_board_init). What this board has, and how it
 * times an edge. */
void hal_io_get_info(hal_io_info *info);

#endif
