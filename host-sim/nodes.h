/* nodes.h - host-sim --nodes N: N simulated feeders on one CAN bus.
 *
 * The firmware keeps its state in statics and host-sim's board is one
 * global (sim_hw.h), so one process holds one feeder. N feeders are N
 * child processes, each a whole host-sim --can run (its own firmware, its
 * plant, its HAL, its unique id: instance i, hal_board_uid), behind one
 * bus:
 *
 *   socketcan:IFACE  the kernel's interface is the bus: every child opens
 *                    it itself; this process only starts and waits.
 *   slcan-tcp, slcan-pty
 *                    this process is the bus: it serves the hosts on
 *                    SPEC (slcan-tcp: up to 8 at once, can_port.h) and
 *                    joins each child over a socketpair (slcan-fd:N, the
 *                    child the adapter end). Every frame from a host
 *                    reaches every child; every frame from a child
 *                    reaches every host and every other child. Each
 *                    child paces its own link at the bit rate
 *                    (can_bridge.h: arbitration between this process's
 *                    frames and its node's); across children the hub does
 *                    not arbitrate, so N nodes are not held to one bus's
 *                    load (a limit of the model, stated in
 *                    docs/host-sim.md).
 *
 * Host only; the caller's process must not have run the simulation's
 * real-time part yet. */
#ifndef SIM_NODES_H
#define SIM_NODES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

enum { NODES_MAX = 8 };

/* One child's whole run: instance (0..n-1), its node id, the CAN spec to
 * open (SERVER), its stdout already where it belongs. Returns its exit
 * status. Runs in the child only. */
typedef int (*nodes_child_fn)(void *ctx, unsigned instance, unsigned node_id, const char *spec);

/* Runs n (1..NODES_MAX) children on spec until they end (their own
 * --seconds) or SIGINT/SIGTERM (passed on to them). bitrate: the bus's.
 * banner: where the one line naming the bus goes ("host-sim: CAN on
 * 127.0.0.1:40321 (slcan-tcp), nodes 1,2,3, 500000 bit/s, real time"),
 * printed once every child is on it. json: each child's stdout is kept
 * and printed at the end on stdout as one JSON array, in instance order;
 * else each child's stdout is this process's stderr. Returns 0 if every
 * child exited 0, 1 if one did not, -1 with err if the bus could not be
 * set up (nothing left running). */
int nodes_run(const char *spec, unsigned n, const unsigned *ids, uint32_t bitrate, bool json, FILE *banner,
              nodes_child_fn fn, void *ctx, char *err, size_t errlen);

#endif
