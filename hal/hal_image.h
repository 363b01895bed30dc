/* hal_image.h - the application image slots and the boot handshake
 * (firmware updates): what a slot holds, how its state is written, and what the
 * application may ask of the board about them.
 *
 * Two slots, A (0) and B (1), each holding one image linked for it
 * (executed in place, never copied). A slot starts with a 512-byte header
 * block; the image's vector table follows at slot + HAL_IMAGE_HEADER_BYTES
 * (512-byte aligned, as VTOR needs for the STM32F405's 98 vectors).
 *
 *   stm32f405-feeder: A = flash sector 5 (0x08020000, 128 KiB),
 *                     B = flash sector 6 (0x08040000, 128 KiB).
 *   qemu-netduinoplus2: A = SRAM 0x20020000, B = SRAM 0x20004000 (64 KiB
 *                     each; QEMU keeps SRAM across its system reset),
 *                     written with flash semantics by the board's driver.
 *   host-sim:         two RAM slots (nothing runs from them).
 *
 * Header block (little-endian, format 2: signed; the image file carries
 * bytes 0..255 and the signature as built, every other byte erased):
 *   off size
 *     0  u32 magic          HAL_IMAGE_MAGIC
 *     4  u16 format         HAL_IMAGE_FORMAT
 *     6  u16 header_bytes   HAL_IMAGE_HEADER_BYTES
 *     8  u32 board_id       HAL_IMAGE_BOARD_*
 *    12  u8  version[16]    the build's VERSION, ASCII, NUL-padded (15 max)
 *    28  u32 length         bytes of the image from the slot's start
 *                           (header block included), a multiple of 4
 *    32  u32 body_crc       CRC-32 (zlib's) of bytes [header_bytes, length)
 *    36  u32 link_slot      0 (A) or 1 (B): the slot it is linked for
 *    40  u32 link_addr      the slot's address it is linked for
 *    44  u32 security_counter  the build's SECURITY_COUNTER: refused below
 *                           the board's minimum (hal_image_min_counter)
 *    48  u8  key_id[8]      the signing key's id: the first 8 bytes of
 *                           SHA-512 of its 32-byte public key
 *    56  u32 header_crc     CRC-32 of bytes 0..55
 *    60..63                 erased (0xFF)
 *    64  u8  public_key[32] the signer's public key, for host tools (a
 *                           file checked before it is sent); the board
 *                           verifies with its own key, never this one
 *    96..255                erased (0xFF)
 *   448  u8  signature[64]  Ed25519 (RFC 8032) by that key over bytes
 *                           0..255 followed by bytes [header_bytes, length)
 *                           (the body): every field above, the erased rest
 *                           of the signed part, and the whole body
 *   Bytes 256..447 are not signed: the state words below, the rest erased
 *   (an update whose file sets any of them is refused).
 *   State words: erased (0xFFFFFFFF) in the file; each is programmed once,
 *   from erased to its value, never back (flash semantics); not covered by
 *   a CRC, so only the exact value counts as the state it names (one
 *   flipped bit never turns an erased word into a state), and a word that
 *   is neither erased nor its value counts in the safe direction: reject
 *   as written, trial or confirm as "tried, not confirmed" (ON_TRIAL;
 *   firmware/boot/common/image.h):
 *   256  u32 commit         the update's sequence number (1..0xFFFFFFFE),
 *   260  u32 commit_check   ~commit; both programmed by the writer after
 *                           the whole image was written, read back and its
 *                           signature verified: the image is complete and
 *                           signed. Higher commit = newer.
 *   264  u32 trial          HAL_IMAGE_TRIAL: the bootloader started it once
 *                           on trial (programmed before the jump)
 *   268  u32 confirm        HAL_IMAGE_CONFIRM: the image confirmed itself
 *   272  u32 reject         HAL_IMAGE_REJECT: never run again (a trial that
 *                           did not confirm, a rollback, a signature that
 *                           failed at boot)
 *
 * A slot's state (hal_image_state): EMPTY (magic erased), INVALID (any
 * header field wrong for this board and slot, a CRC wrong, or no commit:
 * a partial write), PENDING (committed, not yet tried), TRIAL (tried, not
 * confirmed), CONFIRMED, REJECTED (its reject word, or a security counter
 * below the board's minimum: never run again). The signature is not part
 * of the state (a state costs a CRC, a signature 44 ms): the writer checks
 * it before it programs the commit words, the bootloader before it starts
 * an image (firmware/boot/common/image_sig.h).
 *
 * The boot decision (the bootloader, on every reset, in this order):
 *   1. a stay request in the shared block, or a BootCommand Stay within
 *      the window after reset: stay in the bootloader;
 *   2. a slot in TRIAL (it was started and did not confirm before this
 *      reset): program its reject;
 *   3. a slot PENDING (the higher commit if both): its signature checked
 *      (else its reject programmed, and decide again), its trial
 *      programmed, the watchdog started, run it;
 *   4. the CONFIRMED slot with the higher commit: its signature checked
 *      (else as in 3.), run it;
 *   5. none: stay in the bootloader.
 * It never runs an INVALID, EMPTY or REJECTED slot, nor one whose
 * signature does not verify with the board's key.
 *
 * The shared block: HAL_BOOT_SHARED_BYTES of RAM at the top of the chip's
 * 128 KiB SRAM (0x2001FFC0 on both boards), linked by neither image's
 * sections, never zeroed by start-up: the application leaves a request in
 * it before a reset, the bootloader says there which slot it started. */
