/* The CAN protocol (firmware/app/protocol.c) on the simulated board:
 *   - the codec: every message round trips, the byte layout, every decode
 *     error, encode refusals;
 *   - the acceptance filters (node and broadcast, commands only) and the
 *     node id taking effect after save + reset;
 *   - every command's answer, and every reject path: one CommandReject with
 *     its reason and the firmware's state (supervisor, drive, configuration,
 *     flash) unchanged; frames not for us ignored without an answer;
 *   - the command timeout (fires at the configured tick, keep-alives,
 *     disabled by 0, not armed without a CAN command, rejected commands do
 *     not keep alive, and a bus-off outlasting it);
 *   - bus-off: flagged, nothing stale queued, a Heartbeat when back;
 *   - Heartbeat and Status periods counted in ticks, and changed at run time;
 *   - at most PROTO_RX_PER_POLL frames per poll;
 *   - host-sim/feederctl/param_names.c = the firmware's cfg_describe();
 *   - Diag: every page's layout and reserved bits, each page's contents
 *     from what the board reports (reset cause and fault PC, overruns,
 *     clock source, CAN counters, uptime and health), unknown pages
 *     refused; Enable refused and `degraded` raised when the tick did not
 *     start.
 * The simulation runs the firmware as host-sim does (app_poll every 8
 * ticks), so frame times are known to the tick. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/protocol.h"
#include "firmware/boot/common/image_sig.h"
#include "hal/hal_image.h"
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

/* The wire values protocol.h names for the host tools (feederctl) are the
 * ones the firmware's modules put on the wire. */
#define SAME(a, b) ((int)(a) == (int)(b))
_Static_assert(SAME(PROTO_BOOT_RESET, UPDATE_BOOT_RESET) && SAME(PROTO_BOOT_STAY, UPDATE_BOOT_STAY) &&
                   SAME(PROTO_BOOT_ROLLBACK, UPDATE_BOOT_ROLLBACK) && SAME(PROTO_BOOT_BOOT, UPDATE_BOOT_BOOT),
               "BootCommand.Action");
_Static_assert(SAME(PROTO_SWEEP_DONE, SWEEP_DONE) && SAME(PROTO_SWEEP_NO_PEAK, SWEEP_NO_PEAK) &&
                   SAME(PROTO_SWEEP_ABORTED, SWEEP_ABORTED),
               "SweepResult.Status");
_Static_assert(SAME(PROTO_SWEEP_REASON_NONE, SWEEP_REASON_NONE) && SAME(PROTO_SWEEP_REASON_STOP, SWEEP_REASON_STOP) &&
                   SAME(PROTO_SWEEP_REASON_FAULT, SWEEP_REASON_FAULT) &&
                   SAME(PROTO_SWEEP_REASON_TIMEOUT, SWEEP_REASON_TIMEOUT) &&
                   SAME(PROTO_SWEEP_REASON_ACCEL_LIMIT, SWEEP_REASON_ACCEL_LIMIT) &&
                   SAME(PROTO_SWEEP_REASON_SENSOR, SWEEP_REASON_SENSOR),
               "SweepResult.Reason");
_Static_assert(SAME(PROTO_LOOP_OPEN, REG_OPEN_LOOP) && SAME(PROTO_LOOP_SPEED, REG_SPEED) &&
                   SAME(PROTO_LOOP_AMPLITUDE, REG_AMPLITUDE),
               "StatusExt.Mode");
_Static_assert(SAME(PROTO_EXT_SATURATED, REG_FLAG_SATURATED) && SAME(PROTO_EXT_GUARD_LIMITED, REG_FLAG_GUARD_LIMITED) &&
                   SAME(PROTO_EXT_SENSOR_FALLBACK, REG_FLAG_SENSOR_FALLBACK) &&
                   SAME(PROTO_EXT_TRACKED_VALID, REG_FLAG_TRACKED_VALID),
               "StatusExt.Flags");
_Static_assert(SAME(PROTO_XFER_STATE_MAX, TRANSFER_ERROR), "TransferAck.State");
_Static_assert(SAME(PROTO_STORED_NONE, COEFF_STORED_NONE) && SAME(PROTO_STORED_VALID, COEFF_STORED_VALID) &&
                   SAME(PROTO_STORED_ACTIVE, COEFF_STORED_ACTIVE) && SAME(PROTO_STORED_WRITING, COEFF_STORED_WRITING),
               "DeviceInfo SET page, StoredState");
#undef SAME

/* ---- helpers ---- */

static void boot(void)
{
    sim_options o;
    sim_default_options(&o);
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);
    assert_int_equal(o.background_every, POLL_EVERY);
}

static void drain(void)
{
    hal_can_frame f;
    while (sim_can_collect(&f)) {
    }
}

/* The frames the firmware sent (decoded); asserts each decodes. */
static int collect(proto_msg *out, int max)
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
static int answers(proto_msg *out, int max)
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

static hal_can_frame frame_of(const proto_msg *m)
{
    hal_can_frame f;
    assert_int_equal(proto_encode(m, &f), 0);
    return f;
}

static void inject_frame(const hal_can_frame *f)
{
    assert_true(sim_can_inject(f));
}

static void inject(const proto_msg *m)
{
    hal_can_frame f = frame_of(m);
    inject_frame(&f);
}

static proto_msg set_drive(unsigned node, uint16_t v_dV, uint16_t f_cHz, uint16_t ramp)
{
    proto_msg m = {.cmd = PROTO_SET_DRIVE, .node = (uint8_t)node};
    m.u.set_drive = (proto_set_drive){v_dV, f_cHz, ramp};
    return m;
}

static proto_msg enable(unsigned run, unsigned clear)
{
    proto_msg m = {.cmd = PROTO_ENABLE, .node = NODE};
    m.u.enable.run = (uint8_t)run;
    m.u.enable.clear_faults = (uint8_t)clear;
    return m;
}

static proto_msg hb_request(unsigned hb, unsigned st)
{
    proto_msg m = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = NODE};
    m.u.hb_request.heartbeat = (uint8_t)hb;
    m.u.hb_request.status = (uint8_t)st;
    return m;
}

static proto_msg param_msg(unsigned cmd, unsigned index, int32_t value)
{
    proto_msg m = {.cmd = (uint8_t)cmd, .node = NODE};
    m.u.param.index = (uint8_t)index;
    m.u.param.value = value;
    return m;
}

static proto_msg config_cmd(unsigned action)
{
    proto_msg m = {.cmd = PROTO_CONFIG_COMMAND, .node = NODE};
    m.u.action = (uint8_t)action;
    return m;
}

/* Injects m, runs one poll, expects exactly one answer of kind ans_cmd
 * (for a Heartbeat or Status asked for: the first one). */
static proto_msg exchange(const proto_msg *m, unsigned ans_cmd)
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

static void expect_ack(const proto_msg *m)
{
    proto_msg a = exchange(m, PROTO_COMMAND_ACK);
    assert_int_equal(a.u.answer.command, m->cmd);
}

static sup_status status(void)
{
    sup_status s;
    sup_get_status(&s);
    return s;
}

static void run_s(double s)
{
    sim_run((uint64_t)(s * TICK_HZ));
}

/* Boots and brings the drive to RUNNING at 150 V / 250 Hz over CAN. */
static void boot_running(void)
{
    boot();
    proto_msg sd = set_drive(NODE, 1500, 25000, 0), en = enable(PROTO_RUN_START, 0);
    expect_ack(&sd);
    expect_ack(&en);
    run_s(0.3);
    assert_int_equal(status().state, SUP_RUNNING);
    drain();
}

/* ---- the codec ---- */

