/* test_gate.c - the parts counted and timed at the gates (firmware/app/
 * gate.c), the estimator corrected by them, the feed-rate set point
 * (firmware/app/feed_rate.c), on host-sim's plant and track, feeder time.
 *
 *  - the model's error removed: on the restitution-0.1 feeder (make test;
 *    the model +17 %) within 3 % after 30 s; on the restitution-0.6
 *    feeder (GATE_SOAK=1; the model -27 %), two gates 60 mm apart,
 *    150 V / 250 Hz, within 3 % after 90 s, then at 180 V / 240 Hz and
 *    170 V / 245 Hz; a new coefficient set resets the correction;
 *  - the gate's branch: the tilted feeder (2.25 x the model, beyond the
 *    bound 1.5): the reported speed follows the gates, multi-motion up, k
 *    at most the bound; the gates gone quiet end the branch;
 *  - set-rate 20 parts/min: the rate delivered over the last 30 s within
 *    3 % (the 0.1 feeder in make test, the 0.6 one in the soak); a rate
 *    beyond vmax is `saturated`; SetDrive ends it;
 *  - lying gates (bound 1.05, tighter than the truth): GATE2 stuck (only
 *    the parts already between the gates pair), chattering at 50 Hz, both
 *    blinking at the parts' rate (false pairs): k never passes the bound;
 *  - a power cut after `save` keeps the stored correction.
 *
 * CPU (make test): ~2.5 s, host-sim at 20 kHz on the restitution-0.1 and
 * tilted plants. GATE_SOAK=1 (make bench-gate, which fails on a miss like
 * any test): the restitution-0.6 feeder's 270 s, the figures, ~4.5
 * s of CPU. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "firmware/app.h"
#include "firmware/app/feed_rate.h"
#include "firmware/app/gate.h"
#include "firmware/app/io.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/store/config.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/plant/sim.h"
#include "host-sim/plant/track.h"

#define MODEL   "model/params/chao2007.ini"
#define BOUNCY  "tests/params/plants-speed/plant-restitution-0.6.ini"
#define SOFT    "tests/params/plants-speed/plant-restitution-0.1.ini"
#define TILTED  "tests/params/plants-speed/plant-tilt-18deg.ini"
#define TICK_HZ 20000u

static track_params tp;

static void boot_on(const char *plant_file)
{
    tp = (track_params){.length_mm = 200,
                        .pitch_mm = 12,
                        .part_length_mm = 6,
                        .gate_mm = 190,
                        .gate2_mm = 130,
                        .rate_per_min = 600, /* takes every part: the delivered rate is the flow */
                        .on_s = 5,
                        .off_s = 0};
    sim_options o;
    sim_default_options(&o);
    o.params = MODEL;
    o.plant_params = plant_file;
    o.tick_hz = TICK_HZ;
    o.track = &tp;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fail_msg("sim_init: %s", err);
    }
    assert_int_equal(cfg_set(CFG_GATE_DIST_DMM, 600), FW_OK);
    assert_int_equal(cfg_set(CFG_RATE_PITCH_DMM, 120), FW_OK);
}

static void run_s(double s)
{
    sim_run((uint64_t)llround(s * TICK_HZ));
}

static double est_mm_s(void)
{
    sup_status st;
    sup_get_status(&st);
    return st.speed_cmm_s / 100.0;
}

static double corr(void)
{
    gate_status g;
    gate_get(&g);
    return g.corr_e4 / 1e4;
}

/* runs s seconds at v V / f Hz; the estimate against the truth over the
 * last 5 s (both means of 1 s samples) */
static double point(double v, double f, double s, bool first)
{
    if (first) {
        assert_int_equal(sup_set_drive((uint32_t)lround(v * 10), (uint32_t)lround(f * 100), 0), FW_OK);
        assert_int_equal(sup_enable(true), FW_OK);
    } else {
        assert_int_equal(sup_set_drive((uint32_t)lround(v * 10), (uint32_t)lround(f * 100), 1000), FW_OK);
    }
    run_s(s - 5);
    double est = 0, x0 = plant_part_x(sim_plant()), t0 = sim_time();
    for (int i = 0; i < 5; i++) {
        run_s(1);
        est += est_mm_s() / 5;
    }
    double v_true = (plant_part_x(sim_plant()) - x0) * 1e3 / (sim_time() - t0);
    gate_status g;
    gate_get(&g);
    printf("  %.0f V / %.0f Hz after %.0f s: true %.3f mm/s, estimate %.3f (%+.2f %%), gates %.3f, k %.4f, "
           "%u pairs, %u unpaired, branch %d\n",
           v, f, s, v_true, est, 100 * (est - v_true) / v_true, g.speed_cmm_s / 100.0, g.corr_e4 / 1e4, g.pairs,
           g.rejected, g.branch);
    return (est - v_true) / v_true;
}

static bool soak; /* GATE_SOAK=1 (make bench-gate): the restitution-0.6 feeder's figures */

