/* bxcan.c - interrupt-driven bxCAN with software queues (see bxcan.h).
 * RM0090 32.7 (functional description), 32.9 (registers). */
#include "boards/stm32f405-feeder/bxcan.h"

#include "boards/stm32f405-feeder/bxcan_filter.h"
#include "boards/stm32f405-feeder/bxcan_timing.h"
#include "boards/stm32f4/poll.h"

#define STD_ID_MASK         0x7FFu
#define EXT_ID_MASK         0x1FFFFFFFu
#define ALL_MAILBOXES_EMPTY (CAN_TSR_TME(0) | CAN_TSR_TME(1) | CAN_TSR_TME(2))
/* Releasing a FIFO slot completes within a few APB1 cycles (RFOM clears). */
#define RELEASE_TIMEOUT_US  5u
/* CAN1's filter banks (0 .. CAN2SB - 1, reset value 14): all made inactive
 * before the HAL's filters are set, so nothing left over passes. */
#define CAN1_BANKS_MASK     0x3FFFu
#define HAL_BANKS_MASK      ((1u << BXCAN_FILTER_MAX_BANKS) - 1u)

/* The bus state and the event counters, as after power-on. */
static void reset_counters(bxcan_dev *d)
{
    d->in_bus_off = false;
    d->bus_off_count = 0;
    d->rx_overflow = 0;
    d->fifo_overruns = 0;
    d->tx_overflow = 0;
    d->tx_failed = 0;
}

void bxcan_dev_init(bxcan_dev *d, stm32f4_can_regs *regs)
{
    d->regs = regs;
    can_ring_reset(&d->rx);
    can_ring_reset(&d->tx);
    d->started = false;
    reset_counters(d);
}

static void release_fifo0(stm32f4_can_regs *c)
{
    reg_wr(&c->RF0R, CAN_RFR_RFOM);
    (void)stm32f4_poll(&c->RF0R, CAN_RFR_RFOM, 0, RELEASE_TIMEOUT_US);
}

bool bxcan_stop(bxcan_dev *d)
{
    stm32f4_can_regs *c = d->regs;
    d->started = false;
    reg_wr(&c->IER, 0);
    /* Abort what is pending (a mailbox on the bus finishes its frame
     * first), then initialisation mode (32.4.1: INRQ, wait for INAK; out
     * of sleep mode, which the reset state is in). */
    reg_wr(&c->TSR, CAN_TSR_ABRQ(0) | CAN_TSR_ABRQ(1) | CAN_TSR_ABRQ(2));
    (void)stm32f4_poll(&c->TSR, ALL_MAILBOXES_EMPTY, ALL_MAILBOXES_EMPTY, BXCAN_MODE_TIMEOUT_US);
    reg_mod(&c->MCR, CAN_MCR_SLEEP, CAN_MCR_INRQ);
    bool init = stm32f4_poll(&c->MSR, CAN_MSR_INAK | CAN_MSR_SLAK, CAN_MSR_INAK, BXCAN_MODE_TIMEOUT_US);
    reg_wr(&c->TSR, CAN_TSR_RQCP(0) | CAN_TSR_RQCP(1) | CAN_TSR_RQCP(2));
    for (unsigned k = 0; k < 3 && (reg_rd(&c->RF0R) & CAN_RFR_FMP_MASK); k++) {
        release_fifo0(c);
    }
    reg_wr(&c->RF0R, CAN_RFR_FOVR | CAN_RFR_FULL);
    reg_wr(&c->MSR, CAN_MSR_ERRI | CAN_MSR_WKUI | CAN_MSR_SLAKI);
    can_ring_reset(&d->rx);
    can_ring_reset(&d->tx);
    return init;
}

static void set_filters(stm32f4_can_regs *c, const bxcan_filter_cfg *fc)
{
    /* Bank registers can be written only with FINIT set or the bank
     * inactive (32.7.4); FINIT also holds reception. FMR keeps CAN2SB. */
    reg_set(&c->FMR, CAN_FMR_FINIT);
    reg_clr(&c->FA1R, CAN1_BANKS_MASK);
    reg_mod(&c->FM1R, HAL_BANKS_MASK, fc->fm1r);
    reg_mod(&c->FS1R, HAL_BANKS_MASK, fc->fs1r);
    reg_mod(&c->FFA1R, HAL_BANKS_MASK, fc->ffa1r);
    for (unsigned b = 0; b < BXCAN_FILTER_MAX_BANKS; b++) {
        reg_wr(&c->FB[b].FR1, fc->fr1[b]);
        reg_wr(&c->FB[b].FR2, fc->fr2[b]);
    }
    reg_mod(&c->FA1R, HAL_BANKS_MASK, fc->fa1r);
    reg_clr(&c->FMR, CAN_FMR_FINIT);
}

