/* bench_protocol (make bench): the CAN protocol's figures.
 *
 * 1. Command-to-applied latency, in ticks, on the simulated board (the
 *    firmware as host-sim runs it: app_poll every 8 ticks, 40 kHz): a
 *    SetDrive (150 <-> 200 V at 250 Hz, running) is put into the CAN
 *    controller's receive queue at a random tick; measured from there to
 *    the drive's target changing (and the CommandAck queued), to the
 *    ramp's first step, to the first Status that reports the ramp, and to
 *    the first Status at the new setpoint. 200 commands.
 * 2. The bus load of one node at the default periods: the frames actually
 *    sent over 10 s of simulated time, their bits on the wire with their
 *    real stuff bits (computed from each frame's bit stream, CRC
 *    included), and the worst case (every stuffable bit stuffed); how many
 *    nodes fit on a 500 kbit/s bus.
 * Printed, never asserted. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/proto/protocol.h"
#include "host-sim/can/can_bits.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

enum { POLL = 8, TRIALS = 200 };
static const double BUS_BPS = 500000.0;

static void inject(const proto_msg *m)
{
    hal_can_frame f;
    if (proto_encode(m, &f) || !sim_can_inject(&f)) {
        fprintf(stderr, "bench_protocol: cannot inject %s\n", proto_cmd_name(m->cmd));
        exit(1);
    }
}

static proto_msg set_drive(uint16_t v, uint16_t f)
{
    proto_msg m = {.cmd = PROTO_SET_DRIVE, .node = 1};
    m.u.set_drive = (proto_set_drive){v, f, 0};
    return m;
}

typedef struct {
    double min, max, sum;
    int n;
} stat;

static void add(stat *s, double v)
{
    if (!s->n || v < s->min) {
        s->min = v;
    }
    if (!s->n || v > s->max) {
        s->max = v;
    }
    s->sum += v;
    s->n++;
}

static void print_stat(const char *what, const stat *s, uint32_t hz)
{
    double mean = s->sum / s->n;
    printf("  %-44s min %6.0f  mean %8.1f  max %6.0f ticks  (mean %8.1f us)\n", what, s->min, mean, s->max,
           mean * 1e6 / hz);
}

/* ---- classic CAN frame bits: host-sim/can/can_bits.h (shared with the
 * CAN bridge, which paces frames by the same count) ---- */
static int nominal_bits(int dlc)
{
    return can_bits_nominal(dlc);
}
static int worst_bits(int dlc)
{
    return can_bits_worst(dlc);
}

