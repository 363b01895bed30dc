/* twin_can.c - bxCAN1's registers (RM0090 section 32; registers 32.9, map
 * Table 184) and its operating modes; the mailboxes, filters and FIFOs
 * are twin_can_frames.c, the bus and the error states twin_can_bus.c.
 *
 * Modes (32.4): sleep after reset (SLAK); INRQ requests initialisation
 * (INAK once the frame on the bus, if any, has ended), clearing it
 * requests normal mode (INAK clears after 11 consecutive recessive bits);
 * SLEEP requests sleep likewise; AWUM wakes on bus activity (WKUI). BTR
 * only in initialisation mode; the filter banks writable only in FINIT or
 * while inactive, FM1R/FS1R/FFA1R only in FINIT; a pending mailbox is
 * write-protected. The interrupts: TX (RQCP with TMEIE), RX0/RX1 (FMP,
 * FULL, FOVR), SCE (ERRI, WKUI, SLAKI).
 * Not modelled (stops the run): time-triggered mode (TTCM, TGT), CAN2. */
#include <string.h>

#include "host-sim/twin/twin_can_int.h"

void twin_can_update_irqs(twin_mcu *m)
{
    twin_can *c = &m->can;
    bool tx = (c->ier & IER_TMEIE) && (c->tsr & (TSR_RQCP(0) | TSR_RQCP(1) | TSR_RQCP(2)));
    bool rx0 = ((c->ier & IER_FMPIE0) && c->fmp[0]) || ((c->ier & IER_FFIE0) && (c->rfr[0] & RFR_FULL)) ||
               ((c->ier & IER_FOVIE0) && (c->rfr[0] & RFR_FOVR));
    bool rx1 = ((c->ier & IER_FMPIE1) && c->fmp[1]) || ((c->ier & IER_FFIE1) && (c->rfr[1] & RFR_FULL)) ||
               ((c->ier & IER_FOVIE1) && (c->rfr[1] & RFR_FOVR));
    bool sce = ((c->ier & IER_ERRIE) && (c->msr & MSR_ERRI)) || ((c->ier & IER_WKUIE) && (c->msr & MSR_WKUI)) ||
               ((c->ier & IER_SLKIE) && (c->msr & MSR_SLAKI));
    twin_mcu_irq(m, TWIN_IRQ_CAN1_TX, tx);
    twin_mcu_irq(m, TWIN_IRQ_CAN1_RX0, rx0);
    twin_mcu_irq(m, TWIN_IRQ_CAN1_RX1, rx1);
    twin_mcu_irq(m, TWIN_IRQ_CAN1_SCE, sce);
}

void twin_can_set_mode(twin_mcu *m, int mode)
{
    twin_can *c = &m->can;
    c->mode = mode;
    c->msr &= ~(MSR_INAK | MSR_SLAK);
    if (mode == MODE_INIT) {
        c->msr |= MSR_INAK;
    }
    if (mode == MODE_SLEEP) {
        c->msr |= MSR_SLAK | MSR_SLAKI;
    }
    if (mode == MODE_NORMAL && c->bus_off && !(c->mcr & MCR_ABOM) && c->recovery_armed) {
        c->recover_at = m->now + (twin_time)(128u * 11u) * twin_can_node_bit_tu(m);
        twin_mcu_schedule(m, c->recover_at);
    }
    twin_can_update_irqs(m);
}

/* The mode the software asks for and when it will be acknowledged. */
void twin_can_request_mode(twin_mcu *m)
{
    twin_can *c = &m->can;
    int want = (c->mcr & MCR_INRQ) ? MODE_INIT : (c->mcr & MCR_SLEEP) ? MODE_SLEEP : MODE_NORMAL;
    if (want == c->mode) {
        c->mode_change_at = TWIN_NEVER;
        c->mode_target = want;
        return;
    }
    if (want == MODE_INIT && c->bus_off && !(c->mcr & MCR_ABOM)) {
        c->recovery_armed = true;
    }
    twin_time t = m->now;
    if (c->on_bus && c->bus_busy_until > t) {
        t = c->bus_busy_until; /* the frame on the bus ends first */
    }
    if (want == MODE_NORMAL) {
        t += 11u * twin_can_node_bit_tu(m); /* 11 consecutive recessive bits */
    }
    c->mode_target = want;
    c->mode_change_at = t;
    twin_mcu_schedule(m, t);
}