#ifndef HAL_IMAGE_H
#define HAL_IMAGE_H

#include <stdint.h>

#include "hal/hal_common.h"

#define HAL_IMAGE_MAGIC   0x474D4946u /* "FIMG" */
#define HAL_IMAGE_FORMAT  2u          /* 1 was CRC-only: refused */
#define HAL_IMAGE_TRIAL   0x4C414954u /* "TIAL" */
#define HAL_IMAGE_CONFIRM 0x464E4F43u /* "CONF" */
#define HAL_IMAGE_REJECT  0x544A4552u /* "REJT" */
#define HAL_IMAGE_ERASED  0xFFFFFFFFu

enum {
    HAL_IMAGE_SLOTS = 2,
    HAL_IMAGE_HEADER_BYTES = 512,
    HAL_IMAGE_OFF_COMMIT = 256,
    HAL_IMAGE_OFF_COMMIT_CHECK = 260,
    HAL_IMAGE_OFF_TRIAL = 264,
    HAL_IMAGE_OFF_CONFIRM = 268,
    HAL_IMAGE_OFF_REJECT = 272,
    HAL_IMAGE_VERSION_BYTES = 16,
    HAL_IMAGE_KEY_ID_BYTES = 8,
    HAL_IMAGE_FIELD_BYTES = 60,    /* bytes 0..59: the fields (hal_image_header) */
    HAL_IMAGE_SIGNED_HEADER = 256, /* bytes 0..255 of the block are signed */
    HAL_IMAGE_OFF_PUBLIC_KEY = 64,
    HAL_IMAGE_OFF_SIGNATURE = 448,
    HAL_IMAGE_SIGNATURE_BYTES = 64,
    HAL_IMAGE_PUBLIC_KEY_BYTES = 32,
};

/* Board ids (header board_id; DeviceInfo). */
enum {
    HAL_IMAGE_BOARD_STM32F405_FEEDER = 1,
    HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2 = 2,
    HAL_IMAGE_BOARD_HOST_SIM = 3,
};

typedef struct {
    uint32_t magic;
    uint16_t format;
    uint16_t header_bytes;
    uint32_t board_id;
    uint8_t version[HAL_IMAGE_VERSION_BYTES];
    uint32_t length;
    uint32_t body_crc;
    uint32_t link_slot;
    uint32_t link_addr;
    uint32_t security_counter;
    uint8_t key_id[HAL_IMAGE_KEY_ID_BYTES];
    uint32_t header_crc;
} hal_image_header; /* bytes 0..59 of the header block */

typedef enum {
    HAL_IMAGE_EMPTY = 0,
    HAL_IMAGE_INVALID = 1,
    HAL_IMAGE_PENDING = 2,
    HAL_IMAGE_ON_TRIAL = 3,
    HAL_IMAGE_CONFIRMED = 4,
    HAL_IMAGE_REJECTED = 5,
} hal_image_state;

