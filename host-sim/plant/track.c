/* track.c - see track.h. */
#include "host-sim/plant/track.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/ini.h"

/* A part stands at the end (or against the one ahead) within this of
 * touching: the platform's vibration moves the queue to and fro by
 * micrometres, which is still standing. */
#define STAND_TOL_MM 0.01
/* parts this close count as touching (rounding, not a gap) */
#define TOUCH_TOL_MM 1e-9
/* the figures' window */
#define WINDOW_S     30.0

/* ---- the file ---- */

typedef struct {
    const char *section, *key;
    size_t offset;
    bool optional;
} track_key;

#define TOFF(f) offsetof(track_params, f)
static const track_key KEYS[] = {
    {"track", "length_mm", TOFF(length_mm), false},
    {"track", "pitch_mm", TOFF(pitch_mm), false},
    {"track", "part_length_mm", TOFF(part_length_mm), false},
    {"track", "gate_mm", TOFF(gate_mm), false},
    {"track", "gate2_mm", TOFF(gate2_mm), true},
    {"consumer", "rate_per_min", TOFF(rate_per_min), false},
    {"consumer", "on_s", TOFF(on_s), false},
    {"consumer", "off_s", TOFF(off_s), false},
};
enum { N_TRACK_KEYS = sizeof KEYS / sizeof KEYS[0] };

static double *field(track_params *p, size_t i)
{
    return (double *)(void *)((char *)p + KEYS[i].offset);
}

typedef struct {
    const char *path;
    track_params *p;
    int line[N_TRACK_KEYS];
    char *err;
    size_t errlen;
} load_ctx;

static void fmt(char *err, size_t errlen, const char *f, ...) __attribute__((format(printf, 3, 4)));
static void fmt(char *err, size_t errlen, const char *f, ...)
{
    va_list ap;
    va_start(ap, f);
    vsnprintf(err, errlen, f, ap);
    va_end(ap);
}

static int on_key(void *user, const char *section, const char *key, const char *value, int line)
{
    load_ctx *c = user;
    for (size_t i = 0; i < N_TRACK_KEYS; i++) {
        if (strcmp(section, KEYS[i].section) != 0 || strcmp(key, KEYS[i].key) != 0) {
            continue;
        }
        if (c->line[i]) {
            fmt(c->err, c->errlen, "%s:%d: [%s] %s: given twice (first on line %d)", c->path, line, section, key,
                c->line[i]);
            return 1;
        }
        char *end;
        errno = 0;
        double v = strtod(value, &end);
        if (end == value || *end != '\0' || errno == ERANGE || !isfinite(v)) {
            fmt(c->err, c->errlen, "%s:%d: [%s] %s: '%s' is not a number", c->path, line, section, key, value);
            return 1;
        }
        *field(c->p, i) = v;
        c->line[i] = line;
        return 0;
    }
    fmt(c->err, c->errlen, "%s:%d: [%s] %s: unknown key", c->path, line, section, key);
    return 1;
}

const char *track_params_check(const track_params *p)
{
    if (!(p->length_mm > 0)) {
        return "[track] length_mm: must be > 0";
    }
    if (!(p->part_length_mm > 0 && p->part_length_mm <= p->length_mm)) {
        return "[track] part_length_mm: must be in (0, length_mm]";
    }
    if (!(p->pitch_mm >= p->part_length_mm)) {
        return "[track] pitch_mm: must be >= part_length_mm (parts do not overlap)";
    }
    if (!(p->gate_mm > 0 && p->gate_mm < p->length_mm)) {
        return "[track] gate_mm: must be in (0, length_mm)";
    }
    if (p->gate2_mm >= 0 && !(p->gate2_mm > 0 && p->gate2_mm < p->gate_mm)) {
        return "[track] gate2_mm: must be in (0, gate_mm)";
    }
    if (!(p->rate_per_min > 0 && p->rate_per_min <= 60000)) {
        return "[consumer] rate_per_min: must be in (0, 60000]";
    }
    if (!(p->on_s > 0)) {
        return "[consumer] on_s: must be > 0";
    }
    if (!(p->off_s >= 0)) {
        return "[consumer] off_s: must be >= 0";
    }
    return NULL;
}