static void hard_reset(twin_mcu *m, bool keep_bus)
{
    twin_can *c = &m->can;
    twin_can saved = *c;
    memset(c, 0, sizeof *c);
    c->mcr = 0x00010002u;
    c->msr = 0x00000C02u;
    c->tsr = 0x1C000000u;
    c->btr = 0x01230000u;
    c->fmr = 0x2A1C0E01u;
    for (int b = 0; b < 28; b++) {
        c->fr[b][0] = c->fr[b][1] = 0xA5A5A5A5u; /* not initialised by a reset (32.9.5) */
    }
    c->mode = MODE_SLEEP;
    c->mode_change_at = TWIN_NEVER;
    c->mode_target = MODE_SLEEP;
    c->recover_at = TWIN_NEVER;
    c->tx_mailbox = -1;
    /* the bus and its other party are not the chip's */
    c->bus_bitrate = saved.bus_bitrate;
    c->host_acks = saved.host_acks;
    memcpy(c->host_q, saved.host_q, sizeof c->host_q);
    c->host_head = saved.host_head;
    c->host_count = saved.host_count;
    memcpy(c->node_log, saved.node_log, sizeof c->node_log);
    memcpy(c->node_log_t, saved.node_log_t, sizeof c->node_log_t);
    c->node_log_head = saved.node_log_head;
    c->node_log_count = saved.node_log_count;
    c->frames_tx = saved.frames_tx;
    c->frames_rx = saved.frames_rx;
    c->tx_errors = saved.tx_errors;
    c->rx_errors = saved.rx_errors;
    c->bus_off_events = saved.bus_off_events;
    c->recoveries = saved.recoveries;
    c->fifo_overruns = saved.fifo_overruns;
    c->rate_mismatch = saved.rate_mismatch;
    if (keep_bus && saved.on_bus == 2) {
        c->on_bus = 2; /* the host's frame goes on */
        c->on_wire = saved.on_wire;
        c->bus_busy_until = saved.bus_busy_until;
    }
    twin_can_update_irqs(m);
}

void twin_can_reset(twin_mcu *m)
{
    if (m->can.bus_bitrate == 0) {
        m->can.bus_bitrate = 500000;
    }
    hard_reset(m, true);
}

/* ---- registers ---- */

static uint32_t tsr_read(const twin_can *c)
{
    uint32_t v = c->tsr & ~(3u << 24);
    unsigned code = 0;
    for (unsigned mb = 0; mb < 3; mb++) {
        if (c->tsr & TSR_TME(mb)) {
            code = mb;
            break;
        }
    }
    return v | (code << 24);
}

uint32_t twin_can_read(twin_mcu *m, uint32_t off)
{
    twin_can *c = &m->can;
    if (off >= 0x180 && off < 0x1B0) {
        const twin_can_txmb *x = &c->tx[(off - 0x180) / 16];
        switch (off & 0xFu) {
        case 0x0:
            return x->tir;
        case 0x4:
            return x->tdtr;
        case 0x8:
            return x->tdlr;
        default:
            return x->tdhr;
        }
    }
    if (off >= 0x1B0 && off < 0x1D0) {
        const twin_can_rxmb *x = &c->fifo[(off - 0x1B0) / 16][0];
        switch (off & 0xFu) {
        case 0x0:
            return x->rir;
        case 0x4:
            return x->rdtr;
        case 0x8:
            return x->rdlr;
        default:
            return x->rdhr;
        }
    }
    if (off >= 0x240 && off < 0x320) {
        return c->fr[(off - 0x240) / 8][((off - 0x240) / 4) % 2];
    }
    switch (off) {
    case 0x000:
        return c->mcr;
    case 0x004: {
        uint32_t v = c->msr & 0x1Fu;
        v |= (c->on_bus == 1 ? 1u << 8 : 0u) | (c->on_bus == 2 ? 1u << 9 : 0u) | (1u << 10) | (1u << 11);
        return v;
    }
    case 0x008:
        return tsr_read(c);
    case 0x00C:
        return c->rfr[0] | c->fmp[0];
    case 0x010:
        return c->rfr[1] | c->fmp[1];
    case 0x014:
        return c->ier;
    case 0x018:
        return c->esr;
    case 0x01C:
        return c->btr;
    case 0x200:
        return c->fmr;
    case 0x204:
        return c->fm1r;
    case 0x20C:
        return c->fs1r;
    case 0x214:
        return c->ffa1r;
    case 0x21C:
        return c->fa1r;
    default:
        break;
    }
    twin_mcu_stop(m, 0x40006400u + off, "read of CAN1+0x%03X: no such register (RM0090 Table 184)", off);
    return 0;
}

