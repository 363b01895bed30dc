/* protocol.h - the feeder's CAN protocol: the codec and the frame handler.
 *
 * Classic CAN, 11-bit identifiers id = (node << 5) | cmd: node 1..63 (the
 * configuration's node id, CFG_NODE_ID), node 0 = broadcast (commands
 * only); cmd 0x00..0x0F travel host -> feeder, 0x10..0x1F feeder -> host.
 * Every field is little-endian with a fixed scale; every message has one
 * fixed length. firmware/proto/feeder.dbc describes node 1 and docs/protocol.md
 * every message, field, range and reason.
 *
 *   cmd   message            dir  len  fields (byte offset: width)
 *   0x01  Enable             ->    1   0: Run (bits 0-1: 0 stop, 1 run, 2 keep)
 *                                         ClearFaults (bit 2); bits 3-7 zero
 *   0x02  SetDrive           ->    6   0: Voltage_V u16 0.1 V, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: RampTime_ms u16 1 ms
 *   0x03  HeartbeatRequest   ->    1   0: ReplyHeartbeat (bit 0), ReplyStatus
 *                                         (bit 1); bits 2-7 zero
 *   0x04  GetParam           ->    1   0: Index u8
 *   0x05  SetParam           ->    5   0: Index u8, 1: Value i32
 *   0x06  ConfigCommand      ->    1   0: Action u8 (1 save, 2 reset defaults,
 *                                         3 use the stored coefficient set,
 *                                         4 use the built-in set)
 *   0x07  DiagRequest        ->    1   0: Page u8 (bits 0-3: PROTO_DIAG_*; bits
 *                                         4-7 zero)
 *   0x08  SweepStart         ->    8   0: F0_Hz u16 0.01 Hz, 2: F1_Hz u16 0.01 Hz,
 *                                         4: Step_Hz u16 0.01 Hz, 6: Dwell_ms u8
 *                                         4 ms, 7: Voltage_V u8 0.5 V (0: default;
 *                                         sweep.h)
 *   0x09  TransferControl    ->    8   0: Op (bits 0-3: PROTO_XFER_*), Target
 *                                         (bits 4-7; Begin only), 1: TotalLength
 *                                         u24 bytes, 4: TotalCrc32 u32 (Begin
 *                                         only; other ops: bytes 1-7 zero)
 *                                         Read (op 5): Target, 1: FirstSegment
 *                                         u24, 4: Count u8 (1..8), 5..7 zero
 *   0x0A  TransferData       ->    8   0: Segment u16 (6-byte units), 2..7: data
 *   0x0B  InfoRequest        ->    1   0: Page u8 (bits 0-3: PROTO_INFO_*; bits
 *                                         4-7 zero)
 *   0x0E  BootCommand        ->    1   0: Action (bits 0-3: 1 reset, 2 stay in the
 *                                         bootloader, 3 rollback, 4 boot (the
 *                                         bootloader's); bits 4-7: 0, or 0xA
 *                                         the all-nodes form (node 0 only:
 *                                         proto_boot_action)) (update.h)
 *   0x10  Heartbeat          <-    5   0: State bits 0-6 (sup_state; 5: the
 *                                         bootloader), bit 7 TrackFull,
 *                                         1: Faults u16, 3: LastReject u8, 4: Counter u8
 *   0x11  CommandReject      <-    2   0: Command u8 (the cmd), 1: Reason u8
 *   0x12  CommandAck         <-    1   0: Command u8
 *   0x13  Status             <-    8   0: Voltage_V u16 0.1 V, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: EstAmplitude_um u16
 *                                         0.01 um, 6: EstSpeed_mm_s i16 0.01 mm/s
 *   0x14  ParamValue         <-    5   0: Index u8, 1: Value i32
 *   0x15  Diag               <-    8   0: Page u8, 1..7: the page's fields
 *                                         (proto_diag; docs/protocol.md)
 *   0x16  SweepPoint         <-    8   0: Frequency_Hz u16 0.01 Hz, 2: Gain u24
 *                                         1e-5 m/s^2/V, 5: Phase_deg i16 0.01 deg,
 *                                         7: Voltage_V u8 0.5 V
 *   0x17  SweepResult        <-    8   0: Status u8, 1: Reason u8, 2: Resonance_Hz
 *                                         u16 0.01 Hz, 4: PeakGain u16 0.001
 *                                         m/s^2/V, 6: Points u8, 7: CrossOffset_Hz
 *                                         i8 0.1 Hz (-128 none)
 *   0x18  TransferAck        <-    8   0: State u8, 1: Target u8, 2: NextSegment
 *                                         u16, 4: Error u8, 5: Detail u8 (a
 *                                         fw_status), 6: Window u8, 7: zero
 *  the closed loop (regulator.h) and the tracked resonance:
 *   0x0C  SetSpeed           ->    6   0: Speed_mm_s u16 0.01 mm/s, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: RampTime_ms u16 1 ms
 *   0x0D  SetAmplitude       ->    6   0: Amplitude_um u16 0.01 um, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: RampTime_ms u16 1 ms
 *   0x1A  StatusExt          <-    8   0: Mode u8 (0 open loop, 1 speed, 2
 *                                         amplitude), 1: Flags u8 (REG_FLAG_*,
 *                                         bits 4-7 zero), 2: Resonance_Hz u16
 *                                         0.01 Hz, 4: Setpoint u16 (0.01 mm/s or
 *                                         0.01 um), 6: MeasAmplitude_um u16 0.01 um
 *   0x19  DeviceInfo         <-    8   0: Page u8, 1..7: the page's fields
 *                                         (proto_info; docs/protocol.md)
 *   0x1C  ReadData           <-    8   0: Segment u16, 2..7: the target's bytes
 *                                         (TransferControl Read's answer; the
 *                                         last segment zero-padded)
 *  a node id by serial (app/serial_addr.h), to node 0 only:
 *   0x1F  NodeAssign         ->    8   0: Op u8 (1 select, 2 assign), 1..7: the
 *                                         serial's bytes 0..6 (select), or 1..5
 *                                         bytes 7..11, 6: NewNode u8, 7 zero
 *  the recipes (app/recipes.h, store/recipe.h):
 *   0x0F  RecipeCommand      ->    8   0: Op (bits 0-3: PROTO_RECIPE_*), Slot
 *                                         (bits 4-7), 1..7: the op's fields
 *   0x1B  RecipeInfo         <-    8   0: Page (bits 0-3: PROTO_RECIPE_NAME_A..
 *                                         TRACK), Slot (bits 4-7), 1..7 the
 *                                         page's fields (as the ops')
 *
 * The messages' numbers, fields and per-message coders are messages.h's.
 * The codec (proto_encode, proto_decode and the id helpers) is pure: no
 * state, no I/O, no allocation; any context. The firmware, the bootloader
 * and the host tools (feederctl, the tests) link the same code; the
 * firmware's handler is firmware/app/protocol.h, the node's transmit side
 * firmware/proto/link.h. */