static uint32_t rng_state = 12345;
static uint32_t rnd(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8 ^ rng_state << 13;
}

static const unsigned ALL_CMDS[] = {
    PROTO_ENABLE, PROTO_SET_DRIVE, PROTO_HEARTBEAT_REQUEST, PROTO_GET_PARAM, PROTO_SET_PARAM, PROTO_CONFIG_COMMAND,
    PROTO_HEARTBEAT, PROTO_COMMAND_REJECT, PROTO_COMMAND_ACK, PROTO_STATUS, PROTO_PARAM_VALUE, PROTO_DIAG_REQUEST,
    PROTO_DIAG, PROTO_SWEEP_START, PROTO_SWEEP_POINT, PROTO_SWEEP_RESULT,
    /* the block transfer (test_transfer.c tests the exchange) */
    PROTO_TRANSFER_CONTROL, PROTO_TRANSFER_DATA, PROTO_TRANSFER_ACK, PROTO_SET_SPEED, PROTO_SET_AMPLITUDE,
    PROTO_STATUS_EXT, PROTO_INFO_REQUEST, PROTO_DEVICE_INFO, PROTO_BOOT_COMMAND,
    /* the recipes, the read-back */
    PROTO_RECIPE_COMMAND, PROTO_RECIPE_INFO, PROTO_READ_DATA};
#define NCMDS (sizeof ALL_CMDS / sizeof ALL_CMDS[0])

static proto_msg random_msg(unsigned cmd)
{
    proto_msg m;
    memset(&m, 0, sizeof m);
    m.cmd = (uint8_t)cmd;
    m.node = (uint8_t)(rnd() % 64);
    switch (cmd) {
    case PROTO_ENABLE:
        m.u.enable.run = (uint8_t)(rnd() % 3);
        m.u.enable.clear_faults = (uint8_t)(rnd() & 1);
        break;
    case PROTO_SET_DRIVE:
        m.u.set_drive = (proto_set_drive){(uint16_t)rnd(), (uint16_t)rnd(), (uint16_t)rnd()};
        break;
    case PROTO_HEARTBEAT_REQUEST:
        m.u.hb_request = (proto_hb_request){(uint8_t)(rnd() & 1), (uint8_t)(rnd() & 1)};
        break;
    case PROTO_GET_PARAM:
        m.u.param.index = (uint8_t)rnd();
        break;
    case PROTO_SET_PARAM:
    case PROTO_PARAM_VALUE:
        m.u.param.index = (uint8_t)rnd();
        m.u.param.value = (int32_t)rnd() * (rnd() & 1 ? 1 : -1);
        break;
    case PROTO_CONFIG_COMMAND:
        m.u.action = (uint8_t)rnd();
        break;
    case PROTO_BOOT_COMMAND: /* bits 0-3, to one node or in the all-nodes form */
        m.u.action = (uint8_t)((rnd() & 0x0Fu) | ((rnd() & 1u) ? PROTO_BOOT_ALL_NODES : 0u));
        break;
    case PROTO_HEARTBEAT:
        m.u.heartbeat = (proto_heartbeat){(uint8_t)rnd(), (uint16_t)rnd(), (uint8_t)rnd(), (uint8_t)rnd()};
        break;
    case PROTO_COMMAND_REJECT:
        m.u.answer = (proto_answer){(uint8_t)rnd(), (uint8_t)rnd()};
        break;
    case PROTO_COMMAND_ACK:
        m.u.answer = (proto_answer){(uint8_t)rnd(), 0};
        break;
    case PROTO_DIAG_REQUEST:
        m.u.diag_page = (uint8_t)(rnd() & PROTO_DIAG_PAGE_MASK);
        break;
    case PROTO_INFO_REQUEST:
        m.u.info_page = (uint8_t)(rnd() & PROTO_INFO_PAGE_MASK);
        break;
    case PROTO_DEVICE_INFO:
        m.u.info.page = (uint8_t)(rnd() % PROTO_INFO_PAGES);
        switch (m.u.info.page) {
        case PROTO_INFO_IDENTITY:
            m.u.info.p.identity.tick_hz = rnd() ^ rnd() << 16;
            m.u.info.p.identity.pages = (uint8_t)rnd();
            m.u.info.p.identity.board_id = (uint8_t)rnd();
            m.u.info.p.identity.mode = (uint8_t)(rnd() & 1);
            break;
        case PROTO_INFO_SLOT_A: /* the image slots */
        case PROTO_INFO_SLOT_B:
            m.u.info.p.slot.flags = (uint8_t)((rnd() % 6) | (rnd() & 0x38u));
            m.u.info.p.slot.body_crc = rnd() ^ rnd() << 16;
            m.u.info.p.slot.commit = (uint16_t)rnd();
            break;
        case PROTO_INFO_SET:
            m.u.info.p.set.flags = (uint8_t)(rnd() & PROTO_SET_FLAG_MASK);
            m.u.info.p.set.stored_state = (uint8_t)rnd();
            m.u.info.p.set.set_id = rnd() ^ rnd() << 16;
            break;
        case PROTO_INFO_SET_CRC:
            m.u.info.p.set_crc.resonance_cHz = rnd() & 0xFFFFFFu;
            m.u.info.p.set_crc.crc = rnd() ^ rnd() << 16;
            break;
        case PROTO_INFO_KEY:
            for (unsigned i = 0; i < PROTO_INFO_KEY_BYTES; i++) {
                m.u.info.p.key.id[i] = (uint8_t)rnd();
            }
            break;
        case PROTO_INFO_SECURITY:
            m.u.info.p.security.id_last = (uint8_t)rnd();
            m.u.info.p.security.min_counter = rnd() ^ rnd() << 16;
            m.u.info.p.security.flags = (uint8_t)(rnd() & PROTO_SEC_FLAG_MASK);
            break;
        default: /* text */
            for (unsigned i = 0; i < PROTO_INFO_TEXT; i++) {
                m.u.info.p.text[i] = (char)rnd();
            }
            break;
        }
        break;
    case PROTO_DIAG:
        m.u.diag.page = (uint8_t)(rnd() % PROTO_DIAG_PAGES);
        switch (m.u.diag.page) {
        case PROTO_DIAG_RESET:
            m.u.diag.p.reset.cause = (uint8_t)rnd();
            m.u.diag.p.reset.exception = (uint8_t)rnd();
            m.u.diag.p.reset.pc = rnd() ^ rnd() << 16;
            break;
        case PROTO_DIAG_TIMING:
            m.u.diag.p.timing.overruns = rnd() ^ rnd() << 16;
            m.u.diag.p.timing.worst_ns = (uint16_t)rnd();
            m.u.diag.p.timing.clock = (uint8_t)rnd();
            break;
        case PROTO_DIAG_CAN:
            m.u.diag.p.can.state = (uint8_t)rnd();
            m.u.diag.p.can.tec = (uint8_t)rnd();
            m.u.diag.p.can.rec = (uint8_t)rnd();
            m.u.diag.p.can.bus_off = (uint16_t)rnd();
            break;
        case PROTO_DIAG_QUEUES:
            m.u.diag.p.queues.rx_overflow = (uint16_t)rnd();
            m.u.diag.p.queues.tx_overflow = (uint16_t)rnd();
            m.u.diag.p.queues.tx_failed = (uint16_t)rnd();
            m.u.diag.p.queues.fifo_overruns = (uint8_t)rnd();
            break;
        default:
            m.u.diag.p.run.uptime_s = rnd() ^ rnd() << 16;
            m.u.diag.p.run.health = (uint8_t)(rnd() & PROTO_HEALTH_MASK);
            break;
        }
        break;
    /* the identification sweep */
    case PROTO_SWEEP_START:
        m.u.sweep_start = (proto_sweep_start){(uint16_t)rnd(), (uint16_t)rnd(), (uint16_t)rnd(), (uint8_t)rnd(),
                                              (uint8_t)rnd()};
        break;
    case PROTO_SWEEP_POINT:
        m.u.sweep_point = (proto_sweep_point){(uint16_t)rnd(), rnd() & PROTO_GAIN24_MAX, (int16_t)rnd(),
                                              (uint8_t)rnd()};
        break;
    case PROTO_SWEEP_RESULT:
        m.u.sweep_result = (proto_sweep_result){(uint8_t)rnd(),  (uint8_t)rnd(), (uint16_t)rnd(),
                                                (uint16_t)rnd(), (uint8_t)rnd(), (int8_t)rnd()};
        break;
    /* ---- the block transfer ---- */
    case PROTO_TRANSFER_CONTROL:
        m.u.xfer_control.op = (uint8_t)(1 + rnd() % 5);
        if (m.u.xfer_control.op == PROTO_XFER_BEGIN) {
            m.u.xfer_control.target = (uint8_t)(rnd() & 15);
            m.u.xfer_control.length = rnd() & 0xFFFFFF;
            m.u.xfer_control.crc32 = rnd() ^ rnd() << 16;
        } else if (m.u.xfer_control.op == PROTO_XFER_READ) {
            m.u.xfer_control.target = (uint8_t)(rnd() & 15);
            m.u.xfer_control.length = rnd() & 0xFFFFFF;
            m.u.xfer_control.count = (uint8_t)(1 + rnd() % PROTO_XFER_READ_MAX);
        }
        break;
    case PROTO_RECIPE_COMMAND:
    case PROTO_RECIPE_INFO: {
        proto_recipe *r = &m.u.recipe;
        bool info = cmd == PROTO_RECIPE_INFO;
        r->op = (uint8_t)(info ? 1 + rnd() % 4 : 1 + rnd() % (PROTO_RECIPE_OPS - 1));
        r->slot = (uint8_t)(info || r->op > PROTO_RECIPE_TRACK ? rnd() % PROTO_RECIPE_SLOTS : 0);
        if (r->op == PROTO_RECIPE_NAME_A || r->op == PROTO_RECIPE_NAME_B) {
            unsigned n = r->op == PROTO_RECIPE_NAME_A ? PROTO_RECIPE_NAME_A_CHARS : PROTO_RECIPE_NAME_B_CHARS;
            for (unsigned i = 0; i < n; i++) {
                r->name[i] = (char)rnd();
            }
            r->flags = (uint8_t)(info && r->op == PROTO_RECIPE_NAME_B ? rnd() & PROTO_RECIPE_F_MASK : 0);
        } else if (r->op == PROTO_RECIPE_DRIVE) {
            r->mode = (uint8_t)rnd();
            r->value = (uint16_t)rnd();
            r->freq_cHz = (uint16_t)rnd();
            r->ramp_ms = (uint16_t)rnd();
        } else if (r->op == PROTO_RECIPE_TRACK) {
            r->mode = (uint8_t)rnd();
            r->on_ms = (uint16_t)rnd();
            r->off_ms = (uint16_t)rnd();
            r->coeffs = (uint8_t)rnd();
        } else if (r->op == PROTO_RECIPE_SAVE) {
            r->ramp_ms = (uint16_t)rnd();
        }
        break;
    }
    case PROTO_READ_DATA:
    case PROTO_TRANSFER_DATA:
        m.u.xfer_data.segment = (uint16_t)rnd();
        for (int i = 0; i < PROTO_XFER_SEGMENT_BYTES; i++) {
            m.u.xfer_data.data[i] = (uint8_t)rnd();
        }
        break;
    case PROTO_TRANSFER_ACK:
        m.u.xfer_ack = (proto_xfer_ack){(uint8_t)(rnd() % 4), (uint8_t)rnd(), (uint16_t)rnd(),
                                        (uint8_t)rnd(),       (uint8_t)rnd(), (uint8_t)rnd()};
        break;
    case PROTO_SET_SPEED: /* the closed loop's setpoints */
    case PROTO_SET_AMPLITUDE:
        m.u.setpoint = (proto_setpoint){(uint16_t)rnd(), (uint16_t)rnd(), (uint16_t)rnd()};
        break;
    case PROTO_STATUS_EXT:
        m.u.status_ext = (proto_status_ext){(uint8_t)(rnd() % 3), (uint8_t)(rnd() & PROTO_STATUS_EXT_FLAGS_MASK),
                                            (uint16_t)rnd(), (uint16_t)rnd(), (uint16_t)rnd()};
        break;
    default:
        m.u.status = (proto_status){(uint16_t)rnd(), (uint16_t)rnd(), (uint16_t)rnd(), (int16_t)rnd()};
        break;
    }
    return m;
}

