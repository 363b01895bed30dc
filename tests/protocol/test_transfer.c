/* The block transfer (firmware/proto/transfer.c behind TransferControl,
 * TransferData, TransferAck in firmware/app/protocol.c) on the simulated board,
 * with a RAM test sink for target TEST_TARGET that records every call and
 * can be told to fail:
 *   - the codec: the byte layout, reserved bits, Op and Target rules;
 *   - a whole transfer: one ack per window, the sink's writes in increasing
 *     offsets in 72-byte blocks, the content and the commit;
 *   - a lost frame (gap) answered once with the expected segment, then
 *     silent; the resend from there completes it; a duplicate is answered
 *     and not written again;
 *   - End with a wrong total CRC, End before all bytes: refused (error
 *     ack), the sink's commit not called, its abort called, the previous
 *     content kept; a sink that fails a write or refuses the commit;
 *   - Abort mid-way; a second Begin after it works; Begin while one is in
 *     progress (WrongState, the first goes on); Begin while the drive runs
 *     (WrongState), Enable while receiving (WrongState); an unknown target,
 *     length 0 or too long (OutOfRange); the sink's own refusal;
 *   - the timeout: still receiving just before TRANSFER_TIMEOUT_MS, ended
 *     (error ack, the sink aborted) just after;
 *   - malformed frames (length, RTR, reserved bits, the padding, a segment
 *     beyond the end, broadcast): CommandReject, nothing changed;
 *   - the protocol restarting mid-transfer aborts it; the drive started
 *     behind the protocol's back ends it before the next write (Drive);
 *   - the host side (host-sim/feederctl/transfer_host.c) against the firmware in
 *     process: a whole upload; with frames and acks lost on the way (it
 *     resends and queries); a node that never answers (no answer, in time);
 *     a refusal reported with its reason; the largest transfer (65535
 *     segments) into host-sim's scratch target, and one byte more refused. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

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

static fw_status ts_begin(uint32_t total_len, uint32_t total_crc32)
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

static fw_status ts_write(uint32_t offset, const uint8_t *data, uint32_t len)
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

static fw_status ts_commit(void)
{
    S.commits++;
    if (S.commit_result != FW_OK) {
        return S.commit_result;
    }
    memcpy(S.content, S.staged, S.len);
    S.content_len = S.len;
    return FW_OK;
}

static void ts_abort(void)
{
    S.aborts++;
}

static const transfer_sink test_sink = {ts_begin, ts_write, ts_commit, ts_abort};

/* ---- helpers ---- */

static uint8_t data_a[CAP], data_b[CAP];

static void fill_random(uint8_t *d, uint32_t n, uint32_t seed)
{
    for (uint32_t i = 0; i < n; i++) {
        seed = seed * 1664525u + 1013904223u;
        d[i] = (uint8_t)(seed >> 24);
    }
}

static void boot(void)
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
static int answers(proto_msg *out, int max)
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

static void put_frame(const hal_can_frame *f)
{
    assert_true(sim_can_inject(f));
}

static void put(const proto_msg *m)
{
    hal_can_frame f;
    assert_int_equal(proto_encode(m, &f), 0);
    put_frame(&f);
}

/* Runs the polls that handle everything queued (8 frames per poll). */
static void settle(void)
{
    sim_run(POLL_EVERY * 10);
}

static proto_msg control_msg(unsigned op, unsigned target, uint32_t len, uint32_t crc)
{
    proto_msg m = {.cmd = PROTO_TRANSFER_CONTROL, .node = NODE};
    m.u.xfer_control = (proto_xfer_control){(uint8_t)op, (uint8_t)target, len, crc, 0};
    return m;
}

static proto_msg data_msg(const uint8_t *d, uint32_t len, uint32_t seg)
{
    proto_msg m = {.cmd = PROTO_TRANSFER_DATA, .node = NODE};
    m.u.xfer_data.segment = (uint16_t)seg;
    for (uint32_t i = 0; i < 6; i++) {
        m.u.xfer_data.data[i] = seg * 6 + i < len ? d[seg * 6 + i] : 0;
    }
    return m;
}

/* Sends m, expects exactly one answer: a TransferAck (returned). */
static proto_xfer_ack ack_of(const proto_msg *m)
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

static void expect_reject_frame(const hal_can_frame *f, unsigned cmd, fw_status reason)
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

