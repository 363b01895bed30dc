/* output.c - see output.h. */
#include "host-sim/feederctl/output.h"

#include <assert.h>
#include <math.h>

#include "host-sim/feederctl/names.h"

void json_begin(json_out *j, FILE *f)
{
    j->f = f;
    j->depth = 0;
    json_object(j, NULL);
}

static void string(FILE *f, const char *s);

/* The separator and (in an object) the key of the next member. */
static void member(json_out *j, const char *key)
{
    if (j->depth > 0) {
        if (j->more[j->depth - 1]) {
            fputs(", ", j->f);
        }
        j->more[j->depth - 1] = true;
    }
    if (key && !(j->depth > 0 && j->in_array[j->depth - 1])) {
        string(j->f, key);
        fputs(": ", j->f);
    }
}

static void open_level(json_out *j, const char *key, char c, bool array)
{
    assert(j->depth < JSON_DEPTH);
    member(j, key);
    fputc(c, j->f);
    j->more[j->depth] = false;
    j->in_array[j->depth] = array;
    j->depth++;
}

void json_object(json_out *j, const char *key)
{
    open_level(j, key, '{', false);
}

void json_array(json_out *j, const char *key)
{
    open_level(j, key, '[', true);
}

void json_end(json_out *j)
{
    if (j->depth == 0) {
        return;
    }
    j->depth--;
    fputc(j->in_array[j->depth] ? ']' : '}', j->f);
    if (j->depth == 0) {
        fputc('\n', j->f);
    }
}

static void string(FILE *f, const char *s)
{
    fputc('"', f);
    for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
        if (*c == '"' || *c == '\\') {
            fputc('\\', f);
            fputc(*c, f);
        } else if (*c < 0x20) {
            fprintf(f, "\\u%04x", *c);
        } else {
            fputc(*c, f);
        }
    }
    fputc('"', f);
}

void json_str(json_out *j, const char *key, const char *v)
{
    member(j, key);
    if (v) {
        string(j->f, v);
    } else {
        fputs("null", j->f);
    }
}

void json_uint(json_out *j, const char *key, unsigned long v)
{
    member(j, key);
    fprintf(j->f, "%lu", v);
}

void json_fixed(json_out *j, const char *key, int decimals, double v)
{
    member(j, key);
    if (isfinite(v)) {
        fprintf(j->f, "%.*f", decimals, v);
    } else {
        fputs("null", j->f);
    }
}

void json_general(json_out *j, const char *key, int digits, double v)
{
    member(j, key);
    if (isfinite(v)) {
        fprintf(j->f, "%.*g", digits, v);
    } else {
        fputs("null", j->f);
    }
}

void json_bool(json_out *j, const char *key, bool v)
{
    member(j, key);
    fputs(v ? "true" : "false", j->f);
}

void json_null(json_out *j, const char *key)
{
    member(j, key);
    fputs("null", j->f);
}

void out_stream_lines(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
}

void out_info_text(const proto_info *a, const proto_info *b, char out[OUT_TEXT_MAX])
{
    unsigned n = 0;
    const proto_info *pages[2] = {a, b};
    for (unsigned k = 0; k < 2; k++) {
        for (unsigned i = 0; i < PROTO_INFO_TEXT; i++) {
            char c = pages[k]->p.text[i];
            if (c == '\0') {
                out[n] = '\0';
                return;
            }
            if (c < 0x20 || c >= 0x7F || c == '"' || c == '\\') {
                c = '?'; /* printable, and safe inside a JSON string */
            }
            out[n++] = c;
        }
    }
    out[n] = '\0';
}

void out_status_line(char *buf, size_t n, const proto_heartbeat *hb, const proto_status *st)
{
    char fb[160], nb[64] = "";
    if (hb->faults & SUP_NOTICE_MASK) {
        char names[48];
        snprintf(nb, sizeof nb, ", notices %s", name_notices(hb->faults, names, sizeof names));
    }
    snprintf(buf, n, "%s, faults %s%s, last reject %s; %.1f V %.2f Hz, amplitude %.2f um, speed %.2f mm/s",
             name_state(hb->state), name_faults(hb->faults, fb, sizeof fb), nb,
             hb->last_reject ? name_reject(hb->last_reject) : "none", st->voltage_dV / 10.0, st->freq_cHz / 100.0,
             st->amplitude_cum / 100.0, st->speed_cmm_s / 100.0);
}

const char *out_name(const char *const *names, unsigned count, unsigned v)
{
    return v < count ? names[v] : "unknown";
}
