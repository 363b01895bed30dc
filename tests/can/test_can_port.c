/* can_port end to end on this host: spec errors; the slcan-tcp SERVER
 * against a raw TCP client speaking SLCAN by hand (replies, filters,
 * garbage, over-long lines, disconnect and reconnect, a bus of several
 * hosts, a client that stops reading); a CLIENT port against a
 * SERVER port in a child process (echo with id + 1, set-up errors); the
 * slcan-pty SERVER through its slave, and a slcan-pty:PATH CLIENT; a CLIENT
 * against an adapter that keeps its line across hosts (one cut off in the
 * middle of a line before it) and drops what comes while it starts.
 * SocketCAN itself runs in the VM (test-socketcan-vm.sh); here only its
 * error on a kernel without CAN. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "host-sim/can/can_port.h"
#include "host-sim/can/slcan.h"
#include "host-sim/can/slcan_adapter.h"

static const hal_can_filter ALL = {.match = 0, .mask = 0};

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* ---- a raw peer speaking SLCAN by hand ---------------------------------- */

enum { MAX_GOT = 256 };
static hal_can_frame got[MAX_GOT];
static size_t n_got;

/* Lets the server port work for ms milliseconds, keeping its frames. */
static void pump(can_port *p, int ms)
{
    const int64_t end = now_ms() + ms;
    do {
        hal_can_frame f;
        int r;
        while ((r = can_port_recv(p, &f, 1)) == 1) {
            if (n_got < MAX_GOT) {
                got[n_got++] = f;
            }
        }
        assert_int_equal(r, 0);
    } while (now_ms() < end);
}

/* rcvbuf > 0: a small receive buffer, so a host that does not read fills
 * the server's buffers quickly. */
static int raw_connect_rcvbuf(const char *name, int rcvbuf)
{
    unsigned port;
    assert_int_equal(sscanf(name, "127.0.0.1:%u", &port), 1);
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    assert_true(fd >= 0);
    if (rcvbuf > 0) {
        assert_int_equal(setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf), 0);
    }
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof a), 0);
    return fd;
}

static int raw_connect(const char *name)
{
    return raw_connect_rcvbuf(name, 0);
}

static void raw_write(int fd, const char *s)
{
    size_t n = strlen(s);
    assert_int_equal(write(fd, s, n), (ssize_t)n);
}

/* Reads from fd while pumping the server until buf holds want bytes or
 * timeout_ms passed; returns the count (buf NUL-terminated). */
static size_t raw_read(int fd, can_port *server, char *buf, size_t want, int timeout_ms)
{
    size_t have = 0;
    const int64_t end = now_ms() + timeout_ms;
    while (have < want && now_ms() < end) {
        if (server != NULL) {
            pump(server, 0);
        }
        struct pollfd pfd = {.fd = fd, .events = POLLIN};
        if (poll(&pfd, 1, 5) == 1) {
            ssize_t r = read(fd, buf + have, want - have);
            if (r <= 0) {
                break;
            }
            have += (size_t)r;
        }
    }
    buf[have] = '\0';
    return have;
}

/* Sends s and expects exactly `reply` back. */
static void exchange(int fd, can_port *server, const char *s, const char *reply)
{
    char buf[4096];
    raw_write(fd, s);
    size_t n = raw_read(fd, server, buf, strlen(reply), 2000);
    if (n != strlen(reply) || memcmp(buf, reply, n) != 0) {
        print_error("sent '%s', got %zu bytes '%s'\n", s, n, buf);
        fail();
    }
    /* and nothing more */
    assert_int_equal(raw_read(fd, server, buf, 1, 30), 0);
}

static can_port *open_server(const char *spec, uint32_t rate, const hal_can_filter *f, unsigned n)
{
    char err[256];
    can_port *p = can_port_open(spec, CAN_PORT_SERVER, rate, f, n, err, sizeof err);
    if (p == NULL) {
        print_error("%s: %s\n", spec, err);
        fail();
    }
    return p;
}

/* ---- spec errors ------------------------------------------------------- */

static void expect_open_error(const char *spec, can_role role, uint32_t rate, unsigned n, const char *want)
{
    char err[256] = "";
    hal_can_filter f[HAL_CAN_MAX_FILTERS + 1] = {{0, 0}};
    can_port *p = can_port_open(spec, role, rate, f, n, err, sizeof err);
    if (p != NULL || strstr(err, want) == NULL) {
        print_error("'%s': got '%s', want '%s'\n", spec ? spec : "(null)", err, want);
        can_port_close(p);
        fail();
    }
}

