/* machine.c - see machine.h. */
#include "host-sim/machine.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "firmware/app/io.h"
#include "firmware/app/track_control.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/plant/sim.h"

static const struct {
    const char *name;
    unsigned input;
} INPUTS[] = {
    {"gate1", HAL_IO_IN_GATE1},     {"gate2", HAL_IO_IN_GATE2},     {"enable", HAL_IO_IN_ENABLE},
    {"recipe0", HAL_IO_IN_RECIPE0}, {"recipe1", HAL_IO_IN_RECIPE1},
};

static int bad(const scn_step *st, const char *path, const char *msg)
{
    fprintf(stderr, "%s:%d: %s %s: %s\n", path, st->line, st->cmd, st->what, msg);
    return -1;
}

static int on_off(const char *w)
{
    return !strcmp(w, "on") ? 1 : !strcmp(w, "off") ? 0 : -1;
}

static void failed(const scn_step *st, const char *path, int *failures, const char *got, const char *want)
{
    (*failures)++;
    fprintf(stderr, "%s:%d: at %.3f s: expect %s %s failed: got %s\n", path, st->line, sim_time(), st->what, want, got);
}

/* expect <track figure> MIN MAX (counts) or VALUE TOL% (rates) */
static int track_expect(const scn_step *st, const char *path, int *failures)
{
    static const char *const WORDS[] = {"parts-delivered", "parts-lost",    "track-full-events", "queue-max",
                                        "starved",         "parts-per-min", "gate-speed"};
    const char *w = st->what;
    int k = 0;
    while (k < 7 && strcmp(w, WORDS[k]) != 0) {
        k++;
    }
    if (k == 7) {
        return 0;
    }
    const track *tr = sim_track();
    if (!tr) {
        return bad(st, path, "needs a track (--track FILE)");
    }
    track_figures f;
    track_get_figures(tr, &f);
    const double got = k == 0   ? (double)f.delivered
                       : k == 1 ? (double)f.lost
                       : k == 2 ? (double)f.full_events
                       : k == 3 ? (double)f.queue_max
                       : k == 4 ? (double)f.starved
                       : k == 5 ? f.parts_per_min
                                : f.gate_speed_mm_s;
    const bool range = k < 5;
    double a = st->args[0], b = st->args[1];
    bool ok = range ? got >= a && got <= b : got >= 0 && fabs(got - a) <= fabs(a) * b / 100 + 1e-12;
    if (!ok) {
        char g[64], want[64];
        snprintf(g, sizeof g, "%.4f", got);
        if (range) {
            snprintf(want, sizeof want, "in [%g, %g]", a, b);
        } else {
            snprintf(want, sizeof want, "%g within %g %%", a, b);
        }
        failed(st, path, failures, g, want);
    }
    return 1;
}

int machine_step(const scn_step *st, const char *path, int *failures)
{
    const char *c = st->cmd, *w = st->what;
    if (!strcmp(c, "input")) {
        double v = st->args[0];
        if (!strcmp(w, "enable")) {
            if (v != 0 && v != 1) {
                return bad(st, path, "0 or 1");
            }
            sim_set_input(HAL_IO_IN_ENABLE, v != 0);
        } else if (!strcmp(w, "recipe")) {
            if (v != floor(v) || v < 0 || v > 3) {
                return bad(st, path, "0..3 (the two select inputs' binary value)");
            }
            sim_set_input(HAL_IO_IN_RECIPE0, ((int)v & 1) != 0);
            sim_set_input(HAL_IO_IN_RECIPE1, ((int)v & 2) != 0);
        } else {
            return 0;
        }
        return 1;
    }
    if (!strcmp(c, "inject") && (!strcmp(w, "gate1") || !strcmp(w, "gate2"))) {
        if (sim_inject_gate(w[4] == '1' ? 0u : 1u, st->word, st->nargs, st->args)) {
            return bad(st, path, "ok, blocked, clear or chatter PERIOD_MS (0.1..10000)");
        }
        return 1;
    }
    if (strcmp(c, "expect") != 0) {
        return 0;
    }
    if (!strcmp(w, "ready") || !strcmp(w, "hopper")) {
        int want = on_off(st->word);
        if (want < 0) {
            return bad(st, path, "on or off");
        }
        unsigned bit = !strcmp(w, "ready") ? HAL_IO_OUT_READY : HAL_IO_OUT_HOPPER;
        int got = (int)((hal_io_outputs() >> bit) & 1u);
        if (got != want) {
            failed(st, path, failures, got ? "on" : "off", st->word);
        }
        return 1;
    }
    for (size_t i = 0; i < sizeof INPUTS / sizeof INPUTS[0]; i++) {
        if (!strcmp(w, INPUTS[i].name)) {
            int want = on_off(st->word);
            if (want < 0) {
                return bad(st, path, "on or off (the firmware's debounced level)");
            }
            int got = io_level(INPUTS[i].input);
            if (got != want) {
                failed(st, path, failures, got ? "on" : "off", st->word);
            }
            return 1;
        }
    }
    return track_expect(st, path, failures);
}

void machine_json(json_writer *j)
{
    uint32_t out = hal_io_outputs();
    json_bool(j, "ready_output", (out >> HAL_IO_OUT_READY) & 1u);
    json_bool(j, "hopper_output", (out >> HAL_IO_OUT_HOPPER) & 1u);
    track_control_status ts;
    track_control_get(&ts);
    json_bool(j, "track_full", ts.full);
    json_bool(j, "track_sensor_stuck", ts.stuck);
    json_int(j, "track_full_reports", (long)ts.full_events);
    io_stats s;
    io_get_stats(&s);
    json_int(j, "io_inputs", (long)s.levels);
    json_int(j, "io_edges", (long)s.edges);
    json_int(j, "io_glitches", (long)s.glitches);
    json_int(j, "io_lost", (long)s.lost);
    char uid[2 * HAL_UID_BYTES + 1];
    for (int i = 0; i < HAL_UID_BYTES; i++) {
        snprintf(uid + 2 * i, 3, "%02x", g_hw.uid[i]);
    }
    json_str(j, "uid", uid);
    const track *tr = sim_track();
    if (!tr) {
        return;
    }
    track_figures f;
    track_get_figures(tr, &f);
    json_int(j, "parts_delivered", (long)f.delivered);
    json_int(j, "parts_lost", (long)f.lost);
    json_int(j, "queue_max", (long)f.queue_max);
    json_int(j, "track_full_events", (long)f.full_events);
    json_num(j, "parts_per_min", f.parts_per_min);
    json_num(j, "gate_speed_mm_s", f.gate_speed_mm_s >= 0 ? f.gate_speed_mm_s : NAN);
    json_int(j, "gate_speed_parts", (long)f.gate_speed_parts);
    json_int(j, "consumer_starved", (long)f.starved);
    json_num(j, "consumer_starved_s", f.starved_s);
    json_int(j, "parts_on_track", (long)f.on_track);
    json_int(j, "parts_supplied", (long)f.supplied);
    json_int(j, "gate_edges", (long)f.gate_edges[0]);
    json_int(j, "gate2_edges", (long)f.gate_edges[1]);
}
