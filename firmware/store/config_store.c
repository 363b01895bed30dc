/* config_store.c - see config_store.h. */
#include "firmware/store/config_store.h"

#include <stdbool.h>

#include "firmware/base/assert.h"
#include "hal/hal_nvm.h"
#include "firmware/base/crc32.h"
#include "firmware/base/deadline.h"

#define COMMIT_WORD 0x46454544u /* "DEEF": written last */
#define ERASED_WORD 0xFFFFFFFFu

/* word offsets within a slot */
enum {
    W_SEQ = 0,
    W_LEN = 1,
    W_PAYLOAD = 2,
    RECIPE_TABLE_WORDS = CFG_RECIPE_SLOTS * CFG_RECIPE_WORDS,
    SECTION_WORDS = 1 + RECIPE_TABLE_WORDS + 1, /* magic, the table, CRC */
};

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

/* The words a record of n configuration words spans, its section included. */
static uint32_t record_words(uint32_t n)
{
    return W_PAYLOAD + n + 2 + SECTION_WORDS;
}

/* The recipe section of the record whose configuration is n words long,
 * at word offset *at: 1 whole, 0 absent (erased: an older firmware's
 * record), -1 damaged. */
static int section_state(unsigned slot, uint32_t n, uint32_t *at)
{
    uint32_t s = W_PAYLOAD + n + 2;
    *at = s;
    uint32_t magic = word_at(slot, s);
    if (magic == ERASED_WORD) {
        return 0;
    }
    if (magic != CFG_RECIPE_MAGIC) {
        return -1;
    }
    uint32_t crc = 0;
    for (uint32_t w = 0; w < 1 + RECIPE_TABLE_WORDS; w++) {
        uint32_t v = word_at(slot, s + w);
        crc = cfg_store_crc32(crc, &v, 4);
    }
    return crc == word_at(slot, s + 1 + RECIPE_TABLE_WORDS) ? 1 : -1;
}

/* Validates the record in slot, whatever its length (a record written by
 * a firmware with fewer or more parameters is still a valid record: the
 * configuration decides what to take from it); returns true with its
 * sequence number and length. */
static bool slot_valid(unsigned slot, uint32_t *seq, uint32_t *n_words)
{
    uint32_t n = word_at(slot, W_LEN);
    if (n > CFG_STORE_MAX_WORDS || 4 * record_words(n) > hal_nvm_slot_size()) {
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
    uint32_t at;
    if (crc != word_at(slot, W_PAYLOAD + n) || section_state(slot, n, &at) < 0) {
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

int cfg_store_recipe_load(uint32_t slot, uint32_t words[CFG_RECIPE_WORDS])
{
    FW_ASSERT(slot < CFG_RECIPE_SLOTS && words != 0);
    for (uint32_t w = 0; w < CFG_RECIPE_WORDS; w++) {
        words[w] = 0;
    }
    uint32_t seq, n, at;
    int cur = newest(&seq, &n);
    if (cur < 0 || section_state((unsigned)cur, n, &at) != 1) {
        return -1;
    }
    for (uint32_t w = 0; w < CFG_RECIPE_WORDS; w++) {
        words[w] = word_at((unsigned)cur, at + 1 + slot * CFG_RECIPE_WORDS + w);
    }
    return 0;
}

/* What a save writes: the configuration from cfg (n words) or, if cfg is
 * NULL, the newest record's; the recipes the newest record's (none: all
 * zero), slot recipe_slot's replaced by recipe (NULL: zero) if
 * recipe_slot < CFG_RECIPE_SLOTS. */
typedef struct {
    const uint32_t *cfg;
    uint32_t n;
    uint32_t recipe_slot;
    const uint32_t *recipe;
} save_plan;

/* Programs one word and folds it into *crc. */
static int put(unsigned slot, uint32_t w, uint32_t v, uint32_t *crc)
{
    if (crc) {
        *crc = cfg_store_crc32(*crc, &v, 4);
    }
    return hal_nvm_program(slot, 4 * w, &v, 4);
}

/* The recipe section at word s of target: the newest record's table (at
 * cur_at in slot cur, if cur_recipes; else zeros) with p's slot replaced,
 * its magic first and its CRC last. */
static int put_section(unsigned target, uint32_t s, const save_plan *p, int cur, bool cur_recipes, uint32_t cur_at)
{
    uint32_t crc = 0;
    int rc = put(target, s, CFG_RECIPE_MAGIC, &crc);
    for (uint32_t w = 0; w < RECIPE_TABLE_WORDS && rc == 0; w++) {
        uint32_t r = w / CFG_RECIPE_WORDS, k = w % CFG_RECIPE_WORDS;
        uint32_t v = 0;
        if (r == p->recipe_slot) {
            v = p->recipe ? p->recipe[k] : 0u;
        } else if (cur_recipes) {
            v = word_at((unsigned)cur, cur_at + 1 + w);
        }
        rc = put(target, s + 1 + w, v, &crc);
    }
    return rc ? rc : put(target, s + 1 + RECIPE_TABLE_WORDS, crc, 0);
}

static int save(const save_plan *p)
{
    /* the slot that does not hold the newest valid record, of any length:
     * that one stands until this one is whole */
    uint32_t seq = 0, cur_n = 0, cur_at = 0;
    int cur = newest(&seq, &cur_n);
    bool cur_recipes = cur >= 0 && section_state((unsigned)cur, cur_n, &cur_at) == 1;
    uint32_t n = p->cfg ? p->n : (cur >= 0 ? cur_n : 0);
    if (n > CFG_STORE_MAX_WORDS || 4 * record_words(n) > hal_nvm_slot_size()) {
        return -1;
    }
    unsigned target = cur == 0 ? 1u : 0u;
    uint32_t new_seq = cur < 0 ? 1u : seq + 1u;
    if (hal_nvm_erase(target) != 0) {
        return -1;
    }
    /* the configuration and its CRC */
    uint32_t crc = 0;
    int rc = put(target, W_SEQ, new_seq, &crc) | put(target, W_LEN, n, &crc);
    for (uint32_t w = 0; w < n && rc == 0; w++) {
        uint32_t v = p->cfg ? p->cfg[w] : word_at((unsigned)cur, W_PAYLOAD + w);
        rc = put(target, W_PAYLOAD + w, v, &crc);
    }
    rc = rc ? rc : put(target, W_PAYLOAD + n, crc, 0);
    /* the recipe section, whole, before the commit word */
    rc = rc ? rc : put_section(target, W_PAYLOAD + n + 2, p, cur, cur_recipes, cur_at);
    /* and last the commit word, which makes all of it count */
    rc = rc ? rc : put(target, W_PAYLOAD + n + 1, COMMIT_WORD, 0);
    uint32_t check, check_len;
    if (rc != 0 || !slot_valid(target, &check, &check_len) || check != new_seq || check_len != n) {
        return -1;
    }
    return 0;
}

int cfg_store_save(const uint32_t *words, uint32_t n_words)
{
    FW_ASSERT(words != 0 || n_words == 0);
    static const uint32_t none[1] = {0};
    save_plan p = {.cfg = words ? words : none, .n = n_words, .recipe_slot = CFG_RECIPE_SLOTS};
    return save(&p);
}

int cfg_store_recipe_save(uint32_t slot, const uint32_t words[CFG_RECIPE_WORDS])
{
    FW_ASSERT(slot < CFG_RECIPE_SLOTS);
    save_plan p = {.cfg = 0, .n = 0, .recipe_slot = slot, .recipe = words};
    return save(&p);
}
