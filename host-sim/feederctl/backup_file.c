/* backup_file.c - see backup_file.h. */
#include "host-sim/feederctl/backup_file.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/json_in.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/param_names.h"

static const char B64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

static char *b64_encode(const uint8_t *d, size_t n)
{
    char *out = malloc(4 * ((n + 2) / 3) + 1), *o = out;
    if (!out) {
        return NULL;
    }
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0) | (i + 2 < n ? d[i + 2] : 0);
        *o++ = B64[v >> 18 & 63];
        *o++ = B64[v >> 12 & 63];
        *o++ = (char)(i + 1 < n ? B64[v >> 6 & 63] : '=');
        *o++ = (char)(i + 2 < n ? B64[v & 63] : '=');
    }
    *o = '\0';
    return out;
}

/* Strict: length a multiple of 4, padding only at the end. The bytes
 * decoded, or -1. */
static long b64_decode(const char *s, uint8_t *out, size_t cap)
{
    size_t n = strlen(s), k = 0;
    if (n % 4) {
        return -1;
    }
    for (size_t i = 0; i < n; i += 4) {
        uint32_t v = 0;
        int pad = 0;
        for (int j = 0; j < 4; j++) {
            char c = s[i + j];
            const char *p = c ? strchr(B64, c) : NULL;
            if (c == '=' && i + 4 == n && j >= 2) {
                pad++;
                v <<= 6;
                continue;
            }
            if (!p || pad) {
                return -1;
            }
            v = v << 6 | (uint32_t)(p - B64);
        }
        for (int j = 0; j < 3 - pad; j++) {
            if (k >= cap) {
                return -1;
            }
            out[k++] = (uint8_t)(v >> (16 - 8 * j));
        }
    }
    return (long)k;
}

void backup_write(FILE *f, const backup_data *b)
{
    json_out j;
    json_begin(&j, f);
    json_str(&j, "format", "feeder-backup");
    json_uint(&j, "format_version", BACKUP_FORMAT_VERSION);
    json_str(&j, "board", b->board);
    json_str(&j, "firmware", b->firmware);
    json_uint(&j, "node", b->node);
    json_uint(&j, "tick_hz", b->tick_hz);
    json_object(&j, "params");
    for (unsigned i = 0; i < b->nparams; i++) {
        const param_name *p = param_at((unsigned)b->params[i].index);
        char v[16];
        snprintf(v, sizeof v, "%ld", (long)b->params[i].value);
        /* a negative value: json_uint can not write it */
        if (b->params[i].value < 0) {
            json_general(&j, p->name, 12, (double)b->params[i].value);
        } else {
            json_uint(&j, p->name, (unsigned long)b->params[i].value);
        }
    }
    json_end(&j);
    json_array(&j, "recipes");
    for (unsigned s = 0; s < PROTO_RECIPE_SLOTS; s++) {
        const fc_recipe *r = &b->recipes[s];
        if (!r->used) {
            continue;
        }
        json_object(&j, NULL);
        json_uint(&j, "slot", s);
        json_str(&j, "name", r->name);
        json_str(&j, "mode", rc_mode_name(r->mode));
        json_uint(&j, "value", r->value);
        json_uint(&j, "freq_cHz", r->freq_cHz);
        json_uint(&j, "ramp_ms", r->ramp_ms);
        json_uint(&j, "track_mode", r->track_mode);
        json_uint(&j, "track_on_ms", r->track_on_ms);
        json_uint(&j, "track_off_ms", r->track_off_ms);
        json_str(&j, "coeffs", r->coeffs ? "stored" : "built-in");
        json_end(&j);
    }
    json_end(&j);
    if (b->have_coeffs) {
        char *enc = b64_encode(b->blob, sizeof b->blob);
        json_object(&j, "coeffs");
        json_bool(&j, "active", b->coeffs_active);
        json_uint(&j, "set_id", b->set_id);
        json_uint(&j, "crc", b->set_crc);
        json_str(&j, "blob_base64", enc);
        json_end(&j);
        free(enc);
    } else {
        json_null(&j, "coeffs");
    }
    json_end(&j);
}

long backup_major(const char *version)
{
    char *e;
    errno = 0;
    long v = strtol(version, &e, 10);
    return e == version || errno || v < 0 ? -1 : v;
}

static bool text_field(const jv *root, const char *key, char *out, size_t n)
{
    const jv *v = jv_get(root, key);
    if (!v || v->type != JV_STRING || strlen(v->str) == 0 || strlen(v->str) >= n) {
        return false;
    }
    for (const char *c = v->str; *c; c++) {
        if (*c < 0x20 || *c > 0x7E) {
            return false;
        }
    }
    snprintf(out, n, "%s", v->str);
    return true;
}

