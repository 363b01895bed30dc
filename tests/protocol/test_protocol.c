/* The CAN protocol's frame handler (firmware/app/protocol.c) on the
 * simulated board:
 *   - the acceptance filters (node and broadcast, commands only, and
 *     NodeAssign at node 0) and the
 *     node id taking effect after save + reset;
 *   - every command's answer, and every reject path: one CommandReject with
 *     its reason and the firmware's state (supervisor, drive, configuration,
 *     flash) unchanged; frames not for us ignored without an answer;
 *   - BootCommand (its actions, refused while running);
 *   - host-sim/feederctl/param_names.c = the firmware's cfg_describe().
 * The codec: test_protocol_codec.c; the command timeout, bus-off, periods:
 * test_protocol_link.c; Diag: test_protocol_diag.c. The simulation runs
 * the firmware as host-sim does (tests/protocol/proto_sim.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "firmware/boot/common/image_sig.h"
#include "hal/hal_image.h"
#include "tests/protocol/proto_sim.h"

/* ---- filters, node id ---- */

static void test_filters_pass_only_our_commands(void **state)
{
    (void)state;
    boot();
    assert_int_equal(g_hw.can_bitrate, 500000);
    assert_int_equal(g_hw.can_nfilters, 4); /* node, broadcast, NodeAssign, SetFeedRate */
    assert_int_equal(protocol_node(), 1);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_true(st.can_started);
    for (uint32_t id = 0; id < 0x800; id++) {
        hal_can_frame f = {.id = id, .len = 0};
        /* and NodeAssign at node 0 only (test_protocol_serial.c), SetFeedRate
         * (0x1D, in the feeder's range) to this node only */
        bool want = ((proto_id_node(id) == 1 || proto_id_node(id) == 0) && proto_id_cmd(id) < 0x10) || id == 0x01F ||
                    id == proto_id(1, PROTO_SET_FEED_RATE);
        bool got = sim_can_inject(&f);
        assert_int_equal(got, want);
        hal_can_frame x;
        while (hal_can_receive(&x)) {
        }
    }
}

/* node_id: written (RAM), saved, in effect after a reset. */
static void test_node_id_after_save_and_reset(void **state)
{
    (void)state;
    boot();
    proto_msg set = param_msg(PROTO_SET_PARAM, CFG_NODE_ID, 5);
    proto_msg a = exchange(&set, PROTO_PARAM_VALUE);
    assert_int_equal(a.u.param.value, 5);
    assert_int_equal(protocol_node(), 1); /* not before a reset */
    proto_msg save = config_cmd(PROTO_ACTION_SAVE);
    expect_ack(&save);
    /* reset: the board comes up with the stored configuration */
    sim_hw_reset(true);
    app_init();
    assert_int_equal(protocol_node(), 5);
    sim_run(POLL_EVERY);
    hal_can_frame f;
    assert_true(sim_can_collect(&f));
    assert_int_equal(f.id, 0xB0); /* (5 << 5) | Heartbeat */
    hal_can_frame old = {.id = 0x23, .len = 1};
    assert_false(sim_can_inject(&old));
    proto_msg req = hb_request(1, 0);
    req.node = 5;
    drain();
    proto_msg hb = exchange(&req, PROTO_HEARTBEAT);
    assert_int_equal(hb.node, 5);
}

/* ---- answers ---- */

