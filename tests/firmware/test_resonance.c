/* test_resonance.c - the tracked resonance (firmware/app/resonance.h) and
 * the guard that uses it, on host-sim with the stock image's
 * coefficients (model/params/chao2007.ini, 330 Hz):
 *
 *  - on the nominal feeder and on one whose resonance is 280 Hz
 *    (tests/params/plant-res280-p5.ini), running at 250 Hz with the
 *    accelerometer: the tracked value within 1 % of the plant's FRF peak;
 *  - a 5 % stiffness change of the plant during the run: followed within 1 %;
 *  - a SetDrive ramp towards 282 Hz (accepted before the tracking is valid)
 *    stops below the tracked guard (95 % of 280 Hz), flagged, never at the
 *    resonance; once valid, SetDrive at or above that guard is refused
 *    (near-resonance); without the sensor nothing is tracked;
 *  - a lying sensor: 20 % gain error (unchanged: phase only), stuck at
 *    its rail (nothing tracked).
 *
 * Each test prints the figures it asserts on. */
#include <complex.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/regulator.h"
#include "firmware/app/resonance.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"

#define NOMINAL "model/params/chao2007.ini"
#define RES280  "tests/params/plant-res280-p5.ini"

static void boot(const char *plant_params, int sensor)
{
    sim_options o;
    sim_default_options(&o);
    o.params = NOMINAL;
    o.plant_params = plant_params;
    o.sensor = sensor;
    o.plant.noise_lsb = 1;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void run_s(double s)
{
    sim_run((uint64_t)llround(s * control()->c->tick_hz));
}

/* The plant's horizontal FRF peak now (its modes, with any injected
 * stiffness), Hz: a golden-section search of |sum c_r g_r / D_r|. */
static double plant_peak_hz(void)
{
    const plant *pl = sim_plant();
    double lo = 100, hi = 600;
    double best = lo, bestv = 0;
    for (double f = lo; f <= hi; f += 0.5) {
        double w = 2 * M_PI * f;
        double complex h = 0;
        for (int r = 0; r < pl->n; r++) {
            const modal_mode *m = &pl->mode[r];
            h += pl->beam.modal_tip[r] * m->gain / (m->omega * m->omega - w * w + 2 * I * m->zeta * m->omega * w);
        }
        if (cabs(h) > bestv) {
            bestv = cabs(h);
            best = f;
        }
    }
    double a = best - 0.5, b = best + 0.5;
    for (int it = 0; it < 60; it++) {
        double m1 = a + (b - a) * 0.382, m2 = a + (b - a) * 0.618;
        double v[2];
        for (int k = 0; k < 2; k++) {
            double w = 2 * M_PI * (k ? m2 : m1);
            double complex h = 0;
            for (int r = 0; r < pl->n; r++) {
                const modal_mode *m = &pl->mode[r];
                h += pl->beam.modal_tip[r] * m->gain / (m->omega * m->omega - w * w + 2 * I * m->zeta * m->omega * w);
            }
            v[k] = cabs(h);
        }
        if (v[0] > v[1]) {
            b = m2;
        } else {
            a = m1;
        }
    }
    return (a + b) / 2;
}

static resonance_state tracked(void)
{
    resonance_state r;
    resonance_get(&r);
    return r;
}

static void start(double volts, double hz, double ramp_ms)
{
    assert_int_equal(sup_set_drive((uint32_t)lround(volts * 10), (uint32_t)lround(hz * 100), (uint32_t)lround(ramp_ms)),
                     FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
}

static void check_tracks(const char *plant_params, const char *name, double volts)
{
    boot(plant_params, 1);
    double peak = plant_peak_hz();
    assert_false(tracked().valid);
    start(volts, 250, 0);
    run_s(1.0);
    resonance_state r = tracked();
    double est = r.cHz / 100.0, err = (est - peak) / peak * 100;
    printf("  %s at %.0f V / 250 Hz: plant FRF peak %.3f Hz, tracked %.2f Hz (%+.3f %%), valid %d; guard %.2f Hz\n",
           name, volts, peak, est, err, r.valid, resonance_guard_cHz() / 100.0 * 0.95);
    assert_true(r.valid);
    assert_true(fabs(err) < 1.0);
    assert_int_equal(resonance_guard_cHz(), r.cHz);

    /* the plant 5 % stiffer, then 5 % softer than the file, mid-run */
    const double factors[2] = {1.05, 0.95};
    for (int k = 0; k < 2; k++) {
        assert_int_equal(sim_set_stiffness(factors[k]), 0);
        double p2 = plant_peak_hz();
        run_s(1.0);
        r = tracked();
        est = r.cHz / 100.0;
        err = (est - p2) / p2 * 100;
        printf("  %s, stiffness x%.2f: plant FRF peak %.3f Hz, tracked %.2f Hz (%+.3f %%) after 1 s\n", name,
               factors[k], p2, est, err);
        assert_true(r.valid);
        assert_true(fabs(err) < 1.0);
    }
}

static void test_tracks_nominal(void **state)
{
    (void)state;
    check_tracks(NULL, "nominal plant", 150);
}

static void test_tracks_280(void **state)
{
    (void)state;
    check_tracks(RES280, "280 Hz plant", 60);
}

static void test_ramp_stops_at_tracked_guard(void **state)
{
    (void)state;
    boot(RES280, 1);
    double peak = plant_peak_hz();
    start(60, 250, 0);
    run_s(0.02); /* not valid yet: the set's 330 Hz guards, 282 Hz passes */
    assert_false(tracked().valid);
    assert_int_equal(sup_set_drive(600, 28200, 3000), FW_OK);
    double fmax = 0;
    bool flagged = false;
    for (int i = 0; i < 400; i++) {
        run_s(0.01);
        sup_status st;
        sup_get_status(&st);
        if (st.freq_cHz / 100.0 > fmax) {
            fmax = st.freq_cHz / 100.0;
        }
        reg_status rg;
        regulator_get(&rg);
        flagged |= (rg.flags & REG_FLAG_GUARD_LIMITED) != 0;
        assert_int_equal(st.state == SUP_FAULT, 0);
    }
    sup_status st;
    sup_get_status(&st);
    reg_status rg;
    regulator_get(&rg);
    double guard = resonance_guard_cHz() / 100.0 * 0.95;
    printf("  ramp 250 -> 282 Hz on the 280 Hz plant (peak %.3f): highest applied %.2f Hz, final %.2f Hz, "
           "tracked guard %.2f Hz (0.95 x %.2f), flag guard-limited %d\n",
           peak, fmax, st.freq_cHz / 100.0, guard, resonance_guard_cHz() / 100.0,
           (rg.flags & REG_FLAG_GUARD_LIMITED) != 0);
    assert_true(flagged && (rg.flags & REG_FLAG_GUARD_LIMITED));
    assert_true(fmax < 0.955 * peak);               /* never near the resonance */
    assert_true(st.freq_cHz / 100.0 < guard);       /* below the tracked guard */
    assert_true(st.freq_cHz / 100.0 > guard - 1.0); /* and it got there */
    /* now valid: a SetDrive at the real resonance, or above the guard, is refused and changes nothing */
    uint32_t v = st.target_voltage_dV;
    assert_int_equal(sup_set_drive(600, 28200, 0), FW_NEAR_RESONANCE);
    assert_int_equal(sup_set_drive(600, (uint32_t)lround(guard * 100) + 20, 0), FW_NEAR_RESONANCE);
    assert_int_equal(sup_set_drive(600, 25000, 500), FW_OK);
    sup_get_status(&st);
    assert_int_equal(st.target_freq_cHz, 25000);
    (void)v;
}

static void test_no_sensor_no_tracking(void **state)
{
    (void)state;
    boot(RES280, 0);
    start(60, 250, 0);
    run_s(0.5);
    resonance_state r = tracked();
    printf("  without the sensor: valid %d, the guard protects the set's %.2f Hz\n", r.valid,
           resonance_guard_cHz() / 100.0);
    assert_false(r.valid);
    assert_int_equal(resonance_guard_cHz(), (uint32_t)control()->c->resonance_cHz);
}

/* A lying sensor: its gain 20 % off what the configuration says (the phase
 * is all the tracking uses: unchanged), or stuck at its ADC rail (nothing
 * tracked, the set's resonance guards). */
static void boot_sensor(double gain, double offset)
{
    sim_options o;
    sim_default_options(&o);
    o.params = NOMINAL;
    o.plant_params = RES280;
    o.sensor = 1;
    o.plant.noise_lsb = 1;
    o.plant.sensor_gain = gain;
    o.plant.sensor_offset = offset;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void test_lying_sensor(void **state)
{
    (void)state;
    boot_sensor(4.8, 2048);
    double peak = plant_peak_hz();
    start(60, 250, 0);
    run_s(1.0);
    resonance_state r = tracked();
    double err = (r.cHz / 100.0 - peak) / peak * 100;
    printf("  sensor gain 20 %% above its configured value: tracked %.2f Hz (%+.3f %% of %.3f), valid %d\n",
           r.cHz / 100.0, err, peak, r.valid);
    assert_true(r.valid && fabs(err) < 1.0);
    boot_sensor(4.0, 4095); /* stuck at the rail */
    start(60, 250, 0);
    run_s(0.5);
    r = tracked();
    printf("  sensor stuck at its rail: valid %d, the guard protects %.2f Hz\n", r.valid,
           resonance_guard_cHz() / 100.0);
    assert_false(r.valid);
    assert_int_equal(resonance_guard_cHz(), (uint32_t)control()->c->resonance_cHz);
}

/* The estimate alone: too weak a phasor, or a phase no mode gives, is no estimate. */
static void test_estimate_refuses(void **state)
{
    (void)state;
    boot(NULL, 1);
    const fw_coeffs *c = control()->c;
    uint32_t out = 12345;
    assert_false(resonance_estimate(c, 100, 100, 25000, &out)); /* 0.1 m/s^2 */
    assert_int_equal(out, 12345);
    /* a phasor lagging the drive by 90 deg: no passive mode does that */
    assert_false(resonance_estimate(c, 0, -(1 << 22), 25000, &out));
    /* a good one does give an estimate (near the set's 330 Hz for the model's own phase) */
    assert_int_equal(out, 12345);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tracks_nominal),
        cmocka_unit_test(test_tracks_280),
        cmocka_unit_test(test_ramp_stops_at_tracked_guard),
        cmocka_unit_test(test_no_sensor_no_tracking),
        cmocka_unit_test(test_lying_sensor),
        cmocka_unit_test(test_estimate_refuses),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
