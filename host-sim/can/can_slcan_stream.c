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

typedef struct {
    can_port base; /* base.fd is epfd */
    const char *what;
    int epfd;
    int listen_fd;
    int fd; /* the current stream, -1 if none */
    int hold_fd;
    bool is_socket;
    bool stalled;     /* SERVER: output full, commands not read */
    uint32_t watched; /* epoll events registered for fd */
    uint32_t bitrate;
    slcan_parser parser;
    slcan_adapter adapter;
    size_t in_pos, in_len;   /* in[in_pos..in_len) not parsed yet */
    size_t out_pos, out_len; /* out[out_pos..out_len) not written yet */
    uint8_t in[IN_CAP];
    uint8_t out[OUT_CAP];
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

/* ---- buffers and the connection ---------------------------------------- */

/* A message for a failed read or write: a peer that hung up says so. */
static const char *io_error(int e)
{
    return e == ECONNRESET || e == EPIPE ? "the peer closed the connection" : strerror(e);
}

static void reset_session(stream_port *s)
{
    slcan_parser_init(&s->parser, is_server(s) ? SLCAN_SIDE_ADAPTER : SLCAN_SIDE_HOST);
    slcan_adapter_init(&s->adapter, s->bitrate);
    s->in_pos = s->in_len = 0;
    s->out_pos = s->out_len = 0;
    s->stalled = false;
}

static size_t out_free(const stream_port *s)
{
    return OUT_CAP - (s->out_len - s->out_pos);
}

static bool out_put(stream_port *s, const char *data, size_t n)
{
    if (s->out_len + n > OUT_CAP) {
        memmove(s->out, s->out + s->out_pos, s->out_len - s->out_pos);
        s->out_len -= s->out_pos;
        s->out_pos = 0;
        if (s->out_len + n > OUT_CAP) {
            return false;
        }
    }
    memcpy(s->out + s->out_len, data, n);
    s->out_len += n;
    return true;
}

/* Writes what the stream takes now. 0, or -1 if the stream failed. */
static int flush_out(stream_port *s)
{
    while (s->out_pos < s->out_len) {
        const size_t len = s->out_len - s->out_pos;
        ssize_t n = s->is_socket ? send(s->fd, s->out + s->out_pos, len, MSG_NOSIGNAL)
                                 : write(s->fd, s->out + s->out_pos, len);
        if (n > 0) {
            s->out_pos += (size_t)n;
        } else if (n < 0 && errno == EINTR) {
            continue;
        } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            break;
        } else {
            return can_port_fail(&s->base, "%s %s: write: %s", s->what, s->base.name,
                                 n < 0 ? io_error(errno) : "no progress");
        }
    }
    if (s->out_pos == s->out_len) {
        s->out_pos = s->out_len = 0;
    }
    return 0;
}

/* EPOLLIN unless stalled, EPOLLOUT while output is pending. Level-triggered,
 * so the caller's poll on epfd wakes exactly when there is work. */
static void set_interest(stream_port *s)
{
    if (s->fd < 0) {
        return;
    }
    const uint32_t want = (s->stalled ? 0u : (uint32_t)EPOLLIN) | (s->out_len > s->out_pos ? (uint32_t)EPOLLOUT : 0u);
    if (want != s->watched) {
        struct epoll_event ev = {.events = want, .data = {.fd = s->fd}};
        if (epoll_ctl(s->epfd, EPOLL_CTL_MOD, s->fd, &ev) == 0) {
            s->watched = want;
        }
    }
}

static int attach(stream_port *s, int fd)
{
    struct epoll_event ev = {.events = EPOLLIN, .data = {.fd = fd}};
    if (epoll_ctl(s->epfd, EPOLL_CTL_ADD, fd, &ev) != 0) {
        return -1;
    }
    s->fd = fd;
    s->watched = EPOLLIN;
    reset_session(s);
    return 0;
}

static void detach(stream_port *s)
{
    if (s->fd >= 0) {
        epoll_ctl(s->epfd, EPOLL_CTL_DEL, s->fd, NULL);
        close(s->fd);
        s->fd = -1;
    }
    reset_session(s);
}

/* The stream ended or failed (base.error says how). A TCP SERVER forgets
 * the host and waits for the next: 0. Anything else: -1, for good. */
static int lost(stream_port *s)
{
    const bool keep_serving = is_server(s) && s->listen_fd >= 0;
    detach(s);
    return keep_serving ? 0 : -1;
}

