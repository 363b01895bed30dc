/* cmd_calibrate.c - calibrate-speed --params FITTED.ini --mm-s S
 * [--voltage V --freq F] [--restart] [--out CAL.ini] [--blob SET.bin]
 * [--json]: the parts were timed at S mm/s at the operating point (V, F):
 * given, or the running drive's (Status). The effective tilt is fitted
 * (model/fit.h fit_speed, as `feeder-model fit-speed`) so the model's
 * speed there is S; the set is regenerated, uploaded and activated
 * (coeff_gen.h). A set switches only in IDLE: with the drive running and
 * no --restart nothing is changed (exit 1, the reason); with --restart the
 * drive is stopped, the set uploaded and activated, and the drive started
 * again with the same command (SetDrive V F, or SetSpeed / SetAmplitude
 * with its setpoint). The arguments and FITTED.ini are checked before
 * anything is sent. */
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "model/beam.h"
#include "model/feeder.h"
#include "model/fit.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/coeff_gen.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/files.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/request.h"

#define PI 3.14159265358979323846

static feeder_params base; /* --params */
static double timed_mm_s, point_v, point_f;
static bool have_point; /* --voltage and --freq given */

int calibrate_check(fc_call *c)
{
    const opt_values *v = c->opt;
    const char *mm_s = v->val[OPT_MM_S], *volts = v->val[OPT_VOLTAGE], *freq = v->val[OPT_FREQ];
    if (opt_double(mm_s, &timed_mm_s) || !(timed_mm_s > 0) || timed_mm_s > 1000) {
        return usage_error("calibrate-speed: --mm-s: expected the timed speed in (0, 1000] mm/s, got '%s'", mm_s);
    }
    if (!volts != !freq) {
        return usage_error("calibrate-speed: --voltage and --freq go together (the point the parts were timed at)");
    }
    have_point = volts != NULL;
    if (have_point) {
        if (opt_double(volts, &point_v) || !(point_v > 0) || point_v > 6553.5) {
            return usage_error("calibrate-speed: --voltage: expected (0, 6553.5] V, got '%s'", volts);
        }
        if (opt_double(freq, &point_f) || !(point_f > 0) || point_f > 655.35) {
            return usage_error("calibrate-speed: --freq: expected a frequency in (0, 655.35] Hz, got '%s'", freq);
        }
    }
    int rc = gen_load_params("calibrate-speed", v->val[OPT_PARAMS], &base);
    if (rc || (rc = files_check_writable("calibrate-speed", "--out", v->val[OPT_OUT])) ||
        (rc = files_check_writable("calibrate-speed", "--blob", v->val[OPT_BLOB]))) {
        return rc;
    }
    return 0;
}

static int speed_at(const feeder_params *p, double volts, double f, double *mm_s)
{
    beam_model b;
    feeder_operating_point op;
    if (beam_build(p, 0, &b) || feeder_operating_point_at(p, &b, volts, f, &op)) {
        return -1;
    }
    *mm_s = op.part.speed * 1e3;
    return 0;
}

/* Stop, and wait (up to 3 s) for IDLE. */
static int stop_and_wait(session *s)
{
    proto_msg stop = {.cmd = PROTO_ENABLE, .node = (uint8_t)s->node};
    stop.u.enable.run = PROTO_RUN_STOP;
    unsigned reason = 0;
    int rc = req_command_quiet(s, &stop, &reason);
    if (rc == EXIT_REJECTED) {
        return fc_fail(rc, "node %u: calibrate-speed: stop rejected: %s", s->node, name_reject(reason));
    }
    if (rc) {
        return rc;
    }
    double deadline = session_now_s() + 3.0;
    while (session_now_s() < deadline) {
        node_status ns;
        if ((rc = req_status(s, &ns))) {
            return rc;
        }
        if (ns.hb.state == SUP_IDLE) {
            return 0;
        }
        if (ns.hb.state == SUP_FAULT) {
            return fc_fail(EXIT_REJECTED, "node %u: calibrate-speed: a fault while stopping; nothing uploaded",
                           s->node);
        }
        nanosleep(&(struct timespec){.tv_nsec = 20000000}, NULL);
    }
    return fc_fail(EXIT_NO_ANSWER, "node %u: calibrate-speed: not idle 3 s after the stop; nothing uploaded", s->node);
}

/* The drive's command again after the set switch: SetSpeed / SetAmplitude
 * with the setpoint it had, or SetDrive; then Enable(start). */
