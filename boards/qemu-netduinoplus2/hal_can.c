/* hal_can.c - hal_can.h as an SLCAN adapter on USART1.
 *
 * QEMU has no bxCAN model, so this board carries its CAN bus over the
 * serial line that QEMU connects to a TCP port (-serial tcp:...): the
 * board is a Lawicel-style serial CAN adapter with the feeder node behind
 * it. The host (python-can's slcan interface, slcand, feederctl) opens the
 * channel and sends frames; the frames that pass the node's acceptance
 * filters reach hal_can_receive(); what the node sends with hal_can_send()
 * goes to the host as t-lines while the channel is open. The dialect:
 * slcan_dev.h.
 *
 * Contexts and queues (one core, each index written by one side only):
 *   rxq    frames for the node: filled by the USART1 interrupt, emptied by
 *          hal_can_receive() (BACKGROUND)
 *   txq    encoded frame lines for the host: filled by hal_can_send()
 *          (BACKGROUND), drained by the interrupt; a line is queued whole
 *          or not at all
 *   rpl    replies to the host's commands: the interrupt only
 * The interrupt sends whole lines from one queue at a time (replies first),
 * so a reply never lands inside a frame line. If the reply queue can not
 * take the longest reply it stops reading (RXNEIE off) until it drains:
 * under QEMU the host's bytes then wait in QEMU's socket (no loss); on
 * silicon a host must not outrun 115200 bit/s.
 *
 * The channel's state (open, listen-only, closed) outlives a reset of the
 * MCU, as a real adapter's would (keep.ld: a fixed address the bootloader
 * and the application share), so a host that opened it while the
 * bootloader ran keeps talking to the image it starts.
 *
 * With the channel closed there is nobody on the bus: hal_can_send()
 * accepts and drops the frame (counted in qemu_diag.can_unheard). */
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "boards/stm32f4/nvic.h"
#include "boards/qemu-netduinoplus2/qemu_board.h"
#include "boards/stm32f4/regs_rcc.h"
#include "boards/qemu-netduinoplus2/slcan_dev.h"

enum {
    RXQ_FRAMES = 16,  /* powers of two */
    TXQ_BYTES = 1024, /* ~46 standard 8-byte frame lines */
    RPL_BYTES = 64,
    TX_BURST = 64, /* bytes written per interrupt */
};
_Static_assert((RXQ_FRAMES & (RXQ_FRAMES - 1)) == 0, "power of two");
_Static_assert((TXQ_BYTES & (TXQ_BYTES - 1)) == 0, "power of two");
_Static_assert((RPL_BYTES & (RPL_BYTES - 1)) == 0, "power of two");

/* The channel's mode across resets (keep.ld). */
#define KEEP_MAGIC 0x4E41434Bu /* "KCAN" */
typedef struct {
    uint32_t magic;
    uint32_t mode;  /* slcan_dev_mode */
    uint32_t check; /* ~(magic ^ mode) */
} slcan_keep;
__attribute__((section(".slcan_keep"))) static volatile slcan_keep keep;

/* Interrupt state. */
static slcan_dev dev;
static uint8_t rpl[RPL_BYTES];
static uint32_t rpl_head, rpl_tail;
static enum { SRC_NONE, SRC_REPLY, SRC_FRAME } tx_src; /* the line on the wire */
static uint32_t host_lost_seen;

/* Shared: one writer each. */
static hal_can_frame rxq[RXQ_FRAMES];
static volatile uint32_t rxq_head; /* interrupt */
static volatile uint32_t rxq_tail; /* BACKGROUND */
static uint8_t txq[TXQ_BYTES];
static volatile uint32_t txq_head; /* BACKGROUND */
static volatile uint32_t txq_tail; /* interrupt */

/* The node's controller (BACKGROUND writes, with the interrupt off). */
static volatile hal_can_state state = HAL_CAN_STOPPED;
static hal_can_filter filters[HAL_CAN_MAX_FILTERS];
static volatile unsigned n_filters;
static volatile uint8_t dev_mode; /* a copy of dev.mode for BACKGROUND */

/* Counters. */
static volatile uint32_t rx_overflow; /* interrupt */
static volatile uint32_t tx_overflow; /* BACKGROUND */
static volatile uint32_t host_lost;   /* BACKGROUND: frames the host missed */

