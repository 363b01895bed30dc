/* host-sim: the feeder firmware's control loop on a simulated feeder.
 *
 *   host-sim [--params FILE] [--plant-params FILE] [--tick-hz N]
 *            (--voltage V --freq F [--ramp-ms R] --seconds S | --scenario FILE [--seconds S])
 *            [--sensor none|accel] [--noise LSB] [--seed N] [--pwm-counts N]
 *            [--until-distance-mm X] [--progress] [--trace FILE.csv [--trace-every N]] [--json]
 *            [--realtime] [--track FILE.ini]
 *   host-sim --help                     every option (HELP below)
 *   host-sim --can socketcan:IFACE|slcan-tcp:HOST:PORT|slcan-pty [--node N[,N..]] [--nodes N] [--can-log FILE]
 *            [--seconds S] [--json]
 *            [--params ...] [--tick-hz ...] [--sensor ...] [--noise ...] [--seed ...] [--bus-v V]
 *            [--scratch-out FILE] [--port-file FILE]
 *
 * With --can: commanded over CAN, in real time (can_bridge.c), until
 * SIGINT/SIGTERM or --seconds. The block transfer's scratch target (15,
 * scratch_sink.h) is registered; at the end a line gives its committed
 * bytes' length and CRC-32, and --scratch-out writes them to FILE. With
 * --json the banner and the summary go to stderr: stdout is the JSON
 * alone. --nodes N: N feeders on one bus, one process each (nodes.h).
 * --port-file FILE: once the port is open, its port number (slcan-tcp),
 * pty path (slcan-pty) or interface (socketcan) is written to FILE, whole
 * (a temporary file renamed): what a script waits for (can_bridge.h).
 *
 * Virtual time, as fast as the machine allows (--realtime: paced to the
 * wall clock, 1 ms at a time). Bad arguments: one line on
 * stderr, exit status 2. A failed scenario check: exit status 1. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "firmware/store/config.h"
#include "firmware/store/config_store.h"
#include "firmware/tick/control.h"
#include "firmware/app/protocol.h"
#include "firmware/proto/protocol.h"
#include "firmware/app/feed_rate.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"
#include "firmware/proto/transfer.h"
#include "model/cli/args.h"
#include "model/cli/json.h"
#include "host-sim/can_bridge.h"
#include "host-sim/machine.h"
#include "host-sim/nodes.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/plant/scenario.h"
#include "host-sim/scratch_sink.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

/* --help: every option the parser below accepts (tests/cli/test_host_sim.sh
 * checks that against the option table). */
static const char HELP[] =
    "usage: host-sim [--params FILE] [--plant-params FILE] [--tick-hz N]\n"
    "                (--voltage V --freq F [--ramp-ms R] --seconds S | --scenario FILE [--seconds S])\n"
    "                [--sensor none|accel] [--noise LSB] [--seed N] [--pwm-counts N] [--bus-v V]\n"
    "                [--until-distance-mm X] [--progress] [--trace FILE.csv [--trace-every N]] [--json]\n"
    "                [--realtime] [--track FILE.ini]\n"
    "       host-sim --can socketcan:IFACE|slcan-tcp:HOST:PORT|slcan-pty [--node N] [--can-log FILE] [--seconds S]\n"
    "                [--json] [--nodes N]\n"
    "                [--scratch-out FILE] [--port-file FILE]\n"
    "                [--params ...] [--plant-params ...] [--tick-hz ...] [--sensor ...] [--noise ...]\n"
    "                [--seed ...] [--pwm-counts ...] [--bus-v ...]\n"
    "       host-sim --help\n"
    "The feeder firmware's control loop on a simulated feeder, in virtual time (as fast as the machine\n"
    "allows) or, with --can, commanded over CAN in real time.\n"
    "  --params FILE          the feeder's parameters, which the firmware's coefficients come from\n"
    "                         (default model/params/chao2007.ini)\n"
    "  --plant-params FILE    the simulated feeder's own parameters, if not those (a model mismatch)\n"
    "  --tick-hz N            the control tick rate, a multiple of 1000 Hz (default 40000)\n"
    "  --voltage V            drive amplitude, V (>= 0), with --freq: SetDrive + Enable at t = 0\n"
    "  --freq F               drive frequency, Hz (> 0)\n"
    "  --ramp-ms R            ramp time of that SetDrive, ms (>= 0, default 0)\n"
    "  --seconds S            how long to run, s of feeder time (0, 100000]; with --can, then exit\n"
    "  --scenario FILE        a timed script of commands, injections and checks (tests/scenarios/)\n"
    "  --sensor none|accel    the motion sensor mode (the configuration's sensor_mode)\n"
    "  --noise LSB            accelerometer noise, ADC counts rms (>= 0)\n"
    "  --seed N               the noise generator's seed, 0..2147483647\n"
    "  --pwm-counts N         duties quantised to a PWM period of N counts (0..65536; 0: not quantised)\n"
    "  --bus-v V              the DC bus, V (0, 1000)\n"
    "  --until-distance-mm X  stop when the part has travelled X mm\n"
    "  --progress             a progress line every 0.5 s of feeder time, on stderr\n"
    "  --trace FILE.csv       a CSV row per --trace-every ticks (default every tick)\n"
    "  --trace-every N        1..1000000\n"
    "  --json                 the summary as one JSON object (with --can: at the end of the real-time\n"
    "                         run, at --seconds, SIGTERM or SIGINT)\n"
    "  --realtime             pace the simulation to the wall clock\n"
    "  --track FILE.ini       the track: parts supplied, queueing at the end, a consumer, light gates on\n"
    "                         the digital inputs (host-sim/plant/track.h; --json adds its figures)\n"
    "  --can SPEC             commanded over CAN in real time until SIGINT/SIGTERM or --seconds:\n"
    "                         socketcan:IFACE, slcan-tcp:HOST:PORT (PORT 0: any free one, printed),\n"
    "                         slcan-pty (its path printed); SLCAN frames are paced at the bus's bit rate\n"
    "  --node N[,N...]        with --can: the node id, 1..63 (default 1); with --nodes one id for every\n"
    "                         feeder (as factory-fresh ones) or one per feeder (default 1..N)\n"
    "  --nodes N              with --can: N feeders (1..8) on one bus, one process each, each its own\n"
    "                         unique id; --json then prints one array of their objects\n"
    "  --can-log FILE         with --can: every frame on the bus with its feeder time, and the drive's state\n"
    "                         changes (can_bridge.h), written line by line\n"
    "  --scratch-out FILE     with --can: the block transfer's scratch target (15) saved at the end (its\n"
    "                         length and CRC-32 are printed anyway)\n"
    "  --port-file FILE       with --can: once the port is open, its port number (slcan-tcp), pty path\n"
    "                         (slcan-pty) or interface (socketcan) and a newline, written whole (renamed)\n"
    "  --help, -h             this text\n"
    "Exit status: 0 done, 1 a scenario check failed, 2 bad arguments (one line on stderr).\n";

