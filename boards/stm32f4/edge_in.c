/* edge_in.c - see edge_in.h. hal_io_edge_take and hal_io_edges_lost are
 * the family's: every STM32F4 board's edges go through this queue. */
#include "boards/stm32f4/edge_in.h"

static struct {
    hal_io_edge q[STM32F4_EDGE_QUEUE];
    volatile uint32_t head; /* written by the producer only */
    volatile uint32_t tail; /* written by the consumer only */
    volatile uint32_t lost; /* the producer's */
    volatile bool lost_pending;
} Q;

_Static_assert((STM32F4_EDGE_QUEUE & (STM32F4_EDGE_QUEUE - 1)) == 0, "a power of two");
_Static_assert((int)STM32F4_EDGE_QUEUE >= (int)HAL_IO_EDGE_QUEUE_MIN, "hal_io.h: at least 32 edges");

void stm32f4_edge_reset(void)
{
    Q.head = Q.tail = Q.lost = 0;
    Q.lost_pending = false;
}

void stm32f4_edge_push(uint32_t t_us, unsigned input, unsigned level)
{
    uint32_t h = Q.head;
    if (h - Q.tail >= STM32F4_EDGE_QUEUE) {
        Q.lost = Q.lost + 1u;
        Q.lost_pending = true;
        return;
    }
    hal_io_edge *e = &Q.q[h & (STM32F4_EDGE_QUEUE - 1u)];
    e->t_us = t_us;
    e->input = (uint8_t)input;
    e->level = (uint8_t)(level ? 1u : 0u);
    e->flags = Q.lost_pending ? HAL_IO_EDGE_LOST : 0u;
    Q.lost_pending = false;
    __asm volatile("" ::: "memory"); /* the entry before the head (one core: program order is enough) */
    Q.head = h + 1u;
}

bool hal_io_edge_take(hal_io_edge *e)
{
    uint32_t t = Q.tail;
    if (t == Q.head) {
        return false;
    }
    *e = Q.q[t & (STM32F4_EDGE_QUEUE - 1u)];
    __asm volatile("" ::: "memory"); /* the entry read before the slot is given back */
    Q.tail = t + 1u;
    return true;
}

uint32_t hal_io_edges_lost(void)
{
    return Q.lost;
}

static bool present(const stm32f4_edge_pin *p)
{
    return p->port < 9u && p->pin < 16u;
}

uint32_t stm32f4_edge_in_lines(const stm32f4_edge_in *e)
{
    uint32_t lines = 0;
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        if (present(&e->pin[i])) {
            lines |= 1u << e->pin[i].pin;
        }
    }
    return lines;
}

void stm32f4_edge_in_init(const stm32f4_edge_in *e)
{
    uint32_t lines = stm32f4_edge_in_lines(e);
    reg_clr(&e->exti->IMR, lines); /* no interrupt while the lines are set up */
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        const stm32f4_edge_pin *p = &e->pin[i];
        if (present(p)) {
            unsigned shift = 4u * (p->pin & 3u);
            reg_mod(&e->syscfg->EXTICR[p->pin >> 2], 0xFu << shift, (uint32_t)p->port << shift);
        }
    }
    reg_set(&e->exti->RTSR, lines);
    reg_set(&e->exti->FTSR, lines);
    reg_clr(&e->exti->EMR, lines);
    reg_wr(&e->exti->PR, lines); /* whatever the set-up made pend */
    stm32f4_edge_reset();
    reg_set(&e->exti->IMR, lines);
}

uint32_t stm32f4_edge_in_levels(const stm32f4_edge_in *e)
{
    uint32_t idr[9] = {0};
    uint32_t read = 0, levels = 0;
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        const stm32f4_edge_pin *p = &e->pin[i];
        if (!present(p)) {
            continue;
        }
        if (!(read & (1u << p->port))) {
            idr[p->port] = reg_rd(&e->gpio[p->port]->IDR);
            read |= 1u << p->port;
        }
        levels |= ((idr[p->port] >> p->pin) & 1u) << i;
    }
    return levels;
}

void stm32f4_edge_in_isr(const stm32f4_edge_in *e)
{
    uint32_t t = reg_rd(e->clock_us);
    uint32_t pending = reg_rd(&e->exti->PR) & stm32f4_edge_in_lines(e);
    reg_wr(&e->exti->PR, pending); /* first: an edge from here on pends again */
    if (pending == 0) {
        return;
    }
    uint32_t levels = stm32f4_edge_in_levels(e);
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        const stm32f4_edge_pin *p = &e->pin[i];
        if (present(p) && (pending >> p->pin) & 1u) {
            stm32f4_edge_push(t, i, (levels >> i) & 1u);
        }
    }
}