static void test_bad_specs(void **state)
{
    (void)state;
    const can_role S = CAN_PORT_SERVER, C = CAN_PORT_CLIENT;
    expect_open_error(NULL, S, 500000, 1, "empty CAN port");
    expect_open_error("", S, 500000, 1, "expected socketcan:IFACE");
    expect_open_error("can0", S, 500000, 1, "unknown CAN port 'can0'");
    expect_open_error("socketcanx:a", S, 500000, 1, "unknown CAN port");
    expect_open_error("socketcan", S, 500000, 1, "missing interface name");
    expect_open_error("socketcan:", C, 500000, 1, "missing interface name");
    expect_open_error("socketcan:abcdefghijklmnop", S, 500000, 1, "longer than 15");
    expect_open_error("slcan-tcp", S, 500000, 1, "missing address");
    expect_open_error("slcan-tcp:localhost", S, 500000, 1, "expected HOST:PORT");
    expect_open_error("slcan-tcp::7000", S, 500000, 1, "missing host");
    expect_open_error("slcan-tcp:127.0.0.1:", S, 500000, 1, "port must be a number");
    expect_open_error("slcan-tcp:127.0.0.1:x1", S, 500000, 1, "port must be a number");
    expect_open_error("slcan-tcp:127.0.0.1:65536", S, 500000, 1, "port must be a number");
    expect_open_error("slcan-tcp:::1:7000", S, 500000, 1, "in brackets");
    expect_open_error("slcan-tcp:[::1:7000", S, 500000, 1, "[ADDRESS]:PORT");
    expect_open_error("slcan-tcp:127.0.0.1:0", C, 500000, 1, "not 0");
    expect_open_error("slcan-tcp:127.0.0.1:1", C, 500000, 1, "connect to 127.0.0.1:1: Connection refused");
    expect_open_error("slcan-tcp:127.0.0.1:0", S, 300000, 1, "not an SLCAN bit rate");
    expect_open_error("slcan-tcp:127.0.0.1:7000", C, 0, 1, "not an SLCAN bit rate");
    expect_open_error("slcan-tcp:127.0.0.1:7000", C, 750000, 1, "800000");
    expect_open_error("slcan-tcp:192.0.2.1:0", S, 500000, 1, "listen on");
    expect_open_error("slcan-pty:/dev/pts/0", S, 500000, 1, "creates its own pty");
    expect_open_error("slcan-pty", C, 500000, 1, "needs the tty");
    expect_open_error("slcan-pty:/nonexistent", C, 500000, 1, "No such file");
    expect_open_error("slcan-pty:/dev/null", C, 500000, 1, "not a terminal");
    expect_open_error("slcan-tcp:127.0.0.1:0", S, 500000, HAL_CAN_MAX_FILTERS + 1, "at most 8");
    expect_open_error("slcan-tcp:127.0.0.1:0", (can_role)7, 500000, 1, "bad role");
}

static void test_socketcan_without_kernel_support(void **state)
{
    (void)state;
    /* This host has no AF_CAN; in the VM the same call works (VM test). */
    char err[256] = "";
    can_port *p = can_port_open("socketcan:vcan0", CAN_PORT_CLIENT, 0, &ALL, 1, err, sizeof err);
    if (p != NULL) {
        can_port_close(p);
        skip(); /* a host with vcan0: covered by the VM test anyway */
    }
    assert_true(strstr(err, "no SocketCAN") != NULL || strstr(err, "no interface") != NULL);
}

/* ---- the TCP server against a raw client ---------------------------------- */

