/* cmd_backup.c - backup FILE.json (the node's configuration, recipes and
 * stored coefficient set, with its board and firmware version) and
 * restore FILE.json (back onto that node or a replacement).
 *
 * restore checks the whole file before it opens the port (backup_file.h),
 * then the node (the same board, the same firmware major version, the set
 * for its tick rate, the drive stopped) before it writes anything. It then
 * writes in an order that can be undone until the end: the parameters in
 * RAM (in passes, since a value may need another first: vmax_dV below
 * vbus_min_dV), the coefficient set into the store's other slot (the one
 * in use stays), the recipes (each one a power-safe flash write), then one
 * configuration save and the set's activation. A refusal on the way puts
 * back the parameters and recipes read before it began. What is left after
 * a power cut or a lost bus mid-restore: the saved configuration as before
 * (the RAM values die with the reset, or are never saved), the recipes
 * written so far (each whole: old or new), an uploaded set not activated;
 * running restore again completes it. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/proto/transfer.h"
#include "host-sim/feederctl/backup_file.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/files.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/param_names.h"
#include "host-sim/feederctl/recipe_client.h"
#include "host-sim/feederctl/request.h"
#include "host-sim/feederctl/upload.h"

static backup_data file_b, node_b; /* the file's, and the node's before a restore */

/* DeviceInfo: the board, the version, the tick, the set's state. */
static int read_identity(session *s, backup_data *b, unsigned *stored_state, bool *stored_runs)
{
    proto_info p[PROTO_INFO_PAGES];
    int rc = req_info(s, p);
    if (rc) {
        return rc;
    }
    char t[OUT_TEXT_MAX];
    out_info_text(&p[PROTO_INFO_VERSION_A], &p[PROTO_INFO_VERSION_B], t);
    snprintf(b->firmware, sizeof b->firmware, "%s", t);
    out_info_text(&p[PROTO_INFO_BOARD_A], &p[PROTO_INFO_BOARD_B], t);
    snprintf(b->board, sizeof b->board, "%s", t);
    b->tick_hz = p[PROTO_INFO_IDENTITY].p.identity.tick_hz;
    b->node = s->node;
    *stored_state = p[PROTO_INFO_SET].p.set.stored_state;
    *stored_runs = (p[PROTO_INFO_SET].p.set.flags & PROTO_SET_STORED) != 0;
    if (p[PROTO_INFO_IDENTITY].p.identity.mode != PROTO_MODE_APPLICATION) {
        printf("node %u: the bootloader runs: no configuration to back up or restore\n", s->node);
        return EXIT_REJECTED;
    }
    return 0;
}

static int read_params(session *s, backup_data *b)
{
    b->nparams = 0;
    for (unsigned i = 0; i < param_count() && i < BACKUP_MAX_PARAMS; i++) {
        int32_t v;
        int rc = req_get_param(s, i, &v);
        if (rc) {
            return rc == EXIT_REJECTED ? fc_fail(rc, "backup: node %u refused parameter %s", s->node, param_at(i)->name)
                                       : rc;
        }
        b->params[b->nparams].index = (int)i;
        b->params[b->nparams].value = v;
        b->nparams++;
    }
    return 0;
}

static int read_recipes(session *s, backup_data *b)
{
    for (unsigned slot = 0; slot < PROTO_RECIPE_SLOTS; slot++) {
        int rc = rc_read(s, slot, &b->recipes[slot]);
        if (rc) {
            return rc;
        }
    }
    return 0;
}

/* One Read of count segments from first into blob: *got one bit per
 * segment that came. 0, EXIT_REJECTED (printed), or the transport's. */
