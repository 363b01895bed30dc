/* test_track.c - host-sim's track (host-sim/plant/track.h): its physics on
 * a motion given step by step, then on host-sim's plant with the
 * firmware's digital inputs behind it.
 *
 *  - the file: every rule refused with file, line and key;
 *  - the drive off: nothing moves, no gate changes, the consumer takes the
 *    part standing at the end and then starves;
 *  - the drive on, a consumer faster than the supply: the parts keep the
 *    supply's spacing (leading edges pitch / v apart at either gate), the
 *    gates measure v exactly, nothing queues, nothing is lost, the
 *    consumer starves;
 *  - a consumer slower than the supply: the queue grows to the whole
 *    track, the track-end gate reports one full event, the parts that
 *    find the entry blocked are lost at the supply's rate, and every part
 *    is accounted for (supplied + lost = offered; supplied = delivered +
 *    on the track);
 *  - the platform's vibration: a gate fixed to the machine chatters as a
 *    part crosses it slowly, the first crossings keep the spacing;
 *  - a run twice is the same run;
 *  - on host-sim at 150 V / 250 Hz: the parts run at the simulated part's
 *    true speed (the gates' speed within 1 % of true_speed), the HAL's
 *    gate inputs follow the track, the firmware's debounced edges count
 *    each passage once although the raw gate chatters. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "firmware/app/io.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/plant/sim.h"
#include "host-sim/plant/track.h"

static track_params base(void)
{
    return (track_params){.length_mm = 200,
                          .pitch_mm = 12,
                          .part_length_mm = 6,
                          .gate_mm = 190,
                          .gate2_mm = 130,
                          .rate_per_min = 20,
                          .on_s = 5,
                          .off_s = 5};
}

/* ---- the file ---- */

static char tmp_path[64];