static void assert_same_msg(const proto_msg *a, const proto_msg *b)
{
    assert_int_equal(a->cmd, b->cmd);
    assert_int_equal(a->node, b->node);
    switch (a->cmd) {
    case PROTO_ENABLE:
        assert_int_equal(a->u.enable.run, b->u.enable.run);
        assert_int_equal(a->u.enable.clear_faults, b->u.enable.clear_faults);
        break;
    case PROTO_SET_DRIVE:
        assert_int_equal(a->u.set_drive.voltage_dV, b->u.set_drive.voltage_dV);
        assert_int_equal(a->u.set_drive.freq_cHz, b->u.set_drive.freq_cHz);
        assert_int_equal(a->u.set_drive.ramp_ms, b->u.set_drive.ramp_ms);
        break;
    case PROTO_HEARTBEAT_REQUEST:
        assert_int_equal(a->u.hb_request.heartbeat, b->u.hb_request.heartbeat);
        assert_int_equal(a->u.hb_request.status, b->u.hb_request.status);
        break;
    case PROTO_GET_PARAM:
        assert_int_equal(a->u.param.index, b->u.param.index);
        break;
    case PROTO_SET_PARAM:
    case PROTO_PARAM_VALUE:
        assert_int_equal(a->u.param.index, b->u.param.index);
        assert_int_equal(a->u.param.value, b->u.param.value);
        break;
    case PROTO_BOOT_COMMAND:
    case PROTO_CONFIG_COMMAND:
        assert_int_equal(a->u.action, b->u.action);
        break;
    case PROTO_HEARTBEAT:
        assert_int_equal(a->u.heartbeat.state, b->u.heartbeat.state);
        assert_int_equal(a->u.heartbeat.faults, b->u.heartbeat.faults);
        assert_int_equal(a->u.heartbeat.last_reject, b->u.heartbeat.last_reject);
        assert_int_equal(a->u.heartbeat.counter, b->u.heartbeat.counter);
        break;
    case PROTO_COMMAND_REJECT:
        assert_int_equal(a->u.answer.reason, b->u.answer.reason);
        /* fall through */
    case PROTO_COMMAND_ACK:
        assert_int_equal(a->u.answer.command, b->u.answer.command);
        break;
    case PROTO_DIAG_REQUEST:
        assert_int_equal(a->u.diag_page, b->u.diag_page);
        break;
    case PROTO_DIAG:
        assert_int_equal(a->u.diag.page, b->u.diag.page);
        switch (a->u.diag.page) {
        case PROTO_DIAG_RESET:
            assert_int_equal(a->u.diag.p.reset.cause, b->u.diag.p.reset.cause);
            assert_int_equal(a->u.diag.p.reset.exception, b->u.diag.p.reset.exception);
            assert_int_equal(a->u.diag.p.reset.pc, b->u.diag.p.reset.pc);
            break;
        case PROTO_DIAG_TIMING:
            assert_int_equal(a->u.diag.p.timing.overruns, b->u.diag.p.timing.overruns);
            assert_int_equal(a->u.diag.p.timing.worst_ns, b->u.diag.p.timing.worst_ns);
            assert_int_equal(a->u.diag.p.timing.clock, b->u.diag.p.timing.clock);
            break;
        case PROTO_DIAG_CAN:
            assert_int_equal(a->u.diag.p.can.state, b->u.diag.p.can.state);
            assert_int_equal(a->u.diag.p.can.tec, b->u.diag.p.can.tec);
            assert_int_equal(a->u.diag.p.can.rec, b->u.diag.p.can.rec);
            assert_int_equal(a->u.diag.p.can.bus_off, b->u.diag.p.can.bus_off);
            break;
        case PROTO_DIAG_QUEUES:
            assert_int_equal(a->u.diag.p.queues.rx_overflow, b->u.diag.p.queues.rx_overflow);
            assert_int_equal(a->u.diag.p.queues.tx_overflow, b->u.diag.p.queues.tx_overflow);
            assert_int_equal(a->u.diag.p.queues.tx_failed, b->u.diag.p.queues.tx_failed);
            assert_int_equal(a->u.diag.p.queues.fifo_overruns, b->u.diag.p.queues.fifo_overruns);
            break;
        default:
            assert_int_equal(a->u.diag.p.run.uptime_s, b->u.diag.p.run.uptime_s);
            assert_int_equal(a->u.diag.p.run.health, b->u.diag.p.run.health);
            break;
        }
        break;
    case PROTO_SWEEP_START:
        assert_memory_equal(&a->u.sweep_start, &b->u.sweep_start, sizeof a->u.sweep_start);
        break;
    case PROTO_SWEEP_POINT:
        assert_int_equal(a->u.sweep_point.freq_cHz, b->u.sweep_point.freq_cHz);
        assert_int_equal(a->u.sweep_point.gain_10u, b->u.sweep_point.gain_10u);
        assert_int_equal(a->u.sweep_point.phase_cdeg, b->u.sweep_point.phase_cdeg);
        assert_int_equal(a->u.sweep_point.voltage_500mV, b->u.sweep_point.voltage_500mV);
        break;
    case PROTO_SWEEP_RESULT:
        assert_memory_equal(&a->u.sweep_result, &b->u.sweep_result, sizeof a->u.sweep_result);
        break;
    /* ---- the block transfer ---- */
    case PROTO_TRANSFER_CONTROL:
        assert_int_equal(a->u.xfer_control.op, b->u.xfer_control.op);
        assert_int_equal(a->u.xfer_control.target, b->u.xfer_control.target);
        assert_int_equal(a->u.xfer_control.length, b->u.xfer_control.length);
        assert_int_equal(a->u.xfer_control.crc32, b->u.xfer_control.crc32);
        assert_int_equal(a->u.xfer_control.count, b->u.xfer_control.count);
        break;
    case PROTO_RECIPE_COMMAND:
    case PROTO_RECIPE_INFO:
        assert_int_equal(a->u.recipe.op, b->u.recipe.op);
        assert_int_equal(a->u.recipe.slot, b->u.recipe.slot);
        assert_memory_equal(a->u.recipe.name, b->u.recipe.name, sizeof a->u.recipe.name);
        assert_int_equal(a->u.recipe.flags, b->u.recipe.flags);
        assert_int_equal(a->u.recipe.mode, b->u.recipe.mode);
        assert_int_equal(a->u.recipe.value, b->u.recipe.value);
        assert_int_equal(a->u.recipe.freq_cHz, b->u.recipe.freq_cHz);
        assert_int_equal(a->u.recipe.ramp_ms, b->u.recipe.ramp_ms);
        assert_int_equal(a->u.recipe.on_ms, b->u.recipe.on_ms);
        assert_int_equal(a->u.recipe.off_ms, b->u.recipe.off_ms);
        assert_int_equal(a->u.recipe.coeffs, b->u.recipe.coeffs);
        break;
    case PROTO_READ_DATA:
    case PROTO_TRANSFER_DATA:
        assert_int_equal(a->u.xfer_data.segment, b->u.xfer_data.segment);
        assert_memory_equal(a->u.xfer_data.data, b->u.xfer_data.data, PROTO_XFER_SEGMENT_BYTES);
        break;
    case PROTO_TRANSFER_ACK:
        assert_int_equal(a->u.xfer_ack.state, b->u.xfer_ack.state);
        assert_int_equal(a->u.xfer_ack.target, b->u.xfer_ack.target);
        assert_int_equal(a->u.xfer_ack.next_segment, b->u.xfer_ack.next_segment);
        assert_int_equal(a->u.xfer_ack.error, b->u.xfer_ack.error);
        assert_int_equal(a->u.xfer_ack.detail, b->u.xfer_ack.detail);
        assert_int_equal(a->u.xfer_ack.window, b->u.xfer_ack.window);
        break;
    case PROTO_SET_SPEED: /* the closed loop's setpoints */
    case PROTO_SET_AMPLITUDE:
        assert_int_equal(a->u.setpoint.value, b->u.setpoint.value);
        assert_int_equal(a->u.setpoint.freq_cHz, b->u.setpoint.freq_cHz);
        assert_int_equal(a->u.setpoint.ramp_ms, b->u.setpoint.ramp_ms);
        break;
    case PROTO_STATUS_EXT:
        assert_int_equal(a->u.status_ext.mode, b->u.status_ext.mode);
        assert_int_equal(a->u.status_ext.flags, b->u.status_ext.flags);
        assert_int_equal(a->u.status_ext.resonance_cHz, b->u.status_ext.resonance_cHz);
        assert_int_equal(a->u.status_ext.setpoint, b->u.status_ext.setpoint);
        assert_int_equal(a->u.status_ext.meas_amplitude_cum, b->u.status_ext.meas_amplitude_cum);
        break;
    case PROTO_INFO_REQUEST:
        assert_int_equal(a->u.info_page, b->u.info_page);
        break;
    case PROTO_DEVICE_INFO:
        assert_int_equal(a->u.info.page, b->u.info.page);
        switch (a->u.info.page) {
        case PROTO_INFO_IDENTITY:
            assert_int_equal(a->u.info.p.identity.tick_hz, b->u.info.p.identity.tick_hz);
            assert_int_equal(a->u.info.p.identity.pages, b->u.info.p.identity.pages);
            assert_int_equal(a->u.info.p.identity.board_id, b->u.info.p.identity.board_id);
            assert_int_equal(a->u.info.p.identity.mode, b->u.info.p.identity.mode);
            break;
        case PROTO_INFO_SLOT_A:
        case PROTO_INFO_SLOT_B:
            assert_int_equal(a->u.info.p.slot.flags, b->u.info.p.slot.flags);
            assert_int_equal(a->u.info.p.slot.body_crc, b->u.info.p.slot.body_crc);
            assert_int_equal(a->u.info.p.slot.commit, b->u.info.p.slot.commit);
            break;
        case PROTO_INFO_SET:
            assert_int_equal(a->u.info.p.set.flags, b->u.info.p.set.flags);
            assert_int_equal(a->u.info.p.set.stored_state, b->u.info.p.set.stored_state);
            assert_int_equal(a->u.info.p.set.set_id, b->u.info.p.set.set_id);
            break;
        case PROTO_INFO_SET_CRC:
            assert_int_equal(a->u.info.p.set_crc.resonance_cHz, b->u.info.p.set_crc.resonance_cHz);
            assert_int_equal(a->u.info.p.set_crc.crc, b->u.info.p.set_crc.crc);
            break;
        case PROTO_INFO_KEY:
            assert_memory_equal(a->u.info.p.key.id, b->u.info.p.key.id, PROTO_INFO_KEY_BYTES);
            break;
        case PROTO_INFO_SECURITY:
            assert_int_equal(a->u.info.p.security.id_last, b->u.info.p.security.id_last);
            assert_int_equal(a->u.info.p.security.min_counter, b->u.info.p.security.min_counter);
            assert_int_equal(a->u.info.p.security.flags, b->u.info.p.security.flags);
            break;
        default:
            assert_memory_equal(a->u.info.p.text, b->u.info.p.text, PROTO_INFO_TEXT);
            break;
        }
        break;
    default:
        assert_int_equal(a->u.status.voltage_dV, b->u.status.voltage_dV);
        assert_int_equal(a->u.status.freq_cHz, b->u.status.freq_cHz);
        assert_int_equal(a->u.status.amplitude_cum, b->u.status.amplitude_cum);
        assert_int_equal(a->u.status.speed_cmm_s, b->u.status.speed_cmm_s);
        break;
    }
}