static void test_tcp_server_session(void **state)
{
    (void)state;
    const hal_can_filter f[] = {{.match = 0x100, .mask = 0x700}, {.match = 0x7FF, .mask = 0x7FF}};
    can_port *s = open_server("slcan-tcp:127.0.0.1:0", 500000, f, 2);
    assert_true(can_port_fd(s) >= 0);
    assert_true(strncmp(can_port_name(s), "127.0.0.1:", 10) == 0);
    n_got = 0;

    /* nobody connected: sending is refused, not blocking */
    hal_can_frame out = {.id = 0x321, .len = 2, .data = {0xAB, 0xCD}};
    assert_int_equal(can_port_send(s, &out), -1);
    assert_non_null(strstr(can_port_error(s), "no SLCAN host"));

    int c = raw_connect(can_port_name(s));
    pump(s, 20);
    /* closed: frames refused, queries answered */
    exchange(c, s, "V\rN\rt1230\rF\r", "V1001\rNFEED\r\a\a");
    assert_int_equal(can_port_send(s, &out), -1);
    assert_non_null(strstr(can_port_error(s), "not opened the channel"));
    /* python-can's set-up */
    exchange(c, s, "C\rS6\rO\rO\r", "\r\r\r\a");
    /* frames: 0x1xx and 0x7FF pass the filters, 0x200 and extended do not */
    n_got = 0;
    exchange(c, s, "t1232AABB\rt2001FF\rT000001230\rr7FF3\rt1FF0\r", "z\rz\rZ\rz\rz\r");
    assert_int_equal(n_got, 3);
    assert_int_equal(got[0].id, 0x123);
    assert_int_equal(got[0].len, 2);
    assert_int_equal(got[0].data[1], 0xBB);
    assert_int_equal(got[1].id, 0x7FF);
    assert_int_equal(got[1].flags, HAL_CAN_FLAG_RTR);
    assert_int_equal(got[1].len, 3);
    assert_int_equal(got[2].id, 0x1FF);
    /* the server's frames reach the host as t lines */
    char buf[256];
    assert_int_equal(can_port_send(s, &out), 0);
    assert_int_equal(raw_read(c, s, buf, 10, 1000), 10);
    assert_string_equal(buf, "t3212ABCD\r");
    hal_can_frame ext = {.id = 0x1ABCDEF0, .len = 1, .flags = HAL_CAN_FLAG_EXT, .data = {7}};
    assert_int_equal(can_port_send(s, &ext), 0);
    assert_int_equal(raw_read(c, s, buf, 13, 1000), 13);
    assert_string_equal(buf, "T1ABCDEF0107\r");
    /* malformed lines: one BEL each, the session goes on */
    exchange(c, s, "t12\rxyz\rt8000\rt1239\rt1231\rS9\r\x01\x02\xff\r", "\a\a\a\a\a\a\a");
    char longline[600];
    memset(longline, 'A', 500);
    strcpy(longline + 500, "\rV\r");
    exchange(c, s, longline, "\aV1001\r");
    exchange(c, s, "t1230\r", "z\r");
    /* a bad frame from the simulator is refused */
    hal_can_frame bad = {.id = 0x800, .len = 0};
    assert_int_equal(can_port_send(s, &bad), -1);
    assert_non_null(strstr(can_port_error(s), "bad frame"));

    can_port_stats st;
    can_port_get_stats(s, &st);
    assert_int_equal(st.connections, 1);
    assert_int_equal(st.rx_frames, 4);
    assert_int_equal(st.rx_filtered, 2);
    assert_int_equal(st.tx_frames, 2);
    assert_int_equal(st.tx_dropped, 3);
    assert_int_equal(st.peer_errors, 2 + 1 + 8);

    /* disconnect: sends refused again; a new client gets a fresh adapter */
    close(c);
    pump(s, 30);
    assert_int_equal(can_port_send(s, &out), -1);
    c = raw_connect(can_port_name(s));
    exchange(c, s, "t1230\rO\rt1230\r", "\a\rz\r");
    close(c);
    can_port_close(s);
}

/* The server is a bus of hosts: every open host gets the node's frames
 * and every other host's, never its own; a closed host gets none; the
 * node's filters do not hold back a frame from the other hosts; a ninth
 * connection takes the oldest host's place. */
