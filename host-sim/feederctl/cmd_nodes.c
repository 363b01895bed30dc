/* cmd_nodes.c - set-node: a node id given by serial (NodeAssign), so one
 * of several nodes answering at one id (factory-fresh ones all start at 1)
 * gets its own. The bus is looked at first (bus_scan.h): a serial nobody
 * answers with, or an id another serial already holds, is refused before
 * anything is sent. */
#include <stdio.h>
#include <string.h>

#include "host-sim/feederctl/bus_scan.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"

int nodes_check_set(fc_call *c)
{
    const char *text = c->opt->val[OPT_SERIAL];
    uint8_t serial[PROTO_SERIAL_BYTES];
    if (bus_serial_parse(text, serial) != 0) {
        return usage_error("set-node: --serial: expected 24 hex digits (as scan prints it), got '%s'", text);
    }
    if (!c->opt->val[OPT_NODE]) {
        return usage_error("set-node: needs --node N, the new id (1..63), and --serial S");
    }
    if (c->node < PROTO_NODE_MIN) {
        return usage_error("set-node: --node: the new id is 1..63 (0 is the broadcast address)");
    }
    snprintf(c->what, sizeof c->what, "set-node serial %s node %u", text, c->node);
    return 0;
}

/* Select (bytes 0..6), Assign (bytes 7..11, the id), both to node 0. */
static int send_assign(session *s, const uint8_t serial[PROTO_SERIAL_BYTES], unsigned node)
{
    proto_msg m = {.cmd = PROTO_NODE_ASSIGN, .node = PROTO_NODE_BROADCAST};
    m.u.node_assign.op = PROTO_ASSIGN_SELECT;
    memcpy(m.u.node_assign.serial, serial, PROTO_SERIAL_A_BYTES);
    int rc = session_send(s, &m);
    if (rc) {
        return rc;
    }
    m.u.node_assign = (proto_node_assign){.op = PROTO_ASSIGN_ASSIGN, .node = (uint8_t)node};
    memcpy(m.u.node_assign.serial, serial + PROTO_SERIAL_A_BYTES, PROTO_SERIAL_B_BYTES);
    return session_send(s, &m);
}

int nodes_run_set(session *s, fc_call *c)
{
    uint8_t serial[PROTO_SERIAL_BYTES];
    (void)bus_serial_parse(c->opt->val[OPT_SERIAL], serial); /* checked */
    char text[BUS_SERIAL_TEXT];
    bus_serial_text(serial, text);
    static bus_view v;
    int rc = bus_scan(s, &v);
    if (rc) {
        return rc;
    }
    unsigned at = bus_find(&v, serial), node = c->node;
    if (!at) {
        return fc_fail(EXIT_NO_ANSWER,
                       "set-node: no node with serial %s answered within %d ms ('scan' lists the serials)", text,
                       s->timeout_ms);
    }
    const bus_node *there = &v.id[node];
    bool other = there->seen && (node != at || bus_duplicate(there)) &&
                 !(there->serials == 1 && memcmp(there->serial[0], serial, sizeof serial) == 0);
    if (other) {
        return fc_fail(EXIT_REJECTED, "set-node: node %u is in use by %s: pick a free id ('scan' lists them)", node,
                       there->serials ? "another serial" : "a node");
    }
    if ((rc = send_assign(s, serial, node))) {
        return rc;
    }
    double deadline = session_deadline(s);
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        bool answer = (m.cmd == PROTO_COMMAND_ACK || m.cmd == PROTO_COMMAND_REJECT) &&
                      m.u.answer.command == PROTO_NODE_ASSIGN && m.node >= PROTO_NODE_MIN;
        if (!answer) {
            continue;
        }
        if (m.cmd == PROTO_COMMAND_REJECT) {
            printf("node %u: %s: rejected: %s\n", m.node, c->what, name_reject(m.u.answer.reason));
            return EXIT_REJECTED;
        }
        if (m.node == node) {
            printf("node %u: serial %s: was node %u, now node %u (stored)\n", node, text, at, node);
            return 0;
        }
    }
    if (r < 0) {
        return session_failed(s);
    }
    return fc_fail(EXIT_NO_ANSWER, "set-node: serial %s (node %u): no answer from node %u within %d ms", text, at, node,
                   s->timeout_ms);
}