static void expect_reject(const proto_msg *m, fw_status reason)
{
    hal_can_frame f;
    assert_int_equal(proto_encode(m, &f), 0);
    expect_reject_frame(&f, m->cmd, reason);
}

static void begin(const uint8_t *d, uint32_t len)
{
    proto_msg b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, len, cfg_store_crc32(0, d, len));
    proto_xfer_ack a = ack_of(&b);
    assert_int_equal(a.state, TRANSFER_RECEIVING);
    assert_int_equal(a.target, TEST_TARGET);
    assert_int_equal(a.next_segment, 0);
    assert_int_equal(a.window, TRANSFER_WINDOW);
}

static uint32_t nseg(uint32_t len)
{
    return (len + 5) / 6;
}

/* Sends segments [from, to) (one window at most) and returns the ack. */
static proto_xfer_ack window(const uint8_t *d, uint32_t len, uint32_t from, uint32_t to)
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
static void send_all(const uint8_t *d, uint32_t len)
{
    uint32_t n = nseg(len);
    for (uint32_t s = 0; s < n; s += TRANSFER_WINDOW) {
        uint32_t e = s + TRANSFER_WINDOW < n ? s + TRANSFER_WINDOW : n;
        proto_xfer_ack a = window(d, len, s, e);
        assert_int_equal(a.state, TRANSFER_RECEIVING);
        assert_int_equal(a.next_segment, e);
    }
}

static proto_xfer_ack end(void)
{
    proto_msg e = control_msg(PROTO_XFER_END, 0, 0, 0);
    return ack_of(&e);
}

static void full_transfer(const uint8_t *d, uint32_t len)
{
    begin(d, len);
    send_all(d, len);
    proto_xfer_ack a = end();
    assert_int_equal(a.state, TRANSFER_COMPLETE);
    assert_int_equal(a.error, TRANSFER_ERR_NONE);
    assert_int_equal(S.content_len, len);
    assert_memory_equal(S.content, d, len);
}

/* ---- the codec ---- */

static void test_codec_layout(void **state)
{
    (void)state;
    proto_msg m = control_msg(PROTO_XFER_BEGIN, 15, 0x123456, 0xA1B2C3D4);
    hal_can_frame f;
    assert_int_equal(proto_encode(&m, &f), 0);
    const uint8_t begin_bytes[8] = {0xF1, 0x56, 0x34, 0x12, 0xD4, 0xC3, 0xB2, 0xA1};
    assert_int_equal(f.id, 0x29);
    assert_int_equal(f.len, 8);
    assert_memory_equal(f.data, begin_bytes, 8);
    proto_msg d = {.cmd = PROTO_TRANSFER_DATA, .node = 2};
    d.u.xfer_data = (proto_xfer_data){0x0302, {1, 2, 3, 4, 5, 6}};
    assert_int_equal(proto_encode(&d, &f), 0);
    const uint8_t data_bytes[8] = {0x02, 0x03, 1, 2, 3, 4, 5, 6};
    assert_int_equal(f.id, 0x4A);
    assert_memory_equal(f.data, data_bytes, 8);
    proto_msg k = {.cmd = PROTO_TRANSFER_ACK, .node = 1};
    k.u.xfer_ack = (proto_xfer_ack){3, 14, 0x0201, 2, 9, 12};
    assert_int_equal(proto_encode(&k, &f), 0);
    const uint8_t ack_bytes[8] = {3, 14, 0x01, 0x02, 2, 9, 12, 0};
    assert_int_equal(f.id, 0x38);
    assert_memory_equal(f.data, ack_bytes, 8);

    /* decode: Op 0 and 5..15, a Target or fields with End/Abort/Query,
     * an Ack's State above 3 or byte 7 set */
    proto_msg out;
    for (unsigned b0 = 0; b0 < 256; b0++) {
        hal_can_frame c = {.id = 0x29, .len = 8, .data = {(uint8_t)b0}};
        unsigned op = b0 & 15, target = b0 >> 4;
        bool ok = op == 1 || (op >= 2 && op <= 4 && target == 0);
        assert_int_equal(proto_decode(&c, &out), ok ? FW_OK : FW_BAD_VALUE);
    }
    for (unsigned op = 2; op <= 4; op++) {
        for (unsigned byte = 1; byte < 8; byte++) {
            hal_can_frame c = {.id = 0x29, .len = 8, .data = {(uint8_t)op}};
            c.data[byte] = 0x40;
            assert_int_equal(proto_decode(&c, &out), FW_BAD_VALUE);
        }
    }
    hal_can_frame a = {.id = 0x38, .len = 8, .data = {4}};
    assert_int_equal(proto_decode(&a, &out), FW_BAD_VALUE);
    a.data[0] = 3;
    a.data[7] = 1;
    assert_int_equal(proto_decode(&a, &out), FW_BAD_VALUE);
    /* encode refuses what does not fit, frame untouched */
    hal_can_frame u = {.id = 0x5A5, .len = 3};
    proto_msg bad = control_msg(0, 0, 0, 0);
    assert_int_equal(proto_encode(&bad, &u), -1);
    bad = control_msg(5, 0, 0, 0);
    assert_int_equal(proto_encode(&bad, &u), -1);
    bad = control_msg(PROTO_XFER_BEGIN, 16, 1, 0);
    assert_int_equal(proto_encode(&bad, &u), -1);
    bad = control_msg(PROTO_XFER_BEGIN, 1, 0x1000000, 0);
    assert_int_equal(proto_encode(&bad, &u), -1);
    bad = control_msg(PROTO_XFER_END, 1, 0, 0);
    assert_int_equal(proto_encode(&bad, &u), -1);
    bad = control_msg(PROTO_XFER_QUERY, 0, 0, 1);
    assert_int_equal(proto_encode(&bad, &u), -1);
    proto_msg ba = {.cmd = PROTO_TRANSFER_ACK, .node = 1};
    ba.u.xfer_ack.state = 4;
    assert_int_equal(proto_encode(&ba, &u), -1);
    assert_int_equal(u.id, 0x5A5);
    assert_int_equal(u.len, 3);
}

