/* run_report.h - what a host-sim run prints: the one-line error of a bad
 * argument, the feeder's state line, the summary of a virtual-time run and
 * the --json object (with or without --can). Host only; read from the one
 * simulation of the process (sim.h) and the firmware's state, after the
 * run. */
#ifndef SIM_RUN_REPORT_H
#define SIM_RUN_REPORT_H

/* "host-sim: MSG" on stderr; returns 2 (the exit status of bad arguments
 * and of a run that can not start). */
int host_sim_fail(const char *msg);

/* "state S, faults F, notices N, drive V V at F Hz" on stdout. */
void run_report_state(void);

/* The virtual-time run's summary on stdout: the run's time and speed
 * (wall_s: its wall-clock time, s), the state line, the figures over the
 * last second (or half the run), the distance's time (reached, s; < 0:
 * none; until_mm: the distance asked for, mm). */
void run_report_text(double wall_s, double reached, double until_mm);

/* The run's JSON object (--json) on stdout. ns: ns per tick (< 0: not
 * measured, real time); reached: the distance's time, s (< 0: none);
 * failures: the scenario's failed checks. */
void run_report_json(double ns, double reached, int failures);

#endif
