/* cmd_status.c - status (one node's Heartbeat, Status and StatusExt, as
 * text or JSON) and scan (every node's Heartbeat and serial, the ids
 * several nodes answer at: bus_scan.h). */
#include <stdio.h>

#include "host-sim/feederctl/bus_scan.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/recipe_client.h"
#include "host-sim/feederctl/request.h"
#include "host-sim/feederctl/wire_names.h"

/* The set bits of faults as a JSON list of names: the latching faults
 * (latching true) or the flags. */
static void fault_list(json_out *j, const char *key, uint16_t faults, bool latching)
{
    json_array(j, key);
    for (unsigned b = 0; b < 16; b++) {
        uint16_t bit = (uint16_t)(1u << b);
        if ((faults & bit) && ((bit & SUP_FAULT_LATCHING) != 0) == latching) {
            char name[40];
            json_str(j, NULL, name_all_flags(bit, name, sizeof name));
        }
    }
    json_end(j);
}

/* The flags as a JSON list: the Heartbeat's (not latching), then the
 * track control's: track-full (the Heartbeat's State bit 7) and, when
 * StatusExt said so, track-sensor-stuck. */
static void flag_list(json_out *j, const proto_heartbeat *hb, bool stuck)
{
    json_array(j, "flag_list");
    for (unsigned b = 0; b < 16; b++) {
        uint16_t bit = (uint16_t)(1u << b);
        if ((hb->faults & bit) && !(bit & SUP_FAULT_LATCHING)) {
            char name[40];
            json_str(j, NULL, name_all_flags(bit, name, sizeof name)); /* notices too (config-reset) */
        }
    }
    if (hb->track_full) {
        json_str(j, NULL, "track-full");
    }
    if (stuck) {
        json_str(j, NULL, "track-sensor-stuck");
    }
    json_end(j);
}

/* status --json: the keys a test compares with host-sim's JSON */
static void print_json(unsigned node, const node_status *ns)
{
    const proto_heartbeat *hb = &ns->hb;
    const proto_status *st = &ns->st;
    const proto_status_ext *ex = &ns->ex;
    char fb[160];
    json_out j;
    json_begin(&j, stdout);
    json_uint(&j, "node", node);
    json_str(&j, "state", name_state(hb->state));
    json_str(&j, "mode", wire_loop_mode(ns->have_ext ? ex->mode : PROTO_LOOP_OPEN));
    json_uint(&j, "faults", hb->faults);
    json_str(&j, "fault_names", name_faults(hb->faults, fb, sizeof fb));
    json_str(&j, "notice_names", name_notices(hb->faults, fb, sizeof fb));
    /* the part may be on another motion than the table's: the speed may not be its own */
    json_bool(&j, "multi_motion", (hb->faults & SUP_FLAG_MULTI_MOTION) != 0);
    fault_list(&j, "fault_list", hb->faults, true);
    flag_list(&j, hb, ns->have_ext && (ex->flags & PROTO_EXT_TRACK_STUCK));
    json_bool(&j, "track_full", hb->track_full != 0);
    if (hb->last_reject) {
        json_str(&j, "last_reject", name_reject(hb->last_reject));
    } else {
        json_null(&j, "last_reject");
    }
    json_fixed(&j, "voltage_v", 1, st->voltage_dV / 10.0);
    json_fixed(&j, "freq_hz", 2, st->freq_cHz / 100.0);
    json_fixed(&j, "amplitude_um", 2, st->amplitude_cum / 100.0);
    json_fixed(&j, "speed_mm_s", 2, st->speed_cmm_s / 100.0);
    if (ns->have_ext) {
        json_fixed(&j, "resonance_hz", 2, ex->resonance_cHz / 100.0);
        json_bool(&j, "resonance_tracked", ex->flags & PROTO_EXT_TRACKED_VALID);
        json_bool(&j, "saturated", ex->flags & PROTO_EXT_SATURATED);
        json_bool(&j, "guard_limited", ex->flags & PROTO_EXT_GUARD_LIMITED);
        json_bool(&j, "sensor_fallback", ex->flags & PROTO_EXT_SENSOR_FALLBACK);
        json_bool(&j, "model_disagrees", ex->flags & PROTO_EXT_MODEL_DISAGREES);
        json_bool(&j, "plant_changed", ex->flags & PROTO_EXT_PLANT_CHANGED);
        json_bool(&j, "track_sensor_stuck", ex->flags & PROTO_EXT_TRACK_STUCK);
        json_fixed(&j, "setpoint", 2, ex->setpoint / 100.0);
        if (ex->meas_amplitude_cum == PROTO_MEAS_AMP_NONE) {
            json_null(&j, "measured_amplitude_um"); /* not available */
        } else {
            json_fixed(&j, "measured_amplitude_um", 2, ex->meas_amplitude_cum / 100.0);
        }
    } else {
        json_null(&j, "resonance_hz");
        json_null(&j, "saturated");
        json_null(&j, "track_sensor_stuck");
    }
    /* the gates and the feed rate (null: the node sends no FeedRateStatus) */
    if (ns->have_fr) {
        const proto_feed_rate *fr = &ns->fr;
        json_fixed(&j, "parts_per_min", 2, fr->per_min_c / 100.0);
        if (fr->speed_cmm_s < 0) {
            json_null(&j, "gate_speed_mm_s");
        } else {
            json_fixed(&j, "gate_speed_mm_s", 2, fr->speed_cmm_s / 100.0);
        }
        json_fixed(&j, "gate_correction", 4, fr->corr_e4 / 10000.0);
        json_bool(&j, "feed_rate_active", fr->flags & PROTO_FR_ACTIVE);
        json_bool(&j, "feed_rate_saturated", fr->flags & PROTO_FR_SATURATED);
        json_bool(&j, "gate_branch", fr->flags & PROTO_FR_BRANCH);
    } else {
        json_null(&j, "parts_per_min");
        json_null(&j, "gate_speed_mm_s");
    }
    json_end(&j);
}

