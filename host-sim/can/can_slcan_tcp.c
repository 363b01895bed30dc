/* can_slcan_tcp.c - the slcan-tcp:HOST:PORT transport, and slcan-fd:N (a
 * connected stream socket the process inherited): the sockets only; SLCAN
 * itself is can_slcan_stream.c. */
#include "host-sim/can/can_slcan_stream.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

enum { CONNECT_TIMEOUT_MS = 3000, BACKLOG = 4 };

/* "host:port" or "[v6addr]:port" -> host, port (digits only, <= 65535). */
static bool split_hostport(const char *s, char *host, size_t hostlen, char *port, size_t portlen, char *err,
                           size_t errlen)
{
    const char *h = s, *colon;
    size_t hl;
    if (s[0] == '[') {
        const char *close = strchr(s, ']');
        if (close == NULL || close[1] != ':') {
            can_errf(err, errlen, "slcan-tcp: '%s': expected [ADDRESS]:PORT", s);
            return false;
        }
        h = s + 1;
        hl = (size_t)(close - h);
        colon = close + 1;
    } else {
        colon = strrchr(s, ':');
        if (colon == NULL) {
            can_errf(err, errlen, "slcan-tcp: '%s': expected HOST:PORT (e.g. 127.0.0.1:7000)", s);
            return false;
        }
        hl = (size_t)(colon - s);
        if (memchr(s, ':', hl) != NULL) {
            can_errf(err, errlen, "slcan-tcp: '%s': an IPv6 address goes in brackets: [::1]:PORT", s);
            return false;
        }
    }
    if (hl == 0 || hl >= hostlen) {
        can_errf(err, errlen, "slcan-tcp: '%s': %s host", s, hl == 0 ? "missing" : "over-long");
        return false;
    }
    const char *p = colon + 1;
    size_t pl = strlen(p);
    unsigned long v = 0;
    bool digits = pl > 0 && pl < portlen && pl <= 5;
    for (size_t i = 0; digits && i < pl; i++) {
        digits = p[i] >= '0' && p[i] <= '9';
        v = v * 10 + (unsigned long)(p[i] - '0');
    }
    if (!digits || v > 65535) {
        can_errf(err, errlen, "slcan-tcp: '%s': port must be a number 0..65535", s);
        return false;
    }
    memcpy(host, h, hl);
    host[hl] = '\0';
    memcpy(port, p, pl + 1);
    return true;
}

/* The numeric "addr:port" / "[addr]:port" of a socket end. */
static void format_addr(const struct sockaddr *sa, socklen_t len, char *out, size_t outlen)
{
    char h[64], p[8]; /* numeric: INET6_ADDRSTRLEN plus a %scope, and a port */
    if (getnameinfo(sa, len, h, sizeof h, p, sizeof p, NI_NUMERICHOST | NI_NUMERICSERV) != 0) {
        snprintf(out, outlen, "?");
    } else if (sa->sa_family == AF_INET6) {
        snprintf(out, outlen, "[%s]:%s", h, p);
    } else {
        snprintf(out, outlen, "%s:%s", h, p);
    }
}

static int listen_on(const struct addrinfo *ai, char *err, size_t errlen)
{
    int s = socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol);
    if (s < 0) {
        can_errf(err, errlen, "socket: %s", strerror(errno));
        return -1;
    }
    /* Restart the simulator at once on the same port, despite TIME_WAIT. */
    const int one = 1;
    if (setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 || bind(s, ai->ai_addr, ai->ai_addrlen) != 0 ||
        listen(s, BACKLOG) != 0) {
        can_errf(err, errlen, "%s", strerror(errno));
        close(s);
        return -1;
    }
    return s;
}

static int connect_to(const struct addrinfo *ai, char *err, size_t errlen)
{
    int s = socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol);
    if (s < 0) {
        can_errf(err, errlen, "socket: %s", strerror(errno));
        return -1;
    }
    int e = 0;
    if (connect(s, ai->ai_addr, ai->ai_addrlen) != 0) {
        e = errno;
        if (e == EINPROGRESS) {
            struct pollfd pfd = {.fd = s, .events = POLLOUT};
            int r;
            do {
                r = poll(&pfd, 1, CONNECT_TIMEOUT_MS);
            } while (r < 0 && errno == EINTR);
            socklen_t el = sizeof e;
            if (r == 0) {
                e = ETIMEDOUT;
            } else if (r < 0 || getsockopt(s, SOL_SOCKET, SO_ERROR, &e, &el) != 0) {
                e = errno;
            }
        }
    }
    if (e != 0) {
        can_errf(err, errlen, "%s", strerror(e));
        close(s);
        return -1;
    }
    const int one = 1;
    setsockopt(s, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return s;
}

