/* transfer_host.c - see transfer_host.h. */
#include "host-sim/feederctl/transfer_host.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "firmware/base/crc32.h"
#include "firmware/proto/protocol.h"
#include "firmware/proto/transfer.h"
#include "host-sim/feederctl/names.h"

void xfer_default_options(xfer_options *o, unsigned target)
{
    memset(o, 0, sizeof *o);
    o->node = 1;
    o->target = target;
    o->ack_timeout_ms = 200;
    o->max_queries = 5;
    o->timeout_s = 120;
}

const char *xfer_error_name(unsigned error)
{
    static const char *const names[] = {"none",  "timeout", "crc",   "truncated", "aborted",
                                        "write", "commit",  "drive", "reset"};
    return error < sizeof names / sizeof names[0] ? names[error] : "?";
}

typedef struct {
    const xfer_io *io;
    const xfer_options *o;
    xfer_result *r;
    double t0, deadline;
    int begun;     /* Begin accepted: an unsuccessful end sends Abort */
    unsigned owed; /* Queries sent whose answers may still come (after the one awaited) */
} run;

static int send_control(run *x, unsigned op, unsigned target, uint32_t len, uint32_t crc);
static int wait_answer(run *x, int ms, proto_xfer_ack *ack);

static xfer_status done(run *x, xfer_status s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(x->r->msg, sizeof x->r->msg, fmt, ap);
    va_end(ap);
    x->r->status = s;
    x->r->seconds = x->io->now_s(x->io->ctx) - x->t0;
    /* leave the feeder idle rather than waiting for its timeout (best
     * effort: the transport may be what failed) */
    if (s != XFER_OK && x->begun && s != XFER_TRANSPORT && send_control(x, PROTO_XFER_ABORT, 0, 0, 0) == 0) {
        /* and its answer, now: left for later, a next transfer would take
         * it for its Begin's */
        proto_xfer_ack a;
        (void)wait_answer(x, x->o->ack_timeout_ms, &a);
    }
    return s;
}

static int send_msg(run *x, const proto_msg *m)
{
    hal_can_frame f;
    if (proto_encode(m, &f) != 0) {
        return -1;
    }
    return x->io->send(x->io->ctx, &f);
}

static int send_control(run *x, unsigned op, unsigned target, uint32_t len, uint32_t crc)
{
    proto_msg m = {.cmd = PROTO_TRANSFER_CONTROL, .node = (uint8_t)x->o->node};
    m.u.xfer_control = (proto_xfer_control){(uint8_t)op, (uint8_t)target, len, crc, 0};
    return send_msg(x, &m);
}

static int send_segment(run *x, const uint8_t *data, uint32_t len, uint32_t seg)
{
    proto_msg m = {.cmd = PROTO_TRANSFER_DATA, .node = (uint8_t)x->o->node};
    m.u.xfer_data.segment = (uint16_t)seg;
    uint32_t at = seg * PROTO_XFER_SEGMENT_BYTES;
    for (uint32_t i = 0; i < PROTO_XFER_SEGMENT_BYTES; i++) {
        m.u.xfer_data.data[i] = at + i < len ? data[at + i] : 0;
    }
    x->r->frames_sent++;
    return send_msg(x, &m);
}

/* The node's next TransferAck (1), a CommandReject for the transfer (2:
 * r->reject_* set), none within ms (0), transport failed (-1). Other
 * frames (Heartbeat, Status, other nodes) are skipped. */
static int wait_answer(run *x, int ms, proto_xfer_ack *ack)
{
    double until = x->io->now_s(x->io->ctx) + ms / 1000.0;
    if (until > x->deadline) {
        until = x->deadline;
    }
    for (;;) {
        double left = until - x->io->now_s(x->io->ctx);
        if (left <= 0) {
            return 0;
        }
        hal_can_frame f;
        int got = x->io->recv(x->io->ctx, &f, (int)(left * 1000.0) + 1);
        if (got < 0) {
            return -1;
        }
        if (got == 0) {
            continue;
        }
        proto_msg m;
        if (proto_decode(&f, &m) != FW_OK || m.node != x->o->node) {
            continue;
        }
        if (m.cmd == PROTO_TRANSFER_ACK) {
            *ack = m.u.xfer_ack;
            return 1;
        }
        if (m.cmd == PROTO_COMMAND_REJECT &&
            (m.u.answer.command == PROTO_TRANSFER_CONTROL || m.u.answer.command == PROTO_TRANSFER_DATA)) {
            x->r->reject_cmd = m.u.answer.command;
            x->r->reject_reason = m.u.answer.reason;
            return 2;
        }
    }
}