#ifndef FW_PROTOCOL_H
#define FW_PROTOCOL_H

#include <stdbool.h>
#include <stdint.h>
#include "hal/hal_can.h"
#include "firmware/base/status.h"
#include "firmware/proto/messages.h"

/* ---- the codec (pure; any context) ---- */

static inline uint32_t proto_id(unsigned node, unsigned cmd)
{
    return ((uint32_t)node << PROTO_CMD_BITS) | (cmd & PROTO_CMD_MASK);
}
static inline unsigned proto_id_node(uint32_t id)
{
    return (id >> PROTO_CMD_BITS) & 0x3Fu;
}
static inline unsigned proto_id_cmd(uint32_t id)
{
    return id & PROTO_CMD_MASK;
}

/* The frame length of cmd's message, or -1 for an unassigned cmd. */
int proto_dlc(unsigned cmd);

/* The DBC name of cmd's message ("SetDrive", ...), or NULL. */
const char *proto_cmd_name(unsigned cmd);

/* BootCommand's addressing rule, the application's and the bootloader's:
 * the Action of byte (a decoded BootCommand's action), or -1 (BadValue)
 * for a broadcast in the plain form or the all-nodes form addressed to one
 * node. Pure. */
static inline int proto_boot_action(uint8_t byte, bool broadcast)
{
    bool all = (byte & ~(unsigned)PROTO_BOOT_ACTION_MASK) == PROTO_BOOT_ALL_NODES;
    return all == broadcast ? (int)(byte & PROTO_BOOT_ACTION_MASK) : -1;
}