static void test_tcp_bus_of_hosts(void **state)
{
    (void)state;
    const hal_can_filter only1xx = {.match = 0x100, .mask = 0x700};
    can_port *s = open_server("slcan-tcp:127.0.0.1:0", 500000, &only1xx, 1);
    int a = raw_connect(can_port_name(s));
    exchange(a, s, "O\r", "\r");
    int b = raw_connect(can_port_name(s));
    exchange(b, s, "O\r", "\r");
    int closed = raw_connect(can_port_name(s));
    exchange(closed, s, "V\r", "V1001\r");
    char buf[64];
    /* a's frame: to the node (it passes the filter) and to b, not back to a */
    n_got = 0;
    raw_write(a, "t1231AA\r");
    assert_int_equal(raw_read(b, s, buf, 8, 1000), 8);
    assert_string_equal(buf, "t1231AA\r");
    assert_int_equal(raw_read(a, s, buf, 2, 1000), 2);
    assert_string_equal(buf, "z\r");
    assert_int_equal(raw_read(a, s, buf, 1, 50), 0);
    assert_int_equal(n_got, 1);
    assert_int_equal(got[0].id, 0x123);
    /* b's frame to another node (0x2xx: not this node's) still reaches a */
    n_got = 0;
    raw_write(b, "t2340\r");
    assert_int_equal(raw_read(a, s, buf, 6, 1000), 6);
    assert_string_equal(buf, "t2340\r");
    assert_int_equal(raw_read(b, s, buf, 2, 1000), 2);
    assert_int_equal(n_got, 0);
    /* the node's frame reaches both open hosts, not the closed one */
    hal_can_frame out = {.id = 0x321, .len = 1, .data = {0x5A}};
    assert_int_equal(can_port_send(s, &out), 0);
    assert_int_equal(raw_read(a, s, buf, 8, 1000), 8);
    assert_string_equal(buf, "t32115A\r");
    assert_int_equal(raw_read(b, s, buf, 8, 1000), 8);
    assert_string_equal(buf, "t32115A\r");
    assert_int_equal(raw_read(closed, s, buf, 1, 50), 0);
    /* a host that leaves does not disturb the others */
    close(closed);
    pump(s, 30);
    assert_int_equal(can_port_send(s, &out), 0);
    assert_int_equal(raw_read(b, s, buf, 8, 1000), 8);
    assert_int_equal(raw_read(a, s, buf, 8, 1000), 8);
    /* eight hosts at once; the ninth takes the oldest's (a's) place */
    int more[7];
    for (int i = 0; i < 7; i++) {
        more[i] = raw_connect(can_port_name(s));
        pump(s, 10);
    }
    struct pollfd pfd = {.fd = a, .events = POLLIN};
    assert_int_equal(poll(&pfd, 1, 1000), 1);
    assert_int_equal(read(a, buf, sizeof buf), 0);
    exchange(b, s, "t1230\r", "z\r");
    exchange(more[6], s, "t1230\rO\rt1230\r", "\a\rz\r");
    assert_int_equal(raw_read(b, s, buf, 6, 1000), 6);
    assert_string_equal(buf, "t1230\r");
    can_port_stats st;
    can_port_get_stats(s, &st);
    assert_int_equal(st.connections, 10);
    close(a);
    close(b);
    for (int i = 0; i < 7; i++) {
        close(more[i]);
    }
    can_port_close(s);
}

static void test_tcp_client_not_reading(void **state)
{
    (void)state;
    can_port *s = open_server("slcan-tcp:127.0.0.1:0", 500000, &ALL, 1);
    int c = raw_connect_rcvbuf(can_port_name(s), 4096);
    exchange(c, s, "O\r", "\r");
    /* The host reads nothing: the server's sends fail fast once its
     * buffers are full, and never block. */
    hal_can_frame f = {.id = 0x555, .len = 8, .data = {1, 2, 3, 4, 5, 6, 7, 8}};
    int sent = 0, refused = 0;
    const int64_t t0 = now_ms();
    for (int i = 0; i < 400000 && refused < 1000; i++) {
        if (can_port_send(s, &f) == 0) {
            sent++;
        } else {
            refused++;
        }
    }
    assert_true(now_ms() - t0 < 5000);
    assert_true(refused >= 1000);
    assert_non_null(strstr(can_port_error(s), "output full"));
    /* Then it reads: whole lines only, exactly the frames accepted. */
    slcan_parser p;
    slcan_parser_init(&p, SLCAN_SIDE_HOST);
    int frames = 0, other = 0;
    static char buf[65536];
    const int64_t end = now_ms() + 10000;
    while (frames < sent && now_ms() < end) {
        size_t n = raw_read(c, s, buf, sizeof buf - 1, 20);
        for (size_t i = 0; i < n; i++) {
            slcan_event ev;
            if (slcan_parser_feed(&p, (uint8_t)buf[i], &ev)) {
                if (ev.kind == SLCAN_EV_FRAME && ev.frame.id == 0x555 && ev.frame.data[7] == 8) {
                    frames++;
                } else {
                    other++;
                }
            }
        }
    }
    assert_int_equal(frames, sent);
    assert_int_equal(other, 0);
    /* the F status tells the host it lost frames (then clears) */
    exchange(c, s, "F\rF\r", "F01\rF00\r");
    close(c);
    can_port_close(s);
}

