/* recipe.c - see recipe.h. */
#include "firmware/store/recipe.h"

#include "firmware/base/assert.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

bool recipe_name_valid(const char *name, unsigned n)
{
    FW_ASSERT(name != 0);
    unsigned len = 0;
    while (len < n && name[len] != '\0') {
        len++;
    }
    if (len == 0 || len > RECIPE_NAME_MAX || name[0] == ' ') {
        return false;
    }
    for (unsigned i = 0; i < len; i++) {
        if (name[i] < 0x20 || name[i] > 0x7E) {
            return false;
        }
    }
    /* nothing after the end but padding */
    for (unsigned i = len; i < n; i++) {
        if (name[i] != '\0') {
            return false;
        }
    }
    return true;
}

static bool within(cfg_index i, int32_t v)
{
    const cfg_info *d = cfg_describe((uint32_t)i);
    return d && v >= d->min && v <= d->max;
}

fw_status recipe_check(const recipe *r)
{
    FW_ASSERT(r != 0);
    if (!recipe_name_valid(r->name, RECIPE_NAME_MAX + 1)) {
        return FW_BAD_VALUE;
    }
    if (r->mode >= RECIPE_MODES || r->freq_cHz == 0 || r->ramp_ms > RECIPE_RAMP_MAX_MS || r->coeffs > 1) {
        return FW_OUT_OF_RANGE;
    }
    if (r->mode != RECIPE_DRIVE && r->value == 0) {
        return FW_OUT_OF_RANGE;
    }
    if (!within(CFG_TRACK_MODE, r->track_mode) || !within(CFG_TRACK_ON_MS, r->track_on_ms) ||
        !within(CFG_TRACK_OFF_MS, r->track_off_ms)) {
        return FW_OUT_OF_RANGE;
    }
    return FW_OK;
}

void recipe_to_words(const recipe *r, uint32_t w[CFG_RECIPE_WORDS])
{
    FW_ASSERT(r != 0 && w != 0);
    for (unsigned i = 0; i < 3; i++) {
        uint32_t v = 0;
        for (unsigned b = 0; b < 4; b++) {
            v |= (uint32_t)(uint8_t)r->name[4 * i + b] << (8 * b);
        }
        w[i] = v;
    }
    w[3] = (uint32_t)r->mode | (uint32_t)r->track_mode << 8 | (uint32_t)r->coeffs << 16 | (uint32_t)RECIPE_USED << 24;
    w[4] = (uint32_t)r->value | (uint32_t)r->freq_cHz << 16;
    w[5] = r->ramp_ms;
    w[6] = (uint32_t)r->track_on_ms | (uint32_t)r->track_off_ms << 16;
    w[7] = 0;
}

bool recipe_from_words(const uint32_t w[CFG_RECIPE_WORDS], recipe *r)
{
    FW_ASSERT(r != 0 && w != 0);
    *r = (recipe){.mode = 0};
    if ((w[3] >> 24) != RECIPE_USED) {
        return false;
    }
    for (unsigned i = 0; i < RECIPE_NAME_MAX; i++) {
        r->name[i] = (char)(w[i / 4] >> (8 * (i % 4)));
    }
    r->mode = (uint8_t)w[3];
    r->track_mode = (uint8_t)(w[3] >> 8);
    r->coeffs = (uint8_t)(w[3] >> 16);
    r->value = (uint16_t)w[4];
    r->freq_cHz = (uint16_t)(w[4] >> 16);
    r->ramp_ms = (uint16_t)w[5];
    r->track_on_ms = (uint16_t)w[6];
    r->track_off_ms = (uint16_t)(w[6] >> 16);
    if ((w[5] >> 16) != 0 || w[7] != 0 || recipe_check(r) != FW_OK) {
        *r = (recipe){.mode = 0};
        return false;
    }
    return true;
}

bool recipe_get(uint32_t slot, recipe *r)
{
    FW_ASSERT(r != 0);
    uint32_t w[CFG_RECIPE_WORDS];
    if (slot >= RECIPE_SLOTS || cfg_store_recipe_load(slot, w) != 0) {
        *r = (recipe){.mode = 0};
        return false;
    }
    return recipe_from_words(w, r);
}

fw_status recipe_put(uint32_t slot, const recipe *r)
{
    if (slot >= RECIPE_SLOTS) {
        return FW_OUT_OF_RANGE;
    }
    if (!tick_outputs_off()) {
        return FW_WRONG_STATE;
    }
    uint32_t w[CFG_RECIPE_WORDS];
    if (r) {
        fw_status c = recipe_check(r);
        if (c != FW_OK) {
            return c;
        }
        recipe_to_words(r, w);
    }
    return cfg_store_recipe_save(slot, r ? w : 0) == 0 ? FW_OK : FW_STORAGE;
}
