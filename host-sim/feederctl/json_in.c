/* json_in.c - see json_in.h. */
#include "host-sim/feederctl/json_in.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_DEPTH = 16, MAX_VALUES = 100000 };

typedef struct {
    const char *p, *end, *start;
    char *err;
    size_t errn;
    size_t values;
    bool failed;
} parser;

static void fail(parser *q, const char *what)
{
    if (q->failed) {
        return;
    }
    q->failed = true;
    unsigned line = 1;
    for (const char *c = q->start; c < q->p && c < q->end; c++) {
        line += *c == '\n';
    }
    snprintf(q->err, q->errn, "line %u: %s", line, what);
}

static void skip_ws(parser *q)
{
    while (q->p < q->end && (*q->p == ' ' || *q->p == '\t' || *q->p == '\n' || *q->p == '\r')) {
        q->p++;
    }
}

static bool literal(parser *q, const char *word)
{
    size_t n = strlen(word);
    if ((size_t)(q->end - q->p) >= n && memcmp(q->p, word, n) == 0) {
        q->p += n;
        return true;
    }
    return false;
}

static int hex_digit(char h)
{
    if (h >= '0' && h <= '9') {
        return h - '0';
    }
    if (h >= 'a' && h <= 'f') {
        return h - 'a' + 10;
    }
    return h >= 'A' && h <= 'F' ? h - 'A' + 10 : -1;
}

/* The escape after a backslash (q->p at its letter) as one ASCII byte, or
 * -1 (the failure recorded). */
static int parse_escape(parser *q)
{
    static const char ESC[] = "\"\\/bfnrt", OUT[] = "\"\\/\b\f\n\r\t";
    if (q->p >= q->end) {
        fail(q, "a string not closed");
        return -1;
    }
    char e = *q->p++;
    if (e != 'u') {
        const char *map = e ? strchr(ESC, e) : NULL;
        if (!map) {
            fail(q, "a bad escape");
            return -1;
        }
        return (unsigned char)OUT[map - ESC];
    }
    unsigned v = 0;
    for (int i = 0; i < 4; i++) {
        int d = q->p < q->end ? hex_digit(*q->p++) : -1;
        if (d < 0) {
            fail(q, "a bad \\u escape");
            return -1;
        }
        v = v << 4 | (unsigned)d;
    }
    if (v == 0 || v > 0x7F) {
        fail(q, "a \\u escape beyond ASCII (or NUL)");
        return -1;
    }
    return (int)v;
}

static char *parse_string(parser *q)
{
    if (q->p >= q->end || *q->p != '"') {
        fail(q, "expected a string");
        return NULL;
    }
    q->p++;
    /* a string is never longer than the text left: one allocation */
    size_t n = 0;
    char *s = malloc((size_t)(q->end - q->p) + 1);
    if (!s) {
        fail(q, "out of memory");
        return NULL;
    }
    while (q->p < q->end && *q->p != '"') {
        int c = (unsigned char)*q->p++;
        if (c < 0x20) {
            fail(q, "a control character in a string");
            c = -1;
        } else if (c == '\\') {
            c = parse_escape(q);
        }
        if (c < 0) {
            free(s);
            return NULL;
        }
        s[n++] = (char)(unsigned char)c;
    }
    if (q->p >= q->end) {
        fail(q, "a string not closed");
        free(s);
        return NULL;
    }
    q->p++;
    s[n] = '\0';
    return s;
}

static jv *parse_value(parser *q, int depth);

static jv *new_value(parser *q, jv_type t)
{
    if (++q->values > MAX_VALUES) {
        fail(q, "too many values");
        return NULL;
    }
    jv *v = calloc(1, sizeof *v);
    if (!v) {
        fail(q, "out of memory");
        return NULL;
    }
    v->type = t;
    return v;
}

