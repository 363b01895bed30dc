/* io.c - see io.h. */
#include "firmware/app/io.h"

#include "firmware/base/assert.h"
#include "firmware/store/config.h"
#include "hal/hal_io.h"
#include "hal/hal_time.h"

/* One input's debouncer. A burst starts at the first raw edge that leaves
 * the debounced level and lasts while raw edges keep coming less than the
 * debounce time apart. */
typedef struct {
    uint32_t first_us, last_us; /* the burst's first and last raw edge */
    uint8_t raw;                /* the level after the last raw edge */
    uint8_t level;              /* the debounced level */
    uint8_t bounces;            /* raw edges in the burst beyond the first */
    bool in_burst;
    bool lost;     /* an edge was lost in or before the burst */
    bool mismatch; /* the HAL's level differed from raw at the last poll with no edge */
} debouncer;

typedef struct {
    debouncer d[HAL_IO_INPUTS];
    io_edge_fn fn;
    void *ctx;
    uint32_t present;
    uint32_t outputs;
    uint32_t edges, raw_edges, glitches, lost;
    uint32_t edges_in[HAL_IO_INPUTS];
    uint32_t hal_lost_seen; /* hal_io_edges_lost() at the last poll */
} io_state;

static io_state IO; /* BACKGROUND only */

void io_init(void)
{
    hal_io_info info;
    hal_io_get_info(&info);
    /* the board's promise (hal_io.h) */
    FW_ASSERT(info.resolution_us >= 1u && info.queue >= HAL_IO_EDGE_QUEUE_MIN);
    uint32_t now = hal_io_inputs();
    IO = (io_state){0};
    IO.present = info.inputs & HAL_IO_INPUTS_MASK;
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        IO.d[i].raw = IO.d[i].level = (uint8_t)((now >> i) & 1u);
    }
    /* edges queued before now are history: the levels above stand for them */
    hal_io_edge e;
    for (unsigned n = 0; n < 4u * HAL_IO_EDGE_QUEUE_MIN && hal_io_edge_take(&e); n++) {
    }
    IO.hal_lost_seen = hal_io_edges_lost();
    io_set_outputs(HAL_IO_OUTPUTS_MASK, 0);
}

void io_set_consumer(io_edge_fn fn, void *ctx)
{
    FW_ASSERT(fn != 0 || ctx == 0); /* no context without its function */
    IO.fn = fn;
    IO.ctx = ctx;
}

/* A raw edge of input i at t. */
static void raw_edge(debouncer *d, uint32_t t, unsigned level, bool lost)
{
    IO.raw_edges++;
    d->raw = (uint8_t)level;
    d->last_us = t;
    d->lost |= lost;
    d->mismatch = false;
    if (!d->in_burst) {
        d->in_burst = true;
        d->first_us = t;
        d->bounces = 0;
    } else if (d->bounces < 255u) {
        d->bounces++;
    }
}

/* Ends input i's burst if it has held for debounce_us by now. */
static void settle(unsigned i, uint32_t now, uint32_t debounce_us)
{
    debouncer *d = &IO.d[i];
    /* signed: an edge timed a little after now (a board's clock read
     * before the edge's) is young, not 71 minutes old */
    if (!d->in_burst || (int32_t)(now - d->last_us) < (int32_t)debounce_us) {
        return;
    }
    d->in_burst = false;
    if (d->raw == d->level) {
        IO.glitches++;
        d->lost = false; /* back where it was: nothing to repair */
        return;
    }
    d->level = d->raw;
    io_edge e = {
        .t_us = d->first_us,
        .settled_us = d->last_us,
        .input = (uint8_t)i,
        .level = d->level,
        .bounces = d->bounces,
        .flags = d->lost ? IO_EDGE_LOST : 0u,
    };
    d->lost = false;
    IO.edges++;
    IO.edges_in[i]++;
    if (IO.fn) {
        IO.fn(IO.ctx, &e);
    }
}

void io_poll(void)
{
    /* the levels first: an edge that happens after this read is queued
     * by the time the queue is drained, or seen at the next poll */
    uint32_t levels = hal_io_inputs();
    uint32_t lost_now = hal_io_edges_lost();
    hal_io_edge e;
    uint32_t taken = 0;
    bool drained = true;
    for (unsigned n = 0; n < IO_DRAIN_PER_POLL; n++) {
        if (!hal_io_edge_take(&e)) {
            break;
        }
        taken |= 1u << (e.input & 31u);
        if (e.input < HAL_IO_INPUTS) {
            raw_edge(&IO.d[e.input], e.t_us, e.level ? 1u : 0u, (e.flags & HAL_IO_EDGE_LOST) != 0);
        }
        drained = n + 1u < IO_DRAIN_PER_POLL;
    }
    if (lost_now != IO.hal_lost_seen) {
        /* the HAL counts drops; which input lost one it does not say: every
         * input is checked against its level below */
        IO.lost += lost_now - IO.hal_lost_seen;
        IO.hal_lost_seen = lost_now;
        for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
            IO.d[i].lost = true;
        }
    }
    uint32_t now = hal_time_us();
    /* a level with no edge to explain it, twice in a row (once could be an
     * edge on its way into the queue): an edge never seen, taken as at now */
    for (unsigned i = 0; i < HAL_IO_INPUTS && drained; i++) {
        debouncer *d = &IO.d[i];
        unsigned l = (levels >> i) & 1u;
        if (l == d->raw || (taken >> i) & 1u) {
            d->mismatch = false;
        } else if (!d->mismatch) {
            d->mismatch = true;
        } else {
            IO.lost++;
            raw_edge(d, now, l, true);
        }
    }
    uint32_t debounce_us = (uint32_t)cfg_get(CFG_IO_DEBOUNCE_MS) * 1000u;
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        settle(i, now, debounce_us);
    }
}

bool io_level(unsigned input)
{
    return input < HAL_IO_INPUTS && IO.d[input].level != 0;
}

void io_set_outputs(uint32_t mask, uint32_t levels)
{
    mask &= HAL_IO_OUTPUTS_MASK;
    IO.outputs = (IO.outputs & ~mask) | (levels & mask);
    hal_io_set_outputs(mask, levels);
}

void io_get_stats(io_stats *s)
{
    FW_ASSERT(s != 0);
    *s = (io_stats){0};
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        s->levels |= (uint32_t)IO.d[i].level << i;
        s->edges_in[i] = IO.edges_in[i];
    }
    s->raw = hal_io_inputs();
    s->outputs = hal_io_outputs();
    s->present = IO.present;
    s->edges = IO.edges;
    s->raw_edges = IO.raw_edges;
    s->glitches = IO.glitches;
    s->lost = IO.lost;
}
