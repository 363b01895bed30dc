/* cmd_commission.c - commission --params BASE.ini [sweep options] [--out
 * FITTED.ini] [--plot SWEEP.png] [--blob SET.bin] [--json]: the node's
 * identification sweep (sweep_client.h), the beam fitted to it in process
 * (model/fit.h fit_beam, as `feeder-model fit`), the coefficient set
 * generated for the node's tick rate, uploaded, activated (IDLE only) and
 * read back (coeff_gen.h). A sweep the firmware ends without a resonance,
 * or one the fit refuses: a message, exit 1, nothing uploaded. The
 * arguments and BASE.ini are checked before anything is sent. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/beam.h"
#include "model/fit.h"
#include "model/fit_plot.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/coeff_gen.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/files.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/sweep_client.h"
#include "host-sim/feederctl/wire_names.h"

static feeder_params base; /* --params */

int commission_check(fc_call *c)
{
    const opt_values *v = c->opt;
    const char *plot = v->val[OPT_PLOT];
    int rc = sweep_request("commission", v, &c->req);
    if (rc || (rc = gen_load_params("commission", v->val[OPT_PARAMS], &base)) ||
        (rc = files_check_writable("commission", "--out", v->val[OPT_OUT])) ||
        (rc = files_check_writable("commission", "--blob", v->val[OPT_BLOB])) ||
        (rc = files_check_writable("commission", "--plot", plot))) {
        return rc;
    }
    if (plot && (strchr(plot, '\'') || strlen(plot) > PATH_MAX - 16)) {
        return usage_error("commission: --plot: a path with a quote (') or too long");
    }
    return 0;
}

typedef struct {
    fit_point pts[FIT_MAX_POINTS];
    size_t n;
    bool json;
    unsigned node;
} collect;

static void collect_point(void *user, const proto_sweep_point *p)
{
    collect *c = user;
    if (!p) {
        if (!c->json) {
            fprintf(stderr, "node %u: commission: sweep accepted\n", c->node);
        }
        return;
    }
    if (c->n < FIT_MAX_POINTS) {
        c->pts[c->n++] = (fit_point){.f_hz = p->freq_cHz / 100.0,
                                     .gain_m_s2_per_V = p->gain_10u / 1e5,
                                     .phase_deg = p->phase_cdeg / 100.0,
                                     .voltage_V = p->voltage_500mV / 2.0};
    }
    if (!c->json && c->n % 10 == 0) {
        fprintf(stderr, "node %u: commission: %zu points, now %.2f Hz\n", c->node, c->n, p->freq_cHz / 100.0);
    }
}

/* The sweep into c; 0 with a resonance in *res, else the exit status
 * (printed: nothing is uploaded). */
static int sweep(session *s, const fc_call *call, collect *c, proto_sweep_result *res)
{
    c->n = 0;
    c->json = opt_given(call->opt, OPT_JSON);
    c->node = s->node;
    int points;
    int rc = sweep_exchange(s, &call->req, collect_point, c, res, &points);
    if (rc) {
        return rc;
    }
    if (res->status == PROTO_SWEEP_NO_PEAK) {
        return fc_fail(EXIT_REJECTED,
                       "node %u: commission: the sweep found no resonance inside the range (%u points); "
                       "nothing uploaded (widen --from/--to)",
                       s->node, res->points);
    }
    if (res->status != PROTO_SWEEP_DONE) {
        return fc_fail(EXIT_REJECTED,
                       "node %u: commission: the sweep was aborted (%s) after %u points; nothing uploaded", s->node,
                       wire_sweep_reason(res->reason), res->points);
    }
    return 0;
}

/* The measured points (as `feederctl sweep --csv` writes them) over the
 * fitted model (model/fit_plot.h). */
static int plot_sweep(const char *png, const collect *c, const fit_result *r)
{
    char csv[] = "/tmp/feederctl-sweep-XXXXXX";
    int fd = mkstemp(csv);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f) {
        if (fd >= 0) {
            close(fd);
            unlink(csv);
        }
        return fc_fail(EXIT_USAGE, "commission: --plot: cannot create a temporary file");
    }
    fprintf(f, "freq_hz,gain_m_s2_per_V,phase_deg,voltage_V\n");
    for (size_t i = 0; i < c->n; i++) {
        fprintf(f, "%.2f,%.5f,%.2f,%.1f\n", c->pts[i].f_hz, c->pts[i].gain_m_s2_per_V, c->pts[i].phase_deg,
                c->pts[i].voltage_V);
    }
    int bad = fclose(f) != 0;
    beam_model b;
    char err[2 * PATH_MAX], title[200];
    snprintf(title, sizeof title, "Commissioning sweep and fitted model: resonance %.2f Hz, residual %.2f %%",
             r->resonance_hz, 100 * r->residual_rms);
    if (!bad && beam_build(&r->fitted, 0, &b) == 0 &&
        fit_plot_sweep(png, csv, &b, r->delay_s, c->pts[0].f_hz, c->pts[c->n - 1].f_hz, r->measured_peak_hz, title, err,
                       sizeof err)) {
        fc_note("commission: %s", err);
        bad = 1;
    }
    unlink(csv);
    return bad ? EXIT_USAGE : 0;
}