int bxcan_start(bxcan_dev *d, uint32_t pclk_hz, uint32_t bitrate, const hal_can_filter *f, unsigned n)
{
    stm32f4_can_regs *c = d->regs;
    bool init = bxcan_stop(d);
    bxcan_timing t;
    bxcan_filter_cfg fc;
    /* Without initialisation mode the bit timing can not be written. */
    if (!init || !hal_can_bitrate_valid(bitrate) || n > HAL_CAN_MAX_FILTERS ||
        bxcan_timing_compute(pclk_hz, bitrate, &t) != 0 || bxcan_filter_compute(f, n, &fc) != 0) {
        return -1;
    }

    /* In initialisation mode: bit timing (writable only there), options:
     * automatic bus-off recovery, transmit in request order, FIFO locked on
     * overrun (the newest frame is the one lost), automatic retransmission,
     * frozen under a debugger. */
    reg_wr(&c->BTR, bxcan_btr(&t));
    reg_wr(&c->MCR, CAN_MCR_INRQ | CAN_MCR_ABOM | CAN_MCR_TXFP | CAN_MCR_RFLM | CAN_MCR_DBF);
    set_filters(c, &fc);

    reset_counters(d);
    reg_wr(&c->IER, CAN_IER_FMPIE0 | CAN_IER_FOVIE0 | CAN_IER_TMEIE | CAN_IER_EWGIE | CAN_IER_EPVIE | CAN_IER_BOFIE |
                        CAN_IER_ERRIE);
    d->started = true;
    /* Normal mode: the controller joins after 11 recessive bits. */
    reg_clr(&c->MCR, CAN_MCR_INRQ);
    (void)stm32f4_poll(&c->MSR, CAN_MSR_INAK, 0, BXCAN_MODE_TIMEOUT_US);
    return 0;
}

bool bxcan_send(bxcan_dev *d, const hal_can_frame *f)
{
    if (!d->started || !can_ring_push(&d->tx, f)) {
        d->tx_overflow++;
        return false;
    }
    return true;
}

bool bxcan_receive(bxcan_dev *d, hal_can_frame *f)
{
    return can_ring_pop(&d->rx, f);
}

