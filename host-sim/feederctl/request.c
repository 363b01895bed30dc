/* request.c - see request.h. */
#include "host-sim/feederctl/request.h"

#include <stdio.h>
#include <string.h>

#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"

int req_result(session *s, int r, int answers, int rejected, const char *what)
{
    if (r < 0) {
        return session_failed(s);
    }
    if (!answers) {
        return fc_fail(EXIT_NO_ANSWER, "%s: no answer from %s%u within %d ms", what,
                       s->node ? "node " : "any node (broadcast to ", s->node, s->timeout_ms);
    }
    return rejected ? EXIT_REJECTED : 0;
}

static bool answers_command(const session *s, const proto_msg *m, unsigned cmd)
{
    return (m->cmd == PROTO_COMMAND_ACK || m->cmd == PROTO_COMMAND_REJECT) && m->u.answer.command == cmd &&
           (s->node == PROTO_NODE_BROADCAST || m->node == s->node);
}

int req_command(session *s, const proto_msg *req, const char *what)
{
    int rc = session_send(s, req);
    if (rc) {
        return rc;
    }
    double deadline = session_deadline(s);
    int answers = 0, rejected = 0;
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (!answers_command(s, &m, req->cmd)) {
            continue;
        }
        answers++;
        if (m.cmd == PROTO_COMMAND_ACK) {
            printf("node %u: %s: accepted\n", m.node, what);
        } else {
            rejected++;
            printf("node %u: %s: rejected: %s\n", m.node, what, name_reject(m.u.answer.reason));
        }
        if (s->node != PROTO_NODE_BROADCAST) {
            break;
        }
    }
    return req_result(s, r, answers, rejected, what);
}

int req_command_quiet(session *s, const proto_msg *req, unsigned *reason)
{
    int rc = session_send(s, req);
    if (rc) {
        return rc;
    }
    double deadline = session_deadline(s);
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (m.node != s->node || !answers_command(s, &m, req->cmd)) {
            continue;
        }
        if (m.cmd == PROTO_COMMAND_ACK) {
            return 0;
        }
        *reason = m.u.answer.reason;
        return EXIT_REJECTED;
    }
    const char *name = proto_cmd_name(req->cmd);
    return req_result(s, r, 0, 0, name ? name : "command");
}

int req_get_param(session *s, unsigned index, int32_t *value)
{
    proto_msg req = {.cmd = PROTO_GET_PARAM, .node = (uint8_t)s->node};
    req.u.param.index = (uint8_t)index;
    int rc = session_send(s, &req);
    if (rc) {
        return rc;
    }
    double deadline = session_deadline(s);
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (m.node != s->node) {
            continue;
        }
        if (m.cmd == PROTO_PARAM_VALUE && m.u.param.index == index) {
            *value = m.u.param.value;
            return 0;
        }
        if (m.cmd == PROTO_COMMAND_REJECT && m.u.answer.command == PROTO_GET_PARAM) {
            return EXIT_REJECTED;
        }
    }
    return r < 0 ? session_failed(s) : EXIT_NO_ANSWER;
}

int req_heartbeat_status(session *s)
{
    proto_msg req = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = (uint8_t)s->node};
    req.u.hb_request.heartbeat = 1;
    req.u.hb_request.status = 1;
    return session_send(s, &req);
}

int req_status(session *s, node_status *out)
{
    enum { HB = 1, ST = 2, EXT = 4, FR = 8 };
    /* a few frames' time on the slowest link (SLCAN to the QEMU board) */
    static const double REQ_FEED_RATE_GRACE_S = 0.1;
    int rc = req_heartbeat_status(s);
    if (rc) {
        return rc;
    }
    double deadline = session_deadline(s);
    node_status ns;
    memset(&ns, 0, sizeof ns);
    int have = 0, r = 0;
    proto_msg m;
    while (have != (HB | ST | EXT | FR) && (r = session_recv(s, &m, deadline)) == 1) {
        if (m.node != s->node) {
            continue;
        }
        if (m.cmd == PROTO_FEED_RATE_STATUS) {
            ns.fr = m.u.feed_rate;
            have |= FR;
        }
        if (m.cmd == PROTO_HEARTBEAT) {
            ns.hb = m.u.heartbeat;
            have |= HB;
        } else if (m.cmd == PROTO_STATUS) {
            ns.st = m.u.status;
            have |= ST;
        } else if (m.cmd == PROTO_STATUS_EXT) {
            ns.ex = m.u.status_ext;
            have |= EXT;
            double grace = session_now_s() + REQ_FEED_RATE_GRACE_S;
            if ((have & (HB | ST)) == (HB | ST) && grace < deadline) {
                deadline = grace; /* the Heartbeat and the Status are in */
            }
        }
    }
    if ((have & (HB | ST)) != (HB | ST)) {
        if (r < 0) {
            return session_failed(s);
        }
        return fc_fail(EXIT_NO_ANSWER, "status: no answer from node %u within %d ms", s->node, s->timeout_ms);
    }
    ns.have_ext = (have & EXT) != 0;
    ns.have_fr = (have & FR) != 0;
    *out = ns;
    return 0;
}

int req_page(session *s, unsigned req_cmd, unsigned page, const char *what, proto_msg *out)
{
    bool diag = req_cmd == PROTO_DIAG_REQUEST;
    unsigned ans_cmd = diag ? PROTO_DIAG : PROTO_DEVICE_INFO;
    proto_msg req = {.cmd = (uint8_t)req_cmd, .node = (uint8_t)s->node};
    if (diag) {
        req.u.diag_page = (uint8_t)page;
    } else {
        req.u.info_page = (uint8_t)page;
    }
    int rc = session_send(s, &req);
    if (rc) {
        return rc;
    }
    double deadline = session_deadline(s);
    int r;
    while ((r = session_recv(s, out, deadline)) == 1) {
        if (out->node != s->node) {
            continue;
        }
        if (out->cmd == ans_cmd && (diag ? out->u.diag.page : out->u.info.page) == page) {
            return 0;
        }
        if (out->cmd == PROTO_COMMAND_REJECT && out->u.answer.command == req_cmd) {
            printf("node %u: %s page %u: rejected: %s\n", out->node, what, page, name_reject(out->u.answer.reason));
            return EXIT_REJECTED;
        }
    }
    if (r < 0) {
        return session_failed(s);
    }
    return fc_fail(EXIT_NO_ANSWER, "%s: no answer from node %u within %d ms", what, s->node, s->timeout_ms);
}

int req_info(session *s, proto_info pages[PROTO_INFO_PAGES])
{
    for (unsigned page = 0; page < PROTO_INFO_PAGES; page++) {
        /* the pages the node has (page 0 says; an older firmware has
         * fewer): the rest zero, their page byte 0 */
        if (page > 0 && page >= pages[PROTO_INFO_IDENTITY].p.identity.pages) {
            memset(&pages[page], 0, sizeof pages[page]);
            continue;
        }
        if ((page == PROTO_INFO_SET || page == PROTO_INFO_SET_CRC) &&
            pages[PROTO_INFO_IDENTITY].p.identity.mode != PROTO_MODE_APPLICATION) {
            memset(&pages[page], 0, sizeof pages[page]);
            pages[page].page = (uint8_t)page;
            continue;
        }
        proto_msg m;
        int rc = req_page(s, PROTO_INFO_REQUEST, page, "info", &m);
        if (rc) {
            return rc;
        }
        pages[page] = m.u.info;
    }
    return 0;
}
