/* scenario_expect.c - see scenario_expect.h: the expect lines. */
#include "host-sim/scenario_expect.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/plant/sim.h"

/* What a check needs of the run: the scenario's path, the failures so
 * far, the last command's result. */
typedef struct {
    const char *scn_path;
    int failures;
    int last_reject;
} expect_ctx;

static void check(expect_ctx *rc, const scn_step *st, int ok, double got, double want, const char *unit)
{
    if (!ok) {
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect %s failed: got %.4f %s, want %.4f %s\n", rc->scn_path, st->line,
                sim_time(), st->what, got, unit, want, unit);
    }
}

static int rel_ok(double got, double want, double tol_pct)
{
    return fabs(got - want) <= fabs(want) * tol_pct / 100 + 1e-12;
}

/* ---- the identification sweep's scenario lines ---- */

static const char *const SWEEP_STATUS[] = {"done", "no-peak", "aborted"};
static const char *const SWEEP_REASON[] = {"none", "stop", "fault", "host-timeout", "acceleration-limit", "sensor"};

static int sweep_word(const char *const *names, int n, const char *w)
{
    for (int i = 0; i < n; i++) {
        if (!strcmp(names[i], w)) {
            return i;
        }
    }
    return -1;
}

/* expect sweep running|done|no-peak|aborted */
static int sweep_expect_status(expect_ctx *rc, const scn_step *st, const sweep_result *r)
{
    int want = !strcmp(st->word, "running") ? 3 : sweep_word(SWEEP_STATUS, 3, st->word);
    if (want < 0) {
        return fprintf(stderr, "%s:%d: unknown sweep status '%s'\n", rc->scn_path, st->line, st->word), -1;
    }
    int got = sweep_active() ? 3 : r->status < 3 ? r->status : 2;
    if (got != want) {
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect sweep %s failed: got %s\n", rc->scn_path, st->line, sim_time(),
                st->word, got == 3 ? "running" : SWEEP_STATUS[got]);
    }
    return 0;
}

/* expect sweep* ; returns -1 for an unknown word */
static int sweep_expect(expect_ctx *rc, const scn_step *st)
{
    sweep_result r;
    sweep_last_result(&r);
    const char *w = st->what;
    if (!strcmp(w, "sweep")) {
        return sweep_expect_status(rc, st, &r);
    }
    if (!strcmp(w, "sweep-reason")) {
        int want = sweep_word(SWEEP_REASON, 6, st->word);
        if (want < 0) {
            return fprintf(stderr, "%s:%d: unknown sweep reason '%s'\n", rc->scn_path, st->line, st->word), -1;
        }
        if (r.reason != want) {
            rc->failures++;
            fprintf(stderr, "%s:%d: at %.3f s: expect sweep-reason %s failed: got %s\n", rc->scn_path, st->line,
                    sim_time(), st->word, r.reason < 6 ? SWEEP_REASON[r.reason] : "unknown");
        }
    } else if (!strcmp(w, "sweep-resonance")) {
        check(rc, st, rel_ok(r.resonance_cHz / 100.0, st->args[0], st->args[1]), r.resonance_cHz / 100.0, st->args[0],
              "Hz");
    } else {
        check(rc, st, r.points == llround(st->args[0]), r.points, st->args[0], "points");
    }
    return 0;
}

/* expect reject REASON: the last command's result */
static int expect_reject(expect_ctx *rc, const scn_step *st)
{
    int want = parse_reject(st->word);
    if (want < 0) {
        return fprintf(stderr, "%s:%d: unknown reason '%s'\n", rc->scn_path, st->line, st->word), -1;
    }
    if (rc->last_reject != want) {
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect reject %s failed: got %s\n", rc->scn_path, st->line, sim_time(),
                st->word, name_reject((unsigned)rc->last_reject));
    }
    return 0;
}

