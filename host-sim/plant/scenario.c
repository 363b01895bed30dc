/* scenario.c - see scenario.h. */
#include "host-sim/plant/scenario.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int number(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return end != s && *end == '\0' && errno != ERANGE && isfinite(*v) ? 0 : -1;
}

typedef struct {
    const char *cmd;
    const char *what;     /* NULL: no subject word */
    int min_num, max_num; /* numeric args */
    int word;             /* a trailing word arg */
} form;

static const form FORMS[] = {
    {"set", NULL, 2, 3, 0},
    {"start", NULL, 0, 0, 0},
    {"stop", NULL, 0, 0, 0},
    {"clear", NULL, 0, 0, 0},
    {"save", NULL, 0, 0, 0},
    {"end", NULL, 0, 0, 0},
    {"param", "*", 1, 1, 0},
    {"inject", "break", 0, 0, 1},
    {"inject", "overcurrent", 1, 1, 0},
    {"inject", "bus-sag", 1, 1, 0},
    {"inject", "sensor", 0, 2, 1},
    {"expect", "reject", 0, 0, 1},
    {"expect", "state", 0, 0, 1},
    {"expect", "fault", 0, 0, 1},
    {"expect", "no-fault", 0, 0, 1},
    {"expect", "outputs", 0, 0, 1},
    {"expect", "voltage", 1, 2, 0},
    {"expect", "freq", 1, 2, 0},
    {"expect", "speed", 2, 3, 0},
    {"expect", "true-speed", 2, 3, 0},
    {"expect", "reported-speed", 2, 2, 0},
    {"expect", "amplitude", 2, 3, 0},
    {"expect", "true-amplitude", 2, 3, 0},
    {"expect", "distance", 2, 2, 0},
    /* the identification sweep (firmware/app/sweep.h) */
    {"sweep", NULL, 0, 5, 0},
    {"expect", "sweep", 0, 0, 1},
    {"expect", "sweep-reason", 0, 0, 1},
    {"expect", "sweep-resonance", 2, 2, 0},
    {"expect", "sweep-points", 1, 1, 0},
    /* the closed loop, the tracked resonance, a plant that drifts */
    {"set-speed", NULL, 2, 3, 0},
    {"set-amplitude", NULL, 2, 3, 0},
    {"set-rate", NULL, 2, 3, 0}, /* parts/min, Hz [, ramp ms] (firmware/app/feed_rate.h) */
    {"inject", "stiffness", 1, 1, 0},
    {"expect", "mode", 0, 0, 1},
    {"expect", "flag", 0, 0, 1},
    {"expect", "resonance", 2, 2, 0},
    /* the machine: digital inputs, the gates' sensors, the outputs, the track (host-sim/machine.c) */
    {"input", "enable", 1, 1, 0},
    {"input", "recipe", 1, 1, 0},
    {"inject", "gate1", 0, 1, 1},
    {"inject", "gate2", 0, 1, 1},
    {"expect", "ready", 0, 0, 1},
    {"expect", "hopper", 0, 0, 1},
    {"expect", "gate1", 0, 0, 1},
    {"expect", "gate2", 0, 0, 1},
    {"expect", "enable", 0, 0, 1},
    {"expect", "recipe0", 0, 0, 1},
    {"expect", "recipe1", 0, 0, 1},
    {"expect", "parts-delivered", 2, 2, 0},
    {"expect", "parts-lost", 2, 2, 0},
    {"expect", "track-full-events", 2, 2, 0},
    {"expect", "queue-max", 2, 2, 0},
    {"expect", "starved", 2, 2, 0},
    {"expect", "parts-per-min", 2, 2, 0},
    {"expect", "gate-speed", 2, 2, 0},
};

