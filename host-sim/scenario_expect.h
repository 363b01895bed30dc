/* scenario_expect.h - host-sim's scenario checks: the expect lines
 * (scenario.h lists them) read against the firmware's state now (the
 * supervisor's status, the closed loop's, the last sweep's result) and
 * the simulated feeder's figures (sim.h). Host only; on the one
 * simulation of the process, between two runs of it (scenario_run.c). */
#ifndef SIM_SCENARIO_EXPECT_H
#define SIM_SCENARIO_EXPECT_H

#include "host-sim/plant/scenario.h"

/* One "expect" step st (st->cmd "expect"; path: the scenario's, for the
 * messages). last_reject: the fw_status the last command got (expect
 * reject). Returns 0 done (a failed check counted in *failures, with a
 * line "PATH:LINE: at T s: expect ... failed" on stderr), or -1 for a bad
 * step (an unknown word: a line on stderr). */
int scenario_expect(const scn_step *st, const char *path, int last_reject, int *failures);

#endif