void qemu_can_init(void)
{
    slcan_dev_init(&dev);
    if (keep.magic == KEEP_MAGIC && keep.check == ~(KEEP_MAGIC ^ keep.mode) &&
        (keep.mode == SLCAN_DEV_OPEN || keep.mode == SLCAN_DEV_LISTEN)) {
        dev.mode = (uint8_t)keep.mode;
    }
    dev_mode = dev.mode;
    qemu_usart_regs *u = QEMU_USART1;
    reg_set(&STM32F4_RCC->APB2ENR, QEMU_RCC_APB2ENR_USART1EN);
    (void)reg_rd(&STM32F4_RCC->APB2ENR);
    reg_wr(&u->CR1, 0);
    reg_wr(&u->BRR, QEMU_USART1_BRR);
    reg_wr(&u->CR2, 0);
    reg_wr(&u->CR3, 0);
    reg_wr(&u->CR1, USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE);
    nvic_set_priority(QEMU_IRQN_USART1, QEMU_PRIO_USART);
    nvic_clear_pending(QEMU_IRQN_USART1);
    nvic_enable(QEMU_IRQN_USART1);
}

/* ---- the interrupt ---- */

static uint32_t rpl_free(void)
{
    return RPL_BYTES - (rpl_head - rpl_tail);
}

static bool passes(const hal_can_frame *f)
{
    if (f->flags & HAL_CAN_FLAG_EXT) {
        return false;
    }
    for (unsigned i = 0; i < n_filters; i++) {
        if (((f->id ^ filters[i].match) & filters[i].mask & 0x7FFu) == 0) {
            return true;
        }
    }
    return false;
}

/* A frame the host put on the bus: the node's controller takes it. */
static void bus_frame(const hal_can_frame *f)
{
    if (state == HAL_CAN_STOPPED || !passes(f)) {
        return;
    }
    uint32_t h = rxq_head;
    if (h - rxq_tail >= RXQ_FRAMES) {
        rx_overflow++;
        return;
    }
    rxq[h & (RXQ_FRAMES - 1)] = *f;
    atomic_signal_fence(memory_order_release);
    rxq_head = h + 1u;
}

/* The application's stand-in inputs (hal_io.c); the bootloader has none,
 * and takes !Ixx as nothing. */
__attribute__((weak)) void qemu_io_set_inputs(uint32_t levels)
{
    (void)levels;
}

static void rx_byte(uint8_t b)
{
    if (host_lost != host_lost_seen) {
        host_lost_seen = host_lost;
        slcan_dev_raise(&dev, SLCAN_DEV_F_RX_FULL);
    }
    slcan_dev_out o;
    if (!slcan_dev_feed(&dev, b, &o)) {
        return;
    }
    dev_mode = dev.mode;
    keep.mode = dev.mode;
    keep.check = ~(KEEP_MAGIC ^ (uint32_t)dev.mode);
    keep.magic = KEEP_MAGIC;
    if (o.has_frame) {
        bus_frame(&o.frame);
    }
    if (o.stop_tick && !qemu_tick_stop()) {
        o.reply[0] = '\a'; /* BEL: not on this tick source */
    }
    if (o.set_inputs) {
        qemu_io_set_inputs(o.inputs);
    }
    for (unsigned i = 0; i < o.reply_len; i++) { /* room checked by the caller */
        rpl[rpl_head++ & (RPL_BYTES - 1)] = (uint8_t)o.reply[i];
    }
}

/* The next byte for the wire, or -1. Whole lines from one queue. */
static int tx_byte(void)
{
    if (tx_src == SRC_NONE) {
        if (rpl_head != rpl_tail) {
            tx_src = SRC_REPLY;
        } else if (txq_head != txq_tail) {
            tx_src = SRC_FRAME;
        } else {
            return -1;
        }
    }
    uint8_t c;
    if (tx_src == SRC_REPLY) {
        if (rpl_head == rpl_tail) { /* not reached: replies are queued whole */
            tx_src = SRC_NONE;
            return -1;
        }
        c = rpl[rpl_tail++ & (RPL_BYTES - 1)];
    } else {
        uint32_t t = txq_tail;
        if (txq_head == t) { /* not reached: lines are queued whole */
            tx_src = SRC_NONE;
            return -1;
        }
        atomic_signal_fence(memory_order_acquire);
        c = txq[t & (TXQ_BYTES - 1)];
        atomic_signal_fence(memory_order_release);
        txq_tail = t + 1u;
    }
    if (c == '\r' || c == '\a') {
        tx_src = SRC_NONE;
    }
    return c;
}