static void accept_new(stream_port *s)
{
    for (int i = 0; i < MAX_ACCEPTS; i++) {
        int c = accept(s->listen_fd, NULL, NULL);
        if (c < 0) {
            if (errno == EINTR || errno == ECONNABORTED) {
                continue;
            }
            return; /* EAGAIN: no one waiting; EMFILE and the like: retried next call */
        }
        const int one = 1;
        if (fcntl(c, F_SETFL, O_NONBLOCK) != 0 || fcntl(c, F_SETFD, FD_CLOEXEC) != 0) {
            close(c);
            continue;
        }
        /* Small lines, each a whole message: send them now, not after
         * Nagle's 40 ms. */
        setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        detach(s); /* the newest host wins */
        if (attach(s, c) != 0) {
            close(c);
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

/* One parsed line. 1 if *f is a frame for the caller. */
static int handle_event(stream_port *s, const slcan_event *ev, hal_can_frame *f)
{
    if (is_server(s)) {
        char reply[SLCAN_LINE_BUF];
        bool to_bus;
        size_t n = slcan_adapter_handle(&s->adapter, ev, reply, &to_bus);
        if (n == 1 && reply[0] == SLCAN_BEL) {
            s->base.stats.peer_errors++;
        }
        (void)out_put(s, reply, n); /* room checked by the caller */
        return to_bus ? deliver(s, &ev->frame, f) : 0;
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

/* Does all the work there is now, without waiting: accepts, writes, reads
 * and parses until a frame for the caller turns up (1), there is nothing
 * more to do (0) or the stream is gone for good (-1). Bounded: at most
 * MAX_READS reads of IN_CAP bytes. */
static int pump(stream_port *s, hal_can_frame *f)
{
    if (s->listen_fd >= 0) {
        accept_new(s);
    }
    if (s->fd < 0) {
        /* No stream: a TCP server waits for the next host; for the others
         * the stream was the port, and base.error says how it ended. */
        return s->listen_fd >= 0 ? 0 : -1;
    }
    if (flush_out(s) != 0) {
        return lost(s);
    }
    for (int reads = 0;;) {
        while (s->in_pos < s->in_len) {
            if (is_server(s) && out_free(s) < SLCAN_LINE_BUF) {
                if (flush_out(s) != 0) {
                    return lost(s);
                }
                if (out_free(s) < SLCAN_LINE_BUF) {
                    s->stalled = true; /* resumed once EPOLLOUT fires */
                    return 0;
                }
            }
            slcan_event ev;
            s->in_pos += slcan_parser_feed_buf(&s->parser, s->in + s->in_pos, s->in_len - s->in_pos, &ev);
            if (ev.kind != SLCAN_EV_NONE && handle_event(s, &ev, f) == 1) {
                if (flush_out(s) != 0) {
                    (void)lost(s); /* the frame did reach the bus */
                }
                return 1;
            }
        }
        s->stalled = false;
        s->in_pos = s->in_len = 0;
        if (flush_out(s) != 0) {
            return lost(s);
        }
        if (reads++ == MAX_READS) {
            return 0;
        }
        ssize_t n = read(s->fd, s->in, IN_CAP);
        if (n > 0) {
            s->in_len = (size_t)n;
        } else if (n == 0) {
            can_port_fail(&s->base, "%s %s: the peer closed the connection", s->what, s->base.name);
            return lost(s);
        } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
            return 0;
        } else if (errno != EINTR) {
            can_port_fail(&s->base, "%s %s: read: %s", s->what, s->base.name, io_error(errno));
            return lost(s);
        }
    }
}

/* ---- can_port ops ------------------------------------------------------ */

static int st_recv(can_port *p, hal_can_frame *f, int timeout_ms)
{
    stream_port *s = (stream_port *)p;
    const int64_t deadline = can_deadline(timeout_ms);
    for (;;) {
        const int r = pump(s, f);
        set_interest(s);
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

static int st_send(can_port *p, const hal_can_frame *f)
{
    stream_port *s = (stream_port *)p;
    if (s->fd < 0) {
        if (s->listen_fd >= 0) {
            return can_port_fail(p, "%s %s: no SLCAN host connected", s->what, p->name);
        }
        return -1; /* base.error still says how the stream ended */
    }
    if (is_server(s) && !slcan_adapter_forwards(&s->adapter)) {
        return can_port_fail(p, "%s %s: the host has not opened the channel (O)", s->what, p->name);
    }
    char line[SLCAN_LINE_BUF];
    const size_t n = slcan_encode_frame(f, line); /* f was checked by can_port_send() */
    if (!out_put(s, line, n)) {
        if (flush_out(s) != 0) {
            (void)lost(s);
            return -1;
        }
        if (!out_put(s, line, n)) {
            slcan_adapter_flag(&s->adapter, SLCAN_STATUS_RX_FIFO_FULL);
            return can_port_fail(p, "%s %s: output full (the peer is not reading)", s->what, p->name);
        }
    }
    if (flush_out(s) != 0) {
        (void)lost(s);
        return -1;
    }
    set_interest(s);
    return 0;
}

/* CLIENT set-up, below; closing uses them too */
static int client_send(stream_port *s, slcan_cmd cmd, uint32_t arg, bool flush, char shown[SLCAN_LINE_BUF]);
static int client_wait(stream_port *s, slcan_cmd cmd, int64_t until, slcan_reply *got);

static void st_close(can_port *p)
{
    stream_port *s = (stream_port *)p;
    if (!is_server(s) && s->fd >= 0) {
        /* Leave the adapter closed, as python-can and slcand do, and only
         * once it has taken the C (its answer, or CAN_SLCAN_CLOSE_MS): a
         * host that hangs up while the adapter is still sending to it can
         * lose its last bytes on the way (QEMU's chardev drops a
         * connection whose write failed, with the input not yet read), and
         * the adapter would keep the channel open and a "C" without its CR
         * for the next host (client_sync copes with that too). */
        char shown[SLCAN_LINE_BUF];
        slcan_reply r;
        if (client_send(s, SLCAN_CMD_CLOSE, 0, false, shown) == 0) {
            (void)client_wait(s, SLCAN_CMD_CLOSE, can_deadline(CAN_SLCAN_CLOSE_MS), &r);
        }
    }
    if (s->fd >= 0) {
        close(s->fd);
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
    char line[SLCAN_LINE_BUF];
    const size_t n = slcan_encode_command(cmd, arg, line);
    memcpy(shown, line, n - 1); /* for messages: the command without its CR */
    shown[n - 1] = '\0';
    if ((flush && !out_put(s, "\r", 1)) || !out_put(s, line, n) || flush_out(s) != 0) {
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
    for (;;) {
        while (s->in_pos < s->in_len) {
            slcan_event ev;
            s->in_pos += slcan_parser_feed_buf(&s->parser, s->in + s->in_pos, s->in_len - s->in_pos, &ev);
            if (ev.kind != SLCAN_EV_REPLY) {
                continue;
            }
            if (cmd == SLCAN_CMD_VERSION ? ev.reply == SLCAN_REPLY_VERSION
                                         : ev.reply == SLCAN_REPLY_OK || ev.reply == SLCAN_REPLY_ERROR) {
                *got = ev.reply;
                return 0;
            }
        }
        s->in_pos = s->in_len = 0;
        if (flush_out(s) != 0) {
            return -1;
        }
        const int wait = can_remaining_ms(until);
        if (wait == 0) {
            return 1;
        }
        struct pollfd pfd = {.fd = s->fd, .events = POLLIN};
        if (s->out_len > s->out_pos) {
            pfd.events |= POLLOUT;
        }
        if (poll(&pfd, 1, wait) < 0 && errno != EINTR) {
            return can_port_fail(&s->base, "%s %s: poll: %s", s->what, s->base.name, strerror(errno));
        }
        ssize_t r = read(s->fd, s->in, IN_CAP);
        if (r > 0) {
            s->in_len = (size_t)r;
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
        (void)tcflush(s->fd, TCIFLUSH);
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
    s->fd = -1;
    s->hold_fd = su->hold_fd;
    s->is_socket = su->is_socket;
    s->bitrate = su->bitrate;
    reset_session(s);

    int fail_errno = 0;
    if (s->listen_fd >= 0) {
        struct epoll_event ev = {.events = EPOLLIN, .data = {.fd = s->listen_fd}};
        if (epoll_ctl(epfd, EPOLL_CTL_ADD, s->listen_fd, &ev) != 0) {
            fail_errno = errno;
        }
    }
    if (su->fd >= 0 && fail_errno == 0 && attach(s, su->fd) != 0) {
        fail_errno = errno;
    }
    if (fail_errno != 0) {
        if (s->fd < 0 && su->fd >= 0) {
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
