/* fit.c - see fit.h. */
#include "model/fit.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_roots.h>
#include <gsl/gsl_vector.h>

#include "model/feeder.h"

#define PI 3.14159265358979323846

static const char HEADER[] = "freq_hz,gain_m_s2_per_V,phase_deg";

/* Strict number: the whole field, finite. */
static int field(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return end != s && *end == '\0' && errno == 0 && isfinite(*v) ? 0 : -1;
}

int fit_sweep_load(const char *path, fit_point *pts, size_t max, size_t *n, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open", path);
        return -1;
    }
    char line[512];
    int lineno = 0, have_header = 0, cols = 0, rc = 0;
    size_t k = 0;
    static const char *names[4] = {"frequency", "gain", "phase", "voltage"};
    while (fgets(line, sizeof line, f)) {
        lineno++;
        size_t len = strlen(line);
        if (len == sizeof line - 1 && line[len - 1] != '\n') {
            snprintf(err, errlen, "%s:%d: line too long", path, lineno);
            rc = -1;
            break;
        }
        while (len && (line[len - 1] == '\n' || line[len - 1] == '\r')) {
            line[--len] = '\0';
        }
        if (line[0] == '#') {
            continue;
        }
        if (!have_header) {
            if (!strcmp(line, HEADER)) {
                cols = 3;
            } else if (!strncmp(line, HEADER, sizeof HEADER - 1) && !strcmp(line + sizeof HEADER - 1, ",voltage_V")) {
                cols = 4;
            } else {
                snprintf(err, errlen, "%s:%d: expected the header '%s[,voltage_V]'", path, lineno, HEADER);
                rc = -1;
                break;
            }
            have_header = 1;
            continue;
        }
        if (k == max) {
            snprintf(err, errlen, "%s:%d: more than %zu points", path, lineno, max);
            rc = -1;
            break;
        }
        double v[4] = {0, 0, 0, 0};
        int c = 0;
        char *p = line;
        for (; c < 4; c++) {
            char *comma = strchr(p, ',');
            if (comma) {
                *comma = '\0';
            }
            if (c >= cols || field(p, &v[c])) {
                if (c >= cols) {
                    snprintf(err, errlen, "%s:%d: more than %d columns", path, lineno, cols);
                } else {
                    snprintf(err, errlen, "%s:%d: %s: '%s' is not a number", path, lineno, names[c], p);
                }
                rc = -1;
                break;
            }
            if (!comma) {
                c++;
                break;
            }
            p = comma + 1;
        }
        if (rc) {
            break;
        }
        if (c != cols) {
            snprintf(err, errlen, "%s:%d: expected %d columns, got %d", path, lineno, cols, c);
            rc = -1;
            break;
        }
        const char *why = NULL;
        if (!(v[0] > 0)) {
            why = "frequency must be > 0";
        } else if (k > 0 && !(v[0] > pts[k - 1].f_hz)) {
            why = "frequencies must increase strictly";
        } else if (!(v[1] > 0)) {
            why = "gain must be > 0";
        } else if (!(v[2] > -180 && v[2] <= 180)) {
            why = "phase must be in (-180, 180] deg";
        } else if (cols == 4 && !(v[3] > 0)) {
            why = "voltage must be > 0";
        }
        if (why) {
            snprintf(err, errlen, "%s:%d: %s", path, lineno, why);
            rc = -1;
            break;
        }
        pts[k++] = (fit_point){v[0], v[1], v[2], v[3]};
    }
    if (!rc && ferror(f)) {
        snprintf(err, errlen, "%s: read error", path);
        rc = -1;
    }
    if (!rc && !have_header) {
        snprintf(err, errlen, "%s:%d: empty file (expected the header '%s')", path, lineno, HEADER);
        rc = -1;
    }
    fclose(f);
    *n = rc ? 0 : k;
    return rc;
}