int scenario_load(const char *path, scenario *sc, char *err, size_t errlen)
{
    memset(sc, 0, sizeof *sc);
    sc->path = path;
    sc->end = -1;
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot read: %s", path, strerror(errno));
        return -1;
    }
    char buf[256];
    int line = 0;
    double last_t = 0;
    while (fgets(buf, sizeof buf, f)) {
        line++;
        char *hash = strchr(buf, '#');
        if (hash) {
            *hash = '\0';
        }
        char *tok[12];
        int nt = 0;
        for (char *save = NULL, *t = strtok_r(buf, " \t\r\n", &save); t && nt < 12;
             t = strtok_r(NULL, " \t\r\n", &save)) {
            tok[nt++] = t;
        }
        if (nt == 0) {
            continue;
        }
        if (sc->n == SCN_MAX_LINES) {
            snprintf(err, errlen, "%s:%d: more than %d steps", path, line, SCN_MAX_LINES);
            goto bad;
        }
        scn_step *st = &sc->s[sc->n];
        st->line = line;
        if (number(tok[0], &st->t) || st->t < 0) {
            snprintf(err, errlen, "%s:%d: '%s' is not a time in seconds", path, line, tok[0]);
            goto bad;
        }
        if (st->t < last_t) {
            snprintf(err, errlen, "%s:%d: time %.6g is before the previous line's", path, line, st->t);
            goto bad;
        }
        if (nt < 2) {
            snprintf(err, errlen, "%s:%d: missing command", path, line);
            goto bad;
        }
        const form *fm = NULL;
        for (size_t i = 0; i < sizeof FORMS / sizeof FORMS[0]; i++) {
            if (strcmp(FORMS[i].cmd, tok[1]) != 0) {
                continue;
            }
            if (!FORMS[i].what || !strcmp(FORMS[i].what, "*") || (nt > 2 && !strcmp(FORMS[i].what, tok[2]))) {
                fm = &FORMS[i];
                break;
            }
        }
        if (!fm) {
            snprintf(err, errlen, "%s:%d: unknown command '%s%s%s'", path, line, tok[1], nt > 2 ? " " : "",
                     nt > 2 ? tok[2] : "");
            goto bad;
        }
        snprintf(st->cmd, sizeof st->cmd, "%s", tok[1]);
        int a = 2;
        if (fm->what) {
            if (nt <= 2) {
                snprintf(err, errlen, "%s:%d: '%s' needs a subject", path, line, tok[1]);
                goto bad;
            }
            snprintf(st->what, sizeof st->what, "%s", tok[2]);
            a = 3;
        }
        int rest = nt - a;
        if (fm->word) {
            /* a word, then (some forms) numbers */
            if (rest < 1 || rest - 1 < fm->min_num || rest - 1 > fm->max_num) {
                if (fm->max_num == 0) {
                    snprintf(err, errlen, "%s:%d: '%s %s' takes one word", path, line, tok[1], st->what);
                } else {
                    snprintf(err, errlen, "%s:%d: '%s %s' takes a word and %d..%d numbers", path, line, tok[1],
                             st->what, fm->min_num, fm->max_num);
                }
                goto bad;
            }
            snprintf(st->word, sizeof st->word, "%s", tok[a]);
            a++;
            rest--;
        }
        if (fm->word && rest == 0) {
            st->nargs = 0;
        } else {
            if (rest < fm->min_num || rest > fm->max_num) {
                snprintf(err, errlen, "%s:%d: '%s%s%s' takes %d..%d numbers", path, line, tok[1], fm->what ? " " : "",
                         fm->what ? st->what : "", fm->min_num, fm->max_num);
                goto bad;
            }
            for (int k = 0; k < rest; k++) {
                char *s = tok[a + k];
                size_t len = strlen(s);
                if (len > 1 && s[len - 1] == '%') {
                    s[len - 1] = '\0'; /* TOL% */
                }
                if (number(s, &st->args[k])) {
                    snprintf(err, errlen, "%s:%d: '%s' is not a number", path, line, tok[a + k]);
                    goto bad;
                }
            }
            st->nargs = rest;
        }
        if (!strcmp(st->cmd, "end")) {
            sc->end = st->t;
        }
        last_t = st->t;
        sc->n++;
    }
    fclose(f);
    return 0;
bad:
    fclose(f);
    return -1;
}