/* expect state NAME */
static int expect_state(expect_ctx *rc, const scn_step *st, const sup_status *s)
{
    int want = parse_state(st->word);
    if (want < 0) {
        return fprintf(stderr, "%s:%d: unknown state '%s'\n", rc->scn_path, st->line, st->word), -1;
    }
    if ((int)s->state != want) {
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect state %s failed: got %s\n", rc->scn_path, st->line, sim_time(),
                st->word, name_state(s->state));
    }
    return 0;
}

/* expect fault NAME|none */
static int expect_fault(expect_ctx *rc, const scn_step *st, const sup_status *s)
{
    int32_t bit = parse_fault(st->word);
    if (bit < 0) {
        return fprintf(stderr, "%s:%d: unknown fault '%s'\n", rc->scn_path, st->line, st->word), -1;
    }
    /* "none": no fault; a notice (config-reset) is not one */
    if (bit ? !(s->faults & bit) : (s->faults & ~SUP_NOTICE_MASK) != 0) {
        char buf[128];
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect fault %s failed: faults are %s\n", rc->scn_path, st->line, sim_time(),
                st->word, name_faults(s->faults, buf, sizeof buf));
    }
    return 0;
}

/* expect no-fault NAME: that bit clear (others may be set) */
static int expect_no_fault(expect_ctx *rc, const scn_step *st, const sup_status *s)
{
    int32_t bit = parse_fault(st->word);
    if (bit <= 0) {
        return fprintf(stderr, "%s:%d: unknown fault '%s'\n", rc->scn_path, st->line, st->word), -1;
    }
    if (s->faults & bit) {
        char buf[128];
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect no-fault %s failed: bits set %s\n", rc->scn_path, st->line,
                sim_time(), st->word, name_all_flags(s->faults, buf, sizeof buf));
    }
    return 0;
}

/* expect mode open-loop|speed|amplitude */
static int expect_mode(expect_ctx *rc, const scn_step *st, const reg_status *rg)
{
    static const char *const modes[] = {"open-loop", "speed", "amplitude"};
    int want = -1;
    for (int k = 0; k < 3; k++) {
        if (!strcmp(st->word, modes[k])) {
            want = k;
        }
    }
    if (want < 0) {
        return fprintf(stderr, "%s:%d: unknown mode '%s' (open-loop, speed, amplitude)\n", rc->scn_path, st->line,
                       st->word),
               -1;
    }
    if ((int)rg->mode != want) {
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect mode %s failed: got %s\n", rc->scn_path, st->line, sim_time(),
                st->word, modes[rg->mode]);
    }
    return 0;
}

/* expect flag NAME|none: a loop flag set ("none": none of the alarms) */
static int expect_flag(expect_ctx *rc, const scn_step *st, const reg_status *rg)
{
    static const struct {
        const char *name;
        unsigned bit;
    } flags[] = {{"saturated", REG_FLAG_SATURATED},
                 {"guard-limited", REG_FLAG_GUARD_LIMITED},
                 {"sensor-fallback", REG_FLAG_SENSOR_FALLBACK},
                 {"tracked", REG_FLAG_TRACKED_VALID},
                 {"model-disagrees", REG_FLAG_MODEL_DISAGREES},
                 {"plant-changed", REG_FLAG_PLANT_CHANGED},
                 {"none", 0}};
    const int nflags = (int)(sizeof flags / sizeof flags[0]);
    int k = 0;
    while (k < nflags && strcmp(st->word, flags[k].name) != 0) {
        k++;
    }
    if (k == nflags) {
        return fprintf(stderr,
                       "%s:%d: unknown flag '%s' (saturated, guard-limited, sensor-fallback, "
                       "tracked, model-disagrees, plant-changed, none)\n",
                       rc->scn_path, st->line, st->word),
               -1;
    }
    bool ok = flags[k].bit ? (rg->flags & flags[k].bit) != 0
                           : (rg->flags & (REG_FLAG_SATURATED | REG_FLAG_GUARD_LIMITED | REG_FLAG_SENSOR_FALLBACK |
                                           REG_FLAG_MODEL_DISAGREES | REG_FLAG_PLANT_CHANGED)) == 0;
    if (!ok) {
        rc->failures++;
        fprintf(stderr, "%s:%d: at %.3f s: expect flag %s failed: flags 0x%x\n", rc->scn_path, st->line, sim_time(),
                st->word, rg->flags);
    }
    return 0;
}

