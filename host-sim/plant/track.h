/* track.h - host-sim's track: the parts on the feeder's track, the supply
 * at its entry, the queue at its end, the consumer that takes them, and
 * the light gates that see them (--track FILE.ini).
 *
 * Coordinates in mm along the track from its entry; a part's head is its
 * downstream end. At t = 0 the track holds parts at pitch_mm spacing, the
 * first with its head at the end (length_mm), the last fully on the track;
 * the supply behind the entry brings more at the same spacing. Every part
 * moves with the simulated part's true motion relative to the track (the
 * plant's part model, period by period: its stick, flight and slip, so a
 * drive that stops stops them), unless blocked: the first by the track's
 * end, each other by the tail of the one ahead (they queue, touching). A
 * supply part whose head reaches the entry while the last part's tail has
 * not cleared it finds the track full and is lost (pushed off).
 *
 * The consumer takes the part at the end (its head at the end) every
 * 60 / rate_per_min s while on (on_s of every on_s + off_s s, from t = 0,
 * the first take at the start of each on phase); a take due with no part
 * there waits for one (starved: counted, with the time waited).
 *
 * The gates are fixed to the machine, not to the vibrating track: a gate
 * at gate_mm is blocked while a part covers gate_mm - p(t), p the
 * platform's horizontal displacement, so a part crossing it slowly
 * chatters as the real one would. Each change of a gate is reported with
 * its time, interpolated within the period (track_step's callback).
 *
 * Truth figures (track_get_figures): parts delivered (taken), lost,
 * the longest queue (parts standing touching from the end), track-full
 * events (that queue reached the track-end gate's place, the platform at
 * rest; the event lasts until a gap between parts passes it), the consumer's starved
 * takes and time, parts per minute delivered over the last 30 s, and the
 * gate speed: (gate_mm - gate2_mm) over the time between the leading
 * edges of the same part at gate2 and gate (first crossings), the mean
 * over the parts whose gate edge is in the last 30 s and that never
 * stood in the queue between the two.
 *
 * The file (model/ini.h format; every key with its unit, each required
 * but gate2_mm; an unknown, repeated, missing or invalid key is refused
 * with file, line and key):
 *
 *   [track]
 *   length_mm = 200       ; entry to end, > 0
 *   pitch_mm = 12         ; the supply's spacing, head to head, >= part_length_mm
 *   part_length_mm = 6    ; > 0, <= length_mm
 *   gate_mm = 195         ; the track-end gate, from the entry, in (0, length_mm)
 *   gate2_mm = 135        ; optional: a second gate upstream, in (0, gate_mm)
 *   [consumer]
 *   rate_per_min = 20     ; > 0
 *   on_s = 5              ; > 0
 *   off_s = 5             ; >= 0
 *
 * Host only; no global state (a track is a value). */
#ifndef SIM_TRACK_H
#define SIM_TRACK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    double length_mm, pitch_mm, part_length_mm;
    double gate_mm, gate2_mm; /* gate2_mm < 0: no second gate */
    double rate_per_min, on_s, off_s;
} track_params;

/* Loads FILE. 0, or -1 with "FILE:LINE: [section] key: reason" in err. */
int track_params_load(const char *path, track_params *p, char *err, size_t errlen);

/* Checks a set (the file's rules). NULL, or the reason naming the key. */
const char *track_params_check(const track_params *p);

enum {
    TRACK_MAX_PARTS = 2048, /* on the track at once */
    TRACK_HIST = 4096,      /* deliveries and gate speeds kept (for the 30 s figures) */
    TRACK_GATES = 2,
};

typedef struct {
    double head;    /* mm from the entry */
    uint32_t id;    /* in supply order */
    bool standing;  /* in the queue at the end (touching back to the end) */
    bool stood;     /* has stood in the queue since it passed gate2 */
    double t_gate2; /* its first leading edge at gate2 (s), < 0 none yet */
    bool seen_gate; /* its first leading edge at the track-end gate is recorded */
} track_part;

typedef struct {
    track_params p;
    double t;                         /* s */
    double platform_mm;               /* the platform's horizontal displacement now */
    track_part part[TRACK_MAX_PARTS]; /* part[0] the most downstream */
    unsigned n;
    double next_head; /* the supply's next part's head (mm; < 0 until it enters) */
    uint32_t next_id;
    bool gate[TRACK_GATES]; /* blocked now */
    /* the consumer */
    double phase_start; /* s: the present on phase's start */
    double next_take;   /* s: the next take due (in the present on phase) */
    bool waiting;       /* a take is due and no part is there */
    double wait_since;
    bool full; /* a track-full event is on */
    /* figures */
    uint64_t delivered, lost, full_events, starved, supplied;
    unsigned queue_max;
    double starved_s;
    double deliver_t[TRACK_HIST]; /* the times of the last deliveries */
    double speed_t[TRACK_HIST], speed_v[TRACK_HIST];
    uint64_t n_speed;
    uint64_t gate_edges[TRACK_GATES]; /* changes of each gate (chatter included) */
} track;

/* A gate's change: gate 0 is the track-end gate (gate_mm), 1 gate2_mm;
 * t_s the time within the step it happened at. */
typedef void (*track_gate_fn)(void *ctx, unsigned gate, bool blocked, double t_s);

/* The state at t = 0 (platform at 0); reports nothing. The gates' levels
 * then: track_gate_blocked. */
void track_init(track *tr, const track_params *p);

/* One step to t1_s: the parts moved dx_mm relative to the track (any
 * sign; spread evenly over the step), the platform's displacement at t1
 * is platform_mm. The gates' changes go to fn (may be NULL) in time
 * order. */
void track_step(track *tr, double t1_s, double dx_mm, double platform_mm, track_gate_fn fn, void *ctx);

bool track_gate_blocked(const track *tr, unsigned gate);

typedef struct {
    uint64_t delivered, lost, full_events, starved, supplied;
    unsigned queue_max, queue, on_track;
    double starved_s;
    double parts_per_min;   /* delivered over the last 30 s (or the run, if shorter) */
    double gate_speed_mm_s; /* < 0: no second gate, or no part measured */
    uint64_t gate_speed_parts;
    uint64_t gate_edges[TRACK_GATES];
} track_figures;

void track_get_figures(const track *tr, track_figures *f);

#endif
