/* The CAN protocol's codec (firmware/proto/protocol.c), pure: every
 * message round trips, the byte layout, every decode error, encode
 * refusals; and the wire values protocol.h names for the host tools are
 * the firmware modules' own (compile-time). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "firmware/app/feed_rate.h"
#include "tests/protocol/proto_sim.h"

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
                   SAME(PROTO_EXT_TRACKED_VALID, REG_FLAG_TRACKED_VALID) &&
                   SAME(PROTO_EXT_MODEL_DISAGREES, REG_FLAG_MODEL_DISAGREES) &&
                   SAME(PROTO_EXT_PLANT_CHANGED, REG_FLAG_PLANT_CHANGED) && PROTO_STATUS_EXT_FLAGS_MASK == 0xFFu,
               "StatusExt.Flags");
_Static_assert(SAME(PROTO_FR_ACTIVE, FEED_RATE_ACTIVE) && SAME(PROTO_FR_SATURATED, FEED_RATE_SATURATED) &&
                   SAME(PROTO_FR_COUNTING, FEED_RATE_COUNTING) && SAME(PROTO_FR_BRANCH, FEED_RATE_BRANCH) &&
                   SAME(PROTO_FR_MEASURING, FEED_RATE_MEASURING),
               "FeedRateStatus.Flags");
_Static_assert(SAME(PROTO_XFER_STATE_MAX, TRANSFER_ERROR), "TransferAck.State");
_Static_assert(SAME(PROTO_STORED_NONE, COEFF_STORED_NONE) && SAME(PROTO_STORED_VALID, COEFF_STORED_VALID) &&
                   SAME(PROTO_STORED_ACTIVE, COEFF_STORED_ACTIVE) && SAME(PROTO_STORED_WRITING, COEFF_STORED_WRITING),
               "DeviceInfo SET page, StoredState");
#undef SAME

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
    PROTO_RECIPE_COMMAND, PROTO_RECIPE_INFO, PROTO_READ_DATA,
    /* a node id by serial, the feed rate */
    PROTO_NODE_ASSIGN, PROTO_SET_FEED_RATE, PROTO_FEED_RATE_STATUS};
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
        /* State's bits 0-6, TrackFull its bit 7 */
        m.u.heartbeat = (proto_heartbeat){(uint8_t)(rnd() & 0x7Fu), (uint16_t)rnd(), (uint8_t)rnd(), (uint8_t)rnd(),
                                          (uint8_t)(rnd() & 1u)};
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
    case PROTO_NODE_ASSIGN: {
        proto_node_assign *a = &m.u.node_assign;
        a->op = (uint8_t)(1 + rnd() % 2);
        unsigned n = a->op == PROTO_ASSIGN_SELECT ? PROTO_SERIAL_A_BYTES : PROTO_SERIAL_B_BYTES;
        for (unsigned i = 0; i < n; i++) {
            a->serial[i] = (uint8_t)rnd();
        }
        a->node = a->op == PROTO_ASSIGN_ASSIGN ? (uint8_t)rnd() : 0u;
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
    case PROTO_SET_FEED_RATE:
        m.u.setpoint = (proto_setpoint){(uint16_t)rnd(), (uint16_t)rnd(), (uint16_t)rnd()};
        break;
    case PROTO_FEED_RATE_STATUS:
        m.u.feed_rate = (proto_feed_rate){(uint16_t)rnd(), (int16_t)rnd(), (uint16_t)rnd(),
                                          (uint8_t)(rnd() & PROTO_FEED_RATE_FLAGS_MASK), (uint8_t)rnd()};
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
    case PROTO_NODE_ASSIGN:
        assert_int_equal(a->u.node_assign.op, b->u.node_assign.op);
        assert_memory_equal(a->u.node_assign.serial, b->u.node_assign.serial, PROTO_SERIAL_A_BYTES);
        assert_int_equal(a->u.node_assign.node, b->u.node_assign.node);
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
    case PROTO_FEED_RATE_STATUS:
        assert_memory_equal(&a->u.feed_rate, &b->u.feed_rate, sizeof a->u.feed_rate);
        break;
    case PROTO_SET_SPEED: /* the closed loop's setpoints */
    case PROTO_SET_AMPLITUDE:
    case PROTO_SET_FEED_RATE:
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
    hb.u.heartbeat = (proto_heartbeat){SUP_RUNNING, 0x0150, FW_NO_SETPOINT, 200, 0};
    f = frame_of(&hb);
    const uint8_t want_hb[] = {2, 0x50, 0x01, 7, 200};
    assert_int_equal(f.id, 0x50);
    assert_memory_equal(f.data, want_hb, 5);
    /* TrackFull: State's bit 7, the state itself unchanged */
    hb.u.heartbeat.track_full = 1;
    f = frame_of(&hb);
    assert_int_equal(f.data[0], 0x82);
    proto_msg back;
    assert_int_equal(proto_decode(&f, &back), FW_OK);
    assert_int_equal(back.u.heartbeat.state, SUP_RUNNING);
    assert_int_equal(back.u.heartbeat.track_full, 1);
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
    bad.cmd = 0x1F; /* unassigned (0x1D is SetFeedRate now, 0x1E FeedRateStatus) */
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

/* A node's halves: each message the way the node meets it and no other;
 * the whole codec's frame for it, byte for byte. */
static void test_codec_node_halves(void **st)
{
    (void)st;
    for (size_t c = 0; c < NCMDS; c++) {
        proto_msg m = random_msg(ALL_CMDS[c]), back;
        hal_can_frame whole, half = {.id = 0x5A5, .len = 3};
        assert_int_equal(proto_encode(&m, &whole), 0);
        bool to_node = PROTO_TO_NODE(ALL_CMDS[c]);
        assert_int_equal(proto_encode_report(&m, &half), to_node ? -1 : 0);
        if (to_node) {
            assert_int_equal(half.id, 0x5A5); /* untouched */
            assert_int_equal(proto_decode_command(&whole, &back), FW_OK);
            assert_int_equal(back.cmd, m.cmd);
        } else {
            assert_memory_equal(&half, &whole, sizeof whole);
            assert_int_equal(proto_decode_command(&whole, &back), FW_UNKNOWN_COMMAND);
        }
    }
    assert_true(PROTO_TO_NODE(PROTO_SET_FEED_RATE) && PROTO_TO_NODE(PROTO_NODE_ASSIGN) && PROTO_TO_NODE(PROTO_ENABLE));
    assert_false(PROTO_TO_NODE(PROTO_HEARTBEAT) || PROTO_TO_NODE(PROTO_FEED_RATE_STATUS));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_codec_round_trips_every_message),
        cmocka_unit_test(test_codec_byte_layout),
        cmocka_unit_test(test_codec_decode_errors),
        cmocka_unit_test(test_codec_node_halves),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