static int fail(const char *msg)
{
    fprintf(stderr, "host-sim: %s\n", msg);
    return 2;
}

static const char *opt_value(arg_opt *opts, size_t n, const char *name)
{
    arg_opt *o = args_get(opts, n, name);
    return o->given ? o->value : NULL;
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
    FILE *trace;
    unsigned trace_every;
    int last_reject;
    int failures;
    const char *scn_path;
    double realtime_wall0; /* > 0: --realtime, the wall clock at t = 0 */
} run_ctx;

/* --realtime: waits until the wall clock has caught up with virtual time. */
static void pace(const run_ctx *rc)
{
    double ahead = sim_time() - (wall_s() - rc->realtime_wall0);
    if (ahead > 0) {
        struct timespec ts = {(time_t)ahead, (long)((ahead - (double)(time_t)ahead) * 1e9)};
        nanosleep(&ts, NULL);
    }
}

static void trace_row(run_ctx *rc)
{
    sim_sample s;
    sim_sample_now(&s);
    sup_status st;
    sup_get_status(&st);
    const plant *pl = sim_plant();
    double z_platform = s.tip_true * pl->sin_a;
    fprintf(rc->trace, "%.7f,%s,%.4f,%.4f,%.4f,%.3f,%.5f,%.5f,%.4f,%.4f,%.6f,%.4f,%.4f,%s,%d,%.5f,%.5f,%.4f\n", s.t,
            name_state(st.state), s.v_cmd, s.v_beam[0], s.v_beam[1], s.bus_V, s.tip_true * 1e6, s.tip_obs * 1e6,
            s.accel_true, s.accel_meas, s.x_true * 1e3, s.speed_est * 1e3, s.gamma_est,
            s.stage_true == PART_STICK ? "stick" : "flight", s.stage_est, z_platform * 1e6,
            (z_platform + pl->part.gap) * 1e6, st.distance_um * 1e-3);
}

/* Runs until virtual time t (s), tracing and watching the distance. */
static void run_to(run_ctx *rc, double t, double until_m, int progress, double *reached_at)
{
    uint64_t target = (uint64_t)llround(t * control()->c->tick_hz);
    double next_progress = floor(sim_time() * 2 + 1) / 2;
    while (sim_ticks() < target) {
        uint64_t chunk = rc->trace ? rc->trace_every : 40;
        if (sim_ticks() + chunk > target) {
            chunk = target - sim_ticks();
        }
        sim_run(chunk);
        if (rc->realtime_wall0 > 0) {
            pace(rc);
        }
        if (rc->trace) {
            trace_row(rc);
        }
        if (until_m > 0 && *reached_at < 0 && plant_part_x(sim_plant()) >= until_m) {
            *reached_at = sim_time();
            return;
        }
        if (progress && sim_time() >= next_progress) {
            sim_sample s;
            sim_sample_now(&s);
            sup_status st;
            sup_get_status(&st);
            fprintf(stderr, "  t = %6.2f s  %-8s %6.1f V %7.2f Hz  part at %6.2f mm  speed est %6.2f mm/s\n", s.t,
                    name_state(st.state), st.voltage_dV / 10.0, st.freq_cHz / 100.0, s.x_true * 1e3, s.speed_est * 1e3);
            next_progress += 0.5;
        }
    }
}

static void check(run_ctx *rc, const scn_step *st, int ok, double got, double want, const char *unit)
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

