/* update_writer.h - an update written into a slot (the block transfer's
 * TRANSFER_TARGET_IMAGE semantics, docs/protocol.md) over an abstract
 * flash: the one writer of both the application's image sink
 * (firmware/app/update.c, over hal_image.h) and the bootloader's
 * (firmware/boot/core/boot_core.c, over its board's flash driver).
 *
 *   upd_begin(length, trust): the length range (OutOfRange: < 520, over
 *     the slot), no slot to write (SlotReadOnly), no key to check with
 *     (Signature). Nothing is erased.
 *   upd_write(offset 0): header bytes 0..59 checked (flash->header_ok:
 *     magic, format 2, header_bytes, board, link_slot/link_addr = the
 *     target's, header_crc) and length == Begin's (else BadData); its key
 *     id the board's (else Signature); its security counter at least the
 *     board's minimum (else SecurityCounter); the block's bytes over the
 *     unsigned part of the header block (256..447: the state words and the
 *     erased rest) erased (0xFF, else BadData). Any of these: nothing is
 *     erased or written. Then the slot is erased and the bytes programmed;
 *     later blocks in order (offset == the bytes so far, else BadValue; a
 *     flash failure: Storage, and every later call refused until a new
 *     begin).
 *   upd_commit: all bytes in (else WrongState), the slot read back in one
 *     pass: header as received and body CRC must hold (else BadData), the
 *     Ed25519 signature over the signed bytes (firmware/boot/common/
 *     image_sig.h) must verify with the board's key (else Signature).
 *     Only then commit (the other slot's + 1, given at begin) and
 *     commit_check = ~commit are programmed in that order and read back.
 *     Until commit_check is in, the slot is INVALID (boot_image_inspect:
 *     no commit); after, PENDING. So an image that fails never becomes
 *     pending. The other slot is never touched: a power cut at any point
 *     leaves it as it was.
 *   upd_abort: forgets the transfer (the slot stays INVALID).
 *
 * The flash callbacks work on the target slot only; offsets from the
 * slot's start, multiples of 4, lengths multiples of 4 (the transfer's
 * blocks are 72 bytes, an image's length a multiple of 4). erase may take
 * seconds (a 128 KiB sector): the callback keeps the watchdog fed.
 *
 * Contexts: BACKGROUND (the transfer's sink calls); no allocation; every
 * call bounded (a read-back of at most the slot in IMAGE_SIG_CHUNK
 * pieces). upd_commit's signature check takes 44 ms for 48 KiB at 168 MHz
 * and about 2.5 KiB of stack (image_sig.h). */
#ifndef FW_UPDATE_WRITER_H
#define FW_UPDATE_WRITER_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_image.h"
#include "firmware/base/status.h"

typedef struct {
    void *ctx;
    int (*erase)(void *ctx, unsigned slot);                                                    /* 0 / -1 */
    int (*program)(void *ctx, unsigned slot, uint32_t offset, const void *data, uint32_t len); /* 0 / -1 */
    int (*read)(void *ctx, unsigned slot, uint32_t offset, void *data, uint32_t len);          /* 0 / -1 */
    /* 1 if bytes 0..59 are a header for this board and slot by the
     * bootloader's rules (magic, format, header_bytes, board, link slot
     * and address, length within the slot, header CRC), else 0 */
    int (*header_ok)(void *ctx, unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES]);
} upd_flash;

/* What an image must satisfy on this board besides its format: signed by
 * pub (NULL: no key, everything refused) and a security counter of at
 * least min_counter. */
typedef struct {
    const uint8_t *pub; /* 32 bytes, or NULL */
    uint32_t min_counter;
} upd_trust;

typedef struct {
    const upd_flash *flash;
    const uint8_t *pub; /* the board's key (upd_trust's) */
    uint8_t key_id[HAL_IMAGE_KEY_ID_BYTES];
    uint32_t min_counter;
    int slot; /* the target, -1 none */
    uint32_t slot_size;
    uint32_t commit;  /* the commit word it will get */
    uint32_t length;  /* Begin's */
    uint32_t written; /* bytes programmed so far */
    bool open;        /* between a successful begin and commit/abort */
    bool failed;      /* a flash operation failed: refused until a new begin */
} upd_writer;

/* BACKGROUND. Opens an update of length bytes into slot (-1: none writable:
 * SlotReadOnly) of slot_size bytes; commit is the number it will carry
 * (the other slot's + 1; 0: OutOfRange, the sequence is used up); trust
 * the board's key and minimum counter (copied). Nothing is written. */
fw_status upd_begin(upd_writer *w, const upd_flash *flash, int slot, uint32_t slot_size, uint32_t commit,
                    uint32_t length, const upd_trust *trust);

/* BACKGROUND. The bytes at offset (see above). */
fw_status upd_write(upd_writer *w, uint32_t offset, const uint8_t *data, uint32_t len);

/* BACKGROUND. Verifies and commits (see above). */
fw_status upd_commit(upd_writer *w);

/* BACKGROUND. */
void upd_abort(upd_writer *w);

#endif
