/* fit_plot.c - see fit_plot.h. */
#include "model/fit_plot.h"

#include <complex.h>
#include <limits.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model/fit.h"
#include "model/plot.h"

#define PI 3.14159265358979323846

void fit_write_sweep_csv(FILE *out, const beam_model *b, double f0, double f1, long np, double delay_s)
{
    fprintf(out, "freq_hz,gain_m_s2_per_V,phase_deg\n");
    for (long k = 0; k < np; k++) {
        double f = f0 + (f1 - f0) * (double)k / (double)(np - 1);
        double complex a = fit_accel_frf(b, f) * cexp(-I * 2 * PI * f * delay_s);
        double ph = carg(a) * 180 / PI;
        if (ph <= -180) {
            ph += 360;
        }
        fprintf(out, "%.6f,%.9g,%.6f\n", f, cabs(a), ph);
    }
}

int fit_plot_sweep(const char *png, const char *sweep_path, const beam_model *b, double delay_s, double f0, double f1,
                   double res_hz, const char *title, char *err, size_t errlen)
{
    const char *gp = plot_script("sweep.gp");
    if (!gp) {
        snprintf(err, errlen, "--plot: model/plots/sweep.gp not found");
        return -1;
    }
    if (!plot_quotable(png) || !plot_quotable(sweep_path) || !plot_quotable(title)) {
        snprintf(err, errlen, "--plot: paths with a quote (') are not supported");
        return -1;
    }
    char model_csv[] = "/tmp/feeder-fit-model-XXXXXX";
    int fd = mkstemp(model_csv);
    if (fd < 0) {
        snprintf(err, errlen, "--plot: cannot create a temporary file");
        return -1;
    }
    FILE *m = fdopen(fd, "w");
    if (!m) {
        close(fd);
        unlink(model_csv);
        snprintf(err, errlen, "--plot: cannot create a temporary file");
        return -1;
    }
    fit_write_sweep_csv(m, b, f0, f1, 1000, delay_s);
    if (fclose(m) != 0) {
        unlink(model_csv);
        snprintf(err, errlen, "--plot: cannot write a temporary file");
        return -1;
    }
    char expr[3 * PATH_MAX + 512];
    snprintf(expr, sizeof expr, "MEAS='%s'; MODEL='%s'; OUT='%s'; TITLE='%s'; RES=%.4f", sweep_path, model_csv, png,
             title, res_hz > 0 ? res_hz : 0.0);
    int rc = plot_run(gp, expr, png, err, errlen);
    unlink(model_csv);
    if (rc) {
        return -1;
    }
    return 0;
}