/* ---- the exchange ---- */

static void test_whole_transfer(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 1000; /* 167 segments: 13 full windows and a partial one, the last segment 4 bytes */
    fill_random(data_a, len, 1);
    full_transfer(data_a, len);
    assert_int_equal(S.begins, 1);
    assert_int_equal(S.commits, 1);
    assert_int_equal(S.aborts, 0);
    /* blocks of 72 bytes at multiples of 72, the last one shorter */
    assert_int_equal(S.writes, (int)((len + TRANSFER_BLOCK_BYTES - 1) / TRANSFER_BLOCK_BYTES));
    for (int i = 0; i < S.writes; i++) {
        assert_int_equal(S.write_off[i], (uint32_t)i * TRANSFER_BLOCK_BYTES);
        uint32_t want = len - S.write_off[i] < TRANSFER_BLOCK_BYTES ? len - S.write_off[i] : TRANSFER_BLOCK_BYTES;
        assert_int_equal(S.write_len[i], want);
    }
    /* a Query after it: complete; a second whole transfer replaces it */
    proto_msg q = control_msg(PROTO_XFER_QUERY, 0, 0, 0);
    proto_xfer_ack a = ack_of(&q);
    assert_int_equal(a.state, TRANSFER_COMPLETE);
    assert_int_equal(a.next_segment, nseg(len));
    fill_random(data_b, 6, 2);
    full_transfer(data_b, 6); /* one segment */
    assert_int_equal(S.commits, 2);
}

static void test_gap_retried(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 500;
    fill_random(data_a, len, 3);
    begin(data_a, len);
    proto_xfer_ack a = window(data_a, len, 0, 12);
    assert_int_equal(a.next_segment, 12);
    /* segment 15 lost: 12..14 stored, 16 answered (next 15), 17..23 silent */
    for (uint32_t s = 12; s < 24; s++) {
        if (s == 15) {
            continue;
        }
        proto_msg m = data_msg(data_a, len, s);
        put(&m);
    }
    settle();
    proto_msg out[8];
    assert_int_equal(answers(out, 8), 1);
    assert_int_equal(out[0].cmd, PROTO_TRANSFER_ACK);
    assert_int_equal(out[0].u.xfer_ack.state, TRANSFER_RECEIVING);
    assert_int_equal(out[0].u.xfer_ack.next_segment, 15);
    int writes = S.writes;
    /* the host resends from 15 */
    a = window(data_a, len, 15, 24);
    assert_int_equal(a.next_segment, 24);
    assert_int_equal(S.writes, writes + 1);
    for (uint32_t s = 24; s < nseg(len); s += 12) {
        uint32_t e = s + 12 < nseg(len) ? s + 12 : nseg(len);
        a = window(data_a, len, s, e);
        assert_int_equal(a.next_segment, e);
    }
    a = end();
    assert_int_equal(a.state, TRANSFER_COMPLETE);
    assert_memory_equal(S.content, data_a, len);
}