static void test_codec_round_trips_every_message(void **state)
{
    (void)state;
    for (size_t c = 0; c < NCMDS; c++) {
        for (int i = 0; i < 2000; i++) {
            proto_msg m = random_msg(ALL_CMDS[c]), back;
            hal_can_frame f = frame_of(&m);
            assert_int_equal(f.id, (uint32_t)m.node << 5 | ALL_CMDS[c]);
            assert_int_equal(f.len, proto_dlc(ALL_CMDS[c]));
            assert_int_equal(f.flags, 0);
            for (int k = f.len; k < 8; k++) {
                assert_int_equal(f.data[k], 0);
            }
            assert_int_equal(proto_decode(&f, &back), FW_OK);
            assert_same_msg(&m, &back);
            assert_non_null(proto_cmd_name(ALL_CMDS[c]));
        }
    }
}

static void test_codec_byte_layout(void **state)
{
    (void)state;
    /* little-endian, fixed scale: 150.0 V = 1500 = 0x05DC, 250.00 Hz = 25000 = 0x61A8 */
    proto_msg sd = set_drive(1, 1500, 25000, 300);
    hal_can_frame f = frame_of(&sd);
    const uint8_t want_sd[] = {0xDC, 0x05, 0xA8, 0x61, 0x2C, 0x01};
    assert_int_equal(f.id, 0x22);
    assert_memory_equal(f.data, want_sd, sizeof want_sd);
    proto_msg st = {.cmd = PROTO_STATUS, .node = 63};
    st.u.status = (proto_status){1234, 25000, 1687, -123};
    f = frame_of(&st);
    const uint8_t want_st[] = {0xD2, 0x04, 0xA8, 0x61, 0x97, 0x06, 0x85, 0xFF};
    assert_int_equal(f.id, 0x7F3);
    assert_memory_equal(f.data, want_st, 8);
    proto_msg pv = param_msg(PROTO_PARAM_VALUE, 4, -2);
    f = frame_of(&pv);
    const uint8_t want_pv[] = {4, 0xFE, 0xFF, 0xFF, 0xFF};
    assert_memory_equal(f.data, want_pv, 5);
    proto_msg en = enable(PROTO_RUN_KEEP, 1);
    f = frame_of(&en);
    assert_int_equal(f.data[0], 0x06);
    proto_msg hb = {.cmd = PROTO_HEARTBEAT, .node = 2};
    hb.u.heartbeat = (proto_heartbeat){SUP_RUNNING, 0x0150, FW_NO_SETPOINT, 200};
    f = frame_of(&hb);
    const uint8_t want_hb[] = {2, 0x50, 0x01, 7, 200};
    assert_int_equal(f.id, 0x50);
    assert_memory_equal(f.data, want_hb, 5);
}

