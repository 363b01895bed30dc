/* recipe_client.c - see recipe_client.h. */
#include "host-sim/feederctl/recipe_client.h"

#include <string.h>

#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/request.h"

static const char *const MODES[RC_MODES] = {"drive", "speed", "amplitude"};

const char *rc_mode_name(unsigned mode)
{
    return mode < RC_MODES ? MODES[mode] : "unknown";
}

int rc_mode_lookup(const char *word)
{
    for (int i = 0; i < RC_MODES; i++) {
        if (strcmp(word, MODES[i]) == 0) {
            return i;
        }
    }
    return -1;
}

const char *rc_name_problem(const char *name)
{
    size_t n = strlen(name);
    if (n == 0) {
        return "is empty";
    }
    if (n > RC_NAME_MAX) {
        return "is longer than 12 characters";
    }
    if (name[0] == ' ') {
        return "starts with a space";
    }
    for (size_t i = 0; i < n; i++) {
        if ((unsigned char)name[i] < 0x20 || (unsigned char)name[i] > 0x7E) {
            return "has a character that is not printable ASCII";
        }
    }
    return NULL;
}

int rc_read(session *s, unsigned slot, fc_recipe *r)
{
    proto_msg q = {.cmd = PROTO_RECIPE_COMMAND, .node = (uint8_t)s->node};
    q.u.recipe.op = PROTO_RECIPE_READ;
    q.u.recipe.slot = (uint8_t)slot;
    int rc = session_send(s, &q);
    if (rc) {
        return rc;
    }
    *r = (fc_recipe){0};
    unsigned have = 0;
    double deadline = session_deadline(s);
    proto_msg m;
    int got;
    while (have != 0x0Fu && (got = session_recv(s, &m, deadline)) == 1) {
        if (m.node != s->node) {
            continue;
        }
        if (m.cmd == PROTO_COMMAND_REJECT && m.u.answer.command == PROTO_RECIPE_COMMAND) {
            printf("node %u: recipe read %u: rejected: %s\n", m.node, slot, name_reject(m.u.answer.reason));
            return EXIT_REJECTED;
        }
        const proto_recipe *p = &m.u.recipe;
        if (m.cmd != PROTO_RECIPE_INFO || p->slot != slot) {
            continue;
        }
        switch (p->op) {
        case PROTO_RECIPE_NAME_A:
            memcpy(r->name, p->name, PROTO_RECIPE_NAME_A_CHARS);
            break;
        case PROTO_RECIPE_NAME_B:
            memcpy(r->name + PROTO_RECIPE_NAME_A_CHARS, p->name, PROTO_RECIPE_NAME_B_CHARS);
            r->used = (p->flags & PROTO_RECIPE_F_USED) != 0;
            r->selected = (p->flags & PROTO_RECIPE_F_SELECTED) != 0;
            break;
        case PROTO_RECIPE_DRIVE:
            r->mode = p->mode;
            r->value = p->value;
            r->freq_cHz = p->freq_cHz;
            r->ramp_ms = p->ramp_ms;
            break;
        default:
            r->track_mode = p->mode;
            r->track_on_ms = p->on_ms;
            r->track_off_ms = p->off_ms;
            r->coeffs = p->coeffs;
            break;
        }
        have |= 1u << (p->op - 1);
    }
    r->name[RC_NAME_MAX] = '\0';
    /* what the node sends is shown, never trusted as a C string */
    for (unsigned i = 0; r->name[i]; i++) {
        if ((unsigned char)r->name[i] < 0x20 || (unsigned char)r->name[i] > 0x7E || r->name[i] == '"' ||
            r->name[i] == '\\') {
            r->name[i] = '?';
        }
    }
    if (have != 0x0Fu) {
        return got < 0 ? session_failed(s)
                       : fc_fail(EXIT_NO_ANSWER, "recipe read %u: no answer from node %u within %d ms", slot, s->node,
                                 s->timeout_ms);
    }
    return 0;
}

static int send_op(session *s, const proto_recipe *p, unsigned *reason)
{
    proto_msg q = {.cmd = PROTO_RECIPE_COMMAND, .node = (uint8_t)s->node};
    q.u.recipe = *p;
    return req_command_quiet(s, &q, reason);
}

