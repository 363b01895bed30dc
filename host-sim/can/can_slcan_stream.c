/* can_slcan_stream.c - SLCAN over a byte stream (see can_slcan_stream.h). */
#include "host-sim/can/can_slcan_stream.h"

#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include "host-sim/can/slcan.h"
#include "host-sim/can/slcan_adapter.h"

enum {
    IN_CAP = 4096,   /* one read's worth */
    OUT_CAP = 16384, /* ~600 frame lines: 5 ms of a saturated 1 Mbit/s bus */
    MAX_READS = 8,   /* per call, so one busy peer can not hold the caller */
    MAX_ACCEPTS = 4, /* per call; the rest wait in the backlog */
};

/* One host's stream: its own adapter (channel, bit rate, status), its own
 * buffers. */
typedef struct {
    int fd;           /* -1: a free slot */
    uint64_t serial;  /* accept order: the oldest is replaced when every slot is taken */
    bool stalled;     /* SERVER: output full, commands not read */
    uint32_t watched; /* epoll events registered for fd */
    slcan_parser parser;
    slcan_adapter adapter;
    size_t in_pos, in_len;   /* in[in_pos..in_len) not parsed yet */
    size_t out_pos, out_len; /* out[out_pos..out_len) not written yet */
    uint8_t in[IN_CAP];
    uint8_t out[OUT_CAP];
} stream_conn;

typedef struct {
    can_port base; /* base.fd is epfd */
    const char *what;
    int epfd;
    int listen_fd;
    int hold_fd;
    bool is_socket;
    uint32_t bitrate;
    unsigned nconn;      /* slots: CAN_SLCAN_MAX_HOSTS for a TCP server, else 1 */
    unsigned next;       /* the slot pump() starts at (round robin: no host starves the others) */
    uint64_t accepted;   /* serials */
    uint64_t relay_lost; /* frames one host sent that another's full output could not take */
    stream_conn c[CAN_SLCAN_MAX_HOSTS];
} stream_port;

static bool is_server(const stream_port *s)
{
    return s->base.role == CAN_PORT_SERVER;
}

bool can_slcan_check_bitrate(const char *what, can_role role, uint32_t bitrate, char *err, size_t errlen)
{
    if (slcan_bitrate_code(bitrate) >= 0 || (role == CAN_PORT_SERVER && bitrate == 0)) {
        return true;
    }
    can_errf(err, errlen,
             "%s: %u bit/s is not an SLCAN bit rate (S0..S8: 10000 20000 50000 100000 125000 "
             "250000 500000 800000 1000000%s)",
             what, (unsigned)bitrate, role == CAN_PORT_SERVER ? ", or 0 for any" : "");
    return false;
}

/* ---- buffers and the connections --------------------------------------- */

/* A message for a failed read or write: a peer that hung up says so. */
static const char *io_error(int e)
{
    return e == ECONNRESET || e == EPIPE ? "the peer closed the connection" : strerror(e);
}

static void reset_session(stream_port *s, stream_conn *c)
{
    slcan_parser_init(&c->parser, is_server(s) ? SLCAN_SIDE_ADAPTER : SLCAN_SIDE_HOST);
    slcan_adapter_init(&c->adapter, s->bitrate);
    c->in_pos = c->in_len = 0;
    c->out_pos = c->out_len = 0;
    c->stalled = false;
}

static size_t out_free(const stream_conn *c)
{
    return OUT_CAP - (c->out_len - c->out_pos);
}

static bool out_put(stream_conn *c, const char *data, size_t n)
{
    if (c->out_len + n > OUT_CAP) {
        memmove(c->out, c->out + c->out_pos, c->out_len - c->out_pos);
        c->out_len -= c->out_pos;
        c->out_pos = 0;
        if (c->out_len + n > OUT_CAP) {
            return false;
        }
    }
    memcpy(c->out + c->out_len, data, n);
    c->out_len += n;
    return true;
}

