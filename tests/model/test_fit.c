/* The model fit (model/fit.h): plants that differ from the default the way
 * real feeders do are swept through a simulated lock-in (12-bit ADC, the
 * default sensor gain, noise), fitted from the default file, and the
 * fitted model must put the resonance within 0.5 % and the gain at the
 * drive frequency within 2 % of the plant's. Sweeps no parameter set
 * explains are refused; malformed files name FILE:LINE. The speed fit
 * reproduces tilt and restitution changes at other operating points. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "firmware/store/config_params.h"
#include "model/feeder.h"
#include "model/fit.h"
#include "model/params.h"

#define PI 3.14159265358979323846
static const char *DEFAULT = "model/params/chao2007.ini";

/* The sensor as the firmware configures it by default: counts per m/s^2
 * from config_params.h's default row, a 12-bit ADC centred on its offset. */
#define X_DEFAULT(idx, name, unit, lo, hi, dflt) [idx] = (dflt),
static const long cfg_default[CFG_COUNT] = {CFG_PARAMS(X_DEFAULT)};
static double sensor_counts_per_m_s2(void)
{
    return (double)cfg_default[CFG_SENSOR_GAIN] * 1e-3;
}
static double sensor_offset_counts(void)
{
    return (double)cfg_default[CFG_SENSOR_OFFSET] * 1e-2;
}

enum { ADC_MAX = 4095 };
static const double SWEEP_V = 20;      /* the sweep's default drive */
static const double NOISE_LSB = 2;     /* sensor + ADC noise, 1 sigma per sample */
static const double SAMPLE_HZ = 40000; /* the tick rate */
static const int DWELL_CYCLES = 20;    /* lock-in integration per point */

static uint64_t rng = 88172645463325252ull;
static double uniform(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
}
static double gauss(void)
{
    return sqrt(-2 * log(uniform())) * cos(2 * PI * uniform());
}

/* The phasor a lock-in measures for a true acceleration A (per volt) at
 * f_hz: samples of offset + gain * a(t) + noise, rounded and clipped to the
 * 12-bit ADC, over whole cycles (m samples per cycle, m = round(fs / f)),
 * demodulated against the drive's sine and cosine. noise: LSB, 1 sigma;
 * delay_s: the sensor chain's delay (the sample lags the drive). */
static double complex lock_in(double complex A, double f_hz, double noise, double delay_s)
{
    int m = (int)lround(SAMPLE_HZ / f_hz);
    int N = m * DWELL_CYCLES;
    double g = sensor_counts_per_m_s2(), off = sensor_offset_counts();
    double si = 0, co = 0, mean = 0;
    double amp = cabs(A) * SWEEP_V, ph = carg(A) - 2 * PI * f_hz * delay_s;
    static double c[40000];
    for (int k = 0; k < N; k++) {
        double th = 2 * PI * k / m;
        double v = off + g * amp * sin(th + ph) + noise * gauss();
        v = fmin(ADC_MAX, fmax(0, round(v)));
        c[k] = v;
        mean += v;
    }
    mean /= N;
    for (int k = 0; k < N; k++) {
        double th = 2 * PI * k / m;
        si += (c[k] - mean) * sin(th);
        co += (c[k] - mean) * cos(th);
    }
    /* a = X sin th + Y cos th = |.| sin(th + phi): phasor X + jY */
    return (2.0 / N) * (si + I * co) / (g * SWEEP_V);
}

static feeder_params load_default(void)
{
    feeder_params p;
    char err[512];
    assert_int_equal(feeder_params_load(DEFAULT, &p, err, sizeof err), 0);
    return p;
}

static double resonance(const feeder_params *p)
{
    beam_model b;
    assert_int_equal(beam_build(p, 0, &b), 0);
    return beam_resonance_hz(&b);
}

static double gain_at(const feeder_params *p, double f)
{
    beam_model b;
    assert_int_equal(beam_build(p, 0, &b), 0);
    return cabs(fit_accel_frf(&b, f));
}