static void test_codec_decode_errors(void **state)
{
    (void)state;
    proto_msg m;
    for (size_t c = 0; c < NCMDS; c++) {
        proto_msg good = random_msg(ALL_CMDS[c]);
        hal_can_frame f = frame_of(&good);
        for (uint8_t len = 0; len <= 8; len++) {
            hal_can_frame g = f;
            g.len = len;
            assert_int_equal(proto_decode(&g, &m), len == f.len ? FW_OK : FW_BAD_LENGTH);
        }
        hal_can_frame r = f;
        r.flags = HAL_CAN_FLAG_RTR;
        assert_int_equal(proto_decode(&r, &m), FW_BAD_LENGTH);
        hal_can_frame e = f;
        e.flags = HAL_CAN_FLAG_EXT;
        assert_int_equal(proto_decode(&e, &m), FW_UNKNOWN_COMMAND);
    }
    /* every unassigned cmd, at every length */
    int assigned = 0;
    for (unsigned cmd = 0; cmd < 32; cmd++) {
        if (proto_dlc(cmd) >= 0) {
            assigned++;
            continue;
        }
        assert_null(proto_cmd_name(cmd));
        for (uint8_t len = 0; len <= 8; len++) {
            hal_can_frame f = {.id = proto_id(1, cmd), .len = len};
            assert_int_equal(proto_decode(&f, &m), FW_UNKNOWN_COMMAND);
        }
    }
    assert_int_equal(assigned, (int)NCMDS);
    hal_can_frame big = {.id = 0x822, .len = 6}; /* not an 11-bit id */
    assert_int_equal(proto_decode(&big, &m), FW_UNKNOWN_COMMAND);
    /* reserved bits and Run = 3 */
    for (unsigned b = 0; b < 256; b++) {
        hal_can_frame en = {.id = 0x21, .len = 1, .data = {(uint8_t)b}};
        bool ok = (b & 0xF8) == 0 && (b & 3) != 3;
        assert_int_equal(proto_decode(&en, &m), ok ? FW_OK : FW_BAD_VALUE);
        hal_can_frame hr = {.id = 0x23, .len = 1, .data = {(uint8_t)b}};
        assert_int_equal(proto_decode(&hr, &m), b < 4 ? FW_OK : FW_BAD_VALUE);
    }
    /* encode refuses what it can not represent, and leaves the frame */
    hal_can_frame f = {.id = 0x5A5, .len = 3};
    proto_msg bad = enable(3, 0);
    assert_int_equal(proto_encode(&bad, &f), -1);
    bad = enable(0, 2);
    assert_int_equal(proto_encode(&bad, &f), -1);
    bad = hb_request(2, 0);
    assert_int_equal(proto_encode(&bad, &f), -1);
    bad = set_drive(64, 0, 0, 0);
    assert_int_equal(proto_encode(&bad, &f), -1);
    bad.cmd = 0x1D; /* unassigned (0x0F is RecipeCommand now, 0x1C ReadData) */
    bad.node = 1;
    assert_int_equal(proto_encode(&bad, &f), -1);
    proto_msg dr = {.cmd = PROTO_DIAG_REQUEST, .node = 1, .u.diag_page = 16};
    assert_int_equal(proto_encode(&dr, &f), -1);
    proto_msg dg = {.cmd = PROTO_DIAG, .node = 1};
    dg.u.diag.page = PROTO_DIAG_PAGES;
    assert_int_equal(proto_encode(&dg, &f), -1);
    dg.u.diag.page = PROTO_DIAG_RUN;
    dg.u.diag.p.run.health = 0x10;
    assert_int_equal(proto_encode(&dg, &f), -1);
    assert_int_equal(f.id, 0x5A5);
    assert_int_equal(f.len, 3);
}

/* ---- filters, node id ---- */

