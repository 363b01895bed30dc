/* options.c - see options.h. */
#include "host-sim/feederctl/options.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host-sim/feederctl/exit_status.h"

static const opt_info OPTS[OPT_COUNT] = {
    [OPT_CAN] = {"--can", "TRANSPORT", "socketcan:IFACE, slcan-tcp:HOST:PORT or slcan-pty:PATH"},
    [OPT_NODE] = {"--node", "N", "the node, 1..63 (default 1); 0: every node (broadcast)"},
    [OPT_TIMEOUT_MS] = {"--timeout-ms", "T", "each answer's wait, 1..60000 ms (default 1000)"},
    [OPT_BITRATE] = {"--bitrate", "B", "125000, 250000, 500000 (default) or 1000000 bit/s"},
    [OPT_VOLTAGE] = {"--voltage", "V", "drive amplitude, V"},
    [OPT_FREQ] = {"--freq", "F", "drive frequency, Hz"},
    [OPT_RAMP_MS] = {"--ramp-ms", "R", "ramp time, 0..60000 ms (0: as fast as the slew limits allow)"},
    [OPT_MM_S] = {"--mm-s", "S", "part speed, mm/s"},
    [OPT_UM] = {"--um", "A", "platform amplitude, um"},
    [OPT_PER_MIN] = {"--per-min", "R", "feed rate, parts per minute"},
    [OPT_FROM] = {"--from", "F0", "sweep start, Hz (default 0.6 x the resonance)"},
    [OPT_TO] = {"--to", "F1", "sweep end, Hz (default 1.4 x the resonance)"},
    [OPT_STEP] = {"--step", "S", "sweep step, Hz (default 1 % of the resonance)"},
    [OPT_DWELL_MS] = {"--dwell-ms", "D", "settling per sweep point, 4..1020 ms in 4 ms steps (default 120)"},
    [OPT_TARGET] = {"--target", "coeffs|N", "the block transfer's target, 1..15 (coeffs: 1)"},
    [OPT_PARAMS] = {"--params", "FILE.ini", "the feeder's parameter file"},
    [OPT_OUT] = {"--out", "FILE.ini", "write the resulting parameter file"},
    [OPT_PLOT] = {"--plot", "FILE.png", "plot the sweep against the fitted model"},
    [OPT_BLOB] = {"--blob", "FILE.bin", "write the coefficient set uploaded"},
    [OPT_CSV] = {"--csv", NULL, "CSV on stdout"},
    [OPT_JSON] = {"--json", NULL, "one JSON object on stdout"},
    [OPT_KEEP_ALIVE] = {"--keep-alive", NULL, "keep a started drive alive (HeartbeatRequests)"},
    [OPT_RESTART] = {"--restart", NULL, "stop a running drive for the switch and start it again"},
    [OPT_NO_RESET] = {"--no-reset", NULL, "leave the new image pending (no reset)"},
    [OPT_SERIAL] = {"--serial", "S", "a node's serial (its MCU's id): 24 hex digits, as scan prints it"},
};

const opt_info *opt_info_of(opt_id id)
{
    return &OPTS[id];
}

void opt_words(opt_id id, char *buf, size_t n)
{
    const opt_info *o = &OPTS[id];
    snprintf(buf, n, "%s%s%s", o->name, o->value ? " " : "", o->value ? o->value : "");
}

int opt_lookup(const char *name)
{
    for (int i = 0; i < OPT_COUNT; i++) {
        if (strcmp(name, OPTS[i].name) == 0) {
            return i;
        }
    }
    return -1;
}

static bool is_help(const char *w)
{
    return strcmp(w, "--help") == 0 || strcmp(w, "-h") == 0;
}

static bool is_option(const char *w)
{
    return strncmp(w, "--", 2) == 0;
}

int opt_parse(int argc, char *const argv[], opt_values *v)
{
    memset(v, 0, sizeof *v);
    for (int i = 1; i < argc; i++) {
        const char *w = argv[i];
        if (!is_option(w)) {
            if (v->npos == OPT_MAX_WORDS) {
                return usage_error("too many arguments ('%s')", w);
            }
            v->pos[v->npos++] = w;
            continue;
        }
        int id = opt_lookup(w);
        if (id < 0) {
            return usage_error("unknown option '%s'", w);
        }
        if (v->val[id]) {
            return usage_error("%s given twice", w);
        }
        if (!OPTS[id].value) {
            v->val[id] = "";
        } else if (i + 1 >= argc) {
            return usage_error("%s needs a value", w);
        } else {
            v->val[id] = argv[++i];
        }
    }
    return 0;
}

bool opt_help_asked(int argc, char *const argv[], const char **command)
{
    bool asked = false;
    *command = NULL;
    for (int i = 1; i < argc; i++) {
        asked = asked || is_help(argv[i]);
    }
    for (int i = 1; i < argc && asked; i++) {
        const char *w = argv[i];
        if (is_option(w)) {
            int id = opt_lookup(w);
            if (id >= 0 && OPTS[id].value) {
                i++; /* its value, not a word */
            }
        } else if (!is_help(w) && !*command) {
            *command = w;
        }
    }
    return asked;
}

int opt_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno || !isfinite(v)) {
        return -1;
    }
    *out = v;
    return 0;
}

int opt_long(const char *s, long min, long max, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno || v < min || v > max) {
        return -1;
    }
    *out = v;
    return 0;
}
