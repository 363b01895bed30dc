/* twin_can_int.h - the bxCAN1 model's internals, shared by its three
 * files and by no one else (the chip's API is twin_mcu.h):
 *   twin_can.c         the registers (RM0090 32.9) and the operating modes
 *   twin_can_frames.c  the transmit mailboxes, the filter banks, the FIFOs
 *   twin_can_bus.c     the bus: bit timing, arbitration, frames on the wire,
 *                      the error counters and bus-off, the host's side */
#ifndef TWIN_CAN_INT_H
#define TWIN_CAN_INT_H

#include "host-sim/twin/twin_mcu.h"

#define MCR_INRQ    (1u << 0)
#define MCR_SLEEP   (1u << 1)
#define MCR_TXFP    (1u << 2)
#define MCR_RFLM    (1u << 3)
#define MCR_NART    (1u << 4)
#define MCR_AWUM    (1u << 5)
#define MCR_ABOM    (1u << 6)
#define MCR_TTCM    (1u << 7)
#define MCR_RESET   (1u << 15)
#define MSR_INAK    (1u << 0)
#define MSR_SLAK    (1u << 1)
#define MSR_ERRI    (1u << 2)
#define MSR_WKUI    (1u << 3)
#define MSR_SLAKI   (1u << 4)
#define TSR_RQCP(m) (1u << (8u * (m)))
#define TSR_TXOK(m) (2u << (8u * (m)))
#define TSR_ALST(m) (4u << (8u * (m)))
#define TSR_TERR(m) (8u << (8u * (m)))
#define TSR_ABRQ(m) (0x80u << (8u * (m)))
#define TSR_TME(m)  (1u << (26u + (m)))
#define RFR_FULL    (1u << 3)
#define RFR_FOVR    (1u << 4)
#define RFR_RFOM    (1u << 5)
#define IER_TMEIE   (1u << 0)
#define IER_FMPIE0  (1u << 1)
#define IER_FFIE0   (1u << 2)
#define IER_FOVIE0  (1u << 3)
#define IER_FMPIE1  (1u << 4)
#define IER_FFIE1   (1u << 5)
#define IER_FOVIE1  (1u << 6)
#define IER_EWGIE   (1u << 8)
#define IER_EPVIE   (1u << 9)
#define IER_BOFIE   (1u << 10)
#define IER_LECIE   (1u << 11)
#define IER_ERRIE   (1u << 15)
#define IER_WKUIE   (1u << 16)
#define IER_SLKIE   (1u << 17)
#define ESR_EWGF    (1u << 0)
#define ESR_EPVF    (1u << 1)
#define ESR_BOFF    (1u << 2)
#define BTR_LBKM    (1u << 30)
#define BTR_SILM    (1u << 31)
#define TIR_TXRQ    (1u << 0)

enum { MODE_SLEEP = 0, MODE_INIT = 1, MODE_NORMAL = 2 };
enum { LEC_NONE = 0, LEC_STUFF = 1, LEC_ACK = 3, LEC_BIT_DOMINANT = 5 };
/* Bits an error frame takes from the error to the end of its delimiter
 * (the flag, up to 6 superposed, and the 8-bit delimiter) and the bits of
 * a frame sent before a transmitter's bit error is seen (a few of the
 * arbitration field): for timing only. */
enum { ERROR_FRAME_BITS = 20, BITS_BEFORE_BIT_ERROR = 4 };

/* ---- twin_can.c ---- */
/* The four interrupt lines from the flags and IER. */
void twin_can_update_irqs(twin_mcu *m);
/* The mode MCR asks for, acknowledged when the bus allows. */
void twin_can_request_mode(twin_mcu *m);
/* The mode acknowledged (INAK, SLAK; a bus-off recovery armed). */
void twin_can_set_mode(twin_mcu *m, int mode);

/* ---- twin_can_frames.c ---- */
/* A frame off the bus through the filters into its FIFO (or dropped). */
void twin_can_receive(twin_mcu *m, const twin_can_frame *f);
/* The identifier as arbitration compares it (lower wins). */
uint32_t twin_can_arb_key(const twin_can_frame *f);
void twin_can_mailbox_frame(const twin_can *c, int mb, twin_can_frame *f);
/* The pending mailbox to send next (TXFP: request order, else the
 * identifier), -1 if none. */
int twin_can_best_mailbox(const twin_can *c);
/* A mailbox done: RQCP, TME and TXOK/ALST/TERR as given. */
void twin_can_complete_mailbox(twin_mcu *m, int mb, bool ok, bool alst, bool terr);

/* ---- twin_can_bus.c ---- */
/* One bit time at the node's rate (BTR, PCLK1). */
twin_time twin_can_node_bit_tu(const twin_mcu *m);
/* The next frame onto an idle bus. */
void twin_can_arbitrate(twin_mcu *m);

#endif