static jv *parse_container(parser *q, int depth, bool object)
{
    jv *v = new_value(q, object ? JV_OBJECT : JV_ARRAY);
    if (!v) {
        return NULL;
    }
    q->p++; /* { or [ */
    jv **tail = &v->child;
    skip_ws(q);
    if (q->p < q->end && *q->p == (object ? '}' : ']')) {
        q->p++;
        return v;
    }
    for (;;) {
        char *key = NULL;
        skip_ws(q);
        if (object) {
            key = parse_string(q);
            skip_ws(q);
            if (!key || q->p >= q->end || *q->p != ':') {
                free(key);
                fail(q, "expected a member (\"name\": value)");
                jv_free(v);
                return NULL;
            }
            q->p++;
        }
        jv *e = parse_value(q, depth + 1);
        if (!e) {
            free(key);
            jv_free(v);
            return NULL;
        }
        e->key = key;
        *tail = e;
        tail = &e->next;
        v->n++;
        skip_ws(q);
        if (q->p < q->end && *q->p == ',') {
            q->p++;
            continue;
        }
        if (q->p < q->end && *q->p == (object ? '}' : ']')) {
            q->p++;
            return v;
        }
        fail(q, object ? "expected ',' or '}'" : "expected ',' or ']'");
        jv_free(v);
        return NULL;
    }
}

static jv *parse_value(parser *q, int depth)
{
    if (depth > MAX_DEPTH) {
        fail(q, "nested too deep");
        return NULL;
    }
    skip_ws(q);
    if (q->p >= q->end) {
        fail(q, "unexpected end (the file is truncated?)");
        return NULL;
    }
    char c = *q->p;
    if (c == '{' || c == '[') {
        return parse_container(q, depth, c == '{');
    }
    if (c == '"') {
        char *s = parse_string(q);
        jv *v = s ? new_value(q, JV_STRING) : NULL;
        if (!v) {
            free(s);
            return NULL;
        }
        v->str = s;
        return v;
    }
    if (literal(q, "true") || literal(q, "false")) {
        jv *v = new_value(q, JV_BOOL);
        if (v) {
            v->b = q->p[-1] == 'e' && q->p[-2] == 'u';
        }
        return v;
    }
    if (literal(q, "null")) {
        return new_value(q, JV_NULL);
    }
    /* a number, as JSON writes it */
    const char *s = q->p;
    if (q->p < q->end && *q->p == '-') {
        q->p++;
    }
    if (q->p >= q->end || *q->p < '0' || *q->p > '9') {
        fail(q, "expected a value");
        return NULL;
    }
    while (q->p < q->end && strchr("0123456789.eE+-", *q->p)) {
        q->p++;
    }
    char buf[64];
    size_t n = (size_t)(q->p - s);
    if (n >= sizeof buf) {
        fail(q, "a number too long");
        return NULL;
    }
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *e;
    double d = strtod(buf, &e);
    if (*e != '\0' || !isfinite(d)) {
        fail(q, "a bad number");
        return NULL;
    }
    jv *v = new_value(q, JV_NUMBER);
    if (v) {
        v->num = d;
    }
    return v;
}

jv *jv_parse(const char *text, size_t len, char *err, size_t errn)
{
    parser q = {.p = text, .end = text + len, .start = text, .err = err, .errn = errn};
    jv *v = parse_value(&q, 0);
    skip_ws(&q);
    if (v && q.p != q.end) {
        fail(&q, "text after the value");
        jv_free(v);
        return NULL;
    }
    return v;
}

void jv_free(jv *v)
{
    while (v) {
        jv *next = v->next;
        jv_free(v->child);
        free(v->str);
        free(v->key);
        free(v);
        v = next;
    }
}

const jv *jv_get(const jv *obj, const char *key)
{
    if (!obj || obj->type != JV_OBJECT) {
        return NULL;
    }
    for (const jv *m = obj->child; m; m = m->next) {
        if (strcmp(m->key, key) == 0) {
            return m;
        }
    }
    return NULL;
}

bool jv_int(const jv *v, long long min, long long max, long long *out)
{
    if (!v || v->type != JV_NUMBER || v->num != floor(v->num) || v->num < (double)min || v->num > (double)max) {
        return false;
    }
    *out = (long long)v->num;
    return true;
}