static int read_window(session *s, uint8_t *blob, unsigned first, unsigned count, unsigned *got)
{
    proto_msg q = {.cmd = PROTO_TRANSFER_CONTROL, .node = (uint8_t)s->node};
    q.u.xfer_control.op = PROTO_XFER_READ;
    q.u.xfer_control.target = TRANSFER_TARGET_COEFFS;
    q.u.xfer_control.length = first;
    q.u.xfer_control.count = (uint8_t)count;
    int rc = session_send(s, &q);
    if (rc) {
        return rc;
    }
    const unsigned all = (1u << count) - 1u;
    double deadline = session_deadline(s);
    proto_msg m;
    int r = 1;
    *got = 0;
    while (*got != all && (r = session_recv(s, &m, deadline)) == 1) {
        if (m.node == s->node && m.cmd == PROTO_COMMAND_REJECT && m.u.answer.command == PROTO_TRANSFER_CONTROL) {
            printf("node %u: backup: reading the coefficient set: rejected: %s\n", s->node,
                   name_reject(m.u.answer.reason));
            return EXIT_REJECTED;
        }
        unsigned seg = m.u.xfer_data.segment;
        if (m.node != s->node || m.cmd != PROTO_READ_DATA || seg < first || seg >= first + count) {
            continue;
        }
        unsigned off = seg * PROTO_XFER_SEGMENT_BYTES;
        size_t n = COEFF_SET_BYTES - off < PROTO_XFER_SEGMENT_BYTES ? COEFF_SET_BYTES - off : PROTO_XFER_SEGMENT_BYTES;
        memcpy(blob + off, m.u.xfer_data.data, n);
        *got |= 1u << (seg - first);
    }
    return r < 0 ? session_failed(s) : 0;
}

/* The stored set's blob, read back (TransferControl Read / ReadData), each
 * window asked up to three times. */
static int read_blob(session *s, uint8_t *blob)
{
    const unsigned segs = (COEFF_SET_BYTES + PROTO_XFER_SEGMENT_BYTES - 1) / PROTO_XFER_SEGMENT_BYTES;
    for (unsigned first = 0; first < segs; first += PROTO_XFER_READ_MAX) {
        unsigned count = segs - first < PROTO_XFER_READ_MAX ? segs - first : PROTO_XFER_READ_MAX, got = 0;
        for (int attempt = 0; attempt < 3 && got != (1u << count) - 1u; attempt++) {
            int rc = read_window(s, blob, first, count, &got);
            if (rc) {
                return rc;
            }
        }
        if (got != (1u << count) - 1u) {
            return fc_fail(EXIT_NO_ANSWER, "backup: the coefficient set: segments %u.. not answered by node %u", first,
                           s->node);
        }
    }
    return 0;
}

int backup_check(fc_call *c)
{
    const char *path = c->opt->pos[1];
    size_t n = strlen(path);
    if (n < 6 || strcmp(path + n - 5, ".json") != 0) {
        return usage_error("backup: FILE must end in .json, got '%s'", path);
    }
    return 0;
}

int backup_run(session *s, fc_call *c)
{
    backup_data *b = &node_b;
    memset(b, 0, sizeof *b);
    unsigned stored_state;
    bool stored_runs;
    int rc;
    if ((rc = read_identity(s, b, &stored_state, &stored_runs)) || (rc = read_params(s, b)) ||
        (rc = read_recipes(s, b))) {
        return rc;
    }
    if (stored_state == PROTO_STORED_VALID || stored_state == PROTO_STORED_ACTIVE) {
        if ((rc = read_blob(s, b->blob))) {
            return rc;
        }
        const char *why = coeffs_blob_problem(b->blob, sizeof b->blob);
        if (why) {
            return fc_fail(EXIT_REJECTED, "backup: node %u's stored coefficient set read back as %s", s->node, why);
        }
        b->have_coeffs = true;
        b->coeffs_active = stored_state == PROTO_STORED_ACTIVE;
        b->set_id = files_le32(b->blob + 20);
        b->set_crc = files_le32(b->blob + 16);
    }
    /* written whole, then renamed: a half-written backup never has the name */
    const char *path = c->opt->pos[1];
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.part", path);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        return fc_fail(EXIT_USAGE, "backup: cannot write '%s': %s", tmp, strerror(errno));
    }
    backup_write(f, b);
    if (fclose(f) != 0 || rename(tmp, path) != 0) {
        remove(tmp);
        return fc_fail(EXIT_USAGE, "backup: cannot write '%s': %s", path, strerror(errno));
    }
    unsigned used = 0;
    for (unsigned i = 0; i < PROTO_RECIPE_SLOTS; i++) {
        used += b->recipes[i].used;
    }
    printf("node %u: backup: %s on %s: %u parameters, %u recipes, %s to %s\n", s->node, b->firmware, b->board,
           b->nparams, used,
           b->have_coeffs ? (b->coeffs_active ? "the stored coefficient set (active)" : "the stored coefficient set")
                          : "no stored coefficient set",
           path);
    return 0;
}

