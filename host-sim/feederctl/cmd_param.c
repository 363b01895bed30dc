/* cmd_param.c - the configuration: get / set-param (GetParam / SetParam,
 * a parameter by name or index, answered by ParamValue), and the
 * ConfigCommand rows (save, reset-defaults, use-stored-coeffs,
 * use-builtin-coeffs: the row's action). Names, units and limits are the
 * firmware's own table (param_names.h). */
#include <stdio.h>
#include <string.h>

#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/explain.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/param_names.h"
#include "host-sim/feederctl/request.h"

/* PARAM (opt->pos[1]) by name or index into c->req. */
static int lookup(fc_call *c, unsigned cmd)
{
    const char *word = c->opt->pos[1];
    int idx = param_lookup(word);
    if (idx < 0) {
        char names[600] = "";
        for (unsigned i = 0; i < param_count(); i++) {
            strncat(names, i ? ", " : "", sizeof names - strlen(names) - 1);
            strncat(names, param_at(i)->name, sizeof names - strlen(names) - 1);
        }
        return usage_error("%s: unknown parameter '%s' (known: %s; or an index 0..%u)", c->cmd->name, word, names,
                           param_count() - 1);
    }
    c->req.cmd = (uint8_t)cmd;
    c->req.u.param.index = (uint8_t)idx;
    snprintf(c->what, sizeof c->what, "%s %s", c->cmd->name, param_at((unsigned)idx)->name);
    return 0;
}

int param_check_get(fc_call *c)
{
    return lookup(c, PROTO_GET_PARAM);
}

int param_check_set(fc_call *c)
{
    int rc = lookup(c, PROTO_SET_PARAM);
    if (rc) {
        return rc;
    }
    const param_name *p = param_at(c->req.u.param.index);
    const char *word = c->opt->pos[2];
    long v;
    if (opt_long(word, p->min, p->max, &v)) {
        return usage_error("set-param %s: expected an integer in %ld..%ld (%s), got '%s'", p->name, (long)p->min,
                           (long)p->max, *p->unit ? p->unit : "no unit", word);
    }
    c->req.u.param.value = (int32_t)v;
    return 0;
}

static void print_param(unsigned node, unsigned index, int32_t value)
{
    const param_name *p = param_at(index);
    if (p) {
        printf("node %u: %s = %ld%s%s%s\n", node, p->name, (long)value, *p->unit ? " (" : "", p->unit,
               *p->unit ? ")" : "");
    } else {
        printf("node %u: parameter %u = %ld\n", node, index, (long)value);
    }
}

/* GetParam / SetParam, answered by ParamValue or CommandReject; to node 0
 * (set-param), every node's answer until the timeout. */
int param_run(session *s, fc_call *c)
{
    const proto_msg *req = &c->req;
    int rc = session_send(s, req);
    if (rc) {
        return rc;
    }
    double deadline = session_deadline(s);
    int answers = 0, rejected = 0;
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (s->node != PROTO_NODE_BROADCAST && m.node != s->node) {
            continue;
        }
        if (m.cmd == PROTO_PARAM_VALUE && m.u.param.index == req->u.param.index) {
            const param_name *p = param_at(m.u.param.index);
            if (opt_given(c->opt, OPT_JSON) && p) {
                json_out j;
                json_begin(&j, stdout);
                json_uint(&j, "node", m.node);
                json_uint(&j, "index", m.u.param.index);
                json_str(&j, "name", p->name);
                json_general(&j, "value", 12, (double)m.u.param.value);
                json_str(&j, "unit", p->unit);
                json_general(&j, "min", 12, (double)p->min);
                json_general(&j, "max", 12, (double)p->max);
                json_end(&j);
            } else {
                print_param(m.node, m.u.param.index, m.u.param.value);
            }
        } else if (m.cmd == PROTO_COMMAND_REJECT && m.u.answer.command == req->cmd) {
            rejected++;
            char why[200] = "";
            if (req->cmd == PROTO_SET_PARAM && s->node != PROTO_NODE_BROADCAST) {
                explain_param(s, req->u.param.index, req->u.param.value, m.u.answer.reason, why, sizeof why);
            }
            printf("node %u: %s: rejected: %s%s\n", m.node, c->what, name_reject(m.u.answer.reason), why);
        } else {
            continue;
        }
        answers++;
        if (s->node != PROTO_NODE_BROADCAST) {
            break;
        }
    }
    return req_result(s, r, answers, rejected, c->what);
}

int config_check(fc_call *c)
{
    c->req.cmd = PROTO_CONFIG_COMMAND;
    c->req.u.action = (uint8_t)c->cmd->code;
    return 0;
}