/* A byte for the wire is waiting. Checked before SR is read: under QEMU
 * every read of SR wakes its I/O thread (the USART offers to take input),
 * a host context switch for nothing when there is nothing to send. */
static bool tx_pending(void)
{
    return tx_src != SRC_NONE || rpl_head != rpl_tail || txq_head != txq_tail;
}

void USART1_IRQHandler(void);
void USART1_IRQHandler(void)
{
    qemu_usart_regs *u = QEMU_USART1;
    /* One byte per interrupt: USART1 holds one (no FIFO), and the next
     * can not be there before this one is read. */
    if (rpl_free() >= SLCAN_DEV_MAX_REPLY) {
        uint32_t sr = reg_rd(&u->SR);
        if (sr & USART_SR_ORE) {
            qemu_diag.usart_overruns++; /* cleared by the SR, DR read sequence */
        }
        if (sr & USART_SR_RXNE) {
            rx_byte((uint8_t)reg_rd(&u->DR));
        }
    }
    for (unsigned i = 0; i < TX_BURST && tx_pending() && (reg_rd(&u->SR) & USART_SR_TXE); i++) {
        int c = tx_byte();
        if (c < 0) {
            break;
        }
        reg_wr(&u->DR, (uint32_t)c);
    }
    bool more = tx_pending();
    uint32_t cr1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE |
                   (rpl_free() >= SLCAN_DEV_MAX_REPLY ? USART_CR1_RXNEIE : 0u) | (more ? USART_CR1_TXEIE : 0u);
    if (reg_rd(&u->CR1) != cr1) {
        reg_wr(&u->CR1, cr1);
    }
}

/* ---- hal_can.h (BACKGROUND) ---- */

int hal_can_start(uint32_t bitrate, const hal_can_filter *f, unsigned n)
{
    nvic_disable(QEMU_IRQN_USART1);
    int rc = -1;
    if (hal_can_bitrate_valid(bitrate) && n <= HAL_CAN_MAX_FILTERS && (n == 0 || f != NULL)) {
        for (unsigned i = 0; i < n; i++) {
            filters[i] = f[i];
        }
        n_filters = n;
        slcan_dev_set_bitrate(&dev, bitrate);
        rxq_head = rxq_tail = 0; /* frames taken under the old filters */
        state = HAL_CAN_ERROR_ACTIVE;
        rc = 0;
    } else {
        n_filters = 0;
        state = HAL_CAN_STOPPED;
    }
    /* the adapter itself keeps serving the host either way */
    nvic_enable(QEMU_IRQN_USART1);
    return rc;
}

bool hal_can_receive(hal_can_frame *f)
{
    uint32_t t = rxq_tail;
    if (rxq_head == t) {
        return false;
    }
    atomic_signal_fence(memory_order_acquire);
    *f = rxq[t & (RXQ_FRAMES - 1)];
    atomic_signal_fence(memory_order_release);
    rxq_tail = t + 1u;
    return true;
}

bool hal_can_send(const hal_can_frame *f)
{
    char line[SLCAN_DEV_FRAME_LINE];
    size_t n = slcan_dev_encode(f, line);
    if (state == HAL_CAN_STOPPED || n == 0) {
        tx_overflow++;
        return false;
    }
    if (dev_mode == SLCAN_DEV_CLOSED) {
        qemu_diag.can_unheard++; /* nobody on the bus */
        return true;
    }
    uint32_t h = txq_head;
    if (TXQ_BYTES - (h - txq_tail) < n) {
        tx_overflow++;
        host_lost++;
        return false;
    }
    for (size_t i = 0; i < n; i++) {
        txq[(h + i) & (TXQ_BYTES - 1)] = (uint8_t)line[i];
    }
    atomic_signal_fence(memory_order_release);
    txq_head = h + (uint32_t)n;
    nvic_set_pending(QEMU_IRQN_USART1); /* the interrupt owns CR1 and DR */
    return true;
}

void hal_can_get_status(hal_can_status *s)
{
    s->state = state;
    s->tec = 0;
    s->rec = 0;
    s->bus_off_count = 0;
    s->rx_overflow = rx_overflow;
    s->tx_overflow = tx_overflow;
    s->tx_failed = 0;                               /* the SLCAN device always takes a frame */
    s->rx_fifo_overruns = qemu_diag.usart_overruns; /* the adapter's line: bytes lost at USART1 */
}
