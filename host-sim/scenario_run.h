/* scenario_run.h - host-sim's run in virtual time: the steps of a
 * scenario (scenario.h; or the command line's SetDrive and Enable) at
 * their times, the firmware's tick between them (sim.h), the --trace rows,
 * the --progress lines, the --until-distance-mm stop and the --realtime
 * pacing. Host only; on the one simulation of the process, after
 * sim_init. */
#ifndef SIM_SCENARIO_RUN_H
#define SIM_SCENARIO_RUN_H

#include <stdbool.h>
#include <stdio.h>

#include "host-sim/plant/scenario.h"

typedef struct {
    FILE *trace;
    unsigned trace_every;
    int last_reject;
    int failures;
    const char *scn_path;
    double realtime_wall0; /* > 0: --realtime, the wall clock at t = 0 */
    double until_m;        /* > 0: stop once the part has travelled this far, m */
    int progress;          /* a progress line every 0.5 s of feeder time, on stderr */
    bool command_line;     /* the steps are the command line's: a refused one is the user's error */
} run_ctx;

/* The wall clock (CLOCK_MONOTONIC), s: --realtime's and the ns per tick's. */
double run_wall_s(void);

/* --trace's CSV header line (one row per rc->trace_every ticks follows). */
void run_trace_header(FILE *trace);

/* Runs sc's steps at their feeder times, up to seconds (s; a step later
 * than that or an "end" step ends the steps, the distance rc->until_m the
 * run), then on to seconds. *reached: the time the distance was reached,
 * s (-1: not, or no distance). Returns 0, or 2 (the program's exit status)
 * for a bad step or, rc->command_line, a command the firmware refused (a
 * line on stderr). A failed check counts in rc->failures. */
int scenario_run(run_ctx *rc, const scenario *sc, double seconds, double *reached);

#endif
