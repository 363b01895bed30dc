/* A node's serial on the bus (firmware/app/serial_addr.c, the handler's
 * NodeAssign in firmware/app/protocol.c, cfg_save_node_id) on the
 * simulated board:
 *   - DeviceInfo SERIAL_A / SERIAL_B carry hal_board_uid and the pairing
 *     check; the Identity page counts 17 pages; page 17 OutOfRange, the
 *     page byte's bits 5-7 BadValue;
 *   - Select + Assign with the node's whole serial: one CommandAck from
 *     the new id, which is in use at once (filters, Heartbeat) and stored
 *     (after a reset too);
 *   - any other serial, an Assign without a fresh Select (none, another
 *     serial's Select between, older than 1 s) is ignored without an
 *     answer and changes nothing (no flash write);
 *   - refused from the old id and nothing changed: an id of 0 or 64
 *     (OutOfRange), the drive running (WrongState), malformed frames;
 *   - only the id is stored: the stored record's other words as they were,
 *     unsaved RAM changes not saved;
 *   - a power cut at sampled words of the save: the old id or the new one,
 *     never anything else.
 * CPU: about 0.3 s (the power cuts: 91 saves). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "firmware/store/config_store.h"
#include "tests/protocol/proto_sim.h"

static proto_msg assign_msg(unsigned op, const uint8_t *bytes, unsigned node)
{
    proto_msg m = {.cmd = PROTO_NODE_ASSIGN, .node = PROTO_NODE_BROADCAST};
    m.u.node_assign.op = (uint8_t)op;
    memcpy(m.u.node_assign.serial, bytes, op == PROTO_ASSIGN_SELECT ? PROTO_SERIAL_A_BYTES : PROTO_SERIAL_B_BYTES);
    m.u.node_assign.node = (uint8_t)node;
    return m;
}

/* The answers the node sent (CommandAck, CommandReject, DeviceInfo), from
 * whichever id: a renumbered node's frames queued before the switch carry
 * the old one (proto_sim.h's collect expects one id). */
static int answers_any(proto_msg *out, int max)
{
    int k = 0;
    hal_can_frame f;
    while (sim_can_collect(&f)) {
        proto_msg m;
        assert_int_equal(proto_decode(&f, &m), FW_OK);
        bool answer = m.cmd == PROTO_COMMAND_ACK || m.cmd == PROTO_COMMAND_REJECT || m.cmd == PROTO_DEVICE_INFO;
        if (answer && k < max) {
            out[k++] = m;
        }
    }
    return k;
}

/* Select and Assign of serial to node, one poll each; the answers. */
static int assign(const uint8_t *serial, unsigned node, proto_msg *out, int max)
{
    drain();
    proto_msg sel = assign_msg(PROTO_ASSIGN_SELECT, serial, 0);
    inject(&sel);
    sim_run(POLL_EVERY);
    proto_msg as = assign_msg(PROTO_ASSIGN_ASSIGN, serial + PROTO_SERIAL_A_BYTES, node);
    inject(&as);
    sim_run(POLL_EVERY);
    return answers_any(out, max);
}

static int32_t stored_word(unsigned index)
{
    uint32_t w[CFG_STORE_MAX_WORDS];
    assert_true(cfg_store_load(w, CFG_STORE_MAX_WORDS) > (int)index + 1);
    return (int32_t)w[1 + index];
}

