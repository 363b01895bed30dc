/* cmd_fit.c - calibrating the model to a feeder: calibrate, and
 * commissioning's sweep, fit and fit-speed. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/cli/cli.h"
#include "model/cli/json.h"
#include "model/feeder.h"
#include "model/fit.h"
#include "model/fit_plot.h"

/* ---- calibrate ---- */
int cmd_calibrate(int argc, char **argv)
{
    OPTS({"resonance-hz", 1, NULL, 0}, {"speed-point", 1, NULL, 0}, {"out", 1, NULL, 0});
    char err[512];
    if (args_parse(argc, argv, 2, opts, NOPTS, err, sizeof err)) {
        return cli_fail(err);
    }
    double R;
    int rc;
    if ((rc = cli_num(opts, NOPTS, "resonance-hz", 1, 0, &R, cli_positive, "must be > 0"))) {
        return rc;
    }
    const char *sp = cli_opt_str(opts, NOPTS, "speed-point");
    const char *out_path = cli_opt_str(opts, NOPTS, "out");
    if (!sp) {
        return cli_fail("missing --speed-point V,F,SPEED");
    }
    if (!out_path) {
        return cli_fail("missing --out FILE");
    }
    double vals[3];
    char buf[256];
    snprintf(buf, sizeof buf, "%s", sp);
    char *save = NULL, *tok = strtok_r(buf, ",", &save);
    int k = 0;
    for (; tok && k < 3; k++, tok = strtok_r(NULL, ",", &save)) {
        if (args_number("speed-point", tok, &vals[k], err, sizeof err)) {
            return cli_fail(err);
        }
    }
    if (k != 3 || tok) {
        return cli_fail("--speed-point: expected VOLTS,HZ,MM_PER_S (three numbers)");
    }
    if (!(vals[0] > 0) || !(vals[1] > 0) || !(vals[2] > 0)) {
        return cli_fail("--speed-point: voltage, frequency and speed must be > 0");
    }
    feeder_params base, cal;
    if ((rc = cli_load(opts, NOPTS, &base))) {
        return rc;
    }
    if (feeder_calibrate(&base, R, vals[0], vals[1], vals[2] * 1e-3, &cal, err, sizeof err)) {
        return cli_fail(err);
    }
    beam_model b0;
    if ((rc = cli_build(&base, 0, &b0))) {
        return rc;
    }
    char header[2048];
    snprintf(header, sizeof header,
             "Calibrated by: feeder-model calibrate --resonance-hz %.10g --speed-point %.10g,%.10g,%.10g\n"
             "from %s (first resonance there: %.2f Hz).\n"
             "Two effective parameters were fitted; nothing else differs from that file:\n"
             "- [calibration] leaf_spring_stiffness_factor = %.6g puts the first resonance (the peak\n"
             "  of the horizontal FRF) at %.10g Hz. The leaf spring is the soft link of the beam, so its\n"
             "  effective E*I stands in for everything that makes the real beam stiffer than its\n"
             "  published dimensions (bolted joints, the spring's real section).\n"
             "- [calibration] moment_per_volt_factor = %.6g then gives %.10g mm/s at %.10g V, %.10g Hz:\n"
             "  the patches' effective moment per volt (bonding, d31 under load). The amplitude is\n"
             "  linear in it and the resonance does not depend on it.\n"
             "Every other figure (other voltages, frequencies, the traverse) is a prediction.",
             R, vals[0], vals[1], vals[2],
             cli_opt_str(opts, NOPTS, "params") ? cli_opt_str(opts, NOPTS, "params") : cli_default_params(),
             beam_resonance_hz(&b0), cal.leaf_stiffness_factor, R, cal.moment_factor, vals[2], vals[0], vals[1]);
    FILE *f = fopen(out_path, "w");
    if (!f) {
        snprintf(err, sizeof err, "--out: cannot write '%s'", out_path);
        return cli_fail(err);
    }
    feeder_params_write(f, &cal, header);
    if (fclose(f) != 0) {
        return cli_fail("--out: write failed");
    }
    beam_model b;
    if ((rc = cli_build(&cal, 0, &b))) {
        return rc;
    }
    feeder_operating_point op;
    feeder_operating_point_at(&cal, &b, vals[0], vals[1], &op);
    if (cli_has(opts, NOPTS, "json")) {
        json_writer j;
        json_begin(&j, stdout);
        json_num(&j, "leaf_spring_stiffness_factor", cal.leaf_stiffness_factor);
        json_num(&j, "moment_per_volt_factor", cal.moment_factor);
        json_num(&j, "resonance_hz", beam_resonance_hz(&b));
        json_num(&j, "speed_mm_s", op.part.speed * 1e3);
        json_str(&j, "out", out_path);
        json_end(&j);
    } else {
        printf("leaf_spring_stiffness_factor = %.12g\n", cal.leaf_stiffness_factor);
        printf("moment_per_volt_factor       = %.12g\n", cal.moment_factor);
        printf("check: resonance %.6f Hz, %.6f mm/s at %.6g V / %.6g Hz; written to %s\n", beam_resonance_hz(&b),
               op.part.speed * 1e3, vals[0], vals[1], out_path);
    }
    return 0;
}

