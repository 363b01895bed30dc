/* recipe_codec.c - the coders of RecipeCommand (host -> feeder) and
 * RecipeInfo (its answer), which carry the same pages (messages.h:
 * proto_recipe). Pure; any context. */
#include "firmware/proto/messages.h"

#include "firmware/base/bytes.h"

/* ---- the recipes: RecipeCommand and RecipeInfo share the pages ---- */

/* Pages 1-4 (NAME_A .. TRACK) of r into d[1..7]; the flags byte for
 * NAME_B's byte 6. */
static void enc_recipe_page(const proto_recipe *r, uint8_t *d)
{
    switch (r->op) {
    case PROTO_RECIPE_NAME_A:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_A_CHARS; i++) {
            d[1 + i] = (uint8_t)r->name[i];
        }
        break;
    case PROTO_RECIPE_NAME_B:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_B_CHARS; i++) {
            d[1 + i] = (uint8_t)r->name[i];
        }
        d[6] = r->flags;
        break;
    case PROTO_RECIPE_DRIVE:
        d[1] = r->mode;
        le_put16(d + 2, r->value);
        le_put16(d + 4, r->freq_cHz);
        le_put16(d + 6, r->ramp_ms);
        break;
    case PROTO_RECIPE_TRACK:
        d[1] = r->mode;
        le_put16(d + 2, r->on_ms);
        le_put16(d + 4, r->off_ms);
        d[6] = r->coeffs;
        break;
    case PROTO_RECIPE_SAVE:
        le_put16(d + 1, r->ramp_ms);
        break;
    default: /* WRITE, SELECT, DELETE, READ: no fields */
        break;
    }
}

/* d[1..7] of page or op into r; the bytes a page leaves unused must be
 * zero. */
static fw_status dec_recipe_page(const uint8_t *d, proto_recipe *r)
{
    unsigned first_free = 1; /* the first byte the op does not use */
    switch (r->op) {
    case PROTO_RECIPE_NAME_A:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_A_CHARS; i++) {
            r->name[i] = (char)d[1 + i];
        }
        first_free = 8;
        break;
    case PROTO_RECIPE_NAME_B:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_B_CHARS; i++) {
            r->name[i] = (char)d[1 + i];
        }
        r->flags = d[6];
        if (r->flags & ~PROTO_RECIPE_F_MASK) {
            return FW_BAD_VALUE;
        }
        first_free = 7;
        break;
    case PROTO_RECIPE_DRIVE:
        r->mode = d[1];
        r->value = le_get16(d + 2);
        r->freq_cHz = le_get16(d + 4);
        r->ramp_ms = le_get16(d + 6);
        first_free = 8;
        break;
    case PROTO_RECIPE_TRACK:
        r->mode = d[1];
        r->on_ms = le_get16(d + 2);
        r->off_ms = le_get16(d + 4);
        r->coeffs = d[6];
        first_free = 7;
        break;
    case PROTO_RECIPE_SAVE:
        r->ramp_ms = le_get16(d + 1);
        first_free = 3;
        break;
    default:
        break;
    }
    for (unsigned i = first_free; i < 8; i++) {
        if (d[i]) {
            return FW_BAD_VALUE;
        }
    }
    return FW_OK;
}

int proto_enc_recipe_command(const proto_recipe *r, uint8_t *d)
{
    if (r->op == 0 || r->op >= PROTO_RECIPE_OPS || r->slot >= PROTO_RECIPE_SLOTS) {
        return -1;
    }
    d[0] = (uint8_t)(r->op | r->slot << 4);
    enc_recipe_page(r, d);
    return 0;
}

fw_status proto_dec_recipe_command(const uint8_t *d, proto_recipe *r)
{
    *r = (proto_recipe){.op = 0}; /* what the op does not carry: zero */
    r->op = d[0] & 0x0Fu;
    r->slot = d[0] >> 4;
    if (r->op == 0 || r->op >= PROTO_RECIPE_OPS) {
        return FW_BAD_VALUE;
    }
    /* the staging ops name no slot; NAME_B's flags are RecipeInfo's */
    if (r->op <= PROTO_RECIPE_TRACK && r->slot != 0) {
        return FW_BAD_VALUE;
    }
    fw_status st = dec_recipe_page(d, r);
    if (st == FW_OK && r->op == PROTO_RECIPE_NAME_B && r->flags != 0) {
        return FW_BAD_VALUE;
    }
    return st;
}

int proto_enc_recipe_info(const proto_recipe *r, uint8_t *d)
{
    if (r->op < PROTO_RECIPE_NAME_A || r->op > PROTO_RECIPE_TRACK || r->slot >= PROTO_RECIPE_SLOTS) {
        return -1;
    }
    d[0] = (uint8_t)(r->op | r->slot << 4);
    enc_recipe_page(r, d);
    return 0;
}

fw_status proto_dec_recipe_info(const uint8_t *d, proto_recipe *r)
{
    *r = (proto_recipe){.op = 0};
    r->op = d[0] & 0x0Fu;
    r->slot = d[0] >> 4;
    if (r->op < PROTO_RECIPE_NAME_A || r->op > PROTO_RECIPE_TRACK) {
        return FW_BAD_VALUE;
    }
    return dec_recipe_page(d, r);
}
