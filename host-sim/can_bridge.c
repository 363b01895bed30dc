/* can_bridge.c - see can_bridge.h. */
#include "host-sim/can_bridge.h"

#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "firmware/tick/control.h"
#include "firmware/app/protocol.h"
#include "firmware/proto/protocol.h"
#include "firmware/app/supervisor.h"
#include "host-sim/can/can_bits.h"
#include "host-sim/can/can_port.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
    uint64_t rx, tx, rx_dropped, tx_dropped, slips;
    uint64_t host_overruns;          /* host frames dropped: the bridge's host queue was full */
    uint64_t bus_frames;             /* frames carried by the simulated bus */
    uint64_t bus_bits;               /* their bits on the wire */
    uint64_t peak_frames, peak_bits; /* the most in one window of BRIDGE_WINDOW_NS */
} bridge_counts;

/* ---- the simulated bus (SLCAN transports) ----
 *
 * Two transmitters share it: the host's adapter (a FIFO of BRIDGE_HOST_QUEUE
 * frames, in the order the host sent them, as an SLCAN adapter keeps them)
 * and the node's controller (the firmware's transmit queue, g_hw.tx, in
 * order). When the bus is free the two heads arbitrate: the lower
 * identifier wins (the host's commands, 0x020.., beat the node's own
 * frames, 0x030..), and the bus is busy for can_frame_bits() bit times at
 * the controller's bit rate; the frame reaches the other side when its last
 * bit has passed, in feeder time.
 *
 * The bound: a host frame arriving at a full host queue takes the place of
 * the newest queued frame with the highest identifier if its own is lower
 * (so a Stop is never lost in a flood), else it is dropped; either way one
 * frame is lost and counted (host_overruns), as an adapter's buffer
 * overruns. 32 frames: a Stop then waits behind at most 31 (at most
 * 31 x 135 bits, 8.4 ms at 500 kbit/s) and the frame on the bus, so a host
 * flood can not hold it past 10 ms. A frame reaching a full receive queue
 * in the simulated controller is lost and counted there (hal_can_status
 * rx_overflow), as a controller's receive overrun. */
enum { BRIDGE_HOST_QUEUE = 32 };
#define BRIDGE_WINDOW_NS 100000000ull /* 100 ms: the peak-rate window */
/* frames taken from the port per step of the bridge (0.25 ms): 4 M/s, far
 * above any bus, and a bound on the step's work */
enum { BRIDGE_READ_PER_STEP = 1024 };
/* the longest sleep ahead of the clock (see can_bridge_run) */
enum { BRIDGE_SLEEP_MS = 5 };

typedef struct {
    hal_can_frame f;
    uint64_t queued_ns; /* feeder time it entered the queue */
} host_frame;

typedef struct {
    int paced;        /* 1: the bridge is the bus (SLCAN); 0: socketcan's interface is */
    uint32_t bitrate; /* bit/s */
    host_frame hq[BRIDGE_HOST_QUEUE];
    unsigned hn;
    uint64_t free_ns; /* feeder time from which the bus is free */
    int busy, wire_from_host;
    hal_can_frame wire; /* the frame on the bus */
    uint64_t wire_end_ns, wire_queued_ns;
    uint64_t node_ready_ns[SIM_CAN_QUEUE]; /* when each g_hw.tx frame was first seen (by index) */
    unsigned node_seen;                    /* g_hw.tx's first node_seen frames are stamped */
    uint64_t win_start_ns, win_frames, win_bits;
    FILE *log; /* can_bridge_run's log, or NULL */
    unsigned last_state;
    hal_can_filter filters[HAL_CAN_MAX_FILTERS]; /* the port's, as the controller's were */
    unsigned nfilters;
} bus_model;

/* The arbitration field as a number: lower wins. Standard: 11-bit id, RTR,
 * IDE = 0; extended: base id, SRR = 1, IDE = 1, 18-bit id, RTR. */