can_port *can_slcan_tcp_open(const char *hostport, can_role role, uint32_t bitrate, const hal_can_filter *filters,
                             unsigned n, char *err, size_t errlen)
{
    char host[256], port[8];
    if (!split_hostport(hostport, host, sizeof host, port, sizeof port, err, errlen) ||
        !can_slcan_check_bitrate("slcan-tcp", role, bitrate, err, errlen)) {
        return NULL;
    }
    if (role == CAN_PORT_CLIENT && strcmp(port, "0") == 0) {
        return can_errf(err, errlen, "slcan-tcp: '%s': a client needs the server's port, not 0", hostport);
    }
    struct addrinfo hints, *res;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_NUMERICSERV | (role == CAN_PORT_SERVER ? AI_PASSIVE : 0);
    int gai = getaddrinfo(host, port, &hints, &res);
    if (gai != 0) {
        return can_errf(err, errlen, "slcan-tcp: '%s': %s", host, gai_strerror(gai));
    }
    char why[160] = "no address";
    int fd = -1;
    struct sockaddr_storage addr;
    socklen_t addrlen = 0;
    for (const struct addrinfo *ai = res; ai != NULL && fd < 0; ai = ai->ai_next) {
        fd = role == CAN_PORT_SERVER ? listen_on(ai, why, sizeof why) : connect_to(ai, why, sizeof why);
        if (fd >= 0) {
            memcpy(&addr, ai->ai_addr, ai->ai_addrlen);
            addrlen = ai->ai_addrlen;
        }
    }
    freeaddrinfo(res);
    if (fd < 0) {
        return can_errf(err, errlen, "slcan-tcp: %s %s: %s", role == CAN_PORT_SERVER ? "listen on" : "connect to",
                        hostport, why);
    }
    char name[CAN_PORT_NAME_MAX];
    if (role == CAN_PORT_SERVER) {
        /* The bound address: tells the real port when PORT was 0. */
        addrlen = sizeof addr;
        getsockname(fd, (struct sockaddr *)&addr, &addrlen);
    }
    format_addr((struct sockaddr *)&addr, addrlen, name, sizeof name);

    const slcan_stream_setup su = {
        .role = role,
        .bitrate = bitrate,
        .filters = filters,
        .n = n,
        .listen_fd = role == CAN_PORT_SERVER ? fd : -1,
        .fd = role == CAN_PORT_CLIENT ? fd : -1,
        .hold_fd = -1,
        .is_socket = true,
        .what = "slcan-tcp",
        .name = name,
    };
    return can_slcan_stream_open(&su, err, errlen);
}

can_port *can_slcan_fd_open(const char *num, can_role role, uint32_t bitrate, const hal_can_filter *filters, unsigned n,
                            char *err, size_t errlen)
{
    char *end = NULL;
    long v = num != NULL ? strtol(num, &end, 10) : -1;
    if (num == NULL || num[0] == '\0' || *end != '\0' || v < 0 || v > 65535) {
        return can_errf(err, errlen, "slcan-fd: expected slcan-fd:N, N an open stream socket's descriptor");
    }
    if (!can_slcan_check_bitrate("slcan-fd", role, bitrate, err, errlen)) {
        return NULL;
    }
    const int fd = (int)v;
    int type = 0;
    socklen_t tl = sizeof type;
    if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &tl) != 0 || type != SOCK_STREAM ||
        fcntl(fd, F_SETFL, O_NONBLOCK) != 0 || fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) {
        return can_errf(err, errlen, "slcan-fd: %ld is not an open stream socket", v);
    }
    char name[CAN_PORT_NAME_MAX];
    snprintf(name, sizeof name, "fd %d", fd);
    const slcan_stream_setup su = {
        .role = role,
        .bitrate = bitrate,
        .filters = filters,
        .n = n,
        .listen_fd = -1,
        .fd = fd,
        .hold_fd = -1,
        .is_socket = true,
        .what = "slcan-fd",
        .name = name,
    };
    return can_slcan_stream_open(&su, err, errlen);
}