static void test_serial_pages(void **state)
{
    (void)state;
    boot();
    drain();
    proto_msg q = {.cmd = PROTO_INFO_REQUEST, .node = NODE};
    q.u.info_page = PROTO_INFO_IDENTITY;
    proto_msg id = exchange(&q, PROTO_DEVICE_INFO);
    assert_int_equal(id.u.info.p.identity.pages, 17);
    q.u.info_page = PROTO_INFO_SERIAL_A;
    proto_msg a = exchange(&q, PROTO_DEVICE_INFO);
    assert_int_equal(a.u.info.page, 15);
    assert_memory_equal(a.u.info.p.serial, g_hw.uid, 7);
    q.u.info_page = PROTO_INFO_SERIAL_B;
    proto_msg b = exchange(&q, PROTO_DEVICE_INFO);
    assert_int_equal(b.u.info.page, 16);
    assert_memory_equal(b.u.info.p.serial, g_hw.uid + 7, 5);
    uint16_t check = proto_serial_check(g_hw.uid);
    assert_int_equal(b.u.info.p.serial[5] | b.u.info.p.serial[6] << 8, check);
    /* the codec: the check is the CRC-32's low half of bytes 0..6 */
    const uint8_t zeros[7] = {0};
    assert_int_equal(proto_serial_check(zeros), 0xDF7Eu); /* zlib.crc32(bytes(7)) & 0xFFFF */
    q.u.info_page = 17;
    proto_msg r = exchange(&q, PROTO_COMMAND_REJECT);
    assert_int_equal(r.u.answer.reason, FW_OUT_OF_RANGE);
    hal_can_frame f = {.id = proto_id(NODE, PROTO_INFO_REQUEST), .len = 1, .data = {0x2F}};
    drain();
    inject_frame(&f);
    sim_run(POLL_EVERY);
    proto_msg out[4];
    assert_int_equal(answers_any(out, 4), 1);
    assert_int_equal(out[0].cmd, PROTO_COMMAND_REJECT);
    assert_int_equal(out[0].u.answer.reason, FW_BAD_VALUE);
}

static void test_assign_renumbers_and_stores(void **state)
{
    (void)state;
    boot();
    assert_int_equal(g_hw.can_nfilters, 4); /* with SetFeedRate's (protocol.c can_start) */
    /* the filters: NodeAssign at node 0 only */
    hal_can_frame na = {.id = 0x01F, .len = 8};
    assert_true(sim_can_inject(&na));
    hal_can_frame other = {.id = proto_id(NODE, PROTO_NODE_ASSIGN), .len = 8};
    assert_false(sim_can_inject(&other));
    drain();
    sim_run(POLL_EVERY); /* the injected frame: BadValue (op 0) */
    drain();
    /* Select alone: no answer */
    proto_msg sel = assign_msg(PROTO_ASSIGN_SELECT, g_hw.uid, 0);
    inject(&sel);
    sim_run(POLL_EVERY);
    proto_msg out[8];
    assert_int_equal(answers_any(out, 8), 0);
    assert_int_equal(assign(g_hw.uid, 7, out, 8), 1);
    assert_int_equal(out[0].cmd, PROTO_COMMAND_ACK);
    assert_int_equal(out[0].u.answer.command, PROTO_NODE_ASSIGN);
    assert_int_equal(out[0].node, 7);
    assert_int_equal(protocol_node(), 7);
    assert_int_equal(cfg_get(CFG_NODE_ID), 7);
    assert_int_equal(stored_word(CFG_NODE_ID), 7);
    /* in use at once: the new id's commands pass, the old id's do not */
    hal_can_frame old = {.id = proto_id(1, PROTO_HEARTBEAT_REQUEST), .len = 1};
    assert_false(sim_can_inject(&old));
    proto_msg req = hb_request(1, 0);
    req.node = 7;
    proto_msg hb = exchange(&req, PROTO_HEARTBEAT);
    assert_int_equal(hb.node, 7);
    /* and after a reset */
    sim_hw_reset(true);
    app_init();
    assert_int_equal(protocol_node(), 7);
}