static uint64_t arb_key(const hal_can_frame *f)
{
    uint64_t rtr = (f->flags & HAL_CAN_FLAG_RTR) ? 1u : 0u;
    if (f->flags & HAL_CAN_FLAG_EXT) {
        return (uint64_t)(f->id >> 18 & 0x7FFu) << 21 | 1u << 20 | 1u << 19 | (uint64_t)(f->id & 0x3FFFFu) << 1 | rtr;
    }
    return (uint64_t)(f->id & 0x7FFu) << 21 | rtr << 20;
}

static void log_frame(bus_model *b, uint64_t t_ns, const char *dir, const hal_can_frame *f, const char *note)
{
    if (!b->log) {
        return;
    }
    fprintf(b->log, "%.6f %s %0*X#", (double)t_ns * 1e-9, dir, (f->flags & HAL_CAN_FLAG_EXT) ? 8 : 3, (unsigned)f->id);
    if (f->flags & HAL_CAN_FLAG_RTR) {
        fprintf(b->log, "R%u", f->len);
    } else {
        for (unsigned i = 0; i < f->len && i < 8; i++) {
            fprintf(b->log, "%02X", f->data[i]);
        }
    }
    fprintf(b->log, "%s\n", note);
}

static void host_remove(bus_model *b, unsigned i)
{
    memmove(&b->hq[i], &b->hq[i + 1], (b->hn - i - 1) * sizeof b->hq[0]);
    b->hn--;
}

static void host_enqueue(bus_model *b, const hal_can_frame *f, uint64_t now_ns, bridge_counts *c)
{
    host_frame h = {.f = *f, .queued_ns = now_ns};
    if (b->hn == BRIDGE_HOST_QUEUE) {
        c->host_overruns++;
        unsigned w = 0; /* the newest of the highest identifier */
        for (unsigned i = 1; i < b->hn; i++) {
            if (arb_key(&b->hq[i].f) >= arb_key(&b->hq[w].f)) {
                w = i;
            }
        }
        if (arb_key(f) >= arb_key(&b->hq[w].f)) {
            log_frame(b, now_ns, "drop", f, " (host queue full)");
            return;
        }
        log_frame(b, now_ns, "drop", &b->hq[w].f, " (host queue full: displaced)");
        host_remove(b, w);
    }
    b->hq[b->hn++] = h;
}

/* Delivers the frame on the bus to its receiver. */
static void deliver(bus_model *b, can_port *p, bridge_counts *c)
{
    c->bus_frames++;
    unsigned bits = can_frame_bits(&b->wire);
    c->bus_bits += bits;
    if (b->wire_end_ns - b->win_start_ns > BRIDGE_WINDOW_NS) {
        /* a new window, from this frame's first bit */
        b->win_start_ns = b->wire_end_ns - ((uint64_t)bits * 1000000000ull + b->bitrate - 1) / b->bitrate;
        b->win_frames = b->win_bits = 0;
    }
    b->win_frames++;
    b->win_bits += bits;
    if (b->win_frames > c->peak_frames) {
        c->peak_frames = b->win_frames;
    }
    if (b->win_bits > c->peak_bits) {
        c->peak_bits = b->win_bits;
    }
    if (b->wire_from_host) {
        int ok = sim_can_inject(&b->wire);
        if (ok) {
            c->rx++;
        } else {
            c->rx_dropped++;
        }
        if (b->log) {
            char note[64];
            snprintf(note, sizeof note, " q=%.6f%s", (double)b->wire_queued_ns * 1e-9,
                     ok ? "" : " (refused by the controller)");
            log_frame(b, b->wire_end_ns, "h>n", &b->wire, note);
        }
    } else {
        /* no host (SLCAN: none connected or channel closed): the frame is
         * lost, as on a bus where nobody listens */
        if (can_port_send(p, &b->wire) == 0) {
            c->tx++;
        } else {
            c->tx_dropped++;
        }
        log_frame(b, b->wire_end_ns, "n>h", &b->wire, "");
    }
}

/* Runs the bus up to feeder time now_ns: delivers the frames whose last bit
 * has passed, and starts the next while the bus is free: at the later of
 * the bus freeing and the first pending frame being ready, the frames
 * ready by then arbitrate (the lowest key wins). Host frames are ready when
 * queued, the node's when the bridge first saw them in g_hw.tx (at a step
 * of the bridge: up to 0.25 ms late, never early). */