/* A plant: platform mass, moment and damping scaled, then the leaf spring
 * set (bisection) so that the first resonance is at res_hz. */
static feeder_params make_plant(double res_hz, double mass_factor, double moment_factor, double damping_factor)
{
    feeder_params p = load_default();
    p.platform_kg *= mass_factor;
    p.moment_factor *= moment_factor;
    p.rayleigh_a_per_s *= damping_factor;
    p.rayleigh_b_s *= damping_factor;
    double base = p.leaf_stiffness_factor, lo = log(0.05), hi = log(20);
    for (int k = 0; k < 60; k++) {
        double mid = 0.5 * (lo + hi);
        p.leaf_stiffness_factor = base * exp(mid);
        if (resonance(&p) < res_hz) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    p.leaf_stiffness_factor = base * exp(0.5 * (lo + hi));
    return p;
}

/* Sweep np points evenly over [f0, f1]; phase wrapped into (-180, 180].
 * noise < 0: the exact FRF (no lock-in). */
static size_t sweep_range(const feeder_params *plant, double f0, double f1, int np, double noise, double delay_s,
                          fit_point *pts)
{
    beam_model b;
    assert_int_equal(beam_build(plant, 0, &b), 0);
    size_t n = 0;
    for (int k = 0; k < np; k++) {
        double f = f0 + (f1 - f0) * k / (np - 1);
        double complex A = noise < 0 ? fit_accel_frf(&b, f) : lock_in(fit_accel_frf(&b, f), f, noise, delay_s);
        double ph = carg(A) * 180 / PI;
        if (ph <= -180) {
            ph += 360;
        }
        pts[n++] = (fit_point){f, cabs(A), ph, SWEEP_V};
    }
    return n;
}

/* 0.6..1.4 x res in 1 % steps. */
static size_t sweep(const feeder_params *plant, double res, double noise, double delay_s, fit_point *pts)
{
    return sweep_range(plant, 0.6 * res, 1.4 * res, 81, noise, delay_s, pts);
}

/* ---- the fit on plants ---- */
typedef struct {
    const char *name;
    double res_hz, mass, moment, damping;
    double delay_s; /* of the sensor chain */
} plant_spec;

static const plant_spec PLANTS[] = {
    {"260 Hz heavy (+30 % mass), moment -30 %, damping x2", 260, 1.3, 0.7, 2.0, 50e-6},
    {"280 Hz soft spring, heavier +15 %, moment -15 %, damping x1", 280, 1.15, 0.85, 1.0, 25e-6},
    {"330 Hz nominal, moment +30 %, damping x0.5", 330, 1.0, 1.3, 0.5, 0},
    {"360 Hz light (-20 % mass), moment +10 %, damping x1.5", 360, 0.8, 1.1, 1.5, 75e-6},
    {"400 Hz stiff, light (-30 % mass), moment -30 %, damping x0.5", 400, 0.7, 0.7, 0.5, 50e-6},
};

static void fit_plants(void **state)
{
    (void)state;
    feeder_params base = load_default();
    static fit_point pts[FIT_MAX_POINTS];
    printf("  %-62s %9s %9s %7s %7s %7s %7s %7s %5s\n", "plant", "res_Hz", "fit_Hz", "d_res%", "d250%", "d0.9R%",
           "resid%", "tau_us", "iter");
    for (size_t i = 0; i < sizeof PLANTS / sizeof PLANTS[0]; i++) {
        const plant_spec *s = &PLANTS[i];
        feeder_params plant = make_plant(s->res_hz, s->mass, s->moment, s->damping);
        double res = resonance(&plant);
        assert_true(fabs(res / s->res_hz - 1) < 1e-6);
        size_t n = sweep(&plant, res, NOISE_LSB, s->delay_s, pts);
        fit_result r;
        char err[512] = "";
        int rc = fit_beam(&base, pts, n, &r, err, sizeof err);
        if (rc) {
            print_error("%s: %s\n", s->name, err);
        }
        assert_int_equal(rc, 0);
        double d_res = r.resonance_hz / res - 1;
        double d250 = gain_at(&r.fitted, 250) / gain_at(&plant, 250) - 1;
        double d09 = gain_at(&r.fitted, 0.9 * res) / gain_at(&plant, 0.9 * res) - 1;
        printf("  %-62s %9.3f %9.3f %+7.3f %+7.3f %+7.3f %7.3f %7.2f %5d %s\n", s->name, res, r.resonance_hz,
               100 * d_res, 100 * d250, 100 * d09, 100 * r.residual_rms, r.delay_s * 1e6, r.iterations, r.start);
        printf("    factors: stiffness %.5g +- %.2g, moment %.5g +- %.2g, damping %.5g +- %.2g (of BASE)\n",
               r.stiffness_factor, r.sigma_stiffness, r.moment_factor, r.sigma_moment, r.damping_factor,
               r.sigma_damping);
        assert_true(fabs(d_res) < 0.005);
        assert_true(fabs(d250) < 0.02);
        assert_true(fabs(d09) < 0.02);
        assert_true(r.residual_rms < 0.03);
        assert_true(r.sigma_stiffness > 0 && r.sigma_moment > 0 && r.sigma_damping > 0);
        /* the sensor's delay found, within 2 us: the mass changes move the
         * higher modes, which the fit has no parameter for, and a little of
         * that goes into the delay */
        assert_true(fabs(r.delay_s - s->delay_s) < 2e-6);
    }
}

/* What a stock image sweeps: 0.6..1.4 x its own 330 Hz (198..462 Hz in
 * 3.3 Hz steps), whatever the feeder: the 260 Hz plant sits at 0.79 of the
 * range's ratio, the 400 Hz plant at 1.21 (its upper skirt is short). */
static void fit_stock_range(void **state)
{
    (void)state;
    feeder_params base = load_default();
    static fit_point pts[FIT_MAX_POINTS];
    for (size_t i = 0; i < sizeof PLANTS / sizeof PLANTS[0]; i++) {
        const plant_spec *s = &PLANTS[i];
        feeder_params plant = make_plant(s->res_hz, s->mass, s->moment, s->damping);
        double res = resonance(&plant);
        size_t n = sweep_range(&plant, 198, 462, 81, NOISE_LSB, s->delay_s, pts);
        fit_result r;
        char err[512] = "";
        int rc = fit_beam(&base, pts, n, &r, err, sizeof err);
        if (rc) {
            print_error("%s: %s\n", s->name, err);
        }
        assert_int_equal(rc, 0);
        double d_res = r.resonance_hz / res - 1;
        double d250 = gain_at(&r.fitted, 250) / gain_at(&plant, 250) - 1;
        double d09 = gain_at(&r.fitted, 0.9 * res) / gain_at(&plant, 0.9 * res) - 1;
        printf("  198..462 Hz: %-62s res %+7.3f %%, 250 Hz %+7.3f %%, 0.9 x res %+7.3f %%, residual %.3f %%\n", s->name,
               100 * d_res, 100 * d250, 100 * d09, 100 * r.residual_rms);
        assert_true(fabs(d_res) < 0.005);
        assert_true(fabs(d250) < 0.02);
        assert_true(fabs(d09) < 0.02);
    }
}

/* A noise-free sweep of BASE itself: every factor 1, no residual; the
 * fitted file reads back to the same model. */
static void fit_exact(void **state)
{
    (void)state;
    feeder_params base = load_default();
    static fit_point pts[FIT_MAX_POINTS];
    size_t n = sweep(&base, resonance(&base), -1, 0, pts);
    fit_result r;
    char err[512];
    assert_int_equal(fit_beam(&base, pts, n, &r, err, sizeof err), 0);
    assert_true(fabs(r.stiffness_factor - 1) < 1e-6);
    assert_true(fabs(r.moment_factor - 1) < 1e-6);
    assert_true(fabs(r.damping_factor - 1) < 1e-6);
    assert_true(r.residual_rms < 1e-6);
    assert_true(fabs(r.resonance_hz - 330) < 1e-3);
    assert_true(fabs(r.delay_s) < 1e-9);
}

/* The same plant swept 8 times with fresh noise (8 LSB, so that it
 * dominates the quantisation): the spread of the fitted moment factor is of
 * the size of the 1-sigma the fit reports (within a factor 3 either way). */
static void fit_statistics_are_honest(void **state)
{
    (void)state;
    feeder_params base = load_default();
    feeder_params plant = make_plant(300, 1.1, 0.9, 1.2);
    double res = resonance(&plant);
    static fit_point pts[FIT_MAX_POINTS];
    enum { RUNS = 8 };
    double v[RUNS], sig = 0, mean = 0, var = 0;
    for (int k = 0; k < RUNS; k++) {
        size_t n = sweep(&plant, res, 8 * NOISE_LSB, 25e-6, pts);
        fit_result r;
        char err[512];
        assert_int_equal(fit_beam(&base, pts, n, &r, err, sizeof err), 0);
        v[k] = r.moment_factor;
        sig += r.sigma_moment / RUNS;
        mean += v[k] / RUNS;
    }
    for (int k = 0; k < RUNS; k++) {
        var += (v[k] - mean) * (v[k] - mean) / (RUNS - 1);
    }
    printf("  moment factor over %d sweeps (8 LSB noise): spread %.3g, reported sigma %.3g\n", RUNS, sqrt(var), sig);
    assert_true(sqrt(var) < 3 * sig && sqrt(var) > sig / 3);
}

/* ---- refusals ---- */
static int fit_refused(const fit_point *pts, size_t n, const char *reason)
{
    feeder_params base = load_default();
    fit_result r;
    memset(&r, 0x5a, sizeof r);
    char err[512] = "";
    int rc = fit_beam(&base, pts, n, &r, err, sizeof err);
    if (rc == 0 || !strstr(err, reason)) {
        print_error("expected a refusal with '%s', got rc %d '%s'\n", reason, rc, err);
        return 0;
    }
    /* nothing written */
    unsigned char *b = (unsigned char *)&r;
    for (size_t k = 0; k < sizeof r; k++) {
        if (b[k] != 0x5a) {
            return 0;
        }
    }
    return 1;
}

static void refuses_bad_sweeps(void **state)
{
    (void)state;
    feeder_params plant = make_plant(300, 1, 1, 1);
    double res = resonance(&plant);
    static fit_point pts[FIT_MAX_POINTS], bad[FIT_MAX_POINTS];
    size_t n = sweep(&plant, res, NOISE_LSB, 25e-6, pts);

    /* too few points */
    assert_true(fit_refused(pts + 35, FIT_MIN_POINTS - 1, "at least"));
    /* flat: only the far low end (0.6..0.7 x), no peak */
    memcpy(bad, pts, sizeof pts[0] * n);
    for (size_t k = 0; k < n; k++) {
        bad[k].gain_m_s2_per_V = 1.0 + 0.05 * sin((double)k);
    }
    assert_true(fit_refused(bad, n, "flat response"));
    /* the peak at an end point: the sweep stops below the resonance */
    assert_true(fit_refused(pts, 36, "no peak inside"));
    /* the phase does not turn: gain of a resonance, constant phase */
    memcpy(bad, pts, sizeof pts[0] * n);
    for (size_t k = 0; k < n; k++) {
        bad[k].phase_deg = 90;
    }
    assert_true(fit_refused(bad, n, "does not turn"));
    /* the phase inverted (a sensor mounted upside down, or the other
     * convention): -90 at the peak */
    memcpy(bad, pts, sizeof pts[0] * n);
    for (size_t k = 0; k < n; k++) {
        bad[k].phase_deg = bad[k].phase_deg > 0 ? bad[k].phase_deg - 180 : bad[k].phase_deg + 180;
    }
    assert_true(fit_refused(bad, n, "does not turn"));
    /* noisy: 25 % multiplicative noise on every point, peak kept */
    memcpy(bad, pts, sizeof pts[0] * n);
    for (size_t k = 0; k < n; k++) {
        bad[k].gain_m_s2_per_V *= 1 + 0.25 * gauss();
        if (bad[k].gain_m_s2_per_V <= 0) {
            bad[k].gain_m_s2_per_V = 1e-3;
        }
        bad[k].phase_deg += 15 * gauss();
        if (bad[k].phase_deg > 180) {
            bad[k].phase_deg -= 360;
        }
        if (bad[k].phase_deg <= -180) {
            bad[k].phase_deg += 360;
        }
    }
    bad[40] = pts[40]; /* the peak region stays recognisable */
    bad[40].gain_m_s2_per_V *= 3;
    assert_true(fit_refused(bad, n, "residual"));
    /* a platform three times as heavy (a 200 Hz feeder): no leaf-spring
     * stiffness within the factors puts BASE's resonance there, and the
     * solver stops in a poor minimum; the refusal names that, not the
     * sweep's noise (it said "residual 93 %: too noisy") */
    {
        feeder_params heavy = make_plant(200, 2.9, 1, 1);
        static fit_point hp[FIT_MAX_POINTS];
        size_t hn = sweep(&heavy, resonance(&heavy), NOISE_LSB, 25e-6, hp);
        assert_true(fit_refused(hp, hn, "leaf-spring stiffness factor in 0.1..10"));
        char herr[512];
        feeder_params hbase = load_default();
        fit_result hr;
        assert_int_equal(fit_beam(&hbase, hp, hn, &hr, herr, sizeof herr), -1);
        assert_null(strstr(herr, "too noisy"));
        printf("  a 200 Hz feeder (platform x2.9): %s\n", herr);
    }
    /* absurd: a feeder with 30 x the moment per volt */
    memcpy(bad, pts, sizeof pts[0] * n);
    for (size_t k = 0; k < n; k++) {
        bad[k].gain_m_s2_per_V *= 30;
    }
    assert_true(fit_refused(bad, n, "moment per volt factor"));
    /* absurd: a phase lag of 2 ms worth (not a sensor's), keeping the
     * +90 deg at the peak (the lag wraps by whole turns there) */
    memcpy(bad, pts, sizeof pts[0] * n);
    for (size_t k = 0; k < n; k++) {
        double lag = 360 * (bad[k].f_hz - bad[40].f_hz) * 2e-3;
        double ph = fmod(bad[k].phase_deg - lag, 360);
        if (ph > 180) {
            ph -= 360;
        }
        if (ph <= -180) {
            ph += 360;
        }
        bad[k].phase_deg = ph;
    }
    char err[512];
    feeder_params base = load_default();
    fit_result r;
    assert_int_equal(fit_beam(&base, bad, n, &r, err, sizeof err), -1);
    printf("  2 ms of phase lag: %s\n", err);
}

/* ---- the file ---- */
static const char *tmp_file(const char *text)
{
    static char path[64];
    strcpy(path, "/tmp/feeder-sweep-XXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
    return path;
}

static void load_case(const char *text, const char *expect)
{
    static fit_point pts[16];
    pts[0].f_hz = 12345;
    size_t n = 99;
    char err[512] = "";
    const char *path = tmp_file(text);
    int rc = fit_sweep_load(path, pts, 16, &n, err, sizeof err);
    unlink(path);
    if (!expect) {
        assert_int_equal(rc, 0);
        return;
    }
    if (rc == 0 || !strstr(err, expect) || !strstr(err, path)) {
        fail_msg("'%s': expected '%s', got rc %d '%s'", text, expect, rc, err);
    }
    assert_int_equal(n, 0);
}

static void sweep_file(void **state)
{
    (void)state;
    const char *H = "freq_hz,gain_m_s2_per_V,phase_deg\n";
    char buf[512];
    load_case("freq_hz,gain_m_s2_per_V,phase_deg\n200,0.1,170\n210,0.2,160\n", NULL);
    load_case("# a comment\nfreq_hz,gain_m_s2_per_V,phase_deg,voltage_V\n200,0.1,170,20\n", NULL);
    load_case("", "empty file");
    load_case("freq,gain,phase\n200,0.1,170\n", ":1: expected the header");
    snprintf(buf, sizeof buf, "%s200,0.1,170\n210,abc,160\n", H);
    load_case(buf, ":3: gain: 'abc' is not a number");
    snprintf(buf, sizeof buf, "%s200,0.1,170\n210,0.2\n", H);
    load_case(buf, ":3: expected 3 columns, got 2");
    snprintf(buf, sizeof buf, "%s200,0.1,170,20\n", H);
    load_case(buf, ":2: more than 3 columns");
    snprintf(buf, sizeof buf, "%s200,0.1,170\n200,0.2,160\n", H);
    load_case(buf, ":3: frequencies must increase");
    snprintf(buf, sizeof buf, "%s200,-0.1,170\n", H);
    load_case(buf, ":2: gain must be > 0");
    snprintf(buf, sizeof buf, "%s200,0.1,-180\n", H);
    load_case(buf, ":2: phase must be in");
    snprintf(buf, sizeof buf, "%s200,0.1,nan\n", H);
    load_case(buf, ":2: phase: 'nan' is not a number");
    snprintf(buf, sizeof buf, "%s200,0.1,170\n\n", H);
    load_case(buf, ":3: frequency: '' is not a number");
    snprintf(buf, sizeof buf, "%s200,0.1,170 \n", H);
    load_case(buf, ":2: phase: '170 ' is not a number");
}

/* Broken files (bytes flipped, truncated, lines cut) never crash the
 * reader: each is loaded whole or refused with FILE:LINE, nothing half. */
static void sweep_file_mutations(void **state)
{
    (void)state;
    feeder_params plant = make_plant(300, 1, 1, 1);
    static fit_point pts[FIT_MAX_POINTS], got[100];
    size_t n = sweep(&plant, 300, -1, 0, pts);
    static char good[16384];
    size_t len = (size_t)snprintf(good, sizeof good, "freq_hz,gain_m_s2_per_V,phase_deg\n");
    for (size_t k = 0; k < n; k++) {
        len += (size_t)snprintf(good + len, sizeof good - len, "%.6f,%.9g,%.6f\n", pts[k].f_hz, pts[k].gain_m_s2_per_V,
                                pts[k].phase_deg);
    }
    static const char junk[] = ",.-+e\n\r#x0 9\xff";
    int loaded = 0, refused = 0;
    for (int t = 0; t < 300; t++) {
        static char buf[16384];
        memcpy(buf, good, len + 1);
        size_t l = len;
        int edits = 1 + t % 4;
        for (int e = 0; e < edits; e++) {
            size_t at = (size_t)(uniform() * (double)l);
            if (t % 5 == 4) {
                l = at; /* truncated */
            } else {
                buf[at] = junk[(size_t)(uniform() * (sizeof junk - 1))];
            }
        }
        buf[l] = '\0';
        const char *path = tmp_file(buf);
        size_t m = 12345;
        char err[512] = "";
        int rc = fit_sweep_load(path, got, 100, &m, err, sizeof err);
        if (rc == 0) {
            loaded++;
            assert_true(m <= 100);
            for (size_t k = 0; k < m; k++) {
                assert_true(got[k].f_hz > 0 && got[k].gain_m_s2_per_V > 0);
                assert_true(got[k].phase_deg > -180 && got[k].phase_deg <= 180);
                if (k) {
                    assert_true(got[k].f_hz > got[k - 1].f_hz);
                }
            }
        } else {
            refused++;
            assert_int_equal(rc, -1);
            assert_int_equal(m, 0);
            assert_non_null(strstr(err, path));
        }
        unlink(path);
    }
    printf("  300 broken files: %d loaded (still valid), %d refused\n", loaded, refused);
    assert_true(refused > 150);
}

/* ---- the speed fit ---- */
static double speed_mm_s(const feeder_params *p, double V, double f)
{
    beam_model b;
    assert_int_equal(beam_build(p, 0, &b), 0);
    feeder_operating_point op;
    feeder_operating_point_at(p, &b, V, f, &op);
    return op.part.speed * 1e3;
}

typedef struct {
    const char *name;
    double restitution, tilt_deg; /* 0: default */
    double cal[2], check[2][2];   /* calibration point, two checks (V, Hz) */
} speed_plant;

/* Calibration points in the period-1 band of each plant (the part rests
 * once per cycle), as the paper times its 34 mm; checks at other voltages
 * and frequencies that move the part. */
static const speed_plant SPEED_PLANTS[] = {
    {"restitution 0.1", 0.1, 0, {150, 250}, {{180, 240}, {170, 245}}},
    {"restitution 0.6", 0.6, 0, {150, 250}, {{180, 240}, {190, 250}}},
    {"tilt 18 deg", 0, 18, {150, 250}, {{180, 240}, {160, 250}}},
    {"tilt 12 deg", 0, 12, {200, 250}, {{190, 250}, {230, 250}}},
};

static void fit_speed_plants(void **state)
{
    (void)state;
    feeder_params base = load_default();
    for (size_t i = 0; i < sizeof SPEED_PLANTS / sizeof SPEED_PLANTS[0]; i++) {
        const speed_plant *s = &SPEED_PLANTS[i];
        feeder_params plant = base;
        if (s->restitution > 0) {
            plant.restitution = s->restitution;
        }
        if (s->tilt_deg > 0) {
            plant.alpha_rad = s->tilt_deg * PI / 180;
        }
        double S = speed_mm_s(&plant, s->cal[0], s->cal[1]);
        feeder_params fitted;
        double x;
        char err[512] = "";
        int rc = fit_speed(&base, FIT_SPEED_TILT, s->cal[0], s->cal[1], S * 1e-3, &fitted, &x, err, sizeof err);
        if (rc) {
            print_error("%s: %s\n", s->name, err);
        }
        assert_int_equal(rc, 0);
        assert_true(fabs(speed_mm_s(&fitted, s->cal[0], s->cal[1]) / S - 1) < 1e-3);
        printf("  %-16s timed %.3f mm/s at %g V %g Hz -> effective tilt %.3f deg;", s->name, S, s->cal[0], s->cal[1],
               x);
        for (int k = 0; k < 2; k++) {
            double t = speed_mm_s(&plant, s->check[k][0], s->check[k][1]);
            double m = speed_mm_s(&fitted, s->check[k][0], s->check[k][1]);
            double e0 = speed_mm_s(&base, s->check[k][0], s->check[k][1]);
            printf(" %g V %g Hz: %.3f vs %.3f mm/s (%+.2f %%; uncalibrated %+.1f %%)", s->check[k][0], s->check[k][1],
                   m, t, 100 * (m / t - 1), 100 * (e0 / t - 1));
            assert_true(t > 1);
            assert_true(fabs(m / t - 1) < 0.05);
        }
        printf("\n");
        if (s->tilt_deg > 0) {
            assert_true(fabs(x - s->tilt_deg) < 0.05);
        }
    }
    /* the restitution, for a restitution plant, is exact */
    feeder_params plant = base, fitted;
    plant.restitution = 0.6;
    double x;
    char err[512];
    assert_int_equal(fit_speed(&base, FIT_SPEED_RESTITUTION, 150, 250, speed_mm_s(&plant, 150, 250) * 1e-3, &fitted, &x,
                               err, sizeof err),
                     0);
    assert_true(fabs(x - 0.6) < 1e-4);
}

/* Why the tilt (fit.h): the two other candidates on the same plants. The
 * restitution can not reach the 18 deg plant's speed at all; a factor on
 * g cot(alpha) (k = timed / model speed at the timed point) misses it by
 * more than 5 % at a check point, as it does the 12 deg plant. Figures
 * printed for docs/model.md. */
static void speed_parameter_choice(void **state)
{
    (void)state;
    feeder_params base = load_default();
    for (size_t i = 0; i < sizeof SPEED_PLANTS / sizeof SPEED_PLANTS[0]; i++) {
        const speed_plant *s = &SPEED_PLANTS[i];
        feeder_params plant = base, fitted;
        if (s->restitution > 0) {
            plant.restitution = s->restitution;
        }
        if (s->tilt_deg > 0) {
            plant.alpha_rad = s->tilt_deg * PI / 180;
        }
        double S = speed_mm_s(&plant, s->cal[0], s->cal[1]);
        double k = S / speed_mm_s(&base, s->cal[0], s->cal[1]), x;
        char err[512] = "";
        int rc = fit_speed(&base, FIT_SPEED_RESTITUTION, s->cal[0], s->cal[1], S * 1e-3, &fitted, &x, err, sizeof err);
        printf("  %-16s restitution: %s;", s->name, rc ? "out of reach" : "fits");
        double worst_k = 0, worst_e = 0;
        for (int j = 0; j < 2; j++) {
            double t = speed_mm_s(&plant, s->check[j][0], s->check[j][1]);
            double dk = k * speed_mm_s(&base, s->check[j][0], s->check[j][1]) / t - 1;
            worst_k = fmax(worst_k, fabs(dk));
            if (!rc) {
                worst_e = fmax(worst_e, fabs(speed_mm_s(&fitted, s->check[j][0], s->check[j][1]) / t - 1));
            }
        }
        if (!rc) {
            printf(" worst check %.2f %%;", 100 * worst_e);
        }
        printf(" factor on g cot(alpha) %.4f: worst check %.2f %%\n", k, 100 * worst_k);
        if (s->tilt_deg > 17) {
            assert_int_equal(rc, -1);
            assert_true(worst_k > 0.05);
        }
        if (s->tilt_deg > 0 && s->tilt_deg < 13) {
            assert_true(worst_k > 0.05);
        }
    }
}

static void fit_speed_refusals(void **state)
{
    (void)state;
    feeder_params base = load_default(), out;
    memset(&out, 0x5a, sizeof out);
    double x = 7;
    char err[512] = "";
    /* 20 V: the part never leaves the platform for any tilt in range */
    assert_int_equal(fit_speed(&base, FIT_SPEED_TILT, 20, 250, 5e-3, &out, &x, err, sizeof err), -1);
    assert_non_null(strstr(err, "does not move"));
    /* a speed no tilt explains */
    assert_int_equal(fit_speed(&base, FIT_SPEED_TILT, 150, 250, 5.0, &out, &x, err, sizeof err), -1);
    assert_non_null(strstr(err, "out of reach"));
    assert_int_equal(fit_speed(&base, FIT_SPEED_RESTITUTION, 150, 250, 15e-3, &out, &x, err, sizeof err), -1);
    assert_non_null(strstr(err, "out of reach"));
    assert_int_equal(fit_speed(&base, FIT_SPEED_TILT, 150, 250, -1e-3, &out, &x, err, sizeof err), -1);
    unsigned char *b = (unsigned char *)&out;
    for (size_t k = 0; k < sizeof out; k++) {
        assert_int_equal(b[k], 0x5a);
    }
    assert_true(x == 7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sweep_file),
        cmocka_unit_test(sweep_file_mutations),
        cmocka_unit_test(fit_exact),
        cmocka_unit_test(fit_plants),
        cmocka_unit_test(fit_stock_range),
        cmocka_unit_test(fit_statistics_are_honest),
        cmocka_unit_test(refuses_bad_sweeps),
        cmocka_unit_test(fit_speed_plants),
        cmocka_unit_test(speed_parameter_choice),
        cmocka_unit_test(fit_speed_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