/* Writes what the stream takes now. 0, or -1 if the stream failed. */
static int flush_out(stream_port *s, stream_conn *c)
{
    while (c->out_pos < c->out_len) {
        const size_t len = c->out_len - c->out_pos;
        ssize_t n = s->is_socket ? send(c->fd, c->out + c->out_pos, len, MSG_NOSIGNAL)
                                 : write(c->fd, c->out + c->out_pos, len);
        if (n > 0) {
            c->out_pos += (size_t)n;
        } else if (n < 0 && errno == EINTR) {
            continue;
        } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            break;
        } else {
            return can_port_fail(&s->base, "%s %s: write: %s", s->what, s->base.name,
                                 n < 0 ? io_error(errno) : "no progress");
        }
    }
    if (c->out_pos == c->out_len) {
        c->out_pos = c->out_len = 0;
    }
    return 0;
}

/* EPOLLIN unless stalled, EPOLLOUT while output is pending. Level-triggered,
 * so the caller's poll on epfd wakes exactly when there is work. */
static void set_interest(stream_port *s, stream_conn *c)
{
    if (c->fd < 0) {
        return;
    }
    const uint32_t want = (c->stalled ? 0u : (uint32_t)EPOLLIN) | (c->out_len > c->out_pos ? (uint32_t)EPOLLOUT : 0u);
    if (want != c->watched) {
        struct epoll_event ev = {.events = want, .data = {.fd = c->fd}};
        if (epoll_ctl(s->epfd, EPOLL_CTL_MOD, c->fd, &ev) == 0) {
            c->watched = want;
        }
    }
}

static int attach(stream_port *s, stream_conn *c, int fd)
{
    struct epoll_event ev = {.events = EPOLLIN, .data = {.fd = fd}};
    if (epoll_ctl(s->epfd, EPOLL_CTL_ADD, fd, &ev) != 0) {
        return -1;
    }
    c->fd = fd;
    c->watched = EPOLLIN;
    c->serial = s->accepted++;
    reset_session(s, c);
    return 0;
}

static void detach(stream_port *s, stream_conn *c)
{
    if (c->fd >= 0) {
        epoll_ctl(s->epfd, EPOLL_CTL_DEL, c->fd, NULL);
        close(c->fd);
        c->fd = -1;
    }
    reset_session(s, c);
}

/* The stream ended or failed (base.error says how). A TCP SERVER forgets
 * the host and serves the others, and the next: 0. Anything else: -1, for
 * good. */
static int lost(stream_port *s, stream_conn *c)
{
    const bool keep_serving = is_server(s) && s->listen_fd >= 0;
    detach(s, c);
    return keep_serving ? 0 : -1;
}

static unsigned hosts(const stream_port *s)
{
    unsigned n = 0;
    for (unsigned i = 0; i < s->nconn; i++) {
        n += s->c[i].fd >= 0;
    }
    return n;
}

/* A slot for a new host: a free one, else the oldest host's (so a tool
 * that died or hung never locks the others out). */
static stream_conn *slot_for_new(stream_port *s)
{
    stream_conn *old = &s->c[0];
    for (unsigned i = 0; i < s->nconn; i++) {
        if (s->c[i].fd < 0) {
            return &s->c[i];
        }
        if (s->c[i].serial < old->serial) {
            old = &s->c[i];
        }
    }
    detach(s, old);
    return old;
}

static void accept_new(stream_port *s)
{
    for (int i = 0; i < MAX_ACCEPTS; i++) {
        int fd = accept(s->listen_fd, NULL, NULL);
        if (fd < 0) {
            if (errno == EINTR || errno == ECONNABORTED) {
                continue;
            }
            return; /* EAGAIN: no one waiting; EMFILE and the like: retried next call */
        }
        const int one = 1;
        if (fcntl(fd, F_SETFL, O_NONBLOCK) != 0 || fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) {
            close(fd);
            continue;
        }
        /* Small lines, each a whole message: send them now, not after
         * Nagle's 40 ms. */
        setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        if (attach(s, slot_for_new(s), fd) != 0) {
            close(fd);
            continue;
        }
        s->base.stats.connections++;
    }
}

