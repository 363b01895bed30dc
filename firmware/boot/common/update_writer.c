/* update_writer.c - see update_writer.h. */
#include "firmware/boot/common/update_writer.h"

#include "firmware/base/assert.h"
#include "firmware/base/bytes.h"
#include "firmware/base/crc32.h"

enum {
    MIN_BYTES = HAL_IMAGE_HEADER_BYTES + 8, /* a header block and two vectors */
    HDR_BYTES = 48,                         /* bytes 0..47: hal_image_header */
    OFF_LENGTH = 28,
    OFF_BODY_CRC = 32,
};

fw_status upd_begin(upd_writer *w, const upd_flash *flash, int slot, uint32_t slot_size, uint32_t commit,
                    uint32_t length)
{
    FW_ASSERT(w != 0 && flash != 0 && flash->erase && flash->program && flash->read && flash->header_ok);
    *w = (upd_writer){.flash = flash, .slot = -1};
    if (slot < 0 || slot >= HAL_IMAGE_SLOTS) {
        return FW_SLOT_READ_ONLY;
    }
    if (length < MIN_BYTES || length > slot_size || length % 4u || commit == 0) {
        return FW_OUT_OF_RANGE;
    }
    *w = (upd_writer){
        .flash = flash, .slot = slot, .slot_size = slot_size, .commit = commit, .length = length, .open = true};
    return FW_OK;
}

/* The first block: a header for this board and slot, of Begin's length. */
static bool first_block_ok(const upd_writer *w, const uint8_t *data, uint32_t len)
{
    return len >= HDR_BYTES && w->flash->header_ok(w->flash->ctx, (unsigned)w->slot, data) &&
           le_get32(data + OFF_LENGTH) == w->length;
}

/* No byte of data (at offset) over the state words but erased ones: the
 * file does not choose them. */
static bool state_words_erased(uint32_t offset, const uint8_t *data, uint32_t len)
{
    for (uint32_t i = 0; i < len; i++) {
        uint32_t at = offset + i;
        if (at >= HAL_IMAGE_OFF_COMMIT && at < HAL_IMAGE_OFF_REJECT + 4u && data[i] != 0xFFu) {
            return false;
        }
    }
    return true;
}

fw_status upd_write(upd_writer *w, uint32_t offset, const uint8_t *data, uint32_t len)
{
    if (!w->open || w->failed) {
        return FW_WRONG_STATE;
    }
    if (offset != w->written || len % 4u || len > w->length - w->written) {
        return FW_BAD_VALUE;
    }
    if (!state_words_erased(offset, data, len)) {
        return FW_BAD_DATA;
    }
    if (offset == 0) {
        if (!first_block_ok(w, data, len)) {
            return FW_BAD_DATA; /* nothing erased: another board's or a corrupted file */
        }
        if (w->flash->erase(w->flash->ctx, (unsigned)w->slot) != 0) {
            w->failed = true;
            return FW_STORAGE;
        }
    }
    if (len && w->flash->program(w->flash->ctx, (unsigned)w->slot, offset, data, len) != 0) {
        w->failed = true;
        return FW_STORAGE;
    }
    w->written += len;
    return FW_OK;
}

/* The slot read back: header as received (for this board and slot, the
 * length) and the body's CRC. */
static fw_status verify(const upd_writer *w)
{
    uint8_t buf[UPD_READ_CHUNK];
    const upd_flash *f = w->flash;
    if (f->read(f->ctx, (unsigned)w->slot, 0, buf, HDR_BYTES) != 0) {
        return FW_STORAGE;
    }
    if (!f->header_ok(f->ctx, (unsigned)w->slot, buf) || le_get32(buf + OFF_LENGTH) != w->length) {
        return FW_BAD_DATA;
    }
    uint32_t body_crc = le_get32(buf + OFF_BODY_CRC), crc = 0;
    for (uint32_t at = HAL_IMAGE_HEADER_BYTES; at < w->length; at += UPD_READ_CHUNK) { /* bounded: the slot */
        uint32_t n = w->length - at < UPD_READ_CHUNK ? w->length - at : UPD_READ_CHUNK;
        if (f->read(f->ctx, (unsigned)w->slot, at, buf, n) != 0) {
            return FW_STORAGE;
        }
        crc = crc32_update(crc, buf, n);
    }
    return crc == body_crc ? FW_OK : FW_BAD_DATA;
}

static int program_word(const upd_writer *w, uint32_t offset, uint32_t value)
{
    uint8_t b[4];
    le_put32(b, value);
    uint8_t r[4];
    const upd_flash *f = w->flash;
    if (f->program(f->ctx, (unsigned)w->slot, offset, b, 4) != 0 ||
        f->read(f->ctx, (unsigned)w->slot, offset, r, 4) != 0) {
        return -1;
    }
    return le_get32(r) == value ? 0 : -1;
}

fw_status upd_commit(upd_writer *w)
{
    if (!w->open || w->failed || w->written != w->length) {
        return FW_WRONG_STATE;
    }
    fw_status r = verify(w);
    if (r == FW_OK && (program_word(w, HAL_IMAGE_OFF_COMMIT, w->commit) != 0 ||
                       program_word(w, HAL_IMAGE_OFF_COMMIT_CHECK, ~w->commit) != 0)) {
        r = FW_STORAGE;
    }
    w->open = false;
    return r;
}

void upd_abort(upd_writer *w)
{
    w->open = false;
}