static int restart(session *s, const node_status *ns, const char **how)
{
    proto_msg m = {.node = (uint8_t)s->node};
    if (ns->have_ext && ns->ex.mode != PROTO_LOOP_OPEN) {
        bool speed = ns->ex.mode == PROTO_LOOP_SPEED;
        m.cmd = speed ? PROTO_SET_SPEED : PROTO_SET_AMPLITUDE;
        m.u.setpoint.value = ns->ex.setpoint;
        m.u.setpoint.freq_cHz = ns->st.freq_cHz;
        *how = speed ? "set-speed" : "set-amplitude";
    } else {
        m.cmd = PROTO_SET_DRIVE;
        m.u.set_drive.voltage_dV = ns->st.voltage_dV;
        m.u.set_drive.freq_cHz = ns->st.freq_cHz;
        *how = "set";
    }
    unsigned reason = 0;
    int rc = req_command_quiet(s, &m, &reason);
    if (rc == 0) {
        proto_msg en = {.cmd = PROTO_ENABLE, .node = (uint8_t)s->node};
        en.u.enable.run = PROTO_RUN_START;
        rc = req_command_quiet(s, &en, &reason);
    }
    if (rc == EXIT_REJECTED) {
        fc_note("node %u: calibrate-speed: the new set runs, but the restart (%s) was rejected: %s", s->node, *how,
                name_reject(reason));
    }
    return rc;
}

typedef struct {
    node_status ns;
    bool running;
    double v, f; /* the timed point */
} drive_now;

/* The drive's state and the timed point; 0, or the exit status (printed:
 * nothing changed). */
static int timed_point(session *s, bool may_restart, drive_now *d)
{
    int rc = req_status(s, &d->ns);
    if (rc) {
        return rc;
    }
    const proto_heartbeat *hb = &d->ns.hb;
    d->running = hb->state == SUP_RUNNING || hb->state == SUP_RAMPING;
    bool closed_loop = d->ns.have_ext && d->ns.ex.mode != PROTO_LOOP_OPEN;
    double applied_v = d->ns.st.voltage_dV / 10.0, applied_f = d->ns.st.freq_cHz / 100.0;
    if (hb->state == SUP_RAMPING && !closed_loop) {
        /* open loop: the applied voltage is not the commanded one yet
         * (the point, and SetDrive again for --restart) */
        return fc_fail(EXIT_REJECTED,
                       "node %u: calibrate-speed: the drive is still ramping (%.1f V, %.2f Hz); nothing "
                       "changed: try again once it runs",
                       s->node, applied_v, applied_f);
    }
    d->v = point_v;
    d->f = point_f;
    if (!have_point) {
        if (!d->running) {
            return fc_fail(EXIT_USAGE,
                           "node %u: calibrate-speed: the drive is %s: give --voltage V --freq F, the point "
                           "the parts were timed at; nothing changed",
                           s->node, name_state(hb->state));
        }
        d->v = applied_v;
        d->f = applied_f;
    }
    if (hb->state != SUP_IDLE && !(d->running && may_restart)) {
        return fc_fail(
            EXIT_REJECTED,
            "node %u: calibrate-speed: the drive is %s (%.1f V, %.2f Hz%s): a coefficient set "
            "switches only in IDLE; nothing changed. Stop it first, or give --restart (stop, upload, "
            "activate, start again with the same command)",
            s->node, name_state(hb->state), applied_v, applied_f,
            closed_loop ? (d->ns.ex.mode == PROTO_LOOP_SPEED ? ", closed loop on speed" : ", closed loop on amplitude")
                        : "");
    }
    return 0;
}

typedef struct {
    double tilt, base_tilt, s0, s1; /* deg; model speeds (mm/s) at the point before and after */
} speed_fit;

/* The effective tilt for the timed speed at d's point, into *cal. */
static int fit(session *s, const drive_now *d, feeder_params *cal, speed_fit *sf)
{
    char err[600];
    if (fit_speed(&base, FIT_SPEED_TILT, d->v, d->f, timed_mm_s * 1e-3, cal, &sf->tilt, err, sizeof err)) {
        return fc_fail(EXIT_REJECTED,
                       "node %u: calibrate-speed: refused at %.1f V, %.2f Hz, %.3f mm/s: %s; nothing changed", s->node,
                       d->v, d->f, timed_mm_s, err);
    }
    sf->base_tilt = base.alpha_rad * 180 / PI;
    if (speed_at(&base, d->v, d->f, &sf->s0) || speed_at(cal, d->v, d->f, &sf->s1)) {
        return fc_fail(EXIT_REJECTED, "calibrate-speed: the model has no operating point at %.1f V, %.2f Hz", d->v,
                       d->f);
    }
    return 0;
}

