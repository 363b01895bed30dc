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
 * The host side (feederctl's transfer_host.c): test_transfer_host.c. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "tests/protocol/transfer_sim.h"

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
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