/* ---- events ------------------------------------------------------------ */

static int deliver(stream_port *s, const hal_can_frame *in, hal_can_frame *out)
{
    if (!can_port_accepts(&s->base, in)) {
        s->base.stats.rx_filtered++;
        return 0;
    }
    *out = *in;
    return 1;
}

/* A frame host `from` put on the bus reaches every other host whose
 * channel is open, as every node on a bus sees every frame (an adapter
 * does not echo a host's own frames). */
static void relay(stream_port *s, const stream_conn *from, const hal_can_frame *f)
{
    char line[SLCAN_LINE_BUF];
    size_t n = 0;
    for (unsigned i = 0; i < s->nconn; i++) {
        stream_conn *c = &s->c[i];
        if (c == from || c->fd < 0 || !slcan_adapter_forwards(&c->adapter)) {
            continue;
        }
        if (n == 0) {
            n = slcan_encode_frame(f, line);
        }
        if (!out_put(c, line, n)) {
            slcan_adapter_flag(&c->adapter, SLCAN_STATUS_RX_FIFO_FULL);
            s->relay_lost++;
        }
    }
}

/* One parsed line. 1 if *f is a frame for the caller. */
static int handle_event(stream_port *s, stream_conn *c, const slcan_event *ev, hal_can_frame *f)
{
    if (is_server(s)) {
        char reply[SLCAN_LINE_BUF];
        bool to_bus;
        size_t n = slcan_adapter_handle(&c->adapter, ev, reply, &to_bus);
        if (n == 1 && reply[0] == SLCAN_BEL) {
            s->base.stats.peer_errors++;
        }
        (void)out_put(c, reply, n); /* room checked by the caller */
        if (!to_bus) {
            return 0;
        }
        relay(s, c, &ev->frame);
        return deliver(s, &ev->frame, f);
    }
    switch (ev->kind) {
    case SLCAN_EV_FRAME:
        return deliver(s, &ev->frame, f);
    case SLCAN_EV_REPLY:
        /* z/Z and CR acknowledge our frames; nothing to do. A BEL means
         * the adapter refused one (channel closed by someone?). */
        if (ev->reply == SLCAN_REPLY_ERROR) {
            s->base.stats.peer_errors++;
            can_port_fail(&s->base, "%s %s: the adapter answered BEL (refused a frame)", s->what, s->base.name);
        }
        return 0;
    case SLCAN_EV_ERROR:
        s->base.stats.peer_errors++;
        can_port_fail(&s->base, "%s %s: malformed line from the adapter (%s)", s->what, s->base.name,
                      slcan_error_name(ev->error));
        return 0;
    default:
        return 0;
    }
}

/* One stream's work now, without waiting: writes, reads and parses until
 * a frame for the caller turns up (1), there is nothing more to do (0) or
 * the stream is gone for good (-1). Bounded: at most MAX_READS reads of
 * IN_CAP bytes. */
