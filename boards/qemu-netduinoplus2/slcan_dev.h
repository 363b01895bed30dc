/* slcan_dev.h - the adapter's end of SLCAN (the Lawicel serial CAN
 * protocol): what the board answers a host (python-can's slcan interface,
 * slcand, feederctl) on USART1, and how it sends bus frames to the host.
 *
 * The dialect is the one of host-sim/can/README.md, so a host talks to
 * this board exactly as to host-sim's slcan-tcp server:
 *
 *   host sends          board answers
 *   Sn  (n = 0..8)      CR if the channel is closed and rate n is the bus's
 *                       (any n before the node has started its controller);
 *                       else BEL. S7 is 800 kbit/s.
 *   sxxyy               BEL (no BTR registers)
 *   O / L               CR if closed (L: listen-only), else BEL
 *   C                   CR (always)
 *   Z0 / Z1             CR / BEL (no time stamps)
 *   V                   V2001 CR (hardware 20, software 01, decimal)
 *   N                   NQEMU CR
 *   F                   Fxx CR, the status flags, then cleared; BEL if closed
 *   !T                  CR, and out->stop_tick set: a debug command of this
 *                       board only (not Lawicel), for the watchdog test:
 *                       the board masks its control tick's interrupt, and
 *                       its watchdog resets it (outputs off). BEL if the
 *                       board can not (hal_can.c decides the reply)
 *   !Ixx                CR, and out->set_inputs with out->inputs = xx (hex,
 *                       0..1F): another debug command, the stand-in for the
 *                       digital inputs QEMU does not model (hal_io.c: bit n
 *                       is input n of hal_io.h); BEL for xx above 1F
 *   tiiildd.. / riiil   z CR, the frame goes on the bus, if open; else BEL
 *   Tiiiiiiiildd.. / R  Z CR, likewise (never passes the node's filters)
 *   anything malformed  BEL
 * Lines end with CR; a LF at the start of a line is skipped; an empty line
 * is ignored; hex digits in either case. A line longer than 26 characters
 * is dropped up to its CR and answered with one BEL.
 *
 * Frames from the bus go to the host as tiiildd.. CR (T, r, R likewise),
 * upper-case hex, while the channel is open or listen-only.
 *
 * Pure: no I/O, no allocation, no globals; bounded time per byte (the CR
 * that ends a line costs O(line)). Any context. */
#ifndef QEMU_SLCAN_DEV_H
#define QEMU_SLCAN_DEV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal/hal_can.h"

enum {
    SLCAN_DEV_MAX_LINE = 26,   /* "T" + 8 id + 1 dlc + 16 data, without CR */
    SLCAN_DEV_MAX_REPLY = 6,   /* "V2001" CR, "NQEMU" CR */
    SLCAN_DEV_FRAME_LINE = 27, /* the longest frame line with its CR */
};

/* The F flags (Lawicel). */
#define SLCAN_DEV_F_RX_FULL 0x01u /* frames for the host were lost */

typedef enum {
    SLCAN_DEV_CLOSED = 0,
    SLCAN_DEV_OPEN = 1,
    SLCAN_DEV_LISTEN = 2, /* receive only: frames from the host get BEL */
} slcan_dev_mode;

typedef struct {
    uint8_t mode;         /* slcan_dev_mode */
    uint8_t len;          /* characters of the current line */
    bool discarding;      /* over-long line: dropping up to CR */
    uint8_t flags;        /* F flags, cleared by F */
    uint32_t bus_bitrate; /* the node's rate; 0 = not known yet */
    char line[SLCAN_DEV_MAX_LINE];
} slcan_dev;

/* What one host line asks for. */
typedef struct {
    uint8_t reply_len; /* 1..SLCAN_DEV_MAX_REPLY */
    bool has_frame;    /* a frame the host put on the bus */
    bool stop_tick;    /* !T: the host asks to stop the tick (debug) */
    bool set_inputs;   /* !Ixx: the digital inputs' stand-in levels (debug) */
    uint8_t inputs;    /* their levels, bit n: input n */
    char reply[SLCAN_DEV_MAX_REPLY];
    hal_can_frame frame;
} slcan_dev_out;

/* Closed, nothing buffered, no flags, bus rate unknown. */
void slcan_dev_init(slcan_dev *d);

/* The node's bit rate (Sn is accepted only for it). Leaves the rest. */
void slcan_dev_set_bitrate(slcan_dev *d, uint32_t bitrate);

/* Raises F flags (reported and cleared by the next F). */
void slcan_dev_raise(slcan_dev *d, uint8_t flags);

/* Feeds one byte from the host. Returns true when the byte ended a line
 * that needs a reply: *out then holds the reply (and maybe a frame for
 * the bus). false: nothing to do yet (*out untouched). */
bool slcan_dev_feed(slcan_dev *d, uint8_t byte, slcan_dev_out *out);

/* Whether frames from the bus go to the host (open or listen-only). */
static inline bool slcan_dev_forwarding(const slcan_dev *d)
{
    return d->mode != SLCAN_DEV_CLOSED;
}

/* The line (with its CR, no NUL) for a bus frame into out, and its length;
 * 0 if f can not be sent (len > 8, id out of range, unknown flags). */
size_t slcan_dev_encode(const hal_can_frame *f, char out[SLCAN_DEV_FRAME_LINE]);

/* The Sn table: 10k 20k 50k 100k 125k 250k 500k 800k 1M; 0 for code > 8. */
uint32_t slcan_dev_code_bitrate(unsigned code);

#endif