/* The key a check's reason names ("[track] gate_mm: ..."). */
static int reason_key(const char *why)
{
    for (size_t i = 0; i < N_TRACK_KEYS; i++) {
        size_t sl = strlen(KEYS[i].section), kl = strlen(KEYS[i].key);
        if (why[0] == '[' && !strncmp(why + 1, KEYS[i].section, sl) && why[1 + sl] == ']' &&
            !strncmp(why + 3 + sl, KEYS[i].key, kl) && why[3 + sl + kl] == ':') {
            return (int)i;
        }
    }
    return -1;
}

int track_params_load(const char *path, track_params *out, char *err, size_t errlen)
{
    track_params p;
    memset(&p, 0, sizeof p);
    p.gate2_mm = -1;
    load_ctx c = {.path = path, .p = &p, .err = err, .errlen = errlen};
    int bad_line = 0;
    int rc = ini_parse_file(path, on_key, &c, &bad_line);
    if (rc == -1) {
        fmt(err, errlen, "%s:0: cannot read: %s", path, strerror(errno));
        return -1;
    }
    if (rc == -2) {
        fmt(err, errlen, "%s:%d: not a '[section]' or 'key = value' line", path, bad_line);
        return -1;
    }
    if (rc != 0) {
        return -1;
    }
    for (size_t i = 0; i < N_TRACK_KEYS; i++) {
        if (!c.line[i] && !KEYS[i].optional) {
            fmt(err, errlen, "%s:0: [%s] %s: missing key", path, KEYS[i].section, KEYS[i].key);
            return -1;
        }
    }
    if (c.line[4] && !(p.gate2_mm > 0)) {
        fmt(err, errlen, "%s:%d: [track] gate2_mm: must be in (0, gate_mm)", path, c.line[4]);
        return -1;
    }
    const char *why = track_params_check(&p);
    if (why) {
        int k = reason_key(why);
        fmt(err, errlen, "%s:%d: %s", path, k >= 0 ? c.line[k] : 0, why);
        return -1;
    }
    *out = p;
    return 0;
}

/* ---- the physics ---- */

static double tail(const track *tr, unsigned i)
{
    return tr->part[i].head - tr->p.part_length_mm;
}

static double gate_pos(const track *tr, unsigned g)
{
    return g == 0 ? tr->p.gate_mm : tr->p.gate2_mm;
}

static bool has_gate(const track *tr, unsigned g)
{
    return g == 0 || tr->p.gate2_mm > 0;
}

/* Is track position x (a gate's place on the track) under a part, the
 * parts' heads at h[0..n)? A part covers (tail, head]; parts that touch
 * (within TOUCH_TOL_MM) are one block, so the seam between them is no gap
 * whatever the rounding. */
static bool covered_at(const double *h, unsigned n, double L, double x)
{
    for (unsigned i = 0; i < n;) {
        double head = h[i], tl = h[i] - L;
        unsigned j = i + 1;
        while (j < n && h[j] >= tl - TOUCH_TOL_MM) {
            tl = h[j] - L;
            j++;
        }
        if (head >= x && tl < x) {
            return true;
        }
        i = j;
    }
    return false;
}

static bool covered(const track *tr, double x)
{
    double h[TRACK_MAX_PARTS];
    for (unsigned i = 0; i < tr->n; i++) {
        h[i] = tr->part[i].head;
    }
    return covered_at(h, tr->n, tr->p.part_length_mm, x);
}

/* The part under track position x, or -1. */
static int covering(const track *tr, double x)
{
    for (unsigned i = 0; i < tr->n; i++) {
        if (tr->part[i].head >= x && tail(tr, i) < x + TOUCH_TOL_MM) {
            return (int)i;
        }
    }
    return -1;
}

static bool supply_room(const track *tr, double head)
{
    return tr->n == 0 || tail(tr, tr->n - 1) >= head;
}