static double cpu_s(clock_t c0)
{
    return (double)(clock() - c0) / CLOCKS_PER_SEC;
}

/* The model alone first (the error the gates are to remove), then the
 * gates at three operating points. */
static void correction_on(const char *plant_file, double first_s, double other_s, double model_err_below)
{
    clock_t c0 = clock();
    boot_on(plant_file);
    assert_true(fabs(corr() - 1) < 1e-9);
    assert_int_equal(cfg_set(CFG_GATE_DIST_DMM, 0), FW_OK);
    double e0 = point(150, 250, 10, true);
    assert_true(e0 < model_err_below); /* the model's error: the test can fail */
    assert_int_equal(cfg_set(CFG_GATE_DIST_DMM, 600), FW_OK);
    double e1 = point(150, 250, first_s, false);
    double e2 = point(180, 240, other_s, false);
    double e3 = point(170, 245, other_s, false);
    assert_true(fabs(e1) < 0.03);
    assert_true(fabs(e2) < 0.03);
    assert_true(fabs(e3) < 0.03);
    assert_true(corr() <= 1.5 && corr() >= 1 / 1.5);
    assert_false(gate_branch());
    printf("  CPU %.1f s for %.0f s of feeder time\n", cpu_s(c0), sim_time());
}

static void test_correction(void **state)
{
    (void)state;
    if (soak) {
        /* the restitution-0.6 feeder: the model -27 % */
        correction_on(BOUNCY, 90, 30, -0.2);
        return;
    }
    /* restitution 0.1: the model +16 % (0.1 s of CPU per feeder s, the
     * bouncy part 0.8); the time constant 3 s for a short run */
    boot_on(SOFT);
    assert_int_equal(cfg_set(CFG_GATE_TAU_S, 3), FW_OK);
    clock_t c0 = clock();
    double e0 = point(150, 250, 10, true);
    double e1 = point(150, 250, 20, false);
    printf("  CPU %.1f s\n", cpu_s(c0));
    (void)e0;
    assert_true(fabs(e1) < 0.03);
    double k = corr();
    assert_true(k < 0.95 && k > 1 / 1.5);
    /* a new coefficient set (the same numbers, another set): k back to 1 */
    static fw_coeffs copy;
    copy = *tick_coeffs();
    assert_int_equal(sup_enable(false), FW_OK);
    run_s(1);
    assert_int_equal(sim_use_coeffs(&copy), 0);
    run_s(0.01);
    printf("  a new coefficient set: k %.4f -> %.4f, stored %d\n", k, corr(), cfg_get(CFG_GATE_CORR_E4));
    assert_true(fabs(corr() - 1) < 1e-4);
    assert_int_equal(cfg_get(CFG_GATE_CORR_E4), 10000);
}

/* The gates disagree with the model beyond its bound (the tilted feeder:
 * the part runs at 2.25 x the model's speed): the gate's branch. */
static void test_branch(void **state)
{
    (void)state;
    clock_t c0 = clock();
    boot_on(TILTED);
    double e = point(150, 250, 25, true);
    sup_status st;
    sup_get_status(&st);
    printf(
        "  tilted feeder: estimate %+.2f %% of the truth, k %.4f (bound 1.5), branch %d, multi-motion %d; CPU %.1f s\n",
        100 * e, corr(), gate_branch(), (st.faults & SUP_FLAG_MULTI_MOTION) != 0, cpu_s(c0));
    assert_true(gate_branch());
    assert_true(st.faults & SUP_FLAG_MULTI_MOTION);
    assert_true(fabs(e) < 0.03);                /* the reported speed follows the gate */
    assert_true(corr() <= 1.5 && corr() > 1.4); /* on its way to the bound, never past it */
    /* the gates go quiet (a stuck sensor): the branch ends after its stale time */
    assert_int_equal(sim_inject_gate(0, "clear", 0, NULL), 0);
    run_s(25);
    assert_false(gate_branch());
}

