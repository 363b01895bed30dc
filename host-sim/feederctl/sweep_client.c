/* sweep_client.c - see sweep_client.h. */
#include "host-sim/feederctl/sweep_client.h"

#include <math.h>
#include <stdio.h>

#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/request.h"

/* A frequency option in 0.01 Hz: (0, 655.35] Hz; 0 if absent. */
static int freq_cHz(const char *cmd, opt_id id, const opt_values *v, uint16_t *out)
{
    const char *s = v->val[id];
    double f;
    *out = 0;
    if (!s) {
        return 0;
    }
    if (opt_double(s, &f) || !(f > 0) || f > 655.35 || lround(f * 100) == 0) {
        return usage_error("%s: %s: expected a frequency in (0, 655.35] Hz, got '%s'", cmd, opt_info_of(id)->name, s);
    }
    *out = (uint16_t)lround(f * 100);
    return 0;
}

int sweep_request(const char *cmd, const opt_values *v, proto_msg *req)
{
    req->cmd = PROTO_SWEEP_START;
    proto_sweep_start *q = &req->u.sweep_start;
    int rc;
    if ((rc = freq_cHz(cmd, OPT_FROM, v, &q->f0_cHz)) || (rc = freq_cHz(cmd, OPT_TO, v, &q->f1_cHz)) ||
        (rc = freq_cHz(cmd, OPT_STEP, v, &q->step_cHz))) {
        return rc;
    }
    if (q->f0_cHz && q->f1_cHz && q->f0_cHz >= q->f1_cHz) {
        return usage_error("%s: --from must be below --to (got %s and %s Hz)", cmd, v->val[OPT_FROM], v->val[OPT_TO]);
    }
    const char *dwell = v->val[OPT_DWELL_MS], *volts = v->val[OPT_VOLTAGE];
    if (dwell) {
        long d;
        if (opt_long(dwell, 4, 1020, &d) || d % 4) {
            return usage_error("%s: --dwell-ms: expected a multiple of 4 in 4..1020 ms, got '%s'", cmd, dwell);
        }
        q->dwell_4ms = (uint8_t)(d / 4);
    }
    if (volts) {
        double x;
        if (opt_double(volts, &x) || x < 0.5 || x > 127.5 || fabs(x * 2 - round(x * 2)) > 1e-9) {
            return usage_error("%s: --voltage: expected 0.5..127.5 V in steps of 0.5 V, got '%s'", cmd, volts);
        }
        q->voltage_500mV = (uint8_t)lround(x * 2);
    }
    return 0;
}

/* SweepStart's answer: 0 accepted, else the exit status. */
static int accepted(session *s)
{
    double deadline = session_deadline(s);
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (m.node != s->node || (m.cmd != PROTO_COMMAND_ACK && m.cmd != PROTO_COMMAND_REJECT) ||
            m.u.answer.command != PROTO_SWEEP_START) {
            continue;
        }
        if (m.cmd == PROTO_COMMAND_ACK) {
            return 0;
        }
        if (m.u.answer.reason == FW_FAULT_ACTIVE) {
            /* name the fault: a latched sensor fault is the usual cause */
            unsigned node = m.node;
            node_status ns;
            if (req_status(s, &ns) == 0 && (ns.hb.faults & ~SUP_NOTICE_MASK) != 0) {
                char fb[160];
                printf("node %u: sweep: rejected: %s (%s: clear it with clear-faults once the cause is fixed)\n", node,
                       name_reject(FW_FAULT_ACTIVE), name_faults(ns.hb.faults, fb, sizeof fb));
                return EXIT_REJECTED;
            }
            printf("node %u: sweep: rejected: %s\n", node, name_reject(FW_FAULT_ACTIVE));
            return EXIT_REJECTED;
        }
        printf("node %u: sweep: rejected: %s\n", m.node, name_reject(m.u.answer.reason));
        return EXIT_REJECTED;
    }
    return req_result(s, r, 0, 0, "sweep");
}

/* The keep-alive when it is due, and on a signal once an Enable(stop),
 * which aborts the sweep. */
static int keep_alive(session *s, double *next_alive, bool *stopped)
{
    int rc;
    if (session_interrupted() && !*stopped) {
        proto_msg stop = {.cmd = PROTO_ENABLE, .node = (uint8_t)s->node};
        stop.u.enable.run = PROTO_RUN_STOP;
        session_clear_interrupt();
        *stopped = true;
        if ((rc = session_send(s, &stop)) != 0) {
            return rc;
        }
    }
    if (session_now_s() >= *next_alive) {
        proto_msg hb = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = (uint8_t)s->node};
        if ((rc = session_send(s, &hb)) != 0) {
            return rc;
        }
        *next_alive += 0.2;
    }
    return 0;
}

int sweep_exchange(session *s, const proto_msg *req, sweep_point_fn on_point, void *user, proto_sweep_result *res,
                   int *points)
{
    int rc = session_send(s, req);
    if (rc || (rc = accepted(s)) != 0) {
        return rc;
    }
    on_point(user, NULL);
    /* the longest a point may take (1020 ms dwell + ramps) with margin */
    const double quiet_s = 5.0 + s->timeout_ms / 1000.0;
    double next_alive = session_now_s(), last_frame = session_now_s();
    bool stopped = false;
    *points = 0;
    for (;;) {
        if ((rc = keep_alive(s, &next_alive, &stopped)) != 0) {
            return rc;
        }
        proto_msg m;
        int r = session_recv(s, &m, session_now_s() + 0.05);
        if (r < 0) {
            return session_failed(s);
        }
        if (r == 0 && session_now_s() - last_frame > quiet_s) {
            return fc_fail(EXIT_NO_ANSWER, "sweep: no point or result from node %u for %.0f s", s->node, quiet_s);
        }
        if (r == 0 || m.node != s->node) {
            continue;
        }
        if (m.cmd == PROTO_SWEEP_POINT) {
            last_frame = session_now_s();
            (*points)++;
            on_point(user, &m.u.sweep_point);
        } else if (m.cmd == PROTO_SWEEP_RESULT) {
            *res = m.u.sweep_result;
            return 0;
        }
    }
}