/* ---- restore ---- */

int restore_check(fc_call *c)
{
    char err[300];
    if (backup_load(c->opt->pos[1], &file_b, err, sizeof err)) {
        return usage_error("restore: %s; nothing sent", err);
    }
    return 0;
}

static int32_t value_in(const backup_data *b, int index, bool *found)
{
    for (unsigned i = 0; i < b->nparams; i++) {
        if (b->params[i].index == index) {
            *found = true;
            return b->params[i].value;
        }
    }
    *found = false;
    return 0;
}

/* One SetParam: 1 taken, 2 refused (*reason), or the negated exit status. */
static int set_one(session *s, int index, int32_t value, unsigned *reason)
{
    proto_msg q = {.cmd = PROTO_SET_PARAM, .node = (uint8_t)s->node};
    q.u.param.index = (uint8_t)index;
    q.u.param.value = value;
    int rc = session_send(s, &q);
    if (rc) {
        return -rc;
    }
    double deadline = session_deadline(s);
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (m.node == s->node && m.cmd == PROTO_PARAM_VALUE && m.u.param.index == q.u.param.index) {
            return 1;
        }
        if (m.node == s->node && m.cmd == PROTO_COMMAND_REJECT && m.u.answer.command == PROTO_SET_PARAM) {
            *reason = m.u.answer.reason;
            return 2;
        }
    }
    return r < 0 ? -session_failed(s)
                 : -fc_fail(EXIT_NO_ANSWER, "restore: no answer from node %u within %d ms", s->node, s->timeout_ms);
}

/* The parameters of want into the node's RAM, in passes: a value refused
 * now may be taken once another has changed. 0, or EXIT_REJECTED with the
 * one that stayed refused in *stuck (its reason in *reason). */
static int write_params(session *s, const backup_data *want, const backup_data *now, int *stuck, unsigned *reason)
{
    bool done[BACKUP_MAX_PARAMS] = {false};
    unsigned left = 0;
    for (unsigned i = 0; i < want->nparams; i++) {
        bool found;
        int32_t cur = value_in(now, want->params[i].index, &found);
        done[i] = found && cur == want->params[i].value;
        left += !done[i];
    }
    while (left) {
        unsigned before = left;
        for (unsigned i = 0; i < want->nparams; i++) {
            int a = done[i] ? 0 : set_one(s, want->params[i].index, want->params[i].value, reason);
            if (a < 0) {
                return -a;
            }
            if (a == 1) {
                done[i] = true;
                left--;
            } else if (a == 2) {
                *stuck = want->params[i].index;
            }
        }
        if (left == before) {
            return EXIT_REJECTED; /* a pass without progress: it stays refused */
        }
    }
    return 0;
}

static bool same_recipe(const fc_recipe *a, const fc_recipe *b)
{
    if (a->used != b->used) {
        return false;
    }
    return !a->used ||
           (strcmp(a->name, b->name) == 0 && a->mode == b->mode && a->value == b->value && a->freq_cHz == b->freq_cHz &&
            a->ramp_ms == b->ramp_ms && a->track_mode == b->track_mode && a->track_on_ms == b->track_on_ms &&
            a->track_off_ms == b->track_off_ms && a->coeffs == b->coeffs);
}