static int pump_conn(stream_port *s, stream_conn *c, hal_can_frame *f)
{
    if (flush_out(s, c) != 0) {
        return lost(s, c);
    }
    for (int reads = 0;;) {
        while (c->in_pos < c->in_len) {
            if (is_server(s) && out_free(c) < SLCAN_LINE_BUF) {
                if (flush_out(s, c) != 0) {
                    return lost(s, c);
                }
                if (out_free(c) < SLCAN_LINE_BUF) {
                    c->stalled = true; /* resumed once EPOLLOUT fires */
                    return 0;
                }
            }
            slcan_event ev;
            c->in_pos += slcan_parser_feed_buf(&c->parser, c->in + c->in_pos, c->in_len - c->in_pos, &ev);
            if (ev.kind != SLCAN_EV_NONE && handle_event(s, c, &ev, f) == 1) {
                if (flush_out(s, c) != 0) {
                    (void)lost(s, c); /* the frame did reach the bus */
                }
                return 1;
            }
        }
        c->stalled = false;
        c->in_pos = c->in_len = 0;
        if (flush_out(s, c) != 0) {
            return lost(s, c);
        }
        if (reads++ == MAX_READS) {
            return 0;
        }
        ssize_t n = read(c->fd, c->in, IN_CAP);
        if (n > 0) {
            c->in_len = (size_t)n;
        } else if (n == 0) {
            can_port_fail(&s->base, "%s %s: the peer closed the connection", s->what, s->base.name);
            return lost(s, c);
        } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
            return 0;
        } else if (errno != EINTR) {
            can_port_fail(&s->base, "%s %s: read: %s", s->what, s->base.name, io_error(errno));
            return lost(s, c);
        }
    }
}

/* Every stream's work, from the slot after the last one that gave a frame
 * (so one busy host can not starve the others): 1 with a frame, 0, or -1
 * (the one stream of a pty or a CLIENT is gone for good). */
static int pump(stream_port *s, hal_can_frame *f)
{
    if (s->listen_fd >= 0) {
        accept_new(s);
    }
    for (unsigned k = 0; k < s->nconn; k++) {
        const unsigned i = (s->next + k) % s->nconn;
        stream_conn *c = &s->c[i];
        if (c->fd < 0) {
            continue;
        }
        const int r = pump_conn(s, c, f);
        if (r != 0) {
            s->next = (i + 1) % s->nconn;
            return r;
        }
    }
    /* No stream: a TCP server waits for the next host; for the others the
     * stream was the port, and base.error says how it ended. */
    return s->listen_fd < 0 && hosts(s) == 0 ? -1 : 0;
}

/* ---- can_port ops ------------------------------------------------------ */

static void set_interest_all(stream_port *s)
{
    for (unsigned i = 0; i < s->nconn; i++) {
        set_interest(s, &s->c[i]);
    }
}

static int st_recv(can_port *p, hal_can_frame *f, int timeout_ms)
{
    stream_port *s = (stream_port *)p;
    const int64_t deadline = can_deadline(timeout_ms);
    for (;;) {
        const int r = pump(s, f);
        set_interest_all(s);
        if (r != 0) {
            return r;
        }
        const int wait = can_remaining_ms(deadline);
        if (wait == 0) {
            return 0;
        }
        struct epoll_event evs[4];
        if (epoll_wait(s->epfd, evs, 4, wait) < 0 && errno != EINTR) {
            return can_port_fail(p, "%s %s: epoll_wait: %s", s->what, p->name, strerror(errno));
        }
    }
}

/* To one stream: 0, or -1 with base.error set. */
static int send_conn(stream_port *s, stream_conn *c, const char *line, size_t n)
{
    if (is_server(s) && !slcan_adapter_forwards(&c->adapter)) {
        return can_port_fail(&s->base, "%s %s: the host has not opened the channel (O)", s->what, s->base.name);
    }
    if (!out_put(c, line, n)) {
        if (flush_out(s, c) != 0) {
            (void)lost(s, c);
            return -1;
        }
        if (!out_put(c, line, n)) {
            slcan_adapter_flag(&c->adapter, SLCAN_STATUS_RX_FIFO_FULL);
            return can_port_fail(&s->base, "%s %s: output full (the peer is not reading)", s->what, s->base.name);
        }
    }
    if (flush_out(s, c) != 0) {
        (void)lost(s, c);
        return -1;
    }
    set_interest(s, c);
    return 0;
}

/* A SERVER's frame goes to every host (the bus): 0 if at least one took
 * it, else -1 with the reason of the last that did not. */
