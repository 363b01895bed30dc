/* twin_can_bus.c - the bus bxCAN1 sits on (RM0090 32.7, ISO 11898-1),
 * with one other party: the host (an SLCAN adapter over TCP, or the tests
 * in process).
 *
 * Bit timing: the node's bit rate is PCLK1 / ((BRP + 1) (3 + TS1 + TS2));
 * a node whose rate differs from the bus's by more than the tolerance its
 * SJW allows sees every frame as errors: nothing gets through. Loopback
 * and silent modes (BTR.LBKM/SILM) as 32.5.
 * Arbitration between the node's frame and the host's by identifier
 * (bitwise, dominant wins); a frame takes its length on the wire (stuff
 * bits and the intermission included, host-sim/can/can_bits.h) at the
 * bus's bit rate; NART: one attempt; ABRQ ends with the attempt on the bus.
 * Errors (32.7.6, ISO 11898-1 12.1.4): a transmit error +8 on TEC (not
 * for an ACK error of an error-passive transmitter), a success -1; a
 * receive error +1 on REC, a success -1 (from above 127 back to 120);
 * EWGF at 96, EPVF above 127, bus-off above 255: off the bus until 128
 * occurrences of 11 recessive bits (with ABOM at once, else after the
 * software has entered and left initialisation mode); LEC; ERRI for the
 * error flags enabled in IER.
 * A frame of the node needs an acknowledgement: another node listening
 * (host_acks); without one every attempt is an ACK error.
 * Fault injection: can_tx_errors destroys every frame the node sends (a
 * bit error: TEC +8 each attempt, so 32 attempts to bus-off). */
#include <string.h>

#include "host-sim/can/can_bits.h"
#include "host-sim/twin/twin_can_int.h"

unsigned twin_can_frame_bits(const twin_can_frame *f)
{
    hal_can_frame h = {.id = f->id, .len = f->len, .flags = 0};
    if (f->ext) {
        h.flags |= HAL_CAN_FLAG_EXT;
    }
    if (f->rtr) {
        h.flags |= HAL_CAN_FLAG_RTR;
    }
    memcpy(h.data, f->data, 8);
    return can_frame_bits(&h);
}

static twin_time bus_bit_tu(const twin_mcu *m)
{
    return TWIN_TU_HZ / m->can.bus_bitrate;
}

uint32_t twin_can_node_bitrate(const twin_mcu *m)
{
    uint32_t btr = m->can.btr;
    uint32_t brp = (btr & 0x3FFu) + 1u, ts1 = ((btr >> 16) & 0xFu) + 1u, ts2 = ((btr >> 20) & 7u) + 1u;
    uint32_t tq = 1u + ts1 + ts2;
    return m->clk.pclk1 / (brp * tq);
}

/* The node and the bus agree on the bit rate within the tolerance its
 * resynchronisation jump width allows (ISO 11898-1 11.3.2.3: df <=
 * SJW / (20 NBT) and df <= min(PS1, PS2) / (2 (13 NBT - PS2))). */
static bool rate_ok(const twin_mcu *m)
{
    uint32_t btr = m->can.btr;
    uint32_t brp = (btr & 0x3FFu) + 1u, ts1 = ((btr >> 16) & 0xFu) + 1u, ts2 = ((btr >> 20) & 7u) + 1u;
    uint32_t sjw = ((btr >> 24) & 3u) + 1u, nbt = 1u + ts1 + ts2;
    double node = (double)m->clk.pclk1 / ((double)brp * nbt), bus = m->can.bus_bitrate;
    double df = node > bus ? (node - bus) / bus : (bus - node) / bus;
    double ps = ts1 < ts2 ? ts1 : ts2;
    double tol1 = (double)sjw / (20.0 * nbt), tol2 = ps / (2.0 * (13.0 * nbt - ts2));
    double tol = tol1 < tol2 ? tol1 : tol2;
    return df <= 2.0 * tol; /* both oscillators may use the tolerance: the bus's is exact */
}

twin_time twin_can_node_bit_tu(const twin_mcu *m)
{
    uint32_t r = twin_can_node_bitrate(m);
    return r ? TWIN_TU_HZ / r : TWIN_TU_PER_MS;
}

/* ---- errors ---- */