/* the closed loop and, when the node reports them, the gates and the feed
 * rate, each on a line of its own (the first line keeps its format for
 * scripts) */
static void print_loop_line(unsigned node, const node_status *ns)
{
    if (ns->have_ext) {
        const proto_status_ext *ex = &ns->ex;
        char meas[32];
        if (ex->meas_amplitude_cum == PROTO_MEAS_AMP_NONE) {
            snprintf(meas, sizeof meas, "n/a");
        } else {
            snprintf(meas, sizeof meas, "%.2f um", ex->meas_amplitude_cum / 100.0);
        }
        printf("node %u: loop %s, setpoint %.2f, measured amplitude %s, resonance %.2f Hz%s%s%s%s%s%s\n", node,
               wire_loop_mode(ex->mode), ex->setpoint / 100.0, meas, ex->resonance_cHz / 100.0,
               (ex->flags & PROTO_EXT_TRACKED_VALID) ? " (tracked)" : " (coefficient set)",
               (ex->flags & PROTO_EXT_SATURATED) ? ", saturated" : "",
               (ex->flags & PROTO_EXT_GUARD_LIMITED) ? ", guard-limited" : "",
               (ex->flags & PROTO_EXT_SENSOR_FALLBACK) ? ", sensor fallback" : "",
               (ex->flags & PROTO_EXT_MODEL_DISAGREES) ? ", model disagrees" : "",
               (ex->flags & PROTO_EXT_PLANT_CHANGED) ? ", plant changed (commission again)" : "");
    }
    /* the gates and the feed rate, when the node reports them */
    if (ns->have_fr) {
        const proto_feed_rate *fr = &ns->fr;
        char gs[32] = "none";
        if (fr->speed_cmm_s >= 0) {
            snprintf(gs, sizeof gs, "%.2f mm/s", fr->speed_cmm_s / 100.0);
        }
        printf("node %u: gates %.2f parts/min, gate speed %s, correction %.4f%s%s%s\n", node, fr->per_min_c / 100.0, gs,
               fr->corr_e4 / 10000.0, (fr->flags & PROTO_FR_ACTIVE) ? ", feed rate running" : "",
               (fr->flags & PROTO_FR_SATURATED) ? ", saturated" : "",
               (fr->flags & PROTO_FR_BRANCH) ? ", on the gates' branch (another motion than the model's)" : "");
    }
}

int status_run(session *s, fc_call *c)
{
    node_status ns;
    int rc = req_status(s, &ns);
    if (rc) {
        return rc;
    }
    if (opt_given(c->opt, OPT_JSON)) {
        print_json(s->node, &ns);
        return 0;
    }
    char line[OUT_STATUS_LINE_MAX];
    out_status_line(line, sizeof line, &ns.hb, &ns.st);
    printf("node %u: %s\n", s->node, line);
    print_loop_line(s->node, &ns);
    /* the track control, when it acts, on a line of its own */
    bool stuck = ns.have_ext && (ns.ex.flags & PROTO_EXT_TRACK_STUCK);
    if (ns.hb.track_full || stuck) {
        printf("node %u: track full (the feeder held until the track is free)%s\n", s->node,
               stuck ? ", track-sensor-stuck: a track sensor blocked for track_stuck_ms" : "");
    }
    return 0;
}

/* scan's details of one node: its version and board (DeviceInfo), the
 * recipe it has selected (-1 none). 0 or the exit status. */