/* An answer, with Queries after silence. 1 ack, 2 rejected, 0 no answer,
 * -1 transport. */
static int answer_or_query(run *x, proto_xfer_ack *ack)
{
    for (int q = 0;; q++) {
        int got = wait_answer(x, x->o->ack_timeout_ms, ack);
        if (got == 1) {
            x->owed += (unsigned)q; /* the node answers every Query: those may follow */
        }
        if (got != 0) {
            return got;
        }
        if (q == x->o->max_queries || x->io->now_s(x->io->ctx) >= x->deadline) {
            return 0;
        }
        x->r->queries++;
        if (send_control(x, PROTO_XFER_QUERY, 0, 0, 0) != 0) {
            return -1;
        }
    }
}

static xfer_status failed_ack(run *x, const proto_xfer_ack *a)
{
    x->r->error = a->error;
    x->r->detail = a->detail;
    return done(x, XFER_FAILED, "the feeder ended the transfer: %s%s%s", xfer_error_name(a->error),
                a->detail ? ", " : "", a->detail ? name_reject(a->detail) : "");
}

static xfer_status lost(run *x, int got, const char *when)
{
    if (got < 0) {
        return done(x, XFER_TRANSPORT, "the transport failed (%s)", when);
    }
    if (got == 2) {
        return done(x, XFER_REJECTED, "%s refused: %s", proto_cmd_name(x->r->reject_cmd),
                    name_reject(x->r->reject_reason));
    }
    return done(x, XFER_NO_ANSWER, "no answer from node %u (%s)", x->o->node, when);
}

/* Begin; after silence a Query tells whether it arrived (receiving our
 * target at segment 0: the feeder refuses a Begin while receiving, so that
 * is ours) or was lost (anything else: sent again). XFER_OK with the
 * feeder's window in *window, or the end (done() called). */
static xfer_status phase_begin(run *x, uint32_t len, uint32_t *window)
{
    const xfer_options *o = x->o;
    proto_xfer_ack a;
    for (int tries = 0;; tries++) {
        if (send_control(x, PROTO_XFER_BEGIN, o->target, len, x->r->crc32) != 0) {
            return lost(x, -1, "Begin");
        }
        int got = answer_or_query(x, &a);
        if (got != 1) {
            return lost(x, got, "Begin");
        }
        if (a.state == TRANSFER_RECEIVING && a.target == o->target && a.next_segment == 0 && a.window > 0) {
            break;
        }
        if (a.state == TRANSFER_RECEIVING || tries == o->max_queries) {
            return done(x, XFER_FAILED, "Begin answered with state %u, target %u, segment %u, window %u", a.state,
                        a.target, a.next_segment, a.window);
        }
    }
    /* ours from here (a refused Begin may be another host's transfer
     * receiving: never abort that) */
    x->begun = 1;
    *window = a.window;
    return XFER_OK;
}

/* Segments [pos, end), counting those sent before as resends. */
static int send_window(run *x, const uint8_t *data, uint32_t len, uint32_t pos, uint32_t end, uint32_t *sent_to)
{
    for (uint32_t s = pos; s < end; s++) {
        if (s < *sent_to) {
            x->r->resends++;
        }
        if (send_segment(x, data, len, s) != 0) {
            return -1;
        }
    }
    if (end > *sent_to) {
        *sent_to = end;
    }
    return 0;
}