static void test_filters_pass_only_our_commands(void **state)
{
    (void)state;
    boot();
    assert_int_equal(g_hw.can_bitrate, 500000);
    assert_int_equal(g_hw.can_nfilters, 2);
    assert_int_equal(protocol_node(), 1);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_true(st.can_started);
    for (uint32_t id = 0; id < 0x800; id++) {
        hal_can_frame f = {.id = id, .len = 0};
        bool want = (proto_id_node(id) == 1 || proto_id_node(id) == 0) && proto_id_cmd(id) < 0x10;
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

/* ---- command timeout ---- */

/* Runs until the state leaves RUNNING/RAMPING; returns the tick. */
static uint64_t run_until_stopping(double max_s)
{
    uint64_t end = sim_ticks() + (uint64_t)(max_s * TICK_HZ);
    while (sim_ticks() < end) {
        sim_run(POLL_EVERY);
        sup_state s = status().state;
        if (s != SUP_RUNNING && s != SUP_RAMPING) {
            return sim_ticks();
        }
    }
    return 0;
}

static void test_command_timeout(void **state)
{
    (void)state;
    boot_running();
    /* keep-alive: HeartbeatRequest without replies, every 0.5 s, 3 s long */
    for (int i = 0; i < 6; i++) {
        proto_msg ka = hb_request(0, 0);
        inject(&ka);
        run_s(0.5);
        assert_int_equal(status().state, SUP_RUNNING);
    }
    /* rejected commands keep nothing alive */
    proto_msg last = hb_request(0, 0);
    inject(&last);
    sim_run(POLL_EVERY);
    uint64_t t_last = sim_ticks(); /* handled at this poll */
    for (int i = 0; i < 3; i++) {
        sim_run(8000);
        proto_msg bad = set_drive(NODE, 9999, 25000, 0);
        inject(&bad);
    }
    uint64_t t_stop = run_until_stopping(2);
    assert_true(t_stop > 0);
    /* at the first poll at least 1 s (40000 ticks) after the last keep-alive */
    assert_in_range(t_stop - t_last, 40000, 40000 + POLL_EVERY);
    assert_int_equal(status().state, SUP_STOPPING);
    assert_true(status().faults & SUP_FLAG_CMD_TIMEOUT);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.timeouts, 1);
    run_s(0.5);
    assert_int_equal(status().state, SUP_IDLE);
    /* reported in the Heartbeat, cleared by ClearFaults */
    proto_msg req = hb_request(1, 0);
    proto_msg hb = exchange(&req, PROTO_HEARTBEAT);
    assert_true(hb.u.heartbeat.faults & SUP_FLAG_CMD_TIMEOUT);
    proto_msg cl = enable(PROTO_RUN_KEEP, 1);
    expect_ack(&cl);
    assert_int_equal(status().faults & SUP_FLAG_CMD_TIMEOUT, 0);
    /* idle for long: nothing to time out, and a new start gets a full second */
    run_s(3);
    protocol_get_stats(&st);
    assert_int_equal(st.timeouts, 1);
    proto_msg en = enable(PROTO_RUN_START, 0);
    expect_ack(&en);
    uint64_t t_en = sim_ticks();
    t_stop = run_until_stopping(2);
    assert_in_range(t_stop - t_en, 40000 - POLL_EVERY, 40000 + POLL_EVERY);
}

static void test_command_timeout_configurable(void **state)
{
    (void)state;
    boot_running();
    /* 0 disables it */
    proto_msg off = param_msg(PROTO_SET_PARAM, CFG_CMD_TIMEOUT_MS, 0);
    exchange(&off, PROTO_PARAM_VALUE);
    run_s(3);
    assert_int_equal(status().state, SUP_RUNNING);
    /* writing it starts the interval afresh: 200 ms from the write */
    proto_msg on = param_msg(PROTO_SET_PARAM, CFG_CMD_TIMEOUT_MS, 200);
    exchange(&on, PROTO_PARAM_VALUE);
    uint64_t t_set = sim_ticks();
    uint64_t t_stop = run_until_stopping(1);
    assert_in_range(t_stop - t_set, 8000 - POLL_EVERY, 8000 + POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_CMD_TIMEOUT);
}

/* The supervisor commanded directly (host-sim's stand-alone runs): no CAN
 * command ever came, so the timeout does not watch. */
static void test_command_timeout_not_armed_without_can(void **state)
{
    (void)state;
    boot();
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(3);
    assert_int_equal(status().state, SUP_RUNNING);
    assert_int_equal(status().faults & SUP_FLAG_CMD_TIMEOUT, 0);
}

/* On a board the tick runs on while protocol_poll works, so a keep-alive
 * handled in a poll is stamped with a later tick than the poll's start
 * (host-sim runs the poll between ticks, so it never shows by itself).
 * Modelled: the keep-alive handled at tick T + 5, the timeout checked with
 * the poll's T. */
static void test_keep_alive_stamped_after_the_poll_began(void **state)
{
    (void)state;
    boot_running();
    run_s(0.5);
    proto_msg ka = hb_request(0, 0);
    hal_can_frame f = frame_of(&ka);
    uint32_t t = control()->ticks;
    control()->ticks = t + 5;
    protocol_handle(&f);
    control()->ticks = t;
    protocol_poll();
    assert_int_equal(status().state, SUP_RUNNING);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.timeouts, 0);
    /* and the interval still counts from the keep-alive */
    uint64_t t0 = sim_ticks();
    uint64_t t_stop = run_until_stopping(2);
    assert_in_range(t_stop - t0, 40000 + 5 - POLL_EVERY, 40000 + 5 + POLL_EVERY);
}

/* ---- bus-off ---- */

static void test_bus_off_reported_and_recovered(void **state)
{
    (void)state;
    boot_running();
    assert_int_equal(status().faults & SUP_FLAG_CAN_BUS_OFF, 0);
    g_hw.can.state = HAL_CAN_BUS_OFF;
    g_hw.can.bus_off_count++;
    sim_run(POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_CAN_BUS_OFF);
    /* off the bus: no periodic frame is queued (it would go out stale) */
    drain();
    run_s(0.5);
    proto_msg got[64];
    assert_int_equal(collect(got, 64), 0);
    assert_int_equal(status().state, SUP_RUNNING); /* the drive runs on */
    /* back: a Heartbeat at the next poll, with the flag */
    g_hw.can.state = HAL_CAN_ERROR_ACTIVE;
    proto_msg ka = hb_request(0, 0); /* the host keeps the drive alive */
    inject(&ka);
    sim_run(POLL_EVERY);
    int n = collect(got, 64);
    assert_true(n >= 1);
    assert_int_equal(got[0].cmd, PROTO_HEARTBEAT);
    assert_true(got[0].u.heartbeat.faults & SUP_FLAG_CAN_BUS_OFF);
    /* periods resume */
    run_s(0.2);
    n = collect(got, 64);
    /* a StatusExt goes with every Status */
    int ext = 0, stat = 0;
    for (int i = 0; i < n && i < 64; i++) {
        ext += got[i].cmd == PROTO_STATUS_EXT;
        stat += got[i].cmd == PROTO_STATUS;
    }
    assert_int_equal(ext, stat);
    assert_in_range(n - ext, 10, 14);
    /* a bus-off that came and went between two polls still counts */
    proto_msg cl = enable(PROTO_RUN_KEEP, 1);
    expect_ack(&cl);
    assert_int_equal(status().faults & SUP_FLAG_CAN_BUS_OFF, 0);
    g_hw.can.bus_off_count++;
    sim_run(POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_CAN_BUS_OFF);
    n = collect(got, 64);
    assert_true(n >= 1);
    assert_int_equal(got[0].cmd, PROTO_HEARTBEAT);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.bus_off_events, 2);
    /* a bus-off longer than the command timeout: no command can come, so
     * the drive ramps down */
    assert_int_equal(status().state, SUP_RUNNING);
    g_hw.can.state = HAL_CAN_BUS_OFF;
    g_hw.can.bus_off_count++;
    assert_true(run_until_stopping(1.5) > 0);
    assert_true(status().faults & SUP_FLAG_CMD_TIMEOUT);
}