static int st_send(can_port *p, const hal_can_frame *f)
{
    stream_port *s = (stream_port *)p;
    if (hosts(s) == 0) {
        if (s->listen_fd >= 0) {
            return can_port_fail(p, "%s %s: no SLCAN host connected", s->what, p->name);
        }
        return -1; /* base.error still says how the stream ended */
    }
    char line[SLCAN_LINE_BUF];
    const size_t n = slcan_encode_frame(f, line); /* f was checked by can_port_send() */
    int taken = 0;
    for (unsigned i = 0; i < s->nconn; i++) {
        if (s->c[i].fd >= 0 && send_conn(s, &s->c[i], line, n) == 0) {
            taken++;
        }
    }
    return taken > 0 ? 0 : -1;
}

/* CLIENT set-up, below; closing uses them too */
static int client_send(stream_port *s, slcan_cmd cmd, uint32_t arg, bool flush, char shown[SLCAN_LINE_BUF]);
static int client_wait(stream_port *s, slcan_cmd cmd, int64_t until, slcan_reply *got);

static void st_close(can_port *p)
{
    stream_port *s = (stream_port *)p;
    for (unsigned i = 0; i < s->nconn; i++) {
        stream_conn *c = &s->c[i];
        if (!is_server(s) && c->fd >= 0) {
            /* Leave the adapter closed, as python-can and slcand do, and
             * only once it has taken the C (its answer, or
             * CAN_SLCAN_CLOSE_MS): a host that hangs up while the adapter
             * is still sending to it can lose its last bytes on the way
             * (QEMU's chardev drops a connection whose write failed, with
             * the input not yet read), and the adapter would keep the
             * channel open and a "C" without its CR for the next host
             * (client_sync copes with that too). A CLIENT has the one
             * stream, c[0]. */
            char shown[SLCAN_LINE_BUF];
            slcan_reply r;
            if (client_send(s, SLCAN_CMD_CLOSE, 0, false, shown) == 0) {
                (void)client_wait(s, SLCAN_CMD_CLOSE, can_deadline(CAN_SLCAN_CLOSE_MS), &r);
            }
        }
        if (c->fd >= 0) {
            close(c->fd);
        }
    }
    if (s->listen_fd >= 0) {
        close(s->listen_fd);
    }
    if (s->hold_fd >= 0) {
        close(s->hold_fd);
    }
    close(s->epfd);
    free(s);
}

static const can_port_ops stream_ops = {
    .send = st_send,
    .recv = st_recv,
    .apply_filters = NULL,
    .close = st_close,
};

/* ---- CLIENT set-up ----------------------------------------------------- */

/* Queues one command line (with a CR before it if flush: see client_sync)
 * and writes what the stream takes. 0, or -1 (base.error set). */
static int client_send(stream_port *s, slcan_cmd cmd, uint32_t arg, bool flush, char shown[SLCAN_LINE_BUF])
{
    stream_conn *c = &s->c[0];
    char line[SLCAN_LINE_BUF];
    const size_t n = slcan_encode_command(cmd, arg, line);
    memcpy(shown, line, n - 1); /* for messages: the command without its CR */
    shown[n - 1] = '\0';
    if ((flush && !out_put(c, "\r", 1)) || !out_put(c, line, n) || flush_out(s, c) != 0) {
        return -1;
    }
    return 0;
}

/* Waits until `until` for the reply to a command: the version line for V,
 * otherwise OK or BEL. Other lines (frames from a channel an earlier host
 * left open, stale replies to its commands, version lines answering a V
 * sent again) are skipped. 0 with *got set, 1 if `until` passed first, or
 * -1 (base.error set). */
