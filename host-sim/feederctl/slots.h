/* slots.h - the image slots as DeviceInfo describes them (pages SLOT_A,
 * SLOT_B and their version texts): which runs, which an update goes to,
 * and their lines in `info` (text or JSON) and after a flash. Host only. */
#ifndef FEEDERCTL_SLOTS_H
#define FEEDERCTL_SLOTS_H

#include "firmware/proto/protocol.h"
#include "hal/hal_image.h"
#include "host-sim/feederctl/output.h"

/* The slot the running image came from, or -1 (none: the bootloader, or
 * an image not from a slot). */
int slots_running(const proto_info p[PROTO_INFO_PAGES]);
/* The slot an update goes to, or -1 (no writable slot). */
int slots_target(const proto_info p[PROTO_INFO_PAGES]);
/* slot's state (hal_image_state) and its header's version text */
unsigned slots_state(const proto_info p[PROTO_INFO_PAGES], unsigned slot);
void slots_version(const proto_info p[PROTO_INFO_PAGES], unsigned slot, char out[OUT_TEXT_MAX]);

/* The node's signing key and minimum security counter (DeviceInfo pages
 * KEY and SECURITY): 1 with id (8 bytes) and *counter filled, 0 for a node
 * without a key (it refuses every update), -1 for one that does not say
 * (fewer pages: an older firmware). */
int slots_key(const proto_info p[PROTO_INFO_PAGES], uint8_t id[HAL_IMAGE_KEY_ID_BYTES], uint32_t *counter);
/* id as 16 lower-case hex digits (mkimage key-id's form). */
void slots_key_hex(const uint8_t id[HAL_IMAGE_KEY_ID_BYTES], char out[2 * HAL_IMAGE_KEY_ID_BYTES + 1]);

/* One line per slot ("node N: slot A: confirmed, version 1.2.4, CRC
 * 0x..., commit 3, running, read-only"). */
void slots_print_text(unsigned node, const proto_info p[PROTO_INFO_PAGES]);
/* The members board_id, mode, key_id, security_counter (null when the node
 * does not say), active_slot and slots[] of info's JSON. */
void slots_print_json(json_out *j, const proto_info p[PROTO_INFO_PAGES]);

#endif
