/* recipes.c - see recipes.h. */
#include "firmware/app/recipes.h"

#include "firmware/app/coeff_set.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/base/assert.h"
#include "firmware/proto/link.h"
#include "firmware/store/config.h"
#include "firmware/store/recipe.h"
#include "firmware/tick/tick.h"

enum { STAGED_ALL = 0x0F }; /* one bit per staged page, NAME_A .. TRACK */

static struct {
    recipe staged;
    uint8_t staged_pages;
    int8_t selected;
} R;

void recipes_init(void)
{
    R.staged = (recipe){.mode = 0};
    R.staged_pages = 0;
    R.selected = -1;
}

int recipes_selected(void)
{
    return R.selected;
}

static void ack(void)
{
    proto_msg m = {.cmd = PROTO_COMMAND_ACK};
    m.u.answer.command = PROTO_RECIPE_COMMAND;
    proto_link_send(&m);
}

static fw_status stage(const proto_recipe *c)
{
    recipe *s = &R.staged;
    switch (c->op) {
    case PROTO_RECIPE_NAME_A:
        *s = (recipe){.mode = 0};
        R.staged_pages = 0;
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_A_CHARS; i++) {
            s->name[i] = c->name[i];
        }
        break;
    case PROTO_RECIPE_NAME_B:
        if (!(R.staged_pages & 1u)) {
            return FW_WRONG_STATE; /* NAME_A starts a recipe */
        }
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_B_CHARS; i++) {
            s->name[PROTO_RECIPE_NAME_A_CHARS + i] = c->name[i];
        }
        break;
    case PROTO_RECIPE_DRIVE:
        s->mode = c->mode;
        s->value = c->value;
        s->freq_cHz = c->freq_cHz;
        s->ramp_ms = c->ramp_ms;
        break;
    default: /* PROTO_RECIPE_TRACK */
        s->track_mode = c->mode;
        s->track_on_ms = c->on_ms;
        s->track_off_ms = c->off_ms;
        s->coeffs = c->coeffs;
        break;
    }
    R.staged_pages |= (uint8_t)(1u << (c->op - PROTO_RECIPE_NAME_A));
    return FW_OK;
}

/* The staged name with the drive's present set point and track parameters. */
static fw_status present(uint16_t ramp_ms, recipe *r)
{
    if ((R.staged_pages & 3u) != 3u) {
        return FW_WRONG_STATE;
    }
    uint32_t v_dV, f_cHz;
    reg_status g;
    regulator_get(&g);
    if (!sup_setpoint(&v_dV, &f_cHz) || f_cHz == 0 || f_cHz > 0xFFFFu) {
        return FW_NO_SETPOINT;
    }
    *r = (recipe){.mode = 0};
    for (unsigned i = 0; i < RECIPE_NAME_MAX; i++) {
        r->name[i] = R.staged.name[i];
    }
    r->mode = g.mode == REG_SPEED ? RECIPE_SPEED : g.mode == REG_AMPLITUDE ? RECIPE_AMPLITUDE : RECIPE_DRIVE;
    uint32_t v = g.mode == REG_OPEN_LOOP ? v_dV : g.setpoint;
    r->value = (uint16_t)(v > 0xFFFFu ? 0xFFFFu : v);
    r->freq_cHz = (uint16_t)f_cHz;
    r->ramp_ms = ramp_ms;
    r->track_mode = (uint8_t)cfg_get(CFG_TRACK_MODE);
    r->track_on_ms = (uint16_t)cfg_get(CFG_TRACK_ON_MS);
    r->track_off_ms = (uint16_t)cfg_get(CFG_TRACK_OFF_MS);
    coeff_active_info a;
    coeff_set_active(&a);
    r->coeffs = a.stored ? 1u : 0u;
    return FW_OK;
}

static fw_status apply_setpoint(const recipe *r)
{
    switch (r->mode) {
    case RECIPE_SPEED:
        return regulator_set_speed(r->value, r->freq_cHz, r->ramp_ms);
    case RECIPE_AMPLITUDE:
        return regulator_set_amplitude(r->value, r->freq_cHz, r->ramp_ms);
    default: {
        fw_status st = sup_set_drive(r->value, r->freq_cHz, r->ramp_ms);
        if (st == FW_OK) {
            regulator_stop(); /* the open loop ends a closed one, as SetDrive */
        }
        return st;
    }
    }
}