static void test_commands_and_answers(void **state)
{
    (void)state;
    boot();
    drain();
    proto_msg sd = set_drive(NODE, 1500, 25000, 100);
    expect_ack(&sd);
    assert_int_equal(status().target_freq_cHz, 25000);
    assert_int_equal(status().state, SUP_IDLE);
    proto_msg en = enable(PROTO_RUN_START, 0);
    expect_ack(&en);
    assert_int_equal(status().state, SUP_RAMPING);
    run_s(0.3);
    assert_int_equal(status().state, SUP_RUNNING);
    /* HeartbeatRequest: what it asks for, nothing else */
    proto_msg r = hb_request(1, 1);
    drain();
    inject(&r);
    sim_run(POLL_EVERY);
    proto_msg got[8];
    int n = collect(got, 8);
    int hbs = 0, sts = 0;
    for (int i = 0; i < n; i++) {
        hbs += got[i].cmd == PROTO_HEARTBEAT;
        sts += got[i].cmd == PROTO_STATUS;
        if (got[i].cmd == PROTO_HEARTBEAT) {
            assert_int_equal(got[i].u.heartbeat.state, SUP_RUNNING);
        }
        if (got[i].cmd == PROTO_STATUS) {
            assert_int_equal(got[i].u.status.voltage_dV, 1500);
            assert_int_equal(got[i].u.status.freq_cHz, 25000);
            assert_in_range(got[i].u.status.amplitude_cum, 1500, 1900);
        }
    }
    assert_true(hbs >= 1 && sts >= 1);
    proto_msg none = hb_request(0, 0);
    drain();
    inject(&none);
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 8), 0);
    /* parameters */
    for (unsigned i = 0; i < CFG_COUNT; i++) {
        proto_msg g = param_msg(PROTO_GET_PARAM, i, 0);
        proto_msg v = exchange(&g, PROTO_PARAM_VALUE);
        assert_int_equal(v.u.param.index, i);
        assert_int_equal(v.u.param.value, cfg_get((cfg_index)i));
    }
    proto_msg s = param_msg(PROTO_SET_PARAM, CFG_SLEW_V_PER_S, 2000);
    proto_msg v = exchange(&s, PROTO_PARAM_VALUE);
    assert_int_equal(v.u.param.value, 2000);
    assert_int_equal(cfg_get(CFG_SLEW_V_PER_S), 2000);
    /* a new setpoint while running ramps to it */
    sd = set_drive(NODE, 1000, 25500, 0);
    expect_ack(&sd);
    assert_int_equal(status().state, SUP_RAMPING);
    /* broadcast: node 1 answers from its own id */
    proto_msg bsd = set_drive(PROTO_NODE_BROADCAST, 1200, 25000, 0);
    proto_msg ack = exchange(&bsd, PROTO_COMMAND_ACK);
    assert_int_equal(ack.node, 1);
    assert_int_equal(status().target_voltage_dV, 1200);
    /* stop; then clear-faults leaves the drive alone (Run = keep) */
    run_s(0.2);
    proto_msg cl = enable(PROTO_RUN_KEEP, 1);
    expect_ack(&cl);
    assert_int_equal(status().state, SUP_RUNNING);
    assert_int_equal(status().faults & SUP_FLAG_CONFIG_RESET, 0);
    proto_msg stop = enable(PROTO_RUN_STOP, 0);
    expect_ack(&stop);
    assert_int_equal(status().state, SUP_STOPPING);
    run_s(0.3);
    assert_int_equal(status().state, SUP_IDLE);
    /* defaults back (outputs off) */
    proto_msg rd = config_cmd(PROTO_ACTION_RESET_DEFAULTS);
    expect_ack(&rd);
    assert_int_equal(cfg_get(CFG_SLEW_V_PER_S), 1000);
}

/* ---- rejects change nothing ---- */