static void test_tcp_client_not_reading_replies(void **state)
{
    (void)state;
    /* A host that writes commands but does not read the replies: the
     * server stops reading it, stays responsive, loses no reply. */
    can_port *s = open_server("slcan-tcp:127.0.0.1:0", 500000, &ALL, 1);
    int c = raw_connect(can_port_name(s));
    fcntl(c, F_SETFL, O_NONBLOCK);
    static char cmds[6000];
    for (int i = 0; i < 3000; i++) {
        memcpy(cmds + 2 * i, "V\r", 2);
    }
    long written = 0, want = 400000; /* commands; 2.4 MB of replies */
    const int64_t end = now_ms() + 15000;
    while (written < want && now_ms() < end) {
        long chunk = want - written < 3000 ? want - written : 3000;
        ssize_t w = write(c, cmds, (size_t)(2 * chunk));
        if (w > 0) {
            written += w / 2;
            assert_int_equal(w % 2, 0);
        }
        const int64_t t = now_ms();
        hal_can_frame f;
        assert_int_equal(can_port_recv(s, &f, 0), 0);
        assert_true(now_ms() - t < 500);
        if (w <= 0) {
            break; /* both directions full: the server is holding back */
        }
    }
    /* now read every reply */
    long replies = 0;
    static char buf[65536];
    size_t partial = 0;
    while (replies < written && now_ms() < end) {
        hal_can_frame f;
        (void)can_port_recv(s, &f, 0);
        if (written < want) {
            ssize_t w = write(c, cmds, (size_t)(2 * (want - written < 3000 ? want - written : 3000)));
            if (w > 0) {
                written += w / 2;
            }
        }
        ssize_t r = read(c, buf + partial, sizeof buf - partial);
        if (r <= 0) {
            poll(NULL, 0, 1);
            continue;
        }
        size_t n = partial + (size_t)r, i = 0;
        for (; i + 6 <= n; i += 6) {
            assert_memory_equal(buf + i, "V1001\r", 6);
            replies++;
        }
        partial = n - i;
        memmove(buf, buf + i, partial);
    }
    assert_int_equal(written, want);
    assert_int_equal(replies, want);
    close(c);
    can_port_close(s);
}

/* ---- CLIENT against SERVER in a child process ------------------------------ */

typedef struct {
    pid_t pid;
    int n;
    char names[4][128];
} echo_child;

/* A child that opens each spec as a SERVER (rates[i], filter: all) and
 * echoes frames with id + 1 until SIGTERM. The names come back on a pipe.
 * "accept-and-close" is a plain listening socket that hangs up at once. */
static echo_child start_echo(const char *const *specs, const uint32_t *rates, int n)
{
    int pfd[2];
    assert_int_equal(pipe(pfd), 0);
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(pfd[0]);
        alarm(60); /* never outlive a broken test for long */
        can_port *ports[4] = {0};
        int lfd = -1;
        FILE *out = fdopen(pfd[1], "w");
        for (int i = 0; i < n; i++) {
            if (strcmp(specs[i], "accept-and-close") == 0) {
                lfd = socket(AF_INET, SOCK_STREAM, 0);
                struct sockaddr_in a = {.sin_family = AF_INET};
                a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
                socklen_t al = sizeof a;
                if (bind(lfd, (struct sockaddr *)&a, sizeof a) != 0 || listen(lfd, 4) != 0 ||
                    getsockname(lfd, (struct sockaddr *)&a, &al) != 0) {
                    _exit(3);
                }
                fprintf(out, "127.0.0.1:%u\n", (unsigned)ntohs(a.sin_port));
                continue;
            }
            char err[256];
            ports[i] = can_port_open(specs[i], CAN_PORT_SERVER, rates[i], &ALL, 1, err, sizeof err);
            fprintf(out, "%s\n", ports[i] ? can_port_name(ports[i]) : err);
        }
        fclose(out);
        for (;;) {
            struct pollfd fds[5];
            int k = 0;
            for (int i = 0; i < n; i++) {
                if (ports[i]) {
                    fds[k++] = (struct pollfd){.fd = can_port_fd(ports[i]), .events = POLLIN};
                }
            }
            if (lfd >= 0) {
                fds[k++] = (struct pollfd){.fd = lfd, .events = POLLIN};
            }
            poll(fds, (nfds_t)k, 1000);
            if (lfd >= 0 && (fds[k - 1].revents & POLLIN)) {
                int c = accept(lfd, NULL, NULL);
                if (c >= 0) {
                    close(c);
                }
            }
            for (int i = 0; i < n; i++) {
                hal_can_frame f;
                while (ports[i] && can_port_recv(ports[i], &f, 0) == 1) {
                    f.id = (f.id + 1) & 0x7FF;
                    (void)can_port_send(ports[i], &f);
                }
            }
        }
    }
    close(pfd[1]);
    echo_child c = {.pid = pid, .n = n};
    FILE *in = fdopen(pfd[0], "r");
    for (int i = 0; i < n; i++) {
        assert_non_null(fgets(c.names[i], sizeof c.names[i], in));
        c.names[i][strcspn(c.names[i], "\n")] = '\0';
    }
    fclose(in);
    return c;
}

static void stop_echo(echo_child *c)
{
    kill(c->pid, SIGTERM);
    int status;
    assert_int_equal(waitpid(c->pid, &status, 0), c->pid);
}

static can_port *open_client(const char *spec, uint32_t rate, const hal_can_filter *f, unsigned n)
{
    char err[256];
    can_port *p = can_port_open(spec, CAN_PORT_CLIENT, rate, f, n, err, sizeof err);
    if (p == NULL) {
        print_error("%s: %s\n", spec, err);
        fail();
    }
    return p;
}

