/* twin_host.c - see twin_host.h. */
#include "tests/twin/twin_host.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

th *th_new(const char *hex, const twin_board_options *o)
{
    twin_board_options d;
    if (!o) {
        twin_board_default_options(&d);
        o = &d;
    }
    char err[512];
    th *h = calloc(1, sizeof *h);
    if (!h) {
        return NULL;
    }
    h->b = twin_board_new(o, err, sizeof err);
    if (!h->b) {
        fprintf(stderr, "twin: %s\n", err);
        free(h);
        return NULL;
    }
    h->t = twin_board_twin(h->b);
    h->m = twin_chip(h->t);
    h->node = 1;
    if (twin_load_hex(h->t, hex, err, sizeof err) != 0) {
        fprintf(stderr, "twin: %s\n", err);
        th_free(h);
        return NULL;
    }
    twin_power_on(h->t);
    return h;
}

void th_free(th *h)
{
    if (!h) {
        return;
    }
    twin_board_free(h->b);
    free(h);
}

struct th_snapshot {
    const th *owner;
    twin_board_snapshot *board;
    th host; /* node, the frames collected, failed */
};

th_snapshot *th_save(th *h)
{
    th_snapshot *s = malloc(sizeof *s);
    if (!s) {
        return NULL;
    }
    s->owner = h;
    s->board = twin_board_save(h->b);
    if (!s->board) {
        free(s);
        return NULL;
    }
    s->host = *h;
    return s;
}

int th_restore(th *h, const th_snapshot *s)
{
    if (!s || s->owner != h || twin_board_restore(h->b, s->board) != 0) {
        return -1;
    }
    *h = s->host;
    return 0;
}

void th_snapshot_free(th_snapshot *s)
{
    if (s) {
        twin_board_snapshot_free(s->board);
        free(s);
    }
}

double th_seconds(const th *h)
{
    return (double)twin_now(h->t) / (double)TWIN_TU_HZ;
}

static void collect(th *h)
{
    twin_can_frame f;
    twin_time t;
    while (twin_can_host_recv(h->m, &f, &t)) {
        hal_can_frame hf = {.id = f.id, .len = f.len, .flags = 0};
        memcpy(hf.data, f.data, 8);
        if (f.ext || f.rtr) {
            continue;
        }
        proto_msg msg;
        if (proto_decode(&hf, &msg) != FW_OK) {
            continue;
        }
        if (h->nrx == sizeof h->rx / sizeof h->rx[0]) {
            memmove(h->rx, h->rx + 1, (h->nrx - 1) * sizeof h->rx[0]);
            memmove(h->rx_t, h->rx_t + 1, (h->nrx - 1) * sizeof h->rx_t[0]);
            h->nrx--;
        }
        h->rx[h->nrx] = msg;
        h->rx_t[h->nrx] = t;
        h->nrx++;
    }
}

bool th_run(th *h, double s)
{
    twin_time end = twin_now(h->t) + (twin_time)(s * (double)TWIN_TU_HZ);
    while (twin_now(h->t) < end) {
        twin_time step = twin_now(h->t) + 2u * TWIN_TU_PER_MS;
        if (twin_run_until(h->t, step < end ? step : end) != 0) {
            if (!h->failed) {
                fprintf(stderr, "twin stopped at %.6f s: %s\n", th_seconds(h), twin_stop_message(h->t));
            }
            h->failed = true;
            collect(h);
            return false;
        }
        collect(h);
    }
    return true;
}

void th_send(th *h, proto_msg *m)
{
    m->node = (uint8_t)h->node;
    hal_can_frame f;
    if (proto_encode(m, &f) != 0) {
        fprintf(stderr, "th_send: message 0x%02X does not encode\n", m->cmd);
        return;
    }
    twin_can_frame x = {.id = f.id, .ext = false, .rtr = false, .len = f.len};
    memcpy(x.data, f.data, 8);
    if (!twin_can_host_send(h->m, &x)) {
        fprintf(stderr, "th_send: the bus queue is full\n");
    }
}

void th_drain(th *h)
{
    collect(h);
    h->nrx = 0;
}

unsigned th_count(const th *h, unsigned cmd)
{
    unsigned n = 0;
    for (unsigned i = 0; i < h->nrx; i++) {
        if (h->rx[i].cmd == cmd) {
            n++;
        }
    }
    return n;
}

bool th_wait(th *h, unsigned cmd, double timeout_s, proto_msg *out)
{
    twin_time end = twin_now(h->t) + (twin_time)(timeout_s * (double)TWIN_TU_HZ);
    unsigned seen = 0;
    for (;;) {
        collect(h);
        for (; seen < h->nrx; seen++) {
            if (h->rx[seen].cmd == cmd && h->rx[seen].node == h->node) {
                if (out) {
                    *out = h->rx[seen];
                }
                /* consumed: later waits look past it */
                memmove(h->rx + seen, h->rx + seen + 1, (h->nrx - seen - 1) * sizeof h->rx[0]);
                memmove(h->rx_t + seen, h->rx_t + seen + 1, (h->nrx - seen - 1) * sizeof h->rx_t[0]);
                h->nrx--;
                return true;
            }
        }
        if (twin_now(h->t) >= end || h->failed) {
            return false;
        }
        twin_time step = twin_now(h->t) + 200u * TWIN_TU_PER_US;
        if (twin_run_until(h->t, step < end ? step : end) != 0) {
            if (!h->failed) {
                fprintf(stderr, "twin stopped at %.6f s: %s\n", th_seconds(h), twin_stop_message(h->t));
            }
            h->failed = true;
        }
    }
}