static void esr_update(twin_mcu *m, unsigned lec)
{
    twin_can *c = &m->can;
    uint32_t old = c->esr;
    uint32_t tec = c->tec > 255 ? 255 : c->tec, rec = c->rec > 255 ? 255 : c->rec;
    uint32_t f = 0;
    if (c->tec >= 96 || c->rec >= 96) {
        f |= ESR_EWGF;
    }
    if (c->tec > 127 || c->rec > 127) {
        f |= ESR_EPVF;
    }
    if (c->bus_off) {
        f |= ESR_BOFF;
    }
    c->esr = f | ((uint32_t)(lec & 7u) << 4) | (tec << 16) | (rec << 24);
    uint32_t rising = f & ~old;
    bool erri = ((rising & ESR_EWGF) && (c->ier & IER_EWGIE)) || ((rising & ESR_EPVF) && (c->ier & IER_EPVIE)) ||
                ((rising & ESR_BOFF) && (c->ier & IER_BOFIE)) || (lec && (c->ier & IER_LECIE));
    if (erri) {
        c->msr |= MSR_ERRI;
    }
    twin_can_update_irqs(m);
}

static void tx_error(twin_mcu *m, unsigned lec)
{
    twin_can *c = &m->can;
    c->tx_errors++;
    bool passive = c->tec > 127;
    if (!(lec == LEC_ACK && passive)) {
        c->tec += 8;
    }
    if (c->tec > 255 && !c->bus_off) {
        c->bus_off = true;
        c->bus_off_events++;
        c->recovery_armed = false;
        twin_mcu_log(m, "CAN: bus-off (TEC %u)", c->tec);
        if (c->mcr & MCR_ABOM) {
            c->recover_at = m->now + (twin_time)(128u * 11u) * twin_can_node_bit_tu(m);
            twin_mcu_schedule(m, c->recover_at);
        } else {
            c->recover_at = TWIN_NEVER;
        }
    }
    esr_update(m, lec);
}

static void rx_error(twin_mcu *m, unsigned lec)
{
    twin_can *c = &m->can;
    c->rx_errors++;
    if (c->rec < 255) {
        c->rec += 1;
    }
    esr_update(m, lec);
}

/* ---- transmission and reception on the wire ---- */

static bool node_active(const twin_can *c)
{
    return c->mode == MODE_NORMAL && !c->bus_off;
}

static void log_node_frame(twin_mcu *m, const twin_can_frame *f)
{
    twin_can *c = &m->can;
    unsigned slot = (c->node_log_head + c->node_log_count) % TWIN_CAN_RX_LOG;
    if (c->node_log_count == TWIN_CAN_RX_LOG) {
        c->node_log_head = (c->node_log_head + 1) % TWIN_CAN_RX_LOG; /* oldest dropped */
        c->node_log_count--;
    }
    c->node_log[slot] = *f;
    c->node_log_t[slot] = m->now;
    c->node_log_count++;
    if (m->board && m->board->can_tx) {
        m->board->can_tx(m->board_ctx, f, m->now);
    }
}

/* Starts the next frame on an idle bus. */
void twin_can_arbitrate(twin_mcu *m)
{
    twin_can *c = &m->can;
    if (c->on_bus) {
        return;
    }
    bool silent = (c->btr & BTR_SILM) != 0, loop = (c->btr & BTR_LBKM) != 0;
    int mb = node_active(c) ? twin_can_best_mailbox(c) : -1;
    twin_can_frame nf, hf;
    bool have_host = c->host_count > 0;
    if (have_host) {
        hf = c->host_q[c->host_head];
    }
    if (mb >= 0) {
        twin_can_mailbox_frame(c, mb, &nf);
    }
    twin_time bit = bus_bit_tu(m);
    if (mb >= 0 && (!have_host || silent || twin_can_arb_key(&nf) < twin_can_arb_key(&hf))) {
        if (have_host && !silent && (c->mcr & MCR_NART) && twin_can_arb_key(&nf) >= twin_can_arb_key(&hf)) {
            twin_can_complete_mailbox(m, mb, false, true, false);
            return;
        }
        c->on_bus = 1;
        c->tx_mailbox = mb;
        c->on_wire = nf;
        c->tx_will_fail = false;
        unsigned bits = twin_can_frame_bits(&nf);
        if (!silent && !loop && (m->faults.can_tx_errors || !rate_ok(m))) {
            c->tx_will_fail = true;
            c->tx_fail_lec = LEC_BIT_DOMINANT;
            bits = BITS_BEFORE_BIT_ERROR + ERROR_FRAME_BITS;
        } else if (!silent && !loop && !c->host_acks) {
            c->tx_will_fail = true;
            c->tx_fail_lec = LEC_ACK;
            bits = bits - 10u + ERROR_FRAME_BITS; /* up to the ACK slot, then the error frame */
        }
        if (!silent && !loop && !rate_ok(m)) {
            c->rate_mismatch++;
        }
        c->bus_busy_until = m->now + (twin_time)bits * (rate_ok(m) ? bit : twin_can_node_bit_tu(m));
        twin_mcu_schedule(m, c->bus_busy_until);
        return;
    }
    if (have_host) {
        c->on_bus = 2;
        c->on_wire = hf;
        c->host_head = (c->host_head + 1) % TWIN_CAN_HOST_QUEUE;
        c->host_count--;
        c->bus_busy_until = m->now + (twin_time)twin_can_frame_bits(&hf) * bit;
        twin_mcu_schedule(m, c->bus_busy_until);
        if (c->mode == MODE_SLEEP) {
            c->msr |= MSR_WKUI; /* activity while asleep */
            if (c->mcr & MCR_AWUM) {
                c->mcr &= ~MCR_SLEEP;
                twin_can_request_mode(m);
            }
            twin_can_update_irqs(m);
        }
    }
}

