/* can_bridge.c - see can_bridge.h. */
#include "can_bridge.h"

#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "../firmware/control.h"
#include "../firmware/protocol.h"
#include "can/can_port.h"
#include "sim.h"
#include "sim_hw.h"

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
} bridge_counts;

/* Port -> the controller's receive queue (only as much as it has room for:
 * the rest waits in the port's buffer), then the transmit queue -> port.
 * Returns -1 if the port failed. */
static int pump(can_port *p, bridge_counts *c)
{
    hal_can_frame f;
    while (g_hw.rx.count < SIM_CAN_QUEUE) {
        int r = can_port_recv(p, &f, 0);
        if (r < 0)
            return -1;
        if (r == 0)
            break;
        /* the port applied the controller's filters already; the
         * simulated controller applies them again, as hardware would */
        if (sim_can_inject(&f))
            c->rx++;
        else
            c->rx_dropped++;
    }
    while (sim_can_collect(&f)) {
        /* no host (SLCAN: none connected or channel closed): the frame is
         * lost, as on a bus where nobody listens */
        if (can_port_send(p, &f) == 0)
            c->tx++;
        else
            c->tx_dropped++;
    }
    return 0;
}

int can_bridge_run(const char *spec, double seconds, FILE *out, char *err, size_t errlen)
{
    can_port *p = can_port_open(spec, CAN_PORT_SERVER, g_hw.can_bitrate, g_hw.can_filters, g_hw.can_nfilters,
                                err, errlen);
    if (!p)
        return -1;
    const char *kind = strncmp(spec, "socketcan:", 10) == 0 ? "socketcan"
                       : strncmp(spec, "slcan-tcp:", 10) == 0 ? "slcan-tcp" : "slcan-pty";
    fprintf(out, "host-sim: CAN on %s (%s), node %u, %u bit/s, real time\n", can_port_name(p), kind,
            (unsigned)protocol_node(), (unsigned)g_hw.can_bitrate);
    fflush(out);

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    const uint32_t hz = control()->c->tick_hz;
    const uint64_t chunk = hz / 1000u;          /* 1 ms of ticks between pumps */
    const uint64_t max_behind = hz / 10u;       /* 100 ms */
    const uint64_t k0 = sim_ticks();
    const uint64_t end = seconds > 0 ? k0 + (uint64_t)llround(seconds * hz) : UINT64_MAX;
    double t0 = wall_s();
    bridge_counts c = {0};
    int rc = 0;
    while (!stop_requested && sim_ticks() < end) {
        if (pump(p, &c) != 0) {
            snprintf(err, errlen, "%s", can_port_error(p));
            rc = -1;
            break;
        }
        double elapsed = wall_s() - t0;
        uint64_t due = k0 + (uint64_t)(elapsed * hz);
        if (due > end)
            due = end;
        uint64_t k = sim_ticks();
        if (due > k) {
            if (due - k > max_behind) {
                /* stopped or starved (a debugger, a loaded machine): go on
                 * from here rather than race through the backlog */
                c.slips++;
                t0 = wall_s() - (double)(k - k0) / hz;
                continue;
            }
            sim_run(due - k < chunk ? due - k : chunk);
            continue;
        }
        /* ahead of the clock: sleep until the next millisecond of ticks is
         * due, or a frame arrives */
        double next = (double)(k + chunk - k0) / hz;
        int ms = (int)ceil((next - elapsed) * 1000.0);
        struct pollfd pfd = {.fd = can_port_fd(p), .events = POLLIN};
        poll(&pfd, 1, ms < 0 ? 0 : ms > 10 ? 10 : ms);
    }
    (void)pump(p, &c); /* what the last ticks sent */
    fprintf(out, "host-sim: CAN: %.3f s, %llu frames in, %llu out (%llu not sent: no host), %llu refused by the "
                 "controller, %llu slips\n",
            (double)(sim_ticks() - k0) / hz, (unsigned long long)c.rx, (unsigned long long)c.tx,
            (unsigned long long)c.tx_dropped, (unsigned long long)c.rx_dropped, (unsigned long long)c.slips);
    can_port_close(p);
    return rc;
}