/* The recipe's set point: mode, value, frequency, ramp. */
static int load_setpoint(const jv *e, long long slot, fc_recipe *r, char *err, size_t errn)
{
    const jv *mode = jv_get(e, "mode");
    long long v;
    int m = mode && mode->type == JV_STRING ? rc_mode_lookup(mode->str) : -1;
    if (m < 0) {
        snprintf(err, errn, "recipe %lld: mode must be drive, speed or amplitude", slot);
        return -1;
    }
    r->mode = (unsigned)m;
    if (!jv_int(jv_get(e, "value"), m == 0 ? 0 : 1, 65535, &v)) {
        snprintf(err, errn, "recipe %lld: value must be an integer %d..65535", slot, m == 0 ? 0 : 1);
        return -1;
    }
    r->value = (unsigned)v;
    if (!jv_int(jv_get(e, "freq_cHz"), 1, 65535, &v)) {
        snprintf(err, errn, "recipe %lld: freq_cHz must be an integer 1..65535", slot);
        return -1;
    }
    r->freq_cHz = (unsigned)v;
    if (!jv_int(jv_get(e, "ramp_ms"), 0, 60000, &v)) {
        snprintf(err, errn, "recipe %lld: ramp_ms must be an integer 0..60000", slot);
        return -1;
    }
    r->ramp_ms = (unsigned)v;
    return 0;
}

/* The recipe's track parameters (within their rows) and its set. */
static int load_track(const jv *e, long long slot, fc_recipe *r, char *err, size_t errn)
{
    static const char *const TRACK[] = {"track_mode", "track_on_ms", "track_off_ms"};
    unsigned *dst[] = {&r->track_mode, &r->track_on_ms, &r->track_off_ms};
    long long v;
    for (int k = 0; k < 3; k++) {
        int idx = param_lookup(TRACK[k]);
        const param_name *p = idx >= 0 ? param_at((unsigned)idx) : NULL;
        if (!p || !jv_int(jv_get(e, TRACK[k]), p->min, p->max, &v)) {
            snprintf(err, errn, "recipe %lld: %s must be an integer %ld..%ld", slot, TRACK[k], p ? (long)p->min : 0L,
                     p ? (long)p->max : 0L);
            return -1;
        }
        *dst[k] = (unsigned)v;
    }
    const jv *coeffs = jv_get(e, "coeffs");
    bool stored = coeffs && coeffs->type == JV_STRING && strcmp(coeffs->str, "stored") == 0;
    if (!stored && !(coeffs && coeffs->type == JV_STRING && strcmp(coeffs->str, "built-in") == 0)) {
        snprintf(err, errn, "recipe %lld: coeffs must be \"stored\" or \"built-in\"", slot);
        return -1;
    }
    r->coeffs = stored;
    return 0;
}

static int load_recipe(const jv *e, backup_data *b, char *err, size_t errn)
{
    long long slot;
    if (!e || e->type != JV_OBJECT || !jv_int(jv_get(e, "slot"), 0, PROTO_RECIPE_SLOTS - 1, &slot)) {
        snprintf(err, errn, "a recipe without a slot 0..%d", PROTO_RECIPE_SLOTS - 1);
        return -1;
    }
    fc_recipe *r = &b->recipes[slot];
    if (r->used) {
        snprintf(err, errn, "recipe slot %lld twice", slot);
        return -1;
    }
    const jv *name = jv_get(e, "name");
    const char *why = name && name->type == JV_STRING ? rc_name_problem(name->str) : "is missing";
    if (why) {
        snprintf(err, errn, "recipe %lld: the name %s", slot, why);
        return -1;
    }
    snprintf(r->name, sizeof r->name, "%s", name->str);
    if (load_setpoint(e, slot, r, err, errn) || load_track(e, slot, r, err, errn)) {
        return -1;
    }
    r->used = true;
    return 0;
}

/* format, version, board, firmware, node, tick */
static int load_header(const jv *root, backup_data *b, char *err, size_t errn)
{
    const jv *fmt = jv_get(root, "format");
    long long v;
    if (!fmt || fmt->type != JV_STRING || strcmp(fmt->str, "feeder-backup") != 0) {
        snprintf(err, errn, "not a feeder backup (no \"format\": \"feeder-backup\")");
        return -1;
    }
    if (!jv_int(jv_get(root, "format_version"), 0, 1000000, &v) || v != BACKUP_FORMAT_VERSION) {
        snprintf(err, errn, "backup format version %s, this feederctl reads %d",
                 jv_get(root, "format_version") ? "not 1" : "missing", BACKUP_FORMAT_VERSION);
        return -1;
    }
    if (!text_field(root, "board", b->board, sizeof b->board) ||
        !text_field(root, "firmware", b->firmware, sizeof b->firmware) || !jv_int(jv_get(root, "node"), 1, 63, &v)) {
        snprintf(err, errn, "board, firmware or node missing or malformed");
        return -1;
    }
    b->node = (unsigned)v;
    if (!jv_int(jv_get(root, "tick_hz"), 1, 0xFFFFFFFFLL, &v)) {
        snprintf(err, errn, "tick_hz missing or malformed");
        return -1;
    }
    b->tick_hz = (unsigned long)v;
    return 0;
}

