/* config_store.h - a configuration block and the recipe table kept in the
 * two flash slots of hal_nvm.h so that losing power during a write loses
 * nothing.
 *
 * A slot holds one record (32-bit words):
 *   0          seq: +1 per save (serial-number arithmetic, so it may wrap)
 *   1          n: the configuration's length in words
 *   2 .. 1+n   the configuration's words
 *   2+n        CRC-32 of words 0 .. 1+n
 *   3+n        the commit word, programmed last
 *   4+n        the recipe section: CFG_RECIPE_MAGIC (erased: none, a record
 *              of a firmware without recipes), then CFG_RECIPE_SLOTS x
 *              CFG_RECIPE_WORDS words, then their CRC-32 (magic included)
 * Each save writes a whole record into the slot that does not hold the
 * newest valid one, the commit word after every other word (the recipe
 * section too), so a write cut short anywhere (or an erase cut short)
 * leaves the other slot's record as the newest valid one. A record counts
 * only if its commit word, length and CRC are right and its recipe section
 * is either absent (erased) or whole (magic and CRC). Loading picks the
 * valid record with the highest sequence number.
 *
 * The configuration and the recipes live in one record so that both are
 * power-safe with one mechanism and no more flash: saving the one copies
 * the other from the newest record, unchanged. A firmware without recipes
 * reads the same record (its words 0 .. 3+n are as before) and drops the
 * recipes when it saves.
 *
 * BACKGROUND only, with the outputs off (hal_nvm.h). */
#ifndef FW_CONFIG_STORE_H
#define FW_CONFIG_STORE_H

#include <stdint.h>

#define CFG_RECIPE_MAGIC 0x52435031u /* "1PCR" */
enum {
    CFG_STORE_MAX_WORDS = 64,
    CFG_RECIPE_SLOTS = 16, /* recipes 0..15 */
    CFG_RECIPE_WORDS = 8,  /* one recipe's words (store/recipe.h's layout) */
};

/* Loads the newest valid record's configuration, of whatever length, into
 * words: its first min(length, max_words) payload words. Returns the
 * configuration's length in words (which may be more or less than
 * max_words: a record written by a firmware with another parameter count;
 * 0: a record holding recipes only), or -1 if there is none (words
 * untouched). A save never overwrites the slot holding the newest valid
 * record, whatever its length. */
int cfg_store_load(uint32_t *words, uint32_t max_words);

/* Saves n_words (<= CFG_STORE_MAX_WORDS) of configuration; the newest
 * record's recipes go with them unchanged. Returns 0, or -1 if the flash
 * failed (erase, program or read-back): the previous record still stands. */
int cfg_store_save(const uint32_t *words, uint32_t n_words);

/* Recipe slot's words (slot < CFG_RECIPE_SLOTS) from the newest valid
 * record into words (CFG_RECIPE_WORDS). Returns 0, or -1 if no record
 * holds recipes (words then all zero: an empty recipe). */
int cfg_store_recipe_load(uint32_t slot, uint32_t words[CFG_RECIPE_WORDS]);

/* Saves recipe slot's words (NULL: all zero, the empty recipe); the newest
 * record's configuration and other recipes go with it unchanged (no
 * record yet: a record with no configuration). 0, or -1 as
 * cfg_store_save. */
int cfg_store_recipe_save(uint32_t slot, const uint32_t words[CFG_RECIPE_WORDS]);

/* CRC-32 (IEEE 802.3, reflected, as zlib's crc32): firmware/base/crc32.h's
 * crc32_update under the name its callers know. */
uint32_t cfg_store_crc32(uint32_t crc, const void *data, uint32_t len);

#endif
