/* test_part_paths.c - the part estimator (firmware/transport.h) against
 * host-sim's true part on the bouncy test plant (restitution 0.6, the
 * firmware's model = the plant, accelerometer noise 1 count rms):
 *  - steady points where the part rests once a cycle (the table's motion:
 *    the estimate is the table's) and where it bounces for hundreds of
 *    cycles between rests (the estimated part bounces too and carries the
 *    separation's speed, as the true part does): within 2 %;
 *  - the issue's six paths, from 200 V / 260 Hz to V / 250 Hz (120, 140,
 *    160 V; a fast change and a 1 s ramp): printed, the estimate against
 *    the true part, against the table alone and what Status reports (the
 *    table's while undetermined: approach.h). Which motion the part
 *    keeps there is decided in a chaotic transient (docs/control.md, "the part
 *    estimator"): no assertion on them but that the estimate is the table's
 *    where the estimated part rests, and that where the estimate or the
 *    reported speed misses the part by more than 5 % (or 0.5 mm/s) the
 *    multi-motion flag is up;
 *  - SetSpeed 10 mm/s at 250 Hz after 200 V / 260 Hz (the change at 0.5,
 *    1, 1.5 and 2 s, two noise seeds): the way there (approach.h) drops
 *    below the bounces and climbs, so the true part lands on the table's
 *    motion: within 5 % of 10 mm/s, the flag down;
 *  - the way's choices: from below on a part that rests once a cycle
 *    straight up (no dip); from above down to Gamma 0.5 and up again; a
 *    SetDrive in the middle of the way ends it (open loop at its voltage);
 *  - the same on a set with its multi-motion bands (model/bands.h): every
 *    miss flagged, the flag down below the bands and up at once on a
 *    SetDrive into one, the way down only below the lowest band; the
 *    paper's feeder with its bands at 150 and 230 V as without;
 *  - a bounce caught on the way up from rest (the 300 Hz test plant at
 *    180 V / 250 Hz from IDLE): the estimate the part's within 1 %;
 *  - the six paths with the two light gates on (gate.h, host-sim's track):
 *    where the part moves past the gates the REPORTED speed (Status: the
 *    corrected estimate, or the gate's branch) within 5 % (or 0.5 mm/s) of
 *    the true part; where it stands (no gate events) the flag up (1.1 s of
 *    CPU for 48 s of feeder time).
 * CPU: about 5 s in all (the bands' search 0.6 s once). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <time.h>

#include <cmocka.h>

#include "firmware/tick/control.h"
#include "firmware/app/approach.h"
#include "firmware/app/gate.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/store/config.h"
#include "host-sim/plant/sim.h"
#include "host-sim/plant/track.h"

static const char *BOUNCY = "tests/params/plants-speed/plant-restitution-0.6.ini";

/* the set with the commissioning's bands (model/bands.h) at 250 and 260 Hz,
 * or without (NULL): a set of blob version 1 */
static const bands_options *BANDS;
static bands_options bands_250_260;

static const char *PARAMS; /* NULL: the bouncy plant */

/* the track and its two gates (test_issue_paths_gates), or none (NULL) */
static const track_params *TRACK;

