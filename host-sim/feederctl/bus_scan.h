/* bus_scan.h - who answers on the bus: one broadcast HeartbeatRequest and
 * InfoRequests for the serial pages (DeviceInfo SERIAL_A, SERIAL_B), every
 * answer collected until the session's timeout, the two serial pages of a
 * node paired by SERIAL_B's check (proto_serial_check) even where several
 * nodes answer at one id: scan and set-node's view of the bus.
 *
 * A serial is the node's hal_board_uid, 12 bytes, written as 24 lowercase
 * hex digits in byte order (bus_serial_text; bus_serial_parse takes either
 * case). Host only. */
#ifndef FEEDERCTL_BUS_SCAN_H
#define FEEDERCTL_BUS_SCAN_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/proto/protocol.h"
#include "host-sim/feederctl/session.h"

enum {
    BUS_SERIALS_PER_ID = 8, /* distinct serials kept per id (more: counted, not kept) */
    BUS_SERIAL_TEXT = 2 * PROTO_SERIAL_BYTES + 1,
};

typedef struct {
    bool seen;          /* a Heartbeat (or any serial page) came from this id */
    proto_heartbeat hb; /* the last Heartbeat (one node's of several at a duplicate id) */
    unsigned serials;   /* distinct serials paired at this id */
    uint8_t serial[BUS_SERIALS_PER_ID][PROTO_SERIAL_BYTES];
    unsigned halves_a, halves_b; /* serial pages seen (a node of an older firmware sends none) */
} bus_node;

typedef struct {
    bus_node id[PROTO_NODE_MAX + 1]; /* by node id; [0] unused */
} bus_view;

/* The broadcasts, then every answer until the timeout into *v. 0 or the
 * exit status (the transport failed). */
int bus_scan(session *s, bus_view *v);

/* How many of n's serials are kept in n->serial (at most BUS_SERIALS_PER_ID). */
unsigned bus_kept(const bus_node *n);

/* Two or more distinct serials answer at id. */
bool bus_duplicate(const bus_node *n);

/* The id a serial answers at, or 0 if none. */
unsigned bus_find(const bus_view *v, const uint8_t serial[PROTO_SERIAL_BYTES]);

void bus_serial_text(const uint8_t serial[PROTO_SERIAL_BYTES], char out[BUS_SERIAL_TEXT]);

/* 24 hex digits into serial: 0, or -1 (anything else). */
int bus_serial_parse(const char *text, uint8_t serial[PROTO_SERIAL_BYTES]);

#endif
