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
 * stderr, exit status 2. A failed scenario check: exit status 1.
 *
 * This file: the options and their checks. The run in virtual time is
 * scenario_run.c (its checks scenario_expect.c, the machine's lines
 * machine.c), the --can run can_run.c, what a run prints run_report.c. */
#include <stdio.h>
#include <string.h>

#include "firmware/store/config.h"
#include "model/cli/args.h"
#include "host-sim/can_run.h"
#include "host-sim/plant/scenario.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/run_report.h"
#include "host-sim/scenario_run.h"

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
static const char *opt_value(arg_opt *opts, size_t n, const char *name)
{
    arg_opt *o = args_get(opts, n, name);
    return o->given ? o->value : NULL;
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
        return host_sim_fail(err);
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
            return host_sim_fail(err);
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
            return host_sim_fail("--sensor: expected none or accel");
        }
    }
    if (OPT("noise")) {
        if (args_number("noise", OPT("noise"), &dv, err, sizeof err)) {
            return host_sim_fail(err);
        }
        if (dv < 0) {
            return host_sim_fail("--noise: must be >= 0");
        }
        o.plant.noise_lsb = dv;
    }
    if (OPT("seed")) {
        if (args_int("seed", OPT("seed"), 0, 0x7FFFFFFF, &lv, err, sizeof err)) {
            return host_sim_fail(err);
        }
        o.plant.seed = (uint64_t)lv + 1;
    }
    if (OPT("pwm-counts")) {
        if (args_int("pwm-counts", OPT("pwm-counts"), 0, 65536, &lv, err, sizeof err)) {
            return host_sim_fail(err);
        }
        o.pwm_counts = (uint32_t)lv;
    }
    if (OPT("bus-v")) {
        if (args_number("bus-v", OPT("bus-v"), &dv, err, sizeof err)) {
            return host_sim_fail(err);
        }
        if (!(dv > 0 && dv < 1000)) {
            return host_sim_fail("--bus-v: must be in (0, 1000)");
        }
        o.plant.bus_V = dv;
    }
    static track_params track_file;
    if (OPT("track")) {
        if (track_params_load(OPT("track"), &track_file, err, sizeof err)) {
            return host_sim_fail(err);
        }
        o.track = &track_file;
    }
    run_ctx rc = {.trace_every = 1, .last_reject = FW_OK};
    if (OPT("trace-every")) {
        if (args_int("trace-every", OPT("trace-every"), 1, 1000000, &lv, err, sizeof err)) {
            return host_sim_fail(err);
        }
        rc.trace_every = (unsigned)lv;
    }
    double seconds = -1, until_mm = -1;
    if (OPT("seconds")) {
        if (args_number("seconds", OPT("seconds"), &seconds, err, sizeof err)) {
            return host_sim_fail(err);
        }
        if (!(seconds > 0 && seconds <= 100000)) {
            return host_sim_fail("--seconds: must be in (0, 100000]");
        }
    }
    if (OPT("until-distance-mm")) {
        if (args_number("until-distance-mm", OPT("until-distance-mm"), &until_mm, err, sizeof err)) {
            return host_sim_fail(err);
        }
        if (!(until_mm > 0)) {
            return host_sim_fail("--until-distance-mm: must be > 0");
        }
    }

    /* ---- --can: real time, commanded over CAN (can_bridge.c) ---- */
    if (OPT("can")) {
        static const char *const excl[] = {"scenario",    "voltage",           "freq",    "ramp-ms", "trace",
                                           "trace-every", "until-distance-mm", "progress"};
        for (size_t i = 0; i < sizeof excl / sizeof excl[0]; i++) {
            if (args_get(opts, n, excl[i])->given) {
                snprintf(err, sizeof err, "--can: commanded over CAN in real time, so --%s does not apply", excl[i]);
                return host_sim_fail(err);
            }
        }
        can_run_args ca = {.o = &o,
                           .seconds = seconds,
                           .log_path = OPT("can-log"),
                           .scratch_out = OPT("scratch-out"),
                           .port_file = OPT("port-file"),
                           .json = args_get(opts, n, "json")->given};
        return can_run_main(&ca, OPT("can"), OPT("nodes"), OPT("node"));
    }
    if (OPT("nodes")) {
        return host_sim_fail("--nodes needs --can");
    }
    if (OPT("node")) {
        return host_sim_fail("--node needs --can");
    }
    if (OPT("can-log")) {
        return host_sim_fail("--can-log needs --can");
    }
    if (OPT("scratch-out")) {
        return host_sim_fail("--scratch-out needs --can");
    }
    if (OPT("port-file")) {
        return host_sim_fail("--port-file needs --can");
    }

    static scenario sc;
    const char *scn = OPT("scenario");
    if (scn) {
        if (OPT("voltage") || OPT("freq") || OPT("ramp-ms")) {
            return host_sim_fail("--scenario and --voltage/--freq/--ramp-ms exclude each other");
        }
        if (scenario_load(scn, &sc, err, sizeof err)) {
            return host_sim_fail(err);
        }
        if (seconds < 0) {
            seconds = sc.end;
        }
        if (seconds < 0 && until_mm < 0) {
            return host_sim_fail("the scenario has no 'end' line: give --seconds");
        }
    } else {
        if (!OPT("voltage") || !OPT("freq")) {
            return host_sim_fail("give --voltage V --freq F (and --seconds S), or --scenario FILE");
        }
        double v, f, r = 0;
        if (args_number("voltage", OPT("voltage"), &v, err, sizeof err) ||
            args_number("freq", OPT("freq"), &f, err, sizeof err)) {
            return host_sim_fail(err);
        }
        if (v < 0) {
            return host_sim_fail("--voltage: must be >= 0");
        }
        if (!(f > 0)) {
            return host_sim_fail("--freq: must be > 0");
        }
        if (OPT("ramp-ms") && (args_number("ramp-ms", OPT("ramp-ms"), &r, err, sizeof err) || r < 0)) {
            return host_sim_fail(OPT("ramp-ms") && r < 0 ? "--ramp-ms: must be >= 0" : err);
        }
        if (seconds < 0 && until_mm < 0) {
            return host_sim_fail("missing --seconds S (or --until-distance-mm X)");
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
            return host_sim_fail("--trace: cannot write the file");
        }
        run_trace_header(rc.trace);
    }
    rc.scn_path = sc.path;

    if (sim_init(&o, err, sizeof err)) {
        return host_sim_fail(err);
    }
    rc.progress = args_get(opts, n, "progress")->given;
    rc.until_m = until_mm * 1e-3;
    rc.command_line = !scn;
    double reached, t0 = run_wall_s();
    if (args_get(opts, n, "realtime")->given) {
        rc.realtime_wall0 = t0;
    }
    if (scenario_run(&rc, &sc, seconds, &reached)) {
        return 2;
    }
    double wall = run_wall_s() - t0;
    if (rc.trace) {
        fclose(rc.trace);
    }

    if (args_get(opts, n, "json")->given) {
        run_report_json(wall / (double)sim_ticks() * 1e9, reached, rc.failures);
    } else {
        run_report_text(wall, reached, until_mm);
    }
    if (g_hw.wd_expired) {
        fprintf(stderr, "host-sim: the watchdog expired (the background loop stalled)\n");
    }
    if (rc.failures) {
        fprintf(stderr, "host-sim: %d scenario check(s) failed\n", rc.failures);
    }
    return rc.failures ? 1 : 0;
}