static void test_duplicate_not_rewritten(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 300;
    fill_random(data_a, len, 4);
    begin(data_a, len);
    proto_xfer_ack a = window(data_a, len, 0, 12);
    assert_int_equal(a.next_segment, 12);
    int writes = S.writes;
    /* the ack was lost: the host sends the window again (with other
     * bytes, to show they are not written) */
    fill_random(data_b, len, 5);
    for (uint32_t s = 0; s < 12; s++) {
        proto_msg m = data_msg(data_b, len, s);
        put(&m);
    }
    settle();
    proto_msg out[8];
    assert_int_equal(answers(out, 8), 1); /* answered once */
    assert_int_equal(out[0].cmd, PROTO_TRANSFER_ACK);
    assert_int_equal(out[0].u.xfer_ack.next_segment, 12);
    assert_int_equal(S.writes, writes);
    transfer_status t;
    transfer_get(&t);
    assert_int_equal(t.crc, cfg_store_crc32(0, data_a, 72));
    for (uint32_t s = 12; s < nseg(len); s += 12) {
        uint32_t e = s + 12 < nseg(len) ? s + 12 : nseg(len);
        a = window(data_a, len, s, e);
        assert_int_equal(a.next_segment, e);
    }
    a = end();
    assert_int_equal(a.state, TRANSFER_COMPLETE);
    assert_memory_equal(S.content, data_a, len);
}

static void test_wrong_crc_and_truncated(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 200;
    fill_random(data_a, len, 6);
    full_transfer(data_a, len); /* the previous content */
    fill_random(data_b, len, 7);
    /* the total CRC of other bytes */
    proto_msg b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, len, cfg_store_crc32(0, data_a, len));
    assert_int_equal(ack_of(&b).state, TRANSFER_RECEIVING);
    send_all(data_b, len);
    proto_xfer_ack a = end();
    assert_int_equal(a.state, TRANSFER_ERROR);
    assert_int_equal(a.error, TRANSFER_ERR_CRC);
    assert_int_equal(S.commits, 1);
    assert_int_equal(S.aborts, 1);
    assert_memory_equal(S.content, data_a, len);
    /* End before all bytes */
    begin(data_b, len);
    (void)window(data_b, len, 0, 12);
    a = end();
    assert_int_equal(a.state, TRANSFER_ERROR);
    assert_int_equal(a.error, TRANSFER_ERR_TRUNCATED);
    assert_int_equal(S.commits, 1);
    assert_int_equal(S.aborts, 2);
    assert_memory_equal(S.content, data_a, len);
    /* Data and End after the error: WrongState */
    proto_msg d = data_msg(data_b, len, 12);
    expect_reject(&d, FW_WRONG_STATE);
    proto_msg e = control_msg(PROTO_XFER_END, 0, 0, 0);
    expect_reject(&e, FW_WRONG_STATE);
    /* and it works again */
    full_transfer(data_b, len);
}

static void test_sink_failures(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 400;
    fill_random(data_a, len, 8);
    full_transfer(data_a, len);
    fill_random(data_b, len, 9);
    /* a write fails: error with the sink's reason, abort */
    S.fail_write_at = S.writes + 2;
    begin(data_b, len);
    (void)window(data_b, len, 0, 12);
    proto_xfer_ack a = window(data_b, len, 12, 24);
    assert_int_equal(a.state, TRANSFER_ERROR);
    assert_int_equal(a.error, TRANSFER_ERR_WRITE);
    assert_int_equal(a.detail, FW_STORAGE);
    assert_int_equal(S.aborts, 1);
    S.fail_write_at = 0;
    /* the commit refuses the content */
    S.commit_result = FW_BAD_VALUE;
    begin(data_b, len);
    send_all(data_b, len);
    a = end();
    assert_int_equal(a.state, TRANSFER_ERROR);
    assert_int_equal(a.error, TRANSFER_ERR_COMMIT);
    assert_int_equal(a.detail, FW_BAD_VALUE);
    assert_int_equal(S.aborts, 2);
    assert_memory_equal(S.content, data_a, len);
    S.commit_result = FW_OK;
    /* the sink's begin refuses: its reason, nothing changes */
    S.begin_result = FW_STORAGE;
    proto_msg b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, len, 0);
    test_sink_state s0 = S;
    put(&b);
    settle();
    proto_msg out[4];
    assert_int_equal(answers(out, 4), 1);
    assert_int_equal(out[0].cmd, PROTO_COMMAND_REJECT);
    assert_int_equal(out[0].u.answer.reason, FW_STORAGE);
    assert_int_equal(S.begins, s0.begins + 1);
    assert_false(transfer_receiving());
}

