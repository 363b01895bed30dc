/* can_port.h - one CAN port on a Linux host, over one of three transports.
 *
 * The simulator (host-sim, the feeder's end) and feederctl (the PC tool's
 * end) exchange classic CAN frames through a can_port, chosen by a string:
 *
 *   socketcan:IFACE      a SocketCAN raw socket on IFACE (can0, vcan0).
 *                        The bit rate belongs to the interface (ip link set
 *                        can0 type can bitrate 500000) and is not set here.
 *   slcan-tcp:HOST:PORT  SLCAN over TCP. SERVER: listen on HOST:PORT (PORT 0
 *                        = an ephemeral one, see can_port_name()) and act as
 *                        a serial CAN adapter with the feeder behind it.
 *                        CLIENT: connect and set the adapter up (V, C, Sn, O).
 *                        HOST may be a name, an IPv4 or a [bracketed] IPv6
 *                        address.
 *   slcan-pty            SERVER only: a new pseudo-terminal speaking SLCAN as
 *                        a serial adapter (for slcand, python-can, minicom).
 *                        Its slave path is printed on stdout at open as
 *                        "slcan-pty: /dev/pts/N" (scripts wait for that line).
 *   slcan-pty:PATH       CLIENT only: a host on an existing tty, e.g. the
 *                        slave of a simulator's slcan-pty.
 *   slcan-fd:N           SLCAN over a connected stream socket the process
 *                        already holds as descriptor N (a socketpair end):
 *                        host-sim --nodes joins its feeder processes to its
 *                        bus this way. Either role; one peer.
 *
 * The slcan-tcp server is a bus with up to 8 hosts on it at once: a
 * frame given to can_port_send() reaches every host whose channel is open,
 * a frame a host sends is returned by can_port_recv() (if it passes the
 * filters) and reaches every other open host too (whatever the filters),
 * as on a bus every node sees every frame. A ninth connection takes the
 * oldest host's place (closed at once), so a tool that died or hung never
 * locks the others out. Each connection starts with a fresh adapter
 * (closed).
 * See slcan_adapter.h for the commands it answers, README.md for details.
 *
 * Frames: hal_can_frame (hal_can.h). Acceptance filters as in the HAL: a
 * received frame is returned only if it is a standard frame matching one of
 * the (match, mask) pairs; n = 0 accepts nothing, {0, 0} every standard
 * frame. Extended frames are carried when sent, and never pass a filter.
 *
 * Threads: none inside; a can_port is used by one thread at a time. The
 * caller waits for can_port_fd() to be readable (poll/select/epoll) and then
 * calls can_port_recv(port, &f, 0) until it returns 0: the port buffers
 * input, so a readable fd is not the only sign of pending frames. Nothing
 * here blocks longer than the timeout it is given; can_port_open takes at
 * most ~6 s for a CLIENT (3 s connect, 3 s set-up) plus name resolution,
 * and does not block for a SERVER. SIGPIPE is never raised. */
#ifndef CAN_PORT_H
#define CAN_PORT_H

#include <stddef.h>
#include <stdint.h>

#include "hal/hal_can.h"

typedef enum {
    CAN_PORT_SERVER, /* host-sim: the feeder's end (the adapter, for SLCAN) */
    CAN_PORT_CLIENT, /* feederctl: the PC tool's end (the SLCAN host) */
} can_role;

typedef struct can_port can_port;

typedef struct {
    uint64_t tx_frames;   /* frames accepted by can_port_send() */
    uint64_t tx_dropped;  /* frames can_port_send() refused (no peer, closed, full) */
    uint64_t rx_frames;   /* frames returned by can_port_recv() */
    uint64_t rx_filtered; /* frames received but rejected by the filters */
    uint64_t peer_errors; /* SLCAN: BEL sent (SERVER) or received (CLIENT) */
    uint64_t connections; /* SLCAN-TCP SERVER: clients accepted */
} can_port_stats;

/* Opens a port. bitrate in bit/s: for a SERVER the simulated bus's rate
 * (an SLCAN host asking for another rate gets BEL; 0 accepts any); for an
 * SLCAN CLIENT the rate to ask for (one of slcan.h's S0..S8 rates); ignored
 * for socketcan. filters: n <= HAL_CAN_MAX_FILTERS pairs, copied.
 * Returns NULL with a one-line message in err (errlen bytes, may be 0) for a
 * malformed spec, an unsupported rate or role, or a failing system call
 * (e.g. "socketcan: this kernel has no SocketCAN (AF_CAN) support"). */
can_port *can_port_open(const char *spec, can_role role, uint32_t bitrate, const hal_can_filter *filters, unsigned n,
                        char *err, size_t errlen);

/* The fd to poll for readability (stays the same for the port's life). */
int can_port_fd(const can_port *p);

/* Queues one frame for sending; never blocks. Returns 0, or -1 (counted in
 * tx_dropped; can_port_error() says why) if it can not be sent now: a bad
 * frame, no SLCAN host connected or its channel not open, the output
 * buffer or the socket's queue full, a closed connection. */
int can_port_send(can_port *p, const hal_can_frame *f);

/* Waits up to timeout_ms (0: do not wait; < 0: forever) for a frame that
 * passes the filters. Returns 1 with *f filled, 0 if none arrived in time,
 * -1 on an error that ends the port's usefulness (CLIENT: the connection
 * closed; any: a failing system call; see can_port_error()). A SERVER's
 * peers coming and going are not errors. */
int can_port_recv(can_port *p, hal_can_frame *f, int timeout_ms);

/* Replaces the acceptance filters (as in can_port_open). 0, or -1 if
 * n > HAL_CAN_MAX_FILTERS or the socket refused them. */
int can_port_set_filters(can_port *p, const hal_can_filter *filters, unsigned n);

/* What the port is: "vcan0", "127.0.0.1:40321" (the bound address, so
 * PORT 0 tells its real port), "/dev/pts/3". */
const char *can_port_name(const can_port *p);

/* The reason for the last -1 (or "" if none yet). */
const char *can_port_error(const can_port *p);

void can_port_get_stats(const can_port *p, can_port_stats *s);

/* Closes the port and its fds (a CLIENT sends C first). NULL is fine. */
void can_port_close(can_port *p);

#endif
