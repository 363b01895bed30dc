/* commission_sim.c - commissioning on host-sim through CAN frames, in
 * simulated time (commission_sim.h). */
#include "tests/firmware/commission_sim.h"

#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "firmware/tick/control.h"
#include "firmware/app/sweep.h"
#include "firmware/proto/transfer.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/feederctl/transfer_host.h"
#include "model/codegen.h"
#include "model/params.h"

enum { POLL_TICKS = 40 }; /* the host's granularity in ticks: 1 ms at 40 kHz */

static uint64_t ticks_of_ms(double ms)
{
    return (uint64_t)llround(ms * control()->c->tick_hz / 1000.0);
}

static void drain(void)
{
    hal_can_frame f;
    while (sim_can_collect(&f)) {
        ;
    }
}

static bool send(const proto_msg *m)
{
    hal_can_frame f;
    return proto_encode(m, &f) == 0 && sim_can_inject(&f);
}

void commission_run_ms(unsigned node, double ms)
{
    static uint64_t next_hb;
    uint64_t until = sim_ticks() + ticks_of_ms(ms), period = ticks_of_ms(200);
    if (next_hb > sim_ticks() + period) { /* a new simulation since the last call */
        next_hb = 0;
    }
    while (sim_ticks() < until) {
        if (sim_ticks() >= next_hb) {
            proto_msg hb = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = (uint8_t)node};
            (void)send(&hb);
            next_hb = sim_ticks() + period;
        }
        uint64_t n = until - sim_ticks();
        sim_run(n < POLL_TICKS ? n : POLL_TICKS);
        drain();
    }
}

/* Runs until a frame of cmd from node arrives (decoded into *m), at most
 * ms; other frames are dropped. */
static bool await(unsigned node, unsigned cmd, double ms, proto_msg *m)
{
    uint64_t until = sim_ticks() + ticks_of_ms(ms);
    for (;;) {
        hal_can_frame f;
        while (sim_can_collect(&f)) {
            if (proto_id_node(f.id) != node || proto_id_cmd(f.id) != cmd) {
                continue;
            }
            if (proto_decode(&f, m) == FW_OK) {
                return true;
            }
        }
        if (sim_ticks() >= until) {
            return false;
        }
        sim_run(POLL_TICKS);
    }
}

int commission_command(unsigned node, const proto_msg *m)
{
    drain();
    if (!send(m)) {
        return -1;
    }
    uint64_t until = sim_ticks() + ticks_of_ms(50);
    for (;;) {
        hal_can_frame f;
        while (sim_can_collect(&f)) {
            proto_msg a;
            if (proto_id_node(f.id) != node || proto_decode(&f, &a) != FW_OK) {
                continue;
            }
            if (a.cmd == PROTO_COMMAND_ACK && a.u.answer.command == m->cmd) {
                return 0;
            }
            if (m->cmd == PROTO_SET_PARAM && a.cmd == PROTO_PARAM_VALUE && a.u.param.index == m->u.param.index) {
                return a.u.param.value == m->u.param.value ? 0 : -1;
            }
            if (a.cmd == PROTO_COMMAND_REJECT && a.u.answer.command == m->cmd) {
                return a.u.answer.reason ? a.u.answer.reason : -1;
            }
        }
        if (sim_ticks() >= until) {
            return -1;
        }
        sim_run(POLL_TICKS);
    }
}

static bool info_page(unsigned node, uint8_t page, proto_info *out)
{
    drain();
    proto_msg q = {.cmd = PROTO_INFO_REQUEST, .node = (uint8_t)node};
    q.u.info_page = page;
    proto_msg a;
    if (!send(&q) || !await(node, PROTO_DEVICE_INFO, 50, &a) || a.u.info.page != page) {
        return false;
    }
    *out = a.u.info;
    return true;
}

/* ---- the transfer's transport: host-sim's CAN HAL in simulated time ---- */

static int io_send(void *ctx, const hal_can_frame *f)
{
    (void)ctx;
    return sim_can_inject(f) ? 0 : -1;
}

static int io_recv(void *ctx, hal_can_frame *f, int timeout_ms)
{
    (void)ctx;
    uint64_t until = sim_ticks() + ticks_of_ms(timeout_ms);
    for (;;) {
        if (sim_can_collect(f)) {
            return 1;
        }
        if (sim_ticks() >= until) {
            return 0;
        }
        sim_run(POLL_TICKS);
    }
}

static double io_now(void *ctx)
{
    (void)ctx;
    return sim_time();
}

void commission_default_options(commission_options *o)
{
    memset(o, 0, sizeof *o);
    o->base_params = "model/params/chao2007.ini";
    o->node = 1;
    o->sweep_limit_s = 20;
}

static int failed(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
    return -1;
}