typedef struct {
    hal_image_state state;
    uint32_t commit;         /* the sequence number, 0 if none */
    hal_image_header header; /* as read (meaningful unless EMPTY) */
} hal_image_slot_info;

/* The shared RAM block's requests (application -> bootloader). */
typedef enum {
    HAL_BOOT_RUN = 0,  /* the boot decision as above */
    HAL_BOOT_STAY = 1, /* stay in the bootloader */
} hal_boot_request;

enum { HAL_BOOT_SHARED_BYTES = 64 };

/* Any context but TICK. The board's id (HAL_IMAGE_BOARD_*). */
uint32_t hal_image_board_id(void);

/* Any context but TICK. The slot this image runs from (0, 1), or -1 when
 * it was not started from a slot (host-sim; loaded by a debugger). */
int hal_image_running_slot(void);

/* Any context but TICK. Usable bytes of slot (0 if no such slot). */
uint32_t hal_image_slot_size(unsigned slot);

/* Any context but TICK. 1 if the board can write slot. */
int hal_image_slot_writable(unsigned slot);

/* BACKGROUND. Whether header bytes 0..59 (as an update brings them, any
 * alignment) are right for slot on this board: every field the bootloader
 * checks but body_crc, the key and the counter (magic, format,
 * header_bytes, board_id, version, link_slot, link_addr, length within
 * the slot, header_crc). 1 or 0. The firmware checks an update's first
 * block with the bootloader's rules before anything is erased. */
int hal_image_header_ok(unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES]);

/* Any context but TICK. The public key every image must be signed with
 * on this board: the bootloader's own (the key block it was built with),
 * 32 bytes, Ed25519; NULL when the board has none (no bootloader, an
 * erased or damaged key block): every update is then refused. */
const uint8_t *hal_image_boot_key(void);

/* BACKGROUND. The board's minimum security counter: an image whose header
 * counter is below it is refused by the writer and never run. Kept where
 * a power cut can not lower it (firmware/boot/common/sec_counter.h). */
uint32_t hal_image_min_counter(void);

/* BACKGROUND, outputs off. Raises the minimum to value (nothing if it is
 * not above): an image with that counter confirmed. 0, or -1 (the record
 * could not be written: the minimum stays as it was; the bootloader raises
 * it at the next start from the confirmed image itself). */
HAL_MUST_CHECK int hal_image_raise_counter(uint32_t value);

/* BACKGROUND. The slot an update goes into (0/1), or -1 (none may be
 * written): the other one than the running slot; not started from a
 * slot, the one not holding the image to keep; never the slot holding
 * the only CONFIRMED image (firmware/boot/common/image.h,
 * boot_update_target). */
int hal_image_update_target(void);

/* BACKGROUND. Copies len bytes of slot from offset into buf (the read-back
 * of an update before its commit: the firmware can not map every slot).
 * 0, or -1 (no such slot, beyond it). */
HAL_MUST_CHECK int hal_image_read(unsigned slot, uint32_t offset, void *buf, uint32_t len);

/* BACKGROUND. The slot's state, decided as the bootloader decides it (the
 * board's minimum security counter included). */
void hal_image_slot_get(unsigned slot, hal_image_slot_info *info);

/* BACKGROUND, outputs off, never the running slot (-1). Erases the slot
 * (the watchdog is kept fed: a 128 KiB sector takes up to 2 s). */
HAL_MUST_CHECK int hal_image_erase(unsigned slot);

/* BACKGROUND, outputs off, never the running slot (-1). Programs len
 * bytes at offset (multiples of 4, within the slot). 0 or -1. */
HAL_MUST_CHECK int hal_image_program(unsigned slot, uint32_t offset, const void *data, uint32_t len);

/* BACKGROUND. Programs a state word of slot (HAL_IMAGE_OFF_COMMIT and
 * _COMMIT_CHECK after an update, _CONFIRM of the running slot, _REJECT
 * for a rollback).
 * 0, or -1 (not erased, not writable, the outputs on). */
HAL_MUST_CHECK int hal_image_set_word(unsigned slot, uint32_t offset, uint32_t value);

/* BACKGROUND, outputs off. Leaves req in the shared block and resets the
 * chip. Does not return on a board; host-sim records it and returns. */
void hal_image_reset(hal_boot_request req);

#endif
