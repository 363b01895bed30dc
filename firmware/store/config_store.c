/* config_store.c - see config_store.h. */
#include "firmware/store/config_store.h"

#include <stdbool.h>

#include "firmware/base/assert.h"
#include "hal/hal_nvm.h"
#include "firmware/base/crc32.h"
#include "firmware/base/deadline.h"

#define COMMIT_WORD 0x46454544u /* "DEEF": written last */

/* word offsets within a slot */
enum { W_SEQ = 0, W_LEN = 1, W_PAYLOAD = 2 };

/* The project's one CRC-32 (firmware/base/crc32.c); kept under this name for
 * its callers. */
uint32_t cfg_store_crc32(uint32_t crc, const void *data, uint32_t len)
{
    return crc32_update(crc, data, len);
}

static uint32_t word_at(unsigned slot, uint32_t w)
{
    uint32_t v;
    hal_nvm_read(slot, 4 * w, &v, 4);
    return v;
}

/* Validates the record in slot, whatever its length (a record written by
 * a firmware with fewer or more parameters is still a valid record: the
 * configuration decides what to take from it); returns true with its
 * sequence number and length. */
static bool slot_valid(unsigned slot, uint32_t *seq, uint32_t *n_words)
{
    uint32_t n = word_at(slot, W_LEN);
    if (n > CFG_STORE_MAX_WORDS || 4 * (W_PAYLOAD + n + 2) > hal_nvm_slot_size()) {
        return false;
    }
    if (word_at(slot, W_PAYLOAD + n + 1) != COMMIT_WORD) {
        return false;
    }
    uint32_t crc = 0;
    for (uint32_t w = 0; w < W_PAYLOAD + n; w++) {
        uint32_t v = word_at(slot, w);
        crc = cfg_store_crc32(crc, &v, 4);
    }
    if (crc != word_at(slot, W_PAYLOAD + n)) {
        return false;
    }
    *seq = word_at(slot, W_SEQ);
    *n_words = n;
    return true;
}

/* The slot with the newest valid record, or -1. */
static int newest(uint32_t *seq_out, uint32_t *n_out)
{
    uint32_t s0 = 0, s1 = 0, n0 = 0, n1 = 0;
    bool v0 = slot_valid(0, &s0, &n0), v1 = slot_valid(1, &s1, &n1);
    if (v0 && v1) {
        bool one_newer = seq_newer(s1, s0);
        *seq_out = one_newer ? s1 : s0;
        *n_out = one_newer ? n1 : n0;
        return one_newer ? 1 : 0;
    }
    if (v0 || v1) {
        *seq_out = v0 ? s0 : s1;
        *n_out = v0 ? n0 : n1;
        return v0 ? 0 : 1;
    }
    return -1;
}

int cfg_store_load(uint32_t *words, uint32_t max_words)
{
    FW_ASSERT(words != 0 || max_words == 0);
    uint32_t seq, n;
    int slot = newest(&seq, &n);
    if (slot < 0) {
        return -1;
    }
    uint32_t copy = n < max_words ? n : max_words;
    for (uint32_t w = 0; w < copy; w++) {
        words[w] = word_at((unsigned)slot, W_PAYLOAD + w);
    }
    return (int)n;
}

int cfg_store_save(const uint32_t *words, uint32_t n_words)
{
    FW_ASSERT(words != 0 || n_words == 0);
    if (n_words > CFG_STORE_MAX_WORDS || 4 * (W_PAYLOAD + n_words + 2) > hal_nvm_slot_size()) {
        return -1;
    }
    /* the slot that does not hold the newest valid record, of any length:
     * that one stands until this one is whole */
    uint32_t seq = 0, cur_len = 0;
    int cur = newest(&seq, &cur_len);
    unsigned target = cur == 0 ? 1u : 0u;
    uint32_t rec[W_PAYLOAD + CFG_STORE_MAX_WORDS + 2];
    rec[W_SEQ] = cur < 0 ? 1u : seq + 1u;
    rec[W_LEN] = n_words;
    for (uint32_t w = 0; w < n_words; w++) {
        rec[W_PAYLOAD + w] = words[w];
    }
    rec[W_PAYLOAD + n_words] = cfg_store_crc32(0, rec, 4 * (W_PAYLOAD + n_words));
    rec[W_PAYLOAD + n_words + 1] = COMMIT_WORD;
    uint32_t total = W_PAYLOAD + n_words + 2;
    /* everything but the commit word, then the commit word alone */
    if (hal_nvm_erase(target) != 0 || hal_nvm_program(target, 0, rec, 4 * (total - 1)) != 0 ||
        hal_nvm_program(target, 4 * (total - 1), &rec[total - 1], 4) != 0) {
        return -1;
    }
    uint32_t check, check_len;
    if (!slot_valid(target, &check, &check_len) || check != rec[W_SEQ] || check_len != n_words) {
        return -1;
    }
    return 0;
}