/* --out, --blob, --plot, once the set runs. */
static int write_files(session *s, const opt_values *v, const collect *c, const fit_result *r, const gen_set *g,
                       uint32_t tick_hz, double measured_hz)
{
    const char *out = v->val[OPT_OUT], *blob = v->val[OPT_BLOB], *png = v->val[OPT_PLOT];
    int rc;
    if (out) {
        char header[3000];
        snprintf(header, sizeof header,
                 "Commissioned by: feederctl commission --params %s (node %u, tick %lu Hz)\n"
                 "The node's sweep: %zu points, %.2f..%.2f Hz at %.1f V; its resonance %.2f Hz.\n"
                 "Fitted to it in process as `feeder-model fit` does (model/fit.h: nonlinear least squares on the\n"
                 "acceleration FRF, three factors on BASE, 1-sigma from the covariance):\n"
                 "- [calibration] leaf_spring_stiffness_factor x %.6f +- %.2g (now %.10g)\n"
                 "- [calibration] moment_per_volt_factor x %.6f +- %.2g (now %.10g)\n"
                 "- [damping] rayleigh_a_per_s and rayleigh_b_s x %.6f +- %.2g (first-mode damping ratio %.5f)\n"
                 "and the sensor chain's delay, %.2f +- %.2g us (of the measurement; not in this file).\n"
                 "Residual: %.3f %% rms relative. Fitted first resonance (peak of the horizontal FRF): %.4f Hz.\n"
                 "Coefficient set 0x%08lX (CRC 0x%08lX) for the %lu Hz tick uploaded and activated.\n"
                 "Nothing else differs from BASE.",
                 v->val[OPT_PARAMS], s->node, (unsigned long)tick_hz, c->n, c->pts[0].f_hz, c->pts[c->n - 1].f_hz,
                 c->pts[0].voltage_V, measured_hz, r->stiffness_factor, r->sigma_stiffness,
                 r->fitted.leaf_stiffness_factor, r->moment_factor, r->sigma_moment, r->fitted.moment_factor,
                 r->damping_factor, r->sigma_damping, r->zeta1, r->delay_s * 1e6, r->sigma_delay_s * 1e6,
                 100 * r->residual_rms, r->resonance_hz, (unsigned long)g->id, (unsigned long)g->crc,
                 (unsigned long)tick_hz);
        if ((rc = gen_write_params(out, &r->fitted, header))) {
            return rc;
        }
    }
    if (blob && (rc = files_write_bytes(blob, g->blob, CG_BLOB_BYTES))) {
        return rc;
    }
    if (png && (rc = plot_sweep(png, c, r))) {
        return rc;
    }
    return 0;
}

typedef struct {
    double sweep_s, fit_s, upload_s, total_s, measured_hz, phase90_hz;
} times;

static void print_json(session *s, const opt_values *v, const collect *c, const fit_result *r, const node_info *before,
                       const node_info *after, const times *t)
{
    json_out j;
    json_begin(&j, stdout);
    json_uint(&j, "node", s->node);
    json_fixed(&j, "resonance_hz", 2, t->measured_hz);
    json_fixed(&j, "phase90_hz", 1, t->phase90_hz);
    json_fixed(&j, "sweep_peak_hz", 4, r->measured_peak_hz);
    json_fixed(&j, "fitted_resonance_hz", 4, r->resonance_hz);
    json_fixed(&j, "fitted_phase90_hz", 4, r->phase90_hz);
    json_general(&j, "leaf_spring_stiffness_factor", 10, r->fitted.leaf_stiffness_factor);
    json_general(&j, "moment_per_volt_factor", 10, r->fitted.moment_factor);
    json_fixed(&j, "stiffness_ratio", 6, r->stiffness_factor);
    json_fixed(&j, "moment_ratio", 6, r->moment_factor);
    json_fixed(&j, "damping_ratio_factor", 6, r->damping_factor);
    json_fixed(&j, "zeta1", 6, r->zeta1);
    json_fixed(&j, "sensor_delay_us", 3, r->delay_s * 1e6);
    json_fixed(&j, "residual", 6, r->residual_rms);
    json_uint(&j, "points", c->n);
    json_uint(&j, "set_id", after->set_id);
    json_uint(&j, "set_crc", after->set_crc);
    json_fixed(&j, "set_resonance_hz", 2, after->set_resonance_hz);
    json_uint(&j, "previous_set_id", before->set_id);
    json_uint(&j, "tick_hz", before->tick_hz);
    json_fixed(&j, "sweep_s", 3, t->sweep_s);
    json_fixed(&j, "fit_s", 3, t->fit_s);
    json_fixed(&j, "upload_s", 3, t->upload_s);
    json_fixed(&j, "total_s", 3, t->total_s);
    if (v->val[OPT_OUT]) {
        json_str(&j, "out", v->val[OPT_OUT]);
    }
    if (v->val[OPT_PLOT]) {
        json_str(&j, "plot", v->val[OPT_PLOT]);
    }
    if (v->val[OPT_BLOB]) {
        json_str(&j, "blob", v->val[OPT_BLOB]);
    }
    json_str(&j, "next", "calibrate-speed");
    json_end(&j);
}