/* Sends every DLC (data and remote) and checks the echoes. */
static void echo_round_trips(can_port *c)
{
    for (unsigned len = 0; len <= 8; len++) {
        for (int rtr = 0; rtr < 2; rtr++) {
            hal_can_frame f = {.id = 0x100 + len, .len = (uint8_t)len, .flags = rtr ? HAL_CAN_FLAG_RTR : 0};
            for (unsigned i = 0; i < len && !rtr; i++) {
                f.data[i] = (uint8_t)(0x11 * i + len);
            }
            assert_int_equal(can_port_send(c, &f), 0);
            hal_can_frame e;
            assert_int_equal(can_port_recv(c, &e, 2000), 1);
            assert_int_equal(e.id, f.id + 1);
            assert_int_equal(e.len, f.len);
            assert_int_equal(e.flags, f.flags);
            assert_memory_equal(e.data, f.data, 8);
        }
    }
}

static void test_tcp_client_and_server(void **state)
{
    (void)state;
    const char *specs[] = {"slcan-tcp:127.0.0.1:0", "slcan-tcp:127.0.0.1:0", "accept-and-close"};
    const uint32_t rates[] = {500000, 250000, 0};
    echo_child child = start_echo(specs, rates, 3);
    char spec[200], spec250[200], spec_close[200];
    snprintf(spec, sizeof spec, "slcan-tcp:%s", child.names[0]);
    snprintf(spec250, sizeof spec250, "slcan-tcp:%s", child.names[1]);
    snprintf(spec_close, sizeof spec_close, "slcan-tcp:%s", child.names[2]);

    /* round trips, then a filtered burst: only 0x2xx echoes come back */
    const int64_t t0 = now_ms();
    can_port *c = open_client(spec, 500000, &ALL, 1);
    assert_true(now_ms() - t0 < 500);
    echo_round_trips(c);
    const hal_can_filter only2xx = {.match = 0x200, .mask = 0x700};
    assert_int_equal(can_port_set_filters(c, &only2xx, 1), 0);
    for (uint32_t id = 0x1F0; id < 0x210; id++) {
        hal_can_frame f = {.id = id, .len = 1, .data = {(uint8_t)id}};
        assert_int_equal(can_port_send(c, &f), 0);
    }
    hal_can_frame e;
    for (uint32_t id = 0x200; id <= 0x210; id++) {
        assert_int_equal(can_port_recv(c, &e, 2000), 1);
        assert_int_equal(e.id, id);
        assert_int_equal(e.data[0], (uint8_t)(id - 1));
    }
    assert_int_equal(can_port_recv(c, &e, 50), 0);
    can_port_stats st;
    can_port_get_stats(c, &st);
    assert_int_equal(st.rx_filtered, 15);
    assert_int_equal(st.peer_errors, 0);
    /* extended frames go out (Z) but the echo's filter never passes them */
    hal_can_frame x = {.id = 0x12345, .len = 0, .flags = HAL_CAN_FLAG_EXT};
    assert_int_equal(can_port_send(c, &x), 0);
    assert_int_equal(can_port_recv(c, &e, 100), 0);

    /* a second client joins the first on the bus: it gets the echoes of
     * its frames, and sees the first's frames and their echoes */
    can_port *c2 = open_client(spec, 500000, &ALL, 1);
    echo_round_trips(c2);
    hal_can_frame y = {.id = 0x345, .len = 1, .data = {9}};
    assert_int_equal(can_port_send(c, &y), 0);
    assert_int_equal(can_port_recv(c2, &e, 2000), 1);
    assert_int_equal(e.id, 0x345);
    assert_int_equal(can_port_recv(c2, &e, 2000), 1);
    assert_int_equal(e.id, 0x346);
    can_port_close(c2);
    can_port_close(c);
    /* reconnect after a clean close */
    c = open_client(spec, 500000, &ALL, 1);
    echo_round_trips(c);
    can_port_close(c);

    /* set-up errors */
    char err[256];
    assert_null(can_port_open(spec250, CAN_PORT_CLIENT, 500000, &ALL, 1, err, sizeof err));
    assert_non_null(strstr(err, "refused S6 (500000 bit/s"));
    c = open_client(spec250, 250000, &ALL, 1);
    echo_round_trips(c);
    can_port_close(c);
    assert_null(can_port_open(spec_close, CAN_PORT_CLIENT, 500000, &ALL, 1, err, sizeof err));
    if (strstr(err, "closed the connection during set-up") == NULL) {
        print_error("%s\n", err);
    }
    assert_non_null(strstr(err, "closed the connection during set-up"));
    stop_echo(&child);

    /* the server went away: the client's recv reports it */
    child = start_echo(specs, rates, 1);
    snprintf(spec, sizeof spec, "slcan-tcp:%s", child.names[0]);
    c = open_client(spec, 500000, &ALL, 1);
    stop_echo(&child);
    assert_int_equal(can_port_recv(c, &e, 2000), -1);
    can_port_close(c);
}

