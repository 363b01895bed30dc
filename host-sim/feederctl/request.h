/* request.h - one request and its answers over a session (session.h),
 * each wait bounded by the session's timeout.
 *
 * Every function returns 0 or the exit status (exit_status.h), the failure
 * printed: EXIT_NO_ANSWER when nothing answered in time ("feederctl: WHAT:
 * no answer from node N within T ms"), EXIT_TRANSPORT when the port
 * failed, EXIT_REJECTED when the node refused (printed where a function
 * says so). Answers from other nodes, and messages that answer something
 * else, are skipped. Host only. */
#ifndef FEEDERCTL_REQUEST_H
#define FEEDERCTL_REQUEST_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/proto/protocol.h"
#include "host-sim/feederctl/session.h"

/* A node's Heartbeat and Status, and StatusExt if it sends one. */
typedef struct {
    proto_heartbeat hb;
    proto_status st;
    proto_status_ext ex;
    bool have_ext;
    /* FeedRateStatus: sent after StatusExt while the gates measure or a
     * feed rate runs */
    proto_feed_rate fr;
    bool have_fr;
} node_status;

/* The status once the answers are in: r the last session_recv's (< 0: the
 * transport failed), answers and rejected counted by the caller. */
int req_result(session *s, int r, int answers, int rejected, const char *what);

/* A command answered by CommandAck or CommandReject: "node N: WHAT:
 * accepted" or "node N: WHAT: rejected: REASON" on stdout for each answer;
 * to node 0 (broadcast), every node's answer until the timeout. */
int req_command(session *s, const proto_msg *req, const char *what);

/* The same, one node, nothing printed but a timeout: 0 acked, or
 * EXIT_REJECTED with *reason set. */
int req_command_quiet(session *s, const proto_msg *req, unsigned *reason);

/* GetParam of index: its value into *value. Nothing printed (EXIT_REJECTED
 * and EXIT_NO_ANSWER are the caller's to report). */
int req_get_param(session *s, unsigned index, int32_t *value);

/* A HeartbeatRequest asking for the Heartbeat and the Status (the request
 * only). */
int req_heartbeat_status(session *s);

/* HeartbeatRequest, then the Heartbeat, the Status and, if the node sends
 * them with it, the StatusExt and the FeedRateStatus ("status: no answer
 * ..." on a timeout). The node sends FeedRateStatus right after StatusExt:
 * once that is in, it is waited for REQ_FEED_RATE_GRACE_S more at most. */
int req_status(session *s, node_status *out);

/* One page of a paged answer: the DiagRequest or InfoRequest (req_cmd) for
 * page, then Diag / DeviceInfo of that page into *out; a CommandReject is
 * printed ("node N: WHAT page P: rejected: REASON", EXIT_REJECTED). */
int req_page(session *s, unsigned req_cmd, unsigned page, const char *what, proto_msg *out);

/* Every DeviceInfo page ("info" in the messages). The bootloader (page 0's
 * Mode) runs no coefficient set: its pages 5-6 are left zero, not asked. */
int req_info(session *s, proto_info pages[PROTO_INFO_PAGES]);

#endif
