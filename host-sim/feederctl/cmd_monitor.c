/* cmd_monitor.c - monitor: live values until SIGINT/SIGTERM, as CSV (one
 * row per Status) or one line per Heartbeat with the latest Status.
 *
 * Without --keep-alive it only listens (after one request, to see the
 * node is there), so it does not keep a drive alive. With it, it reads
 * cmd_timeout_ms first and sends a HeartbeatRequest (both bits 0: no
 * answer) every keep_alive_period_s() of it, following a new
 * cmd_timeout_ms when a ParamValue for it goes by. */
#include <stdio.h>

#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/param_names.h"
#include "host-sim/feederctl/request.h"

/* The keep-alive period for a command timeout: a quarter of it, so that one
 * lost or late HeartbeatRequest (docs/protocol.md asks for one at least every
 * half timeout) still leaves a margin; never below 10 ms. 0: none needed. */
static double keep_alive_period_s(long timeout_ms)
{
    if (timeout_ms <= 0) {
        return 0;
    }
    return timeout_ms < 40 ? 0.010 : (double)timeout_ms / 4000.0;
}

/* --keep-alive: the period from the node's cmd_timeout_ms. */
static int keep_alive_start(session *s, unsigned timeout_index, double *period)
{
    int32_t ms;
    int rc = req_get_param(s, timeout_index, &ms);
    if (rc == EXIT_NO_ANSWER) {
        return fc_fail(rc, "monitor: no answer from node %u within %d ms", s->node, s->timeout_ms);
    }
    if (rc == EXIT_REJECTED) {
        return fc_fail(rc, "monitor: node %u refused GetParam cmd_timeout_ms", s->node);
    }
    if (rc) {
        return rc;
    }
    *period = keep_alive_period_s(ms);
    if (*period > 0) {
        fc_note("monitor: keep-alive: a HeartbeatRequest every %.0f ms (cmd_timeout_ms %ld)", *period * 1000, (long)ms);
    } else {
        fc_note("monitor: keep-alive: cmd_timeout_ms is 0, nothing to keep alive");
    }
    return 0;
}

typedef struct {
    bool csv, keep_alive;
    unsigned timeout_index; /* cmd_timeout_ms's */
    double period, next_ka; /* the keep-alive's period (0: none) and next time */
    double t0;
    proto_heartbeat hb;
    proto_status st;
    bool have_hb;
} monitor;

/* The keep-alive, when it is due. */
static int keep_alive_tick(session *s, monitor *mo)
{
    if (mo->period <= 0 || session_now_s() < mo->next_ka) {
        return 0;
    }
    const proto_msg ka = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = (uint8_t)s->node};
    int rc = session_send(s, &ka);
    if (rc) {
        return rc;
    }
    mo->next_ka += mo->period;
    if (mo->next_ka < session_now_s()) { /* stalled (a stopped process): not a burst */
        mo->next_ka = session_now_s() + mo->period;
    }
    return 0;
}

/* One message from the node, printed as it says. */
static void show(session *s, monitor *mo, const proto_msg *m)
{
    double t = session_now_s() - mo->t0;
    if (m->cmd == PROTO_HEARTBEAT) {
        mo->hb = m->u.heartbeat;
        mo->have_hb = true;
        if (!mo->csv) {
            char line[OUT_STATUS_LINE_MAX];
            out_status_line(line, sizeof line, &mo->hb, &mo->st);
            printf("%9.3f s  %s\n", t, line);
        }
    } else if (m->cmd == PROTO_STATUS) {
        mo->st = m->u.status;
        if (mo->csv && mo->have_hb) {
            const proto_status *st = &mo->st;
            char fb[160];
            printf("%.4f,%u,%s,%s,%s,%.1f,%.2f,%.2f,%.2f\n", t, s->node, name_state(mo->hb.state),
                   name_all_flags(mo->hb.faults, fb, sizeof fb), name_reject(mo->hb.last_reject), st->voltage_dV / 10.0,
                   st->freq_cHz / 100.0, st->amplitude_cum / 100.0, st->speed_cmm_s / 100.0);
        }
    } else if (m->cmd == PROTO_PARAM_VALUE && m->u.param.index == mo->timeout_index && mo->keep_alive) {
        double p = keep_alive_period_s(m->u.param.value);
        if (p != mo->period) {
            fc_note("monitor: keep-alive: cmd_timeout_ms now %ld: %s", (long)m->u.param.value,
                    p > 0 ? "following it" : "nothing to keep alive");
            mo->period = p;
            mo->next_ka = session_now_s() + p;
        }
    } else if (m->cmd == PROTO_COMMAND_REJECT && !mo->csv) {
        const char *c = proto_cmd_name(m->u.answer.command);
        printf("%9.3f s  rejected %s: %s\n", t, c ? c : "?", name_reject(m->u.answer.reason));
    }
}

int monitor_run(session *s, fc_call *c)
{
    monitor mo = {.csv = opt_given(c->opt, OPT_CSV),
                  .keep_alive = opt_given(c->opt, OPT_KEEP_ALIVE),
                  .timeout_index = (unsigned)param_lookup("cmd_timeout_ms")};
    int rc;
    if (mo.keep_alive && (rc = keep_alive_start(s, mo.timeout_index, &mo.period)) != 0) {
        return rc;
    }
    if ((rc = req_heartbeat_status(s)) != 0) {
        return rc;
    }
    mo.next_ka = session_now_s() + mo.period;
    out_stream_lines();
    if (mo.csv) {
        printf("t_s,node,state,faults,last_reject,voltage_V,freq_Hz,amplitude_um,speed_mm_s\n");
    }
    mo.t0 = session_now_s();
    bool seen_any = false;
    double give_up = session_deadline(s);
    while (!session_interrupted()) {
        proto_msg m;
        double deadline = seen_any ? session_now_s() + 3600 : give_up;
        if (mo.period > 0 && mo.next_ka < deadline) {
            deadline = mo.next_ka;
        }
        int r = session_recv(s, &m, deadline);
        if (r < 0) {
            return session_failed(s);
        }
        if ((rc = keep_alive_tick(s, &mo)) != 0) {
            return rc;
        }
        if (r == 0) {
            if (!session_interrupted() && !seen_any && session_now_s() >= give_up) {
                return fc_fail(EXIT_NO_ANSWER, "monitor: no answer from node %u within %d ms", s->node, s->timeout_ms);
            }
            continue;
        }
        if (m.node == s->node) {
            seen_any = true;
            show(s, &mo, &m);
        }
    }
    return 0;
}
