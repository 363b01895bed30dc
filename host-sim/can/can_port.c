/* can_port.c - spec parsing, dispatch and the shared helpers (can_port.h). */
#include "host-sim/can/can_port_impl.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#define SPEC_FORMS "socketcan:IFACE, slcan-tcp:HOST:PORT, slcan-pty (server) or slcan-pty:PATH (client)"

void *can_errf(char *err, size_t errlen, const char *fmt, ...)
{
    if (err != NULL && errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return NULL;
}

int can_port_fail(can_port *p, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->error, sizeof p->error, fmt, ap);
    va_end(ap);
    return -1;
}

void can_port_init_base(can_port *p, const can_port_ops *ops, can_role role, const hal_can_filter *filters, unsigned n)
{
    memset(p, 0, sizeof *p);
    p->ops = ops;
    p->role = role;
    p->fd = -1;
    p->n_filters = n;
    if (n > 0) {
        memcpy(p->filters, filters, n * sizeof *filters);
    }
}

bool can_port_accepts(const can_port *p, const hal_can_frame *f)
{
    if ((f->flags & HAL_CAN_FLAG_EXT) != 0) {
        return false;
    }
    for (unsigned i = 0; i < p->n_filters; i++) {
        const uint32_t mask = p->filters[i].mask & 0x7FFu;
        if ((f->id & mask) == (p->filters[i].match & mask)) {
            return true;
        }
    }
    return false;
}

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

int64_t can_deadline(int timeout_ms)
{
    return timeout_ms < 0 ? -1 : now_ms() + timeout_ms;
}

int can_remaining_ms(int64_t deadline)
{
    if (deadline < 0) {
        return -1;
    }
    int64_t left = deadline - now_ms();
    return left <= 0 ? 0 : (int)left;
}

/* "name" or "name:arg": *arg is NULL without ':'. */
static bool spec_is(const char *spec, const char *name, const char **arg)
{
    size_t n = strlen(name);
    if (strncmp(spec, name, n) != 0) {
        return false;
    }
    if (spec[n] == '\0') {
        *arg = NULL;
        return true;
    }
    if (spec[n] == ':') {
        *arg = spec + n + 1;
        return true;
    }
    return false;
}

can_port *can_port_open(const char *spec, can_role role, uint32_t bitrate, const hal_can_filter *filters, unsigned n,
                        char *err, size_t errlen)
{
    const char *arg;
    if (spec == NULL || spec[0] == '\0') {
        return can_errf(err, errlen, "empty CAN port (expected %s)", SPEC_FORMS);
    }
    if (role != CAN_PORT_SERVER && role != CAN_PORT_CLIENT) {
        return can_errf(err, errlen, "%s: bad role %d", spec, (int)role);
    }
    if (n > HAL_CAN_MAX_FILTERS || (n > 0 && filters == NULL)) {
        return can_errf(err, errlen, "%s: %u filters (at most %d)", spec, n, HAL_CAN_MAX_FILTERS);
    }
    if (spec_is(spec, "socketcan", &arg)) {
        if (arg == NULL || arg[0] == '\0') {
            return can_errf(err, errlen, "socketcan: missing interface name (socketcan:IFACE, e.g. socketcan:can0)");
        }
        return can_socketcan_open(arg, role, filters, n, err, errlen);
    }
    if (spec_is(spec, "slcan-tcp", &arg)) {
        if (arg == NULL || arg[0] == '\0') {
            return can_errf(err, errlen,
                            "slcan-tcp: missing address (slcan-tcp:HOST:PORT, e.g. slcan-tcp:127.0.0.1:7000)");
        }
        return can_slcan_tcp_open(arg, role, bitrate, filters, n, err, errlen);
    }
    if (spec_is(spec, "slcan-fd", &arg)) {
        return can_slcan_fd_open(arg, role, bitrate, filters, n, err, errlen);
    }
    if (spec_is(spec, "slcan-pty", &arg)) {
        return can_slcan_pty_open(arg, role, bitrate, filters, n, err, errlen);
    }
    return can_errf(err, errlen, "unknown CAN port '%s' (expected %s)", spec, SPEC_FORMS);
}

int can_port_fd(const can_port *p)
{
    return p->fd;
}

int can_port_send(can_port *p, const hal_can_frame *f)
{
    if (f->len > HAL_CAN_MAX_DLC || (f->flags & ~(HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_EXT)) != 0 ||
        f->id > ((f->flags & HAL_CAN_FLAG_EXT) ? 0x1FFFFFFFu : 0x7FFu)) {
        p->stats.tx_dropped++;
        return can_port_fail(p, "bad frame (id 0x%X, len %u, flags 0x%X)", (unsigned)f->id, (unsigned)f->len,
                             (unsigned)f->flags);
    }
    if (p->ops->send(p, f) != 0) {
        p->stats.tx_dropped++;
        return -1;
    }
    p->stats.tx_frames++;
    return 0;
}

int can_port_recv(can_port *p, hal_can_frame *f, int timeout_ms)
{
    int r = p->ops->recv(p, f, timeout_ms);
    if (r == 1) {
        p->stats.rx_frames++;
    }
    return r;
}

int can_port_set_filters(can_port *p, const hal_can_filter *filters, unsigned n)
{
    if (n > HAL_CAN_MAX_FILTERS || (n > 0 && filters == NULL)) {
        return can_port_fail(p, "%u filters (at most %d)", n, HAL_CAN_MAX_FILTERS);
    }
    p->n_filters = n;
    if (n > 0) {
        memcpy(p->filters, filters, n * sizeof *filters);
    }
    return p->ops->apply_filters != NULL ? p->ops->apply_filters(p) : 0;
}

const char *can_port_name(const can_port *p)
{
    return p->name;
}

const char *can_port_error(const can_port *p)
{
    return p->error;
}

void can_port_get_stats(const can_port *p, can_port_stats *s)
{
    *s = p->stats;
}

void can_port_close(can_port *p)
{
    if (p != NULL) {
        p->ops->close(p);
    }
}