/* A standard data frame of cmd's message (proto_dlc(cmd) bytes of d) for
 * node: the identifier, the length, the data. cmd must be assigned. */
void proto_frame(hal_can_frame *f, unsigned node, unsigned cmd, const uint8_t *d);

/* Fills *f (a standard data frame) from *m. Returns 0, or -1 if m->cmd is
 * unassigned, m->node > 63 or a field does not fit its bits (Enable.run > 2,
 * a flag > 1): the frame is then untouched. */
int proto_encode(const proto_msg *m, hal_can_frame *f);

/* Decodes *f into *m. Returns FW_OK, or the reason the frame is not a
 * message of this protocol (*m then undefined):
 *   FW_UNKNOWN_COMMAND  extended identifier or unassigned cmd
 *   FW_BAD_LENGTH       a remote frame, or a length other than the message's
 *   FW_BAD_VALUE        reserved bits set (Enable, HeartbeatRequest,
 *                            DiagRequest, Diag, TransferControl,
 *                            TransferAck, StatusExt), Run = 3, a Diag page
 *                            that does not exist, a TransferControl Op other
 *                            than 1..4 (or a Target with one other than
 *                            Begin), a TransferAck State above 3, StatusExt
 *                            Mode > 2, BootCommand bits 4-7 other than
 *                            0 or 0xA, DeviceInfo SLOT flags bits 6-7,
 *                            SECURITY flags bits 1-7 or byte 7
 * (A DiagRequest for a page that does not exist decodes: the handler
 * answers it with OutOfRange.)
 * Ranges (voltage, frequency, parameters) are the handler's business. */
fw_status proto_decode(const hal_can_frame *f, proto_msg *m);

/* Which frames a node takes as commands: every cmd of the host's range
 * (below 0x10: to one node's id or to node 0, where an unassigned cmd is a
 * command too, answered UnknownCommand), and of the feeder's range
 * (0x10..0x1F) the rows of messages.def whose to says so, at its own id
 * (PROTO_RX_ONE) and at node 0 (PROTO_RX_ALL), bit cmd - 0x10. The one rule
 * of what a node receives: its half of the codec (proto_decode_command)
 * and its handler (firmware/app/protocol.c) apply it. */
#define PROTO_RX_BIT(c, to, at) \
    ((c) >= PROTO_TO_FEEDER_LIMIT && (PROTO_TO_##to & (at)) != 0 ? 1 << ((c) % PROTO_TO_FEEDER_LIMIT) : 0)
enum {
    PROTO_RX_ONE = 0
#define PROTO_MSG(c, name, id, type, member, fn, dlc, to) | PROTO_RX_BIT(c, to, PROTO_AT_ONE)
#include "firmware/proto/messages.def"
#undef PROTO_MSG
    ,
    PROTO_RX_ALL = 0
#define PROTO_MSG(c, name, id, type, member, fn, dlc, to) | PROTO_RX_BIT(c, to, PROTO_AT_ALL)
#include "firmware/proto/messages.def"
#undef PROTO_MSG
};
#undef PROTO_RX_BIT

/* cmd (0..31) is a command at some identifier: the host's range (cmd below
 * 0x10) and the feeder's-range commands (SetFeedRate, NodeAssign). */
#define PROTO_TO_NODE(cmd)                                \
    ((unsigned)(cmd) < (unsigned)PROTO_TO_FEEDER_LIMIT || \
     ((unsigned)(cmd) <= (unsigned)PROTO_CMD_MASK &&      \
      ((unsigned)(PROTO_RX_ONE | PROTO_RX_ALL) >> ((unsigned)(cmd) - (unsigned)PROTO_TO_FEEDER_LIMIT) & 1u) != 0))

/* A node's halves of the codec: proto_encode for the messages a node sends
 * (else -1), proto_decode for the messages it receives (else
 * FW_UNKNOWN_COMMAND). The same coders as proto_encode and proto_decode:
 * the node's image links only the half it uses (about 1.5 KiB less on the
 * Cortex-M4); the host tools use the whole codec. */
int proto_encode_report(const proto_msg *m, hal_can_frame *f);
fw_status proto_decode_command(const hal_can_frame *f, proto_msg *m);

#endif
