/* explain.c - see explain.h. */
#include "host-sim/feederctl/explain.h"

#include <stdio.h>

#include "firmware/base/status.h"
#include "host-sim/feederctl/param_names.h"
#include "host-sim/feederctl/request.h"

static int get(session *s, const char *name, int32_t *v)
{
    int i = param_lookup(name);
    return i < 0 ? -1 : req_get_param(s, (unsigned)i, v);
}

void explain_setpoint(session *s, long voltage_dV, unsigned freq_cHz, unsigned reason, char *buf, size_t n)
{
    buf[0] = '\0';
    int32_t vmax, fmin, fmax, guard;
    if (get(s, "vmax_dV", &vmax) || get(s, "fmin_cHz", &fmin) || get(s, "fmax_cHz", &fmax)) {
        return;
    }
    if (reason == FW_OUT_OF_RANGE) {
        if (voltage_dV != EXPLAIN_NO_VOLTAGE && voltage_dV > vmax) {
            snprintf(buf, n, ": %.1f V is above vmax_dV %.1f V", (double)voltage_dV / 10.0, vmax / 10.0);
        } else if ((int32_t)freq_cHz < fmin) {
            snprintf(buf, n, ": %.2f Hz is below fmin_cHz %.2f Hz", freq_cHz / 100.0, fmin / 100.0);
        } else if ((int32_t)freq_cHz > fmax) {
            snprintf(buf, n, ": %.2f Hz is above fmax_cHz %.2f Hz", freq_cHz / 100.0, fmax / 100.0);
        } else if (voltage_dV == EXPLAIN_NO_VOLTAGE) {
            snprintf(buf, n, ": not reachable at %.2f Hz within vmax_dV %.1f V and the motion limit", freq_cHz / 100.0,
                     vmax / 10.0);
        }
        return;
    }
    node_status st;
    if (reason == FW_NEAR_RESONANCE && get(s, "res_guard_permille", &guard) == 0 && req_status(s, &st) == 0 &&
        st.have_ext) {
        double res = st.ex.resonance_cHz / 100.0, lim = res * guard / 1000.0;
        snprintf(buf, n, ": %.2f Hz is at or above %.2f Hz, res_guard_permille %ld of the resonance %.2f Hz (%s)",
                 freq_cHz / 100.0, lim, (long)guard, res,
                 st.ex.flags & PROTO_EXT_TRACKED_VALID ? "tracked" : "the coefficient set's");
    }
}

void explain_param(session *s, unsigned index, int32_t value, unsigned reason, char *buf, size_t n)
{
    buf[0] = '\0';
    const param_name *p = param_at(index);
    if (!p) {
        return;
    }
    if (reason == FW_WRONG_STATE) {
        snprintf(buf, n, ": the running drive's set point would leave the new limit (stop it first)");
        return;
    }
    if (reason != FW_OUT_OF_RANGE) {
        return;
    }
    /* the rules across parameters (config.c check), each against the node's other value */
    static const struct {
        const char *a, *b, *rule; /* a < b, a <= b */
        int strict;
    } PAIRS[] = {
        {"fmin_cHz", "fmax_cHz", "not below", 1},
        {"vbus_min_dV", "vbus_max_dV", "not below", 1},
        {"vmax_dV", "vbus_min_dV", "above", 0},
    };
    for (unsigned k = 0; k < sizeof PAIRS / sizeof PAIRS[0]; k++) {
        int ia = param_lookup(PAIRS[k].a), ib = param_lookup(PAIRS[k].b);
        int32_t other;
        if ((unsigned)ia == index && get(s, PAIRS[k].b, &other) == 0 &&
            (PAIRS[k].strict ? value >= other : value > other)) {
            snprintf(buf, n, ": %s %ld is %s %s %ld", p->name, (long)value, PAIRS[k].rule, PAIRS[k].b, (long)other);
            return;
        }
        if ((unsigned)ib == index && get(s, PAIRS[k].a, &other) == 0 &&
            (PAIRS[k].strict ? other >= value : other > value)) {
            snprintf(buf, n, ": %s %ld would leave %s %ld %s it", p->name, (long)value, PAIRS[k].a, (long)other,
                     PAIRS[k].strict ? "not below" : "above");
            return;
        }
    }
    if (p->min <= value && value <= p->max) {
        snprintf(buf, n,
                 ": %s %ld is within %ld..%ld but not a value the node takes (a bit rate, a period, or a "
                 "limit the board's ADC can not measure)",
                 p->name, (long)value, (long)p->min, (long)p->max);
    }
}