/* sweep [F0 F1 STEP DWELL_MS VOLTS]: 0 or omitted = the default. */
static void sweep_step(run_ctx *rc, const scn_step *st)
{
    double a[5] = {0};
    for (int k = 0; k < st->nargs && k < 5; k++) {
        a[k] = st->args[k];
    }
    double dwell4 = a[3] / 4, half_v = a[4] * 2;
    for (int k = 0; k < 5; k++) {
        if (a[k] < 0) {
            rc->last_reject = FW_OUT_OF_RANGE;
            return;
        }
    }
    if (a[0] > 655.35 || a[1] > 655.35 || a[2] > 655.35 || dwell4 > 255 || half_v > 255 ||
        fabs(dwell4 - round(dwell4)) > 1e-9 || fabs(half_v - round(half_v)) > 1e-9) {
        rc->last_reject = FW_OUT_OF_RANGE; /* the frame could not carry it */
        return;
    }
    sweep_request q = {(uint16_t)llround(a[0] * 100), (uint16_t)llround(a[1] * 100), (uint16_t)llround(a[2] * 100),
                       (uint8_t)llround(dwell4), (uint8_t)llround(half_v)};
    rc->last_reject = sweep_start(&q);
}

/* expect sweep running|done|no-peak|aborted */
static int sweep_expect_status(run_ctx *rc, const scn_step *st, const sweep_result *r)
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
static int sweep_expect(run_ctx *rc, const scn_step *st)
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