/* ---- periods ---- */

typedef struct {
    uint64_t t[256];
    int n;
} stamps;

/* Runs for s seconds; records the tick of each Heartbeat and Status. */
static void record(double s, stamps *hb, stamps *st, uint8_t *first_counter)
{
    hb->n = st->n = 0;
    uint64_t end = sim_ticks() + (uint64_t)(s * TICK_HZ);
    while (sim_ticks() < end) {
        sim_run(POLL_EVERY);
        proto_msg m[8];
        int n = collect(m, 8);
        for (int i = 0; i < n; i++) {
            stamps *p = m[i].cmd == PROTO_HEARTBEAT ? hb : m[i].cmd == PROTO_STATUS ? st : NULL;
            if (!p) { /* an answer */
                continue;
            }
            if (p == hb && first_counter) {
                assert_int_equal(m[i].u.heartbeat.counter, (uint8_t)(*first_counter + hb->n));
            }
            if (p->n < 256) {
                p->t[p->n++] = sim_ticks();
            }
        }
    }
}

/* Intervals from the from-th stamp on are all exactly ticks. */
static void assert_period(const stamps *s, int from, uint64_t ticks, int min_count)
{
    assert_true(s->n >= min_count);
    for (int i = from + 1; i < s->n; i++) {
        assert_int_equal(s->t[i] - s->t[i - 1], ticks);
    }
}

static void test_periods_in_ticks(void **state)
{
    (void)state;
    boot();
    stamps hb, st;
    uint8_t c0 = 0;
    record(1.0, &hb, &st, &c0);
    /* the first of each at the first poll, then every 100 ms and 20 ms
     * counted from start-up (tick 0), so the second comes 8 ticks sooner */
    assert_int_equal(hb.t[0], POLL_EVERY);
    assert_int_equal(st.t[0], POLL_EVERY);
    assert_int_equal(hb.t[1], 4000);
    assert_int_equal(st.t[1], 800);
    assert_period(&hb, 1, 4000, 10);
    assert_period(&st, 1, 800, 50);
    assert_int_equal(hb.n, 11); /* ticks 8, 4000, ..., 40000 */
    assert_int_equal(st.n, 51);
    /* new periods: from the last send */
    proto_msg p = param_msg(PROTO_SET_PARAM, CFG_STATUS_MS, 50);
    exchange(&p, PROTO_PARAM_VALUE);
    p = param_msg(PROTO_SET_PARAM, CFG_HEARTBEAT_MS, 250);
    exchange(&p, PROTO_PARAM_VALUE);
    sim_run(12000); /* past the next sends */
    drain();
    record(2.0, &hb, &st, NULL);
    assert_period(&hb, 0, 10000, 8);
    assert_period(&st, 0, 2000, 40);
    /* Status off, then on again: at once */
    p = param_msg(PROTO_SET_PARAM, CFG_STATUS_MS, 0);
    exchange(&p, PROTO_PARAM_VALUE);
    record(1.0, &hb, &st, NULL);
    assert_int_equal(st.n, 0);
    assert_int_equal(hb.n, 4);
    p = param_msg(PROTO_SET_PARAM, CFG_STATUS_MS, 10);
    drain();
    inject(&p);
    uint64_t t0 = sim_ticks();
    record(0.5, &hb, &st, NULL);
    assert_int_equal(st.t[0], t0 + POLL_EVERY);
    assert_period(&st, 0, 400, 49);
}

/* ---- bounded work per poll ---- */

static void test_at_most_eight_frames_per_poll(void **state)
{
    (void)state;
    boot();
    sim_run(POLL_EVERY); /* past the first periodic sends */
    drain();
    for (int i = 0; i < 20; i++) {
        proto_msg g = param_msg(PROTO_GET_PARAM, (unsigned)(i % CFG_COUNT), 0);
        inject(&g);
    }
    proto_msg got[32];
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 32), PROTO_RX_PER_POLL);
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 32), PROTO_RX_PER_POLL);
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 32), 4);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.rx_frames, 20);
    assert_int_equal(st.accepted, 20);
}

/* ---- Diag ---- */

static void test_diag_codec(void **state)
{
    (void)state;
    proto_msg m;
    /* DiagRequest: bits 4-7 reserved */
    for (unsigned b = 0; b < 256; b++) {
        hal_can_frame dr = {.id = 0x27, .len = 1, .data = {(uint8_t)b}};
        assert_int_equal(proto_decode(&dr, &m), b < 16 ? FW_OK : FW_BAD_VALUE);
    }
    /* byte layout: the reset page, PC little-endian */
    proto_msg d = {.cmd = PROTO_DIAG, .node = 1};
    d.u.diag.page = PROTO_DIAG_RESET;
    d.u.diag.p.reset.cause = HAL_RESET_HARD_FAULT;
    d.u.diag.p.reset.exception = 5;
    d.u.diag.p.reset.pc = 0x08001234u;
    hal_can_frame f = frame_of(&d);
    const uint8_t want[] = {0, 2, 5, 0x34, 0x12, 0x00, 0x08, 0};
    assert_int_equal(f.id, 0x35);
    assert_int_equal(f.len, 8);
    assert_memory_equal(f.data, want, 8);
    /* timing: overruns u32 at 1, worst ns u16 at 5, clock at 7 */
    d.u.diag.page = PROTO_DIAG_TIMING;
    d.u.diag.p.timing.overruns = 0x01020304u;
    d.u.diag.p.timing.worst_ns = 0x0506;
    d.u.diag.p.timing.clock = HAL_CLOCK_INTERNAL_PLL;
    f = frame_of(&d);
    const uint8_t want_t[] = {1, 4, 3, 2, 1, 6, 5, 1};
    assert_memory_equal(f.data, want_t, 8);
    /* unknown pages and reserved bytes refused */
    for (unsigned page = PROTO_DIAG_PAGES; page < 256; page++) {
        hal_can_frame g = {.id = 0x35, .len = 8, .data = {(uint8_t)page}};
        assert_int_equal(proto_decode(&g, &m), FW_BAD_VALUE);
    }
    const struct {
        uint8_t page, byte, value;
    } reserved[] = {{PROTO_DIAG_RESET, 7, 1},  {PROTO_DIAG_CAN, 6, 1}, {PROTO_DIAG_CAN, 7, 0x80},
                    {PROTO_DIAG_RUN, 5, 0x10}, {PROTO_DIAG_RUN, 6, 1}, {PROTO_DIAG_RUN, 7, 1}};
    for (size_t i = 0; i < sizeof reserved / sizeof reserved[0]; i++) {
        hal_can_frame g = {.id = 0x35, .len = 8, .data = {reserved[i].page}};
        assert_int_equal(proto_decode(&g, &m), FW_OK);
        g.data[reserved[i].byte] = reserved[i].value;
        assert_int_equal(proto_decode(&g, &m), FW_BAD_VALUE);
    }
}

static proto_msg diag_request(unsigned page)
{
    proto_msg m = {.cmd = PROTO_DIAG_REQUEST, .node = NODE};
    m.u.diag_page = (uint8_t)page;
    return m;
}

