/* can_run.h - host-sim --can: the feeder (or --nodes N feeders, nodes.h)
 * in real time, commanded over CAN (can_bridge.h), until --seconds,
 * SIGINT or SIGTERM; then the summary (or the --json object), the block
 * transfer's scratch target (15, scratch_sink.h: its length and CRC-32, and
 * --scratch-out). Host only; once per process, before sim_init. */
#ifndef SIM_CAN_RUN_H
#define SIM_CAN_RUN_H

#include <stdbool.h>

#include "host-sim/plant/sim.h"

/* The options of a --can run (main.c parses and checks them). */
typedef struct {
    sim_options *o;                                 /* the simulation's (its instance set per feeder) */
    double seconds;                                 /* <= 0: until SIGINT or SIGTERM */
    const char *log_path, *scratch_out, *port_file; /* --can-log, --scratch-out, --port-file or NULL */
    bool json;                                      /* --json: stdout carries the JSON object alone */
} can_run_args;

/* Runs spec (socketcan:IFACE, slcan-tcp:HOST:PORT, slcan-pty) with the
 * --nodes and --node options' values (NULL: not given): one feeder in
 * this process, or N children (nodes.h). Returns the exit status (2 with a
 * bad --node or --nodes, or a port that would not open: a line on
 * stderr). */
int can_run_main(can_run_args *a, const char *spec, const char *nodes_opt, const char *node_opt);

#endif
