/* protocol.h - the feeder's CAN protocol, the application's side: the
 * frame handler behind the messages of firmware/proto/protocol.h (the
 * codec, shared with the bootloader and the host tools) and
 * docs/protocol.md. Each command is validated whole before anything acts
 * and answered (CommandAck, ParamValue, DeviceInfo, Diag, TransferAck) or
 * refused (CommandReject with a fw_status); the periodic Heartbeat and
 * Status go out from protocol_poll (reports.h builds them).
 *
 * Runs in BACKGROUND (app_poll) and INIT, never in the tick. Counted in
 * ticks (tick_count(), the firmware's clock); it never allocates, and each
 * call is bounded (protocol_poll handles at most PROTO_RX_PER_POLL frames). */
#ifndef FW_APP_PROTOCOL_H
#define FW_APP_PROTOCOL_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "firmware/proto/protocol.h"

typedef struct {
    uint32_t rx_frames;      /* frames taken from the CAN receive queue */
    uint32_t ignored;        /* not for us: feeder -> host cmds, other nodes, extended */
    uint32_t accepted;       /* commands carried out */
    uint32_t rejected;       /* CommandReject sent (or attempted) */
    uint32_t tx_dropped;     /* hal_can_send refused (queue full, controller stopped) */
    uint32_t timeouts;       /* command timeouts that ramped the drive down */
    uint32_t bus_off_events; /* bus-off seen (each also raises SUP_FLAG_CAN_BUS_OFF) */
    bool can_started;        /* hal_can_start succeeded (at the configured rate or 500k) */
} protocol_stats;

/* INIT, after cfg_init() and sup_init() (app_init). Reads the node id and
 * bit rate from the configuration (so a changed one takes effect here,
 * i.e. after save + reset; or after a NodeAssign, which stores and applies
 * a new one at once), starts CAN with three acceptance filters (the
 * node's commands, the broadcast commands, NodeAssign; falls back to 500 kbit/s if the
 * configured rate fails), schedules the first Heartbeat and Status for the
 * first poll. Calling it again restarts the protocol as after a reset. */
void protocol_init(void);

/* BACKGROUND, every pass of the main loop. In order: CAN bus-off
 * (SUP_FLAG_CAN_BUS_OFF raised on each bus-off; no periodic frames are
 * queued while off, a Heartbeat goes out as soon as it is back); up to
 * PROTO_RX_PER_POLL received frames (protocol_handle); the command timeout;
 * the periodic Heartbeat and Status (CFG_HEARTBEAT_MS, CFG_STATUS_MS in
 * ticks; a late poll does not make them drift, one missed by more than a
 * period is skipped). */
void protocol_poll(void);

/* BACKGROUND: handles one received frame. A command is validated whole
 * (length, fields, ranges, state) before anything acts; an invalid one
 * changes nothing and is answered with CommandReject (Command, Reason).
 * Answers: SetDrive, Enable, ConfigCommand -> CommandAck; GetParam,
 * SetParam -> ParamValue; HeartbeatRequest -> the Heartbeat and/or Status
 * it asks for (none if neither); DiagRequest -> Diag of that page
 * (OutOfRange for a page that does not exist). Enable with Run = 1 is
 * refused with FaultActive while tick_supervising() is false (the tick
 * never started, or it saw the main loop stall). Frames outside the command range (0x10..
 * 0x1F: another feeder's output; but NodeAssign, 0x1F at node 0), for
 * other nodes, or extended are ignored without an answer, so two nodes
 * never answer each other; so are a NodeAssign Select and an Assign for
 * another serial (serial_addr.h).
 *
 * Command timeout: once armed by the first accepted SetDrive, Enable or
 * HeartbeatRequest (a board nobody commanded has nothing to time out, and
 * host-sim's stand-alone runs command the supervisor directly), a drive
 * that is RAMPING or RUNNING with no accepted SetDrive/Enable/
 * HeartbeatRequest for CFG_CMD_TIMEOUT_MS (0 = never) is ramped down by
 * sup_command_timeout(), which raises SUP_FLAG_CMD_TIMEOUT. Writing
 * CFG_CMD_TIMEOUT_MS restarts the interval. */
void protocol_handle(const hal_can_frame *f);

/* Any: the node id in use (from the last protocol_init). */
uint8_t protocol_node(void);

/* BACKGROUND (a plain copy): counters since protocol_init. */
void protocol_get_stats(protocol_stats *s);

/* BACKGROUND: hal_can_start succeeded at protocol_init (health.h). */
bool protocol_can_started(void);

#endif
