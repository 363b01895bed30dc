/* can_slcan_stream.h - SLCAN over a byte stream (a TCP connection or a tty):
 * the part of the slcan-tcp and slcan-pty transports that does not care
 * where the bytes come from. Private to host-sim/can/.
 *
 * SERVER: an adapter (slcan_adapter.h) per connection; frames a host sends
 * are returned by can_port_recv(), frames given to can_port_send() go to
 * every host whose channel is open. With a listening socket the server is
 * a bus for up to CAN_SLCAN_MAX_HOSTS hosts at once: a frame one host
 * sends also reaches every other open host (at once, whatever the
 * filters: they are the node's), and a new connection takes a free slot,
 * or the oldest host's when all are taken.
 * CLIENT: the host end; opening sends CR V (again until answered), C, Sn, O
 * and waits for the replies; closing sends C and waits for its answer.
 *
 * Output is buffered (whole lines only, so a full buffer drops whole
 * frames, never part of a line) and flushed without blocking. A SERVER
 * whose host stops reading stops reading that host's commands too (their
 * replies would have nowhere to go) until the output drains; frames for it
 * are dropped meanwhile and flagged in the F status. */
#ifndef CAN_SLCAN_STREAM_H
#define CAN_SLCAN_STREAM_H

#include <stdbool.h>
#include <stdint.h>

#include "host-sim/can/can_port_impl.h"

typedef struct {
    can_role role;
    uint32_t bitrate; /* checked with can_slcan_check_bitrate() */
    const hal_can_filter *filters;
    unsigned n;
    int listen_fd;    /* TCP SERVER: listening socket, else -1 */
    int fd;           /* connected stream (non-blocking), else -1 */
    int hold_fd;      /* pty SERVER: our own fd on the slave, else -1 */
    bool is_socket;   /* fd is a socket (send with MSG_NOSIGNAL) */
    const char *what; /* "slcan-tcp" or "slcan-pty", for messages */
    const char *name; /* for can_port_name() */
} slcan_stream_setup;

/* False (err filled) unless bitrate suits the role: a CLIENT needs one of
 * the Sn rates, a SERVER one of them or 0. */
bool can_slcan_check_bitrate(const char *what, can_role role, uint32_t bitrate, char *err, size_t errlen);

/* Builds the port; takes the fds over (closes them on failure too). A
 * CLIENT runs the set-up (at most CAN_SLCAN_SETUP_MS) before returning. */
can_port *can_slcan_stream_open(const slcan_stream_setup *setup, char *err, size_t errlen);

/* The CLIENT's set-up, in all; V sent again (with a CR before it) after
 * this long without its answer; closing waits this long at most for the
 * answer to its C. A listening SERVER serves this many hosts at once. */
enum { CAN_SLCAN_SETUP_MS = 3000, CAN_SLCAN_RESYNC_MS = 250, CAN_SLCAN_CLOSE_MS = 500, CAN_SLCAN_MAX_HOSTS = 8 };

#endif
