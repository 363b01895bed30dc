/* coeff_store.h - coefficient sets (coeff_blob.h) kept in the two slots of
 * hal_cset_nvm.h so that a power cut while one is written leaves the
 * previous one as it was; and the block transfer's sink that writes them
 * (transfer.h, TRANSFER_TARGET_COEFFS).
 *
 * A slot holds one record (byte offsets; 32-bit little-endian words):
 *   0            seq: +1 per set written (serial-number arithmetic)
 *   4            len: the blob's bytes (COEFF_SET_BYTES; a version 1 blob's
 *                COEFF_SET_V1_BYTES: its image ends where the bands begin,
 *                and IMG below is offsetof(fw_coeffs, bands): the record
 *                an older firmware wrote, kept across the update)
 *   8            the blob's 32-byte header, as sent
 *   40           reserved (erased)
 *   64           the set as a fw_coeffs image, which the control loop runs
 *                in place (hal_cset_map: no RAM copy): each payload word
 *                of the blob is programmed at its field's offset as it
 *                arrives; tick_hz (from the header) and the firmware's
 *                sine table are added at commit. This image is the
 *                firmware's own struct layout: never sent anywhere; the
 *                blob read back from it (coeff_store_find's source) is
 *                the blob as sent, field for field.
 *   64 + IMG     CRC-32 of bytes 0 .. 63 + IMG (IMG = sizeof(fw_coeffs)
 *                rounded up to 4)
 *   68 + IMG     COEFF_STORE_COMMIT, programmed last
 *   72 + IMG     COEFF_STORE_FLAG_WORDS activation words
 * COEFF_STORE_RECORD_BYTES in all (10 676 bytes). A record counts only
 * with its commit word, length and CRC right (the sink programs the commit
 * word only after the blob read back from the slot passed the total CRC
 * and coeff_blob_check, and the image coeff_blob_check_image). The activation words start
 * erased; each toggle of "active" programs the next one to 0, so the set
 * is active when an odd number of them are programmed (a toggle cut short
 * is either done or not: both are states the firmware knew). When a
 * record's activation words are used up (COEFF_STORE_FLAG_WORDS toggles,
 * the last one off), activating it again rewrites it into the other slot
 * with the next sequence number and its first activation word programmed,
 * the commit word last (power-safe: until the commit the original is the
 * newest, inactive); so any number of switches between the stored and the
 * built-in set works. The record's format is unchanged.
 *
 * The sink: begin erases the slot that does not hold the set running (if
 * a stored set runs), else the slot that does not hold the newest valid
 * record (what runs, or else the newest, stays until a new one is complete);
 * write takes the bytes in order (any chunk size: whole words are
 * programmed, the rest waits); commit verifies and writes the commit word;
 * abort forgets the partial one (its slot stays uncommitted: invalid).
 *
 * BACKGROUND only, with the outputs off (hal_cset_nvm.h). */
#ifndef FW_COEFF_STORE_H
#define FW_COEFF_STORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "firmware/proto/transfer.h"
#include "firmware/store/coeff_blob.h"
#include "firmware/tick/tick.h"

#define COEFF_STORE_COMMIT 0x53544643u /* "CFTS" */
enum {
    COEFF_STORE_FLAG_WORDS = 32,
    COEFF_STORE_RECORD_BYTES = 64 + (int)((sizeof(fw_coeffs) + 3u) & ~(size_t)3u) + 8 + 4 * COEFF_STORE_FLAG_WORDS,
};

/* What the store holds (DeviceInfo's StoredState). */
typedef enum {
    COEFF_STORED_NONE = 0,    /* no valid record */
    COEFF_STORED_VALID = 1,   /* the newest record is valid, not active */
    COEFF_STORED_ACTIVE = 2,  /* the newest record is valid and activated */
    COEFF_STORED_WRITING = 3, /* a transfer is in progress */
} coeff_stored_state;

/* INIT: forget any transfer in progress (coeff_set_boot calls it). */
void coeff_store_init(void);

/* The newest valid record (active_only: the newest valid record whose
 * activation flag is set) as a blob source in src (its header and its
 * image, memory-mapped: coeff_blob_read reads the blob back as it was
 * sent). Returns its slot, or -1 if there is none (or the board maps no
 * slot). The blob itself is not checked here (coeff_blob_check). */
int coeff_store_find(coeff_src *src, bool active_only);

/* Any: the fw_coeffs image in slot (memory-mapped), or NULL. Only a slot
 * coeff_store_find returned and coeff_blob_check_image accepted may run. */
const fw_coeffs *coeff_store_image(int slot);

/* true if a slot holds a committed, activated record that is not valid
 * (its CRC fails: a bit flipped): a set that should run and can not
 * (DeviceInfo's boot fallback). */
bool coeff_store_active_invalid(void);

/* on: activate the newest valid record (no record: -1); off: clear the
 * flag of every active record. Returns 0 or -1 (flash failed, or the
 * record's activation words are used up). */
int coeff_store_set_active(bool on);

/* What is stored (for DeviceInfo). */
coeff_stored_state coeff_store_state(void);

/* The sink for TRANSFER_TARGET_COEFFS (app.c registers it). Answers:
 * begin: WRONG_STATE with the outputs on, OUT_OF_RANGE for a length other
 * than COEFF_SET_BYTES or COEFF_SET_V1_BYTES, STORAGE if the erase failed; write: WRONG_STATE
 * without a begin, OUT_OF_RANGE for an offset other than the next byte
 * or beyond the length, STORAGE; commit: WRONG_STATE without a begin,
 * BAD_LENGTH if bytes are missing, BAD_DATA if the total CRC or
 * coeff_blob_check fail (at the running tick), STORAGE. */
extern const transfer_sink coeff_store_sink;

#endif