static void test_feed_rate(void **state)
{
    (void)state;
    clock_t c0 = clock();
    boot_on(soak ? BOUNCY : SOFT);
    assert_int_equal(feed_rate_set(0, 25000, 0), FW_OUT_OF_RANGE);
    assert_int_equal(feed_rate_set(FEED_RATE_MAX_CPM + 1, 25000, 0), FW_OUT_OF_RANGE);
    assert_int_equal(feed_rate_set(2000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(soak ? 90 : 45);
    track_figures f;
    track_get_figures(sim_track(), &f);
    feed_rate_status fr;
    feed_rate_get(&fr);
    gate_status g;
    gate_get(&g);
    printf("  set-rate 20/min: delivered %.3f parts/min over the last 30 s, gates %.2f/min, speed asked %.2f mm/s, "
           "owed %.3f parts, flags 0x%02x, k %.4f, lost %llu\n",
           f.parts_per_min, g.per_min_c / 100.0, fr.speed_cmm / 100.0, fr.n_err_milli / 1000.0, fr.flags,
           g.corr_e4 / 1e4, (unsigned long long)f.lost);
    assert_true(fr.flags & FEED_RATE_ACTIVE);
    assert_false(fr.flags & FEED_RATE_SATURATED);
    assert_true(fabs(f.parts_per_min - 20) < 0.6);
    /* a rate the table gives but not within vmax (130 V): saturated, honestly */
    regulator_stop();
    assert_int_equal(sup_enable(false), FW_OK);
    run_s(0.5);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 1300), FW_OK);
    assert_int_equal(feed_rate_set(4000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(20);
    feed_rate_get(&fr);
    printf("  set-rate 40/min within 130 V: flags 0x%02x, speed asked %.2f mm/s\n", fr.flags, fr.speed_cmm / 100.0);
    assert_true(fr.flags & FEED_RATE_SATURATED);
    /* SetDrive ends it */
    regulator_stop();
    assert_int_equal(sup_set_drive(1200, 25000, 0), FW_OK);
    feed_rate_poll();
    feed_rate_get(&fr);
    assert_false(fr.flags & FEED_RATE_ACTIVE);
    printf("  CPU %.1f s for %.0f s of feeder time\n", cpu_s(c0), sim_time());
}

static bool within(double k, double b)
{
    return k <= b + 1e-4 && k >= 1 / b - 1e-4;
}

static void test_lying_gates(void **state)
{
    (void)state;
    clock_t c0 = clock();
    boot_on(SOFT);
    assert_int_equal(cfg_set(CFG_GATE_TAU_S, 3), FW_OK);
    assert_int_equal(cfg_set(CFG_GATE_BOUND_PERMILLE, 1050), FW_OK); /* tighter than the truth (0.86) */
    point(150, 250, 15, true);
    double k = corr();
    assert_true(within(k, 1.05));
    /* GATE2 stuck: only the parts already between the gates pair, the
     * correction holds */
    gate_status g0, g1;
    gate_get(&g0);
    assert_int_equal(sim_inject_gate(1, "blocked", 0, NULL), 0);
    run_s(10);
    gate_get(&g1);
    assert_true(g1.pairs - g0.pairs <= 6); /* 60 mm / 12 mm, and one */
    assert_true(within(corr(), 1.05));
    /* chatter at 50 Hz on GATE2 (debounced away at 5 ms: a burst that never
     * settles), then on both: the bound holds whatever pairs */
    double period[1] = {20};
    assert_int_equal(sim_inject_gate(1, "chatter", 1, period), 0);
    run_s(10);
    gate_get(&g0);
    printf("  GATE2 stuck then chattering: %u pairs in 20 s (%u before), k %.4f\n", g0.pairs - g1.pairs, g1.pairs,
           corr());
    assert_true(within(corr(), 1.05));
    double slow[1] = {700}; /* a lens blinking as slowly as parts pass */
    assert_int_equal(sim_inject_gate(0, "chatter", 1, slow), 0);
    assert_int_equal(sim_inject_gate(1, "chatter", 1, slow), 0);
    run_s(10);
    gate_get(&g1);
    printf("  both gates blinking every 0.7 s: %u pairs, k %.4f\n", g1.pairs - g0.pairs, corr());
    assert_true(within(corr(), 1.05));
    assert_int_equal(sim_inject_gate(0, "ok", 0, NULL), 0);
    assert_int_equal(sim_inject_gate(1, "ok", 0, NULL), 0);
    /* the stored correction survives a power cut */
    assert_int_equal(sup_enable(false), FW_OK);
    run_s(1);
    int32_t stored = cfg_get(CFG_GATE_CORR_E4);
    assert_int_equal(cfg_save(), FW_OK);
    sim_hw_reset(true);
    g_hw.adc.vbus = (uint16_t)(300000000u / g_hw.scales.vbus_uV_per_count);
    app_init();
    printf("  stored %d, after the power cut %d (k %.4f); CPU %.1f s\n", stored, cfg_get(CFG_GATE_CORR_E4), corr(),
           cpu_s(c0));
    assert_int_equal(cfg_get(CFG_GATE_CORR_E4), stored);
    assert_true(fabs(corr() - stored / 1e4) < 1e-4);
    assert_true(stored != 10000);
}

int main(void)
{
    const char *e = getenv("GATE_SOAK");
    soak = e && strcmp(e, "1") == 0;
    const struct CMUnitTest all[] = {
        cmocka_unit_test(test_correction),
        cmocka_unit_test(test_branch),
        cmocka_unit_test(test_feed_rate),
        cmocka_unit_test(test_lying_gates),
    };
    const struct CMUnitTest soaks[] = {
        cmocka_unit_test(test_correction),
        cmocka_unit_test(test_feed_rate),
    };
    return soak ? cmocka_run_group_tests(soaks, NULL, NULL) : cmocka_run_group_tests(all, NULL, NULL);
}
