/* can_bridge.h - host-sim on a real CAN transport, in real time.
 *
 * The simulated board's CAN controller (sim_hw.h: its receive and transmit
 * queues) is joined to a can_port (can/can_port.h, SERVER role) and the
 * simulation is paced to the wall clock, so a host tool (feederctl,
 * python-can, candump) talks to the simulated feeder as to a board.
 *
 * Host only; one bridge per process (the simulation is a singleton). */
#ifndef SIM_CAN_BRIDGE_H
#define SIM_CAN_BRIDGE_H

#include <stddef.h>
#include <stdio.h>

/* After sim_init() (the firmware has started its CAN controller, whose bit
 * rate and acceptance filters the port takes over). Opens spec
 * (socketcan:IFACE, slcan-tcp:HOST:PORT, slcan-pty), prints one line on
 * out naming the port ("host-sim: CAN on 127.0.0.1:40321 (slcan-tcp),
 * node 1, 500000 bit/s, real time"; slcan-pty prints its own path line
 * first), then runs the simulation in real time: every millisecond of
 * ticks, the frames received go into the controller's receive queue and
 * the frames it sent go out. Runs for seconds (<= 0: until SIGINT or
 * SIGTERM). If the machine falls more than 100 ms behind, the simulation
 * does not race to catch up (counted as a slip).
 *
 * Returns 0 when done; -1 with a one-line reason in err if the port can
 * not be opened (bad spec, busy port, no SocketCAN) or fails. */
int can_bridge_run(const char *spec, double seconds, FILE *out, char *err, size_t errlen);

#endif