int fit_sweep_check(const fit_point *pts, size_t n, double *peak_hz, char *err, size_t errlen)
{
    if (n < FIT_MIN_POINTS) {
        snprintf(err, errlen, "sweep has %zu points, at least %d needed", n, FIT_MIN_POINTS);
        return -1;
    }
    size_t imax = 0, imin = 0;
    for (size_t k = 1; k < n; k++) {
        if (pts[k].gain_m_s2_per_V > pts[imax].gain_m_s2_per_V) {
            imax = k;
        }
        if (pts[k].gain_m_s2_per_V < pts[imin].gain_m_s2_per_V) {
            imin = k;
        }
    }
    double ratio = pts[imax].gain_m_s2_per_V / pts[imin].gain_m_s2_per_V;
    if (ratio < FIT_MIN_PEAK_RATIO) {
        snprintf(err, errlen, "flat response: max/min gain %.3g < %.3g, no resonance to fit", ratio,
                 FIT_MIN_PEAK_RATIO);
        return -1;
    }
    if (imax == 0 || imax == n - 1) {
        snprintf(err, errlen,
                 "no peak inside the swept range (%.6g..%.6g Hz): the gain is largest at %.6g Hz, an end point",
                 pts[0].f_hz, pts[n - 1].f_hz, pts[imax].f_hz);
        return -1;
    }
    /* Unwrapped phase: the acceleration's phase falls continuously through
     * the mode (+180 -> +90 -> 0). */
    double unwrap = 0, last = pts[0].phase_deg, first = last, at_peak = last;
    for (size_t k = 1; k < n; k++) {
        double ph = pts[k].phase_deg + unwrap;
        while (ph - last > 180) {
            unwrap -= 360;
            ph -= 360;
        }
        while (ph - last < -180) {
            unwrap += 360;
            ph += 360;
        }
        last = ph;
        if (k == imax) {
            at_peak = ph;
        }
    }
    double turn = first - last;
    /* The phase at the peak, wrapped into (-180, 180]. */
    double pk = fmod(at_peak, 360);
    if (pk > 180) {
        pk -= 360;
    }
    if (pk <= -180) {
        pk += 360;
    }
    if (turn < FIT_MIN_PHASE_TURN_DEG || fabs(pk - 90) > FIT_PEAK_PHASE_TOL_DEG) {
        snprintf(err, errlen,
                 "the phase does not turn through +90 deg at the peak (falls %.1f deg over the sweep, at least %.0f "
                 "needed; %.1f deg at the peak %.6g Hz, %.0f +- %.0f expected): not a resonance of the beam%s",
                 turn, FIT_MIN_PHASE_TURN_DEG, pk, pts[imax].f_hz, 90.0, FIT_PEAK_PHASE_TOL_DEG,
                 fabs(pk + 90) <= FIT_PEAK_PHASE_TOL_DEG
                     ? " (-90 at the peak: the sensor's sign inverted, or the displacement's phase convention? "
                       "the file's phase is the acceleration's, model/fit.h)"
                     : "");
        return -1;
    }
    /* Parabola through the log gains of the peak and its neighbours. */
    double x0 = pts[imax - 1].f_hz, x1 = pts[imax].f_hz, x2 = pts[imax + 1].f_hz;
    double y0 = log(pts[imax - 1].gain_m_s2_per_V), y1 = log(pts[imax].gain_m_s2_per_V),
           y2 = log(pts[imax + 1].gain_m_s2_per_V);
    double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1);
    double curv = (d12 - d01) / (x2 - x0);
    double pf = x1;
    if (curv < 0) {
        pf = 0.5 * (x0 + x1) - d01 / (2 * curv);
        if (pf < x0 || pf > x2) {
            pf = x1;
        }
    }
    *peak_hz = pf;
    return 0;
}

double complex fit_accel_frf(const beam_model *b, double f_hz)
{
    double w = 2 * PI * f_hz;
    return -w * w * beam_frf_modal(b, f_hz);
}

/* ---- the least-squares problem ---- */
typedef struct {
    const feeder_params *base;
    const fit_point *pts;
    size_t n;
    double complex *meas; /* measured phasors */
} fit_ctx;

/* x: ln of the three factors, then the delay in units of DELAY_UNIT_S
 * (so that every parameter the solver sees is of order 1). */
#define NPAR         4
#define DELAY_UNIT_S 1e-4

static feeder_params apply(const feeder_params *base, const double x[NPAR])
{
    feeder_params q = *base;
    q.leaf_stiffness_factor *= exp(x[0]);
    q.moment_factor *= exp(x[1]);
    q.rayleigh_a_per_s *= exp(x[2]);
    q.rayleigh_b_s *= exp(x[2]);
    return q;
}

