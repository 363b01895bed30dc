/* cmd_recipe.c - the recipes (RecipeCommand / RecipeInfo): recipe-save SLOT
 * NAME (the node's present set point and track parameters under NAME),
 * recipe-list, recipe-show SLOT, recipe-select SLOT, recipe-delete SLOT;
 * "feederctl recipe save ..." is the same command (feederctl.c joins the
 * two words). Bad input (a slot beyond 0..15, a name that is not 1..12
 * printable characters) is refused before anything is sent. */
#include <stdio.h>
#include <string.h>

#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/recipe_client.h"
#include "host-sim/feederctl/request.h"

static int parse_slot(fc_call *c, const char *word, unsigned *slot)
{
    long v;
    if (opt_long(word, 0, PROTO_RECIPE_SLOTS - 1, &v)) {
        return usage_error("%s: SLOT must be an integer 0..%d, got '%s'", c->cmd->name, PROTO_RECIPE_SLOTS - 1, word);
    }
    *slot = (unsigned)v;
    return 0;
}

/* select, delete, show: SLOT; select and delete as one request */
int recipe_check_slot(fc_call *c)
{
    unsigned slot = 0;
    int rc = parse_slot(c, c->opt->pos[1], &slot);
    if (rc) {
        return rc;
    }
    c->req.cmd = PROTO_RECIPE_COMMAND;
    c->req.u.recipe.op = (uint8_t)c->cmd->code;
    c->req.u.recipe.slot = (uint8_t)slot;
    snprintf(c->what, sizeof c->what, "%s %u", c->cmd->name, slot);
    return 0;
}

int recipe_check_save(fc_call *c)
{
    int rc = recipe_check_slot(c);
    if (rc) {
        return rc;
    }
    const char *name = c->opt->pos[2];
    const char *why = rc_name_problem(name);
    if (why) {
        return usage_error(
            "recipe-save: the name '%s' %s (1..12 printable ASCII characters, not starting with a space)", name, why);
    }
    long ramp = 0;
    if (opt_given(c->opt, OPT_RAMP_MS) && opt_long(c->opt->val[OPT_RAMP_MS], 0, 60000, &ramp)) {
        return usage_error("recipe-save: --ramp-ms must be an integer 0..60000, got '%s'", c->opt->val[OPT_RAMP_MS]);
    }
    c->req.u.recipe.ramp_ms = (uint16_t)ramp;
    snprintf(c->what, sizeof c->what, "recipe-save %u '%s'", (unsigned)c->req.u.recipe.slot, name);
    return 0;
}

static const char *why_refused(unsigned op, unsigned reason)
{
    switch (reason) {
    case FW_WRONG_STATE:
        return op == PROTO_RECIPE_SELECT
                   ? " (the recipe's coefficient set differs from the running one: stop the drive "
                     "first)"
                   : " (the drive must be stopped to write flash)";
    case FW_NO_SETPOINT:
        return op == PROTO_RECIPE_SELECT ? " (the slot is empty)" : " (no set point to save: set one first)";
    case FW_BAD_VALUE:
        return " (the name)";
    case FW_NEAR_RESONANCE:
        return " (its frequency is at or above the resonance guard)";
    case FW_OUT_OF_RANGE:
        return op == PROTO_RECIPE_SELECT ? " (its set point is outside the node's limits: see 'get vmax_dV', "
                                           "'get fmin_cHz', 'get fmax_cHz')"
                                         : "";
    default:
        return "";
    }
}

int recipe_run_request(session *s, fc_call *c)
{
    unsigned reason = 0;
    int rc = req_command_quiet(s, &c->req, &reason);
    if (rc == EXIT_REJECTED) {
        printf("node %u: %s: rejected: %s%s\n", s->node, c->what, name_reject(reason),
               why_refused(c->req.u.recipe.op, reason));
    } else if (rc == 0) {
        printf("node %u: %s: accepted\n", s->node, c->what);
    }
    return rc;
}

int recipe_run_save(session *s, fc_call *c)
{
    unsigned reason = 0;
    int rc = rc_stage_name(s, c->opt->pos[2], &reason);
    if (rc == 0) {
        return recipe_run_request(s, c);
    }
    if (rc == EXIT_REJECTED) {
        printf("node %u: %s: rejected: %s%s\n", s->node, c->what, name_reject(reason),
               why_refused(PROTO_RECIPE_SAVE, reason));
    }
    return rc;
}

int recipe_run_show(session *s, fc_call *c)
{
    fc_recipe r;
    unsigned slot = c->req.u.recipe.slot;
    int rc = rc_read(s, slot, &r);
    if (rc) {
        return rc;
    }
    if (opt_given(c->opt, OPT_JSON)) {
        json_out j;
        json_begin(&j, stdout);
        json_uint(&j, "node", s->node);
        rc_json(&j, slot, &r);
        json_end(&j);
    } else {
        rc_print(stdout, s->node, slot, &r);
    }
    return 0;
}

int recipe_run_list(session *s, fc_call *c)
{
    bool json = opt_given(c->opt, OPT_JSON);
    fc_recipe all[PROTO_RECIPE_SLOTS];
    for (unsigned slot = 0; slot < PROTO_RECIPE_SLOTS; slot++) {
        int rc = rc_read(s, slot, &all[slot]);
        if (rc) {
            return rc;
        }
    }
    if (json) {
        json_out j;
        json_begin(&j, stdout);
        json_uint(&j, "node", s->node);
        json_array(&j, "recipes");
        for (unsigned slot = 0; slot < PROTO_RECIPE_SLOTS; slot++) {
            json_object(&j, NULL);
            rc_json(&j, slot, &all[slot]);
            json_end(&j);
        }
        json_end(&j);
        json_end(&j);
        return 0;
    }
    unsigned used = 0;
    for (unsigned slot = 0; slot < PROTO_RECIPE_SLOTS; slot++) {
        if (all[slot].used) {
            rc_print(stdout, s->node, slot, &all[slot]);
            used++;
        }
    }
    printf("node %u: %u of %d recipe slots used\n", s->node, used, PROTO_RECIPE_SLOTS);
    return 0;
}
