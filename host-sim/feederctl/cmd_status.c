/* cmd_status.c - status (one node's Heartbeat, Status and StatusExt, as
 * text or JSON) and scan (every node's Heartbeat). */
#include <stdio.h>

#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/request.h"
#include "host-sim/feederctl/wire_names.h"

/* status --json: the keys a test compares with host-sim's JSON */
static void print_json(unsigned node, const node_status *ns)
{
    const proto_heartbeat *hb = &ns->hb;
    const proto_status *st = &ns->st;
    const proto_status_ext *ex = &ns->ex;
    char fb[160];
    json_out j;
    json_begin(&j, stdout);
    json_uint(&j, "node", node);
    json_str(&j, "state", name_state(hb->state));
    json_str(&j, "mode", wire_loop_mode(ns->have_ext ? ex->mode : PROTO_LOOP_OPEN));
    json_uint(&j, "faults", hb->faults);
    json_str(&j, "fault_names", name_faults(hb->faults, fb, sizeof fb));
    /* the part may be on another motion than the table's: the speed may not be its own */
    json_bool(&j, "multi_motion", (hb->faults & SUP_FLAG_MULTI_MOTION) != 0);
    json_fixed(&j, "voltage_v", 1, st->voltage_dV / 10.0);
    json_fixed(&j, "freq_hz", 2, st->freq_cHz / 100.0);
    json_fixed(&j, "amplitude_um", 2, st->amplitude_cum / 100.0);
    json_fixed(&j, "speed_mm_s", 2, st->speed_cmm_s / 100.0);
    if (ns->have_ext) {
        json_fixed(&j, "resonance_hz", 2, ex->resonance_cHz / 100.0);
        json_bool(&j, "resonance_tracked", ex->flags & PROTO_EXT_TRACKED_VALID);
        json_bool(&j, "saturated", ex->flags & PROTO_EXT_SATURATED);
        json_bool(&j, "guard_limited", ex->flags & PROTO_EXT_GUARD_LIMITED);
        json_bool(&j, "sensor_fallback", ex->flags & PROTO_EXT_SENSOR_FALLBACK);
        json_fixed(&j, "setpoint", 2, ex->setpoint / 100.0);
        json_fixed(&j, "measured_amplitude_um", 2, ex->meas_amplitude_cum / 100.0);
    } else {
        json_null(&j, "resonance_hz");
        json_null(&j, "saturated");
    }
    json_end(&j);
}

int status_run(session *s, fc_call *c)
{
    node_status ns;
    int rc = req_status(s, &ns);
    if (rc) {
        return rc;
    }
    if (opt_given(c->opt, OPT_JSON)) {
        print_json(s->node, &ns);
        return 0;
    }
    char line[OUT_STATUS_LINE_MAX];
    out_status_line(line, sizeof line, &ns.hb, &ns.st);
    printf("node %u: %s\n", s->node, line);
    /* the closed loop on a line of its own (the first line keeps its format for scripts) */
    if (ns.have_ext) {
        const proto_status_ext *ex = &ns.ex;
        printf("node %u: loop %s, setpoint %.2f, measured amplitude %.2f um, resonance %.2f Hz%s%s%s%s\n", s->node,
               wire_loop_mode(ex->mode), ex->setpoint / 100.0, ex->meas_amplitude_cum / 100.0,
               ex->resonance_cHz / 100.0, (ex->flags & PROTO_EXT_TRACKED_VALID) ? " (tracked)" : " (coefficient set)",
               (ex->flags & PROTO_EXT_SATURATED) ? ", saturated" : "",
               (ex->flags & PROTO_EXT_GUARD_LIMITED) ? ", guard-limited" : "",
               (ex->flags & PROTO_EXT_SENSOR_FALLBACK) ? ", sensor fallback" : "");
    }
    return 0;
}

/* A broadcast HeartbeatRequest; every Heartbeat until the timeout, one
 * line per node in node order. */
int scan_run(session *s, fc_call *c)
{
    (void)c;
    proto_msg req = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = PROTO_NODE_BROADCAST};
    req.u.hb_request.heartbeat = 1;
    int rc = session_send(s, &req);
    if (rc) {
        return rc;
    }
    double deadline = session_deadline(s);
    proto_heartbeat seen[PROTO_NODE_MAX + 1];
    bool have[PROTO_NODE_MAX + 1] = {false};
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (m.cmd == PROTO_HEARTBEAT && m.node >= PROTO_NODE_MIN) {
            seen[m.node] = m.u.heartbeat;
            have[m.node] = true;
        }
    }
    if (r < 0) {
        return session_failed(s);
    }
    int count = 0;
    for (unsigned n = PROTO_NODE_MIN; n <= PROTO_NODE_MAX; n++) {
        if (have[n]) {
            char fb[160];
            printf("node %u: %s, faults %s\n", n, name_state(seen[n].state),
                   name_faults(seen[n].faults, fb, sizeof fb));
            count++;
        }
    }
    if (!count) {
        return fc_fail(EXIT_NO_ANSWER, "scan: no node answered within %d ms", s->timeout_ms);
    }
    return 0;
}
