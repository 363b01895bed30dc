/* twin_exti.c - the external interrupt controller, lines 0-15 (the GPIO
 * lines; RM0090 12.2.5, 12.3, registers 12.3.1-12.3.6) and the system
 * configuration controller's registers (9.2: EXTICR1-4 select each line's
 * port, 9.2.3-9.2.6).
 *
 * A line sees its pin's level on the input path (twin_mcu_pin_level: what
 * the chip or the board drives, else the pull), of the port EXTICR selects;
 * a rising (RTSR) or falling (FTSR) change of it sets the line's pending
 * bit (PR, rc_w1), as does a 1 written to SWIER; a pending, unmasked (IMR)
 * line raises its interrupt: EXTI0..4 each their own (6..10), EXTI9_5
 * (23), EXTI15_10 (40). The levels are sampled when the chip's pins may
 * have changed: a GPIO write, an EXTI or SYSCFG write, and the board's
 * twin_exti_sample after it changes what it drives. A line is watched
 * only while one of its triggers is set (a reselected port starts from its
 * present level, no edge). Reset values: all 0 (12.3, 9.2). */
#include <string.h>

#include "host-sim/twin/twin_mcu.h"

void twin_exti_reset(twin_mcu *m)
{
    memset(&m->exti, 0, sizeof m->exti);
    memset(&m->syscfg, 0, sizeof m->syscfg);
}

static unsigned line_port(const twin_mcu *m, unsigned line)
{
    return (m->syscfg.exticr[line >> 2] >> (4u * (line & 3u))) & 0xFu;
}

/* The lines' levels now, for the lines in mask. */
static uint32_t levels(twin_mcu *m, uint32_t mask)
{
    uint32_t v = 0;
    for (unsigned l = 0; l < 16; l++) {
        if (!((mask >> l) & 1u)) {
            continue;
        }
        unsigned port = line_port(m, l);
        if (port > 8u) {
            continue; /* no such port: reads 0 */
        }
        unsigned mode = (m->gpio[port].moder >> (2 * l)) & 3u;
        if (mode != 3u && twin_mcu_pin_level(m, port, l) > 0) {
            v |= 1u << l;
        }
    }
    return v;
}

static void irqs(twin_mcu *m)
{
    uint32_t p = m->exti.pr & m->exti.imr;
    static const struct {
        uint32_t lines;
        unsigned irq;
    } groups[] = {
        {1u << 0, 6}, {1u << 1, 7}, {1u << 2, 8}, {1u << 3, 9}, {1u << 4, 10}, {0x03E0u, 23}, {0xFC00u, 40},
    };
    for (size_t i = 0; i < sizeof groups / sizeof groups[0]; i++) {
        twin_mcu_irq(m, groups[i].irq, (p & groups[i].lines) != 0);
    }
}

void twin_exti_sample(twin_mcu *m)
{
    uint32_t watched = (m->exti.rtsr | m->exti.ftsr) & 0xFFFFu;
    uint32_t now = levels(m, watched);
    uint32_t was = m->exti.last & watched;
    uint32_t edges = ((now & ~was & m->exti.rtsr) | (~now & was & m->exti.ftsr)) & watched;
    m->exti.last = now;
    if (edges) {
        m->exti.pr |= edges;
        m->exti.edges += (unsigned)__builtin_popcount(edges);
        irqs(m);
    }
}

uint32_t twin_exti_read(twin_mcu *m, uint32_t off)
{
    twin_exti *e = &m->exti;
    switch (off) {
    case 0x00:
        return e->imr;
    case 0x04:
        return e->emr;
    case 0x08:
        return e->rtsr;
    case 0x0C:
        return e->ftsr;
    case 0x10:
        return e->swier;
    case 0x14:
        return e->pr;
    default:
        twin_mcu_stop(m, 0x40013C00u + off, "read of EXTI+0x%02X: no such register", off);
        return 0;
    }
}

void twin_exti_write(twin_mcu *m, uint32_t off, uint32_t v)
{
    twin_exti *e = &m->exti;
    /* lines 16-22 (PVD, RTC, USB, Ethernet) are not modelled: the image
     * must not use them */
    if (off <= 0x10 && (v & ~0xFFFFu)) {
        twin_mcu_stop(m, 0x40013C00u + off, "EXTI+0x%02X = 0x%08X: lines 16-22 are not modelled", off, v);
        return;
    }
    uint32_t before = (e->rtsr | e->ftsr) & 0xFFFFu;
    switch (off) {
    case 0x00:
        e->imr = v;
        break;
    case 0x04:
        e->emr = v;
        break;
    case 0x08:
        e->rtsr = v;
        break;
    case 0x0C:
        e->ftsr = v;
        break;
    case 0x10:
        /* a 1 sets the pending bit (and SWIER's), for an unmasked line */
        e->swier |= v & e->imr;
        e->pr |= v & e->imr;
        break;
    case 0x14:
        e->pr &= ~v & 0x7FFFFFu;
        e->swier &= ~v;
        break;
    default:
        twin_mcu_stop(m, 0x40013C00u + off, "write of EXTI+0x%02X: no such register", off);
        return;
    }
    /* a line that starts being watched starts from its level: no edge */
    uint32_t fresh = ((e->rtsr | e->ftsr) & 0xFFFFu) & ~before;
    if (fresh) {
        e->last = (e->last & ~fresh) | (levels(m, fresh) & fresh);
    }
    twin_exti_sample(m);
    irqs(m);
}

uint32_t twin_syscfg_read(twin_mcu *m, uint32_t off)
{
    twin_syscfg *s = &m->syscfg;
    switch (off) {
    case 0x00:
        return s->memrmp;
    case 0x04:
        return s->pmc;
    case 0x08:
    case 0x0C:
    case 0x10:
    case 0x14:
        return s->exticr[(off - 0x08) >> 2];
    case 0x20:
        return s->cmpcr;
    default:
        twin_mcu_stop(m, 0x40013800u + off, "read of SYSCFG+0x%02X: no such register", off);
        return 0;
    }
}

void twin_syscfg_write(twin_mcu *m, uint32_t off, uint32_t v)
{
    twin_syscfg *s = &m->syscfg;
    switch (off) {
    case 0x08:
    case 0x0C:
    case 0x10:
    case 0x14: {
        unsigned k = (off - 0x08) >> 2;
        s->exticr[k] = v & 0xFFFFu;
        /* a line given another port starts from that pin's level */
        uint32_t lines = 0xFu << (4u * k);
        m->exti.last = (m->exti.last & ~lines) | (levels(m, lines & ((m->exti.rtsr | m->exti.ftsr) & 0xFFFFu)));
        break;
    }
    case 0x00:
    case 0x04:
    case 0x20:
        /* memory remap, the Ethernet PHY interface, the I/O compensation
         * cell: nothing the board uses; stop rather than pretend */
        twin_mcu_stop(m, 0x40013800u + off, "write of SYSCFG+0x%02X: not modelled (only EXTICR1-4)", off);
        return;
    default:
        twin_mcu_stop(m, 0x40013800u + off, "write of SYSCFG+0x%02X: no such register", off);
        return;
    }
}