static int load_params(const jv *params, backup_data *b, char *err, size_t errn)
{
    if (!params || params->type != JV_OBJECT || params->n == 0 || params->n > BACKUP_MAX_PARAMS) {
        snprintf(err, errn, "no parameters");
        return -1;
    }
    for (const jv *m = params->child; m; m = m->next) {
        int idx = param_lookup(m->key);
        long long v;
        if (idx < 0 || strspn(m->key, "0123456789") == strlen(m->key)) {
            snprintf(err, errn, "parameter '%s' is unknown to this firmware's table (a backup of a newer firmware?)",
                     m->key);
            return -1;
        }
        const param_name *p = param_at((unsigned)idx);
        if (!jv_int(m, p->min, p->max, &v)) {
            snprintf(err, errn, "parameter %s must be an integer %ld..%ld", m->key, (long)p->min, (long)p->max);
            return -1;
        }
        for (unsigned k = 0; k < b->nparams; k++) {
            if (b->params[k].index == idx) {
                snprintf(err, errn, "parameter %s twice", m->key);
                return -1;
            }
        }
        b->params[b->nparams].index = idx;
        b->params[b->nparams].value = (int32_t)v;
        b->nparams++;
    }
    return 0;
}

static int load_coeffs(const jv *coeffs, backup_data *b, char *err, size_t errn)
{
    if (!coeffs) {
        snprintf(err, errn, "coeffs missing (null: none stored)");
        return -1;
    }
    if (coeffs->type == JV_NULL) {
        return 0;
    }
    const jv *active = jv_get(coeffs, "active"), *blob = jv_get(coeffs, "blob_base64");
    if (coeffs->type != JV_OBJECT || !active || active->type != JV_BOOL || !blob || blob->type != JV_STRING) {
        snprintf(err, errn, "coeffs must be null or an object with active and blob_base64");
        return -1;
    }
    long got = b64_decode(blob->str, b->blob, sizeof b->blob);
    const char *why = got < 0 ? "not base64 of at most one coefficient set" : coeffs_blob_problem(b->blob, (size_t)got);
    if (why) {
        snprintf(err, errn, "coeffs.blob_base64 is %s", why);
        return -1;
    }
    b->have_coeffs = true;
    b->coeffs_active = active->b;
    long long id = 0, crc = 0;
    (void)jv_int(jv_get(coeffs, "set_id"), 0, 0xFFFFFFFFLL, &id);
    (void)jv_int(jv_get(coeffs, "crc"), 0, 0xFFFFFFFFLL, &crc);
    b->set_id = (unsigned long)id;
    b->set_crc = (unsigned long)crc;
    return 0;
}

/* The parsed file's parts, each checked whole. */
static int load_tree(const jv *root, backup_data *b, char *err, size_t errn)
{
    if (load_header(root, b, err, errn) || load_params(jv_get(root, "params"), b, err, errn)) {
        return -1;
    }
    const jv *recipes = jv_get(root, "recipes");
    if (!recipes || recipes->type != JV_ARRAY || recipes->n > PROTO_RECIPE_SLOTS) {
        snprintf(err, errn, "recipes missing or not a list of at most %d", PROTO_RECIPE_SLOTS);
        return -1;
    }
    for (const jv *e = recipes->child; e; e = e->next) {
        if (load_recipe(e, b, err, errn)) {
            return -1;
        }
    }
    return load_coeffs(jv_get(root, "coeffs"), b, err, errn);
}

int backup_load(const char *path, backup_data *b, char *err, size_t errn)
{
    enum { MAX_FILE = 1 << 20 };
    memset(b, 0, sizeof *b);
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errn, "cannot read '%s': %s", path, strerror(errno));
        return -1;
    }
    char *text = malloc(MAX_FILE + 1);
    size_t n = text ? fread(text, 1, MAX_FILE + 1, f) : 0;
    fclose(f);
    char why[200] = "", perr[128] = "";
    jv *root = text && n <= MAX_FILE ? jv_parse(text, n, perr, sizeof perr) : NULL;
    int rc = -1;
    if (!text || n > MAX_FILE) {
        snprintf(err, errn, "'%s' is not a backup (larger than 1 MiB)", path);
    } else if (!root) {
        snprintf(err, errn, "'%s' is not valid JSON (%s)", path, perr);
    } else if (load_tree(root, b, why, sizeof why)) {
        snprintf(err, errn, "'%s': %s", path, why);
    } else {
        rc = 0;
    }
    jv_free(root);
    free(text);
    return rc;
}