static int scan_details(session *s, unsigned node, char *ver, char *board, int *recipe)
{
    unsigned keep = s->node;
    s->node = node;
    proto_msg p[4];
    int rc = 0;
    static const unsigned PAGES[4] = {PROTO_INFO_VERSION_A, PROTO_INFO_VERSION_B, PROTO_INFO_BOARD_A,
                                      PROTO_INFO_BOARD_B};
    for (unsigned i = 0; i < 4 && !rc; i++) {
        rc = req_page(s, PROTO_INFO_REQUEST, PAGES[i], "scan: info", &p[i]);
    }
    *recipe = -1;
    if (!rc) {
        out_info_text(&p[0].u.info, &p[1].u.info, ver);
        out_info_text(&p[2].u.info, &p[3].u.info, board);
        for (unsigned slot = 0; slot < PROTO_RECIPE_SLOTS && !rc; slot++) {
            fc_recipe r;
            rc = rc_read(s, slot, &r);
            if (!rc && r.selected) {
                *recipe = (int)slot;
            }
        }
    }
    s->node = keep;
    return rc;
}

/* A unique id's line (no round trip beyond the scan's), or its object in
 * j with its firmware, board and selected recipe. */
static void scan_print(session *s, unsigned n, const bus_node *bn, json_out *j)
{
    char serial[BUS_SERIAL_TEXT] = "?";
    if (bn->serials == 1) {
        bus_serial_text(bn->serial[0], serial);
    }
    const proto_heartbeat *hb = &bn->hb;
    if (!j) {
        char fb[160], nb[64];
        bool notices = (hb->faults & SUP_NOTICE_MASK) != 0;
        printf("node %u: %s, faults %s%s%s, serial %s\n", n, name_state(hb->state),
               name_faults(hb->faults, fb, sizeof fb), notices ? ", notices " : "",
               notices ? name_notices(hb->faults, nb, sizeof nb) : "", serial);
        return;
    }
    char ver[OUT_TEXT_MAX] = "?", board[OUT_TEXT_MAX] = "?";
    int recipe = -1;
    bool details = scan_details(s, n, ver, board, &recipe) == 0;
    json_object(j, NULL);
    json_uint(j, "id", n);
    json_str(j, "serial", bn->serials == 1 ? serial : NULL);
    json_bool(j, "duplicate", false);
    json_str(j, "state", name_state(hb->state));
    fault_list(j, "fault_list", hb->faults, true);
    flag_list(j, hb, false);
    json_bool(j, "track_full", hb->track_full != 0);
    json_str(j, "board", details ? board : NULL);
    json_str(j, "version", details ? ver : NULL);
    if (recipe >= 0) {
        json_uint(j, "recipe", (unsigned)recipe);
    } else {
        json_null(j, "recipe");
    }
    json_end(j);
}

/* Several nodes at one id: their answers can not be told apart, only
 * their serials; one entry per serial, what is not known null. */
static void scan_print_duplicate(unsigned n, const bus_node *bn, json_out *j)
{
    unsigned kept = bus_kept(bn);
    if (!j) {
        printf("node %u: duplicate id: %u nodes answer, serials", n, bn->serials);
        for (unsigned i = 0; i < kept; i++) {
            char serial[BUS_SERIAL_TEXT];
            bus_serial_text(bn->serial[i], serial);
            printf("%s %s", i ? "," : "", serial);
        }
        printf("; give each its own id: set-node --serial S --node N\n");
        return;
    }
    for (unsigned i = 0; i < kept; i++) {
        char serial[BUS_SERIAL_TEXT];
        bus_serial_text(bn->serial[i], serial);
        json_object(j, NULL);
        json_uint(j, "id", n);
        json_str(j, "serial", serial);
        json_bool(j, "duplicate", true);
        json_null(j, "state");
        json_null(j, "board");
        json_null(j, "version");
        json_null(j, "recipe");
        json_end(j);
    }
}

int scan_run(session *s, fc_call *c)
{
    static bus_view v;
    int rc = bus_scan(s, &v);
    if (rc) {
        return rc;
    }
    int count = 0;
    bool json = opt_given(c->opt, OPT_JSON);
    json_out j;
    if (json) {
        json_begin(&j, stdout);
        json_array(&j, "nodes");
    }
    for (unsigned n = PROTO_NODE_MIN; n <= PROTO_NODE_MAX; n++) {
        if (v.id[n].seen) {
            if (bus_duplicate(&v.id[n])) {
                scan_print_duplicate(n, &v.id[n], json ? &j : NULL);
            } else {
                scan_print(s, n, &v.id[n], json ? &j : NULL);
            }
            count++;
        }
    }
    if (json) {
        json_end(&j);
        json_array(&j, "duplicate_ids");
        for (unsigned n = PROTO_NODE_MIN; n <= PROTO_NODE_MAX; n++) {
            if (bus_duplicate(&v.id[n])) {
                json_uint(&j, NULL, n);
            }
        }
        json_end(&j);
        json_end(&j);
    }
    if (!count) {
        return fc_fail(EXIT_NO_ANSWER, "scan: no node answered within %d ms", s->timeout_ms);
    }
    return 0;
}
