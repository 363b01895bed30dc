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
 * first), then runs the simulation in real time, for seconds (<= 0: until
 * SIGINT or SIGTERM). If the machine falls more than 100 ms behind, the
 * simulation does not race to catch up (counted as a slip).
 *
 * SLCAN (tcp, pty): the bridge is the bus. Frames are paced at the
 * controller's bit rate, in feeder time, in both directions: each takes
 * can_frame_bits() (can/can_bits.h: stuff bits included) bit times, the
 * lower identifier wins arbitration when the host and the node both have
 * one pending, and a frame reaches the other side when its last bit has
 * passed. So a flood arrives as a saturated bus would deliver it. The
 * host's frames wait in a FIFO of 32, in the order sent (a full one loses
 * its newest highest-identifier frame to a new frame of a lower
 * identifier, else the new frame: counted; so a Stop waits behind at most
 * 31 frames, <= 8.4 ms at 500 kbit/s, and is never the one lost);
 * frames reaching a full receive queue of the simulated controller are
 * lost there (its rx_overflow), as on a board. The bridge steps the
 * simulation 0.25 ms at a time, and to the tick a frame ends on.
 * socketcan: the interface is the bus (a real can0 has its own timing), so
 * frames pass as they come, every 1 ms of ticks; frames wait in the port
 * until the controller's receive queue has room.
 *
 * log (may be NULL): one line per frame on the simulated bus, candump -L
 * style with feeder time ("0.123456 h>n 021#00 q=0.123210": delivered at
 * 0.123456 s, entered the host queue at 0.123210 s; "n>h" the node's;
 * "drop" lost to a full host queue), and the drive's state changes
 * ("# 0.123700 state stopping", seen at the bridge's steps).
 *
 * Prints a summary on out at the end (frames in and out, slips; SLCAN: the
 * bus's frames, load and its peak in 100 ms of feeder time, host frames
 * lost). Returns 0 when done; -1 with a one-line reason in err if the port
 * can not be opened (bad spec, busy port, no SocketCAN) or fails.
 *
 * port_file (may be NULL): once the port is open (a TCP server listening),
 * before the first tick, the port's name and a newline are written to it:
 * the bound port number for slcan-tcp (the one PORT 0 chose), the pty's
 * path for slcan-pty, the interface for socketcan. Written to a temporary
 * file beside it and renamed, so a reader never sees half of it: a script
 * waits for the file instead of parsing the line on out. -1 (err says so)
 * if it can not be written. */
int can_bridge_run(const char *spec, double seconds, FILE *out, FILE *log, const char *port_file, char *err,
                   size_t errlen);

#endif
