/* param_names.c - see param_names.h. */
#include "host-sim/feederctl/param_names.h"

#include <stdlib.h>
#include <string.h>

#include "firmware/store/config_params.h"

/* The firmware's own rows (firmware/store/config_params.h), index order. */
#define PARAM_ROW(index, name, unit, min, max, dflt) [index] = {name, unit, min, max},
static const param_name PARAMS[] = {CFG_PARAMS(PARAM_ROW)};
#undef PARAM_ROW

#define COUNT (sizeof PARAMS / sizeof PARAMS[0])

unsigned param_count(void)
{
    return (unsigned)COUNT;
}

const param_name *param_at(unsigned i)
{
    return i < COUNT ? &PARAMS[i] : NULL;
}

int param_lookup(const char *s)
{
    for (unsigned i = 0; i < COUNT; i++) {
        if (!strcmp(s, PARAMS[i].name)) {
            return (int)i;
        }
    }
    if (*s >= '0' && *s <= '9') {
        char *end;
        long v = strtol(s, &end, 10);
        if (*end == '\0' && v >= 0 && v < (long)COUNT) {
            return (int)v;
        }
    }
    return -1;
}