/* ---- pty ----------------------------------------------------------------- */

static int open_tty_raw(const char *path)
{
    int fd = open(path, O_RDWR | O_NOCTTY);
    assert_true(fd >= 0);
    struct termios t;
    assert_int_equal(tcgetattr(fd, &t), 0);
    t.c_iflag &= ~(tcflag_t)(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON);
    t.c_oflag &= ~(tcflag_t)OPOST;
    t.c_lflag &= ~(tcflag_t)(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
    t.c_cflag = (t.c_cflag & ~(tcflag_t)(CSIZE | PARENB)) | CS8;
    assert_int_equal(tcsetattr(fd, TCSANOW, &t), 0);
    return fd;
}

static void test_pty_server(void **state)
{
    (void)state;
    can_port *s = open_server("slcan-pty", 500000, &ALL, 1);
    const char *path = can_port_name(s);
    assert_true(strncmp(path, "/dev/pts/", 9) == 0);
    /* nobody on the slave yet: the server idles without spinning */
    int64_t t0 = now_ms();
    clock_t cpu0 = clock();
    hal_can_frame f;
    assert_int_equal(can_port_recv(s, &f, 100), 0);
    assert_true(now_ms() - t0 >= 95);
    assert_true(clock() - cpu0 < CLOCKS_PER_SEC / 50);

    /* slcand's set-up, then frames both ways */
    int t = open_tty_raw(path);
    n_got = 0;
    exchange(t, s, "C\rS6\rO\rt1232AABB\rT1FFFFFFF0\rx\r", "\r\r\rz\rZ\r\a");
    assert_int_equal(n_got, 1);
    assert_int_equal(got[0].id, 0x123);
    hal_can_frame out = {.id = 0x7FF, .len = 8, .data = {1, 2, 3, 4, 5, 6, 7, 8}};
    assert_int_equal(can_port_send(s, &out), 0);
    char buf[64];
    assert_int_equal(raw_read(t, s, buf, 22, 1000), 22);
    assert_string_equal(buf, "t7FF80102030405060708\r");
    /* the host leaves and another comes: the adapter keeps its state
     * (a serial adapter does not notice the tty being closed) */
    exchange(t, s, "C\r", "\r");
    close(t);
    assert_int_equal(can_port_recv(s, &f, 50), 0);
    t = open_tty_raw(path);
    exchange(t, s, "O\rt1230\r", "\rz\r");
    close(t);
    can_port_close(s);
}

static void test_pty_client_and_server(void **state)
{
    (void)state;
    const char *specs[] = {"slcan-pty"};
    const uint32_t rates[] = {500000};
    echo_child child = start_echo(specs, rates, 1);
    char spec[200];
    snprintf(spec, sizeof spec, "slcan-pty:%s", child.names[0]);
    can_port *c = open_client(spec, 500000, &ALL, 1);
    echo_round_trips(c);
    can_port_close(c);
    /* again: the client closed the channel (C) when it left */
    c = open_client(spec, 500000, &ALL, 1);
    echo_round_trips(c);
    can_port_close(c);
    char err[256];
    assert_null(can_port_open(spec, CAN_PORT_CLIENT, 1000000, &ALL, 1, err, sizeof err));
    if (strstr(err, "refused S8") == NULL) {
        print_error("%s\n", err);
    }
    assert_non_null(strstr(err, "refused S8"));
    stop_echo(&child);
}

/* ---- a CLIENT getting in step with an adapter that keeps its line -------- */

/* An adapter as a serial one (or QEMU's USART behind its TCP chardev)
 * behaves: one line state for every host that comes, and while it starts
 * (the first deaf_ms of each connection here) it drops what it is sent. A
 * child process; its address comes back on a pipe. */
static pid_t start_serial_like_adapter(int deaf_ms, char *name, size_t namelen)
{
    int pfd[2];
    assert_int_equal(pipe(pfd), 0);
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(pfd[0]);
        alarm(60);
        int lfd = socket(AF_INET, SOCK_STREAM, 0);
        struct sockaddr_in a = {.sin_family = AF_INET};
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        socklen_t al = sizeof a;
        if (bind(lfd, (struct sockaddr *)&a, sizeof a) != 0 || listen(lfd, 4) != 0 ||
            getsockname(lfd, (struct sockaddr *)&a, &al) != 0) {
            _exit(3);
        }
        dprintf(pfd[1], "127.0.0.1:%u\n", (unsigned)ntohs(a.sin_port));
        close(pfd[1]);
        slcan_parser parser;
        slcan_adapter adapter;
        slcan_parser_init(&parser, SLCAN_SIDE_ADAPTER);
        slcan_adapter_init(&adapter, 500000);
        for (;;) {
            int c = accept(lfd, NULL, NULL);
            if (c < 0) {
                continue;
            }
            const int64_t hears_from = now_ms() + deaf_ms;
            uint8_t buf[512];
            ssize_t n;
            while ((n = read(c, buf, sizeof buf)) > 0) {
                if (now_ms() < hears_from) {
                    continue; /* not listening yet: lost */
                }
                for (ssize_t i = 0; i < n; i++) {
                    slcan_event ev;
                    if (slcan_parser_feed(&parser, buf[i], &ev)) {
                        char reply[SLCAN_LINE_BUF];
                        bool to_bus;
                        size_t k = slcan_adapter_handle(&adapter, &ev, reply, &to_bus);
                        if (k > 0 && write(c, reply, k) != (ssize_t)k) {
                            break;
                        }
                    }
                }
            }
            close(c); /* the parser and the adapter stay as they are */
        }
    }
    close(pfd[1]);
    FILE *in = fdopen(pfd[0], "r");
    assert_non_null(fgets(name, (int)namelen, in));
    name[strcspn(name, "\n")] = '\0';
    fclose(in);
    return pid;
}

