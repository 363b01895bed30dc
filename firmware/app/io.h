/* io.h - the machine's inputs and outputs for the application: the HAL's
 * raw, timestamped edges (hal/hal_io.h) debounced into the edges the
 * application acts on, the debounced levels, the outputs, the counters.
 *
 * Debouncing happens here, in BACKGROUND, on the HAL's raw edges (no board
 * filters). A burst of raw edges that leaves an input at a new level
 * becomes one edge once the input has held that level for the debounce
 * time (the configuration's io_debounce_ms, 0..100 ms, default 5 ms)
 * since the burst's last raw edge. The edge carries the time of the
 * burst's first raw edge (t_us: the part first reached the beam, or first
 * cleared it), so debouncing delays an edge by the debounce time after
 * its last bounce but never biases its time; with a part whose vibration
 * makes the beam chatter as it crosses, leading and trailing edges are
 * biased alike, and a passage's duration (trailing t_us - leading t_us)
 * not at all. A burst that ends at the old level, held for the debounce
 * time, is a glitch: counted, no edge. The time is a multiple of the
 * board's resolution and at most its latency late (hal_io_get_info).
 *
 * 5 ms: longer than the chatter of a part at the beam's edge, which lasts
 * a few drive periods (4 ms at 250 Hz) as the part's vibration (16 um at
 * 150 V) carries it to and fro across the beam, and far shorter than a
 * part or a gap passes (a 5 mm part at 50 mm/s: 100 ms).
 *
 * Edges lost by the HAL (its queue full) or never seen (a level that
 * changed with no edge queued, as it stays for two polls) are repaired
 * from the levels: the input's level is taken as it is, and the next edge
 * carries IO_EDGE_LOST (its t_us is the poll's time, not the edge's).
 *
 * The application's consumer (gate counting, track control) registers one
 * function at INIT (io_set_consumer), called from io_poll for every
 * confirmed edge, in the order confirmed (for one input, in time order).
 *
 * Contexts: io_init INIT; everything else BACKGROUND (io_poll every 1 ms
 * from app_poll). Nothing here runs in the tick. */
#ifndef FW_IO_H
#define FW_IO_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_io.h"

#define IO_EDGE_LOST 0x01u /* edges were lost before or in this burst: t_us is the poll's time */

typedef struct {
    uint32_t t_us;       /* the burst's first raw edge, hal_time_us() clock */
    uint32_t settled_us; /* its last raw edge: the input has held its level since */
    uint8_t input;       /* HAL_IO_IN_* */
    uint8_t level;       /* the new level (0 or 1) */
    uint8_t bounces;     /* raw edges in the burst beyond the first (saturates at 255) */
    uint8_t flags;       /* IO_EDGE_* */
} io_edge;

typedef void (*io_edge_fn)(void *ctx, const io_edge *e);

typedef struct {
    uint32_t levels;                  /* the debounced levels, bit n: input n */
    uint32_t raw;                     /* the levels as the HAL reads them now */
    uint32_t outputs;                 /* as driven */
    uint32_t present;                 /* the inputs the board has (hal_io_info) */
    uint32_t edges;                   /* confirmed edges, all inputs, since io_init (wraps) */
    uint32_t edges_in[HAL_IO_INPUTS]; /* the same per input */
    uint32_t raw_edges;               /* raw edges taken from the HAL */
    uint32_t glitches;                /* bursts that ended at the old level */
    uint32_t lost;                    /* edges the HAL dropped, and levels repaired without an edge */
} io_stats;

/* INIT (after cfg_init). Takes the levels as they are (no edge for them),
 * outputs off, counters zero, no consumer. */
void io_init(void);

/* INIT. The one consumer of the confirmed edges (NULL: none). */
void io_set_consumer(io_edge_fn fn, void *ctx);

/* BACKGROUND, every 1 ms: drains the HAL's edges (at most
 * IO_DRAIN_PER_POLL per call, the rest at the next), confirms the bursts
 * that have held for the debounce time, calls the consumer. */
enum { IO_DRAIN_PER_POLL = 64 };
void io_poll(void);

/* BACKGROUND. The debounced level of an input (false for one out of range). */
bool io_level(unsigned input);

/* BACKGROUND. Sets the outputs in mask to levels (hal_io_set_outputs). */
void io_set_outputs(uint32_t mask, uint32_t levels);

/* BACKGROUND. */
void io_get_stats(io_stats *s);

#endif
