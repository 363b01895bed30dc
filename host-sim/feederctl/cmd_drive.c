/* cmd_drive.c - the drive's commands: set (SetDrive, the open loop),
 * set-speed / set-amplitude (SetSpeed / SetAmplitude, the closed loop),
 * start / stop / clear-faults (Enable). Every value checked here against
 * its field (the node checks its own limits and says why it refuses). */
#include <math.h>
#include <stdio.h>

#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/explain.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/param_names.h"
#include "host-sim/feederctl/request.h"

/* --ramp-ms: 0..60000 ms, 0 if absent. */
static int ramp_ms(const fc_call *c, long *ms)
{
    const char *v = c->opt->val[OPT_RAMP_MS];
    *ms = 0;
    if (v && opt_long(v, 0, 60000, ms)) {
        return usage_error("%s: --ramp-ms: expected 0..60000 ms, got '%s'", c->cmd->name, v);
    }
    return 0;
}

/* --freq: (0, 655.35] Hz. */
static int freq(const fc_call *c, double *f)
{
    const char *v = c->opt->val[OPT_FREQ];
    if (opt_double(v, f) || *f <= 0 || *f > 655.35) {
        return usage_error("%s: --freq: expected a frequency in (0, 655.35] Hz, got '%s'", c->cmd->name, v);
    }
    return 0;
}

int drive_check_set(fc_call *c)
{
    const char *volts = c->opt->val[OPT_VOLTAGE];
    double v, f;
    long r;
    int rc;
    if (opt_double(volts, &v) || v < 0 || v > 6553.5) {
        return usage_error("set: --voltage: expected 0..6553.5 V, got '%s'", volts);
    }
    if ((rc = freq(c, &f)) || (rc = ramp_ms(c, &r))) {
        return rc;
    }
    c->req.cmd = PROTO_SET_DRIVE;
    c->req.u.set_drive.voltage_dV = (uint16_t)lround(v * 10);
    c->req.u.set_drive.freq_cHz = (uint16_t)lround(f * 100);
    c->req.u.set_drive.ramp_ms = (uint16_t)r;
    if (c->req.u.set_drive.freq_cHz == 0) {
        return usage_error("set: --freq: %s Hz is 0 at 0.01 Hz resolution", c->opt->val[OPT_FREQ]);
    }
    snprintf(c->what, sizeof c->what, "set %.1f V %.2f Hz ramp %ld ms", c->req.u.set_drive.voltage_dV / 10.0,
             c->req.u.set_drive.freq_cHz / 100.0, r);
    return 0;
}

int drive_check_setpoint(fc_call *c)
{
    bool speed = c->cmd->code == PROTO_SET_SPEED, rate = c->cmd->code == PROTO_SET_FEED_RATE;
    const char *val = c->opt->val[rate ? OPT_PER_MIN : speed ? OPT_MM_S : OPT_UM];
    double v, f;
    long r;
    int rc;
    if (opt_double(val, &v) || v <= 0 || v > (rate ? 600 : 655.35)) {
        return usage_error(rate    ? "set-rate: --per-min: expected a feed rate in (0, 600] parts/min, got '%s'"
                           : speed ? "set-speed: --mm-s: expected a speed in (0, 655.35] mm/s, got '%s'"
                                   : "set-amplitude: --um: expected an amplitude in (0, 655.35] um, got '%s'",
                           val);
    }
    if ((rc = freq(c, &f)) || (rc = ramp_ms(c, &r))) {
        return rc;
    }
    c->req.cmd = (uint8_t)c->cmd->code;
    c->req.u.setpoint.value = (uint16_t)lround(v * 100);
    c->req.u.setpoint.freq_cHz = (uint16_t)lround(f * 100);
    c->req.u.setpoint.ramp_ms = (uint16_t)r;
    if (c->req.u.setpoint.value == 0 || c->req.u.setpoint.freq_cHz == 0) {
        return usage_error("%s: a value is 0 at 0.01 resolution", c->cmd->name);
    }
    snprintf(c->what, sizeof c->what, "%s %.2f %s %.2f Hz ramp %ld ms", c->cmd->name, c->req.u.setpoint.value / 100.0,
             rate    ? "parts/min"
             : speed ? "mm/s"
                     : "um",
             c->req.u.setpoint.freq_cHz / 100.0, r);
    return 0;
}

int drive_check_enable(fc_call *c)
{
    c->req.cmd = PROTO_ENABLE;
    c->req.u.enable.run = (uint8_t)c->cmd->code;
    /* clear-faults: the drive left as it is (Run = keep) */
    c->req.u.enable.clear_faults = c->cmd->code == PROTO_RUN_KEEP;
    return 0;
}

/* After a start: how the drive stays alive (stderr, so stdout stays one
 * line), unless the node's cmd_timeout_ms is 0. */
static void start_note(session *s)
{
    int32_t ms = -1;
    if (req_get_param(s, (unsigned)param_lookup("cmd_timeout_ms"), &ms) == 0 && ms == 0) {
        return;
    }
    char t[40] = "cmd_timeout_ms";
    if (ms > 0) {
        snprintf(t, sizeof t, "cmd_timeout_ms (%ld ms)", (long)ms);
    }
    fc_note("note: node %u stops the drive after %s without a command: keep it alive "
            "with 'feederctl ... monitor --keep-alive', or set 'cmd_timeout_ms 0'",
            s->node, t);
}

int drive_run_start(session *s, fc_call *c)
{
    int rc = fc_run_request(s, c);
    if (rc == 0 && s->node != PROTO_NODE_BROADCAST) {
        fflush(stdout);
        start_note(s);
    }
    return rc;
}

/* set, set-speed, set-amplitude: to one node, a refusal names the limit it
 * broke (explain.h); to node 0, every node's answer as fc_run_request. */
int drive_run_setpoint(session *s, fc_call *c)
{
    if (s->node == PROTO_NODE_BROADCAST) {
        return fc_run_request(s, c);
    }
    unsigned reason = 0;
    int rc = req_command_quiet(s, &c->req, &reason);
    if (rc == 0) {
        printf("node %u: %s: accepted\n", s->node, c->what);
    } else if (rc == EXIT_REJECTED) {
        char why[200];
        bool open = c->req.cmd == PROTO_SET_DRIVE;
        explain_setpoint(s, open ? (long)c->req.u.set_drive.voltage_dV : EXPLAIN_NO_VOLTAGE,
                         open ? c->req.u.set_drive.freq_cHz : c->req.u.setpoint.freq_cHz, reason, why, sizeof why);
        printf("node %u: %s: rejected: %s%s\n", s->node, c->what, name_reject(reason), why);
    }
    return rc;
}