static void test_other_serials_ignored(void **state)
{
    (void)state;
    boot();
    uint8_t s[PROTO_SERIAL_BYTES];
    proto_msg out[8];
    unsigned writes = g_hw.nvm_writes, erases = g_hw.nvm_erases;
    /* one byte different, in either half */
    for (unsigned i = 0; i < PROTO_SERIAL_BYTES; i++) {
        memcpy(s, g_hw.uid, sizeof s);
        s[i] ^= 0x01;
        assert_int_equal(assign(s, 9, out, 8), 0);
    }
    assert_int_equal(g_hw.nvm_writes, writes); /* nothing stored */
    assert_int_equal(g_hw.nvm_erases, erases);
    assert_int_equal(protocol_node(), 1);
    /* an Assign without a Select */
    drain();
    proto_msg as = assign_msg(PROTO_ASSIGN_ASSIGN, g_hw.uid + PROTO_SERIAL_A_BYTES, 9);
    inject(&as);
    sim_run(POLL_EVERY);
    assert_int_equal(answers_any(out, 8), 0);
    /* another serial's Select between: deselected */
    memcpy(s, g_hw.uid, sizeof s);
    s[0] ^= 0x80;
    proto_msg sel = assign_msg(PROTO_ASSIGN_SELECT, g_hw.uid, 0), sel2 = assign_msg(PROTO_ASSIGN_SELECT, s, 0);
    inject(&sel);
    sim_run(POLL_EVERY);
    inject(&sel2);
    sim_run(POLL_EVERY);
    inject(&as);
    sim_run(POLL_EVERY);
    assert_int_equal(answers_any(out, 8), 0);
    /* a Select older than PROTO_ASSIGN_SELECT_MS */
    inject(&sel);
    sim_run(POLL_EVERY);
    run_s(PROTO_ASSIGN_SELECT_MS / 1000.0 + 0.01);
    drain();
    inject(&as);
    sim_run(POLL_EVERY);
    assert_int_equal(answers_any(out, 8), 0);
    /* an Assign ends the selection: a second one finds none */
    assert_int_equal(assign(g_hw.uid, 9, out, 8), 1);
    inject(&as);
    sim_run(POLL_EVERY);
    assert_int_equal(answers_any(out, 8), 0);
    assert_int_equal(protocol_node(), 9);
}

static void test_nothing_changed_unless_addressed(void **state)
{
    (void)state;
    boot();
    unsigned writes = g_hw.nvm_writes, erases = g_hw.nvm_erases;
    uint8_t s[PROTO_SERIAL_BYTES];
    memcpy(s, g_hw.uid, sizeof s);
    s[11] ^= 0xFF;
    proto_msg out[8];
    assert_int_equal(assign(s, 9, out, 8), 0);
    assert_int_equal(g_hw.nvm_writes, writes);
    assert_int_equal(g_hw.nvm_erases, erases);
    assert_int_equal(protocol_node(), 1);
}

/* refusals come from the old id and change nothing */
static void expect_refused(unsigned node, fw_status why)
{
    unsigned writes = g_hw.nvm_writes, erases = g_hw.nvm_erases;
    proto_msg out[8];
    assert_int_equal(assign(g_hw.uid, node, out, 8), 1);
    assert_int_equal(out[0].cmd, PROTO_COMMAND_REJECT);
    assert_int_equal(out[0].u.answer.command, PROTO_NODE_ASSIGN);
    assert_int_equal(out[0].u.answer.reason, why);
    assert_int_equal(out[0].node, 1);
    assert_int_equal(protocol_node(), 1);
    assert_int_equal(cfg_get(CFG_NODE_ID), 1);
    assert_int_equal(g_hw.nvm_writes, writes);
    assert_int_equal(g_hw.nvm_erases, erases);
}

static void test_refusals(void **state)
{
    (void)state;
    boot();
    expect_refused(0, FW_OUT_OF_RANGE);
    expect_refused(64, FW_OUT_OF_RANGE);
    expect_refused(255, FW_OUT_OF_RANGE);
    boot_running();
    expect_refused(5, FW_WRONG_STATE);
    assert_int_equal(status().state, SUP_RUNNING);
    /* malformed: an unknown Op, Assign's byte 7, a short frame */
    boot();
    static const uint8_t bad[][8] = {{3}, {0}, {2, 0, 0, 0, 0, 0, 5, 1}};
    for (unsigned i = 0; i < 3; i++) {
        hal_can_frame f = {.id = 0x01F, .len = 8};
        memcpy(f.data, bad[i], 8);
        drain();
        inject_frame(&f);
        sim_run(POLL_EVERY);
        proto_msg out[4];
        assert_int_equal(answers_any(out, 4), 1);
        assert_int_equal(out[0].u.answer.reason, FW_BAD_VALUE);
    }
    hal_can_frame s7 = {.id = 0x01F, .len = 7, .data = {1}};
    drain();
    inject_frame(&s7);
    sim_run(POLL_EVERY);
    proto_msg out[4];
    assert_int_equal(answers_any(out, 4), 1);
    assert_int_equal(out[0].u.answer.reason, FW_BAD_LENGTH);
    assert_int_equal(protocol_node(), 1);
}

