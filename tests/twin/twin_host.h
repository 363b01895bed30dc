/* twin_host.h - the tests' CAN host on the twin's bus, in process and in
 * virtual time: the firmware's own codec (firmware/proto/protocol.h, the
 * one feederctl links) and host-sim's block-transfer host
 * (transfer_host.h) over the bus model. Waiting advances the twin, so a
 * test's timing is the board's, whatever the machine is doing. */
#ifndef TWIN_HOST_H
#define TWIN_HOST_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/proto/protocol.h"
#include "host-sim/feederctl/transfer_host.h"
#include "host-sim/twin/twin_board.h"

typedef struct {
    twin_board *b;
    twin *t;
    twin_mcu *m;
    unsigned node;
    /* every frame the node sent, decoded, since the last th_drain */
    proto_msg rx[4096];
    twin_time rx_t[4096];
    unsigned nrx;
    bool failed; /* the twin stopped: the message is in its stop message */
} th;

/* A board with the default plant and flash-all.hex programmed and powered
 * on; NULL on failure (printed). */
th *th_new(const char *hex, const twin_board_options *o);
void th_free(th *h);

/* The host and its board as they are now (twin_board_save): restored
 * into the same host, the board and the frames collected are back at that
 * moment (a scenario from a booted board without booting it again). 0, or
 * -1 (another host's). */
typedef struct th_snapshot th_snapshot;
th_snapshot *th_save(th *h);
int th_restore(th *h, const th_snapshot *s);
void th_snapshot_free(th_snapshot *s);

/* Runs the twin for s seconds of virtual time (collecting frames). false
 * if it stopped. */
bool th_run(th *h, double s);
/* Sends a message to the node (h->node; m->node is set). */
void th_send(th *h, proto_msg *m);
/* Runs until the node sends a message with this cmd (after any already
 * collected since the last drain), up to timeout_s; true with *out. */
bool th_wait(th *h, unsigned cmd, double timeout_s, proto_msg *out);
/* A command and its answer: CommandAck (0) or CommandReject (its reason);
 * -1 without an answer. */
int th_command(th *h, proto_msg *m, double timeout_s);
/* Forgets the frames collected. */
void th_drain(th *h);
/* The count of collected messages with cmd. */
unsigned th_count(const th *h, unsigned cmd);
/* An InfoRequest page (true with *out). */
bool th_info(th *h, uint8_t page, proto_info *out);
bool th_diag(th *h, uint8_t page, proto_diag *out);
bool th_status(th *h, proto_status *out);
bool th_get_param(th *h, uint8_t index, int32_t *value);
/* SetParam: 0 (its ParamValue echoes the value), a CommandReject's
 * reason, -1 without an answer. */
int th_set_param(th *h, uint8_t index, int32_t value);
/* The block transfer to target, through host-sim's transfer host. */
xfer_status th_upload(th *h, unsigned target, const uint8_t *data, uint32_t len, xfer_result *r);
double th_seconds(const th *h);

#endif
