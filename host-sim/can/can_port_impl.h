/* can_port_impl.h - inside can_port: what every transport shares. Private to
 * host-sim/can/; users include can_port.h only.
 *
 * A transport embeds struct can_port as its first member and fills in ops;
 * can_port.c parses the spec, calls the transport's open and dispatches the
 * public calls through ops. */
#ifndef CAN_PORT_IMPL_H
#define CAN_PORT_IMPL_H

#include <stdbool.h>
#include <stdint.h>

#include "host-sim/can/can_port.h"

enum {
    CAN_PORT_NAME_MAX = 128,
    CAN_PORT_ERROR_MAX = 200,
};

typedef struct {
    int (*send)(can_port *p, const hal_can_frame *f);
    int (*recv)(can_port *p, hal_can_frame *f, int timeout_ms);
    /* Called after p->filters changed; NULL if the filters are applied in
     * software by can_port_accepts() alone. */
    int (*apply_filters)(can_port *p);
    /* Closes the fds and frees the port. */
    void (*close)(can_port *p);
} can_port_ops;

struct can_port {
    const can_port_ops *ops;
    can_role role;
    int fd; /* what can_port_fd() returns */
    unsigned n_filters;
    hal_can_filter filters[HAL_CAN_MAX_FILTERS];
    can_port_stats stats;
    char name[CAN_PORT_NAME_MAX];
    char error[CAN_PORT_ERROR_MAX];
};

/* Fills the shared part (filters copied; n already checked). */
void can_port_init_base(can_port *p, const can_port_ops *ops, can_role role, const hal_can_filter *filters, unsigned n);

/* The HAL's acceptance rule: a standard frame matching a (match, mask)
 * pair on the low 11 bits; no pair, no frame. */
bool can_port_accepts(const can_port *p, const hal_can_frame *f);

/* Sets p->error (printf-style) and returns -1. */
int can_port_fail(can_port *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Writes a message into err[errlen] (errlen 0: nothing). Always NULL, so
 * an open can `return can_errf(...)`. */
void *can_errf(char *err, size_t errlen, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* Deadlines on CLOCK_MONOTONIC, in ms. can_deadline(-1) = never;
 * can_remaining_ms() is -1 for never, else 0..timeout. */
int64_t can_deadline(int timeout_ms);
int can_remaining_ms(int64_t deadline);

/* The transports. Each validates its own part of the spec (after the
 * "name:" prefix; arg is NULL when the spec had no ':'). */
can_port *can_socketcan_open(const char *iface, can_role role, const hal_can_filter *filters, unsigned n, char *err,
                             size_t errlen);
can_port *can_slcan_tcp_open(const char *hostport, can_role role, uint32_t bitrate, const hal_can_filter *filters,
                             unsigned n, char *err, size_t errlen);
can_port *can_slcan_fd_open(const char *num, can_role role, uint32_t bitrate, const hal_can_filter *filters, unsigned n,
                            char *err, size_t errlen);
can_port *can_slcan_pty_open(const char *path, can_role role, uint32_t bitrate, const hal_can_filter *filters,
                             unsigned n, char *err, size_t errlen);

#endif