static int do_step(run_ctx *rc, const scn_step *st)
{
    int m = machine_step(st, rc->scn_path, &rc->failures); /* the inputs, gates, outputs, track */
    if (m) {
        return m < 0 ? -1 : 0;
    }
    const char *c = st->cmd;
    if (!strcmp(c, "set")) {
        double v = st->args[0], f = st->args[1], r = st->nargs > 2 ? st->args[2] : 0;
        if (v < 0 || f <= 0 || r < 0) {
            rc->last_reject = FW_OUT_OF_RANGE;
        } else {
            rc->last_reject = sup_set_drive((uint32_t)llround(v * 10), (uint32_t)llround(f * 100),
                                            (uint32_t)llround(r));
        }
        if (rc->last_reject == FW_OK) {
            regulator_stop(); /* SetDrive is the open loop (as the protocol's handler) */
        }
    } else if (!strcmp(c, "set-speed") || !strcmp(c, "set-amplitude")) {
        /* as the SetSpeed / SetAmplitude frames (0.01 units) */
        double v = st->args[0], f = st->args[1], r = st->nargs > 2 ? st->args[2] : 0;
        if (v <= 0 || v > 655.35 || f <= 0 || f > 655.35 || r < 0 || r > 60000) {
            rc->last_reject = FW_OUT_OF_RANGE;
        } else if (!strcmp(c, "set-speed")) {
            rc->last_reject = regulator_set_speed((uint32_t)llround(v * 100), (uint32_t)llround(f * 100),
                                                  (uint32_t)llround(r));
        } else {
            rc->last_reject = regulator_set_amplitude((uint32_t)llround(v * 100), (uint32_t)llround(f * 100),
                                                      (uint32_t)llround(r));
        }
    } else if (!strcmp(c, "set-rate")) {
        /* as the SetFeedRate frame (0.01 parts/min) */
        double v = st->args[0], f = st->args[1], r = st->nargs > 2 ? st->args[2] : 0;
        if (v <= 0 || v > 600 || f <= 0 || f > 655.35 || r < 0 || r > 60000) {
            rc->last_reject = FW_OUT_OF_RANGE;
        } else {
            rc->last_reject = feed_rate_set((uint32_t)llround(v * 100), (uint32_t)llround(f * 100),
                                            (uint32_t)llround(r));
        }
    } else if (!strcmp(c, "start")) {
        rc->last_reject = sup_enable(true);
    } else if (!strcmp(c, "stop")) {
        rc->last_reject = sup_enable(false);
    } else if (!strcmp(c, "clear")) {
        rc->last_reject = sup_clear_faults();
    } else if (!strcmp(c, "save")) {
        rc->last_reject = cfg_save();
    } else if (!strcmp(c, "param")) {
        rc->last_reject = FW_UNKNOWN_COMMAND;
        for (uint32_t i = 0; cfg_describe(i); i++) {
            if (!strcmp(cfg_describe(i)->name, st->what)) {
                rc->last_reject = cfg_set(i, (int32_t)llround(st->args[0]));
            }
        }
    } else if (!strcmp(c, "inject")) {
        if (!strcmp(st->what, "break")) {
            sim_set_break(!strcmp(st->word, "on"));
        } else if (!strcmp(st->what, "overcurrent")) {
            sim_set_overcurrent(st->args[0]);
        } else if (!strcmp(st->what, "sensor")) {
            if (sim_inject_sensor(st->word, st->nargs, st->args)) {
                return fprintf(stderr, "%s:%d: inject sensor: unknown kind '%s' or wrong arguments\n", rc->scn_path,
                               st->line, st->word),
                       -1;
            }
        } else if (!strcmp(st->what, "stiffness")) {
            if (sim_set_stiffness(st->args[0])) {
                return fprintf(stderr, "%s:%d: inject stiffness: %g is outside (0.25, 4)\n", rc->scn_path, st->line,
                               st->args[0]),
                       -1;
            }
        } else {
            sim_set_bus_sag(st->args[0]);
        }
    } else if (!strcmp(c, "sweep")) {
        sweep_step(rc, st);
    } else if (!strcmp(c, "expect") && !strncmp(st->what, "sweep", 5)) {
        return sweep_expect(rc, st);
    } else if (!strcmp(c, "expect")) {
        sup_status s;
        sup_get_status(&s);
        const char *w = st->what;
        if (!strcmp(w, "reject")) {
            int want = parse_reject(st->word);
            if (want < 0) {
                return fprintf(stderr, "%s:%d: unknown reason '%s'\n", rc->scn_path, st->line, st->word), -1;
            }
            if (rc->last_reject != want) {
                rc->failures++;
                fprintf(stderr, "%s:%d: at %.3f s: expect reject %s failed: got %s\n", rc->scn_path, st->line,
                        sim_time(), st->word, name_reject((unsigned)rc->last_reject));
            }
        } else if (!strcmp(w, "state")) {
            int want = parse_state(st->word);
            if (want < 0) {
                return fprintf(stderr, "%s:%d: unknown state '%s'\n", rc->scn_path, st->line, st->word), -1;
            }
            if ((int)s.state != want) {
                rc->failures++;
                fprintf(stderr, "%s:%d: at %.3f s: expect state %s failed: got %s\n", rc->scn_path, st->line,
                        sim_time(), st->word, name_state(s.state));
            }
        } else if (!strcmp(w, "fault")) {
            int32_t bit = parse_fault(st->word);
            if (bit < 0) {
                return fprintf(stderr, "%s:%d: unknown fault '%s'\n", rc->scn_path, st->line, st->word), -1;
            }
            /* "none": no fault; a notice (config-reset) is not one */
            if (bit ? !(s.faults & bit) : (s.faults & ~SUP_NOTICE_MASK) != 0) {
                char buf[128];
                rc->failures++;
                fprintf(stderr, "%s:%d: at %.3f s: expect fault %s failed: faults are %s\n", rc->scn_path, st->line,
                        sim_time(), st->word, name_faults(s.faults, buf, sizeof buf));
            }
        } else if (!strcmp(w, "no-fault")) {
            int32_t bit = parse_fault(st->word);
            if (bit <= 0) {
                return fprintf(stderr, "%s:%d: unknown fault '%s'\n", rc->scn_path, st->line, st->word), -1;
            }
            if (s.faults & bit) {
                char buf[128];
                rc->failures++;
                fprintf(stderr, "%s:%d: at %.3f s: expect no-fault %s failed: bits set %s\n", rc->scn_path, st->line,
                        sim_time(), st->word, name_all_flags(s.faults, buf, sizeof buf));
            }
        } else if (!strcmp(w, "outputs")) {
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
            static const char *const modes[] = {"open-loop", "speed", "amplitude"};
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
            if (!strcmp(w, "resonance")) {
                double got = rg.resonance_cHz / 100.0;
                check(rc, st, rel_ok(got, st->args[0], st->args[1]), got, st->args[0], "Hz");
            } else if (!strcmp(w, "mode")) {
                int want = -1;
                for (int k = 0; k < 3; k++) {
                    if (!strcmp(st->word, modes[k])) {
                        want = k;
                    }
                }
                if (want < 0) {
                    return fprintf(stderr, "%s:%d: unknown mode '%s' (open-loop, speed, amplitude)\n", rc->scn_path,
                                   st->line, st->word),
                           -1;
                }
                if ((int)rg.mode != want) {
                    rc->failures++;
                    fprintf(stderr, "%s:%d: at %.3f s: expect mode %s failed: got %s\n", rc->scn_path, st->line,
                            sim_time(), st->word, modes[rg.mode]);
                }
            } else {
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
                bool ok = flags[k].bit
                              ? (rg.flags & flags[k].bit) != 0
                              : (rg.flags & (REG_FLAG_SATURATED | REG_FLAG_GUARD_LIMITED | REG_FLAG_SENSOR_FALLBACK |
                                             REG_FLAG_MODEL_DISAGREES | REG_FLAG_PLANT_CHANGED)) == 0;
                if (!ok) {
                    rc->failures++;
                    fprintf(stderr, "%s:%d: at %.3f s: expect flag %s failed: flags 0x%x\n", rc->scn_path, st->line,
                            sim_time(), st->word, rg.flags);
                }
            }
        } else {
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
    }
    return 0;
}

/* The run's JSON object (--json), with or without --can. ns: ns per tick
 * (< 0: not measured, real time); reached: the distance's time (< 0: none). */
static void print_json(double ns, double reached, int failures)
{
    double run_s = sim_time();
    sim_figures f;
    sim_figures_over(run_s >= 2 ? 1.0 : run_s / 2, &f);
    sup_status st;
    sup_get_status(&st);
    reg_status rg;
    regulator_get(&rg);
    char fb[160];
    json_writer j;
    json_begin(&j, stdout);
    json_int(&j, "ticks", (long)sim_ticks());
    json_int(&j, "tick_hz", (long)control()->c->tick_hz);
    json_num(&j, "seconds", run_s);
    json_num(&j, "voltage_v", st.voltage_dV / 10.0);
    json_num(&j, "freq_hz", st.freq_cHz / 100.0);
    json_str(&j, "state", name_state(st.state));
    json_int(&j, "faults", st.faults);
    json_str(&j, "fault_names", name_faults(st.faults, fb, sizeof fb));
    json_str(&j, "notice_names", name_notices(st.faults, fb, sizeof fb));
    json_bool(&j, "multi_motion", (st.faults & SUP_FLAG_MULTI_MOTION) != 0);
    json_num(&j, "true_amplitude_um", f.true_amplitude * 1e6);
    json_num(&j, "observer_amplitude_um", f.obs_amplitude * 1e6);
    json_num(&j, "true_speed_mm_s", f.true_speed * 1e3);
    json_num(&j, "estimated_speed_mm_s", f.est_speed * 1e3);     /* the model's, over the window */
    json_num(&j, "reported_speed_mm_s", st.speed_cmm_s / 100.0); /* Status' now: corrected by the gates */
    json_num(&j, "true_distance_mm", f.true_distance * 1e3);
    json_num(&j, "ns_per_tick", ns);
    json_num(&j, "window_s", f.window_s);
    json_num(&j, "max_beam_difference_v", f.max_beam_diff);
    json_num(&j, "reached_distance_s", reached);
    json_int(&j, "impacts", (long)sim_plant()->impacts);
    json_int(&j, "scenario_failures", failures);
    json_bool(&j, "watchdog_expired", g_hw.wd_expired);
    /* the closed loop and the tracked resonance */
    json_str(&j, "mode", rg.mode == REG_SPEED ? "speed" : rg.mode == REG_AMPLITUDE ? "amplitude" : "open-loop");
    json_bool(&j, "saturated", (rg.flags & REG_FLAG_SATURATED) != 0);
    json_num(&j, "resonance_hz", rg.resonance_cHz / 100.0);
    json_bool(&j, "resonance_tracked", (rg.flags & REG_FLAG_TRACKED_VALID) != 0);
    json_bool(&j, "sensor_fallback", (rg.flags & REG_FLAG_SENSOR_FALLBACK) != 0);
    json_bool(&j, "model_disagrees", (rg.flags & REG_FLAG_MODEL_DISAGREES) != 0);
    json_bool(&j, "plant_changed", (rg.flags & REG_FLAG_PLANT_CHANGED) != 0);
    json_num(&j, "reported_speed_mm_s", regulator_reported_speed(&st) / 100.0);
    json_num(&j, "plant_stiffness_factor", sim_plant()->stiffness);
    machine_json(&j); /* the outputs, the inputs' counters, the uid; the track's figures */
    json_end(&j);
}

/* ---- --can: one feeder in real time, commanded over CAN ---- */
typedef struct {
    sim_options *o;
    double seconds;
    const char *log_path, *scratch_out, *port_file;
    bool json;
} can_run_args;

/* --node: one id (every feeder), or with --nodes N a list of N ("1,1,2");
 * without it 1, or 1..N with --nodes. */
static int parse_node_ids(const char *arg, unsigned n, unsigned *ids, char *err, size_t errlen)
{
    for (unsigned i = 0; i < n; i++) {
        ids[i] = arg ? 0u : (n > 1 ? i + 1u : 1u);
    }
    if (!arg) {
        return 0;
    }
    unsigned k = 0;
    for (const char *p = arg;; k++) {
        char *end;
        long v = strtol(p, &end, 10);
        if (end == p || v < 1 || v > 63 || (*end != ',' && *end != '\0') || k >= n) {
            snprintf(err, errlen, "--node: expected one node id 1..63%s, got '%s'",
                     n > 1 ? " or a list of one per feeder (--nodes)" : "", arg);
            return -1;
        }
        ids[k] = (unsigned)v;
        if (*end == '\0') {
            break;
        }
        p = end + 1;
    }
    if (k == 0) {
        for (unsigned i = 1; i < n; i++) {
            ids[i] = ids[0]; /* one id for all: factory-fresh feeders */
        }
    } else if (k + 1 != n) {
        snprintf(err, errlen, "--node: %u ids for %u feeders", k + 1, n);
        return -1;
    }
    return 0;
}

/* One feeder's real-time run (the process's, or a --nodes child's). With
 * --json, stdout carries the JSON object alone: whatever the run prints
 * (the bridge's banner and summary, slcan-pty's path line) goes to
 * stderr. node 0: the configuration's. Returns the exit status. */
static int can_run(const can_run_args *a, unsigned instance, unsigned node, const char *spec)
{
    char err[512];
    a->o->instance = instance;
    if (sim_init(a->o, err, sizeof err)) {
        return fail(err);
    }
    if (node) {
        /* as a board whose stored configuration has this node id */
        cfg_set(CFG_NODE_ID, (int32_t)node);
        protocol_init();
    }
    transfer_register(TRANSFER_TARGET_SCRATCH, scratch_sink());
    FILE *log = NULL;
    if (a->log_path && !(log = fopen(a->log_path, "w"))) {
        return fail("--can-log: cannot write the file");
    }
    if (log) {
        /* line by line: a script follows the feeder's clock in it */
        setvbuf(log, NULL, _IOLBF, 0);
    }
    int saved = -1;
    if (a->json) {
        fflush(stdout);
        saved = dup(STDOUT_FILENO);
        if (saved < 0 || dup2(STDERR_FILENO, STDOUT_FILENO) < 0) {
            if (log) {
                fclose(log);
            }
            return fail("--json: cannot set stdout aside");
        }
    }
    int br = can_bridge_run(spec, a->seconds, stdout, log, a->port_file, err, sizeof err);
    if (a->json) {
        fflush(stdout);
        dup2(saved, STDOUT_FILENO);
        close(saved);
    }
    if (log) {
        fclose(log);
    }
    if (br) {
        char msg[600];
        snprintf(msg, sizeof msg, "--can %s: %s", spec, err);
        return fail(msg);
    }
    if (a->json) {
        /* the same object as without --can, at the end of the
         * real-time run (--seconds, SIGTERM or SIGINT) */
        print_json(-1, -1, 0);
        return 0;
    }
    sup_status cs;
    sup_get_status(&cs);
    char cfb[160];
    char cnb[64];
    printf("state %s, faults %s, notices %s, drive %.1f V at %.2f Hz\n", name_state(cs.state),
           name_faults(cs.faults, cfb, sizeof cfb), name_notices(cs.faults, cnb, sizeof cnb), cs.voltage_dV / 10.0,
           cs.freq_cHz / 100.0);
    uint32_t slen;
    const uint8_t *sc = scratch_content(&slen);
    printf("scratch target: %u bytes, CRC-32 0x%08x, %u commits, %u aborts\n", (unsigned)slen,
           (unsigned)(sc ? cfg_store_crc32(0, sc, slen) : 0), (unsigned)scratch_commits(), (unsigned)scratch_aborts());
    if (a->scratch_out) {
        FILE *so = fopen(a->scratch_out, "wb");
        if (!so || (slen && fwrite(sc, 1, slen, so) != slen) || fclose(so) != 0) {
            return fail("--scratch-out: cannot write the file");
        }
    }
    return 0;
}

static int node_child(void *ctx, unsigned instance, unsigned node_id, const char *spec)
{
    return can_run(ctx, instance, node_id, spec);
}

int main(int argc, char **argv)
{
    arg_opt opts[] = {
        {"params", 1, NULL, 0},      {"plant-params", 1, NULL, 0},
        {"tick-hz", 1, NULL, 0},     {"voltage", 1, NULL, 0},
        {"freq", 1, NULL, 0},        {"ramp-ms", 1, NULL, 0},
        {"seconds", 1, NULL, 0},     {"scenario", 1, NULL, 0},
        {"sensor", 1, NULL, 0},      {"noise", 1, NULL, 0},
        {"seed", 1, NULL, 0},        {"pwm-counts", 1, NULL, 0},
        {"trace", 1, NULL, 0},       {"trace-every", 1, NULL, 0},
        {"json", 0, NULL, 0},        {"until-distance-mm", 1, NULL, 0},
        {"progress", 0, NULL, 0},    {"bus-v", 1, NULL, 0},
        {"realtime", 0, NULL, 0},    {"can", 1, NULL, 0},
        {"node", 1, NULL, 0},        {"can-log", 1, NULL, 0},
        {"scratch-out", 1, NULL, 0}, {"track", 1, NULL, 0},
        {"nodes", 1, NULL, 0},       {"port-file", 1, NULL, 0},
    };
    const size_t n = sizeof opts / sizeof opts[0];
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            fputs(HELP, stdout);
            return 0;
        }
    }
    char err[512];
    if (args_parse(argc, argv, 1, opts, n, err, sizeof err)) {
        return fail(err);
    }
