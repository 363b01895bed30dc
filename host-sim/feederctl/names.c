/* names.c - see names.h. */
#include "host-sim/feederctl/names.h"

#include <stdio.h>
#include <string.h>

static const char *const STATES[] = {"idle", "ramping", "running", "stopping", "fault", "bootloader"};
static const char *const REJECTS[] = {"ok",           "out-of-range",    "bad-length",     "wrong-state",
                                      "fault-active", "unknown-command", "near-resonance", "no-setpoint",
                                      "read-only",    "storage",         "bad-value",      "bad-data",
                                      "no-sensor",    "no-image",        "slot-read-only", "not-confirmed",
                                      "signature",    "security-counter"};
static const struct {
    const char *name;
    uint16_t bit;
} FAULTS[] = {
    {"break", SUP_FAULT_BREAK},
    {"overcurrent", SUP_FAULT_OVERCURRENT},
    {"bus-low", SUP_FAULT_BUS_LOW},
    {"bus-high", SUP_FAULT_BUS_HIGH},
    {"cmd-timeout", SUP_FLAG_CMD_TIMEOUT},
    {"can-bus-off", SUP_FLAG_CAN_BUS_OFF},
    {"config-reset", SUP_FLAG_CONFIG_RESET},
    {"reset-fault", SUP_FLAG_RESET_FAULT},
    {"sensor-range", SUP_FLAG_SENSOR_RANGE},
    {"model-range", SUP_FLAG_MODEL_RANGE},
    {"sensor-fault", SUP_FLAG_SENSOR_FAULT},
    {"overtravel", SUP_FAULT_OVERTRAVEL},
    {"motion-limit", SUP_FLAG_MOTION_LIMIT},
    {"bus-settling", SUP_FLAG_BUS_SETTLING},
    {"multi-motion", SUP_FLAG_MULTI_MOTION},
    {"degraded", SUP_FLAG_DEGRADED},
};

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

const char *name_state(unsigned state)
{
    return state < COUNT(STATES) ? STATES[state] : "unknown";
}

const char *name_reject(unsigned reason)
{
    return reason < COUNT(REJECTS) ? REJECTS[reason] : "unknown";
}

int parse_state(const char *s)
{
    for (unsigned i = 0; i < COUNT(STATES); i++) {
        if (!strcmp(s, STATES[i])) {
            return (int)i;
        }
    }
    return -1;
}

int parse_reject(const char *s)
{
    for (unsigned i = 0; i < COUNT(REJECTS); i++) {
        if (!strcmp(s, REJECTS[i])) {
            return (int)i;
        }
    }
    return -1;
}

int32_t parse_fault(const char *s)
{
    if (!strcmp(s, "none")) {
        return 0;
    }
    for (unsigned i = 0; i < COUNT(FAULTS); i++) {
        if (!strcmp(s, FAULTS[i].name)) {
            return FAULTS[i].bit;
        }
    }
    return -1;
}

static const char *name_bits(uint16_t bits, char *buf, unsigned len)
{
    buf[0] = '\0';
    size_t used = 0;
    for (unsigned i = 0; i < COUNT(FAULTS); i++) {
        if (bits & FAULTS[i].bit) {
            int n = snprintf(buf + used, len - used, "%s%s", used ? "," : "", FAULTS[i].name);
            if (n < 0 || (size_t)n >= len - used) {
                break;
            }
            used += (size_t)n;
        }
    }
    if (!used) {
        snprintf(buf, len, "none");
    }
    return buf;
}

const char *name_faults(uint16_t bits, char *buf, unsigned len)
{
    return name_bits((uint16_t)(bits & ~SUP_NOTICE_MASK), buf, len);
}

const char *name_notices(uint16_t bits, char *buf, unsigned len)
{
    return name_bits((uint16_t)(bits & SUP_NOTICE_MASK), buf, len);
}

const char *name_all_flags(uint16_t bits, char *buf, unsigned len)
{
    return name_bits(bits, buf, len);
}
