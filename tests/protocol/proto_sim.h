/* proto_sim.h - the protocol tests' common part (test_protocol*.c): the
 * simulated board as host-sim runs it (app_poll every POLL_EVERY ticks),
 * the firmware's frames collected and decoded, the messages the tests
 * send, one command and its one answer. Static inline: each test program
 * takes what it uses. Include after <cmocka.h>. */
#ifndef TESTS_PROTOCOL_PROTO_SIM_H
#define TESTS_PROTOCOL_PROTO_SIM_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/protocol.h"
#include "firmware/proto/protocol.h"
#include "host-sim/feederctl/param_names.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "firmware/app/regulator.h"
#include "firmware/app/sweep.h"
#include "firmware/app/update.h"
#include "firmware/proto/transfer.h"
#include "firmware/store/coeff_store.h"

enum { TICK_HZ = 40000, POLL_EVERY = 8, NODE = 1 };

static inline void boot(void)
{
    sim_options o;
    sim_default_options(&o);
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);
    assert_int_equal(o.background_every, POLL_EVERY);
}

static inline void drain(void)
{
    hal_can_frame f;
    while (sim_can_collect(&f)) {
    }
}

/* The frames the firmware sent (decoded); asserts each decodes. */
static inline int collect(proto_msg *out, int max)
{
    int n = 0;
    hal_can_frame f;
    while (sim_can_collect(&f)) {
        proto_msg m;
        assert_int_equal(proto_decode(&f, &m), FW_OK);
        assert_int_equal(m.node, protocol_node());
        if (n < max) {
            out[n] = m;
        }
        n++;
    }
    return n;
}

/* Only the answers (drops periodic Heartbeat/Status). */
static inline int answers(proto_msg *out, int max)
{
    proto_msg all[64];
    int n = collect(all, 64), k = 0;
    for (int i = 0; i < n && i < 64; i++) {
        if (all[i].cmd != PROTO_HEARTBEAT && all[i].cmd != PROTO_STATUS && all[i].cmd != PROTO_STATUS_EXT && k < max) {
            out[k++] = all[i];
        }
    }
    return k;
}

static inline hal_can_frame frame_of(const proto_msg *m)
{
    hal_can_frame f;
    assert_int_equal(proto_encode(m, &f), 0);
    return f;
}

static inline void inject_frame(const hal_can_frame *f)
{
    assert_true(sim_can_inject(f));
}

static inline void inject(const proto_msg *m)
{
    hal_can_frame f = frame_of(m);
    inject_frame(&f);
}

static inline proto_msg set_drive(unsigned node, uint16_t v_dV, uint16_t f_cHz, uint16_t ramp)
{
    proto_msg m = {.cmd = PROTO_SET_DRIVE, .node = (uint8_t)node};
    m.u.set_drive = (proto_set_drive){v_dV, f_cHz, ramp};
    return m;
}

static inline proto_msg enable(unsigned run, unsigned clear)
{
    proto_msg m = {.cmd = PROTO_ENABLE, .node = NODE};
    m.u.enable.run = (uint8_t)run;
    m.u.enable.clear_faults = (uint8_t)clear;
    return m;
}

static inline proto_msg hb_request(unsigned hb, unsigned st)
{
    proto_msg m = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = NODE};
    m.u.hb_request.heartbeat = (uint8_t)hb;
    m.u.hb_request.status = (uint8_t)st;
    return m;
}

static inline proto_msg param_msg(unsigned cmd, unsigned index, int32_t value)
{
    proto_msg m = {.cmd = (uint8_t)cmd, .node = NODE};
    m.u.param.index = (uint8_t)index;
    m.u.param.value = value;
    return m;
}

static inline proto_msg config_cmd(unsigned action)
{
    proto_msg m = {.cmd = PROTO_CONFIG_COMMAND, .node = NODE};
    m.u.action = (uint8_t)action;
    return m;
}

/* Injects m, runs one poll, expects exactly one answer of kind ans_cmd
 * (for a Heartbeat or Status asked for: the first one). */
static inline proto_msg exchange(const proto_msg *m, unsigned ans_cmd)
{
    drain();
    inject(m);
    sim_run(POLL_EVERY);
    proto_msg a[8];
    if (ans_cmd == PROTO_HEARTBEAT || ans_cmd == PROTO_STATUS) {
        int n = collect(a, 8);
        for (int i = 0; i < n && i < 8; i++) {
            if (a[i].cmd == ans_cmd) {
                return a[i];
            }
        }
        fail_msg("no %s", proto_cmd_name(ans_cmd));
    }
    int n = answers(a, 8);
    assert_int_equal(n, 1);
    assert_int_equal(a[0].cmd, ans_cmd);
    return a[0];
}

static inline void expect_ack(const proto_msg *m)
{
    proto_msg a = exchange(m, PROTO_COMMAND_ACK);
    assert_int_equal(a.u.answer.command, m->cmd);
}

static inline sup_status status(void)
{
    sup_status s;
    sup_get_status(&s);
    return s;
}

static inline void run_s(double s)
{
    sim_run((uint64_t)(s * TICK_HZ));
}

/* Boots and brings the drive to RUNNING at 150 V / 250 Hz over CAN. */
static inline void boot_running(void)
{
    boot();
    proto_msg sd = set_drive(NODE, 1500, 25000, 0), en = enable(PROTO_RUN_START, 0);
    expect_ack(&sd);
    expect_ack(&en);
    run_s(0.3);
    assert_int_equal(status().state, SUP_RUNNING);
    drain();
}

#endif