static void bus_advance(bus_model *b, can_port *p, uint64_t now_ns, bridge_counts *c)
{
    /* stamp the node's new frames */
    for (; b->node_seen < g_hw.tx.count; b->node_seen++) {
        b->node_ready_ns[(g_hw.tx.head + b->node_seen) % SIM_CAN_QUEUE] = now_ns;
    }
    for (;;) {
        if (b->busy) {
            if (b->wire_end_ns > now_ns) {
                return;
            }
            deliver(b, p, c);
            b->busy = 0;
            b->free_ns = b->wire_end_ns;
        }
        const int node_has = g_hw.tx.count > 0;
        if (!b->hn && !node_has) {
            return;
        }
        uint64_t first = b->hn ? b->hq[0].queued_ns : UINT64_MAX;
        if (node_has && b->node_ready_ns[g_hw.tx.head] < first) {
            first = b->node_ready_ns[g_hw.tx.head];
        }
        uint64_t start = b->free_ns > first ? b->free_ns : first;
        const hal_can_frame *hf = b->hn && b->hq[0].queued_ns <= start ? &b->hq[0].f : NULL;
        const hal_can_frame *nf = node_has && b->node_ready_ns[g_hw.tx.head] <= start ? &g_hw.tx.q[g_hw.tx.head] : NULL;
        if (hf && (!nf || arb_key(hf) <= arb_key(nf))) {
            b->wire = *hf;
            b->wire_queued_ns = b->hq[0].queued_ns;
            b->wire_from_host = 1;
            host_remove(b, 0);
        } else {
            (void)sim_can_collect(&b->wire);
            b->node_seen--;
            b->wire_from_host = 0;
        }
        b->wire_end_ns = start + ((uint64_t)can_frame_bits(&b->wire) * 1000000000ull + b->bitrate - 1) / b->bitrate;
        b->busy = 1;
    }
}

/* The supervisor's state changes, into the log (at the bridge's steps). */
static void log_state(bus_model *b, uint64_t now_ns)
{
    if (!b->log) {
        return;
    }
    sup_status st;
    sup_get_status(&st);
    if (st.state != b->last_state) {
        fprintf(b->log, "# %.6f state %s\n", (double)now_ns * 1e-9, name_state(st.state));
        b->last_state = st.state;
    }
}

/* Port -> the bus (paced) or straight to the controller's receive queue
 * (socketcan: only as much as it has room for, the rest waits in the
 * port's buffer); then the bus, or the transmit queue -> port. *input: the
 * port may hold frames (its fd was readable, or it was not drained): read
 * it, and clear it once the port has none left. Returns -1 if the port
 * failed. */
static int pump(bus_model *b, can_port *p, uint64_t now_ns, bridge_counts *c, int *input)
{
    hal_can_frame f;
    /* the controller restarted with other filters (a node renumbered by
     * NodeAssign, a reset with another stored id): the port follows */
    if (b->nfilters != g_hw.can_nfilters || memcmp(b->filters, g_hw.can_filters, sizeof b->filters) != 0) {
        if (can_port_set_filters(p, g_hw.can_filters, g_hw.can_nfilters) != 0) {
            return -1;
        }
        memcpy(b->filters, g_hw.can_filters, sizeof b->filters);
        b->nfilters = g_hw.can_nfilters;
    }
    /* bounded, so a host sending faster than it is parsed can not stall
     * the simulation (the rest waits in the port) */
    for (unsigned n = 0; *input && n < BRIDGE_READ_PER_STEP && (b->paced || g_hw.rx.count < SIM_CAN_QUEUE); n++) {
        int r = can_port_recv(p, &f, 0);
        if (r < 0) {
            return -1;
        }
        if (r == 0) {
            *input = 0; /* drained: nothing more until the fd is readable */
            break;
        }
        if (b->paced) {
            host_enqueue(b, &f, now_ns, c);
            continue;
        }
        /* the port applied the controller's filters already; the
         * simulated controller applies them again, as hardware would */
        if (sim_can_inject(&f)) {
            c->rx++;
        } else {
            c->rx_dropped++;
        }
    }
    if (b->paced) {
        bus_advance(b, p, now_ns, c);
    } else {
        while (sim_can_collect(&f)) {
            if (can_port_send(p, &f) == 0) {
                c->tx++;
            } else {
                c->tx_dropped++;
            }
        }
    }
    log_state(b, now_ns);
    return 0;
}