int main(void)
{
    sim_options o;
    sim_default_options(&o);
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "bench_protocol: %s\n", err);
        return 1;
    }
    const uint32_t hz = control()->c->tick_hz;

    /* ---- 2 first: the load of an idle-then-running node, 10 s ---- */
    struct {
        int n;
        double bits, worst;
    } load[32];
    memset(load, 0, sizeof load);
    proto_msg sd = set_drive(1500, 25000), en = {.cmd = PROTO_ENABLE, .node = 1};
    en.u.enable.run = PROTO_RUN_START;
    inject(&sd);
    inject(&en);
    sim_run(hz / 2); /* start-up and ramp; then a window of whole periods */
    hal_can_frame f;
    while (sim_can_collect(&f)) {
    }
    const double window = 10.0;
    for (uint64_t k = 0; k < (uint64_t)(window * hz); k += POLL) {
        sim_run(POLL);
        if (k % (hz / 2) == 0) { /* the host's keep-alive, twice a second */
            proto_msg ka = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = 1};
            inject(&ka);
        }
        while (sim_can_collect(&f)) {
            unsigned c = proto_id_cmd(f.id);
            load[c].n++;
            load[c].bits += can_frame_bits(&f); /* stuffed, + delimiters, ACK, EOF, IFS */
            load[c].worst += worst_bits(f.len);
        }
    }
    printf(
        "CAN protocol: bus load of one node running, %.0f s simulated, default periods (Heartbeat %d ms, Status %d ms)\n",
        window, (int)cfg_get(CFG_HEARTBEAT_MS), (int)cfg_get(CFG_STATUS_MS));
    printf("  frame sizes: classic CAN, 11-bit id, data frame = 47 + 8 n bits unstuffed; stuffing of SOF..CRC\n"
           "  (34 + 8 n bits) adds 0..floor((33 + 8 n) / 4); real: counted in each frame's bit stream\n");
    double per_s = 0, per_s_worst = 0;
    for (unsigned c = 0; c < 32; c++) {
        if (!load[c].n) {
            continue;
        }
        double rate = load[c].n / window;
        printf("  %-14s dlc %d  %6.1f frames/s  %5.1f bits/frame real (%d nominal, %d worst)  %7.0f bit/s real, "
               "%7.0f worst\n",
               proto_cmd_name(c), proto_dlc(c), rate, load[c].bits / load[c].n, nominal_bits(proto_dlc(c)),
               worst_bits(proto_dlc(c)), load[c].bits / window, load[c].worst / window);
        per_s += load[c].bits / window;
        per_s_worst += load[c].worst / window;
    }
    /* the host's side: a keep-alive (HeartbeatRequest, dlc 1) at twice the
     * rate the default 1 s timeout needs */
    double host_worst = 2.0 * worst_bits(proto_dlc(PROTO_HEARTBEAT_REQUEST));
    printf("  one node: %.0f bit/s real (%.2f %% of 500 kbit/s), %.0f bit/s worst case (%.2f %%)\n", per_s,
           100 * per_s / BUS_BPS, per_s_worst, 100 * per_s_worst / BUS_BPS);
    printf("  with its host keep-alive (HeartbeatRequest, 2/s): %.0f bit/s worst case (%.2f %%)\n",
           per_s_worst + host_worst, 100 * (per_s_worst + host_worst) / BUS_BPS);
    double node_w = per_s_worst + host_worst;
    printf("  nodes that fit on 500 kbit/s, worst case: %d at 100 %% load, %d at 70 %%, %d at 50 %% "
           "(the identifiers allow 63)\n",
           (int)floor(BUS_BPS / node_w), (int)floor(0.7 * BUS_BPS / node_w), (int)floor(0.5 * BUS_BPS / node_w));

    /* ---- 1. latency ---- */
    stat s_target = {0}, s_ramp = {0}, s_status = {0}, s_final = {0};
    srand(7);
    uint16_t v_now = 1500;
    for (int t = 0; t < TRIALS; t++) {
        sim_run((uint64_t)(hz / 10 + (unsigned)rand() % 4000)); /* settled, at a random phase */
        while (sim_can_collect(&f)) {
        }
        uint16_t v_new = v_now == 1500 ? 2000 : 1500;
        int32_t amp_new = (int32_t)(v_new * 100u) << DRIVE_AMP_SHIFT;
        int32_t amp0 = control()->drive.amp;
        proto_msg m = set_drive(v_new, 25000);
        inject(&m);
        int64_t t_target = -1, t_ramp = -1, t_status = -1, t_final = -1;
        for (uint64_t i = 1; i <= (uint64_t)hz / 5 && t_final < 0; i++) {
            sim_run(1);
            const drive_state *d = &control()->drive;
            if (t_target < 0 && d->amp_target == amp_new) {
                t_target = (int64_t)i;
                int acked = 0;
                while (sim_can_collect(&f)) {
                    proto_msg a;
                    if (proto_decode(&f, &a) != FW_OK) {
                        continue;
                    }
                    if (a.cmd == PROTO_COMMAND_ACK) {
                        acked = 1;
                    } else if (a.cmd == PROTO_STATUS && t_status < 0 && a.u.status.voltage_dV != v_now) {
                        t_status = (int64_t)i;
                    }
                }
                if (!acked) {
                    fprintf(stderr, "bench_protocol: no CommandAck with the target change\n");
                    return 1;
                }
                continue;
            }
            if (t_target >= 0 && t_ramp < 0 && d->amp != amp0) {
                t_ramp = (int64_t)i;
            }
            while (sim_can_collect(&f)) {
                proto_msg a;
                if (proto_decode(&f, &a) != FW_OK || a.cmd != PROTO_STATUS) {
                    continue;
                }
                if (t_status < 0 && a.u.status.voltage_dV != v_now) {
                    t_status = (int64_t)i;
                }
                if (a.u.status.voltage_dV == v_new) {
                    t_final = (int64_t)i;
                }
            }
        }
        if (t_target < 0 || t_ramp < 0 || t_status < 0 || t_final < 0) {
            fprintf(stderr, "bench_protocol: trial %d incomplete\n", t);
            return 1;
        }
        add(&s_target, (double)t_target);
        add(&s_ramp, (double)t_ramp);
        add(&s_status, (double)t_status);
        add(&s_final, (double)t_final);
        v_now = v_new;
    }
    printf("CAN protocol: SetDrive to applied, %d commands (150 <-> 200 V at 250 Hz, running; %u Hz tick, "
           "background every %d ticks; counted from the frame entering the receive queue)\n",
           TRIALS, hz, POLL);
    print_stat("target changed, CommandAck queued", &s_target, hz);
    print_stat("ramp's first step (drive amplitude moves)", &s_ramp, hz);
    print_stat("first Status reporting the ramp", &s_status, hz);
    print_stat("first Status at the new setpoint (50 V ramp)", &s_final, hz);
    return 0;
}