static void test_abort_and_begin_again(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 300;
    fill_random(data_a, len, 10);
    begin(data_a, len);
    (void)window(data_a, len, 0, 12);
    proto_msg ab = control_msg(PROTO_XFER_ABORT, 0, 0, 0);
    proto_xfer_ack a = ack_of(&ab);
    assert_int_equal(a.state, TRANSFER_IDLE);
    assert_int_equal(a.error, TRANSFER_ERR_ABORTED);
    assert_int_equal(S.aborts, 1);
    assert_int_equal(S.commits, 0);
    proto_msg d = data_msg(data_a, len, 12);
    expect_reject(&d, FW_WRONG_STATE);
    /* an Abort with nothing in progress: answered, nothing called */
    a = ack_of(&ab);
    assert_int_equal(a.state, TRANSFER_IDLE);
    assert_int_equal(S.aborts, 1);
    full_transfer(data_a, len);
    assert_int_equal(S.begins, 2);
}

static void test_begin_refusals(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 300;
    fill_random(data_a, len, 11);
    proto_msg b = control_msg(PROTO_XFER_BEGIN, 13, len, 0); /* no sink */
    expect_reject(&b, FW_OUT_OF_RANGE);
    b = control_msg(PROTO_XFER_BEGIN, 0, len, 0);
    expect_reject(&b, FW_OUT_OF_RANGE);
    b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, 0, 0);
    expect_reject(&b, FW_OUT_OF_RANGE);
    b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, TRANSFER_MAX_BYTES + 1, 0);
    expect_reject(&b, FW_OUT_OF_RANGE);
    /* while one is in progress: refused, the first goes on */
    begin(data_a, len);
    (void)window(data_a, len, 0, 12);
    b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, 100, 0);
    expect_reject(&b, FW_WRONG_STATE);
    /* Enable while receiving: WrongState, the drive stays off */
    proto_msg sd = {.cmd = PROTO_SET_DRIVE, .node = NODE};
    sd.u.set_drive = (proto_set_drive){1500, 25000, 0};
    put(&sd);
    settle();
    proto_msg out[4];
    assert_int_equal(answers(out, 4), 1);
    assert_int_equal(out[0].cmd, PROTO_COMMAND_ACK);
    proto_msg en = {.cmd = PROTO_ENABLE, .node = NODE};
    en.u.enable.run = PROTO_RUN_START;
    expect_reject(&en, FW_WRONG_STATE);
    sup_status st;
    sup_get_status(&st);
    assert_int_equal(st.state, SUP_IDLE);
    send_all(data_a, len);
    (void)answers(out, 4);
    proto_xfer_ack a = end();
    assert_int_equal(a.state, TRANSFER_COMPLETE);
    /* while the drive runs: WrongState, the sink not asked */
    put(&en);
    settle();
    assert_int_equal(answers(out, 4), 1);
    assert_int_equal(out[0].cmd, PROTO_COMMAND_ACK);
    sim_run(TICK_HZ / 5);
    sup_get_status(&st);
    assert_true(st.state == SUP_RAMPING || st.state == SUP_RUNNING);
    b = control_msg(PROTO_XFER_BEGIN, TEST_TARGET, len, 0);
    expect_reject(&b, FW_WRONG_STATE);
}