void track_init(track *tr, const track_params *p)
{
    memset(tr, 0, sizeof *tr);
    tr->p = *p;
    /* heads at the end, then every pitch, as long as the part is whole on the track */
    for (unsigned k = 0; k < TRACK_MAX_PARTS; k++) {
        double h = p->length_mm - (double)k * p->pitch_mm;
        if (h - p->part_length_mm < -1e-9) {
            break;
        }
        tr->part[tr->n] = (track_part){.head = h, .id = tr->next_id++, .t_gate2 = -1};
        tr->n++;
    }
    tr->next_head = (tr->n ? tr->part[tr->n - 1].head : p->length_mm + p->pitch_mm) - p->pitch_mm;
    tr->supplied = tr->n;
    for (unsigned g = 0; g < TRACK_GATES; g++) {
        tr->gate[g] = has_gate(tr, g) && covered(tr, gate_pos(tr, g));
    }
    for (unsigned i = 0; i < tr->n; i++) {
        /* the parts already past a gate at t = 0 have no crossing of it */
        track_part *pt = &tr->part[i];
        pt->seen_gate = pt->head >= p->gate_mm;
    }
    tr->next_take = 0;
}

bool track_gate_blocked(const track *tr, unsigned gate)
{
    return gate < TRACK_GATES && tr->gate[gate];
}

/* The queue at the end: parts standing at the end or touching the one
 * ahead that stands. Marks them; returns how many. */
static unsigned mark_standing(track *tr)
{
    unsigned q = 0;
    bool chain = true;
    for (unsigned i = 0; i < tr->n; i++) {
        double limit = i == 0 ? tr->p.length_mm : tail(tr, i - 1);
        chain = chain && tr->part[i].head >= limit - STAND_TOL_MM;
        tr->part[i].standing = chain;
        if (chain) {
            q++;
            if (tr->part[i].t_gate2 >= 0) {
                tr->part[i].stood = true;
            }
        }
    }
    return q;
}

/* A boundary's crossing of a gate within the step: the fraction of the
 * step (0, 1] at which b - g moves through 0 (b0 at the start, b1 at the
 * end, g0/g1 the gate's place on the track), or -1. */
static double crossing(double b0, double b1, double g0, double g1, bool *forward)
{
    double r0 = b0 - g0, r1 = b1 - g1;
    if ((r0 < 0) == (r1 < 0)) {
        return -1;
    }
    *forward = r1 >= 0;
    return r0 / (r0 - r1);
}

typedef struct {
    double f;
    unsigned part;
    bool head, forward;
} gate_event;

static int cmp_event(const void *a, const void *b)
{
    double fa = ((const gate_event *)a)->f, fb = ((const gate_event *)b)->f;
    return fa < fb ? -1 : fa > fb ? 1 : 0;
}

/* Do parts i - 1 and i touch (at the step's start, h0, and its end)? */
static bool seam(const track *tr, const double *h0, unsigned i)
{
    if (i == 0 || i >= TRACK_MAX_PARTS) {
        return false;
    }
    double L = tr->p.part_length_mm;
    return h0[i] >= h0[i - 1] - L - TOUCH_TOL_MM && tr->part[i].head >= tail(tr, i - 1) - TOUCH_TOL_MM;
}

/* A part's first leading edge at a gate at t (the truth the firmware's
 * gate speed is checked against). */
static void first_crossing(track *tr, unsigned g, track_part *pt, double t)
{
    if (g == 1 && pt->t_gate2 < 0) {
        pt->t_gate2 = t;
    } else if (g == 0 && !pt->seen_gate) {
        pt->seen_gate = true;
        if (pt->t_gate2 >= 0 && !pt->stood && t > pt->t_gate2) {
            unsigned s = (unsigned)(tr->n_speed % TRACK_HIST);
            tr->speed_t[s] = t;
            tr->speed_v[s] = (tr->p.gate_mm - tr->p.gate2_mm) / (t - pt->t_gate2);
            tr->n_speed++;
        }
    }
}

/* Gate g's level from t on: reported if it changed. */
static void gate_set(track *tr, unsigned g, bool blocked, double t, track_gate_fn fn, void *ctx)
{
    if (blocked != tr->gate[g]) {
        tr->gate[g] = blocked;
        tr->gate_edges[g]++;
        if (fn) {
            fn(ctx, g, blocked, t);
        }
    }
}

enum { GATE_EVENTS = 16 };

/* The boundaries that cross gate g's place (g0 at the step's start, g1 at
 * its end) within the step: a part's head, or its tail where no part
 * touches it from behind. Into ev, sorted by time; returns how many. */
