/* assign.h - a node's serial on the bus, the codec's part (protocol.h
 * includes it; assign.c): the serial's split over DeviceInfo SERIAL_A /
 * SERIAL_B and NodeAssign, SERIAL_B's pairing check, and NodeAssign's
 * fields. The firmware's side is firmware/app/serial_addr.h. Pure; any
 * context. */
#ifndef FW_PROTO_ASSIGN_H
#define FW_PROTO_ASSIGN_H

#include <stdint.h>

#include "firmware/base/status.h"

enum {
    PROTO_SERIAL_BYTES = 12,  /* HAL_UID_BYTES */
    PROTO_SERIAL_A_BYTES = 7, /* the serial's bytes on SERIAL_A, and NodeAssign Select's */
    PROTO_SERIAL_B_BYTES = 5, /* on SERIAL_B and NodeAssign Assign */
};

/* NodeAssign (0x1F, to node 0 only, id 0x01F: no feeder sends from node
 * 0): a node id given by serial, as CANopen's LSS does, so that one of
 * several nodes answering at one id (factory-fresh ones all start at 1) can
 * be renumbered. Byte 0 the Op:
 *   1 SELECT  1..7 the serial's bytes 0..6: a node whose bytes match is
 *             selected, every other one deselected; no answer
 *   2 ASSIGN  1..5 the serial's bytes 7..11, 6 the new node id (1..63),
 *             7 zero: the node selected (within PROTO_ASSIGN_SELECT_MS)
 *             whose bytes 7..11 match stores the id and answers from it
 *             (CommandAck / CommandReject); every other one stays silent
 * serial_addr.h has the rules. */
enum {
    PROTO_ASSIGN_SELECT = 1,
    PROTO_ASSIGN_ASSIGN = 2,
    PROTO_ASSIGN_SELECT_MS = 1000, /* a Select is good for this long */
};
typedef struct {
    uint8_t op;                           /* PROTO_ASSIGN_* */
    uint8_t serial[PROTO_SERIAL_A_BYTES]; /* SELECT: bytes 0..6; ASSIGN: bytes 7..11 in [0..4] */
    uint8_t node;                         /* ASSIGN: the new node id (the firmware checks 1..63) */
} proto_node_assign;

/* DeviceInfo SERIAL_B's check: the low 16 bits of the CRC-32 of the
 * serial's bytes 0..6 (SERIAL_A's), so that a host pairs the two pages of
 * one node even when several nodes answer at one id. Pure. */
uint16_t proto_serial_check(const uint8_t serial_a[PROTO_SERIAL_A_BYTES]);

/* NodeAssign's fields into d (8 bytes, zeroed) and back (protocol.h's
 * per-message codec: -1 / FW_BAD_VALUE for an Op other than 1, 2 or
 * Assign's byte 7 not zero). */
int proto_enc_node_assign(const proto_node_assign *a, uint8_t *d);
fw_status proto_dec_node_assign(const uint8_t *d, proto_node_assign *a);

#endif