static int client_wait(stream_port *s, slcan_cmd cmd, int64_t until, slcan_reply *got)
{
    stream_conn *c = &s->c[0];
    for (;;) {
        while (c->in_pos < c->in_len) {
            slcan_event ev;
            c->in_pos += slcan_parser_feed_buf(&c->parser, c->in + c->in_pos, c->in_len - c->in_pos, &ev);
            if (ev.kind != SLCAN_EV_REPLY) {
                continue;
            }
            if (cmd == SLCAN_CMD_VERSION ? ev.reply == SLCAN_REPLY_VERSION
                                         : ev.reply == SLCAN_REPLY_OK || ev.reply == SLCAN_REPLY_ERROR) {
                *got = ev.reply;
                return 0;
            }
        }
        c->in_pos = c->in_len = 0;
        if (flush_out(s, c) != 0) {
            return -1;
        }
        const int wait = can_remaining_ms(until);
        if (wait == 0) {
            return 1;
        }
        struct pollfd pfd = {.fd = c->fd, .events = POLLIN};
        if (c->out_len > c->out_pos) {
            pfd.events |= POLLOUT;
        }
        if (poll(&pfd, 1, wait) < 0 && errno != EINTR) {
            return can_port_fail(&s->base, "%s %s: poll: %s", s->what, s->base.name, strerror(errno));
        }
        ssize_t r = read(c->fd, c->in, IN_CAP);
        if (r > 0) {
            c->in_len = (size_t)r;
        } else if (r == 0 || errno == ECONNRESET) {
            return can_port_fail(&s->base, "%s %s: the adapter closed the connection during set-up", s->what,
                                 s->base.name);
        } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            return can_port_fail(&s->base, "%s %s: read: %s", s->what, s->base.name, strerror(errno));
        }
    }
}

/* Sends one command and waits for its reply (client_wait) until the
 * set-up's deadline. 0 with *got set, or -1 (base.error set). */
static int client_command(stream_port *s, slcan_cmd cmd, uint32_t arg, int64_t deadline, slcan_reply *got)
{
    char shown[SLCAN_LINE_BUF];
    if (client_send(s, cmd, arg, false, shown) != 0) {
        return -1;
    }
    const int r = client_wait(s, cmd, deadline, got);
    if (r == 1) {
        return can_port_fail(&s->base, "%s %s: no reply to '%s' within %d ms (not an SLCAN adapter?)", s->what,
                             s->base.name, shown, CAN_SLCAN_SETUP_MS);
    }
    return r;
}

/* Gets in step with the adapter: CR V, until the version line comes back.
 * The CR ends whatever line an earlier host left unfinished (an adapter
 * keeps its line across hosts: a serial one, or QEMU's USART behind its
 * TCP chardev, where a host that hung up while the board was sending lost
 * the CR of its last "C"; that "C" and our "V" would be the one line "CV",
 * answered with a BEL); the adapter ignores an empty line. Sent again every
 * CAN_SLCAN_RESYNC_MS without the version line: an adapter that is still
 * starting (its UART not on yet) drops what it is sent, and a BEL means
 * the line was not ours. Each CR V is answered by a version line or by
 * nothing, and the later commands skip version lines, so the replies stay
 * in step. On a tty, everything before the version line is skipped too
 * (replies to the previous host's last commands may still be on their
 * way). 0, or -1 (base.error set). */
static int client_sync(stream_port *s, int64_t deadline)
{
    char shown[SLCAN_LINE_BUF];
    for (;;) {
        if (client_send(s, SLCAN_CMD_VERSION, 0, true, shown) != 0) {
            return -1;
        }
        int64_t until = can_deadline(CAN_SLCAN_RESYNC_MS);
        if (until > deadline) {
            until = deadline;
        }
        slcan_reply r;
        const int w = client_wait(s, SLCAN_CMD_VERSION, until, &r);
        if (w <= 0) {
            return w;
        }
        if (can_remaining_ms(deadline) == 0) {
            return can_port_fail(&s->base, "%s %s: no reply to '%s' within %d ms (not an SLCAN adapter?)", s->what,
                                 s->base.name, shown, CAN_SLCAN_SETUP_MS);
        }
    }
}