/* Window by window until the feeder has every segment. */
static xfer_status phase_data(run *x, const uint8_t *data, uint32_t len, uint32_t window)
{
    const xfer_options *o = x->o;
    const uint32_t nseg = (len + PROTO_XFER_SEGMENT_BYTES - 1) / PROTO_XFER_SEGMENT_BYTES;
    uint32_t pos = 0, sent_to = 0;
    if (window == 0) { /* phase_begin accepts none: a guard for the division */
        return done(x, XFER_FAILED, "the feeder's window is 0");
    }
    while (pos < nseg) {
        uint32_t end = (pos / window + 1) * window;
        if (end > nseg) {
            end = nseg;
        }
        if (send_window(x, data, len, pos, end, &sent_to) != 0) {
            return lost(x, -1, "TransferData");
        }
        proto_xfer_ack a;
        int got;
        for (;;) {
            got = answer_or_query(x, &a);
            /* An answer to a Query sent while the node was busy (a flash
             * sector erase stalls it for seconds) comes after the answer
             * awaited then: it shows no progress over this window. Taken
             * for a lost frame it would send every later window twice
             * (the node's answer to the duplicates repeats the pattern). */
            if (got == 1 && x->owed && a.state == TRANSFER_RECEIVING && a.next_segment == pos) {
                x->owed--;
                continue;
            }
            break;
        }
        if (got != 1) {
            return lost(x, got, "a window's TransferAck");
        }
        if (a.state == TRANSFER_ERROR) {
            return failed_ack(x, &a);
        }
        if (a.state != TRANSFER_RECEIVING || a.target != o->target || a.next_segment > end) {
            return done(x, XFER_FAILED, "unexpected TransferAck: state %u, target %u, segment %u (sent to %u)", a.state,
                        a.target, a.next_segment, (unsigned)end);
        }
        /* a gap (or our duplicate): from where the feeder is */
        pos = a.next_segment;
        if (o->progress) {
            uint32_t b = pos * PROTO_XFER_SEGMENT_BYTES;
            o->progress(o->progress_user, b > len ? len : b, len);
        }
    }
    return XFER_OK;
}

/* End's answer. A repeated End that finds the transfer complete is
 * refused (WrongState): a Query then tells. */
static int end_answer(run *x, proto_xfer_ack *a, int ends)
{
    int got = answer_or_query(x, a);
    if (got != 2 || ends == 1 || x->r->reject_cmd != PROTO_TRANSFER_CONTROL) {
        return got;
    }
    if (send_control(x, PROTO_XFER_QUERY, 0, 0, 0) != 0) {
        return -1;
    }
    got = answer_or_query(x, a);
    return got == 1 && a->state != TRANSFER_COMPLETE && a->state != TRANSFER_ERROR ? 2 : got;
}

/* End, and its answer. A commit may write flash for a while; an End lost
 * on the way shows as a Query's answer "receiving, all segments in": sent
 * again. */
static xfer_status phase_end(run *x)
{
    const xfer_options *o = x->o;
    for (int ends = 1;; ends++) {
        if (send_control(x, PROTO_XFER_END, 0, 0, 0) != 0) {
            return lost(x, -1, "End");
        }
        proto_xfer_ack a;
        int got = end_answer(x, &a, ends);
        if (got != 1) {
            return lost(x, got, "End's TransferAck");
        }
        if (a.state == TRANSFER_COMPLETE && a.target == o->target) {
            return XFER_OK;
        }
        if (a.state == TRANSFER_ERROR) {
            return failed_ack(x, &a);
        }
        if (a.state != TRANSFER_RECEIVING || ends > o->max_queries) {
            return done(x, XFER_FAILED, "End answered with state %u, target %u", a.state, a.target);
        }
    }
}

xfer_status xfer_upload(const xfer_io *io, const xfer_options *o, const uint8_t *data, uint32_t len, xfer_result *r)
{
    memset(r, 0, sizeof *r);
    run x = {.io = io, .o = o, .r = r};
    x.t0 = io->now_s(io->ctx);
    x.deadline = x.t0 + o->timeout_s;
    if (len == 0 || len > TRANSFER_MAX_BYTES || o->node < PROTO_NODE_MIN || o->node > PROTO_NODE_MAX ||
        o->target == 0 || o->target > PROTO_XFER_TARGET_MAX) {
        return done(&x, XFER_BAD_ARGS, "bad arguments: %u bytes (1..%u), node %u, target %u", (unsigned)len,
                    (unsigned)TRANSFER_MAX_BYTES, o->node, o->target);
    }
    r->crc32 = crc32_update(0, data, len);
    uint32_t window = 0;
    xfer_status st = phase_begin(&x, len, &window);
    if (st == XFER_OK) {
        st = phase_data(&x, data, len, window);
    }
    if (st == XFER_OK) {
        st = phase_end(&x);
    }
    if (st != XFER_OK) {
        return st;
    }
    double t = io->now_s(io->ctx) - x.t0;
    return done(&x, XFER_OK,
                "%u bytes to node %u target %u in %.3f s (%.0f bytes/s), CRC-32 0x%08x, %u resent, %u "
                "queries",
                (unsigned)len, o->node, o->target, t, t > 0 ? len / t : 0.0, (unsigned)r->crc32, (unsigned)r->resends,
                (unsigned)r->queries);
}