int rc_stage_name(session *s, const char *name, unsigned *reason)
{
    proto_recipe a = {.op = PROTO_RECIPE_NAME_A}, b = {.op = PROTO_RECIPE_NAME_B};
    size_t n = strlen(name);
    for (unsigned i = 0; i < PROTO_RECIPE_NAME_A_CHARS && i < n; i++) {
        a.name[i] = name[i];
    }
    for (unsigned i = 0; i < PROTO_RECIPE_NAME_B_CHARS && PROTO_RECIPE_NAME_A_CHARS + i < n; i++) {
        b.name[i] = name[PROTO_RECIPE_NAME_A_CHARS + i];
    }
    int rc = send_op(s, &a, reason);
    return rc ? rc : send_op(s, &b, reason);
}

int rc_write(session *s, unsigned slot, const fc_recipe *r, unsigned *reason, unsigned *op)
{
    unsigned dummy = 0;
    op = op ? op : &dummy;
    *op = PROTO_RECIPE_NAME_A;
    int rc = rc_stage_name(s, r->name, reason);
    if (rc) {
        return rc;
    }
    proto_recipe d = {.op = PROTO_RECIPE_DRIVE,
                      .mode = (uint8_t)r->mode,
                      .value = (uint16_t)r->value,
                      .freq_cHz = (uint16_t)r->freq_cHz,
                      .ramp_ms = (uint16_t)r->ramp_ms};
    proto_recipe t = {.op = PROTO_RECIPE_TRACK,
                      .mode = (uint8_t)r->track_mode,
                      .on_ms = (uint16_t)r->track_on_ms,
                      .off_ms = (uint16_t)r->track_off_ms,
                      .coeffs = (uint8_t)r->coeffs};
    proto_recipe w = {.op = PROTO_RECIPE_WRITE, .slot = (uint8_t)slot};
    *op = PROTO_RECIPE_DRIVE;
    if ((rc = send_op(s, &d, reason))) {
        return rc;
    }
    *op = PROTO_RECIPE_TRACK;
    if ((rc = send_op(s, &t, reason))) {
        return rc;
    }
    *op = PROTO_RECIPE_WRITE;
    return send_op(s, &w, reason);
}

static void setpoint_text(const fc_recipe *r, char *buf, size_t n)
{
    switch (r->mode) {
    case 1:
        snprintf(buf, n, "speed %.2f mm/s", r->value / 100.0);
        break;
    case 2:
        snprintf(buf, n, "amplitude %.2f um", r->value / 100.0);
        break;
    default:
        snprintf(buf, n, "drive %.1f V", r->value / 10.0);
        break;
    }
}

void rc_print(FILE *f, unsigned node, unsigned slot, const fc_recipe *r)
{
    if (!r->used) {
        fprintf(f, "node %u: recipe %u: empty\n", node, slot);
        return;
    }
    static const char *const TRACK[] = {"off", "end sensor", "level"};
    char sp[48];
    setpoint_text(r, sp, sizeof sp);
    fprintf(f, "node %u: recipe %u%s: '%s': %s at %.2f Hz, ramp %u ms; track %s (on %u ms, off %u ms); %s set\n", node,
            slot, r->selected ? " (selected)" : "", r->name, sp, r->freq_cHz / 100.0, r->ramp_ms,
            r->track_mode < 3 ? TRACK[r->track_mode] : "unknown", r->track_on_ms, r->track_off_ms,
            r->coeffs ? "stored" : "built-in");
}

void rc_json(json_out *j, unsigned slot, const fc_recipe *r)
{
    json_uint(j, "slot", slot);
    json_bool(j, "used", r->used);
    if (!r->used) {
        return;
    }
    json_bool(j, "selected", r->selected);
    json_str(j, "name", r->name);
    json_str(j, "mode", rc_mode_name(r->mode));
    json_uint(j, "value", r->value);
    if (r->mode == 0) {
        json_fixed(j, "voltage_v", 1, r->value / 10.0);
    } else if (r->mode == 1) {
        json_fixed(j, "speed_mm_s", 2, r->value / 100.0);
    } else {
        json_fixed(j, "amplitude_um", 2, r->value / 100.0);
    }
    json_fixed(j, "freq_hz", 2, r->freq_cHz / 100.0);
    json_uint(j, "ramp_ms", r->ramp_ms);
    json_uint(j, "track_mode", r->track_mode);
    json_uint(j, "track_on_ms", r->track_on_ms);
    json_uint(j, "track_off_ms", r->track_off_ms);
    json_str(j, "coeffs", r->coeffs ? "stored" : "built-in");
}