static uint32_t pack(const uint8_t *b)
{
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

static void unpack(uint32_t w, uint8_t *b)
{
    b[0] = (uint8_t)w;
    b[1] = (uint8_t)(w >> 8);
    b[2] = (uint8_t)(w >> 16);
    b[3] = (uint8_t)(w >> 24);
}

static void load_mailbox(stm32f4_can_tx_mailbox *mb, const hal_can_frame *f)
{
    uint32_t tir = (f->flags & HAL_CAN_FLAG_EXT) ? ((f->id & EXT_ID_MASK) << CAN_IR_EXID_POS) | CAN_IR_IDE
                                                 : (f->id & STD_ID_MASK) << CAN_IR_STID_POS;
    if (f->flags & HAL_CAN_FLAG_RTR) {
        tir |= CAN_IR_RTR;
    }
    uint32_t len = f->len <= HAL_CAN_MAX_DLC ? f->len : HAL_CAN_MAX_DLC;
    reg_wr(&mb->TDTR, len);
    reg_wr(&mb->TDLR, pack(&f->data[0]));
    reg_wr(&mb->TDHR, pack(&f->data[4]));
    reg_wr(&mb->TIR, tir | CAN_TIR_TXRQ); /* last: the request */
}

void bxcan_tx_isr(bxcan_dev *d)
{
    stm32f4_can_regs *c = d->regs;
    uint32_t tsr = reg_rd(&c->TSR);
    uint32_t done = 0;
    for (unsigned m = 0; m < BXCAN_TX_MAILBOXES; m++) {
        if (tsr & CAN_TSR_RQCP(m)) {
            done |= CAN_TSR_RQCP(m);
            if (!(tsr & CAN_TSR_TXOK(m))) {
                d->tx_failed++;
            }
        }
    }
    if (done) {
        reg_wr(&c->TSR, done); /* rc_w1: also clears TXOK, ALST, TERR */
    }
    if (!d->started) {
        return;
    }
    for (unsigned m = 0; m < BXCAN_TX_MAILBOXES; m++) {
        if (!(reg_rd(&c->TSR) & CAN_TSR_TME(m))) {
            continue;
        }
        hal_can_frame f;
        if (!can_ring_pop(&d->tx, &f)) {
            break;
        }
        load_mailbox(&c->TX[m], &f);
    }
}

void bxcan_rx0_isr(bxcan_dev *d)
{
    stm32f4_can_regs *c = d->regs;
    /* The FIFO holds at most 3 frames; a frame arriving meanwhile keeps
     * FMP0 non-zero, so the interrupt comes straight back. */
    for (unsigned k = 0; k < 3; k++) {
        if ((reg_rd(&c->RF0R) & CAN_RFR_FMP_MASK) == 0) {
            break;
        }
        const stm32f4_can_rx_mailbox *mb = &c->RX[0];
        uint32_t rir = reg_rd(&mb->RIR);
        uint32_t dlc = reg_rd(&mb->RDTR) & CAN_DTR_DLC_MASK;
        hal_can_frame f;
        f.flags = (uint8_t)(((rir & CAN_IR_IDE) ? HAL_CAN_FLAG_EXT : 0u) |
                            ((rir & CAN_IR_RTR) ? HAL_CAN_FLAG_RTR : 0u));
        f.id = (rir & CAN_IR_IDE) ? (rir >> CAN_IR_EXID_POS) & EXT_ID_MASK : (rir >> CAN_IR_STID_POS) & STD_ID_MASK;
        f.len = (uint8_t)(dlc <= HAL_CAN_MAX_DLC ? dlc : HAL_CAN_MAX_DLC);
        unpack(reg_rd(&mb->RDLR), &f.data[0]);
        unpack(reg_rd(&mb->RDHR), &f.data[4]);
        release_fifo0(c);
        if (!can_ring_push(&d->rx, &f)) {
            d->rx_overflow++;
        }
    }
    uint32_t rf = reg_rd(&c->RF0R);
    if (rf & CAN_RFR_FOVR) {
        d->rx_overflow++;
        d->fifo_overruns++;
    }
    if (rf & (CAN_RFR_FOVR | CAN_RFR_FULL)) {
        reg_wr(&c->RF0R, rf & (CAN_RFR_FOVR | CAN_RFR_FULL)); /* rc_w1 */
    }
}

void bxcan_sce_isr(bxcan_dev *d)
{
    stm32f4_can_regs *c = d->regs;
    /* ERRI is raised when EWGF, EPVF or BOFF gets set. Leaving bus-off
     * raises nothing; but on the way to the next bus-off TEC passes 96
     * (EWGF) again, and that interrupt sees BOFF clear. */
    bool boff = (reg_rd(&c->ESR) & CAN_ESR_BOFF) != 0;
    if (boff && !d->in_bus_off) {
        d->bus_off_count++;
    }
    d->in_bus_off = boff;
    reg_wr(&c->MSR, CAN_MSR_ERRI); /* rc_w1 */
}

void bxcan_get_status(const bxcan_dev *d, hal_can_status *s)
{
    uint32_t esr = reg_rd(&d->regs->ESR);
    if (!d->started) {
        s->state = HAL_CAN_STOPPED;
    } else if (esr & CAN_ESR_BOFF) {
        s->state = HAL_CAN_BUS_OFF;
    } else if (esr & CAN_ESR_EPVF) {
        s->state = HAL_CAN_ERROR_PASSIVE;
    } else if (esr & CAN_ESR_EWGF) {
        s->state = HAL_CAN_ERROR_WARNING;
    } else {
        s->state = HAL_CAN_ERROR_ACTIVE;
    }
    s->tec = (uint8_t)(esr >> CAN_ESR_TEC_POS);
    s->rec = (uint8_t)(esr >> CAN_ESR_REC_POS);
    s->bus_off_count = d->bus_off_count;
    s->rx_overflow = d->rx_overflow;
    s->tx_overflow = d->tx_overflow;
    s->tx_failed = d->tx_failed;
    s->rx_fifo_overruns = d->fifo_overruns;
}