#define OPT(name) opt_value(opts, n, name)
    sim_options o;
    sim_default_options(&o);
    if (OPT("params")) {
        o.params = OPT("params");
    }
    if (OPT("plant-params")) {
        o.plant_params = OPT("plant-params");
    }
    long lv;
    double dv;
    if (OPT("tick-hz")) {
        if (args_int("tick-hz", OPT("tick-hz"), HAL_TICK_HZ_MIN, HAL_TICK_HZ_MAX, &lv, err, sizeof err)) {
            return fail(err);
        }
        o.tick_hz = (uint32_t)lv;
    }
    const char *sensor = OPT("sensor");
    if (sensor) {
        if (!strcmp(sensor, "none")) {
            o.sensor = 0;
        } else if (!strcmp(sensor, "accel")) {
            o.sensor = 1;
        } else {
            return fail("--sensor: expected none or accel");
        }
    }
    if (OPT("noise")) {
        if (args_number("noise", OPT("noise"), &dv, err, sizeof err)) {
            return fail(err);
        }
        if (dv < 0) {
            return fail("--noise: must be >= 0");
        }
        o.plant.noise_lsb = dv;
    }
    if (OPT("seed")) {
        if (args_int("seed", OPT("seed"), 0, 0x7FFFFFFF, &lv, err, sizeof err)) {
            return fail(err);
        }
        o.plant.seed = (uint64_t)lv + 1;
    }
    if (OPT("pwm-counts")) {
        if (args_int("pwm-counts", OPT("pwm-counts"), 0, 65536, &lv, err, sizeof err)) {
            return fail(err);
        }
        o.pwm_counts = (uint32_t)lv;
    }
    if (OPT("bus-v")) {
        if (args_number("bus-v", OPT("bus-v"), &dv, err, sizeof err)) {
            return fail(err);
        }
        if (!(dv > 0 && dv < 1000)) {
            return fail("--bus-v: must be in (0, 1000)");
        }
        o.plant.bus_V = dv;
    }
    static track_params track_file;
    if (OPT("track")) {
        if (track_params_load(OPT("track"), &track_file, err, sizeof err)) {
            return fail(err);
        }
        o.track = &track_file;
    }
    run_ctx rc = {.trace_every = 1, .last_reject = FW_OK};
    if (OPT("trace-every")) {
        if (args_int("trace-every", OPT("trace-every"), 1, 1000000, &lv, err, sizeof err)) {
            return fail(err);
        }
        rc.trace_every = (unsigned)lv;
    }
    double seconds = -1, until_mm = -1;
    if (OPT("seconds")) {
        if (args_number("seconds", OPT("seconds"), &seconds, err, sizeof err)) {
            return fail(err);
        }
        if (!(seconds > 0 && seconds <= 100000)) {
            return fail("--seconds: must be in (0, 100000]");
        }
    }
    if (OPT("until-distance-mm")) {
        if (args_number("until-distance-mm", OPT("until-distance-mm"), &until_mm, err, sizeof err)) {
            return fail(err);
        }
        if (!(until_mm > 0)) {
            return fail("--until-distance-mm: must be > 0");
        }
    }

    /* ---- --can: real time, commanded over CAN (can_bridge.c) ---- */
    if (OPT("can")) {
        static const char *const excl[] = {"scenario",    "voltage",           "freq",    "ramp-ms", "trace",
                                           "trace-every", "until-distance-mm", "progress"};
        for (size_t i = 0; i < sizeof excl / sizeof excl[0]; i++) {
            if (args_get(opts, n, excl[i])->given) {
                snprintf(err, sizeof err, "--can: commanded over CAN in real time, so --%s does not apply", excl[i]);
                return fail(err);
            }
        }
        can_run_args ca = {.o = &o,
                           .seconds = seconds,
                           .log_path = OPT("can-log"),
                           .scratch_out = OPT("scratch-out"),
                           .port_file = OPT("port-file"),
                           .json = args_get(opts, n, "json")->given};
        unsigned ids[NODES_MAX];
        long nn = 1;
        if (OPT("nodes") && args_int("nodes", OPT("nodes"), 1, NODES_MAX, &nn, err, sizeof err)) {
            return fail(err);
        }
        if (parse_node_ids(OPT("node"), (unsigned)nn, ids, err, sizeof err)) {
            return fail(err);
        }
        if (!OPT("nodes")) {
            return can_run(&ca, 0, OPT("node") ? ids[0] : 0, OPT("can"));
        }
        if (ca.log_path || ca.scratch_out || ca.port_file) {
            return fail(ca.log_path      ? "--can-log takes one feeder: not with --nodes"
                        : ca.scratch_out ? "--scratch-out takes one feeder: not with --nodes"
                                         : "--port-file takes one feeder: not with --nodes");
        }
        /* the bus's bit rate: the firmware's, as a feeder starts it */
        if (sim_init(&o, err, sizeof err)) {
            return fail(err);
        }
        int r = nodes_run(OPT("can"), (unsigned)nn, ids, g_hw.can_bitrate, ca.json, ca.json ? stderr : stdout,
                          node_child, &ca, err, sizeof err);
        if (r < 0) {
            char msg[600];
            snprintf(msg, sizeof msg, "--can %s: %s", OPT("can"), err);
            return fail(msg);
        }
        return r;
    }
    if (OPT("nodes")) {
        return fail("--nodes needs --can");
    }
    if (OPT("node")) {
        return fail("--node needs --can");
    }
    if (OPT("can-log")) {
        return fail("--can-log needs --can");
    }
    if (OPT("scratch-out")) {
        return fail("--scratch-out needs --can");
    }
    if (OPT("port-file")) {
        return fail("--port-file needs --can");
    }

    static scenario sc;
    const char *scn = OPT("scenario");
    if (scn) {
        if (OPT("voltage") || OPT("freq") || OPT("ramp-ms")) {
            return fail("--scenario and --voltage/--freq/--ramp-ms exclude each other");
        }
        if (scenario_load(scn, &sc, err, sizeof err)) {
            return fail(err);
        }
        if (seconds < 0) {
            seconds = sc.end;
        }
        if (seconds < 0 && until_mm < 0) {
            return fail("the scenario has no 'end' line: give --seconds");
        }
    } else {
        if (!OPT("voltage") || !OPT("freq")) {
            return fail("give --voltage V --freq F (and --seconds S), or --scenario FILE");
        }
        double v, f, r = 0;
        if (args_number("voltage", OPT("voltage"), &v, err, sizeof err) ||
            args_number("freq", OPT("freq"), &f, err, sizeof err)) {
            return fail(err);
        }
        if (v < 0) {
            return fail("--voltage: must be >= 0");
        }
        if (!(f > 0)) {
            return fail("--freq: must be > 0");
        }
        if (OPT("ramp-ms") && (args_number("ramp-ms", OPT("ramp-ms"), &r, err, sizeof err) || r < 0)) {
            return fail(OPT("ramp-ms") && r < 0 ? "--ramp-ms: must be >= 0" : err);
        }
        if (seconds < 0 && until_mm < 0) {
            return fail("missing --seconds S (or --until-distance-mm X)");
        }
        sc.n = 2;
        sc.s[0] = (scn_step){.t = 0, .cmd = "set", .nargs = 3, .args = {v, f, r}};
        sc.s[1] = (scn_step){.t = 0, .cmd = "start"};
        sc.path = "(command line)";
    }
    if (seconds < 0) {
        seconds = 600; /* --until-distance-mm alone: a cap */
    }
    if (OPT("trace")) {
        rc.trace = fopen(OPT("trace"), "w");
        if (!rc.trace) {
            return fail("--trace: cannot write the file");
        }
        fprintf(rc.trace, "t_s,state,v_cmd_V,v_beam0_V,v_beam1_V,vbus_V,tip_true_um,tip_obs_um,accel_true_m_s2,"
                          "accel_meas_m_s2,part_x_mm,speed_est_mm_s,gamma_est,stage_true,stage_est,platform_z_um,"
                          "part_z_um,distance_est_mm\n");
    }
    rc.scn_path = sc.path;

    if (sim_init(&o, err, sizeof err)) {
        return fail(err);
    }
    int progress = args_get(opts, n, "progress")->given;
    double reached = -1, t0 = wall_s();
    if (args_get(opts, n, "realtime")->given) {
        rc.realtime_wall0 = t0;
    }
    for (int i = 0; i < sc.n && reached < 0; i++) {
        if (sc.s[i].t > seconds) {
            break;
        }
        run_to(&rc, sc.s[i].t, until_mm * 1e-3, progress, &reached);
        if (reached >= 0) {
            break;
        }
        if (!strcmp(sc.s[i].cmd, "end")) {
            break;
        }
        if (do_step(&rc, &sc.s[i])) {
            return 2;
        }
        /* from the command line (no scenario to expect it), a refused
         * SetDrive or Enable is the user's error: say so and stop */
        if (!scn && rc.last_reject != FW_OK) {
            char msg[200];
            snprintf(msg, sizeof msg,
                     "the firmware refused %s: %s (vmax_dV %ld, fmin_cHz %ld, fmax_cHz %ld, "
                     "resonance guard %ld permille of %.2f Hz)",
                     i == 0 ? "SetDrive" : "Enable", name_reject((unsigned)rc.last_reject), (long)cfg_get(CFG_VMAX_DV),
                     (long)cfg_get(CFG_FMIN_CHZ), (long)cfg_get(CFG_FMAX_CHZ), (long)cfg_get(CFG_RES_GUARD_PERMILLE),
                     control()->c->resonance_cHz / 100.0);
            return fail(msg);
        }
    }
    if (reached < 0) {
        run_to(&rc, seconds, until_mm * 1e-3, progress, &reached);
    }
    double wall = wall_s() - t0;
    if (rc.trace) {
        fclose(rc.trace);
    }

    double run_s = sim_time();
    sim_figures f;
    sim_figures_over(run_s >= 2 ? 1.0 : run_s / 2, &f);
    sup_status st;
    sup_get_status(&st);
    double ns = wall / (double)sim_ticks() * 1e9;
    if (args_get(opts, n, "json")->given) {
        print_json(ns, reached, rc.failures);
    } else {
        char fb[160];
        printf("%.3f s simulated (%llu ticks at %u Hz) in %.3f s wall: %.1f ns per tick, %.0fx real time\n", run_s,
               (unsigned long long)sim_ticks(), control()->c->tick_hz, wall, ns, run_s / wall);
        char nb[64];
        printf("state %s, faults %s, notices %s, drive %.1f V at %.2f Hz\n", name_state(st.state),
               name_faults(st.faults, fb, sizeof fb), name_notices(st.faults, nb, sizeof nb), st.voltage_dV / 10.0,
               st.freq_cHz / 100.0);
        printf("over the last %.3f s:\n", f.window_s);
        printf("  platform amplitude  true %9.4f um   observer %9.4f um\n", f.true_amplitude * 1e6,
               f.obs_amplitude * 1e6);
        printf("  part speed          true %9.4f mm/s estimated %9.4f mm/s\n", f.true_speed * 1e3, f.est_speed * 1e3);
        printf("  part distance since start: %.4f mm\n", f.true_distance * 1e3);
        if (reached >= 0) {
            printf("  reached %.3f mm at %.4f s\n", until_mm, reached);
        }
    }
    if (g_hw.wd_expired) {
        fprintf(stderr, "host-sim: the watchdog expired (the background loop stalled)\n");
    }
    if (rc.failures) {
        fprintf(stderr, "host-sim: %d scenario check(s) failed\n", rc.failures);
    }
    return rc.failures ? 1 : 0;
}
