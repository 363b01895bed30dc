/* serial_addr.h - the node's serial on the bus: the MCU's unique id
 * (hal_board_uid, 12 bytes, read once by app_init) on DeviceInfo's SERIAL
 * pages, and the selection of NodeAssign, the command addressed by serial
 * (firmware/proto/protocol.h; CANopen's LSS does the same), so that one of
 * several nodes answering at one id can be given its own.
 *
 * NodeAssign is sent to node 0 and every node sees it. A Select (the
 * serial's bytes 0..6) selects the node whose bytes match and deselects
 * every other; an Assign (bytes 7..11, the new id) is for this node only
 * if it is selected, the Select is younger than PROTO_ASSIGN_SELECT_MS and
 * bytes 7..11 match: the whole serial, in two frames, one right after the
 * other. Any Assign ends the selection, as does any Select for another
 * serial, so a second host's exchange can not complete a first one's
 * half. Nothing answers a Select; only the node addressed answers an
 * Assign (protocol.c carries it out: the id stored, cfg_save_node_id,
 * then in use at once).
 *
 * BACKGROUND (INIT for serial_addr_init); no tick involvement. */
#ifndef FW_SERIAL_ADDR_H
#define FW_SERIAL_ADDR_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_board.h"
#include "firmware/proto/protocol.h"

_Static_assert((int)HAL_UID_BYTES == (int)PROTO_SERIAL_BYTES, "the serial is the MCU's unique id");

/* INIT: the serial (kept: uid must outlive the firmware, app_uid's);
 * nothing selected. */
void serial_addr_init(const uint8_t uid[HAL_UID_BYTES]);

/* BACKGROUND: DeviceInfo page SERIAL_A or SERIAL_B into g (g->page set by
 * the caller). */
void serial_addr_info(proto_info *g);

/* BACKGROUND: a decoded NodeAssign at tick now (ticks_per_ms the tick's
 * rate / 1000). True only for an Assign addressed to this node (the
 * caller carries it out and answers); false for a Select (the selection
 * updated) and for an Assign for another node (stay silent). */
bool serial_addr_match(const proto_node_assign *a, uint32_t now, uint32_t ticks_per_ms);

#endif