static int residuals(const gsl_vector *xv, void *data, gsl_vector *f)
{
    const fit_ctx *c = data;
    double x[NPAR];
    for (size_t i = 0; i < NPAR; i++) {
        x[i] = gsl_vector_get(xv, i);
    }
    for (int i = 0; i < NPAR; i++) {
        if (!(fabs(x[i]) < 10)) { /* e^10: far outside anything we accept; keep the solver finite */
            return GSL_EDOM;
        }
    }
    feeder_params q = apply(c->base, x);
    beam_model b;
    if (beam_build(&q, 0, &b)) {
        return GSL_EDOM;
    }
    for (size_t k = 0; k < c->n; k++) {
        double fk = c->pts[k].f_hz;
        double complex m = fit_accel_frf(&b, fk) * cexp(-I * 2 * PI * fk * x[3] * DELAY_UNIT_S);
        double complex d = (m - c->meas[k]) / cabs(c->meas[k]);
        gsl_vector_set(f, 2 * k, creal(d));
        gsl_vector_set(f, 2 * k + 1, cimag(d));
    }
    return GSL_SUCCESS;
}

static double resonance_for(const feeder_params *base, double x0)
{
    double x[NPAR] = {x0, 0, 0, 0};
    feeder_params q = apply(base, x);
    beam_model b;
    return beam_build(&q, 0, &b) ? NAN : beam_resonance_hz(&b);
}

/* One solve from x (in/out). Returns 0 with *chisq, *iters and the scaled
 * covariance in cov, or -1. */
static int solve(fit_ctx *c, double x[NPAR], double *chisq, size_t *iters, double cov[NPAR][NPAR])
{
    size_t nres = 2 * c->n;
    gsl_multifit_nlinear_parameters prm = gsl_multifit_nlinear_default_parameters();
    prm.trs = gsl_multifit_nlinear_trs_lm;
    gsl_multifit_nlinear_fdf fdf = {residuals, NULL, NULL, nres, NPAR, c, 0, 0, 0};
    gsl_multifit_nlinear_workspace *w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &prm, nres, NPAR);
    gsl_vector *x0 = gsl_vector_alloc(NPAR);
    gsl_matrix *covm = gsl_matrix_alloc(NPAR, NPAR);
    int rc = -1;
    if (!w || !x0 || !covm) {
        goto out;
    }
    for (size_t i = 0; i < NPAR; i++) {
        gsl_vector_set(x0, i, x[i]);
    }
    if (gsl_multifit_nlinear_init(x0, &fdf, w) != GSL_SUCCESS) {
        goto out;
    }
    int info;
    int st = gsl_multifit_nlinear_driver(200, 1e-10, 1e-10, 1e-12, NULL, NULL, &info, w);
    if (st != GSL_SUCCESS && st != GSL_EMAXITER) {
        goto out;
    }
    gsl_vector *xs = gsl_multifit_nlinear_position(w);
    gsl_vector *fs = gsl_multifit_nlinear_residual(w);
    double ss;
    gsl_blas_ddot(fs, fs, &ss);
    gsl_matrix *J = gsl_multifit_nlinear_jac(w);
    if (gsl_multifit_nlinear_covar(J, 0.0, covm) != GSL_SUCCESS) {
        goto out;
    }
    double s2 = ss / (double)(nres - NPAR);
    for (size_t i = 0; i < NPAR; i++) {
        x[i] = gsl_vector_get(xs, i);
        for (size_t j = 0; j < NPAR; j++) {
            cov[i][j] = gsl_matrix_get(covm, i, j) * s2;
        }
    }
    *chisq = ss;
    *iters = gsl_multifit_nlinear_niter(w);
    rc = isfinite(ss) ? 0 : -1;
out:
    gsl_matrix_free(covm);
    gsl_vector_free(x0);
    if (w) {
        gsl_multifit_nlinear_free(w);
    }
    return rc;
}

static int accel_peak_grid(const beam_model *b, double lo, double hi, double *f_peak)
{
    enum { GRID = 4000 };
    double best = -1;
    for (int k = 0; k <= GRID; k++) {
        double f = lo + (hi - lo) * k / GRID;
        double g = cabs(fit_accel_frf(b, f));
        if (g > best) {
            best = g;
            *f_peak = f;
        }
    }
    return 0;
}