static const char *write_ini(const char *text)
{
    snprintf(tmp_path, sizeof tmp_path, "/tmp/test_track.%ld.ini", (long)getpid());
    FILE *f = fopen(tmp_path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return tmp_path;
}

#define GOOD                                                                                                      \
    "[track]\nlength_mm = 200\npitch_mm = 12 ; head to head\npart_length_mm = 6\ngate_mm = 190\ngate2_mm = 130\n" \
    "[consumer]\nrate_per_min = 20\non_s = 5\noff_s = 5\n"

static void expect_refused(const char *text, const char *want)
{
    track_params p;
    char err[256] = "";
    const char *path = write_ini(text);
    assert_int_equal(track_params_load(path, &p, err, sizeof err), -1);
    printf("  refused: %s\n", err);
    if (!strstr(err, want)) {
        fail_msg("'%s' does not name '%s'", err, want);
    }
    assert_non_null(strstr(err, path));
}

static void test_file(void **state)
{
    (void)state;
    track_params p;
    char err[256];
    assert_int_equal(track_params_load(write_ini(GOOD), &p, err, sizeof err), 0);
    assert_true(p.length_mm == 200 && p.pitch_mm == 12 && p.gate2_mm == 130 && p.off_s == 5);
    /* gate2_mm is optional */
    assert_int_equal(track_params_load(write_ini("[track]\nlength_mm = 100\npitch_mm = 10\npart_length_mm = 5\n"
                                                 "gate_mm = 90\n[consumer]\nrate_per_min = 6\non_s = 1\noff_s = 0\n"),
                                       &p, err, sizeof err),
                     0);
    assert_true(p.gate2_mm < 0);
    expect_refused(GOOD "speed_mm_s = 3\n", ":11: [consumer] speed_mm_s: unknown key");
    expect_refused("[track]\nlength_mm = 200\npitch_mm = 12\npart_length_mm = 6\ngate_mm = 190\n"
                   "[consumer]\nrate_per_min = 20\non_s = 5\n",
                   ":0: [consumer] off_s: missing key");
    expect_refused("[track]\nlength_mm = 2OO\n", ":2: [track] length_mm: '2OO' is not a number");
    expect_refused("[track]\nlength_mm = 200\nlength_mm = 300\n", ":3: [track] length_mm: given twice");
    expect_refused("[track]\nlength_mm = 200\npitch_mm = 4\npart_length_mm = 6\ngate_mm = 190\n"
                   "[consumer]\nrate_per_min = 20\non_s = 5\noff_s = 5\n",
                   ":3: [track] pitch_mm: must be >= part_length_mm");
    expect_refused("[track]\nlength_mm = 200\npitch_mm = 12\npart_length_mm = 6\ngate_mm = 190\ngate2_mm = 195\n"
                   "[consumer]\nrate_per_min = 20\non_s = 5\noff_s = 5\n",
                   ":6: [track] gate2_mm: must be in (0, gate_mm)");
    expect_refused("[track]\nlength_mm = 200\npitch_mm = 12\npart_length_mm = 6\ngate_mm = 200\n"
                   "[consumer]\nrate_per_min = 20\non_s = 5\noff_s = 5\n",
                   ":5: [track] gate_mm: must be in (0, length_mm)");
    expect_refused("[track]\nlength_mm = 200\npitch_mm = 12\npart_length_mm = 6\ngate_mm = 190\n"
                   "[consumer]\nrate_per_min = 0\non_s = 5\noff_s = 5\n",
                   ":7: [consumer] rate_per_min: must be in (0, 60000]");
    expect_refused("[track]\nlength_mm 200\n", ":2: not a '[section]' or 'key = value' line");
    expect_refused("[track]\nlength_mm = 200\npitch_mm = 12\npart_length_mm = 6\ngate_mm = 190\ngate2_mm = -3\n"
                   "[consumer]\nrate_per_min = 20\non_s = 5\noff_s = 5\n",
                   ":6: [track] gate2_mm: must be in (0, gate_mm)");
    track_params q;
    assert_int_equal(track_params_load("/nonexistent/track.ini", &q, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent/track.ini:0: cannot read"));
    unlink(tmp_path);
}

/* ---- physics on a given motion ---- */

typedef struct {
    unsigned n[TRACK_GATES];
    double t[TRACK_GATES][4096];
    bool level[TRACK_GATES][4096];
} edges;

static void on_gate(void *ctx, unsigned gate, bool blocked, double t)
{
    edges *e = ctx;
    assert_true(gate < TRACK_GATES);
    if (e->n[gate] < 4096) {
        e->t[gate][e->n[gate]] = t;
        e->level[gate][e->n[gate]] = blocked;
        e->n[gate]++;
    }
    /* never twice the same level */
    if (e->n[gate] >= 2) {
        assert_true(e->level[gate][e->n[gate] - 1] != e->level[gate][e->n[gate] - 2]);
    }
}

/* Runs the track for seconds at v mm/s relative to the track, with the
 * platform at amp_mm sin(2 pi f t), in steps of h. */
static void run(track *tr, edges *e, double seconds, double v, double amp_mm, double f_hz, double h)
{
    uint64_t steps = (uint64_t)llround(seconds / h), k0 = (uint64_t)llround(tr->t / h);
    for (uint64_t k = k0 + 1; k <= k0 + steps; k++) {
        double t = (double)k * h;
        track_step(tr, t, v * h, amp_mm * sin(2 * M_PI * f_hz * t), on_gate, e);
    }
}

static void test_drive_off(void **state)
{
    (void)state;
    static track tr;
    static edges e;
    memset(&e, 0, sizeof e);
    track_params p = base();
    track_init(&tr, &p);
    bool g0 = track_gate_blocked(&tr, 0), g1 = track_gate_blocked(&tr, 1);
    unsigned n0 = tr.n;
    printf("  at t = 0: %u parts, gates %d %d\n", n0, g0, g1);
    assert_int_equal(n0, 17); /* heads at 200, 188, ..., 8 */
    run(&tr, &e, 25, 0, 0, 250, 1e-3);
    track_figures f;
    track_get_figures(&tr, &f);
    printf("  25 s, drive off: delivered %llu, lost %llu, starved %llu (%.1f s), gate edges %llu %llu\n",
           (unsigned long long)f.delivered, (unsigned long long)f.lost, (unsigned long long)f.starved, f.starved_s,
           (unsigned long long)f.gate_edges[0], (unsigned long long)f.gate_edges[1]);
    /* only the part at the end is taken (at t = 0, hence one gate change
     * if it covered the gate: 194..200 does not cover 190) */
    assert_int_equal(f.delivered, 1);
    assert_int_equal(f.lost, 0);
    assert_int_equal(f.supplied, 17);
    assert_int_equal(tr.n, 16);
    assert_int_equal(e.n[0] + e.n[1], 0);
    assert_int_equal(track_gate_blocked(&tr, 0), g0);
    /* the next take (3 s) starves until the phase ends (5 s), and so does
     * the first of each later phase (10-15 s, 20-25 s) */
    assert_int_equal(f.starved, 3);
    assert_true(fabs(f.starved_s - 12) < 0.01);
    assert_int_equal(f.queue, 0);
}

static void test_free_flow(void **state)
{
    (void)state;
    static track tr;
    static edges e;
    memset(&e, 0, sizeof e);
    track_params p = base();
    p.rate_per_min = 600; /* 10 parts/s on demand: faster than the supply */
    p.off_s = 0;
    const double v = 7.0; /* mm/s: a part every 12 / 7 s */
    track_init(&tr, &p);
    run(&tr, &e, 120, v, 0, 250, 25e-6);
    track_figures f;
    track_get_figures(&tr, &f);
    printf("  120 s at %.1f mm/s: delivered %llu, lost %llu, queue max %u, starved %llu, gate speed %.6f mm/s "
           "(%llu parts), %.3f parts/min\n",
           v, (unsigned long long)f.delivered, (unsigned long long)f.lost, f.queue_max, (unsigned long long)f.starved,
           f.gate_speed_mm_s, (unsigned long long)f.gate_speed_parts, f.parts_per_min);
    assert_int_equal(f.lost, 0);
    assert_true(f.queue_max <= 1);             /* the part being taken */
    assert_true(f.starved + 2 >= f.delivered); /* each part waited for */
    assert_true(fabs(f.gate_speed_mm_s - v) < 1e-6 * v);
    assert_true(f.gate_speed_parts >= 16);
    /* the supply's rate is delivered: v / pitch parts per second */
    assert_true(fabs(f.parts_per_min - 60 * v / p.pitch_mm) < 60.0 / 30 + 1e-9);
    /* at each gate, leading edges pitch / v apart, each blocked part_length / v */
    for (unsigned g = 0; g < 2; g++) {
        assert_true(e.n[g] > 40);
        for (unsigned k = 2; k + 1 < e.n[g]; k++) {
            if (e.level[g][k] && e.level[g][k - 2]) {
                assert_true(fabs(e.t[g][k] - e.t[g][k - 2] - p.pitch_mm / v) < 1e-6);
            }
            if (e.level[g][k] && !e.level[g][k + 1]) {
                assert_true(fabs(e.t[g][k + 1] - e.t[g][k] - p.part_length_mm / v) < 1e-6);
            }
        }
    }
    /* conservation */
    assert_int_equal(f.supplied, f.delivered + f.on_track);
    assert_int_equal(f.supplied + f.lost, tr.next_id);
}

static void test_queue_and_loss(void **state)
{
    (void)state;
    static track tr;
    static edges e;
    memset(&e, 0, sizeof e);
    track_params p = base();
    p.rate_per_min = 6; /* one every 10 s, while the supply brings one every 1.7 s */
    p.off_s = 0;
    const double v = 7.0;
    track_init(&tr, &p);
    run(&tr, &e, 200, v, 0, 250, 1e-4);
    track_figures f;
    track_get_figures(&tr, &f);
    printf("  200 s, consumer 6/min: delivered %llu, lost %llu, queue max %u, full events %llu, on track %u, "
           "gate speed %.3f (%llu parts)\n",
           (unsigned long long)f.delivered, (unsigned long long)f.lost, f.queue_max, (unsigned long long)f.full_events,
           f.on_track, f.gate_speed_mm_s, (unsigned long long)f.gate_speed_parts);
    /* the whole track standing: 200 / 6 = 33 parts and the one whose head
     * is on the track */
    assert_true(f.queue_max >= 33 && f.queue_max <= 34);
    assert_int_equal(f.full_events, 1);
    assert_true(f.lost > 0);
    assert_int_equal(f.starved, 0);
    assert_true(fabs((double)f.delivered - 200.0 / 10) <= 1);
    assert_int_equal(f.supplied, f.delivered + f.on_track);
    assert_int_equal(f.supplied + f.lost, tr.next_id);
    /* offered: the supply's whole stream, v t / pitch and those at t = 0 */
    double offered = v * 200 / p.pitch_mm + 17;
    assert_true(fabs((double)tr.next_id - offered) <= 1.5);
    /* once full, every part offered beyond what the consumer frees is lost */
    assert_true((double)f.lost > offered - f.on_track - (double)f.delivered - 1.5);
    /* gate speed: only the parts that ran through freely, before the queue reached gate2 */
    assert_true(f.gate_speed_parts == 0 || fabs(f.gate_speed_mm_s - v) < 1e-6);
}

static void test_vibration_chatter(void **state)
{
    (void)state;
    static track tr, tr2;
    static edges e, e2;
    memset(&e, 0, sizeof e);
    memset(&e2, 0, sizeof e2);
    track_params p = base();
    p.rate_per_min = 600;
    p.off_s = 0;
    /* 2 mm/s on a platform moving 16 um at 250 Hz: 8 um forward per
     * cycle against 32 um to and fro, so a part crosses a gate over a few
     * cycles */
    const double v = 2.0, amp = 0.016;
    track_init(&tr, &p);
    run(&tr, &e, 90, v, amp, 250, 25e-6);
    track_figures f;
    track_get_figures(&tr, &f);
    unsigned leading = 0;
    for (unsigned k = 1; k < e.n[0]; k++) {
        leading += e.level[0][k] && !e.level[0][k - 1];
    }
    printf("  2 mm/s with 16 um of vibration: %u changes of the track-end gate (%u to blocked), gate speed %.4f "
           "mm/s (%llu parts)\n",
           e.n[0], leading, f.gate_speed_mm_s, (unsigned long long)f.gate_speed_parts);
    /* 90 s: 15 passages, each of its two edges chattering */
    assert_true(e.n[0] > 4 * 15 && leading > 2 * 15);
    assert_true(f.gate_speed_parts >= 1);
    assert_true(fabs(f.gate_speed_mm_s - v) < 0.01 * v);
    /* the same run again: the same edges */
    track_init(&tr2, &p);
    run(&tr2, &e2, 90, v, amp, 250, 25e-6);
    assert_int_equal(e.n[0], e2.n[0]);
    assert_int_equal(e.n[1], e2.n[1]);
    assert_memory_equal(e.t[0], e2.t[0], e.n[0] * sizeof e.t[0][0]);
}

/* ---- on host-sim, with the firmware's inputs ---- */

static void test_on_host_sim(void **state)
{
    (void)state;
    static track_params p;
    p = base();
    p.rate_per_min = 600;
    p.off_s = 0;
    sim_options o;
    sim_default_options(&o);
    o.track = &p;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fail_msg("sim_init: %s", err);
    }
    /* levels at power-on: the gates as the track holds them */
    assert_int_equal((g_hw.io_in >> HAL_IO_IN_GATE1) & 1u, track_gate_blocked(sim_track(), 0));
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(40000 * 40);
    track_figures f;
    track_get_figures(sim_track(), &f);
    sim_figures sf;
    sim_figures_over(1.0, &sf);
    io_stats s;
    io_get_stats(&s);
    double v_true = plant_part_x(sim_plant()) * 1e3 / sim_time();
    printf("  host-sim 150 V / 250 Hz, 40 s: true %.4f mm/s (mean), gates %.4f mm/s (%llu parts), track-end gate "
           "%llu raw changes, firmware: %u edges at GATE1, %u at GATE2, %u glitches\n",
           v_true, f.gate_speed_mm_s, (unsigned long long)f.gate_speed_parts, (unsigned long long)f.gate_edges[0],
           s.edges_in[HAL_IO_IN_GATE1], s.edges_in[HAL_IO_IN_GATE2], s.glitches);
    assert_true(f.gate_speed_parts >= 5);
    assert_true(fabs(f.gate_speed_mm_s - sf.true_speed * 1e3) < 0.01 * sf.true_speed * 1e3);
    /* each passage once in the firmware (a leading and a trailing edge),
     * however often the raw gate changed: every part that reached the gate
     * was taken at once (the consumer waits for each) */
    assert_true(f.gate_edges[0] > s.edges_in[HAL_IO_IN_GATE1]);
    assert_true(abs((int)s.edges_in[HAL_IO_IN_GATE1] - 2 * (int)f.delivered) <= 2);
    assert_int_equal(s.glitches, 0);
    assert_int_equal(s.lost, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_file),
        cmocka_unit_test(test_drive_off),
        cmocka_unit_test(test_free_flow),
        cmocka_unit_test(test_queue_and_loss),
        cmocka_unit_test(test_vibration_chatter),
        cmocka_unit_test(test_on_host_sim),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
