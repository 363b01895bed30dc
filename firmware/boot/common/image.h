/* image.h - the portable boot core: a slot's state from its
 * bytes, the boot decision, the slot an update goes into. Pure functions
 * over memory: the bootloaders (boards/<board>/boot/), the application's
 * hal_image.c and the host tests share them, so the application reports a
 * slot exactly as the bootloader will treat it.
 *
 * Formats and words: hal/hal_image.h. Refinements made here:
 *   - a slot is runnable only if every header field is right for this board
 *     and slot: magic, format (2: signed; a format-1 image, CRCs only, is
 *     INVALID), header_bytes == 512, board_id, the version NUL-terminated,
 *     link_slot, link_addr, length (a multiple of 4, at least the header
 *     block and a vector table's first two words, at most the slot's
 *     size), header_crc, body_crc, and commit in 1..0xFFFFFFFE with
 *     commit_check == ~commit; and its security counter at least the
 *     board's minimum (below it: REJECTED, whatever its words say);
 *   - the signature is image_sig.h's, checked by the writer and by the
 *     bootloader before a start, not here;
 *   - state words count in the safe direction: a word that is neither
 *     erased nor its exact value (a flipped bit, a program cut short)
 *     counts as written for reject (REJECTED) and as "tried, not confirmed"
 *     for trial and confirm (ON_TRIAL, rejected at the next boot). CONFIRMED
 *     needs trial == TRIAL and confirm == CONFIRM exactly. So no corruption
 *     of a state word makes a slot runnable that was not, and a REJECTED or
 *     ON_TRIAL slot never becomes CONFIRMED or PENDING.
 *
 * Contexts: any but TICK (boot_image_inspect reads the whole image for its
 * CRC: ~8 shifts per byte, about 25 ms for 64 KiB at 168 MHz). No state,
 * no allocation. */
#ifndef BOOT_IMAGE_H
#define BOOT_IMAGE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_image.h"

/* zlib's CRC-32 (firmware/base/crc32.h's crc32_update). */
uint32_t boot_crc32(uint32_t crc, const void *data, uint32_t len);

/* Header bytes 0..59 (little-endian, any alignment) into *h. */
void boot_header_parse(const uint8_t bytes[HAL_IMAGE_FIELD_BYTES], hal_image_header *h);

/* Whether header bytes 0..59 (little-endian, any alignment) are right for
 * this board, slot, its address and size: every field but body_crc, the
 * key and the counter (so it can be checked on the first block of an
 * update, before the body exists), header_crc over the bytes themselves. */
bool boot_header_ok(const uint8_t bytes[HAL_IMAGE_FIELD_BYTES], uint32_t board_id, unsigned slot, uint32_t slot_addr,
                    uint32_t slot_size);

/* The state of slot (0/1) from its bytes slot_mem[0..slot_size) (mapped
 * memory, or a copy), as the bootloader decides it with the board's
 * minimum security counter min_counter. out->commit is the commit word if
 * commit/commit_check hold, else 0; out->header is bytes 0..59 as read
 * (zero if EMPTY). */
void boot_image_inspect(const uint8_t *slot_mem, uint32_t slot_size, unsigned slot, uint32_t board_id,
                        uint32_t slot_addr, uint32_t min_counter, hal_image_slot_info *out);

/* The minimum security counter the board must keep, given the stored one
 * and both slots' states: the highest of stored and the counters of the
 * CONFIRMED slots (an image that confirmed raised it, even when a power
 * cut came before the raise was stored). */
uint32_t boot_counter_floor(const hal_image_slot_info info[HAL_IMAGE_SLOTS], uint32_t stored);

/* The boot decision over both slots' states (hal_image.h's order):
 *   run_slot     the slot to run (0/1), -1 stay in the bootloader;
 *   reject_slot  a slot ON_TRIAL whose reject the bootloader programs
 *                first (-1 none; one at a time: program it, inspect again,
 *                decide again until -1);
 *   trial_slot   the slot whose trial word is programmed before the jump
 *                (== run_slot when it is PENDING, else -1).
 * stay_requested (the shared block's STAY, or a BootCommand Stay): nothing
 * is programmed and nothing runs. ON_TRIAL, INVALID, EMPTY and REJECTED
 * never run. */
typedef struct {
    int run_slot;
    int reject_slot;
    int trial_slot;
} boot_plan;
boot_plan boot_decide(const hal_image_slot_info info[HAL_IMAGE_SLOTS], bool stay_requested);

/* The slot an update goes into, or -1 (nothing it may go into):
 *   running_slot 0/1 (the application): the other one;
 *   running_slot -1 (the bootloader, or an image not started from a slot):
 *     keep the known-good image: not the CONFIRMED slot with the higher
 *     commit if there is one, else not the slot boot_decide would run,
 *     else the first writable slot.
 * A slot that is not writable is never the target, nor a CONFIRMED slot
 * while the other one is not CONFIRMED (it holds the only image known to
 * run: an update from an image on trial would erase it). */
int boot_update_target(const hal_image_slot_info info[HAL_IMAGE_SLOTS], int running_slot,
                       const bool writable[HAL_IMAGE_SLOTS]);

/* The commit an update of the other slot's neighbour gets: the other
 * slot's commit + 1 (1 if it has none; 0 if it is at the maximum, which
 * the writer refuses). */
uint32_t boot_next_commit(const hal_image_slot_info *other);

enum {
    BOOT_IMAGE_MIN_BYTES = HAL_IMAGE_HEADER_BYTES + 8, /* the header block and SP, reset vector */
    BOOT_HEADER_CRC_BYTES = 56,                        /* header_crc covers bytes 0..55 */
    BOOT_OFF_HEADER_CRC = 56,
    BOOT_OFF_LENGTH = 28,
    BOOT_OFF_SECURITY_COUNTER = 44,
    BOOT_OFF_KEY_ID = 48,
};

#endif
