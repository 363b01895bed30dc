/* The fit against host-sim's plant (host-sim/plant/plant.h) rather than the
 * model's own FRF: the beam advanced tick by tick with a zero-order hold,
 * the voltage commanded in tick k applied over the next period (as the
 * firmware's bridge does, observer.h "Timing"), the accelerometer sampled
 * at each tick just before the step, with noise and 12-bit quantization.
 * A stepped sine at 20 V over the stock image's 0.6..1.4 x 330 Hz,
 * demodulated over whole cycles after a settling time, is what the sweep
 * will measure on host-sim; the fit must find the plant's resonance within
 * 0.5 % and its gain within 2 %, and a delay of about the 1.5 ticks the
 * hold and the late command add. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <complex.h>
#include <math.h>
#include <stdio.h>

#include "firmware/store/config_params.h"
#include "host-sim/plant/plant.h"
#include "model/fit.h"

#define PI 3.14159265358979323846

#define X_DEFAULT(idx, name, unit, lo, hi, dflt) [idx] = (dflt),
static const long cfg_default[CFG_COUNT] = {CFG_PARAMS(X_DEFAULT)};

static const double TICK_HZ = 40000;
static const double SWEEP_V = 20;
static const double SETTLE_S = 0.1; /* > 6 time constants of the least damped plant's first mode */
static const int DWELL_CYCLES = 20;

static feeder_params load_default(void)
{
    feeder_params p;
    char err[512];
    assert_int_equal(feeder_params_load("model/params/chao2007.ini", &p, err, sizeof err), 0);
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

static feeder_params make_plant(double res_hz, double mass, double moment, double damping)
{
    feeder_params p = load_default();
    p.platform_kg *= mass;
    p.moment_factor *= moment;
    p.rayleigh_a_per_s *= damping;
    p.rayleigh_b_s *= damping;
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

/* The stepped sine on the plant: the drive's phase runs on continuously
 * from step to step, as a sweep's would. */
static size_t sweep_plant(const feeder_params *p, fit_point *pts)
{
    plant_options o;
    plant_default_options(&o);
    o.sensor_gain = (double)cfg_default[CFG_SENSOR_GAIN] * 1e-3;
    o.sensor_offset = (double)cfg_default[CFG_SENSOR_OFFSET] * 1e-2;
    o.noise_lsb = 2;
    static plant pl;
    assert_int_equal(plant_init(&pl, p, TICK_HZ, &o), 0);
    double theta = 0, u_cmd = 0;
    size_t n = 0;
    for (int k = 0; k <= 80; k++) {
        double f = 198 + 264.0 * k / 80;
        double dth = 2 * PI * f / TICK_HZ;
        long settle = lround(SETTLE_S * TICK_HZ), dwell = lround(DWELL_CYCLES * TICK_HZ / f);
        double si = 0, co = 0, sum = 0, ss = 0, sc = 0;
        for (long t = 0; t < settle + dwell; t++) {
            /* sample at t_k, before this period's voltage (commanded last tick) */
            double c = plant_adc_motion(&pl);
            if (t >= settle) {
                si += c * sin(theta);
                co += c * cos(theta);
                sum += c;
                ss += sin(theta);
                sc += cos(theta);
            }
            plant_advance(&pl, u_cmd);
            u_cmd = SWEEP_V * sin(theta); /* commanded now, applied over the next period */
            theta = fmod(theta + dth, 2 * PI);
        }
        double mean = sum / (double)dwell;
        si -= mean * ss;
        co -= mean * sc;
        double complex A = (2.0 / (double)dwell) * (si + I * co) / (o.sensor_gain * SWEEP_V);
        double ph = carg(A) * 180 / PI;
        if (ph <= -180) {
            ph += 360;
        }
        pts[n++] = (fit_point){f, cabs(A), ph, SWEEP_V};
    }
    return n;
}

static void fit_on_host_sim_plant(void **state)
{
    (void)state;
    static const struct {
        const char *name;
        double res, mass, moment, damping;
    } plants[] = {
        {"270 Hz, mass +30 %, moment -30 %, damping x2", 270, 1.3, 0.7, 2},
        {"390 Hz, mass -30 %, moment +20 %, damping x0.5", 390, 0.7, 1.2, 0.5},
    };
    feeder_params base = load_default();
    static fit_point pts[FIT_MAX_POINTS];
    for (size_t i = 0; i < sizeof plants / sizeof plants[0]; i++) {
        feeder_params p = make_plant(plants[i].res, plants[i].mass, plants[i].moment, plants[i].damping);
        double res = resonance(&p);
        size_t n = sweep_plant(&p, pts);
        fit_result r;
        char err[512] = "";
        int rc = fit_beam(&base, pts, n, &r, err, sizeof err);
        if (rc) {
            print_error("%s: %s\n", plants[i].name, err);
        }
        assert_int_equal(rc, 0);
        double d_res = r.resonance_hz / res - 1;
        double d250 = gain_at(&r.fitted, 250) / gain_at(&p, 250) - 1;
        double d09 = gain_at(&r.fitted, 0.9 * res) / gain_at(&p, 0.9 * res) - 1;
        printf("  host-sim plant %-48s res %.3f fitted %.3f Hz (%+.3f %%), gain 250 Hz %+.3f %%, 0.9 x res %+.3f %%, "
               "residual %.3f %%, delay %.2f us (%.2f ticks)\n",
               plants[i].name, res, r.resonance_hz, 100 * d_res, 100 * d250, 100 * d09, 100 * r.residual_rms,
               r.delay_s * 1e6, r.delay_s * TICK_HZ);
        assert_true(fabs(d_res) < 0.005);
        assert_true(fabs(d250) < 0.02);
        assert_true(fabs(d09) < 0.02);
        /* the hold (half a period) and the late command (one): 1.5 ticks */
        assert_true(fabs(r.delay_s * TICK_HZ - 1.5) < 0.25);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fit_on_host_sim_plant),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
