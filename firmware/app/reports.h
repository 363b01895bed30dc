/* reports.h - the messages the feeder sends about itself: Heartbeat,
 * Status with StatusExt, Diag, DeviceInfo and TransferAck, each built from
 * the modules' snapshots at the moment it is sent and queued through the
 * node's link (firmware/proto/link.h). The protocol's handler sends them
 * as answers and periodically (protocol.c).
 *
 * BACKGROUND; INIT for reports_init. */
#ifndef FW_REPORTS_H
#define FW_REPORTS_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/status.h"

/* INIT (protocol_init): the Heartbeat counter from 0. */
void reports_init(void);

/* A Heartbeat: the state, the faults, last_reject (the reason of the last
 * CommandReject, 0 none) and the counter (+1 per Heartbeat: lost ones
 * show). */
void reports_heartbeat(uint8_t last_reject);

/* A Status and, with it, a StatusExt (the closed loop's mode and flags,
 * the tracked resonance): a host that reads one has the other of the same
 * instant. */
void reports_status(void);

/* A Diag of page (PROTO_DIAG_*): FW_OUT_OF_RANGE for a page that does not
 * exist (nothing sent). can_started: hal_can_start succeeded (the RUN
 * page's health bits). */
fw_status reports_diag(uint8_t page, bool can_started);

/* A DeviceInfo of page (PROTO_INFO_*): FW_OUT_OF_RANGE for a page that does
 * not exist (nothing sent). */
fw_status reports_info(uint8_t page);

/* A TransferAck of the transfer's state now (transfer_get). */
void reports_xfer_ack(void);

#endif