typedef struct {
    sup_status s;
    int32_t cfg[CFG_COUNT];
    drive_state drive_targets;
    bool outputs_on, pwm_enabled;
    uint8_t nvm[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
} snapshot;

static snapshot snap_a, snap_b;

static void take(snapshot *p)
{
    sup_get_status(&p->s);
    for (int i = 0; i < CFG_COUNT; i++) {
        p->cfg[i] = cfg_get((cfg_index)i);
    }
    const drive_state *d = &control()->drive;
    memset(&p->drive_targets, 0, sizeof p->drive_targets);
    p->drive_targets.amp = d->amp;
    p->drive_targets.inc = d->inc;
    p->drive_targets.amp_target = d->amp_target;
    p->drive_targets.inc_target = d->inc_target;
    p->drive_targets.amp_step = d->amp_step;
    p->drive_targets.inc_step = d->inc_step;
    p->outputs_on = control()->outputs_on;
    p->pwm_enabled = g_hw.enabled;
    memcpy(p->nvm, g_hw.nvm, sizeof p->nvm);
}

static void assert_unchanged(void)
{
    take(&snap_b);
    assert_int_equal(snap_a.s.state, snap_b.s.state);
    assert_int_equal(snap_a.s.faults, snap_b.s.faults);
    assert_int_equal(snap_a.s.voltage_dV, snap_b.s.voltage_dV);
    assert_int_equal(snap_a.s.freq_cHz, snap_b.s.freq_cHz);
    assert_int_equal(snap_a.s.target_voltage_dV, snap_b.s.target_voltage_dV);
    assert_int_equal(snap_a.s.target_freq_cHz, snap_b.s.target_freq_cHz);
    assert_memory_equal(snap_a.cfg, snap_b.cfg, sizeof snap_a.cfg);
    assert_memory_equal(&snap_a.drive_targets, &snap_b.drive_targets, sizeof snap_a.drive_targets);
    assert_int_equal(snap_a.outputs_on, snap_b.outputs_on);
    assert_int_equal(snap_a.pwm_enabled, snap_b.pwm_enabled);
    assert_memory_equal(snap_a.nvm, snap_b.nvm, sizeof snap_a.nvm);
}

/* Handles f right here (no tick runs), expects one CommandReject with
 * reason and the state unchanged; then the next Heartbeat's LastReject. */
static void expect_reject_frame(const hal_can_frame *f, fw_status reason)
{
    drain();
    take(&snap_a);
    protocol_stats before, after;
    protocol_get_stats(&before);
    protocol_handle(f);
    proto_msg a[4];
    int n = collect(a, 4);
    assert_int_equal(n, 1);
    assert_int_equal(a[0].cmd, PROTO_COMMAND_REJECT);
    assert_int_equal(a[0].u.answer.command, proto_id_cmd(f->id));
    assert_int_equal(a[0].u.answer.reason, reason);
    assert_unchanged();
    protocol_get_stats(&after);
    assert_int_equal(after.rejected, before.rejected + 1);
    proto_msg req = hb_request(1, 0);
    hal_can_frame rf = frame_of(&req);
    protocol_handle(&rf);
    assert_int_equal(collect(a, 4), 1);
    assert_int_equal(a[0].u.heartbeat.last_reject, reason);
}

static void expect_reject(const proto_msg *m, fw_status reason)
{
    hal_can_frame f = frame_of(m);
    expect_reject_frame(&f, reason);
}

static void expect_ignored(const hal_can_frame *f)
{
    drain();
    take(&snap_a);
    protocol_handle(f);
    proto_msg a[4];
    assert_int_equal(collect(a, 4), 0);
    assert_unchanged();
}

/* The rejects that do not depend on the state, in the given state (in
 * FAULT every SetDrive is refused for that first). */
static void common_rejects(void)
{
    const fw_status range = status().state == SUP_FAULT ? FW_FAULT_ACTIVE : FW_OUT_OF_RANGE;
    hal_can_frame f;
    proto_msg sd = set_drive(NODE, 1500, 25000, 0);
    f = frame_of(&sd);
    for (uint8_t len = 0; len <= 8; len++) {
        if (len == 6) {
            continue;
        }
        f.len = len;
        expect_reject_frame(&f, FW_BAD_LENGTH);
    }
    f = frame_of(&sd);
    f.flags = HAL_CAN_FLAG_RTR;
    f.len = 6;
    expect_reject_frame(&f, FW_BAD_LENGTH);
    for (unsigned cmd = 0; cmd < 0x10; cmd++) {
        if (proto_dlc(cmd) < 0) {
            hal_can_frame u = {.id = proto_id(NODE, cmd), .len = 2};
            expect_reject_frame(&u, FW_UNKNOWN_COMMAND);
            u.id = proto_id(0, cmd);
            expect_reject_frame(&u, FW_UNKNOWN_COMMAND);
        }
    }
    /* Enable: Run = 3, reserved bits, start together with clear */
    const uint8_t bad_en[] = {0x03, 0x08, 0x10, 0x80, 0x07, 0xF9};
    for (size_t i = 0; i < sizeof bad_en; i++) {
        hal_can_frame e = {.id = 0x21, .len = 1, .data = {bad_en[i]}};
        expect_reject_frame(&e, FW_BAD_VALUE);
    }
    proto_msg sc = enable(PROTO_RUN_START, 1);
    expect_reject(&sc, FW_BAD_VALUE);
    hal_can_frame hr = {.id = 0x23, .len = 1, .data = {0x04}};
    expect_reject_frame(&hr, FW_BAD_VALUE);
    /* out of range */
    proto_msg v = set_drive(NODE, 2501, 25000, 0); /* > Vmax 250.0 V */
    expect_reject(&v, range);
    v = set_drive(NODE, 1500, 5999, 0); /* < f_min 60 Hz */
    expect_reject(&v, range);
    v = set_drive(NODE, 1500, 31001, 0); /* > f_max 310 Hz */
    expect_reject(&v, range);
    v = set_drive(NODE, 1500, 25000, 60001); /* ramp > 60 s */
    expect_reject(&v, range);
    v = set_drive(PROTO_NODE_BROADCAST, 65535, 25000, 0);
    expect_reject(&v, range);
    /* parameters */
    proto_msg p = param_msg(PROTO_GET_PARAM, CFG_COUNT, 0);
    expect_reject(&p, FW_UNKNOWN_COMMAND);
    p = param_msg(PROTO_GET_PARAM, 255, 0);
    expect_reject(&p, FW_UNKNOWN_COMMAND);
    p = param_msg(PROTO_SET_PARAM, CFG_COUNT, 1);
    expect_reject(&p, FW_UNKNOWN_COMMAND);
    p = param_msg(PROTO_SET_PARAM, CFG_NODE_ID, 64);
    expect_reject(&p, FW_OUT_OF_RANGE);
    p = param_msg(PROTO_SET_PARAM, CFG_BITRATE, 400000);
    expect_reject(&p, FW_OUT_OF_RANGE);
    p = param_msg(PROTO_SET_PARAM, CFG_FMIN_CHZ, 40000); /* >= f_max */
    expect_reject(&p, FW_OUT_OF_RANGE);
    p = param_msg(PROTO_SET_PARAM, CFG_CMD_TIMEOUT_MS, 20); /* 0 or >= 50 */
    expect_reject(&p, FW_OUT_OF_RANGE);
    p = param_msg(PROTO_SET_PARAM, CFG_HEARTBEAT_MS, -1);
    expect_reject(&p, FW_OUT_OF_RANGE);
    proto_msg c = config_cmd(0);
    expect_reject(&c, FW_BAD_VALUE);
    c = config_cmd(5);
    expect_reject(&c, FW_BAD_VALUE);
    /* the coefficient-set actions: nothing stored (idle), or not idle */
    bool idle = status().state == SUP_IDLE;
    c = config_cmd(PROTO_ACTION_USE_STORED_COEFFS);
    expect_reject(&c, idle ? FW_BAD_DATA : FW_WRONG_STATE);
    if (!idle) {
        c = config_cmd(PROTO_ACTION_USE_BUILTIN_COEFFS);
        expect_reject(&c, FW_WRONG_STATE);
    }
    /* InfoRequest: a page that does not exist */
    hal_can_frame ir = {.id = proto_id(NODE, PROTO_INFO_REQUEST), .len = 1, .data = {PROTO_INFO_PAGES}};
    expect_reject_frame(&ir, FW_OUT_OF_RANGE);
    /* not for us: no answer */
    hal_can_frame other = frame_of(&sd);
    other.id = proto_id(2, PROTO_SET_DRIVE);
    expect_ignored(&other);
    hal_can_frame out = {.id = proto_id(NODE, PROTO_STATUS), .len = 8};
    expect_ignored(&out);
    out.id = proto_id(0, PROTO_HEARTBEAT);
    out.len = 5;
    expect_ignored(&out);
    out.id = proto_id(NODE, 0x1F);
    out.flags = HAL_CAN_FLAG_RTR;
    expect_ignored(&out);
    hal_can_frame ext = frame_of(&sd);
    ext.flags = HAL_CAN_FLAG_EXT;
    expect_ignored(&ext);
}

static void test_rejects_change_nothing_idle(void **state)
{
    (void)state;
    boot();
    /* no setpoint yet */
    proto_msg en = enable(PROTO_RUN_START, 0);
    expect_reject(&en, FW_NO_SETPOINT);
    common_rejects();
    /* near the resonance (330 Hz, guard 95 %: from 313.5 Hz), with f_max raised */
    assert_int_equal(cfg_set(CFG_FMAX_CHZ, 40000), FW_OK);
    proto_msg v = set_drive(NODE, 1500, 32000, 0);
    expect_reject(&v, FW_NEAR_RESONANCE);
    /* a flash that fails: nothing written, STORAGE */
    g_hw.nvm_budget = 0;
    proto_msg save = config_cmd(PROTO_ACTION_SAVE);
    expect_reject(&save, FW_STORAGE);
    g_hw.nvm_budget = -1;
}

static void test_rejects_change_nothing_running(void **state)
{
    (void)state;
    boot_running();
    common_rejects();
    /* the running setpoint must stay within the limits */
    proto_msg p = param_msg(PROTO_SET_PARAM, CFG_FMAX_CHZ, 24000);
    expect_reject(&p, FW_WRONG_STATE);
    p = param_msg(PROTO_SET_PARAM, CFG_VMAX_DV, 1000);
    expect_reject(&p, FW_WRONG_STATE);
    proto_msg c = config_cmd(PROTO_ACTION_SAVE);
    expect_reject(&c, FW_WRONG_STATE);
    c = config_cmd(PROTO_ACTION_RESET_DEFAULTS);
    expect_reject(&c, FW_WRONG_STATE);
    assert_int_equal(status().state, SUP_RUNNING);
}

static void test_rejects_change_nothing_fault(void **state)
{
    (void)state;
    boot_running();
    sim_set_break(true); /* the over-current comparator trips and stays tripped */
    sim_run(POLL_EVERY);
    assert_int_equal(status().state, SUP_FAULT);
    proto_msg sd = set_drive(NODE, 1500, 25000, 0);
    expect_reject(&sd, FW_FAULT_ACTIVE);
    proto_msg en = enable(PROTO_RUN_START, 0);
    expect_reject(&en, FW_FAULT_ACTIVE);
    proto_msg cl = enable(PROTO_RUN_STOP, 1); /* the clear fails, so no stop either */
    expect_reject(&cl, FW_FAULT_ACTIVE);
    cl = enable(PROTO_RUN_KEEP, 1);
    expect_reject(&cl, FW_FAULT_ACTIVE);
    common_rejects();
    /* the input gone, the clear works and clears LastReject */
    sim_set_break(false);
    expect_ack(&cl);
    assert_int_equal(status().state, SUP_IDLE);
    proto_msg req = hb_request(1, 0);
    proto_msg hb = exchange(&req, PROTO_HEARTBEAT);
    assert_int_equal(hb.u.heartbeat.last_reject, 0);
    assert_int_equal(hb.u.heartbeat.faults & SUP_FAULT_BREAK, 0);
}

/* ---- the host tools' parameter table ---- */

/* BootCommand's refusals, its reset after the ack, and the
 * slot pages of DeviceInfo on host-sim's two empty RAM slots. */
static proto_msg boot_cmd(unsigned node, uint8_t action)
{
    proto_msg m = {.cmd = PROTO_BOOT_COMMAND, .node = (uint8_t)node};
    m.u.action = action;
    return m;
}

static proto_info info_page(uint8_t page)
{
    drain();
    proto_msg req = {.cmd = PROTO_INFO_REQUEST, .node = NODE, .u.info_page = page};
    hal_can_frame f = frame_of(&req);
    protocol_handle(&f);
    proto_msg a[4];
    assert_int_equal(collect(a, 4), 1);
    assert_int_equal(a[0].cmd, PROTO_DEVICE_INFO);
    assert_int_equal(a[0].u.info.page, page);
    return a[0].u.info;
}

static void test_boot_command(void **state)
{
    (void)state;
    boot();
    /* the codec: bits 4-7 */
    hal_can_frame hi = {.id = proto_id(NODE, PROTO_BOOT_COMMAND), .len = 1, .data = {0x11}};
    expect_reject_frame(&hi, FW_BAD_VALUE);
    /* the handler: no such action, the bootloader's Boot, broadcast */
    proto_msg m = boot_cmd(NODE, 0);
    expect_reject(&m, FW_BAD_VALUE);
    m = boot_cmd(NODE, 5);
    expect_reject(&m, FW_BAD_VALUE);
    m = boot_cmd(NODE, 4);
    expect_reject(&m, FW_WRONG_STATE);
    m = boot_cmd(PROTO_NODE_BROADCAST, 1);
    expect_reject(&m, FW_BAD_VALUE);
    /* not started from a slot: nothing to roll back from */
    m = boot_cmd(NODE, 3);
    expect_reject(&m, FW_NO_IMAGE);
    assert_int_equal(g_hw.image_resets, 0);

    /* identity: the board and the mode; both slots empty and writable,
     * the update goes into A (nothing to keep) */
    proto_info id = info_page(PROTO_INFO_IDENTITY);
    assert_int_equal(id.p.identity.pages, PROTO_INFO_PAGES);
    assert_int_equal(id.p.identity.board_id, HAL_IMAGE_BOARD_HOST_SIM);
    assert_int_equal(id.p.identity.mode, PROTO_MODE_APPLICATION);
    proto_info a = info_page(PROTO_INFO_SLOT_A), b = info_page(PROTO_INFO_SLOT_B);
    assert_int_equal(a.p.slot.flags, HAL_IMAGE_EMPTY | PROTO_SLOT_WRITABLE | PROTO_SLOT_TARGET);
    assert_int_equal(b.p.slot.flags, HAL_IMAGE_EMPTY | PROTO_SLOT_WRITABLE);
    assert_int_equal(a.p.slot.body_crc, 0);
    assert_int_equal(a.p.slot.commit, 0);
    proto_info v = info_page(PROTO_INFO_SLOT_B_VER_B);
    for (unsigned i = 0; i < PROTO_INFO_TEXT; i++) {
        assert_int_equal(v.p.text[i], 0);
    }
    hal_can_frame ir = {.id = proto_id(NODE, PROTO_INFO_REQUEST), .len = 1, .data = {PROTO_INFO_PAGES}};
    expect_reject_frame(&ir, FW_OUT_OF_RANGE);
    /* the board's key (host-sim's: the build's) and its minimum counter */
    uint8_t kid[HAL_IMAGE_KEY_ID_BYTES];
    assert_non_null(hal_image_boot_key());
    image_key_id(hal_image_boot_key(), kid);
    proto_info k = info_page(PROTO_INFO_KEY), sec = info_page(PROTO_INFO_SECURITY);
    assert_memory_equal(k.p.key.id, kid, PROTO_INFO_KEY_BYTES);
    assert_int_equal(sec.p.security.id_last, kid[PROTO_INFO_KEY_BYTES]);
    assert_int_equal(sec.p.security.min_counter, hal_image_min_counter());
    assert_int_equal(sec.p.security.flags, PROTO_SEC_KEY);

    /* Reset: acknowledged first, the reset 20 ms later (host-sim then
     * models the boot and starts the firmware again) */
    drain();
    m = boot_cmd(NODE, 1);
    hal_can_frame f = frame_of(&m);
    protocol_handle(&f);
    proto_msg ans[4];
    assert_int_equal(answers(ans, 4), 1);
    assert_int_equal(ans[0].cmd, PROTO_COMMAND_ACK);
    assert_int_equal(ans[0].u.answer.command, PROTO_BOOT_COMMAND);
    /* a second one while the reset is on its way, and an Enable: refused */
    expect_reject(&m, FW_WRONG_STATE);
    sim_run(TICK_HZ / 1000 * 10);
    assert_int_equal(g_hw.image_resets, 0);
    sim_run(TICK_HZ / 1000 * 15);
    assert_int_equal(g_hw.image_resets, 1);
    assert_int_equal(g_hw.reset_cause, HAL_RESET_POWER_ON); /* read (and cleared) by the new run's app_init */
}

/* Reset, Stay, Rollback and Boot broadcast: refused in the plain form,
 * carried out in the all-nodes form only (before, every broadcast was
 * refused and the all-nodes form did not exist: the last part failed) */
static void test_boot_command_broadcast_forms(void **state)
{
    (void)state;
    boot();
    for (uint8_t act = 1; act <= 4; act++) {
        proto_msg m = boot_cmd(PROTO_NODE_BROADCAST, act);
        expect_reject(&m, FW_BAD_VALUE); /* a plain broadcast */
        m = boot_cmd(NODE, (uint8_t)(PROTO_BOOT_ALL_NODES | act));
        expect_reject(&m, FW_BAD_VALUE); /* the all-nodes form to one node */
    }
    hal_can_frame other = {.id = proto_id(PROTO_NODE_BROADCAST, PROTO_BOOT_COMMAND), .len = 1, .data = {0xB1}};
    expect_reject_frame(&other, FW_BAD_VALUE); /* another form */
    assert_int_equal(g_hw.image_resets, 0);
    /* the all-nodes form, broadcast: acknowledged, the reset follows */
    drain();
    proto_msg m = boot_cmd(PROTO_NODE_BROADCAST, PROTO_BOOT_ALL_NODES | PROTO_BOOT_RESET);
    hal_can_frame f = frame_of(&m);
    protocol_handle(&f);
    proto_msg ans[4];
    assert_int_equal(answers(ans, 4), 1);
    assert_int_equal(ans[0].cmd, PROTO_COMMAND_ACK);
    assert_int_equal(ans[0].u.answer.command, PROTO_BOOT_COMMAND);
    sim_run(TICK_HZ / 1000 * 25);
    assert_int_equal(g_hw.image_resets, 1);
}

/* SweepStart while a transfer receives (it writes flash with the outputs
 * off) and while a BootCommand's reset is on its way: WrongState, nothing
 * started (before, both went on to the sweep's own checks: this failed) */
static void test_sweep_refused_during_update(void **state)
{
    (void)state;
    boot();
    proto_msg sw = {.cmd = PROTO_SWEEP_START, .node = NODE};
    proto_msg begin = {.cmd = PROTO_TRANSFER_CONTROL, .node = NODE};
    begin.u.xfer_control = (proto_xfer_control){.op = PROTO_XFER_BEGIN, .target = 2, .length = 4096, .crc32 = 1};
    hal_can_frame f = frame_of(&begin);
    drain();
    protocol_handle(&f);
    assert_true(transfer_receiving());
    expect_reject(&sw, FW_WRONG_STATE);
    proto_msg abort_ = {.cmd = PROTO_TRANSFER_CONTROL, .node = NODE};
    abort_.u.xfer_control.op = PROTO_XFER_ABORT;
    f = frame_of(&abort_);
    protocol_handle(&f);
    assert_false(transfer_receiving());
    /* the reset on its way */
    proto_msg rs = boot_cmd(NODE, PROTO_BOOT_RESET);
    f = frame_of(&rs);
    protocol_handle(&f);
    assert_true(update_reset_pending());
    expect_reject(&sw, FW_WRONG_STATE);
}

static void test_boot_command_refused_running(void **state)
{
    (void)state;
    boot_running();
    for (uint8_t act = 1; act <= 3; act++) {
        proto_msg m = boot_cmd(NODE, act);
        expect_reject(&m, FW_WRONG_STATE);
    }
    /* an image transfer neither (transfer.c: the drive not IDLE) */
    assert_int_equal(g_hw.image_resets, 0);
}

static void test_param_names_match_firmware(void **state)
{
    (void)state;
    assert_int_equal(param_count(), CFG_COUNT);
    for (unsigned i = 0; i < CFG_COUNT; i++) {
        const cfg_info *c = cfg_describe(i);
        const param_name *p = param_at(i);
        assert_non_null(c);
        assert_non_null(p);
        assert_string_equal(p->name, c->name);
        assert_int_equal(p->min, c->min);
        assert_int_equal(p->max, c->max);
        assert_int_equal(param_lookup(c->name), (int)i);
        char idx[8];
        snprintf(idx, sizeof idx, "%u", i);
        assert_int_equal(param_lookup(idx), (int)i);
    }
    assert_null(param_at(CFG_COUNT));
    assert_null(cfg_describe(CFG_COUNT));
    assert_int_equal(param_lookup("nope"), -1);
    char past[8];
    snprintf(past, sizeof past, "%u", (unsigned)CFG_COUNT); /* one past the last index */
    assert_int_equal(param_lookup(past), -1);
    assert_int_equal(param_lookup("1x"), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_filters_pass_only_our_commands), cmocka_unit_test(test_node_id_after_save_and_reset),
        cmocka_unit_test(test_commands_and_answers),           cmocka_unit_test(test_rejects_change_nothing_idle),
        cmocka_unit_test(test_rejects_change_nothing_running), cmocka_unit_test(test_rejects_change_nothing_fault),
        cmocka_unit_test(test_param_names_match_firmware),     cmocka_unit_test(test_boot_command),
        cmocka_unit_test(test_boot_command_refused_running),   cmocka_unit_test(test_boot_command_broadcast_forms),
        cmocka_unit_test(test_sweep_refused_during_update),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