/* ---- sweep, fit, fit-speed: commissioning ---- */

int cmd_sweep(int argc, char **argv)
{
    OPTS({"from", 1, NULL, 0}, {"to", 1, NULL, 0}, {"points", 1, NULL, 0});
    char err[512];
    if (args_parse(argc, argv, 2, opts, NOPTS, err, sizeof err)) {
        return cli_fail(err);
    }
    if (cli_has(opts, NOPTS, "json")) {
        return cli_fail("sweep writes CSV only (no --json)");
    }
    double f0, f1;
    long np;
    int rc;
    if ((rc = cli_num(opts, NOPTS, "from", 1, 0, &f0, cli_positive, "must be > 0")) ||
        (rc = cli_num(opts, NOPTS, "to", 1, 0, &f1, cli_positive, "must be > 0"))) {
        return rc;
    }
    if (!cli_has(opts, NOPTS, "points")) {
        return cli_fail("missing --points");
    }
    if (args_int("points", cli_opt_str(opts, NOPTS, "points"), 2, FIT_MAX_POINTS, &np, err, sizeof err)) {
        return cli_fail(err);
    }
    if (!(f1 > f0)) {
        return cli_fail("--to must be above --from");
    }
    feeder_params p;
    beam_model b;
    if ((rc = cli_load(opts, NOPTS, &p)) || (rc = cli_build(&p, 0, &b))) {
        return rc;
    }
    fit_write_sweep_csv(stdout, &b, f0, f1, np, 0);
    return 0;
}

/* Writes a parameter file through a temporary and a rename, so that a
 * failed write leaves no file (or the previous one). */
static int write_params_file(const char *path, const feeder_params *p, const char *header)
{
    char tmp[PATH_MAX];
    char err[PATH_MAX + 64];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp) {
        return cli_fail("--out: path too long");
    }
    FILE *f = fopen(tmp, "w");
    if (!f) {
        snprintf(err, sizeof err, "--out: cannot write '%s'", path);
        return cli_fail(err);
    }
    int bad = feeder_params_write(f, p, header) != 0;
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        unlink(tmp);
        snprintf(err, sizeof err, "--out: write to '%s' failed", path);
        return cli_fail(err);
    }
    return 0;
}

/* the plot: model/fit_plot.h */
static int plot_sweep(const char *png, const char *sweep_path, const beam_model *b, double delay_s, double f0,
                      double f1, double res_hz, const char *title)
{
    char err[2 * PATH_MAX];
    if (fit_plot_sweep(png, sweep_path, b, delay_s, f0, f1, res_hz, title, err, sizeof err)) {
        return cli_fail(err);
    }
    return 0;
}