static unsigned gate_events(const track *tr, const double *h0, unsigned n0, double g0, double g1,
                            gate_event ev[GATE_EVENTS])
{
    const double L = tr->p.part_length_mm;
    unsigned ne = 0;
    for (unsigned i = 0; i < n0 && ne < GATE_EVENTS - 1; i++) {
        bool fw = false;
        double f = seam(tr, h0, i) ? -1 : crossing(h0[i], tr->part[i].head, g0, g1, &fw);
        if (f >= 0) {
            ev[ne++] = (gate_event){f, i, true, fw};
        }
        f = i + 1 < n0 && seam(tr, h0, i + 1) ? -1 : crossing(h0[i] - L, tr->part[i].head - L, g0, g1, &fw);
        if (f >= 0) {
            ev[ne++] = (gate_event){f, i, false, fw};
        }
    }
    qsort(ev, ne, sizeof ev[0], cmp_event);
    return ne;
}

/* The gates' changes over the step, from the parts' old heads (h0) to
 * their new, the platform from p0 to p1. Every boundary moves linearly
 * over the step; a gate changes where a boundary of a block (a part, or
 * parts that touch) crosses it. */
static void gates_step(track *tr, const double *h0, unsigned n0, double t0, double t1, double p0, double p1,
                       track_gate_fn fn, void *ctx)
{
    const double L = tr->p.part_length_mm;
    double h[TRACK_MAX_PARTS];
    for (unsigned g = 0; g < TRACK_GATES; g++) {
        if (!has_gate(tr, g)) {
            continue;
        }
        /* the gate's place on the track moves against the platform */
        double g0 = gate_pos(tr, g) - p0, g1 = gate_pos(tr, g) - p1;
        gate_event ev[GATE_EVENTS] = {{0}};
        unsigned ne = gate_events(tr, h0, n0, g0, g1, ev);
        for (unsigned k = 0; k < ne; k++) {
            double f = ev[k].f, t = t0 + f * (t1 - t0);
            if (ev[k].head && ev[k].forward) {
                first_crossing(tr, g, &tr->part[ev[k].part], t);
            }
            /* the gate's state just after this crossing: the places then,
             * the crossing boundary a hair past the gate in its direction */
            double gx = gate_pos(tr, g) - (p0 + f * (p1 - p0));
            for (unsigned i = 0; i < n0; i++) {
                h[i] = h0[i] + f * (tr->part[i].head - h0[i]);
            }
            double eps = 1e-12 * (fabs(gx) + 1);
            h[ev[k].part] = (ev[k].head ? gx : gx + L) + (ev[k].forward ? eps : -eps);
            gate_set(tr, g, covered_at(h, n0, L, gx), t, fn, ctx);
        }
        /* whatever the crossings said, the state at the end is this */
        gate_set(tr, g, covered(tr, g1), t1, fn, ctx);
    }
}

static void take_front(track *tr)
{
    memmove(&tr->part[0], &tr->part[1], (tr->n - 1) * sizeof tr->part[0]);
    tr->n--;
    tr->deliver_t[tr->delivered % TRACK_HIST] = tr->t;
    tr->delivered++;
}

/* A wait for a part ends (a part came, or the on phase ended at t). */
static void end_wait(track *tr, double t)
{
    if (tr->waiting) {
        tr->starved_s += t > tr->wait_since ? t - tr->wait_since : 0;
        tr->waiting = false;
    }
}

static void consumer_step(track *tr)
{
    const track_params *p = &tr->p;
    double cycle = p->on_s + p->off_s, period = 60.0 / p->rate_per_min;
    double start = floor(tr->t / cycle) * cycle;
    if (p->off_s > 0 && start > tr->phase_start) {
        /* a new on phase: the first take at its start */
        end_wait(tr, tr->phase_start + p->on_s);
        tr->phase_start = start;
        tr->next_take = start;
    }
    if (tr->t - start >= p->on_s) {
        end_wait(tr, start + p->on_s);
        return;
    }
    if (tr->t < tr->next_take) {
        return;
    }
    if (tr->n > 0 && tr->part[0].head >= p->length_mm - STAND_TOL_MM) {
        if (tr->waiting) {
            end_wait(tr, tr->t);
            tr->next_take = tr->t + period;
        } else {
            tr->next_take += period;
        }
        take_front(tr);
    } else if (!tr->waiting) {
        tr->waiting = true;
        tr->wait_since = tr->next_take;
        tr->starved++;
    }
}

/* The supply moves with the parts; a part reaching the entry goes on the
 * track if the last one's tail has cleared it, else it is lost. h0: the
 * step's start heads, a new part's its own (no gate crossing this step). */
