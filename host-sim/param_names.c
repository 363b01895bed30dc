/* param_names.c - see param_names.h. */
#include "param_names.h"

#include <stdlib.h>
#include <string.h>

/* Index order = cfg_index (config.h). */
static const param_name PARAMS[] = {
    {"node_id", "", 1, 63},
    {"bitrate", "bit/s", 125000, 1000000},
    {"heartbeat_ms", "ms", 10, 10000},
    {"status_ms", "ms (0 off)", 0, 10000},
    {"cmd_timeout_ms", "ms (0 off)", 0, 60000},
    {"vmax_dV", "0.1 V", 0, 3000},
    {"fmin_cHz", "0.01 Hz", 100, 50000},
    {"fmax_cHz", "0.01 Hz", 100, 50000},
    {"sensor_mode", "0 none, 1 accelerometer", 0, 1},
    {"sensor_gain_mcount_per_m_s2", "0.001 count per m/s^2", 500, 1000000},
    {"sensor_offset_ccount", "0.01 count", 0, 409500},
    {"slew_V_per_s", "V/s", 1, 100000},
    {"slew_Hz_per_s", "Hz/s", 1, 10000},
    {"imax_mA", "mA", 10, 20000},
    {"vbus_min_dV", "0.1 V", 0, 4000},
    {"vbus_max_dV", "0.1 V", 0, 4000},
    {"res_guard_permille", "1/1000 of the resonance", 500, 990},
};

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
    for (unsigned i = 0; i < COUNT; i++)
        if (!strcmp(s, PARAMS[i].name))
            return (int)i;
    if (*s >= '0' && *s <= '9') {
        char *end;
        long v = strtol(s, &end, 10);
        if (*end == '\0' && v >= 0 && v < (long)COUNT)
            return (int)v;
    }
    return -1;
}