int cmd_fit(int argc, char **argv)
{
    OPTS({"sweep", 1, NULL, 0}, {"out", 1, NULL, 0}, {"plot", 1, NULL, 0});
    char err[1024];
    if (args_parse(argc, argv, 2, opts, NOPTS, err, sizeof err)) {
        return cli_fail(err);
    }
    const char *sweep_path = cli_opt_str(opts, NOPTS, "sweep"), *out_path = cli_opt_str(opts, NOPTS, "out");
    const char *png = cli_opt_str(opts, NOPTS, "plot");
    if (!sweep_path) {
        return cli_fail("missing --sweep SWEEP.csv");
    }
    if (!out_path) {
        return cli_fail("missing --out FITTED.ini");
    }
    feeder_params base;
    int rc;
    if ((rc = cli_load(opts, NOPTS, &base))) {
        return rc;
    }
    static fit_point pts[FIT_MAX_POINTS];
    size_t n;
    if (fit_sweep_load(sweep_path, pts, FIT_MAX_POINTS, &n, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cli_prog, err);
        return 2;
    }
    fit_result r;
    if (fit_beam(&base, pts, n, &r, err, sizeof err)) {
        fprintf(stderr, "%s: %s: refused: %s\n", cli_prog, sweep_path, err);
        return 2;
    }
    beam_model b0, b;
    if ((rc = cli_build(&base, 0, &b0)) || (rc = cli_build(&r.fitted, 0, &b))) {
        return rc;
    }
    const char *base_path = cli_opt_str(opts, NOPTS, "params") ? cli_opt_str(opts, NOPTS, "params")
                                                               : cli_default_params();
    if (png) {
        char title[256];
        snprintf(title, sizeof title, "Sweep and fitted model: resonance %.2f Hz, residual %.2f %%", r.resonance_hz,
                 100 * r.residual_rms);
        if ((rc = plot_sweep(png, sweep_path, &b, r.delay_s, pts[0].f_hz, pts[n - 1].f_hz, r.measured_peak_hz,
                             title))) {
            return rc;
        }
    }
    char header[4096];
    snprintf(header, sizeof header,
             "Fitted by: feeder-model fit --params %s --sweep %s\n"
             "(%zu points, %.6g..%.6g Hz; gain peak of the sweep %.4f Hz). BASE's first resonance: %.4f Hz.\n"
             "Fitted to the measured acceleration FRF (complex, per volt) by nonlinear least squares\n"
             "(gsl_multifit_nlinear, trust region / Levenberg-Marquardt, %d iterations from the %s start);\n"
             "three factors on BASE, 1-sigma from the covariance scaled by the residual variance:\n"
             "- [calibration] leaf_spring_stiffness_factor x %.6f +- %.2g (now %.10g)\n"
             "- [calibration] moment_per_volt_factor x %.6f +- %.2g (now %.10g)\n"
             "- [damping] rayleigh_a_per_s and rayleigh_b_s x %.6f +- %.2g (first-mode damping ratio %.5f)\n"
             "and the sensor chain's delay, %.2f +- %.2g us (of the measurement; not in this file).\n"
             "Residual: %.3f %% rms relative. Fitted first resonance (peak of the horizontal FRF): %.4f Hz;\n"
             "acceleration-gain peak %.4f Hz, acceleration phase +90 deg at %.4f Hz. Nothing else differs from BASE.",
             base_path, sweep_path, n, pts[0].f_hz, pts[n - 1].f_hz, r.measured_peak_hz, beam_resonance_hz(&b0),
             r.iterations, r.start, r.stiffness_factor, r.sigma_stiffness, r.fitted.leaf_stiffness_factor,
             r.moment_factor, r.sigma_moment, r.fitted.moment_factor, r.damping_factor, r.sigma_damping, r.zeta1,
             r.delay_s * 1e6, r.sigma_delay_s * 1e6, 100 * r.residual_rms, r.resonance_hz, r.accel_peak_hz,
             r.phase90_hz);
    if ((rc = write_params_file(out_path, &r.fitted, header))) {
        return rc;
    }
    if (cli_has(opts, NOPTS, "json")) {
        json_writer j;
        json_begin(&j, stdout);
        json_num(&j, "sweep_peak_hz", r.measured_peak_hz);
        json_num(&j, "fitted_resonance_hz", r.resonance_hz);
        json_num(&j, "fitted_accel_peak_hz", r.accel_peak_hz);
        json_num(&j, "fitted_phase90_hz", r.phase90_hz);
        json_num(&j, "leaf_spring_stiffness_factor", r.fitted.leaf_stiffness_factor);
        json_num(&j, "moment_per_volt_factor", r.fitted.moment_factor);
        json_num(&j, "rayleigh_a_per_s", r.fitted.rayleigh_a_per_s);
        json_num(&j, "rayleigh_b_s", r.fitted.rayleigh_b_s);
        json_num(&j, "stiffness_ratio", r.stiffness_factor);
        json_num(&j, "stiffness_ratio_sigma", r.sigma_stiffness);
        json_num(&j, "moment_ratio", r.moment_factor);
        json_num(&j, "moment_ratio_sigma", r.sigma_moment);
        json_num(&j, "damping_ratio_factor", r.damping_factor);
        json_num(&j, "damping_ratio_factor_sigma", r.sigma_damping);
        json_num(&j, "zeta1", r.zeta1);
        json_num(&j, "sensor_delay_us", r.delay_s * 1e6);
        json_num(&j, "sensor_delay_us_sigma", r.sigma_delay_s * 1e6);
        json_num(&j, "residual", r.residual_rms);
        json_int(&j, "points", (long)n);
        json_int(&j, "iterations", r.iterations);
        json_str(&j, "out", out_path);
        if (png) {
            json_str(&j, "plot", png);
        }
        json_end(&j);
    } else {
        printf("sweep: %zu points, %.6g..%.6g Hz, gain peak %.4f Hz\n", n, pts[0].f_hz, pts[n - 1].f_hz,
               r.measured_peak_hz);
        printf("fitted (factor on BASE +- 1 sigma -> value):\n");
        printf("  leaf_spring_stiffness_factor x %.6f +- %.2g -> %.10g\n", r.stiffness_factor, r.sigma_stiffness,
               r.fitted.leaf_stiffness_factor);
        printf("  moment_per_volt_factor       x %.6f +- %.2g -> %.10g\n", r.moment_factor, r.sigma_moment,
               r.fitted.moment_factor);
        printf("  damping (a and b)            x %.6f +- %.2g -> a %.6g /s, b %.6g s (zeta1 %.5f)\n", r.damping_factor,
               r.sigma_damping, r.fitted.rayleigh_a_per_s, r.fitted.rayleigh_b_s, r.zeta1);
        printf("  sensor delay                 %.3f +- %.2g us (the measurement's; not written)\n", r.delay_s * 1e6,
               r.sigma_delay_s * 1e6);
        printf("residual: %.3f %% rms relative (%d iterations, %s start)\n", 100 * r.residual_rms, r.iterations,
               r.start);
        printf("fitted resonance: %.4f Hz (acceleration peak %.4f Hz, phase +90 deg at %.4f Hz); BASE's %.4f Hz\n",
               r.resonance_hz, r.accel_peak_hz, r.phase90_hz, beam_resonance_hz(&b0));
        printf("written to %s%s%s\n", out_path, png ? ", plot " : "", png ? png : "");
    }
    return 0;
}

