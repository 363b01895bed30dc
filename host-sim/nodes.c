/* nodes.c - see nodes.h. */
#include "host-sim/nodes.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "host-sim/can/can_port.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

typedef struct {
    pid_t pid;
    int out_fd;     /* json: the read end of its stdout, else -1 */
    can_port *port; /* the hub's end of its link (CLIENT), NULL once it ended */
} child;

/* The frames of one source to every other on the bus. */
static void to_others(can_port *hub, child *c, unsigned n, int from, const hal_can_frame *f)
{
    if (from >= 0) {
        (void)can_port_send(hub, f); /* no host: nobody listens, as on a bus */
    }
    for (unsigned i = 0; i < n; i++) {
        if ((int)i != from && c[i].port) {
            (void)can_port_send(c[i].port, f);
        }
    }
}

static void print_json_array(child *c, unsigned n)
{
    static char buf[1 << 16]; /* one object is a few KiB */
    fputc('[', stdout);
    for (unsigned i = 0; i < n; i++) {
        size_t len = 0;
        ssize_t r;
        while (c[i].out_fd >= 0 && len < sizeof buf && (r = read(c[i].out_fd, buf + len, sizeof buf - len)) != 0) {
            if (r < 0 && errno != EINTR) {
                break;
            }
            len += r > 0 ? (size_t)r : 0u;
        }
        while (len && (buf[len - 1] == '\n' || buf[len - 1] == ' ')) {
            len--;
        }
        fputs(i ? "," : "", stdout);
        if (len == 0) {
            fputs("null", stdout); /* a feeder that ended before its object */
        }
        fwrite(buf, 1, len, stdout);
    }
    fputs("]\n", stdout);
    fflush(stdout);
}