static void boot_seed(uint64_t seed)
{
    sim_options o;
    sim_default_options(&o);
    o.params = PARAMS ? PARAMS : BOUNCY;
    o.plant_params = o.params;
    o.plant.noise_lsb = 1;
    o.bands = BANDS;
    o.track = TRACK;
    if (seed) {
        o.plant.seed = seed;
    }
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void boot(void)
{
    boot_seed(0);
}

static bool multi_motion(void)
{
    sup_status st;
    sup_get_status(&st);
    return (st.faults & SUP_FLAG_MULTI_MOTION) != 0;
}

static void run_s(double s)
{
    sim_run((uint64_t)llround(s * control()->c->tick_hz));
}

static double table_mm_s(void)
{
    return control()->est.speed_table_q8 / 256e3;
}

/* open loop at V / F for 3 s, the last second's means */
static void steady(double v, double f, double *true_mm_s, double *est_mm_s)
{
    boot();
    assert_int_equal(sup_set_drive((uint32_t)lround(v * 10), (uint32_t)lround(f * 100), 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(3.0);
    sim_figures fg;
    sim_figures_over(1.0, &fg);
    *true_mm_s = fg.true_speed * 1e3;
    *est_mm_s = fg.est_speed * 1e3;
}

static void test_steady_points(void **unused)
{
    (void)unused;
    static const struct {
        double v, f;
        const char *what;
    } pts[] = {
        {150, 250, "rests once a cycle"},
        {180, 250, "rests once a cycle"},
        {200, 250, "bounces, rests ~5 times a second"},
        {210, 250, "bounces, rests ~9 times a second"},
        {200, 260, "bounces, rests ~2 times a second"},
    };
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        double vt, ve;
        steady(pts[i].v, pts[i].f, &vt, &ve);
        double err = 100 * (ve - vt) / vt;
        printf("  %.0f V / %.0f Hz (%s): true %.3f mm/s, estimated %.3f (%+.2f %%), the table's %.3f\n", pts[i].v,
               pts[i].f, pts[i].what, vt, ve, err, table_mm_s());
        assert_true(fabs(err) <= 2.0);
    }
}

/* true if the set's bands hold the present point (the approach's view) */
static bool in_band_now(void)
{
    const fw_bands *b = &control()->c->bands;
    int32_t g2 = control()->est.gamma2_q16;
    const fw_band *bd = b->band[0]; /* 250 Hz: the first step */
    for (int j = 0; b->n_steps && j < FW_BAND_SLOTS && bd[j].kind; j++) {
        if (g2 >= bd[j].lo_g2_q16 && g2 < bd[j].hi_g2_q16) {
            return true;
        }
    }
    return false;
}

static void issue_paths(void)
{
    static const double volts[] = {120, 140, 160, 100};
    size_t n_volts = BANDS ? 4 : 3; /* with the bands also 100 V, below them: one motion */
    static const uint32_t ramps[] = {0, 1000};
    printf("  from 200 V / 260 Hz (1 s) to V / 250 Hz; the last second of 3 s after the change:\n");
    printf("  %6s %8s %12s %12s %12s %12s %-12s %s\n", "V", "ramp_ms", "true_mm_s", "est_mm_s", "table_mm_s",
           "reported", "flag", "");
    int within = 0, within_table = 0, within_rep = 0;
    for (size_t r = 0; r < 2; r++) {
        for (size_t i = 0; i < n_volts; i++) {
            boot();
            assert_int_equal(sup_set_drive(2000, 26000, 0), FW_OK);
            assert_int_equal(sup_enable(true), FW_OK);
            run_s(1.0);
            assert_int_equal(sup_set_drive((uint32_t)lround(volts[i] * 10), 25000, ramps[r]), FW_OK);
            approach_set_drive((uint32_t)lround(volts[i] * 10), 25000); /* as the protocol's SetDrive */
            run_s(0.002);
            if (BANDS && volts[i] > 105) {
                assert_true(multi_motion()); /* into a band from above: up at once */
            }
            run_s(3.0 - 0.002);
            sim_figures fg;
            sim_figures_over(1.0, &fg);
            double vt = fg.true_speed * 1e3, ve = fg.est_speed * 1e3, vtab = table_mm_s();
            bool bouncing = transport_bouncing(&control()->est);
            bool ok = fabs(ve - vt) <= fmax(0.05 * fabs(vt), 0.5),
                 ok_tab = fabs(vtab - vt) <= fmax(0.05 * fabs(vt), 0.5);
            within += ok && i < 3;
            within_table += ok_tab && i < 3;
            bool flag = multi_motion();
            sup_status st; /* what Status carries: the likelier motion's while undetermined */
            sup_get_status(&st);
            bool ok_rep = fabs(st.speed_cmm_s / 100.0 - vt) <= fmax(0.05 * fabs(vt), 0.5);
            within_rep += ok_rep && i < 3;
            if (!ok_rep) {
                assert_true(flag); /* a miss of what users read is never silent */
            }
            printf("  %6.0f %8u %12.2f %12.2f %12.2f %12.2f %-12s %s%s\n", volts[i], ramps[r], vt, ve, vtab,
                   st.speed_cmm_s / 100.0, flag ? "multi-motion" : "-",
                   bouncing ? "estimated part bouncing" : "estimated part resting", ok ? "" : "  <- off");
            if (!bouncing) {
                assert_true(fabs(ve - vtab) <= 0.1);
            }
            if (!ok) {
                assert_true(flag); /* a miss is never silent */
            }
            if (BANDS && !in_band_now()) {
                assert_false(flag); /* where the band says the motion is one */
            }
        }
    }
    printf("  within 5 %% (or 0.5 mm/s): the estimate %d of 6, the reported %d of 6 (the table alone: %d of 6)\n",
           within, within_rep, within_table);
}

static void test_issue_paths(void **unused)
{
    (void)unused;
    BANDS = NULL;
    issue_paths();
}

static void test_issue_paths_bands(void **unused)
{
    (void)unused;
    BANDS = &bands_250_260;
    const fw_bands *b;
    boot();
    b = &control()->c->bands;
    printf("  the set's bands (Gamma^2) at %.0f Hz:", b->f_first_cHz / 100.0);
    for (int j = 0; j < FW_BAND_SLOTS && b->band[0][j].kind; j++) {
        printf(" %s %.3f..%.3f", b->band[0][j].kind == FW_BAND_BOUNCE ? "bounce" : "long",
               b->band[0][j].lo_g2_q16 / 65536.0, b->band[0][j].hi_g2_q16 / 65536.0);
    }
    printf("\n");
    assert_true(b->n_steps == 2);
    issue_paths();
    BANDS = NULL;
}

/* The six paths with the two light gates on (gate.h): host-sim's track
 * (track.h) with parts 2 mm long at a 4 mm pitch and the gates 5 mm
 * apart, so that a part at 2.6 mm/s (the slowest moving outcome) crosses
 * from the upstream gate to the end one in 1.9 s and GATE_BRANCH_PAIRS
 * pairs are in within the run (RUN_S after the change). Where the part
 * moves past the gates, the reported speed (Status: the estimate times
 * the correction, or the gate's branch speed where the gates disagree
 * with it beyond the bound) is within 5 % (or 0.5 mm/s) of the true part
 * over the last second; where the true part stands, the gates see
 * nothing (a stalled part and an empty track look the same to a gate: no
 * passage is all there is), the estimate stays as it is and the flag must
 * be up. */
enum { GATED_RUN_S = 7 };

static void test_issue_paths_gates(void **unused)
{
    (void)unused;
    static const track_params tk = {.length_mm = 60,
                                    .pitch_mm = 4,
                                    .part_length_mm = 2,
                                    .gate_mm = 57,
                                    .gate2_mm = 52,
                                    .rate_per_min = 1200, /* takes every part */
                                    .on_s = 5,
                                    .off_s = 0};
    static const double volts[] = {120, 140, 160};
    static const uint32_t ramps[] = {0, 1000};
    TRACK = &tk;
    BANDS = NULL;
    printf("  with the gates (5 mm apart, 4 mm pitch): from 200 V / 260 Hz (1 s) to V / 250 Hz; the last second of "
           "%d s after the change:\n",
           GATED_RUN_S);
    printf("  %6s %8s %10s %10s %10s %7s %6s %-12s\n", "V", "ramp_ms", "true", "estimate", "reported", "branch",
           "pairs", "flag");
    int moving = 0, within = 0;
    clock_t c0 = clock();
    for (size_t r = 0; r < 2; r++) {
        for (size_t i = 0; i < 3; i++) {
            boot();
            assert_int_equal(cfg_set(CFG_GATE_DIST_DMM, 50), FW_OK);
            assert_int_equal(cfg_set(CFG_RATE_PITCH_DMM, 40), FW_OK);
            assert_int_equal(sup_set_drive(2000, 26000, 0), FW_OK);
            assert_int_equal(sup_enable(true), FW_OK);
            run_s(1.0);
            assert_int_equal(sup_set_drive((uint32_t)lround(volts[i] * 10), 25000, ramps[r]), FW_OK);
            approach_set_drive((uint32_t)lround(volts[i] * 10), 25000);
            run_s(GATED_RUN_S - 2.0);
            gate_status g0; /* 2 s: longer than a pitch's passage at 2.6 mm/s (1.5 s) */
            gate_get(&g0);
            run_s(1.0);
            double reported = 0;
            for (int k = 0; k < 10; k++) {
                run_s(0.1);
                sup_status st;
                sup_get_status(&st);
                reported += st.speed_cmm_s / 1000.0; /* mm/s, the mean of 10 */
            }
            sim_figures fg;
            sim_figures_over(1.0, &fg);
            gate_status g;
            gate_get(&g);
            double vt = fg.true_speed * 1e3, ve = fg.est_speed * 1e3;
            bool flag = multi_motion(), branch = gate_branch();
            bool passing = g.passages[0] > g0.passages[0]; /* parts crossed the end gate in the last 2 s */
            bool ok = fabs(reported - vt) <= fmax(0.05 * fabs(vt), 0.5);
            printf("  %6.0f %8u %10.2f %10.2f %10.2f %7s %6u %-12s%s\n", volts[i], ramps[r], vt, ve, reported,
                   branch ? "yes" : "-", g.pairs, flag ? "multi-motion" : "-",
                   passing ? (ok ? "" : "  <- off") : "  (no gate events: the part stands)");
            if (passing) {
                moving++;
                within += ok;
                assert_true(ok);
            } else {
                assert_true(vt < 0.5); /* the gates see nothing only where the part stands */
                assert_true(flag);
                /* and a pair from before the change does not vouch for the
                 * estimated part's bounce: the table's speed is reported */
                within += ok;
                assert_true(ok);
            }
        }
    }
    printf(
        "  the part moving past the gates on %d of 6: the reported speed within 5 %% (or 0.5 mm/s) on %d of 6; CPU %.1f s\n",
        moving, within, (double)(clock() - c0) / CLOCKS_PER_SEC);
    TRACK = NULL;
}

static void set_speed_lands(void)
{
    static const double at[] = {0.5, 1.0, 1.5, 2.0};
    double worst = 0;
    for (uint64_t seed = 1; seed <= 2; seed++) {
        for (size_t i = 0; i < sizeof at / sizeof at[0]; i++) {
            boot_seed(seed);
            assert_int_equal(sup_set_drive(2000, 26000, 0), FW_OK);
            assert_int_equal(sup_enable(true), FW_OK);
            run_s(at[i]);
            sim_figures fg;
            sim_figures_over(0.25, &fg);
            double before = fg.true_speed * 1e3;
            assert_int_equal(regulator_set_speed(1000, 25000, 0), FW_OK);
            run_s(3.0);
            sim_figures_over(1.0, &fg);
            double vt = fg.true_speed * 1e3, ve = fg.est_speed * 1e3;
            sup_status st;
            sup_get_status(&st);
            bool flag = multi_motion();
            printf("  seed %u, SetSpeed 10 mm/s at 250 Hz %.1f s after 200 V / 260 Hz (the part at %.2f mm/s): "
                   "true %.3f mm/s (%+.2f %%), estimated %.3f, %.1f V%s\n",
                   (unsigned)seed, at[i], before, vt, 10 * (vt - 10), ve, st.voltage_dV / 10.0,
                   flag ? ", multi-motion" : "");
            worst = fmax(worst, fabs(vt - 10) * 10);
            assert_true(fabs(vt - 10) <= 0.5);
            assert_false(flag);
        }
    }
    printf("  worst %.2f %% of 10 mm/s (limit 5 %%)\n", worst);
}

static void test_set_speed_lands(void **unused)
{
    (void)unused;
    BANDS = NULL;
    set_speed_lands();
}

/* with the bands: the way goes down only below the lowest band (Gamma^2
 * 0.53 at e = 0.6, Gamma 0.73: 99 V at 250 Hz), not to Gamma 0.5 */
static void test_set_speed_lands_bands(void **unused)
{
    (void)unused;
    BANDS = &bands_250_260;
    set_speed_lands();
    BANDS = NULL;
}

/* the lowest applied voltage (V) over s seconds, sampled every ms */
static double lowest_v(double s)
{
    double lo = 1e9;
    for (int i = 0; i < (int)lround(s * 1000); i++) {
        run_s(0.001);
        sup_status st;
        sup_get_status(&st);
        lo = fmin(lo, st.voltage_dV / 10.0);
    }
    return lo;
}

static void set_speed_ways(double lo_min, double lo_max)
{
    /* from below: 150 V / 250 Hz (9.45 mm/s, rests once a cycle) to 15 mm/s */
    boot();
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(1.0);
    assert_int_equal(regulator_set_speed(1500, 25000, 0), FW_OK);
    double lo = lowest_v(0.5);
    run_s(1.5);
    sim_figures fg;
    sim_figures_over(1.0, &fg);
    printf("  150 V / 250 Hz, SetSpeed 15 mm/s (from below): lowest %.1f V, true %.3f mm/s\n", lo, fg.true_speed * 1e3);
    assert_true(lo >= 149.0);
    assert_true(fabs(fg.true_speed * 1e3 - 15) <= 0.75);
    /* from above: to 5 mm/s, down below Gamma 0.5 (68 V at 250 Hz) first */
    assert_int_equal(regulator_set_speed(500, 25000, 0), FW_OK);
    lo = lowest_v(0.5);
    run_s(1.5);
    sim_figures_over(1.0, &fg);
    printf("  then SetSpeed 5 mm/s (from above): lowest %.1f V, true %.3f mm/s\n", lo, fg.true_speed * 1e3);
    assert_true(lo >= lo_min && lo < lo_max);
    assert_true(fabs(fg.true_speed * 1e3 - 5) <= 0.5);
    /* SetDrive 150 V 50 ms into a way from above (to 3 mm/s): open loop there */
    assert_int_equal(regulator_set_speed(300, 25000, 0), FW_OK);
    run_s(0.05);
    regulator_stop(); /* as the protocol's SetDrive does */
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    run_s(0.5);
    reg_status rs;
    regulator_get(&rs);
    sup_status st;
    sup_get_status(&st);
    printf("  SetDrive 150 V in the middle of a way: mode %d, %.1f V\n", (int)rs.mode, st.voltage_dV / 10.0);
    assert_int_equal(rs.mode, REG_OPEN_LOOP);
    assert_true(fabs(st.voltage_dV / 10.0 - 150) <= 0.5);
}

static void test_set_speed_ways(void **unused)
{
    (void)unused;
    BANDS = NULL;
    set_speed_ways(0, 75.0); /* down below Gamma 0.5 (68 V at 250 Hz) */
}

/* with the bands: down only below the lowest band (Gamma^2 0.601 less
 * 1/8: Gamma 0.725, 99 V at 250 Hz) */
static void test_set_speed_ways_bands(void **unused)
{
    (void)unused;
    BANDS = &bands_250_260;
    set_speed_ways(90.0, 105.0);
    BANDS = NULL;
}

/* A bounce caught on the way up from rest, a motion the drive decides
 * (six noise seeds: the true part within 0.01 %): the 300 Hz test plant
 * (e = 0.3, lightly damped), model = plant, SetDrive 180 V / 250 Hz from
 * IDLE at the slew limit: the part is caught in a bounce during the ramp
 * and keeps its speed. The estimated part must be caught where the part
 * is (the observer's platform right during the ramp: kappa held while
 * RAMPING, sensor_check.h); the table (the motion from rest at 180 V) is
 * 6 % off. CPU: ~0.7 s. */
static void test_caught_on_the_way_up(void **unused)
{
    (void)unused;
    PARAMS = "tests/params/plants/plant-300hz-lightly-damped.ini";
    double vt, ve;
    steady(180, 250, &vt, &ve);
    bool bouncing = transport_bouncing(&control()->est);
    printf("  300 Hz plant, 180 V / 250 Hz from IDLE: true %.3f mm/s, estimated %.3f (%+.2f %%, the estimated part "
           "%s), the table's %.3f (%+.2f %%)\n",
           vt, ve, 100 * (ve - vt) / vt, bouncing ? "bouncing" : "resting", table_mm_s(),
           100 * (table_mm_s() - vt) / vt);
    assert_true(bouncing);
    assert_true(fabs(ve - vt) <= 0.01 * vt);
    assert_true(fabs(table_mm_s() - vt) > 0.05 * vt); /* a point where the table alone would miss */
    PARAMS = NULL;
}

/* The paper's feeder (e = 0.3) on a set with its bands (from Gamma 1.68:
 * 230 V / 250 Hz lies on the lowest one's edge): at 150 and 230 V from
 * rest the estimate as without them, the flag down. CPU: ~0.5 s. */
static void test_paper_bands(void **unused)
{
    (void)unused;
    PARAMS = "model/params/chao2007.ini";
    BANDS = &bands_250_260;
    static const double volts[] = {150, 230};
    for (size_t i = 0; i < 2; i++) {
        double vt, ve;
        steady(volts[i], 250, &vt, &ve);
        bool flag = multi_motion();
        printf("  the paper's feeder, bands on: %.0f V / 250 Hz: true %.3f mm/s, estimated %.3f (%+.2f %%)%s\n",
               volts[i], vt, ve, 100 * (ve - vt) / vt, flag ? ", multi-motion" : "");
        assert_true(fabs(ve - vt) <= 0.005 * vt + 0.05);
        assert_false(flag);
    }
    PARAMS = NULL;
    BANDS = NULL;
}

int main(void)
{
    bands_default_options(&bands_250_260);
    bands_250_260.f_lo_hz = 250;
    bands_250_260.f_hi_hz = 260;
    bands_250_260.n_steps = 2;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_steady_points),         cmocka_unit_test(test_issue_paths),
        cmocka_unit_test(test_set_speed_lands),       cmocka_unit_test(test_issue_paths_bands),
        cmocka_unit_test(test_set_speed_lands_bands), cmocka_unit_test(test_set_speed_ways),
        cmocka_unit_test(test_set_speed_ways_bands),  cmocka_unit_test(test_paper_bands),
        cmocka_unit_test(test_caught_on_the_way_up),  cmocka_unit_test(test_issue_paths_gates),
    };
    return cmocka_run_group_tests_name("part_paths", tests, NULL, NULL);
}