/* Slot by slot to want's (a delete for an empty one), where it differs
 * from have. 0, or the exit status with the slot in *bad. */
static int write_recipes(session *s, const backup_data *want, const backup_data *have, unsigned *bad, unsigned *reason)
{
    for (unsigned slot = 0; slot < PROTO_RECIPE_SLOTS; slot++) {
        const fc_recipe *w = &want->recipes[slot];
        if (same_recipe(w, &have->recipes[slot])) {
            continue;
        }
        *bad = slot;
        int rc;
        if (w->used) {
            rc = rc_write(s, slot, w, reason, NULL);
        } else {
            proto_msg q = {.cmd = PROTO_RECIPE_COMMAND, .node = (uint8_t)s->node};
            q.u.recipe.op = PROTO_RECIPE_DELETE;
            q.u.recipe.slot = (uint8_t)slot;
            rc = req_command_quiet(s, &q, reason);
        }
        if (rc) {
            return rc;
        }
    }
    return 0;
}

static int config_action(session *s, unsigned action, unsigned *reason)
{
    proto_msg q = {.cmd = PROTO_CONFIG_COMMAND, .node = (uint8_t)s->node};
    q.u.action = (uint8_t)action;
    return req_command_quiet(s, &q, reason);
}

/* Puts back what the node had (best effort: its own refusals are not
 * expected, the values were its own). */
static void undo(session *s, bool recipes)
{
    int stuck = -1;
    unsigned reason = 0, slot = 0;
    int rc = write_params(s, &node_b, &file_b, &stuck, &reason);
    if (recipes && rc == 0) {
        rc = write_recipes(s, &node_b, &file_b, &slot, &reason);
    }
    if (rc) {
        fc_note("restore: putting back node %u's previous values failed too: reset it (its saved configuration "
                "is unchanged)",
                s->node);
    } else {
        fc_note("restore: node %u's previous parameters%s put back (nothing saved)", s->node,
                recipes ? " and recipes" : "");
    }
}

/* The node against the file: the board, the firmware's major version, the
 * set's tick rate, the drive stopped. 0, or EXIT_REJECTED (printed). */
static int check_node(session *s, const char *path, const backup_data *fb, const backup_data *nb)
{
    if (strcmp(nb->board, fb->board) != 0) {
        printf("node %u: restore: refused: '%s' is a backup of a %s board, node %u is a %s; nothing changed\n", s->node,
               path, fb->board, s->node, nb->board);
        return EXIT_REJECTED;
    }
    long fmaj = backup_major(fb->firmware), nmaj = backup_major(nb->firmware);
    if (fmaj < 0 || fmaj != nmaj) {
        printf("node %u: restore: refused: '%s' is from firmware %s, node %u runs %s (an incompatible major "
               "version); nothing changed\n",
               s->node, path, fb->firmware, s->node, nb->firmware);
        return EXIT_REJECTED;
    }
    if (fb->have_coeffs && files_le32(fb->blob + 8) != nb->tick_hz) {
        printf("node %u: restore: refused: the coefficient set in '%s' is for a %lu Hz tick, node %u runs %lu Hz; "
               "nothing changed\n",
               s->node, path, (unsigned long)files_le32(fb->blob + 8), s->node, nb->tick_hz);
        return EXIT_REJECTED;
    }
    node_status st;
    int rc = req_status(s, &st);
    if (rc) {
        return rc;
    }
    if (st.hb.state != 0) {
        printf("node %u: restore: refused: the drive is %s (stop it first: flash is written with the outputs off); "
               "nothing changed\n",
               s->node, name_state(st.hb.state));
        return EXIT_REJECTED;
    }
    return 0;
}

