/* update_load.c - see update_load.h. */
#include "host-sim/feederctl/update_load.h"

#include <errno.h>
#include <string.h>

#include "firmware/base/crc32.h"
#include "firmware/boot/common/image.h"
#include "firmware/boot/common/image_sig.h"
#include "hal/hal_image.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/files.h"

enum { FILE_MAX = 1 << 20 }; /* no update file is larger (two 128 KiB slots and a table) */

static uint8_t buf[FILE_MAX + 1];

/* Image i's table entry and header, checked. */
static int check_image(const char *path, update_file *u, unsigned i)
{
    const uint8_t *e = buf + UPDATE_FILE_HEAD_BYTES + (size_t)i * UPDATE_FILE_ENTRY_BYTES;
    uint32_t slot = files_le32(e), off = files_le32(e + 4), len = files_le32(e + 8);
    if (slot >= HAL_IMAGE_SLOTS || off % 4 || len < BOOT_IMAGE_MIN_BYTES || len % 4 || off > u->len - 4 ||
        len > u->len - 4 - off || files_le32(e + 12) != 0) {
        return usage_error("flash: '%s': image %u's table entry is wrong", path, i);
    }
    const uint8_t *img = buf + off;
    hal_image_header h;
    boot_header_parse(img, &h);
    if (h.magic == HAL_IMAGE_MAGIC && h.format == 1u) {
        return usage_error("flash: '%s': the image for slot %c is not signed (format 1, CRCs only): no board "
                           "with this bootloader takes it; build it again",
                           path, 'A' + slot);
    }
    /* its own header: for this file's board and its slot, whole */
    if (h.magic != HAL_IMAGE_MAGIC || h.format != HAL_IMAGE_FORMAT || h.board_id != u->board_id ||
        h.link_slot != slot || h.length != len || crc32_update(0, img, BOOT_HEADER_CRC_BYTES) != h.header_crc ||
        crc32_update(0, img + HAL_IMAGE_HEADER_BYTES, len - HAL_IMAGE_HEADER_BYTES) != h.body_crc) {
        return usage_error("flash: '%s': the image for slot %c is damaged (header or CRC)", path, 'A' + slot);
    }
    /* signed by the key it names: the key it carries hashes to its key id,
     * and the signature verifies with it (the node checks with its own) */
    uint8_t id[HAL_IMAGE_KEY_ID_BYTES];
    const uint8_t *pub = img + HAL_IMAGE_OFF_PUBLIC_KEY;
    image_key_id(pub, id);
    if (memcmp(id, h.key_id, sizeof id) != 0 || !image_signature_ok_mem(img, len, pub)) {
        return usage_error("flash: '%s': the image for slot %c is not validly signed (its signature does not "
                           "verify with the key it names)",
                           path, 'A' + slot);
    }
    u->img[i].link_slot = slot;
    u->img[i].offset = off;
    u->img[i].length = len;
    u->img[i].body_crc = h.body_crc;
    u->img[i].security_counter = h.security_counter;
    memcpy(u->img[i].key_id, h.key_id, sizeof u->img[i].key_id);
    memcpy(u->img[i].version, h.version, sizeof u->img[i].version);
    u->img[i].version[sizeof u->img[i].version - 1] = '\0';
    return 0;
}

int update_load(const char *path, update_file *u)
{
    size_t n;
    if (files_read(path, buf, sizeof buf, &n)) {
        return usage_error("flash: cannot read '%s': %s", path, strerror(errno));
    }
    if (n > FILE_MAX) {
        return usage_error("flash: '%s' is larger than %d bytes: not an update file", path, FILE_MAX);
    }
    u->data = buf;
    u->len = (uint32_t)n;
    unsigned table = UPDATE_FILE_HEAD_BYTES + UPDATE_FILE_IMAGES * UPDATE_FILE_ENTRY_BYTES;
    if (n < table + UPDATE_FILE_CRC_BYTES || memcmp(buf, UPDATE_FILE_MAGIC, UPDATE_FILE_MAGIC_BYTES) != 0) {
        return usage_error("flash: '%s' is not an update file (magic %s)", path, UPDATE_FILE_MAGIC);
    }
    if (crc32_update(0, buf, u->len - UPDATE_FILE_CRC_BYTES) != files_le32(buf + u->len - UPDATE_FILE_CRC_BYTES)) {
        return usage_error("flash: '%s' is corrupted (its CRC-32 does not match)", path);
    }
    u->board_id = files_le32(buf + 8);
    u->count = files_le32(buf + 12);
    if (u->count < 1 || u->count > UPDATE_FILE_IMAGES) {
        return usage_error("flash: '%s': %u images (1..%d)", path, u->count, UPDATE_FILE_IMAGES);
    }
    for (unsigned i = 0; i < u->count; i++) {
        int rc = check_image(path, u, i);
        if (rc) {
            return rc;
        }
    }
    return 0;
}

int update_image_for(const update_file *u, unsigned slot)
{
    int k = -1;
    for (unsigned i = 0; i < u->count; i++) {
        if (u->img[i].link_slot == slot) {
            k = (int)i;
        }
    }
    return k;
}
