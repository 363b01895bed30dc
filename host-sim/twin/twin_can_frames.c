/* twin_can_frames.c - bxCAN1's frames inside the controller (RM0090
 * 32.7): the three transmit mailboxes and the choice of the next one
 * (TXFP = 1: request order, else the lowest identifier), and reception:
 * the filter banks (mask or list, 16 or 32 bit, FIFO assignment,
 * activation; matching priority 32-bit, then list, then the lowest
 * filter number; FMI counted per FIFO over every bank assigned to it)
 * into two 3-deep FIFOs (FMP, FULL, FOVR: RFLM keeps the old frames, else
 * the newest overwrites the last). */
#include "host-sim/twin/twin_can_int.h"

/* ---- filters ---- */

static uint32_t frame_word32(const twin_can_frame *f)
{
    if (f->ext) {
        return (f->id << 3) | 4u | (f->rtr ? 2u : 0u);
    }
    return (f->id << 21) | (f->rtr ? 2u : 0u);
}

static uint32_t frame_half16(const twin_can_frame *f)
{
    if (f->ext) {
        return ((f->id >> 18) << 5) | (f->rtr ? 0x10u : 0u) | 0x8u | ((f->id >> 15) & 7u);
    }
    return (f->id << 5) | (f->rtr ? 0x10u : 0u);
}

/* Filter numbers a bank takes in its FIFO's numbering. */
static unsigned bank_filters(const twin_can *c, unsigned b)
{
    bool scale32 = (c->fs1r >> b) & 1u, list = (c->fm1r >> b) & 1u;
    return scale32 ? (list ? 2u : 1u) : (list ? 4u : 2u);
}

/* Accepted: the FIFO and the filter match index; -1 if no filter passes. */
static int filter(const twin_can *c, const twin_can_frame *f, unsigned *fmi)
{
    unsigned banks = (c->fmr >> 8) & 0x3Fu;
    if (banks > 28) {
        banks = 28;
    }
    uint32_t w32 = frame_word32(f), h16 = frame_half16(f);
    for (int pass = 0; pass < 4; pass++) {
        bool want32 = pass < 2, want_list = (pass % 2) == 0;
        for (unsigned b = 0; b < banks; b++) {
            if (!((c->fa1r >> b) & 1u)) {
                continue;
            }
            bool scale32 = (c->fs1r >> b) & 1u, list = (c->fm1r >> b) & 1u;
            if (scale32 != want32 || list != want_list) {
                continue;
            }
            unsigned fifo = (c->ffa1r >> b) & 1u;
            unsigned first = 0;
            for (unsigned k = 0; k < b; k++) {
                if (((c->ffa1r >> k) & 1u) == fifo) {
                    first += bank_filters(c, k);
                }
            }
            uint32_t r1 = c->fr[b][0], r2 = c->fr[b][1];
            int hit = -1;
            if (scale32 && !list) {
                if (((w32 ^ r1) & r2) == 0) {
                    hit = 0;
                }
            } else if (scale32) {
                if (w32 == r1) {
                    hit = 0;
                } else if (w32 == r2) {
                    hit = 1;
                }
            } else if (!list) {
                if (((h16 ^ (r1 & 0xFFFFu)) & (r1 >> 16)) == 0) {
                    hit = 0;
                } else if (((h16 ^ (r2 & 0xFFFFu)) & (r2 >> 16)) == 0) {
                    hit = 1;
                }
            } else {
                const uint32_t ids[4] = {r1 & 0xFFFFu, r1 >> 16, r2 & 0xFFFFu, r2 >> 16};
                for (int i = 0; i < 4 && hit < 0; i++) {
                    if (h16 == ids[i]) {
                        hit = i;
                    }
                }
            }
            if (hit >= 0) {
                *fmi = first + (unsigned)hit;
                return (int)fifo;
            }
        }
    }
    return -1;
}

