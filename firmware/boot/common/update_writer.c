/* update_writer.c - see update_writer.h. */
#include "firmware/boot/common/update_writer.h"

#include "firmware/base/assert.h"
#include "firmware/base/bytes.h"
#include "firmware/base/crc32.h"
#include "firmware/boot/common/image.h" /* the header's offsets (enum constants only: image.c is not linked) */
#include "firmware/boot/common/image_sig.h"

enum {
    MIN_BYTES = HAL_IMAGE_HEADER_BYTES + 8, /* a header block and two vectors */
    OFF_BODY_CRC = 32,
    UNSIGNED_FROM = HAL_IMAGE_SIGNED_HEADER, /* 256..447: the state words, erased bytes */
    UNSIGNED_TO = HAL_IMAGE_OFF_SIGNATURE,
};

fw_status upd_begin(upd_writer *w, const upd_flash *flash, int slot, uint32_t slot_size, uint32_t commit,
                    uint32_t length, const upd_trust *trust)
{
    FW_ASSERT(w != 0 && flash != 0 && flash->erase && flash->program && flash->read && flash->header_ok);
    *w = (upd_writer){.flash = flash, .slot = -1};
    if (slot < 0 || slot >= HAL_IMAGE_SLOTS) {
        return FW_SLOT_READ_ONLY;
    }
    if (length < MIN_BYTES || length > slot_size || length % 4u || commit == 0) {
        return FW_OUT_OF_RANGE;
    }
    if (trust == 0 || trust->pub == 0) {
        return FW_SIGNATURE; /* no key: nothing can be proven */
    }
    *w = (upd_writer){.flash = flash,
                      .pub = trust->pub,
                      .min_counter = trust->min_counter,
                      .slot = slot,
                      .slot_size = slot_size,
                      .commit = commit,
                      .length = length,
                      .open = true};
    image_key_id(trust->pub, w->key_id);
    return FW_OK;
}

/* The first block: a header for this board and slot, of Begin's length,
 * for this board's key and counter. */
static fw_status first_block(const upd_writer *w, const uint8_t *data, uint32_t len)
{
    if (len < HAL_IMAGE_FIELD_BYTES || !w->flash->header_ok(w->flash->ctx, (unsigned)w->slot, data) ||
        le_get32(data + BOOT_OFF_LENGTH) != w->length) {
        return FW_BAD_DATA;
    }
    for (unsigned i = 0; i < HAL_IMAGE_KEY_ID_BYTES; i++) {
        if (data[BOOT_OFF_KEY_ID + i] != w->key_id[i]) {
            return FW_SIGNATURE; /* signed by another key: it can not verify */
        }
    }
    if (le_get32(data + BOOT_OFF_SECURITY_COUNTER) < w->min_counter) {
        return FW_SECURITY_COUNTER;
    }
    return FW_OK;
}

/* No byte of data (at offset) over the unsigned part of the header block
 * but erased ones: the file does not choose the state words. */
static bool unsigned_part_erased(uint32_t offset, const uint8_t *data, uint32_t len)
{
    for (uint32_t i = 0; i < len; i++) {
        uint32_t at = offset + i;
        if (at >= UNSIGNED_FROM && at < UNSIGNED_TO && data[i] != 0xFFu) {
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
    if (!unsigned_part_erased(offset, data, len)) {
        return FW_BAD_DATA;
    }
    if (offset == 0) {
        fw_status r = first_block(w, data, len);
        if (r != FW_OK) {
            return r; /* nothing erased: another board's, key's, a revoked or corrupted file */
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

/* The read-back, seen by the signature check: the body's CRC on the way. */
typedef struct {
    const upd_writer *w;
    uint32_t crc;
    bool read_body; /* the check read the body (and so crc is its CRC) */
    bool failed;    /* a read failed: Storage, not the image's fault */
} readback;

static int rb_read(void *ctx, uint32_t off, void *buf, uint32_t len)
{
    readback *rb = ctx;
    const upd_flash *f = rb->w->flash;
    if (f->read(f->ctx, (unsigned)rb->w->slot, off, buf, len) != 0) {
        rb->failed = true;
        return -1;
    }
    if (off >= HAL_IMAGE_HEADER_BYTES) {
        rb->crc = crc32_update(rb->crc, buf, len); /* the body, in order */
        rb->read_body = true;
    }
    return 0;
}

/* The slot read back once: header as received (for this board and slot,
 * the length, key and counter), the body's CRC and the signature. */
static fw_status verify(const upd_writer *w)
{
    uint8_t hdr[HAL_IMAGE_FIELD_BYTES];
    const upd_flash *f = w->flash;
    if (f->read(f->ctx, (unsigned)w->slot, 0, hdr, sizeof hdr) != 0) {
        return FW_STORAGE;
    }
    fw_status r = first_block(w, hdr, sizeof hdr);
    if (r != FW_OK) {
        return r;
    }
    readback rb = {.w = w};
    bool signed_ok = image_signature_ok(rb_read, &rb, w->length, w->pub);
    if (rb.failed) {
        return FW_STORAGE;
    }
    /* a corrupted body is BadData (its CRC says so), not Signature; a
     * signature refused by its form (the body not read) is Signature */
    if (!signed_ok && !rb.read_body) {
        return FW_SIGNATURE;
    }
    if (rb.crc != le_get32(hdr + OFF_BODY_CRC)) {
        return FW_BAD_DATA;
    }
    return signed_ok ? FW_OK : FW_SIGNATURE;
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