void twin_can_write(twin_mcu *m, uint32_t off, uint32_t v)
{
    twin_can *c = &m->can;
    if (off >= 0x180 && off < 0x1B0) {
        int mb = (int)((off - 0x180) / 16);
        twin_can_txmb *x = &c->tx[mb];
        if (!(c->tsr & TSR_TME(mb))) {
            twin_mcu_log(m, "CAN: mailbox %d written while pending: ignored (write-protected, 32.9.8)", mb);
            return;
        }
        switch (off & 0xFu) {
        case 0x0:
            x->tir = v;
            if (v & TIR_TXRQ) {
                x->order = c->tx_order++;
                c->tsr &= ~(TSR_TME(mb) | TSR_RQCP(mb) | TSR_TXOK(mb) | TSR_ALST(mb) | TSR_TERR(mb));
                twin_can_update_irqs(m);
                if (!c->on_bus) {
                    twin_can_arbitrate(m);
                }
            }
            break;
        case 0x4:
            if (v & (1u << 8)) {
                twin_mcu_stop(m, 0x40006400u + off, "CAN: TGT (time stamp transmission) is not modelled");
            }
            x->tdtr = v & 0xFFFF010Fu;
            break;
        case 0x8:
            x->tdlr = v;
            break;
        default:
            x->tdhr = v;
            break;
        }
        return;
    }
    if (off >= 0x1B0 && off < 0x1D0) {
        return; /* receive mailboxes: read only */
    }
    if (off >= 0x240 && off < 0x320) {
        unsigned b = (off - 0x240) / 8;
        if (!(c->fmr & 1u) && ((c->fa1r >> b) & 1u)) {
            twin_mcu_log(m, "CAN: filter bank %u written while active outside FINIT: ignored (32.7.4)", b);
            return;
        }
        c->fr[b][((off - 0x240) / 4) % 2] = v;
        return;
    }
    switch (off) {
    case 0x000:
        if (v & MCR_RESET) {
            hard_reset(m, true);
            return;
        }
        if (v & MCR_TTCM) {
            twin_mcu_stop(m, 0x40006400u, "CAN: time-triggered communication (TTCM) is not modelled");
        }
        c->mcr = v & 0x000100FFu;
        twin_can_request_mode(m);
        return;
    case 0x004:
        c->msr &= ~(v & (MSR_ERRI | MSR_WKUI | MSR_SLAKI));
        twin_can_update_irqs(m);
        return;
    case 0x008:
        for (int mb = 0; mb < 3; mb++) {
            if (v & TSR_RQCP(mb)) {
                c->tsr &= ~(TSR_RQCP(mb) | TSR_TXOK(mb) | TSR_ALST(mb) | TSR_TERR(mb));
            }
            if ((v & TSR_ABRQ(mb)) && !(c->tsr & TSR_TME(mb))) {
                if (c->on_bus == 1 && c->tx_mailbox == mb) {
                    c->tsr |= TSR_ABRQ(mb); /* on the bus: ends with this attempt */
                } else {
                    twin_can_complete_mailbox(m, mb, false, false, false);
                }
            }
        }
        twin_can_update_irqs(m);
        return;
    case 0x00C:
    case 0x010: {
        unsigned f = off == 0x00C ? 0 : 1;
        c->rfr[f] &= ~(v & (RFR_FULL | RFR_FOVR));
        if ((v & RFR_RFOM) && c->fmp[f]) {
            c->fifo[f][0] = c->fifo[f][1];
            c->fifo[f][1] = c->fifo[f][2];
            c->fmp[f]--;
        }
        twin_can_update_irqs(m);
        return;
    }
    case 0x014:
        c->ier = v & 0x00038F7Fu;
        twin_can_update_irqs(m);
        return;
    case 0x018:
        c->esr = (c->esr & ~0x70u) | (v & 0x70u); /* LEC only */
        return;
    case 0x01C:
        if (c->mode != MODE_INIT) {
            twin_mcu_log(m, "CAN: BTR written outside initialisation mode: ignored (32.9.7)");
            return;
        }
        c->btr = v & 0xC37F03FFu;
        c->node_bitrate = twin_can_node_bitrate(m);
        return;
    case 0x200:
        c->fmr = (c->fmr & ~0x3F01u) | (v & 0x3F01u);
        if (((c->fmr >> 8) & 0x3Fu) > 28) {
            twin_mcu_stop(m, 0x40006600u, "CAN: CAN2SB %u beyond the 28 banks", (c->fmr >> 8) & 0x3Fu);
        }
        return;
    case 0x204:
    case 0x20C:
    case 0x214: {
        if (!(c->fmr & 1u)) {
            twin_mcu_log(m, "CAN: filter configuration written outside FINIT: ignored (32.9.11-13)");
            return;
        }
        uint32_t *r = off == 0x204 ? &c->fm1r : off == 0x20C ? &c->fs1r : &c->ffa1r;
        *r = v & 0x0FFFFFFFu;
        return;
    }
    case 0x21C:
        c->fa1r = v & 0x0FFFFFFFu;
        return;
    default:
        break;
    }
    twin_mcu_stop(m, 0x40006400u + off, "write of CAN1+0x%03X: no such register (RM0090 Table 184)", off);
}
