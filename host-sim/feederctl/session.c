/* session.c - see session.h. */
#include "host-sim/feederctl/session.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "host-sim/feederctl/exit_status.h"

static volatile sig_atomic_t interrupted;

static void on_signal(int sig)
{
    (void)sig;
    interrupted = 1;
}

void session_catch_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

bool session_interrupted(void)
{
    return interrupted != 0;
}

void session_clear_interrupt(void)
{
    interrupted = 0;
}

/* The transport's form (the port checks the rest when it opens it). */
static bool spec_ok(const char *spec)
{
    if (strncmp(spec, "socketcan:", 10) == 0) {
        return spec[10] != '\0' && strlen(spec + 10) < 16; /* IFNAMSIZ */
    }
    if (strncmp(spec, "slcan-pty:", 10) == 0) {
        return spec[10] != '\0';
    }
    if (strncmp(spec, "slcan-tcp:", 10) != 0) {
        return false;
    }
    const char *colon = strrchr(spec + 10, ':');
    long port;
    return colon && colon != spec + 10 && opt_long(colon + 1, 1, 65535, &port) == 0;
}

static bool bitrate_ok(long b)
{
    return b == 125000 || b == 250000 || b == 500000 || b == 1000000;
}

int session_config_parse(const opt_values *v, session_config *c)
{
    const char *node = v->val[OPT_NODE], *timeout = v->val[OPT_TIMEOUT_MS], *bitrate = v->val[OPT_BITRATE];
    long n = 1, t = 1000, b = 500000;
    if (node && opt_long(node, 0, PROTO_NODE_MAX, &n)) {
        return usage_error("--node: expected 0..63, got '%s'", node);
    }
    if (timeout && opt_long(timeout, 1, 60000, &t)) {
        return usage_error("--timeout-ms: expected 1..60000, got '%s'", timeout);
    }
    if (bitrate && (opt_long(bitrate, 1, 1000000, &b) || !bitrate_ok(b))) {
        return usage_error("--bitrate: expected 125000, 250000, 500000 or 1000000, got '%s'", bitrate);
    }
    c->spec = v->val[OPT_CAN];
    c->node = (unsigned)n;
    c->timeout_ms = (int)t;
    c->bitrate = (uint32_t)b;
    return 0;
}

int session_config_transport(const session_config *c)
{
    if (!c->spec) {
        return usage_error("missing --can TRANSPORT");
    }
    if (!spec_ok(c->spec)) {
        return usage_error("--can: expected socketcan:IFACE, slcan-tcp:HOST:PORT or slcan-pty:PATH, got '%s'", c->spec);
    }
    return 0;
}

int session_open(session *s, const session_config *c, bool all_nodes)
{
    /* only what the answers come from: the node's output range, or every
     * node's (broadcast, scan) */
    hal_can_filter filt;
    if (all_nodes || c->node == PROTO_NODE_BROADCAST) {
        filt = (hal_can_filter){.match = PROTO_TO_FEEDER_LIMIT, .mask = PROTO_TO_FEEDER_LIMIT};
    } else {
        filt = (hal_can_filter){.match = (uint16_t)proto_id(c->node, PROTO_TO_FEEDER_LIMIT),
                                .mask = PROTO_NODE_MASK | PROTO_TO_FEEDER_LIMIT};
    }
    char err[300];
    s->node = c->node;
    s->timeout_ms = c->timeout_ms;
    s->port = can_port_open(c->spec, CAN_PORT_CLIENT, c->bitrate, &filt, 1, err, sizeof err);
    if (!s->port) {
        return fc_fail(EXIT_TRANSPORT, "%s", err);
    }
    return 0;
}

void session_close(session *s)
{
    fflush(stdout);
    if (s->port) {
        can_port_close(s->port);
        s->port = NULL;
    }
}

double session_now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double session_deadline(const session *s)
{
    return session_now_s() + s->timeout_ms / 1000.0;
}

int session_failed(session *s)
{
    return fc_fail(EXIT_TRANSPORT, "%s", can_port_error(s->port));
}

int session_send(session *s, const proto_msg *m)
{
    hal_can_frame f;
    if (proto_encode(m, &f) != 0) { /* the arguments were checked: a bug */
        return fc_fail(EXIT_TRANSPORT, "internal error: %s does not encode", proto_cmd_name(m->cmd));
    }
    if (can_port_send(s->port, &f) != 0) {
        return session_failed(s);
    }
    return 0;
}

int session_recv(session *s, proto_msg *m, double deadline)
{
    for (;;) {
        if (interrupted) {
            return 0;
        }
        double left = deadline - session_now_s();
        if (left <= 0) {
            return 0;
        }
        /* short waits, so a signal is seen promptly */
        int ms = left > 0.1 ? 100 : (int)ceil(left * 1000);
        hal_can_frame f;
        int r = can_port_recv(s->port, &f, ms);
        if (r < 0) {
            return -1;
        }
        if (r == 1 && proto_decode(&f, m) == FW_OK) {
            return 1;
        }
    }
}

static int io_send(void *ctx, const hal_can_frame *f)
{
    return can_port_send(((session *)ctx)->port, f) == 0 ? 0 : -1;
}

static int io_recv(void *ctx, hal_can_frame *f, int timeout_ms)
{
    if (interrupted) {
        return -1;
    }
    int r = can_port_recv(((session *)ctx)->port, f, timeout_ms > 100 ? 100 : timeout_ms);
    return r < 0 ? -1 : r;
}

static double io_now(void *ctx)
{
    (void)ctx;
    return session_now_s();
}

void session_xfer_io(session *s, xfer_io *io)
{
    *io = (xfer_io){.ctx = s, .send = io_send, .recv = io_recv, .now_s = io_now};
}
