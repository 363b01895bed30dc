/* image.c - see image.h. */
#include "firmware/boot/common/image.h"

#include "firmware/base/assert.h"
#include "firmware/base/bytes.h"
#include "firmware/base/crc32.h"

uint32_t boot_crc32(uint32_t crc, const void *data, uint32_t len)
{
    return crc32_update(crc, data, len);
}

void boot_header_parse(const uint8_t bytes[HAL_IMAGE_FIELD_BYTES], hal_image_header *h)
{
    FW_ASSERT(bytes != 0 && h != 0);
    h->magic = le_get32(bytes + 0);
    h->format = le_get16(bytes + 4);
    h->header_bytes = le_get16(bytes + 6);
    h->board_id = le_get32(bytes + 8);
    for (unsigned i = 0; i < HAL_IMAGE_VERSION_BYTES; i++) {
        h->version[i] = bytes[12 + i];
    }
    h->length = le_get32(bytes + BOOT_OFF_LENGTH);
    h->body_crc = le_get32(bytes + 32);
    h->link_slot = le_get32(bytes + 36);
    h->link_addr = le_get32(bytes + 40);
    h->security_counter = le_get32(bytes + BOOT_OFF_SECURITY_COUNTER);
    for (unsigned i = 0; i < HAL_IMAGE_KEY_ID_BYTES; i++) {
        h->key_id[i] = bytes[BOOT_OFF_KEY_ID + i];
    }
    h->header_crc = le_get32(bytes + BOOT_OFF_HEADER_CRC);
}

bool boot_header_ok(const uint8_t bytes[HAL_IMAGE_FIELD_BYTES], uint32_t board_id, unsigned slot, uint32_t slot_addr,
                    uint32_t slot_size)
{
    hal_image_header h;
    boot_header_parse(bytes, &h);
    return h.magic == HAL_IMAGE_MAGIC && h.format == HAL_IMAGE_FORMAT && h.header_bytes == HAL_IMAGE_HEADER_BYTES &&
           h.board_id == board_id && h.version[HAL_IMAGE_VERSION_BYTES - 1] == 0 && h.link_slot == slot &&
           h.link_addr == slot_addr && h.length % 4 == 0 && h.length >= BOOT_IMAGE_MIN_BYTES && h.length <= slot_size &&
           boot_crc32(0, bytes, BOOT_HEADER_CRC_BYTES) == h.header_crc;
}

void boot_image_inspect(const uint8_t *slot_mem, uint32_t slot_size, unsigned slot, uint32_t board_id,
                        uint32_t slot_addr, uint32_t min_counter, hal_image_slot_info *out)
{
    FW_ASSERT(out != 0 && (slot_mem != 0 || slot_size == 0));
    *out = (hal_image_slot_info){.state = HAL_IMAGE_INVALID};
    if (slot_size < BOOT_IMAGE_MIN_BYTES) {
        return;
    }
    if (le_get32(slot_mem) == HAL_IMAGE_ERASED) {
        out->state = HAL_IMAGE_EMPTY;
        return;
    }
    boot_header_parse(slot_mem, &out->header);
    const hal_image_header *h = &out->header;
    if (!boot_header_ok(slot_mem, board_id, slot, slot_addr, slot_size)) {
        return;
    }
    uint32_t commit = le_get32(slot_mem + HAL_IMAGE_OFF_COMMIT);
    uint32_t check = le_get32(slot_mem + HAL_IMAGE_OFF_COMMIT_CHECK);
    if (commit == 0 || commit == HAL_IMAGE_ERASED || check != ~commit) {
        return; /* not completely written (or the words corrupted) */
    }
    if (boot_crc32(0, slot_mem + HAL_IMAGE_HEADER_BYTES, h->length - HAL_IMAGE_HEADER_BYTES) != h->body_crc) {
        return;
    }
    out->commit = commit;
    uint32_t trial = le_get32(slot_mem + HAL_IMAGE_OFF_TRIAL);
    uint32_t confirm = le_get32(slot_mem + HAL_IMAGE_OFF_CONFIRM);
    uint32_t reject = le_get32(slot_mem + HAL_IMAGE_OFF_REJECT);
    if (reject != HAL_IMAGE_ERASED || h->security_counter < min_counter) {
        out->state = HAL_IMAGE_REJECTED; /* rejected, or revoked by a higher counter */
    } else if (trial == HAL_IMAGE_TRIAL && confirm == HAL_IMAGE_CONFIRM) {
        out->state = HAL_IMAGE_CONFIRMED;
    } else if (trial != HAL_IMAGE_ERASED || confirm != HAL_IMAGE_ERASED) {
        out->state = HAL_IMAGE_ON_TRIAL; /* tried (or a word corrupted): not confirmed */
    } else {
        out->state = HAL_IMAGE_PENDING;
    }
}

/* The slot in state st with the higher commit (-1 none). */
static int newest(const hal_image_slot_info info[HAL_IMAGE_SLOTS], hal_image_state st)
{
    int best = -1;
    for (int s = 0; s < HAL_IMAGE_SLOTS; s++) {
        if (info[s].state == st && (best < 0 || info[s].commit > info[best].commit)) {
            best = s;
        }
    }
    return best;
}

boot_plan boot_decide(const hal_image_slot_info info[HAL_IMAGE_SLOTS], bool stay_requested)
{
    boot_plan p = {.run_slot = -1, .reject_slot = -1, .trial_slot = -1};
    if (stay_requested) {
        return p;
    }
    p.reject_slot = newest(info, HAL_IMAGE_ON_TRIAL);
    int s = newest(info, HAL_IMAGE_PENDING);
    if (s >= 0) {
        p.run_slot = s;
        p.trial_slot = s;
        return p;
    }
    p.run_slot = newest(info, HAL_IMAGE_CONFIRMED);
    return p;
}

uint32_t boot_counter_floor(const hal_image_slot_info info[HAL_IMAGE_SLOTS], uint32_t stored)
{
    uint32_t floor = stored;
    for (unsigned s = 0; s < HAL_IMAGE_SLOTS; s++) {
        if (info[s].state == HAL_IMAGE_CONFIRMED && info[s].header.security_counter > floor) {
            floor = info[s].header.security_counter;
        }
    }
    return floor;
}

/* Whether slot t may be erased for an update: writable, and not holding
 * the only CONFIRMED image. */
static bool may_target(const hal_image_slot_info info[HAL_IMAGE_SLOTS], int t, const bool writable[HAL_IMAGE_SLOTS])
{
    return writable[t] && !(info[t].state == HAL_IMAGE_CONFIRMED && info[1 - t].state != HAL_IMAGE_CONFIRMED);
}

int boot_update_target(const hal_image_slot_info info[HAL_IMAGE_SLOTS], int running_slot,
                       const bool writable[HAL_IMAGE_SLOTS])
{
    int keep;
    if (running_slot == 0 || running_slot == 1) {
        keep = running_slot;
    } else {
        keep = newest(info, HAL_IMAGE_CONFIRMED);
        if (keep < 0) {
            keep = boot_decide(info, false).run_slot;
        }
    }
    if (keep >= 0) {
        return may_target(info, 1 - keep, writable) ? 1 - keep : -1;
    }
    for (int s = 0; s < HAL_IMAGE_SLOTS; s++) {
        if (may_target(info, s, writable)) {
            return s;
        }
    }
    return -1;
}

uint32_t boot_next_commit(const hal_image_slot_info *other)
{
    if (other->commit >= HAL_IMAGE_ERASED - 1u) {
        return 0;
    }
    return other->commit + 1u;
}