static void stop_child(pid_t pid)
{
    kill(pid, SIGTERM);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
}

static void test_client_after_a_host_cut_off(void **state)
{
    (void)state;
    /* A host that hung up in the middle of its last line ("C" without its
     * CR: QEMU drops a connection whose write failed with its input not
     * read) leaves the adapter holding that line; the next host's V must
     * not become "CV" (a BEL) and a 3 s wait for a version line. */
    char name[128], spec[160];
    pid_t pid = start_serial_like_adapter(0, name, sizeof name);
    snprintf(spec, sizeof spec, "slcan-tcp:%s", name);
    can_port *c = open_client(spec, 500000, &ALL, 1);
    can_port_close(c);
    int raw = raw_connect(name);
    raw_write(raw, "O\rC");
    close(raw);
    const int64_t t0 = now_ms();
    c = open_client(spec, 500000, &ALL, 1);
    assert_true(now_ms() - t0 < 1000);
    can_port_close(c);
    /* and a host whose line was cut in a frame */
    raw = raw_connect(name);
    raw_write(raw, "t12");
    close(raw);
    c = open_client(spec, 500000, &ALL, 1);
    can_port_close(c);
    stop_child(pid);
}

static void test_client_and_a_starting_adapter(void **state)
{
    (void)state;
    /* An adapter deaf for its first 600 ms (its UART not on yet): the
     * client sends CR V again until it is answered, within the set-up's
     * 3 s, and the later commands still get their own replies. */
    char name[128], spec[160];
    pid_t pid = start_serial_like_adapter(600, name, sizeof name);
    snprintf(spec, sizeof spec, "slcan-tcp:%s", name);
    const int64_t t0 = now_ms();
    can_port *c = open_client(spec, 500000, &ALL, 1);
    assert_true(now_ms() - t0 >= 600);
    hal_can_frame f = {.id = 0x123, .len = 1, .data = {7}};
    assert_int_equal(can_port_send(c, &f), 0);
    hal_can_frame e;
    assert_int_equal(can_port_recv(c, &e, 100), 0);
    can_port_stats st;
    can_port_get_stats(c, &st);
    assert_int_equal(st.peer_errors, 0);
    can_port_close(c);
    stop_child(pid);
}

int main(void)
{
    signal(SIGPIPE, SIG_DFL); /* the ports must not need SIGPIPE ignored */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_specs),
        cmocka_unit_test(test_socketcan_without_kernel_support),
        cmocka_unit_test(test_tcp_server_session),
        cmocka_unit_test(test_tcp_bus_of_hosts),
        cmocka_unit_test(test_tcp_client_not_reading),
        cmocka_unit_test(test_tcp_client_not_reading_replies),
        cmocka_unit_test(test_tcp_client_and_server),
        cmocka_unit_test(test_pty_server),
        cmocka_unit_test(test_pty_client_and_server),
        cmocka_unit_test(test_client_after_a_host_cut_off),
        cmocka_unit_test(test_client_and_a_starting_adapter),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