/* The +90 deg crossing of the acceleration phase (falling through the
 * mode), by bisection after a grid bracket; NAN if none in [lo, hi]. */
static double phase90(const beam_model *b, double lo, double hi)
{
    enum { GRID = 400 };
    double prev = carg(fit_accel_frf(b, lo)) * 180 / PI - 90, fp = lo;
    for (int k = 1; k <= GRID; k++) {
        double f = lo + (hi - lo) * k / GRID;
        double d = carg(fit_accel_frf(b, f)) * 180 / PI - 90;
        if (prev > 0 && d <= 0 && prev < 90) {
            double a = fp, c = f;
            for (int it = 0; it < 60; it++) {
                double m = 0.5 * (a + c);
                if (carg(fit_accel_frf(b, m)) * 180 / PI - 90 > 0) {
                    a = m;
                } else {
                    c = m;
                }
            }
            return 0.5 * (a + c);
        }
        prev = d;
        fp = f;
    }
    return NAN;
}

int fit_beam(const feeder_params *base, const fit_point *pts, size_t n, fit_result *r, char *err, size_t errlen)
{
    gsl_set_error_handler_off(); /* errors are returned, not fatal */
    double peak_hz;
    if (fit_sweep_check(pts, n, &peak_hz, err, errlen)) {
        return -1;
    }
    double complex *meas = malloc(sizeof *meas * n);
    if (!meas) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (size_t k = 0; k < n; k++) {
        meas[k] = pts[k].gain_m_s2_per_V * cexp(I * pts[k].phase_deg * PI / 180);
    }
    fit_ctx c = {base, pts, n, meas};

    /* Start 2: stiffness so that the model's resonance is on the measured
     * peak (monotone: bisect in log), then the moment to the measured gain
     * at the peak point. */
    double xr[NPAR] = {0, 0, 0, 0};
    double lo = log(FIT_FACTOR_MIN), hi = log(FIT_FACTOR_MAX);
    int have_res = resonance_for(base, lo) < peak_hz && resonance_for(base, hi) > peak_hz;
    for (int k = 0; have_res && k < 60; k++) {
        double mid = 0.5 * (lo + hi);
        if (resonance_for(base, mid) < peak_hz) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    if (have_res) {
        xr[0] = 0.5 * (lo + hi);
        feeder_params q = apply(base, xr);
        beam_model b;
        size_t ip = 0;
        for (size_t k = 1; k < n; k++) {
            if (pts[k].gain_m_s2_per_V > pts[ip].gain_m_s2_per_V) {
                ip = k;
            }
        }
        if (beam_build(&q, 0, &b) == 0) {
            xr[1] = log(pts[ip].gain_m_s2_per_V / cabs(fit_accel_frf(&b, pts[ip].f_hz)));
        }
    }

    double best_x[NPAR] = {0, 0, 0, 0}, best_cov[NPAR][NPAR] = {{0}}, best_chi = INFINITY;
    size_t best_it = 0;
    const char *best_start = NULL;
    for (int s = 0; s < 2; s++) {
        double x[NPAR] = {0, 0, 0, 0}, cov[NPAR][NPAR], chi;
        size_t it;
        if (s == 1) {
            if (!have_res) {
                continue;
            }
            memcpy(x, xr, sizeof x);
        }
        if (solve(&c, x, &chi, &it, cov) == 0 && chi < best_chi) {
            best_chi = chi;
            memcpy(best_x, x, sizeof x);
            memcpy(best_cov, cov, sizeof cov);
            best_it = it;
            best_start = s ? "resonance" : "base";
        }
    }
    free(meas);
    if (!best_start) {
        snprintf(err, errlen, "the least-squares solver found no parameter set for this sweep");
        return -1;
    }
    double resid = sqrt(best_chi / (double)n);
    double fac[3] = {exp(best_x[0]), exp(best_x[1]), exp(best_x[2])};
    static const char *fname[3] = {"leaf-spring stiffness", "moment per volt", "damping"};
    for (int i = 0; i < 3; i++) {
        if (!(fac[i] >= FIT_FACTOR_MIN && fac[i] <= FIT_FACTOR_MAX)) {
            snprintf(err, errlen, "fitted %s factor %.4g of BASE is outside %.3g..%.3g: not this kind of feeder",
                     fname[i], fac[i], FIT_FACTOR_MIN, FIT_FACTOR_MAX);
            return -1;
        }
    }
    double delay = best_x[3] * DELAY_UNIT_S;
    if (!(fabs(delay) <= FIT_MAX_DELAY_S)) {
        snprintf(err, errlen, "fitted sensor delay %.4g us is beyond +-%.0f us: not a sweep of this sensor chain",
                 delay * 1e6, FIT_MAX_DELAY_S * 1e6);
        return -1;
    }
    if (resid > FIT_MAX_RESIDUAL) {
        /* The solver stopped in a poor minimum: name what the model could
         * not do where that is why (the resonance start says it), rather
         * than blaming the sweep's noise. */
        double r_lo = resonance_for(base, log(FIT_FACTOR_MIN)), r_hi = resonance_for(base, log(FIT_FACTOR_MAX));
        double m_res = exp(xr[1]);
        if (!have_res && isfinite(r_lo) && isfinite(r_hi)) {
            snprintf(err, errlen,
                     "the measured peak at %.1f Hz is outside %.1f..%.1f Hz, what BASE reaches with its leaf-spring "
                     "stiffness factor in %.3g..%.3g (residual after the fit %.2f %%): not this kind of feeder",
                     peak_hz, r_lo, r_hi, FIT_FACTOR_MIN, FIT_FACTOR_MAX, 100 * resid);
        } else if (have_res && !(m_res >= FIT_FACTOR_MIN && m_res <= FIT_FACTOR_MAX)) {
            snprintf(err, errlen,
                     "moment per volt factor %.3g (the measured gain at the resonance) is outside %.3g..%.3g "
                     "(residual after the fit %.2f %%): not this kind of feeder",
                     m_res, FIT_FACTOR_MIN, FIT_FACTOR_MAX, 100 * resid);
        } else {
            snprintf(err, errlen,
                     "residual after the fit %.2f %% > %.0f %%: the sweep is too noisy or not this model's",
                     100 * resid, 100 * FIT_MAX_RESIDUAL);
        }
        return -1;
    }
    feeder_params q = apply(base, best_x);
    char why[256];
    beam_model b;
    if (feeder_params_check(&q, why, sizeof why)) {
        snprintf(err, errlen, "fitted set is invalid: %s", why);
        return -1;
    }
    if (beam_build(&q, 0, &b)) {
        snprintf(err, errlen, "fitted set: the beam's eigenproblem failed");
        return -1;
    }
    r->fitted = q;
    r->stiffness_factor = fac[0];
    r->moment_factor = fac[1];
    r->damping_factor = fac[2];
    /* d(e^x) = e^x dx */
    r->sigma_stiffness = fac[0] * sqrt(best_cov[0][0]);
    r->sigma_moment = fac[1] * sqrt(best_cov[1][1]);
    r->sigma_damping = fac[2] * sqrt(best_cov[2][2]);
    r->delay_s = delay;
    r->sigma_delay_s = DELAY_UNIT_S * sqrt(best_cov[3][3]);
    r->residual_rms = resid;
    r->resonance_hz = beam_resonance_hz(&b);
    accel_peak_grid(&b, pts[0].f_hz, pts[n - 1].f_hz, &r->accel_peak_hz);
    r->phase90_hz = phase90(&b, pts[0].f_hz, pts[n - 1].f_hz);
    r->measured_peak_hz = peak_hz;
    r->zeta1 = b.zeta[0];
    r->iterations = (int)best_it;
    r->start = best_start;
    return 0;
}

/* ---- speed calibration ---- */
typedef struct {
    feeder_params p;
    beam_model b;
    fit_speed_param which;
    double volts, f_hz, target;
} speed_ctx;

static double speed_at(speed_ctx *c, double x)
{
    if (c->which == FIT_SPEED_TILT) {
        c->p.alpha_rad = x * PI / 180;
    } else {
        c->p.restitution = x;
    }
    feeder_operating_point op;
    feeder_operating_point_at(&c->p, &c->b, c->volts, c->f_hz, &op);
    return op.part.speed;
}

static double speed_err(double x, void *data)
{
    speed_ctx *c = data;
    return speed_at(c, x) - c->target;
}

int fit_speed(const feeder_params *base, fit_speed_param which, double volts, double f_hz, double speed_m_s,
              feeder_params *out, double *value, char *err, size_t errlen)
{
    speed_ctx c = {*base, {0}, which, volts, f_hz, speed_m_s};
    if (!(speed_m_s > 0) || !(volts > 0) || !(f_hz > 0)) {
        snprintf(err, errlen, "voltage, frequency and speed must be > 0");
        return -1;
    }
    if (beam_build(&c.p, 0, &c.b)) {
        snprintf(err, errlen, "the beam's eigenproblem failed");
        return -1;
    }
    int tilt = which == FIT_SPEED_TILT;
    double x0 = tilt ? base->alpha_rad * 180 / PI : base->restitution;
    double xmin = tilt ? FIT_TILT_MIN_DEG : 0, xmax = tilt ? FIT_TILT_MAX_DEG : FIT_E_MAX;
    double step = tilt ? 0.1 : 0.005;
    const char *name = tilt ? "tilt" : "restitution";
    /* The speed is not monotone in either parameter (the settled motion
     * changes its period), so scan outward from BASE's value and take the
     * nearest crossing: the smallest change that explains the measurement. */
    double s0 = speed_at(&c, x0), smin = s0, smax = s0, lo = NAN, hi = NAN;
    double pu = x0, su = s0, pd = x0, sd = s0;
    for (int k = 1; isnan(lo); k++) {
        double u = x0 + k * step, d = x0 - k * step;
        int any = 0;
        if (u <= xmax) {
            double s = speed_at(&c, u);
            smin = fmin(smin, s);
            smax = fmax(smax, s);
            if ((su - speed_m_s) * (s - speed_m_s) <= 0) {
                lo = pu;
                hi = u;
            }
            pu = u;
            su = s;
            any = 1;
        }
        if (isnan(lo) && d >= xmin) {
            double s = speed_at(&c, d);
            smin = fmin(smin, s);
            smax = fmax(smax, s);
            if ((sd - speed_m_s) * (s - speed_m_s) <= 0) {
                lo = d;
                hi = pd;
            }
            pd = d;
            sd = s;
            any = 1;
        }
        if (!any) {
            break;
        }
    }
    if (!(smax > 0)) {
        snprintf(err, errlen,
                 "the part does not move at %.6g V, %.6g Hz for any %s in %.4g..%.4g: time it at a higher voltage",
                 volts, f_hz, name, xmin, xmax);
        return -1;
    }
    if (isnan(lo)) {
        snprintf(err, errlen, "%.6g mm/s is out of reach at %.6g V, %.6g Hz: %s %.4g..%.4g gives %.4g..%.4g mm/s",
                 speed_m_s * 1e3, volts, f_hz, name, xmin, xmax, smin * 1e3, smax * 1e3);
        return -1;
    }
    double x = lo;
    double elo = speed_err(lo, &c), ehi = speed_err(hi, &c);
    if (ehi == 0) {
        x = hi;
    } else if (elo != 0) {
        gsl_function fn = {speed_err, &c};
        gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
        if (!s) {
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        gsl_root_fsolver_set(s, &fn, lo, hi);
        for (int it = 0; it < 100; it++) {
            gsl_root_fsolver_iterate(s);
            double a = gsl_root_fsolver_x_lower(s), b = gsl_root_fsolver_x_upper(s);
            if (gsl_root_test_interval(a, b, 1e-10, 0) == GSL_SUCCESS) {
                break;
            }
        }
        x = gsl_root_fsolver_root(s);
        gsl_root_fsolver_free(s);
    }
    /* The speed jumps where the settled motion changes its period: Brent
     * then closes in on the jump, not on a root. */
    double got = speed_at(&c, x);
    if (!(fabs(got - speed_m_s) <= 1e-3 * speed_m_s)) {
        snprintf(err, errlen,
                 "%.6g mm/s is not reached at %.6g V, %.6g Hz: the model's speed jumps there (%.4g mm/s at %s %.4f); "
                 "time it at another operating point",
                 speed_m_s * 1e3, volts, f_hz, got * 1e3, name, x);
        return -1;
    }
    char why[256];
    if (feeder_params_check(&c.p, why, sizeof why)) {
        snprintf(err, errlen, "calibrated set is invalid: %s", why);
        return -1;
    }
    *out = c.p;
    *value = x;
    return 0;
}
