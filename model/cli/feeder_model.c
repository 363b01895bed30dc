/* feeder-model: the feeder model's command-line tool.
 *
 *   feeder-model SUBCOMMAND [--params FILE] [--json] [options]
 *
 * Every subcommand reads one parameter file (default
 * model/params/chao2007.ini) and prints a readable table, or with --json
 * one JSON object whose keys scripts rely on. Bad arguments: one line on
 * stderr, exit status 2, nothing on stdout.
 *
 * This file is the command table; the commands are in cmd_*.c by group
 * (cli.h). */
#include <stdio.h>
#include <string.h>

#include "model/cli/cli.h"

typedef struct {
    const char *name;
    int (*fn)(int, char **);
    const char *help;
} subcommand;

static const subcommand CMDS[] = {
    {"modes", cmd_modes, "[--modes N]                natural frequencies and the first resonance"},
    {"frf", cmd_frf, "--from F0 --to F1 --points N [--csv]   horizontal gain (um/V) and phase"},
    {"amplitude", cmd_amplitude, "--voltage V --freq F   steady platform amplitude and throw number"},
    {"speed", cmd_speed, "--voltage V --freq F       settled transport speed, and the part's other motions there"},
    {"transport", cmd_transport, "--amplitude-um A --freq F [--alpha-deg D] [--restitution E]   part model alone"},
    {"traverse", cmd_traverse, "--length-mm X --voltage V --freq F [--csv [--points N]]   time to cross"},
    {"hysteresis", cmd_hysteresis,
     "--freq F --from V0 --to V1 [--step V] [--tol-mm-s T] [--settle-cycles N] [--dwell-cycles N] [--turn bounce|follow] "
     "[--plot FILE.png]   one part, the voltage up then down"},
    {"calibrate", cmd_calibrate, "--resonance-hz R --speed-point V,F,SPEED --out FILE"},
    {"trajectory", cmd_trajectory, "--voltage V --freq F [--cycles C] [--points N]   CSV of platform and part"},
    {"grid", cmd_grid, "--voltages V0:V1:N --freqs F0:F1:N   CSV of speed over the grid"},
    {"convergence", cmd_convergence, "[--voltage V] [--freq F]   n = 1..8 modes"},
    {"sweep", cmd_sweep, "--from F0 --to F1 --points N   the acceleration FRF as a SWEEP.csv (model/fit.h)"},
    {"fit", cmd_fit, "--sweep SWEEP.csv --out FITTED.ini [--plot SWEEP.png]   fit the beam to a sweep"},
    {"fit-speed", cmd_fit_speed, "--voltage V --freq F --speed-mm-s S --out OUT.ini [--parameter tilt|restitution]"},
    {"codegen", cmd_codegen,
     "--out FILE | --blob FILE [--set-id ID] [--tick-hz N] [--sensor-noise S] [--process-noise V] [--bands F_LO,F_HI,N]   firmware coefficients (header, or a coefficient set; with the multi-motion bands)"},
};

static void usage(FILE *out)
{
    fprintf(out, "usage: %s SUBCOMMAND [--params FILE] [--json] [options]\n", cli_prog);
    for (size_t i = 0; i < sizeof CMDS / sizeof CMDS[0]; i++) {
        fprintf(out, "  %-12s %s\n", CMDS[i].name, CMDS[i].help);
    }
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        return cli_fail("missing subcommand (try --help)");
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    for (size_t i = 0; i < sizeof CMDS / sizeof CMDS[0]; i++) {
        if (!strcmp(argv[1], CMDS[i].name)) {
            return CMDS[i].fn(argc, argv);
        }
    }
    char msg[256];
    snprintf(msg, sizeof msg, "unknown subcommand '%s' (try --help)", argv[1]);
    return cli_fail(msg);
}