int th_command(th *h, proto_msg *m, double timeout_s)
{
    unsigned cmd = m->cmd;
    th_drain(h);
    th_send(h, m);
    twin_time end = twin_now(h->t) + (twin_time)(timeout_s * (double)TWIN_TU_HZ);
    for (;;) {
        collect(h);
        for (unsigned i = 0; i < h->nrx; i++) {
            const proto_msg *r = &h->rx[i];
            if (r->node != h->node) {
                continue;
            }
            if (r->cmd == PROTO_COMMAND_ACK && r->u.answer.command == cmd) {
                return 0;
            }
            if (r->cmd == PROTO_COMMAND_REJECT && r->u.answer.command == cmd) {
                return r->u.answer.reason ? r->u.answer.reason : 255;
            }
        }
        if (twin_now(h->t) >= end || h->failed) {
            return -1;
        }
        if (twin_run_until(h->t, twin_now(h->t) + 200u * TWIN_TU_PER_US) != 0) {
            h->failed = true;
        }
    }
}

bool th_info(th *h, uint8_t page, proto_info *out)
{
    proto_msg m = {.cmd = PROTO_INFO_REQUEST, .u.info_page = page};
    th_drain(h);
    th_send(h, &m);
    proto_msg r;
    while (th_wait(h, PROTO_DEVICE_INFO, 0.5, &r)) {
        if (r.u.info.page == page) {
            *out = r.u.info;
            return true;
        }
    }
    return false;
}

bool th_diag(th *h, uint8_t page, proto_diag *out)
{
    proto_msg m = {.cmd = PROTO_DIAG_REQUEST, .u.diag_page = page};
    th_drain(h);
    th_send(h, &m);
    proto_msg r;
    while (th_wait(h, PROTO_DIAG, 0.5, &r)) {
        if (r.u.diag.page == page) {
            *out = r.u.diag;
            return true;
        }
    }
    return false;
}

bool th_status(th *h, proto_status *out)
{
    proto_msg m = {.cmd = PROTO_HEARTBEAT_REQUEST, .u.hb_request = {.heartbeat = 0, .status = 1}};
    th_drain(h);
    th_send(h, &m);
    proto_msg r;
    if (!th_wait(h, PROTO_STATUS, 0.5, &r)) {
        return false;
    }
    *out = r.u.status;
    return true;
}

bool th_get_param(th *h, uint8_t index, int32_t *value)
{
    proto_msg m = {.cmd = PROTO_GET_PARAM, .u.param = {.index = index}};
    th_drain(h);
    th_send(h, &m);
    proto_msg r;
    while (th_wait(h, PROTO_PARAM_VALUE, 0.5, &r)) {
        if (r.u.param.index == index) {
            *value = r.u.param.value;
            return true;
        }
    }
    return false;
}

int th_set_param(th *h, uint8_t index, int32_t value)
{
    proto_msg m = {.cmd = PROTO_SET_PARAM, .u.param = {.index = index, .value = value}};
    th_drain(h);
    th_send(h, &m);
    twin_time end = twin_now(h->t) + 500u * TWIN_TU_PER_MS;
    for (;;) {
        collect(h);
        for (unsigned i = 0; i < h->nrx; i++) {
            const proto_msg *r = &h->rx[i];
            if (r->node != h->node) {
                continue;
            }
            if (r->cmd == PROTO_PARAM_VALUE && r->u.param.index == index) {
                return r->u.param.value == value ? 0 : -2;
            }
            if (r->cmd == PROTO_COMMAND_REJECT && r->u.answer.command == PROTO_SET_PARAM) {
                return r->u.answer.reason;
            }
        }
        if (twin_now(h->t) >= end || h->failed) {
            return -1;
        }
        if (twin_run_until(h->t, twin_now(h->t) + 200u * TWIN_TU_PER_US) != 0) {
            h->failed = true;
        }
    }
}

/* ---- the transfer host on the in-process bus ---- */

static int io_send(void *ctx, const hal_can_frame *f)
{
    th *h = ctx;
    twin_can_frame x = {.id = f->id,
                        .ext = (f->flags & HAL_CAN_FLAG_EXT) != 0,
                        .rtr = (f->flags & HAL_CAN_FLAG_RTR) != 0,
                        .len = f->len};
    memcpy(x.data, f->data, 8);
    /* a host's adapter queues what the bus can not take yet */
    while (!twin_can_host_send(h->m, &x)) {
        if (!th_run(h, 0.0005)) {
            return -1;
        }
    }
    return 0;
}

static int io_recv(void *ctx, hal_can_frame *f, int timeout_ms)
{
    th *h = ctx;
    twin_time end = twin_now(h->t) + (twin_time)timeout_ms * TWIN_TU_PER_MS;
    for (;;) {
        twin_can_frame x;
        if (twin_can_host_recv(h->m, &x, NULL)) {
            f->id = x.id;
            f->len = x.len;
            f->flags = (uint8_t)((x.ext ? HAL_CAN_FLAG_EXT : 0) | (x.rtr ? HAL_CAN_FLAG_RTR : 0));
            memcpy(f->data, x.data, 8);
            return 1;
        }
        if (twin_now(h->t) >= end) {
            return 0;
        }
        twin_time step = twin_now(h->t) + 100u * TWIN_TU_PER_US;
        if (twin_run_until(h->t, step < end ? step : end) != 0) {
            h->failed = true;
            return -1;
        }
    }
}

static double io_now(void *ctx)
{
    return th_seconds(ctx);
}

xfer_status th_upload(th *h, unsigned target, const uint8_t *data, uint32_t len, xfer_result *r)
{
    xfer_io io = {.ctx = h, .send = io_send, .recv = io_recv, .now_s = io_now};
    xfer_options o;
    xfer_default_options(&o, target);
    o.node = h->node;
    o.timeout_s = 120;
    th_drain(h);
    return xfer_upload(&io, &o, data, len, r);
}