static void test_timeout(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 300;
    fill_random(data_a, len, 12);
    begin(data_a, len);
    (void)window(data_a, len, 0, 12);
    /* silent until just before the timeout (from the last frame) */
    sim_run((uint64_t)TICK_HZ * TRANSFER_TIMEOUT_MS / 1000 - POLL_EVERY * 12);
    proto_msg out[4];
    assert_int_equal(answers(out, 4), 0);
    assert_true(transfer_receiving());
    assert_int_equal(S.aborts, 0);
    sim_run(POLL_EVERY * 4);
    assert_int_equal(answers(out, 4), 1);
    assert_int_equal(out[0].cmd, PROTO_TRANSFER_ACK);
    assert_int_equal(out[0].u.xfer_ack.state, TRANSFER_ERROR);
    assert_int_equal(out[0].u.xfer_ack.error, TRANSFER_ERR_TIMEOUT);
    assert_int_equal(S.aborts, 1);
    assert_int_equal(S.commits, 0);
    sim_run(TICK_HZ);
    assert_int_equal(answers(out, 4), 0); /* reported once */
    /* frames keep it alive: 0.3 s apart for 2 s */
    begin(data_a, len);
    for (uint32_t s = 0; s < 7; s++) {
        sim_run(TICK_HZ * 3 / 10);
        proto_msg q = control_msg(PROTO_XFER_QUERY, 0, 0, 0);
        assert_int_equal(ack_of(&q).state, TRANSFER_RECEIVING);
    }
}

static void test_malformed_frames_change_nothing(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 100; /* 17 segments, the last one 4 bytes */
    fill_random(data_a, len, 13);
    begin(data_a, len);
    (void)window(data_a, len, 0, 12);
    proto_msg d = data_msg(data_a, len, 12);
    hal_can_frame f;
    assert_int_equal(proto_encode(&d, &f), 0);
    for (uint8_t l = 0; l < 8; l++) {
        hal_can_frame g = f;
        g.len = l;
        expect_reject_frame(&g, PROTO_TRANSFER_DATA, FW_BAD_LENGTH);
    }
    hal_can_frame r = f;
    r.flags = HAL_CAN_FLAG_RTR;
    expect_reject_frame(&r, PROTO_TRANSFER_DATA, FW_BAD_LENGTH);
    proto_msg q = control_msg(PROTO_XFER_QUERY, 0, 0, 0);
    assert_int_equal(proto_encode(&q, &f), 0);
    f.len = 1;
    expect_reject_frame(&f, PROTO_TRANSFER_CONTROL, FW_BAD_LENGTH);
    hal_can_frame c = {.id = proto_id(NODE, PROTO_TRANSFER_CONTROL), .len = 8, .data = {0x24}}; /* Query + target */
    expect_reject_frame(&c, PROTO_TRANSFER_CONTROL, FW_BAD_VALUE);
    c.data[0] = 0x05;
    expect_reject_frame(&c, PROTO_TRANSFER_CONTROL, FW_BAD_VALUE);
    c.data[0] = 0x02; /* End with a stray byte */
    c.data[7] = 1;
    expect_reject_frame(&c, PROTO_TRANSFER_CONTROL, FW_BAD_VALUE);
    /* a segment beyond the end; the last one's padding not zero */
    proto_msg beyond = data_msg(data_a, len, 17);
    expect_reject(&beyond, FW_OUT_OF_RANGE);
    proto_msg last = data_msg(data_a, len, 16);
    last.u.xfer_data.data[5] = 0x80;
    expect_reject(&last, FW_BAD_VALUE);
    /* broadcast: refused */
    proto_msg bd = data_msg(data_a, len, 12);
    bd.node = 0;
    expect_reject(&bd, FW_BAD_VALUE);
    proto_msg bq = control_msg(PROTO_XFER_QUERY, 0, 0, 0);
    bq.node = 0;
    expect_reject(&bq, FW_BAD_VALUE);
    /* another node's: ignored */
    proto_msg other = data_msg(data_a, len, 12);
    other.node = 2;
    assert_int_equal(proto_encode(&other, &f), 0);
    assert_false(sim_can_inject(&f)); /* the acceptance filter */
    protocol_handle(&f);              /* and the handler, past it */
    settle();
    proto_msg out[4];
    assert_int_equal(answers(out, 4), 0);
    /* nothing of that changed the transfer: it completes */
    proto_xfer_ack a = window(data_a, len, 12, 17);
    assert_int_equal(a.next_segment, 17);
    a = end();
    assert_int_equal(a.state, TRANSFER_COMPLETE);
    assert_memory_equal(S.content, data_a, len);
}

/* The drive started behind the protocol's back (a scenario, a local
 * command): the next block is not written, the transfer ends (Drive). */