int cmd_fit_speed(int argc, char **argv)
{
    OPTS({"voltage", 1, NULL, 0}, {"freq", 1, NULL, 0}, {"speed-mm-s", 1, NULL, 0}, {"out", 1, NULL, 0},
         {"parameter", 1, NULL, 0});
    char err[1024];
    if (args_parse(argc, argv, 2, opts, NOPTS, err, sizeof err)) {
        return cli_fail(err);
    }
    double v, f, s;
    int rc;
    if ((rc = cli_num(opts, NOPTS, "voltage", 1, 0, &v, cli_positive, "must be > 0")) ||
        (rc = cli_num(opts, NOPTS, "freq", 1, 0, &f, cli_positive, "must be > 0")) ||
        (rc = cli_num(opts, NOPTS, "speed-mm-s", 1, 0, &s, cli_positive, "must be > 0"))) {
        return rc;
    }
    const char *out_path = cli_opt_str(opts, NOPTS, "out"), *which_s = cli_opt_str(opts, NOPTS, "parameter");
    if (!out_path) {
        return cli_fail("missing --out OUT.ini");
    }
    fit_speed_param which = FIT_SPEED_TILT;
    if (which_s && !strcmp(which_s, "restitution")) {
        which = FIT_SPEED_RESTITUTION;
    } else if (which_s && strcmp(which_s, "tilt") != 0) {
        return cli_fail("--parameter: expected tilt or restitution");
    }
    feeder_params base, out;
    if ((rc = cli_load(opts, NOPTS, &base))) {
        return rc;
    }
    double x;
    if (fit_speed(&base, which, v, f, s * 1e-3, &out, &x, err, sizeof err)) {
        fprintf(stderr, "%s: refused: %s\n", cli_prog, err);
        return 2;
    }
    beam_model b0, b;
    if ((rc = cli_build(&base, 0, &b0)) || (rc = cli_build(&out, 0, &b))) {
        return rc;
    }
    feeder_operating_point op0, op;
    feeder_operating_point_at(&base, &b0, v, f, &op0);
    feeder_operating_point_at(&out, &b, v, f, &op);
    const char *base_path = cli_opt_str(opts, NOPTS, "params") ? cli_opt_str(opts, NOPTS, "params")
                                                               : cli_default_params();
    int tilt = which == FIT_SPEED_TILT;
    char header[2048];
    snprintf(
        header, sizeof header,
        "Speed-calibrated by: feeder-model fit-speed --params %s --voltage %.10g --freq %.10g --speed-mm-s %.10g%s\n"
        "One effective part parameter was fitted (Brent's method) so that the model's settled speed at\n"
        "%.6g V, %.6g Hz is the timed %.6g mm/s (BASE gave %.6g mm/s); nothing else differs from BASE:\n"
        "- %s = %.6f (BASE %.6f). The sensor sees the amplitude, not the tilt or the restitution;\n"
        "  this effective value stands in for both (model/fit.h).",
        base_path, v, f, s, tilt ? "" : " --parameter restitution", v, f, s, op0.part.speed * 1e3,
        tilt ? "[beam] tilt_deg" : "[part] restitution", x, tilt ? base.alpha_rad * 180 / CLI_PI : base.restitution);
    if ((rc = write_params_file(out_path, &out, header))) {
        return rc;
    }
    if (cli_has(opts, NOPTS, "json")) {
        json_writer j;
        json_begin(&j, stdout);
        json_str(&j, "parameter", tilt ? "tilt_deg" : "restitution");
        json_num(&j, "value", x);
        json_num(&j, "base_value", tilt ? base.alpha_rad * 180 / CLI_PI : base.restitution);
        json_num(&j, "speed_mm_s", op.part.speed * 1e3);
        json_num(&j, "base_speed_mm_s", op0.part.speed * 1e3);
        json_num(&j, "throw_number", op.part.throw_number);
        json_str(&j, "out", out_path);
        json_end(&j);
    } else {
        printf("%s = %.6f (BASE %.6f): %.6f mm/s at %.6g V, %.6g Hz (BASE %.6f mm/s); written to %s\n",
               tilt ? "tilt_deg" : "restitution", x, tilt ? base.alpha_rad * 180 / CLI_PI : base.restitution,
               op.part.speed * 1e3, v, f, op0.part.speed * 1e3, out_path);
    }
    return 0;
}