/* json_in.h - a strict JSON reader for the files feederctl reads back (a
 * backup): the whole text parsed into a tree of values, or one message
 * saying where it is not JSON. Objects keep their members in order;
 * numbers are doubles (integers are exact up to 2^53); strings are
 * NUL-terminated (a \u0000 escape, or any escape beyond ASCII, is refused:
 * the files hold ASCII). Limits: depth 16, 100 000 values. Host only. */
#ifndef FEEDERCTL_JSON_IN_H
#define FEEDERCTL_JSON_IN_H

#include <stdbool.h>
#include <stddef.h>

typedef enum { JV_NULL, JV_BOOL, JV_NUMBER, JV_STRING, JV_ARRAY, JV_OBJECT } jv_type;

typedef struct jv jv;
struct jv {
    jv_type type;
    bool b;
    double num;
    char *str; /* JV_STRING */
    char *key; /* a member's name (in an object) */
    jv *child; /* JV_ARRAY, JV_OBJECT: the first element or member */
    jv *next;  /* the next sibling */
    size_t n;  /* JV_ARRAY, JV_OBJECT: elements or members */
};

/* Parses text[0..len) whole. The tree (free with jv_free), or NULL with
 * the reason in err ("line 3: expected ':'"). */
jv *jv_parse(const char *text, size_t len, char *err, size_t errn);
void jv_free(jv *v);

/* An object's member by name (the first), or NULL. */
const jv *jv_get(const jv *obj, const char *key);
/* An integer value within [min, max]: true with *out. */
bool jv_int(const jv *v, long long min, long long max, long long *out);

#endif