int nodes_run(const char *spec, unsigned n, const unsigned *ids, uint32_t bitrate, bool json, FILE *banner,
              nodes_child_fn fn, void *ctx, char *err, size_t errlen)
{
    if (n < 1 || n > NODES_MAX) {
        snprintf(err, errlen, "--nodes: 1..%d", NODES_MAX);
        return -1;
    }
    const bool kernel_bus = strncmp(spec, "socketcan:", 10) == 0;
    child c[NODES_MAX];
    int links[NODES_MAX];
    fflush(NULL);
    for (unsigned i = 0; i < n; i++) {
        int sp[2] = {-1, -1}, op[2] = {-1, -1};
        if ((!kernel_bus && socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sp) != 0) || (json && pipe(op) != 0)) {
            snprintf(err, errlen, "--nodes: %s", strerror(errno));
            for (unsigned k = 0; k < i; k++) {
                kill(c[k].pid, SIGTERM);
                waitpid(c[k].pid, NULL, 0);
            }
            return -1;
        }
        pid_t pid = fork();
        if (pid == 0) {
            /* the child: its link, its stdout; nothing of the others */
            for (unsigned k = 0; k < i; k++) {
                close(links[k]);
                if (c[k].out_fd >= 0) {
                    close(c[k].out_fd);
                }
            }
            if (!kernel_bus) {
                close(sp[0]);
            }
            if (dup2(json ? op[1] : STDERR_FILENO, STDOUT_FILENO) < 0) {
                _exit(4);
            }
            if (json) {
                close(op[0]);
                close(op[1]);
            }
            char own[32];
            if (!kernel_bus) {
                /* the SLCAN adapter's end; CLOEXEC off is not needed: no exec */
                snprintf(own, sizeof own, "slcan-fd:%d", sp[1]);
            }
            int rc = fn(ctx, i, ids[i], kernel_bus ? spec : own);
            fflush(NULL);
            _exit(rc);
        }
        if (pid < 0) {
            snprintf(err, errlen, "--nodes: fork: %s", strerror(errno));
            return -1;
        }
        c[i] = (child){.pid = pid, .out_fd = json ? op[0] : -1};
        links[i] = kernel_bus ? -1 : sp[0];
        if (!kernel_bus) {
            close(sp[1]);
        }
        if (json) {
            close(op[1]);
        }
    }

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    can_port *hub = NULL;
    int rc = 0;
    if (!kernel_bus) {
        static const hal_can_filter ALL = {.match = 0, .mask = 0};
        char e[256] = "";
        for (unsigned i = 0; i < n && rc == 0; i++) {
            char s[32];
            snprintf(s, sizeof s, "slcan-fd:%d", links[i]);
            c[i].port = can_port_open(s, CAN_PORT_CLIENT, bitrate, &ALL, 1, e, sizeof e);
            if (!c[i].port) {
                snprintf(err, errlen, "--nodes: feeder %u: %s", i, e);
                rc = -1;
            }
        }
        if (rc == 0 && !(hub = can_port_open(spec, CAN_PORT_SERVER, bitrate, &ALL, 1, e, sizeof e))) {
            snprintf(err, errlen, "%s", e);
            rc = -1;
        }
        if (rc != 0) {
            for (unsigned i = 0; i < n; i++) {
                can_port_close(c[i].port);
                kill(c[i].pid, SIGTERM);
            }
            for (unsigned i = 0; i < n; i++) {
                waitpid(c[i].pid, NULL, 0);
                if (c[i].out_fd >= 0) {
                    close(c[i].out_fd);
                }
            }
            return -1;
        }
        char list[NODES_MAX * 4 + 1] = "";
        for (unsigned i = 0; i < n; i++) {
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s%u", i ? "," : "", ids[i]);
        }
        fprintf(banner, "host-sim: CAN on %s (%s), nodes %s, %u bit/s, real time\n", can_port_name(hub),
                strncmp(spec, "slcan-tcp:", 10) == 0 ? "slcan-tcp" : "slcan-pty", list, (unsigned)bitrate);
        fflush(banner);
    }

    /* the bus, until every feeder has ended */
    bool forwarded = false;
    for (unsigned live = kernel_bus ? 0 : n; live > 0;) {
        if (stop_requested && !forwarded) {
            for (unsigned i = 0; i < n; i++) {
                kill(c[i].pid, SIGTERM);
            }
            forwarded = true;
        }
        struct pollfd pfd[NODES_MAX + 1];
        unsigned k = 0;
        pfd[k++] = (struct pollfd){.fd = can_port_fd(hub), .events = POLLIN};
        for (unsigned i = 0; i < n; i++) {
            if (c[i].port) {
                pfd[k++] = (struct pollfd){.fd = can_port_fd(c[i].port), .events = POLLIN};
            }
        }
        (void)poll(pfd, k, 5);
        hal_can_frame f;
        for (unsigned m = 0; m < 256 && can_port_recv(hub, &f, 0) == 1; m++) {
            to_others(hub, c, n, -1, &f);
        }
        for (unsigned i = 0; i < n; i++) {
            int r = 0;
            for (unsigned m = 0; m < 256 && c[i].port && (r = can_port_recv(c[i].port, &f, 0)) == 1; m++) {
                to_others(hub, c, n, (int)i, &f);
            }
            if (r < 0) { /* the feeder ended: its link closed */
                can_port_close(c[i].port);
                c[i].port = NULL;
                live--;
            }
        }
    }
    can_port_close(hub);
    for (unsigned i = 0; i < n; i++) {
        int status = 0;
        while (waitpid(c[i].pid, &status, 0) < 0 && errno == EINTR) {
            if (stop_requested && !forwarded) {
                for (unsigned m = 0; m < n; m++) {
                    kill(c[m].pid, SIGTERM);
                }
                forwarded = true;
            }
        }
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            fprintf(stderr, "host-sim: feeder %u (node %u) ended with status %d\n", i, ids[i],
                    WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
            rc = 1;
        }
    }
    if (json) {
        print_json_array(c, n);
        for (unsigned i = 0; i < n; i++) {
            close(c[i].out_fd);
        }
    }
    return rc;
}