/* expect speed|true-speed|reported-speed|amplitude|true-amplitude|distance
 * VALUE TOL% [WINDOW_S] */
static void expect_figure(expect_ctx *rc, const scn_step *st)
{
    const char *w = st->what;
    sim_figures f;
    double win = st->nargs > 2 ? st->args[2] : 0.5;
    sim_figures_over(win, &f);
    double got = 0, want = st->args[0], tol = st->args[1];
    if (!strcmp(w, "speed")) {
        got = f.est_speed * 1e3;
    } else if (!strcmp(w, "true-speed")) {
        got = f.true_speed * 1e3;
    } else if (!strcmp(w, "reported-speed")) {
        sup_status ss;
        sup_get_status(&ss);
        got = regulator_reported_speed(&ss) / 100.0; /* what Status carries now */
    } else if (!strcmp(w, "amplitude")) {
        got = f.obs_amplitude * 1e6;
    } else if (!strcmp(w, "true-amplitude")) {
        got = f.true_amplitude * 1e6;
    } else {
        got = f.true_distance * 1e3;
    }
    check(rc, st, rel_ok(got, want, tol), got, want, "");
}

/* every expect line but the sweep's: the supervisor's status, the closed
 * loop's (mode, flag, resonance), the figures */
static int expect_now(expect_ctx *rc, const scn_step *st)
{
    sup_status s;
    sup_get_status(&s);
    const char *w = st->what;
    if (!strcmp(w, "reject")) {
        return expect_reject(rc, st);
    }
    if (!strcmp(w, "state")) {
        return expect_state(rc, st, &s);
    }
    if (!strcmp(w, "fault")) {
        return expect_fault(rc, st, &s);
    }
    if (!strcmp(w, "no-fault")) {
        return expect_no_fault(rc, st, &s);
    }
    if (!strcmp(w, "outputs")) {
        int want = !strcmp(st->word, "on");
        if (g_hw.enabled != want) {
            rc->failures++;
            fprintf(stderr, "%s:%d: at %.3f s: expect outputs %s failed\n", rc->scn_path, st->line, sim_time(),
                    st->word);
        }
    } else if (!strcmp(w, "voltage")) {
        double tol = st->nargs > 1 ? st->args[1] : 0.05;
        check(rc, st, fabs(s.voltage_dV / 10.0 - st->args[0]) <= tol, s.voltage_dV / 10.0, st->args[0], "V");
    } else if (!strcmp(w, "freq")) {
        double tol = st->nargs > 1 ? st->args[1] : 0.01;
        check(rc, st, fabs(s.freq_cHz / 100.0 - st->args[0]) <= tol + 1e-9, s.freq_cHz / 100.0, st->args[0], "Hz");
    } else if (!strcmp(w, "mode") || !strcmp(w, "flag") || !strcmp(w, "resonance")) {
        /* the closed loop and the tracked resonance */
        reg_status rg;
        regulator_get(&rg);
        if (!strcmp(w, "mode")) {
            return expect_mode(rc, st, &rg);
        }
        if (!strcmp(w, "flag")) {
            return expect_flag(rc, st, &rg);
        }
        double got = rg.resonance_cHz / 100.0;
        check(rc, st, rel_ok(got, st->args[0], st->args[1]), got, st->args[0], "Hz");
    } else {
        expect_figure(rc, st);
    }
    return 0;
}

int scenario_expect(const scn_step *st, const char *path, int last_reject, int *failures)
{
    expect_ctx rc = {.scn_path = path, .failures = *failures, .last_reject = last_reject};
    int r = !strncmp(st->what, "sweep", 5) ? sweep_expect(&rc, st) : expect_now(&rc, st);
    *failures = rc.failures;
    return r;
}