/* The coefficient set first (IDLE only, and the set point is checked
 * against the set's resonance), then the set point, then the track
 * parameters (in range: recipe_check); a set point refused after a set
 * switch switches back. */
static fw_status select_recipe(uint32_t slot)
{
    recipe r;
    if (!recipe_get(slot, &r)) {
        return FW_NO_SETPOINT;
    }
    coeff_active_info a;
    coeff_set_active(&a);
    bool want_stored = r.coeffs == 1u, switched = false;
    if (want_stored != a.stored) {
        if (!tick_outputs_off()) {
            return FW_WRONG_STATE;
        }
        fw_status st = want_stored ? coeff_set_activate() : coeff_set_use_builtin();
        if (st != FW_OK) {
            return st;
        }
        switched = true;
    }
    fw_status st = apply_setpoint(&r);
    if (st != FW_OK) {
        if (switched) {
            (void)(want_stored ? coeff_set_use_builtin() : coeff_set_activate());
        }
        return st;
    }
    /* in range (recipe_check), and no rule ties them to the drive */
    (void)cfg_set(CFG_TRACK_MODE, r.track_mode);
    (void)cfg_set(CFG_TRACK_ON_MS, r.track_on_ms);
    (void)cfg_set(CFG_TRACK_OFF_MS, r.track_off_ms);
    R.selected = (int8_t)slot;
    return FW_OK;
}

static void send_page(const recipe *r, uint32_t slot, uint8_t page, bool used)
{
    proto_msg m = {.cmd = PROTO_RECIPE_INFO};
    proto_recipe *o = &m.u.recipe;
    o->op = page;
    o->slot = (uint8_t)slot;
    if (page == PROTO_RECIPE_NAME_A || page == PROTO_RECIPE_NAME_B) {
        unsigned from = page == PROTO_RECIPE_NAME_A ? 0u : PROTO_RECIPE_NAME_A_CHARS;
        unsigned n = page == PROTO_RECIPE_NAME_A ? PROTO_RECIPE_NAME_A_CHARS : PROTO_RECIPE_NAME_B_CHARS;
        for (unsigned i = 0; i < n; i++) {
            o->name[i] = r->name[from + i];
        }
        if (page == PROTO_RECIPE_NAME_B) {
            o->flags = (uint8_t)((used ? PROTO_RECIPE_F_USED : 0u) |
                                 (R.selected == (int)slot ? PROTO_RECIPE_F_SELECTED : 0u));
        }
    } else if (page == PROTO_RECIPE_DRIVE) {
        o->mode = r->mode;
        o->value = r->value;
        o->freq_cHz = r->freq_cHz;
        o->ramp_ms = r->ramp_ms;
    } else {
        o->mode = r->track_mode;
        o->on_ms = r->track_on_ms;
        o->off_ms = r->track_off_ms;
        o->coeffs = r->coeffs;
    }
    proto_link_send(&m);
}

fw_status recipes_command(const proto_recipe *c)
{
    FW_ASSERT(c != 0);
    uint32_t slot = c->slot;
    fw_status st = FW_OK;
    recipe r;
    switch (c->op) {
    case PROTO_RECIPE_NAME_A:
    case PROTO_RECIPE_NAME_B:
    case PROTO_RECIPE_DRIVE:
    case PROTO_RECIPE_TRACK:
        st = stage(c);
        break;
    case PROTO_RECIPE_WRITE:
        st = R.staged_pages == STAGED_ALL ? recipe_put(slot, &R.staged) : FW_WRONG_STATE;
        break;
    case PROTO_RECIPE_SAVE:
        st = present(c->ramp_ms, &r);
        st = st == FW_OK ? recipe_put(slot, &r) : st;
        break;
    case PROTO_RECIPE_SELECT:
        st = select_recipe(slot);
        break;
    case PROTO_RECIPE_DELETE:
        st = recipe_put(slot, 0);
        if (st == FW_OK && R.selected == (int)slot) {
            R.selected = -1;
        }
        break;
    default: { /* PROTO_RECIPE_READ */
        bool used = recipe_get(slot, &r);
        for (unsigned p = PROTO_RECIPE_NAME_A; p <= PROTO_RECIPE_TRACK; p++) {
            send_page(&r, slot, (uint8_t)p, used);
        }
        return FW_OK;
    }
    }
    if (st == FW_OK) {
        ack();
    }
    return st;
}