void twin_can_receive(twin_mcu *m, const twin_can_frame *f)
{
    twin_can *c = &m->can;
    if (c->fmr & 1u) {
        return; /* FINIT: reception is off (32.7.4) */
    }
    unsigned fmi = 0;
    int fifo = filter(c, f, &fmi);
    if (fifo < 0) {
        return;
    }
    twin_can_rxmb mb;
    mb.rir = f->ext ? (f->id << 3) | 4u : f->id << 21;
    if (f->rtr) {
        mb.rir |= 2u;
    }
    mb.rdtr = (uint32_t)(f->len & 0xFu) | (fmi << 8);
    mb.rdlr = (uint32_t)f->data[0] | (uint32_t)f->data[1] << 8 | (uint32_t)f->data[2] << 16 |
              (uint32_t)f->data[3] << 24;
    mb.rdhr = (uint32_t)f->data[4] | (uint32_t)f->data[5] << 8 | (uint32_t)f->data[6] << 16 |
              (uint32_t)f->data[7] << 24;
    if (c->fmp[fifo] == 3) {
        c->rfr[fifo] |= RFR_FOVR;
        c->fifo_overruns++;
        if (!(c->mcr & MCR_RFLM)) {
            c->fifo[fifo][2] = mb; /* the newest overwrites the last */
        }
    } else {
        c->fifo[fifo][c->fmp[fifo]++] = mb;
        if (c->fmp[fifo] == 3) {
            c->rfr[fifo] |= RFR_FULL;
        }
    }
    c->frames_rx++;
    twin_can_update_irqs(m);
}

/* ---- transmission ---- */

uint32_t twin_can_arb_key(const twin_can_frame *f)
{
    if (f->ext) {
        return ((f->id >> 18) << 21) | (1u << 20) | (1u << 19) | ((f->id & 0x3FFFFu) << 1) | (f->rtr ? 1u : 0u);
    }
    return (f->id << 21) | (f->rtr ? 1u << 20 : 0u);
}

void twin_can_mailbox_frame(const twin_can *c, int mb, twin_can_frame *f)
{
    const twin_can_txmb *x = &c->tx[mb];
    f->ext = (x->tir & 4u) != 0;
    f->rtr = (x->tir & 2u) != 0;
    f->id = f->ext ? (x->tir >> 3) & 0x1FFFFFFFu : (x->tir >> 21) & 0x7FFu;
    uint32_t dlc = x->tdtr & 0xFu;
    f->len = (uint8_t)dlc;
    for (int i = 0; i < 4; i++) {
        f->data[i] = (uint8_t)(x->tdlr >> (8 * i));
        f->data[4 + i] = (uint8_t)(x->tdhr >> (8 * i));
    }
}

int twin_can_best_mailbox(const twin_can *c)
{
    int best = -1;
    twin_can_frame fb, f;
    for (int mb = 0; mb < 3; mb++) {
        if (c->tsr & TSR_TME(mb)) {
            continue;
        }
        if (best < 0) {
            best = mb;
            twin_can_mailbox_frame(c, mb, &fb);
            continue;
        }
        if (c->mcr & MCR_TXFP) {
            if (c->tx[mb].order < c->tx[best].order) {
                best = mb;
            }
        } else {
            twin_can_mailbox_frame(c, mb, &f);
            if (twin_can_arb_key(&f) < twin_can_arb_key(&fb)) {
                best = mb;
                fb = f;
            }
        }
    }
    return best;
}

void twin_can_complete_mailbox(twin_mcu *m, int mb, bool ok, bool alst, bool terr)
{
    twin_can *c = &m->can;
    c->tsr &= ~(TSR_TXOK(mb) | TSR_ALST(mb) | TSR_TERR(mb) | TSR_ABRQ(mb));
    c->tsr |= TSR_RQCP(mb) | TSR_TME(mb) | (ok ? TSR_TXOK(mb) : 0u) | (alst ? TSR_ALST(mb) : 0u) |
              (terr ? TSR_TERR(mb) : 0u);
    c->tx[mb].tir &= ~TIR_TXRQ;
    twin_can_update_irqs(m);
}
