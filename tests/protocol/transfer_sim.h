/* transfer_sim.h - the block transfer tests' common part (test_transfer.c,
 * test_transfer_host.c): the simulated board as host-sim runs it, a RAM
 * test sink for target TEST_TARGET that records every call and can be told
 * to fail, and the frames of a transfer. Static inline: each test program
 * takes what it uses. Include after <cmocka.h>. */
#ifndef TESTS_PROTOCOL_TRANSFER_SIM_H
#define TESTS_PROTOCOL_TRANSFER_SIM_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/app.h"
#include "firmware/store/config_store.h"
#include "firmware/tick/control.h"
#include "firmware/app/protocol.h"
#include "firmware/proto/protocol.h"
#include "firmware/app/supervisor.h"
#include "firmware/proto/transfer.h"
#include "host-sim/plant/sim.h"
#include "host-sim/scratch_sink.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/feederctl/transfer_host.h"

enum { TICK_HZ = 40000, POLL_EVERY = 8, NODE = 1, TEST_TARGET = 14, CAP = 8192 };

/* ---- the RAM test sink ---- */

typedef struct {
    int begins, writes, commits, aborts;
    uint32_t len, crc, at;
    uint32_t write_off[2048], write_len[2048];
    fw_status begin_result, commit_result;
    int fail_write_at; /* the n-th write (1-based) fails; 0 never */
    uint8_t staged[CAP], content[CAP];
    uint32_t content_len;
} test_sink_state;

static test_sink_state S;

static inline fw_status ts_begin(uint32_t total_len, uint32_t total_crc32)
{
    S.begins++;
    if (S.begin_result != FW_OK) {
        return S.begin_result;
    }
    if (total_len > CAP) {
        return FW_OUT_OF_RANGE;
    }
    S.len = total_len;
    S.crc = total_crc32;
    S.at = 0;
    return FW_OK;
}

static inline fw_status ts_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    S.write_off[S.writes] = offset;
    S.write_len[S.writes] = len;
    S.writes++;
    if (S.fail_write_at && S.writes == S.fail_write_at) {
        return FW_STORAGE;
    }
    /* the contract: increasing, contiguous, within the length */
    assert_int_equal(offset, S.at);
    assert_true(offset + len <= S.len);
    memcpy(S.staged + offset, data, len);
    S.at += len;
    return FW_OK;
}

static inline fw_status ts_commit(void)
{
    S.commits++;
    if (S.commit_result != FW_OK) {
        return S.commit_result;
    }
    memcpy(S.content, S.staged, S.len);
    S.content_len = S.len;
    return FW_OK;
}

static inline void ts_abort(void)
{
    S.aborts++;
}

static const transfer_sink test_sink = {ts_begin, ts_write, ts_commit, ts_abort};

/* ---- helpers ---- */

static uint8_t data_a[CAP], data_b[CAP];

static inline void fill_random(uint8_t *d, uint32_t n, uint32_t seed)
{
    for (uint32_t i = 0; i < n; i++) {
        seed = seed * 1664525u + 1013904223u;
        d[i] = (uint8_t)(seed >> 24);
    }
}

static inline void boot(void)
{
    sim_options o;
    sim_default_options(&o);
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);
    assert_int_equal(o.background_every, POLL_EVERY);
    memset(&S, 0, sizeof S);
    transfer_register(TEST_TARGET, &test_sink);
    hal_can_frame f;
    while (sim_can_collect(&f)) {
    }
}

/* The transfer's answers (TransferAck, CommandReject) the firmware sent;
 * the periodic Heartbeat, Status and StatusExt skipped. */
static inline int answers(proto_msg *out, int max)
{
    int n = 0;
    hal_can_frame f;
    while (sim_can_collect(&f)) {
        proto_msg m;
        assert_int_equal(proto_decode(&f, &m), FW_OK);
        if (m.cmd == PROTO_HEARTBEAT || m.cmd == PROTO_STATUS || m.cmd == PROTO_STATUS_EXT) {
            continue;
        }
        if (n < max) {
            out[n] = m;
        }
        n++;
    }
    return n;
}

static inline void put_frame(const hal_can_frame *f)
{
    assert_true(sim_can_inject(f));
}

static inline void put(const proto_msg *m)
{
    hal_can_frame f;
    assert_int_equal(proto_encode(m, &f), 0);
    put_frame(&f);
}

/* Runs the polls that handle everything queued (8 frames per poll). */
static inline void settle(void)
{
    sim_run(POLL_EVERY * 10);
}

static inline proto_msg control_msg(unsigned op, unsigned target, uint32_t len, uint32_t crc)
{
    proto_msg m = {.cmd = PROTO_TRANSFER_CONTROL, .node = NODE};
    m.u.xfer_control = (proto_xfer_control){(uint8_t)op, (uint8_t)target, len, crc, 0};
    return m;
}

