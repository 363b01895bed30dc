/* update_writer.h - an update written into a slot (the block transfer's
 * TRANSFER_TARGET_IMAGE semantics, docs/protocol.md) over an abstract
 * flash: the one writer of both the application's image sink
 * (firmware/app/update.c, over hal_image.h) and the bootloader's
 * (firmware/boot/core/boot_core.c, over its board's flash driver).
 *
 *   upd_begin(length): the length range (OutOfRange: < 520, over the
 *     slot), no slot to write (SlotReadOnly). Nothing is erased.
 *   upd_write(offset 0): header bytes 0..47 checked (flash->header_ok: magic,
 *     format, header_bytes, board, link_slot/link_addr = the target's,
 *     header_crc) and length == Begin's; the block's bytes over the state
 *     words (256..275) erased (0xFF): else BadData and nothing is erased or
 *     written. Then the slot is erased and the bytes programmed; later
 *     blocks in order (offset == the bytes so far, else BadValue; a flash
 *     failure: Storage, and every later call refused until a new begin).
 *   upd_commit: all bytes in (else WrongState), the slot read back:
 *     header and body CRC must hold (else BadData); then commit (the other
 *     slot's + 1, given at begin) and commit_check = ~commit are programmed
 *     in that order and read back. Until commit_check is in, the slot is
 *     INVALID (boot_image_inspect: no commit); after, PENDING. The other
 *     slot is never touched: a power cut at any point leaves it as it was.
 *   upd_abort: forgets the transfer (the slot stays INVALID).
 *
 * The flash callbacks work on the target slot only; offsets from the
 * slot's start, multiples of 4, lengths multiples of 4 (the transfer's
 * blocks are 72 bytes, an image's length a multiple of 4). erase may take
 * seconds (a 128 KiB sector): the callback keeps the watchdog fed.
 *
 * Contexts: BACKGROUND (the transfer's sink calls); no allocation; every
 * call bounded (a read-back of at most the slot in UPD_READ_CHUNK pieces). */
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
    /* 1 if bytes 0..47 are a header for this board and slot by the
     * bootloader's rules (magic, format, header_bytes, board, link slot
     * and address, length within the slot, header CRC), else 0 */
    int (*header_ok)(void *ctx, unsigned slot, const uint8_t bytes[48]);
} upd_flash;

enum { UPD_READ_CHUNK = 64 };

typedef struct {
    const upd_flash *flash;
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
 * (the other slot's + 1; 0: OutOfRange, the sequence is used up). Nothing
 * is written. */
fw_status upd_begin(upd_writer *w, const upd_flash *flash, int slot, uint32_t slot_size, uint32_t commit,
                    uint32_t length);

/* BACKGROUND. The bytes at offset (see above). */
fw_status upd_write(upd_writer *w, uint32_t offset, const uint8_t *data, uint32_t len);

/* BACKGROUND. Verifies and commits (see above). */
fw_status upd_commit(upd_writer *w);

/* BACKGROUND. */
void upd_abort(upd_writer *w);

#endif