static proto_diag ask_diag(unsigned page)
{
    proto_msg rq = diag_request(page);
    proto_msg a = exchange(&rq, PROTO_DIAG);
    assert_int_equal(a.u.diag.page, page);
    return a.u.diag;
}

static void test_diag_pages(void **state)
{
    (void)state;
    boot();
    /* a board that crashed last time, on the HSI-fed PLL, overrunning */
    g_hw.reset_cause = HAL_RESET_HARD_FAULT;
    g_hw.fault_pc = 0x0800ABCDu;
    g_hw.fault_exception = 4;
    g_hw.clock_source = HAL_CLOCK_INTERNAL_PLL;
    app_init();
    run_s(0.1);
    proto_diag d = ask_diag(PROTO_DIAG_RESET);
    printf("diag reset: cause %u exception %u pc 0x%08X\n", d.p.reset.cause, d.p.reset.exception,
           (unsigned)d.p.reset.pc);
    assert_int_equal(d.p.reset.cause, HAL_RESET_HARD_FAULT);
    assert_int_equal(d.p.reset.exception, 4);
    assert_int_equal(d.p.reset.pc, 0x0800ABCDu);
    g_hw.tick_overruns = 7;
    d = ask_diag(PROTO_DIAG_TIMING);
    assert_int_equal(d.p.timing.overruns, 7);
    assert_int_equal(d.p.timing.worst_ns, 0); /* host-sim: not measured */
    assert_int_equal(d.p.timing.clock, HAL_CLOCK_INTERNAL_PLL);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    g_hw.can.state = HAL_CAN_ERROR_PASSIVE;
    g_hw.can.tec = 130;
    g_hw.can.rec = 9;
    g_hw.can.bus_off_count = 70000; /* saturates */
    d = ask_diag(PROTO_DIAG_CAN);
    assert_int_equal(d.p.can.state, HAL_CAN_ERROR_PASSIVE);
    assert_int_equal(d.p.can.tec, 130);
    assert_int_equal(d.p.can.rec, 9);
    assert_int_equal(d.p.can.bus_off, 0xFFFF);
    g_hw.can.rx_overflow = 3;
    g_hw.can.tx_overflow = 4;
    g_hw.can.tx_failed = 5;
    g_hw.can.rx_fifo_overruns = 300; /* saturates at 255 */
    d = ask_diag(PROTO_DIAG_QUEUES);
    assert_int_equal(d.p.queues.fifo_overruns, 255);
    assert_int_equal(d.p.queues.rx_overflow, 3);
    assert_int_equal(d.p.queues.tx_overflow, 4);
    assert_int_equal(d.p.queues.tx_failed, 5);
    run_s(2.0);
    d = ask_diag(PROTO_DIAG_RUN);
    printf("diag run: uptime %u s health 0x%02X\n", (unsigned)d.p.run.uptime_s, d.p.run.health);
    assert_int_equal(d.p.run.uptime_s, 2);
    assert_int_equal(d.p.run.health, PROTO_HEALTH_TICK_RUNNING | PROTO_HEALTH_WATCHDOG_OK | PROTO_HEALTH_CAN_STARTED);
    /* pages that do not exist, reserved bits, lengths */
    proto_msg rq = diag_request(PROTO_DIAG_PAGES);
    proto_msg a = exchange(&rq, PROTO_COMMAND_REJECT);
    assert_int_equal(a.u.answer.command, PROTO_DIAG_REQUEST);
    assert_int_equal(a.u.answer.reason, FW_OUT_OF_RANGE);
    hal_can_frame f = {.id = proto_id(NODE, PROTO_DIAG_REQUEST), .len = 1, .data = {0x20}};
    drain();
    inject_frame(&f);
    sim_run(POLL_EVERY);
    proto_msg got[4];
    assert_int_equal(answers(got, 4), 1);
    assert_int_equal(got[0].cmd, PROTO_COMMAND_REJECT);
    assert_int_equal(got[0].u.answer.reason, FW_BAD_VALUE);
    f.len = 2;
    f.data[0] = 0;
    inject_frame(&f);
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 4), 1);
    assert_int_equal(got[0].u.answer.reason, FW_BAD_LENGTH);
}

static void test_degraded_flag_and_health(void **state)
{
    (void)state;
    /* a healthy board: no degraded flag */
    boot();
    run_s(0.1);
    assert_false(status().faults & SUP_FLAG_DEGRADED);
    /* a tick overrun raises it; ClearFaults clears it until the next */
    g_hw.tick_overruns = 1;
    run_s(0.01);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    proto_msg clr = enable(PROTO_RUN_KEEP, 1);
    expect_ack(&clr);
    run_s(0.01);
    assert_false(status().faults & SUP_FLAG_DEGRADED);
    /* a watchdog that did not start: degraded for good, reported in Diag */
    boot();
    g_hw.wd_fail = true;
    app_init();
    run_s(0.1);
    expect_ack(&clr);
    run_s(0.01);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    proto_diag d = ask_diag(PROTO_DIAG_RUN);
    assert_false(d.p.run.health & PROTO_HEALTH_WATCHDOG_OK);
}

static void test_enable_refused_without_tick(void **state)
{
    (void)state;
    boot();
    /* the board's tick did not start: no interrupt will come */
    g_hw.tick_fail = true;
    g_hw.tick_masked = true;
    app_init();
    sim_run(POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    proto_msg sd = set_drive(NODE, 1500, 25000, 0), en = enable(PROTO_RUN_START, 0);
    expect_ack(&sd);
    proto_msg a = exchange(&en, PROTO_COMMAND_REJECT);
    assert_int_equal(a.u.answer.reason, FW_FAULT_ACTIVE);
    assert_false(g_hw.enabled);
    assert_int_equal(status().state, SUP_IDLE);
    proto_diag d = ask_diag(PROTO_DIAG_RUN);
    assert_false(d.p.run.health & PROTO_HEALTH_TICK_RUNNING);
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
    assert_int_equal(id.p.identity.pages, 15);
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
    hal_can_frame ir = {.id = proto_id(NODE, PROTO_INFO_REQUEST), .len = 1, .data = {15}};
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
        cmocka_unit_test(test_codec_round_trips_every_message),
        cmocka_unit_test(test_codec_byte_layout),
        cmocka_unit_test(test_codec_decode_errors),
        cmocka_unit_test(test_filters_pass_only_our_commands),
        cmocka_unit_test(test_node_id_after_save_and_reset),
        cmocka_unit_test(test_commands_and_answers),
        cmocka_unit_test(test_rejects_change_nothing_idle),
        cmocka_unit_test(test_rejects_change_nothing_running),
        cmocka_unit_test(test_rejects_change_nothing_fault),
        cmocka_unit_test(test_command_timeout),
        cmocka_unit_test(test_command_timeout_configurable),
        cmocka_unit_test(test_command_timeout_not_armed_without_can),
        cmocka_unit_test(test_keep_alive_stamped_after_the_poll_began),
        cmocka_unit_test(test_bus_off_reported_and_recovered),
        cmocka_unit_test(test_periods_in_ticks),
        cmocka_unit_test(test_at_most_eight_frames_per_poll),
        cmocka_unit_test(test_param_names_match_firmware),
        cmocka_unit_test(test_boot_command_broadcast_forms),
        cmocka_unit_test(test_sweep_refused_during_update),
        cmocka_unit_test(test_diag_codec),
        cmocka_unit_test(test_diag_pages),
        cmocka_unit_test(test_degraded_flag_and_health),
        cmocka_unit_test(test_enable_refused_without_tick),
        cmocka_unit_test(test_boot_command),
        cmocka_unit_test(test_boot_command_refused_running),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
