/* update.h - the application's side of a firmware update: the
 * block transfer's image sink (TRANSFER_TARGET_IMAGE), BootCommand, the
 * slots' DeviceInfo pages and the self-confirmation of an image on trial.
 * Thin over hal_image.h: the slot layout, the header and the state words
 * are defined there; the board decides a slot's state as its bootloader
 * does (hal_image_slot_get).
 *
 * The sink (the contract of docs/protocol.md, "Firmware update"):
 *   begin: the target is the slot this image does not run from (not
 *     started from a slot: the one that does not hold the newest runnable
 *     image); none writable -> SlotReadOnly; length < 520, not a multiple
 *     of 4 or beyond the slot -> OutOfRange. Nothing is erased.
 *   write at offset 0: header bytes 0..47 checked (magic, format,
 *     header_bytes, this board's id, link_slot and link_addr of the target,
 *     length = Begin's, header_crc) and the state words of the block
 *     erased in the data -> else BadData, nothing erased or written. Then
 *     the slot is erased and the bytes programmed; later blocks are
 *     programmed in order (a flash failure: Storage).
 *   commit: the slot read back: header_crc and body_crc must hold (else
 *     BadData); then commit = the other slot's commit + 1 and commit_check
 *     = ~commit are programmed, in that order: the slot is PENDING. A
 *     power cut before the second word leaves it INVALID, the other slot
 *     is never written.
 *   abort: nothing to undo (the slot stays INVALID: no commit).
 *
 * Self-confirmation (update_poll): an image started on trial programs its
 * confirm word once its tick has run >= UPDATE_CONFIRM_MS, no latched
 * fault or SUP_FLAG_DEGRADED is raised, no activated coefficient set was
 * refused at boot, at least one command addressed to it was accepted, and
 * the drive is IDLE (flash is programmed with the outputs off: a running
 * drive makes it wait).
 *
 * Contexts: update_init INIT; everything else BACKGROUND. Never the tick. */
#ifndef FW_UPDATE_H
#define FW_UPDATE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_image.h"
#include "firmware/base/status.h"
#include "firmware/proto/protocol.h"
#include "firmware/proto/transfer.h"

enum {
    UPDATE_MIN_BYTES = HAL_IMAGE_HEADER_BYTES + 8, /* 520: a header block and a vector table's first two words */
    UPDATE_CONFIRM_MS = 500,                       /* the tick's run before an image on trial may confirm */
    UPDATE_RESET_DELAY_MS = 20, /* after BootCommand's ack: the frame is out (within the contract's 50 ms) */
};

/* BootCommand.Action (protocol.h's; the application answers Boot with
 * WrongState) */
enum {
    UPDATE_BOOT_RESET = PROTO_BOOT_RESET,
    UPDATE_BOOT_STAY = PROTO_BOOT_STAY,
    UPDATE_BOOT_ROLLBACK = PROTO_BOOT_ROLLBACK,
    UPDATE_BOOT_BOOT = PROTO_BOOT_BOOT,
};

/* DeviceInfo slot page, byte 1 (protocol.h's) */
#define UPDATE_SLOT_STATE_MASK PROTO_SLOT_STATE_MASK /* hal_image_state */
#define UPDATE_SLOT_RUNNING    PROTO_SLOT_RUNNING
#define UPDATE_SLOT_WRITABLE   PROTO_SLOT_WRITABLE
#define UPDATE_SLOT_TARGET     PROTO_SLOT_TARGET

extern const transfer_sink update_image_sink;

/* INIT (app_init, after protocol_init): reads both slots once; an image
 * running from a slot ON_TRIAL has to confirm itself. */
void update_init(void);

/* BACKGROUND, every main loop pass: the reset a BootCommand asked for,
 * once its ack had time to go out; the self-confirmation. */
void update_poll(void);

/* BACKGROUND. BootCommand's action (bits 4-7 zero, checked by the codec):
 * BadValue (0, 5..15), WrongState (Boot; the drive not IDLE; a transfer
 * receiving; a reset already on its way), NoImage (Rollback without a
 * CONFIRMED other slot, or not started from a slot), Storage (the reject
 * word could not be programmed). FW_OK: answer CommandAck; the reset
 * follows UPDATE_RESET_DELAY_MS later. */
fw_status update_boot_command(uint8_t action);

/* BACKGROUND: a BootCommand's reset is on its way (Enable refused). */
bool update_reset_pending(void);

/* BACKGROUND: a command addressed to this node or broadcast was carried
 * out (the confirmation's "heard the bus"). */
void update_heard_bus(void);

/* BACKGROUND. The slot this image would update (0/1), or -1 (none writable). */
int update_target(void);

/* BACKGROUND. The slot's state as the board decides it (cached: re-read
 * after every write to it), and the DeviceInfo flags byte for it. */
const hal_image_slot_info *update_slot(unsigned slot);
uint8_t update_slot_flags(unsigned slot);

/* BACKGROUND: true once this run confirmed its slot (or had nothing to
 * confirm: not on trial). */
bool update_confirmed(void);

#endif