static void supply_step(track *tr, double dx_mm, double *h0)
{
    tr->next_head += dx_mm;
    for (unsigned guard = 0; tr->next_head >= 0 && guard < 16; guard++) {
        if (supply_room(tr, tr->next_head) && tr->n < TRACK_MAX_PARTS) {
            double h = tr->next_head;
            if (tr->n > 0 && h > tail(tr, tr->n - 1)) {
                h = tail(tr, tr->n - 1);
            }
            tr->part[tr->n] = (track_part){.head = h, .id = tr->next_id, .t_gate2 = -1};
            h0[tr->n] = h;
            tr->n++;
            tr->supplied++;
        } else {
            tr->lost++;
        }
        tr->next_id++;
        tr->next_head -= tr->p.pitch_mm;
    }
}

void track_step(track *tr, double t1_s, double dx_mm, double platform_mm, track_gate_fn fn, void *ctx)
{
    const track_params *p = &tr->p;
    double t0 = tr->t, p0 = tr->platform_mm;
    double h0[TRACK_MAX_PARTS];
    unsigned n0 = tr->n;
    for (unsigned i = 0; i < n0; i++) {
        h0[i] = tr->part[i].head;
    }
    /* move, then the end and the queue hold them back; parts that touch
     * move as one (all move alike), so no rounding opens a gap between them */
    for (unsigned i = 0; i < tr->n; i++) {
        double h = tr->part[i].head + dx_mm;
        if (i == 0) {
            tr->part[i].head = h > p->length_mm ? p->length_mm : h;
            continue;
        }
        double limit = tail(tr, i - 1); /* the one ahead, moved */
        bool touched = h0[i] >= h0[i - 1] - p->part_length_mm - TOUCH_TOL_MM;
        tr->part[i].head = touched || h > limit ? limit : h;
    }
    supply_step(tr, dx_mm, h0);
    tr->t = t1_s;
    tr->platform_mm = platform_mm;
    gates_step(tr, h0, tr->n, t0, t1_s, p0, platform_mm, fn, ctx);
    unsigned q = mark_standing(tr);
    if (q > tr->queue_max) {
        tr->queue_max = q;
    }
    /* track full: the standing queue has reached the track-end gate (at
     * its place at rest: the platform's vibration is no event); it lasts
     * until a gap between parts passes the gate */
    int under = covering(tr, p->gate_mm);
    bool full = under >= 0 && tr->part[under].standing;
    if (full && !tr->full) {
        tr->full_events++;
    }
    tr->full = full || (tr->full && under >= 0);
    consumer_step(tr);
}

void track_get_figures(const track *tr, track_figures *f)
{
    memset(f, 0, sizeof *f);
    f->delivered = tr->delivered;
    f->lost = tr->lost;
    f->full_events = tr->full_events;
    f->starved = tr->starved;
    f->supplied = tr->supplied;
    f->queue_max = tr->queue_max;
    f->on_track = tr->n;
    f->starved_s = tr->starved_s + (tr->waiting ? tr->t - tr->wait_since : 0);
    for (unsigned i = 0; i < tr->n && tr->part[i].standing; i++) {
        f->queue++;
    }
    for (unsigned g = 0; g < TRACK_GATES; g++) {
        f->gate_edges[g] = tr->gate_edges[g];
    }
    double from = tr->t - WINDOW_S;
    uint64_t n = 0;
    for (uint64_t k = 0; k < tr->delivered && k < TRACK_HIST; k++) {
        if (tr->deliver_t[(tr->delivered - 1 - k) % TRACK_HIST] > from) {
            n++;
        }
    }
    double span = tr->t < WINDOW_S ? tr->t : WINDOW_S;
    f->parts_per_min = span > 0 ? (double)n * 60.0 / span : 0;
    double sum = 0;
    uint64_t m = 0;
    for (uint64_t k = 0; k < tr->n_speed && k < TRACK_HIST; k++) {
        unsigned s = (unsigned)((tr->n_speed - 1 - k) % TRACK_HIST);
        if (tr->speed_t[s] > from) {
            sum += tr->speed_v[s];
            m++;
        }
    }
    f->gate_speed_mm_s = m ? sum / (double)m : -1;
    f->gate_speed_parts = m;
}