/* 2: the sweep; the points into pts as feederctl sweep --csv prints them */
static int run_sweep(const commission_options *o, commission_result *r, fit_point *pts, size_t *n, char *err,
                     size_t errlen)
{
    proto_msg m = {.cmd = PROTO_SWEEP_START, .node = (uint8_t)o->node};
    m.u.sweep_start = o->sweep;
    drain();
    double t0 = sim_time();
    int rc = commission_command(o->node, &m);
    if (rc != 0) {
        return failed(err, errlen, "SweepStart: %s (reason %d)", rc < 0 ? "no answer" : "refused", rc);
    }
    /* points that came with the ack were dropped with it: none can, the
     * first needs a dwell */
    *n = 0;
    double next_hb = t0 + 0.2;
    while (sim_time() - t0 < o->sweep_limit_s) {
        if (sim_time() >= next_hb) {
            proto_msg hb = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = (uint8_t)o->node};
            if (!send(&hb)) {
                return failed(err, errlen, "HeartbeatRequest: the receive queue is full");
            }
            next_hb += 0.2;
        }
        sim_run(POLL_TICKS);
        hal_can_frame f;
        while (sim_can_collect(&f)) {
            proto_msg a;
            if (proto_id_node(f.id) != o->node || proto_decode(&f, &a) != FW_OK) {
                continue;
            }
            if (a.cmd == PROTO_SWEEP_POINT) {
                if (*n >= FIT_MAX_POINTS) {
                    return failed(err, errlen, "sweep: more than %d points", FIT_MAX_POINTS);
                }
                const proto_sweep_point *p = &a.u.sweep_point;
                pts[*n] = (fit_point){p->freq_cHz / 100.0, p->gain_10u / 1e5, p->phase_cdeg / 100.0,
                                      p->voltage_500mV / 2.0};
                (*n)++;
                r->points = (unsigned)*n;
            } else if (a.cmd == PROTO_SWEEP_RESULT) {
                const proto_sweep_result *s = &a.u.sweep_result;
                r->sweep_s = sim_time() - t0;
                r->measured_resonance_hz = s->resonance_cHz / 100.0;
                if (s->status != SWEEP_DONE) {
                    return failed(err, errlen, "sweep: SweepResult status %u, reason %u, %u points", s->status,
                                  s->reason, s->points);
                }
                if (s->points != *n) {
                    return failed(err, errlen, "sweep: %u points reported, %zu received", s->points, *n);
                }
                return 0;
            }
        }
    }
    return failed(err, errlen, "sweep: no SweepResult within %.1f s", o->sweep_limit_s);
}

int commission_sim(const commission_options *o, commission_result *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    double t0 = sim_time();
    proto_info id;
    if (!info_page(o->node, PROTO_INFO_IDENTITY, &id)) {
        return failed(err, errlen, "InfoRequest (identity): no answer");
    }
    r->tick_hz = id.p.identity.tick_hz;

    static fit_point pts[FIT_MAX_POINTS];
    size_t n = 0;
    if (run_sweep(o, r, pts, &n, err, errlen)) {
        return -1;
    }

    feeder_params base;
    char why[512];
    if (feeder_params_load(o->base_params, &base, why, sizeof why)) {
        return failed(err, errlen, "BASE %s: %s", o->base_params, why);
    }
    static codegen_coeffs c;
    codegen_options co;
    codegen_default_options(&co);
    co.tick_hz = r->tick_hz;
    r->codegen_refused[0] = '\0';
    for (;;) {
        if (fit_beam(&base, pts, n, &r->fit, why, sizeof why)) {
            return failed(err, errlen, "fit (%d modes): refused: %s", base.n_modes, why);
        }
        r->modes = base.n_modes;
        if (codegen_compute(&r->fit.fitted, &co, &c, NULL, why, sizeof why) == 0) {
            r->modes = (int)c.n_modes; /* codegen leaves out modes beyond the set's w format */
            break;
        }
        /* a mode the set's format can not hold (commission_sim.h): BASE
         * with one assumed mode less, fitted again */
        if (base.n_modes <= 1 || strstr(why, "does not fit int32") == NULL) {
            return failed(err, errlen, "codegen: %s", why);
        }
        if (r->codegen_refused[0] == '\0') {
            snprintf(r->codegen_refused, sizeof r->codegen_refused, "%d modes: %s", base.n_modes, why);
        }
        base.n_modes--;
    }
    static uint8_t blob[CG_BLOB_BYTES];
    r->set_id = codegen_blob(&c, 0, 0, blob);
    r->set_crc = (uint32_t)blob[16] | (uint32_t)blob[17] << 8 | (uint32_t)blob[18] << 16 | (uint32_t)blob[19] << 24;
    r->set_resonance_hz = c.resonance_cHz / 100.0;

    drain();
    xfer_io io = {NULL, io_send, io_recv, io_now};
    xfer_options xo;
    xfer_default_options(&xo, TRANSFER_TARGET_COEFFS);
    xo.node = o->node;
    xfer_result xr;
    if (xfer_upload(&io, &xo, blob, sizeof blob, &xr) != XFER_OK) {
        return failed(err, errlen, "upload: %s", xr.msg);
    }
    r->upload_s = xr.seconds;
    r->upload_bytes = sizeof blob;

    proto_msg use = {.cmd = PROTO_CONFIG_COMMAND, .node = (uint8_t)o->node};
    use.u.action = PROTO_ACTION_USE_STORED_COEFFS;
    int rc = commission_command(o->node, &use);
    if (rc != 0) {
        return failed(err, errlen, "ConfigCommand use-stored: %s (reason %d)", rc < 0 ? "no answer" : "refused", rc);
    }

    proto_info set, set_crc;
    if (!info_page(o->node, PROTO_INFO_SET, &set) || !info_page(o->node, PROTO_INFO_SET_CRC, &set_crc)) {
        return failed(err, errlen, "InfoRequest (set): no answer");
    }
    if (!(set.p.set.flags & PROTO_SET_STORED) || set.p.set.set_id != r->set_id || set_crc.p.set_crc.crc != r->set_crc ||
        set_crc.p.set_crc.resonance_cHz != (uint32_t)c.resonance_cHz) {
        return failed(
            err, errlen,
            "DeviceInfo: the set running (flags 0x%x, id 0x%08X, CRC 0x%08X, %.2f Hz) is not the one uploaded "
            "(id 0x%08X, CRC 0x%08X, %.2f Hz)",
            set.p.set.flags, set.p.set.set_id, set_crc.p.set_crc.crc, set_crc.p.set_crc.resonance_cHz / 100.0,
            r->set_id, r->set_crc, c.resonance_cHz / 100.0);
    }
    r->total_s = sim_time() - t0;
    return 0;
}