static inline proto_msg data_msg(const uint8_t *d, uint32_t len, uint32_t seg)
{
    proto_msg m = {.cmd = PROTO_TRANSFER_DATA, .node = NODE};
    m.u.xfer_data.segment = (uint16_t)seg;
    for (uint32_t i = 0; i < 6; i++) {
        m.u.xfer_data.data[i] = seg * 6 + i < len ? d[seg * 6 + i] : 0;
    }
    return m;
}

/* Sends m, expects exactly one answer: a TransferAck (returned). */
static inline proto_xfer_ack ack_of(const proto_msg *m)
{
    put(m);
    settle();
    proto_msg a[8];
    int n = answers(a, 8);
    for (int i = 0; i < n && i < 8; i++) {
        if (n != 1) {
            print_message("answer %d: %s\n", i, proto_cmd_name(a[i].cmd));
        }
    }
    assert_int_equal(n, 1);
    if (a[0].cmd == PROTO_COMMAND_REJECT) {
        fail_msg("rejected: command 0x%02x reason %u", a[0].u.answer.command, a[0].u.answer.reason);
    }
    assert_int_equal(a[0].cmd, PROTO_TRANSFER_ACK);
    assert_int_equal(a[0].node, NODE);
    return a[0].u.xfer_ack;
}

static inline void expect_reject_frame(const hal_can_frame *f, unsigned cmd, fw_status reason)
{
    transfer_status before, after;
    transfer_get(&before);
    test_sink_state s0 = S;
    put_frame(f);
    settle();
    proto_msg a[8];
    assert_int_equal(answers(a, 8), 1);
    assert_int_equal(a[0].cmd, PROTO_COMMAND_REJECT);
    assert_int_equal(a[0].u.answer.command, cmd);
    assert_int_equal(a[0].u.answer.reason, reason);
    transfer_get(&after);
    assert_memory_equal(&before, &after, sizeof before);
    assert_int_equal(S.begins, s0.begins);
    assert_int_equal(S.writes, s0.writes);
    assert_int_equal(S.commits, s0.commits);
    assert_int_equal(S.aborts, s0.aborts);
}

static inline void expect_reject(const proto_msg *m, fw_status reason)
{
    hal_can_frame f;
    assert_int_equal(proto_encode(m, &f), 0);
    expect_reject_frame(&f, m->cmd, reason);
}

static inline void begin(const uint8_t *d, uint32_t len)
{
    proto_msg b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, len, cfg_store_crc32(0, d, len));
    proto_xfer_ack a = ack_of(&b);
    assert_int_equal(a.state, TRANSFER_RECEIVING);
    assert_int_equal(a.target, TEST_TARGET);
    assert_int_equal(a.next_segment, 0);
    assert_int_equal(a.window, TRANSFER_WINDOW);
}

static inline uint32_t nseg(uint32_t len)
{
    return (len + 5) / 6;
}

/* Sends segments [from, to) (one window at most) and returns the ack. */
static inline proto_xfer_ack window(const uint8_t *d, uint32_t len, uint32_t from, uint32_t to)
{
    for (uint32_t s = from; s < to; s++) {
        proto_msg m = data_msg(d, len, s);
        put(&m);
    }
    settle();
    proto_msg a[8];
    assert_int_equal(answers(a, 8), 1);
    assert_int_equal(a[0].cmd, PROTO_TRANSFER_ACK);
    return a[0].u.xfer_ack;
}

/* All segments, window by window, each acknowledged with the next. */
static inline void send_all(const uint8_t *d, uint32_t len)
{
    uint32_t n = nseg(len);
    for (uint32_t s = 0; s < n; s += TRANSFER_WINDOW) {
        uint32_t e = s + TRANSFER_WINDOW < n ? s + TRANSFER_WINDOW : n;
        proto_xfer_ack a = window(d, len, s, e);
        assert_int_equal(a.state, TRANSFER_RECEIVING);
        assert_int_equal(a.next_segment, e);
    }
}

static inline proto_xfer_ack end(void)
{
    proto_msg e = control_msg(PROTO_XFER_END, 0, 0, 0);
    return ack_of(&e);
}

static inline void full_transfer(const uint8_t *d, uint32_t len)
{
    begin(d, len);
    send_all(d, len);
    proto_xfer_ack a = end();
    assert_int_equal(a.state, TRANSFER_COMPLETE);
    assert_int_equal(a.error, TRANSFER_ERR_NONE);
    assert_int_equal(S.content_len, len);
    assert_memory_equal(S.content, d, len);
}

#endif
