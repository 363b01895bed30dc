/* bands.c - see bands.h. */
#include "model/bands.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model/follow.h"

#define PI 3.14159265358979323846

void bands_default_options(bands_options *o)
{
    *o = (bands_options){
        .f_lo_hz = 250, .f_hi_hz = 250, .n_steps = 1, .gamma_hi = 2.5, .d_gamma = 0.01, .budget_cycles = 1000};
}

typedef struct {
    int kind;
    double lo, hi; /* Gamma */
} run;

/* What the grid point Gamma shows: a bit per kind. */
static int classify(const feeder_params *p, const bands_options *o, double f, double gamma)
{
    double w = 2 * PI * f;
    double A = gamma * p->gravity_m_s2 / (w * w * sin(p->alpha_rad));
    follow_motion m[4];
    int n = follow_motions(A, f, p->alpha_rad, p->restitution, p->gravity_m_s2, o->budget_cycles, m, 4);
    int bits = 0;
    if (n > 1) {
        bits |= 1 << CG_BAND_BOUNCE;
    }
    if (gamma > 1 && (m[0].kind != FOLLOW_RESTS || m[0].period_cycles >= 2)) {
        bits |= 1 << CG_BAND_LONG;
    }
    return bits;
}

/* Merges the two nearest runs of one kind (the gap between them joins
 * the band); 0 if no two runs share a kind. */
static int merge_nearest(run *r, int *n)
{
    int bi = -1, bj = -1;
    double best = INFINITY;
    for (int i = 0; i < *n; i++) {
        for (int j = i + 1; j < *n; j++) {
            if (r[i].kind == r[j].kind && r[j].lo - r[i].hi < best) {
                best = r[j].lo - r[i].hi;
                bi = i;
                bj = j;
            }
        }
    }
    if (bi < 0) {
        return 0;
    }
    r[bi].hi = r[bj].hi > r[bi].hi ? r[bj].hi : r[bi].hi;
    memmove(&r[bj], &r[bj + 1], sizeof *r * (size_t)(*n - bj - 1));
    (*n)--;
    return 1;
}

static int32_t g2_q16(double gamma, int32_t cap)
{
    double q = floor(gamma * gamma * 65536.0);
    return q >= cap ? cap : q < 655 ? 655 : (int32_t)q;
}

static int step_bands(const feeder_params *p, const bands_options *o, double f, int32_t g2max, codegen_band *out,
                      char *err, size_t errlen)
{
    enum { MAX_RUNS = 64 };
    run r[MAX_RUNS];
    int n = 0;
    int open[3] = {-1, -1, -1};
    /* a bounce once every n cycles exists from n pi (1 - e) / (1 + e) */
    double e = p->restitution, g0 = PI * (1 - e) / (1 + e) - 2 * o->d_gamma;
    if (g0 < o->d_gamma) {
        g0 = o->d_gamma;
    }
    double prev = g0 - o->d_gamma;
    for (double gm = g0; gm <= o->gamma_hi + 1e-9; gm += o->d_gamma) {
        int bits = classify(p, o, f, gm);
        for (int k = CG_BAND_BOUNCE; k <= CG_BAND_LONG; k++) {
            if ((bits >> k) & 1) {
                if (open[k] < 0) {
                    if (n == MAX_RUNS) {
                        snprintf(err, errlen, "bands: more than %d bands at %.1f Hz", MAX_RUNS, f);
                        return -1;
                    }
                    r[n] = (run){k, prev, INFINITY};
                    open[k] = n++;
                }
            } else if (open[k] >= 0) {
                r[open[k]].hi = gm; /* widened to the point that showed one motion */
                open[k] = -1;
            }
        }
        prev = gm;
    }
    while (n > CG_BAND_SLOTS && merge_nearest(r, &n)) {
    }
    if (n > CG_BAND_SLOTS) {
        snprintf(err, errlen, "bands: %d bands at %.1f Hz, the set holds %d", n, f, CG_BAND_SLOTS);
        return -1;
    }
    /* sorted by lo (insertion: a few) */
    for (int i = 1; i < n; i++) {
        for (int j = i; j > 0 && r[j].lo < r[j - 1].lo; j--) {
            run t = r[j];
            r[j] = r[j - 1];
            r[j - 1] = t;
        }
    }
    for (int i = 0; i < n; i++) {
        int32_t lo = g2_q16(r[i].lo, g2max - 1), hi = isinf(r[i].hi) ? g2max : g2_q16(r[i].hi, g2max);
        out[i] = (codegen_band){r[i].kind, lo, hi > lo ? hi : lo + 1};
    }
    return 0;
}

int bands_compute(const feeder_params *p, const bands_options *o, int32_t gamma2_max_q16, double f_ref_hz,
                  codegen_bands *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (o->n_steps < 1 || o->n_steps > CG_BAND_STEPS || !(o->f_lo_hz >= 10) || !(o->f_hi_hz >= o->f_lo_hz) ||
        !(o->f_hi_hz <= f_ref_hz) || (o->n_steps > 1 && !(o->f_hi_hz > o->f_lo_hz)) || !(o->d_gamma > 0) ||
        !(o->gamma_hi > 1) || o->budget_cycles < 1) {
        snprintf(err, errlen, "bands: a bad option (frequencies 10 Hz..f_ref, 1..%d steps)", CG_BAND_STEPS);
        return -1;
    }
    double step = o->n_steps > 1 ? (o->f_hi_hz - o->f_lo_hz) / (o->n_steps - 1) : 0;
    out->n_steps = (uint32_t)o->n_steps;
    out->f_first_cHz = (int32_t)lround(o->f_lo_hz * 100);
    out->f_step_cHz = (int32_t)lround(step * 100);
    out->restitution_q15 = (int32_t)lround(p->restitution * 32768.0);
    if (out->restitution_q15 > 32767) {
        out->restitution_q15 = 32767;
    }
    for (int k = 0; k < o->n_steps; k++) {
        double f = (out->f_first_cHz + (double)k * out->f_step_cHz) / 100.0;
        if (step_bands(p, o, f, gamma2_max_q16, out->band[k], err, errlen)) {
            return -1;
        }
    }
    return 0;
}
