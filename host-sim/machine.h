/* machine.h - host-sim's machine around the feeder: the scenario lines
 * for the digital inputs, the gates' sensors and the track (scenario.h),
 * and the track's and the I/O's part of --json. Host only; on the one
 * simulation of the process (sim.h). */
#ifndef SIM_MACHINE_H
#define SIM_MACHINE_H

#include "host-sim/plant/scenario.h"
#include "model/cli/json.h"

/* A scenario step if it is one of this file's (input, inject gate1|gate2,
 * expect ready|hopper|gate1|gate2|enable and the track's figures): 1 done
 * (a failed check counted in *failures, with a line on stderr), -1 a bad
 * step (a line on stderr), 0 not one of these. path: the scenario's. */
int machine_step(const scn_step *st, const char *path, int *failures);

/* The machine's keys of the --json object. */
void machine_json(json_writer *j);

#endif