/* Only the id is stored: the record's other words as saved, RAM edits not. */
static void test_only_the_id_stored(void **state)
{
    (void)state;
    boot();
    proto_msg set = param_msg(PROTO_SET_PARAM, CFG_VMAX_DV, 2000);
    (void)exchange(&set, PROTO_PARAM_VALUE);
    proto_msg save = config_cmd(PROTO_ACTION_SAVE);
    expect_ack(&save);
    set.u.param.value = 1000; /* in RAM only */
    (void)exchange(&set, PROTO_PARAM_VALUE);
    proto_msg out[8];
    assert_int_equal(assign(g_hw.uid, 12, out, 8), 1);
    assert_int_equal(out[0].cmd, PROTO_COMMAND_ACK);
    assert_int_equal(stored_word(CFG_NODE_ID), 12);
    assert_int_equal(stored_word(CFG_VMAX_DV), 2000);
    assert_int_equal(cfg_get(CFG_VMAX_DV), 1000);
    sim_hw_reset(true);
    app_init();
    assert_int_equal(protocol_node(), 12);
    assert_int_equal(cfg_get(CFG_VMAX_DV), 2000);
}

/* A power cut at sampled words of the save: after power returns the node
 * comes up with the old id or the new one. */
static void test_power_cut(void **state)
{
    (void)state;
    boot();
    proto_msg save = config_cmd(PROTO_ACTION_SAVE);
    expect_ack(&save); /* a stored record with node 1 */
    static uint8_t before[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
    memcpy(before, g_hw.nvm, sizeof before);
    unsigned w0 = g_hw.nvm_writes;
    proto_msg out[8];
    assert_int_equal(assign(g_hw.uid, 20, out, 8), 1);
    long total = SIM_NVM_SLOT_BYTES / 4 + (long)(g_hw.nvm_writes - w0);
    int olds = 0, news = 0;
    /* 89 cuts spread over the save, one at its last word (the commit),
     * and the save whole */
    for (long i = 0; i <= 90; i++) {
        long b = i < 89 ? i * total / 89 : i == 89 ? total - 1 : total;
        boot();
        memcpy(g_hw.nvm, before, sizeof before);
        sim_hw_reset(true);
        app_init();
        assert_int_equal(protocol_node(), 1);
        g_hw.nvm_budget = b;
        int n = assign(g_hw.uid, 20, out, 8);
        g_hw.nvm_budget = -1;
        assert_int_equal(n, 1);
        bool acked = out[0].cmd == PROTO_COMMAND_ACK;
        if (!acked) {
            assert_int_equal(out[0].u.answer.reason, FW_STORAGE);
            assert_int_equal(protocol_node(), 1); /* not switched */
        }
        sim_hw_reset(true);
        app_init();
        unsigned now = protocol_node();
        assert_true(now == 1 || now == 20);
        if (acked) {
            assert_int_equal(now, 20);
        }
        olds += now == 1;
        news += now == 20;
    }
    assert_int_equal(olds, 90); /* the commit is the save's last word */
    assert_int_equal(news, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_serial_pages),
        cmocka_unit_test(test_assign_renumbers_and_stores),
        cmocka_unit_test(test_other_serials_ignored),
        cmocka_unit_test(test_nothing_changed_unless_addressed),
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_only_the_id_stored),
        cmocka_unit_test(test_power_cut),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