/* In step first (client_sync), then C (either answer: a closed adapter may
 * refuse it), Sn, O, as python-can and slcand do. */
static int client_setup(stream_port *s)
{
    const int64_t deadline = can_deadline(CAN_SLCAN_SETUP_MS);
    const int code = slcan_bitrate_code(s->bitrate);
    /* set by client_command on success; refused until then (clang-tidy:
     * it can not see that can_port_fail always returns -1) */
    slcan_reply r = SLCAN_REPLY_ERROR;
    if (!s->is_socket) {
        (void)tcflush(s->c[0].fd, TCIFLUSH);
    }
    if (client_sync(s, deadline) != 0 || client_command(s, SLCAN_CMD_CLOSE, 0, deadline, &r) != 0 ||
        client_command(s, SLCAN_CMD_SET_BITRATE, (uint32_t)code, deadline, &r) != 0) {
        return -1;
    }
    if (r != SLCAN_REPLY_OK) {
        return can_port_fail(&s->base, "%s %s: the adapter refused S%d (%u bit/s; the bus runs at another rate?)",
                             s->what, s->base.name, code, (unsigned)s->bitrate);
    }
    if (client_command(s, SLCAN_CMD_OPEN, 0, deadline, &r) != 0) {
        return -1;
    }
    if (r != SLCAN_REPLY_OK) {
        return can_port_fail(&s->base, "%s %s: the adapter refused O (open the channel)", s->what, s->base.name);
    }
    return 0;
}

can_port *can_slcan_stream_open(const slcan_stream_setup *su, char *err, size_t errlen)
{
    stream_port *s = calloc(1, sizeof *s);
    int epfd = s != NULL ? epoll_create1(EPOLL_CLOEXEC) : -1;
    if (epfd < 0) {
        can_errf(err, errlen, "%s: %s", su->what, s != NULL ? strerror(errno) : "out of memory");
        free(s);
        for (int i = 0; i < 3; i++) {
            const int fd = i == 0 ? su->listen_fd : i == 1 ? su->fd : su->hold_fd;
            if (fd >= 0) {
                close(fd);
            }
        }
        return NULL;
    }
    can_port_init_base(&s->base, &stream_ops, su->role, su->filters, su->n);
    snprintf(s->base.name, sizeof s->base.name, "%s", su->name);
    s->what = su->what;
    s->epfd = epfd;
    s->base.fd = epfd;
    s->listen_fd = su->listen_fd;
    s->hold_fd = su->hold_fd;
    s->is_socket = su->is_socket;
    s->bitrate = su->bitrate;
    s->nconn = su->role == CAN_PORT_SERVER && su->listen_fd >= 0 ? CAN_SLCAN_MAX_HOSTS : 1u;
    for (unsigned i = 0; i < CAN_SLCAN_MAX_HOSTS; i++) {
        s->c[i].fd = -1;
        reset_session(s, &s->c[i]);
    }

    int fail_errno = 0;
    if (s->listen_fd >= 0) {
        struct epoll_event ev = {.events = EPOLLIN, .data = {.fd = s->listen_fd}};
        if (epoll_ctl(epfd, EPOLL_CTL_ADD, s->listen_fd, &ev) != 0) {
            fail_errno = errno;
        }
    }
    if (su->fd >= 0 && fail_errno == 0 && attach(s, &s->c[0], su->fd) != 0) {
        fail_errno = errno;
    }
    if (fail_errno != 0) {
        if (s->c[0].fd < 0 && su->fd >= 0) {
            close(su->fd);
        }
        can_errf(err, errlen, "%s: epoll_ctl: %s", su->what, strerror(fail_errno));
        st_close(&s->base);
        return NULL;
    }
    if (!is_server(s) && client_setup(s) != 0) {
        can_errf(err, errlen, "%s", s->base.error);
        st_close(&s->base);
        return NULL;
    }
    return &s->base;
}