/* The port's name into path, whole or not at all: written to path.PID.tmp
 * and renamed over path (atomic within a file system). For slcan-tcp the
 * port number alone (after the name's last ':'), else the name. */
static int write_port_file(const char *path, const char *kind, const char *name, char *err, size_t errlen)
{
    const char *text = name;
    const char *colon = strrchr(name, ':');
    if (strcmp(kind, "slcan-tcp") == 0 && colon != NULL) {
        text = colon + 1;
    }
    char tmp[4096];
    if ((size_t)snprintf(tmp, sizeof tmp, "%s.%ld.tmp", path, (long)getpid()) >= sizeof tmp) {
        snprintf(err, errlen, "--port-file: the path is too long");
        return -1;
    }
    FILE *f = fopen(tmp, "w");
    bool ok = f != NULL && fprintf(f, "%s\n", text) > 0;
    if (f != NULL && fclose(f) != 0) {
        ok = false;
    }
    if (!ok || rename(tmp, path) != 0) {
        (void)remove(tmp);
        snprintf(err, errlen, "--port-file %s: cannot write the file", path);
        return -1;
    }
    return 0;
}

int can_bridge_run(const char *spec, double seconds, FILE *out, FILE *log, const char *port_file, char *err,
                   size_t errlen)
{
    can_port *p = can_port_open(spec, CAN_PORT_SERVER, g_hw.can_bitrate, g_hw.can_filters, g_hw.can_nfilters, err,
                                errlen);
    if (!p) {
        return -1;
    }
    const char *kind = strncmp(spec, "socketcan:", 10) == 0   ? "socketcan"
                       : strncmp(spec, "slcan-tcp:", 10) == 0 ? "slcan-tcp"
                       : strncmp(spec, "slcan-fd:", 9) == 0   ? "slcan-fd"
                                                              : "slcan-pty";
    fprintf(out, "host-sim: CAN on %s (%s), node %u, %u bit/s, real time\n", can_port_name(p), kind,
            (unsigned)protocol_node(), (unsigned)g_hw.can_bitrate);
    fflush(out);
    if (port_file != NULL && write_port_file(port_file, kind, can_port_name(p), err, errlen) != 0) {
        can_port_close(p);
        return -1;
    }

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    static bus_model b;
    memset(&b, 0, sizeof b);
    b.paced = strcmp(kind, "socketcan") != 0 && g_hw.can_bitrate > 0;
    b.bitrate = g_hw.can_bitrate;
    b.log = log;
    b.last_state = (unsigned)-1;
    if (log) {
        fprintf(log,
                "# host-sim CAN bus log (%s, %s): feeder time s at the frame's last bit, h>n host to node "
                "(q= when it entered the host queue), n>h node to host, drop; '# T state S' the drive's "
                "state changes\n",
                can_port_name(p), b.paced ? "paced at the bit rate" : "not paced: the interface is the bus");
    }

    const uint32_t hz = control()->c->tick_hz;
    /* ticks between pumps: 1 ms (socketcan), 0.25 ms when the bridge is the
     * bus (a frame takes 0.1..0.27 ms at 500 kbit/s) */
    const uint64_t chunk = b.paced ? (hz / 4000u ? hz / 4000u : 1u) : hz / 1000u;
    const uint64_t max_behind = hz / 10u; /* 100 ms */
    /* Ahead of the clock the bridge sleeps until BRIDGE_SLEEP_MS of ticks
     * are due, or a frame arrives, then runs them step by step (each step
     * pumped in feeder time as before): ~200 wake-ups a second instead of
     * one per millisecond, and the port read only when its fd says so. The
     * node's own frames of those ticks reach the host up to that much later
     * in wall time (their feeder time is the same); a host frame wakes the
     * bridge at once, as before. */
    const uint64_t sleep_ticks = (uint64_t)(hz / 1000u) * BRIDGE_SLEEP_MS;
    int input = 1; /* the port may hold frames (pump) */
    const uint64_t k0 = sim_ticks();
    const uint64_t end = seconds > 0 ? k0 + (uint64_t)llround(seconds * hz) : UINT64_MAX;
#define NOW_NS() ((sim_ticks() - k0) * 1000000000ull / hz)
    double t0 = wall_s();
    bridge_counts c = {0};
    int rc = 0;
    while (!stop_requested && sim_ticks() < end) {
        if (pump(&b, p, NOW_NS(), &c, &input) != 0) {
            snprintf(err, errlen, "%s", can_port_error(p));
            rc = -1;
            break;
        }
        double elapsed = wall_s() - t0;
        uint64_t due = k0 + (uint64_t)(elapsed * hz);
        if (due > end) {
            due = end;
        }
        uint64_t k = sim_ticks();
        if (due > k) {
            if (due - k > max_behind) {
                /* stopped or starved (a debugger, a loaded machine): go on
                 * from here rather than race through the backlog */
                c.slips++;
                t0 = wall_s() - (double)(k - k0) / hz;
                continue;
            }
            uint64_t n = due - k < chunk ? due - k : chunk;
            if (b.busy) { /* stop where the frame on the bus ends */
                uint64_t at = k0 + (b.wire_end_ns * hz + 999999999ull) / 1000000000ull;
                if (at > k && at - k < n) {
                    n = at - k;
                }
            }
            sim_run(n);
            continue;
        }
        /* ahead of the clock: sleep until sleep_ticks are due (not past
         * the end), or a frame arrives */
        uint64_t wake = k + sleep_ticks < end ? k + sleep_ticks : end;
        double next = (double)(wake - k0) / hz;
        int ms = (int)ceil((next - elapsed) * 1000.0);
        struct pollfd pfd = {.fd = can_port_fd(p), .events = POLLIN};
        int pr = poll(&pfd, 1, ms < 0 ? 0 : ms > 10 ? 10 : ms);
        if (pr != 0) { /* readable, or an error (EINTR included): read to see */
            input = 1;
        }
    }
    input = 1;
    (void)pump(&b, p, NOW_NS(), &c, &input); /* what the last ticks sent */
    if (b.paced) {                           /* what is still queued goes out as the bus would carry it */
        bus_advance(&b, p, UINT64_MAX, &c);
    }
#undef NOW_NS
    double run_s = (double)(sim_ticks() - k0) / hz;
    fprintf(out,
            "host-sim: CAN: %.3f s, %llu frames in, %llu out (%llu not sent: no host), %llu refused by the "
            "controller, %llu slips\n",
            run_s, (unsigned long long)c.rx, (unsigned long long)c.tx, (unsigned long long)c.tx_dropped,
            (unsigned long long)c.rx_dropped, (unsigned long long)c.slips);
    if (b.paced) {
        fprintf(out,
                "host-sim: CAN bus: %llu frames, %.1f %% busy; peak in 100 ms: %llu frames (%.0f frames/s), "
                "%.1f %% busy; %llu host frames lost to a full host queue (%d)\n",
                (unsigned long long)c.bus_frames,
                run_s > 0 ? 100.0 * (double)c.bus_bits / ((double)b.bitrate * run_s) : 0.0,
                (unsigned long long)c.peak_frames, (double)c.peak_frames * 1e9 / (double)BRIDGE_WINDOW_NS,
                100.0 * (double)c.peak_bits / ((double)b.bitrate * 1e-9 * (double)BRIDGE_WINDOW_NS),
                (unsigned long long)c.host_overruns, BRIDGE_HOST_QUEUE);
    }
    fflush(out);
    can_port_close(p);
    return rc;
}