static void frame_end(twin_mcu *m)
{
    twin_can *c = &m->can;
    int who = c->on_bus;
    c->on_bus = 0;
    if (who == 1) {
        int mb = c->tx_mailbox;
        c->tx_mailbox = -1;
        bool loop = (c->btr & BTR_LBKM) != 0, silent = (c->btr & BTR_SILM) != 0;
        if (c->tx_will_fail) {
            tx_error(m, c->tx_fail_lec);
            if ((c->mcr & MCR_NART) || (c->tsr & TSR_ABRQ(mb))) {
                twin_can_complete_mailbox(m, mb, false, false, true);
            }
        } else {
            if (c->tec > 0) {
                c->tec--;
            }
            twin_can_complete_mailbox(m, mb, true, false, false);
            c->frames_tx++;
            esr_update(m, LEC_NONE);
            if (loop) {
                twin_can_receive(m, &c->on_wire);
            }
            if (!silent) {
                log_node_frame(m, &c->on_wire);
            }
        }
    } else if (who == 2) {
        if (node_active(c) && !(c->btr & BTR_LBKM)) {
            if (!rate_ok(m)) {
                c->rate_mismatch++;
                rx_error(m, LEC_STUFF);
            } else {
                if (c->rec > 127) {
                    c->rec = 120;
                } else if (c->rec > 0) {
                    c->rec--;
                }
                esr_update(m, LEC_NONE);
                twin_can_receive(m, &c->on_wire);
            }
        }
    }
}

void twin_can_advance(twin_mcu *m)
{
    twin_can *c = &m->can;
    for (int guard = 0; guard < 16; guard++) {
        bool did = false;
        if (c->on_bus && c->bus_busy_until <= m->now) {
            twin_time now = m->now;
            m->now = c->bus_busy_until;
            frame_end(m);
            m->now = now;
            did = true;
        }
        if (c->mode_change_at <= m->now) {
            c->mode_change_at = TWIN_NEVER;
            twin_can_set_mode(m, c->mode_target);
            did = true;
        }
        if (c->bus_off && c->recover_at <= m->now) {
            c->recover_at = TWIN_NEVER;
            c->bus_off = false;
            c->tec = c->rec = 0;
            c->recoveries++;
            twin_mcu_log(m, "CAN: bus-off recovered");
            esr_update(m, (c->esr >> 4) & 7u);
            did = true;
        }
        if (!c->on_bus) {
            twin_can_arbitrate(m);
        }
        if (!did) {
            break;
        }
    }
}

twin_time twin_can_next(const twin_mcu *m)
{
    const twin_can *c = &m->can;
    twin_time t = TWIN_NEVER;
    if (c->on_bus) {
        t = c->bus_busy_until;
    }
    if (c->mode_change_at < t) {
        t = c->mode_change_at;
    }
    if (c->bus_off && c->recover_at < t) {
        t = c->recover_at;
    }
    return t;
}

bool twin_can_host_send(twin_mcu *m, const twin_can_frame *f)
{
    twin_can *c = &m->can;
    if (c->host_count == TWIN_CAN_HOST_QUEUE) {
        return false;
    }
    c->host_q[(c->host_head + c->host_count) % TWIN_CAN_HOST_QUEUE] = *f;
    c->host_count++;
    if (!c->on_bus) {
        twin_can_arbitrate(m);
    }
    return true;
}

bool twin_can_host_recv(twin_mcu *m, twin_can_frame *f, twin_time *t)
{
    twin_can *c = &m->can;
    if (!c->node_log_count) {
        return false;
    }
    *f = c->node_log[c->node_log_head];
    if (t) {
        *t = c->node_log_t[c->node_log_head];
    }
    c->node_log_head = (c->node_log_head + 1) % TWIN_CAN_RX_LOG;
    c->node_log_count--;
    return true;
}