static void test_drive_started_mid_transfer(void **state)
{
    (void)state;
    boot();
    fill_random(data_a, 300, 18);
    begin(data_a, 300);
    (void)window(data_a, 300, 0, 12);
    int writes = S.writes;
    assert_int_equal(sup_set_drive(1000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(TICK_HZ / 10);
    proto_msg out[8];
    (void)answers(out, 8);
    proto_xfer_ack a = window(data_a, 300, 12, 24);
    assert_int_equal(a.state, TRANSFER_ERROR);
    assert_int_equal(a.error, TRANSFER_ERR_DRIVE);
    assert_int_equal(S.writes, writes);
    assert_int_equal(S.aborts, 1);
    assert_int_equal(S.commits, 0);
}

static void test_protocol_restart_aborts(void **state)
{
    (void)state;
    boot();
    fill_random(data_a, 300, 14);
    begin(data_a, 300);
    (void)window(data_a, 300, 0, 12);
    protocol_init();
    assert_false(transfer_receiving());
    assert_int_equal(S.aborts, 1);
    assert_int_equal(S.commits, 0);
}

/* ---- the host side (transfer_host.c) against the firmware, in process ---- */

typedef struct {
    int drop_data_every; /* drop every n-th TransferData (0: none) */
    int drop_acks;       /* drop the next n TransferAcks */
    int mute;            /* the node never answers */
    int data_frames;
    hal_can_frame pending[64];
    int npending, head;
} sim_link;

static int link_send(void *ctx, const hal_can_frame *f)
{
    sim_link *l = ctx;
    if (proto_id_cmd(f->id) == PROTO_TRANSFER_DATA && l->drop_data_every &&
        ++l->data_frames % l->drop_data_every == 0) {
        return 0; /* lost on the bus */
    }
    if (!l->mute) {
        assert_true(sim_can_inject(f));
    }
    return 0;
}

static int link_recv(void *ctx, hal_can_frame *f, int timeout_ms)
{
    sim_link *l = ctx;
    uint64_t until = sim_ticks() + (uint64_t)timeout_ms * TICK_HZ / 1000;
    for (;;) {
        while (sim_can_collect(f)) {
            if (l->mute) {
                continue;
            }
            if (proto_id_cmd(f->id) == PROTO_TRANSFER_ACK && l->drop_acks > 0) {
                l->drop_acks--;
                continue;
            }
            return 1;
        }
        if (sim_ticks() >= until) {
            return 0;
        }
        sim_run(POLL_EVERY);
    }
}

/* A link whose answers stop (every TransferAck lost) after n sends. */
static sim_link *half_link;
static int sends_before_deaf;
static int deaf_after_send(void *ctx, const hal_can_frame *f)
{
    if (sends_before_deaf-- == 0) {
        half_link->drop_acks = 1000000;
    }
    return link_send(ctx, f);
}

static double link_now(void *ctx)
{
    (void)ctx;
    return sim_time();
}

static int progress_calls;
static uint32_t progress_last;
static void on_progress(void *user, uint32_t done, uint32_t total)
{
    (void)user;
    assert_true(done >= progress_last || done < total);
    assert_true(done <= total);
    progress_last = done;
    progress_calls++;
}

static void test_host_upload(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 5000;
    fill_random(data_a, len, 15);
    sim_link l = {0};
    xfer_io io = {&l, link_send, link_recv, link_now};
    xfer_options o;
    xfer_default_options(&o, TEST_TARGET);
    o.progress = on_progress;
    progress_calls = 0;
    progress_last = 0;
    xfer_result r;
    assert_int_equal(xfer_upload(&io, &o, data_a, len, &r), XFER_OK);
    assert_int_equal(r.crc32, cfg_store_crc32(0, data_a, len));
    assert_int_equal(S.content_len, len);
    assert_memory_equal(S.content, data_a, len);
    assert_int_equal(r.resends, 0);
    assert_int_equal(r.queries, 0);
    assert_int_equal(r.frames_sent, nseg(len));
    assert_int_equal(progress_calls, (int)((nseg(len) + 11) / 12));
    assert_int_equal(progress_last, len);
    printf("host upload in process: %s\n", r.msg);

    /* lossy: every 29th data frame and two acks lost */
    fill_random(data_b, len, 16);
    l = (sim_link){.drop_data_every = 29, .drop_acks = 2};
    assert_int_equal(xfer_upload(&io, &o, data_b, len, &r), XFER_OK);
    assert_memory_equal(S.content, data_b, len);
    assert_true(r.resends > 0);
    assert_true(r.queries >= 1);
    printf("host upload, lossy: %s\n", r.msg);

    /* a refusal: the reason, nothing written */
    int commits = S.commits;
    o.target = 13; /* no sink */
    l = (sim_link){0};
    assert_int_equal(xfer_upload(&io, &o, data_a, len, &r), XFER_REJECTED);
    assert_int_equal(r.reject_reason, FW_OUT_OF_RANGE);
    assert_int_equal(S.commits, commits);

    /* a node that never answers: no answer, within the Begin wait */
    o.target = TEST_TARGET;
    l = (sim_link){.mute = 1};
    double t0 = sim_time();
    assert_int_equal(xfer_upload(&io, &o, data_a, len, &r), XFER_NO_ANSWER);
    assert_true(sim_time() - t0 < (o.max_queries + 2) * o.ack_timeout_ms / 1000.0);
    /* the feeder's answers stop reaching the host mid-way: the host gives
     * up and sends Abort, so the feeder is not left receiving */
    l = (sim_link){0};
    o.max_queries = 2;
    xfer_io half = io;
    half_link = &l;
    half.send = deaf_after_send;
    sends_before_deaf = 40;
    int aborts = S.aborts;
    assert_int_equal(xfer_upload(&half, &o, data_a, len, &r), XFER_NO_ANSWER);
    sim_run(POLL_EVERY * 4);
    assert_int_equal(S.aborts, aborts + 1);
    assert_false(transfer_receiving());
    o.max_queries = 5;
    /* bad arguments: nothing sent */
    assert_int_equal(xfer_upload(&io, &o, data_a, 0, &r), XFER_BAD_ARGS);
}

/* The largest transfer: 65535 segments, the last ack naming segment 65535
 * (the end); one byte more is refused before anything is sent. */
static void test_host_upload_largest(void **state)
{
    (void)state;
    boot();
    transfer_register(TRANSFER_TARGET_SCRATCH, scratch_sink());
    static uint8_t big[TRANSFER_MAX_BYTES + 1];
    fill_random(big, sizeof big, 17);
    sim_link l = {0};
    xfer_io io = {&l, link_send, link_recv, link_now};
    xfer_options o;
    xfer_default_options(&o, TRANSFER_TARGET_SCRATCH);
    xfer_result r;
    assert_int_equal(xfer_upload(&io, &o, big, TRANSFER_MAX_BYTES, &r), XFER_OK);
    uint32_t n;
    const uint8_t *c = scratch_content(&n);
    assert_int_equal(n, TRANSFER_MAX_BYTES);
    assert_memory_equal(c, big, TRANSFER_MAX_BYTES);
    assert_int_equal(r.frames_sent, TRANSFER_MAX_SEGMENTS);
    transfer_status t;
    transfer_get(&t);
    assert_int_equal(t.next_segment, 65535);
    assert_int_equal(xfer_upload(&io, &o, big, TRANSFER_MAX_BYTES + 1, &r), XFER_BAD_ARGS);
    /* and the feeder refuses such a Begin itself */
    proto_msg b = control_msg(PROTO_XFER_BEGIN, TRANSFER_TARGET_SCRATCH, TRANSFER_MAX_BYTES + 1, 0);
    expect_reject(&b, FW_OUT_OF_RANGE);
    transfer_register(TRANSFER_TARGET_SCRATCH, NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_codec_layout),
        cmocka_unit_test(test_whole_transfer),
        cmocka_unit_test(test_gap_retried),
        cmocka_unit_test(test_duplicate_not_rewritten),
        cmocka_unit_test(test_wrong_crc_and_truncated),
        cmocka_unit_test(test_sink_failures),
        cmocka_unit_test(test_abort_and_begin_again),
        cmocka_unit_test(test_begin_refusals),
        cmocka_unit_test(test_timeout),
        cmocka_unit_test(test_malformed_frames_change_nothing),
        cmocka_unit_test(test_drive_started_mid_transfer),
        cmocka_unit_test(test_protocol_restart_aborts),
        cmocka_unit_test(test_host_upload),
        cmocka_unit_test(test_host_upload_largest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