static int write_files(session *s, const opt_values *v, const drive_now *d, const feeder_params *cal,
                       const speed_fit *sf, const gen_set *g, uint32_t tick_hz)
{
    int rc;
    if (v->val[OPT_OUT]) {
        char header[2000];
        snprintf(header, sizeof header,
                 "Speed-calibrated by: feederctl calibrate-speed --params %s --mm-s %.6g (node %u)\n"
                 "The parts were timed at %.6g mm/s at %.6g V, %.6g Hz (the model of BASE: %.6g mm/s). One\n"
                 "effective part parameter was fitted as `feeder-model fit-speed` does (model/fit.h); nothing\n"
                 "else differs from BASE:\n"
                 "- [beam] tilt_deg = %.6f (BASE %.6f): the sensor sees the amplitude, not the tilt or the\n"
                 "  restitution; this effective tilt stands in for both.\n"
                 "Coefficient set 0x%08lX (CRC 0x%08lX) for the %lu Hz tick uploaded and activated.",
                 v->val[OPT_PARAMS], timed_mm_s, s->node, timed_mm_s, d->v, d->f, sf->s0, sf->tilt, sf->base_tilt,
                 (unsigned long)g->id, (unsigned long)g->crc, (unsigned long)tick_hz);
        if ((rc = gen_write_params(v->val[OPT_OUT], cal, header))) {
            return rc;
        }
    }
    if (v->val[OPT_BLOB] && (rc = files_write_bytes(v->val[OPT_BLOB], g->blob, CG_BLOB_BYTES))) {
        return rc;
    }
    return 0;
}

static void print_result(session *s, const opt_values *v, const drive_now *d, const speed_fit *sf,
                         const node_info *before, const node_info *after, double upload_s, const char *how)
{
    if (opt_given(v, OPT_JSON)) {
        json_out j;
        json_begin(&j, stdout);
        json_uint(&j, "node", s->node);
        json_str(&j, "parameter", "tilt_deg");
        json_fixed(&j, "value", 6, sf->tilt);
        json_fixed(&j, "base_value", 6, sf->base_tilt);
        json_fixed(&j, "voltage_v", 1, d->v);
        json_fixed(&j, "freq_hz", 2, d->f);
        json_fixed(&j, "timed_mm_s", 4, timed_mm_s);
        json_fixed(&j, "base_speed_mm_s", 4, sf->s0);
        json_fixed(&j, "speed_mm_s", 4, sf->s1);
        json_uint(&j, "set_id", after->set_id);
        json_uint(&j, "set_crc", after->set_crc);
        json_uint(&j, "previous_set_id", before->set_id);
        json_fixed(&j, "upload_s", 3, upload_s);
        json_bool(&j, "restarted", how != NULL);
        if (how) {
            json_str(&j, "restart", how);
        }
        if (v->val[OPT_OUT]) {
            json_str(&j, "out", v->val[OPT_OUT]);
        }
        json_end(&j);
        return;
    }
    printf("node %u: calibrate-speed: timed %.3f mm/s at %.1f V, %.2f Hz; the model said %.3f mm/s\n", s->node,
           timed_mm_s, d->v, d->f, sf->s0);
    printf("node %u: effective tilt_deg %.4f -> %.4f (model speed there now %.3f mm/s)\n", s->node, sf->base_tilt,
           sf->tilt, sf->s1);
    printf("node %u: coefficient set 0x%08lX -> 0x%08lX (CRC 0x%08lX): uploaded in %.2f s and running%s%s\n", s->node,
           (unsigned long)before->set_id, (unsigned long)after->set_id, (unsigned long)after->set_crc, upload_s,
           how ? "; drive restarted with " : "", how ? how : "");
    if (how) {
        fc_note("note: the restarted drive stops after cmd_timeout_ms without a command "
                "(feederctl ... monitor --keep-alive)");
    }
}

int calibrate_run(session *s, fc_call *c)
{
    static feeder_params cal;
    static gen_set g;
    drive_now d;
    speed_fit sf;
    node_info before, after;
    int rc = timed_point(s, opt_given(c->opt, OPT_RESTART), &d);
    if (rc || (rc = gen_node_info(s, &before)) || (rc = fit(s, &d, &cal, &sf)) ||
        (rc = gen_set_for(s, &cal, before.tick_hz, &g))) {
        return rc;
    }
    /* the running set should be FITTED.ini's (commissioned): say so if its
     * resonance is not the file's (the tilt does not move the resonance) */
    if (fabs(before.set_resonance_hz - g.resonance_hz) > 0.005 * g.resonance_hz) {
        fc_note("note: node %u runs a set for %.2f Hz, %s is a %.2f Hz feeder: is it the node's commissioned file?",
                s->node, before.set_resonance_hz, c->opt->val[OPT_PARAMS], g.resonance_hz);
    }
    /* the drive off for as short as it can be: stop, the set, the same command again */
    double upload_s;
    const char *how = NULL;
    if ((d.running && (rc = stop_and_wait(s))) || (rc = gen_upload_activate(s, &g, &after, &upload_s)) ||
        (d.running && (rc = restart(s, &d.ns, &how))) ||
        (rc = write_files(s, c->opt, &d, &cal, &sf, &g, before.tick_hz))) {
        return rc;
    }
    print_result(s, c->opt, &d, &sf, &before, &after, upload_s, how);
    return 0;
}