/* The set as the backup had it: active, or the built-in one running. */
static int activate(session *s, const backup_data *fb, bool stored_runs, const char **what)
{
    unsigned reason = 0;
    int rc = 0;
    *what = "the node's coefficient set unchanged";
    if (fb->have_coeffs && fb->coeffs_active) {
        rc = config_action(s, PROTO_ACTION_USE_STORED_COEFFS, &reason);
        *what = "the coefficient set stored and active";
    } else if (stored_runs) {
        rc = config_action(s, PROTO_ACTION_USE_BUILTIN_COEFFS, &reason);
        *what = fb->have_coeffs ? "the coefficient set stored, the built-in one running" : "the built-in set running";
    } else if (fb->have_coeffs) {
        *what = "the coefficient set stored (not active, as in the backup)";
    }
    if (rc == EXIT_REJECTED) {
        printf("node %u: restore: the configuration and recipes are saved, but activating the set was refused: %s\n",
               s->node, name_reject(reason));
    }
    return rc;
}

/* Parameters, set, recipes, save: each step undone on a refusal. */
static int write_all(session *s, const backup_data *fb, const backup_data *nb)
{
    int stuck = -1;
    unsigned reason = 0, slot = 0;
    int rc = write_params(s, fb, nb, &stuck, &reason);
    if (rc) {
        if (rc == EXIT_REJECTED && stuck >= 0) {
            bool found;
            printf("node %u: restore: refused: parameter %s = %ld: %s; nothing changed\n", s->node,
                   param_at((unsigned)stuck)->name, (long)value_in(fb, stuck, &found), name_reject(reason));
        }
        undo(s, false);
        return rc;
    }
    if (fb->have_coeffs && (rc = upload_run(s, fb->blob, COEFF_SET_BYTES, TRANSFER_TARGET_COEFFS, true))) {
        printf("node %u: restore: the coefficient set was not stored; nothing changed\n", s->node);
        undo(s, false);
        return rc;
    }
    if ((rc = write_recipes(s, fb, nb, &slot, &reason)) == 0 && (rc = config_action(s, PROTO_ACTION_SAVE, &reason))) {
        slot = PROTO_RECIPE_SLOTS; /* the save */
    }
    if (rc) {
        if (rc == EXIT_REJECTED) {
            slot < PROTO_RECIPE_SLOTS
                ? printf("node %u: restore: recipe %u refused: %s\n", s->node, slot, name_reject(reason))
                : printf("node %u: restore: save refused: %s\n", s->node, name_reject(reason));
        }
        undo(s, true);
    }
    return rc;
}

int restore_run(session *s, fc_call *c)
{
    const char *path = c->opt->pos[1];
    backup_data *nb = &node_b, *fb = &file_b;
    memset(nb, 0, sizeof *nb);
    unsigned stored_state;
    bool stored_runs;
    const char *set;
    int rc = read_identity(s, nb, &stored_state, &stored_runs);
    /* the node first: nothing is written to one that can not take the file;
     * then what it has now, to leave alone what is already so and to put
     * back on a refusal */
    if (rc || (rc = check_node(s, path, fb, nb)) || (rc = read_params(s, nb)) || (rc = read_recipes(s, nb)) ||
        (rc = write_all(s, fb, nb)) || (rc = activate(s, fb, stored_runs, &set))) {
        return rc;
    }
    unsigned used = 0;
    for (unsigned i = 0; i < PROTO_RECIPE_SLOTS; i++) {
        used += fb->recipes[i].used;
    }
    bool found;
    int32_t id = value_in(fb, param_lookup("node_id"), &found);
    printf("node %u: restore: %u parameters, %u recipes, %s from %s (%s on %s); saved\n", s->node, fb->nparams, used,
           set, path, fb->firmware, fb->board);
    if (found && (unsigned)id != s->node) {
        printf("node %u: restore: node_id %ld and the bit rate take effect after a reset\n", s->node, (long)id);
    }
    return 0;
}