static void print_text(session *s, const opt_values *v, const collect *c, const fit_result *r, const node_info *before,
                       const node_info *after, const times *t)
{
    const char *out = v->val[OPT_OUT], *png = v->val[OPT_PLOT], *blob = v->val[OPT_BLOB];
    printf("node %u: sweep: %zu points %.2f..%.2f Hz in %.1f s, resonance %.2f Hz\n", s->node, c->n, c->pts[0].f_hz,
           c->pts[c->n - 1].f_hz, t->sweep_s, t->measured_hz);
    printf("node %u: fitted: resonance %.2f Hz, leaf_spring_stiffness_factor %.6g (x%.4f), moment_per_volt_factor "
           "%.6g (x%.4f), damping x%.4f, residual %.2f %%\n",
           s->node, r->resonance_hz, r->fitted.leaf_stiffness_factor, r->stiffness_factor, r->fitted.moment_factor,
           r->moment_factor, r->damping_factor, 100 * r->residual_rms);
    printf("node %u: coefficient set 0x%08lX (CRC 0x%08lX) for %lu Hz: uploaded in %.2f s and running, resonance "
           "%.2f Hz (was 0x%08lX, %.2f Hz); %.1f s in all\n",
           s->node, (unsigned long)after->set_id, (unsigned long)after->set_crc, (unsigned long)after->tick_hz,
           t->upload_s, after->set_resonance_hz, (unsigned long)before->set_id, before->set_resonance_hz, t->total_s);
    if (out || png || blob) {
        printf("node %u: written:%s%s%s%s%s%s\n", s->node, out ? " " : "", out ? out : "", png ? " " : "",
               png ? png : "", blob ? " " : "", blob ? blob : "");
    }
    /* what comes next: the speed estimate is the model's until parts are timed */
    printf("node %u: next: time parts at a working point and run 'feederctl calibrate-speed --params %s --mm-s S "
           "[--voltage V --freq F]' (the estimate's transport factor from the measured speed)%s\n",
           s->node, out ? out : "FITTED.ini", out ? "" : "; --out FITTED.ini writes the fitted file it needs");
}

int commission_run(session *s, fc_call *call)
{
    static collect c;
    static fit_result r;
    static gen_set g;
    times t = {0};
    double t0 = session_now_s();
    node_info before, after;
    proto_sweep_result res;
    int rc = gen_node_info(s, &before);
    if (rc || (rc = sweep(s, call, &c, &res))) {
        return rc;
    }
    t.sweep_s = session_now_s() - t0;
    t.measured_hz = res.resonance_cHz / 100.0;
    t.phase90_hz = res.cross_offset_dHz == PROTO_SWEEP_NO_CROSSING ? 0.0 : t.measured_hz + res.cross_offset_dHz / 10.0;
    double t_fit = session_now_s();
    char err[600];
    if (fit_beam(&base, c.pts, c.n, &r, err, sizeof err)) {
        return fc_fail(EXIT_REJECTED,
                       "node %u: commission: the fit refused the sweep (%zu points, resonance %.2f Hz): %s; "
                       "nothing uploaded",
                       s->node, c.n, t.measured_hz, err);
    }
    if ((rc = gen_set_for(s, &r.fitted, before.tick_hz, &g))) {
        return rc;
    }
    t.fit_s = session_now_s() - t_fit;
    if ((rc = gen_upload_activate(s, &g, &after, &t.upload_s)) ||
        (rc = write_files(s, call->opt, &c, &r, &g, before.tick_hz, t.measured_hz))) {
        return rc;
    }
    t.total_s = session_now_s() - t0;
    if (opt_given(call->opt, OPT_JSON)) {
        print_json(s, call->opt, &c, &r, &before, &after, &t);
    } else {
        print_text(s, call->opt, &c, &r, &before, &after, &t);
    }
    return 0;
}
