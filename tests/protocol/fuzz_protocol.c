/* libFuzzer target for the CAN frame handler (firmware/app/protocol.c) with
 * the whole portable firmware on host-sim's HAL (host-sim/hal/hal_sim.c).
 *
 * The input is a script of 12-byte records, run on a freshly booted
 * firmware:
 *   byte 0, bits 0-1: 0 a frame, handled at once (protocol_handle);
 *                     1 a frame through the receive queue and app_poll;
 *                     2 ticks: control_tick() 1..64 times (app_poll every 8),
 *                       or with bit 7 a jump of the tick clock by bytes 1-3
 *                       (timeouts and periods without running them);
 *                     3 the CAN controller's state (byte 1 % 5, bus-off
 *                       count + (byte 2 & 1)) and the break input (byte 3)
 *   frames: bits 2-3 of byte 0 the RTR/EXT flags, bytes 1-2 the id, byte 3
 *           the length (0..15: beyond 8 too), bytes 4-11 the data.
 * Besides the sanitizers (ASan, UBSan) and libFuzzer's time limit (the
 * handler is bounded), it checks for every frame handled at once:
 *   - every frame the firmware sends decodes and carries its node id;
 *   - a frame not for us (another node, the feeder -> host range,
 *     extended) gets no answer and changes nothing;
 *   - a command for us gets exactly its answer: one CommandReject, or one
 *     CommandAck / ParamValue (HeartbeatRequest: the Heartbeat and Status
 *     it asks for);
 *   - a rejected command changes nothing (state, faults, setpoint, drive
 *     targets, configuration, flash, the block transfer's state);
 *   - the block transfer (a contract-checking RAM sink on target 14):
 *     TransferControl answered by one TransferAck, TransferData by at most
 *     one; the sink sees begin, then writes at contiguous increasing
 *     offsets within the length, then one commit or abort, and a commit
 *     only with every byte written.
 * Run by tests/protocol/fuzz-protocol.sh (make test: short; make fuzz). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/protocol.h"
#include "firmware/proto/protocol.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/proto/transfer.h"
#include "host-sim/hal/sim_hw.h"

#define CHECK(c)     \
    do {             \
        if (!(c)) {  \
            abort(); \
        }            \
    } while (0)

enum { RECORD = 12, MAX_RECORDS = 96 };

typedef struct {
    sup_state state;
    uint16_t faults, target_v;
    uint32_t target_f;
    int32_t amp_target, amp_step;
    uint32_t inc_target, inc_step;
    bool outputs_on, pwm;
    int32_t cfg[CFG_COUNT];
    uint32_t nvm_writes, nvm_erases;
    transfer_status xfer;
    uint32_t reg_mode, reg_setpoint; /* the closed loop */
} snapshot;

/* ---- the block transfer's sink for target 14: checks its contract ---- */

enum { FUZZ_TARGET = 14 };
static struct {
    bool open;
    uint32_t len, at;
} fs;

static fw_status fs_begin(uint32_t total_len, uint32_t total_crc32)
{
    (void)total_crc32;
    CHECK(!fs.open && total_len > 0 && total_len <= TRANSFER_MAX_BYTES);
    if (total_len > 4096) {
        return FW_OUT_OF_RANGE; /* a sink's own limit */
    }
    fs.open = true;
    fs.len = total_len;
    fs.at = 0;
    return FW_OK;
}

static fw_status fs_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    (void)data;
    CHECK(fs.open && offset == fs.at && len > 0 && len <= fs.len - offset && offset % TRANSFER_BLOCK_BYTES == 0);
    fs.at += len;
    return FW_OK;
}

static fw_status fs_commit(void)
{
    CHECK(fs.open && fs.at == fs.len);
    fs.open = false;
    return FW_OK;
}

static void fs_abort(void)
{
    CHECK(fs.open);
    fs.open = false;
}

static const transfer_sink fuzz_sink = {fs_begin, fs_write, fs_commit, fs_abort};

static void take(snapshot *s)
{
    memset(s, 0, sizeof *s);
    sup_status st;
    sup_get_status(&st);
    s->state = st.state;
    s->faults = st.faults;
    s->target_v = st.target_voltage_dV;
    s->target_f = st.target_freq_cHz;
    const drive_state *d = &control()->drive;
    s->amp_target = d->amp_target;
    s->amp_step = d->amp_step;
    s->inc_target = d->inc_target;
    s->inc_step = d->inc_step;
    s->outputs_on = control()->outputs_on;
    s->pwm = g_hw.enabled;
    for (int i = 0; i < CFG_COUNT; i++) {
        s->cfg[i] = cfg_get((cfg_index)i);
    }
    s->nvm_writes = g_hw.nvm_writes;
    s->nvm_erases = g_hw.nvm_erases;
    transfer_get(&s->xfer);
    reg_status rg;
    regulator_get(&rg);
    s->reg_mode = (uint32_t)rg.mode;
    s->reg_setpoint = rg.setpoint;
}

static bool same(const snapshot *a, const snapshot *b)
{
    return memcmp(a, b, sizeof *a) == 0;
}

static void boot(void)
{
    sim_hw_reset(false);
    /* a healthy board: 300 V bus, no current, the accelerometer at zero */
    g_hw.adc.vbus = 3000;
    g_hw.adc.current = 2048;
    g_hw.adc.motion = 2048;
    transfer_register(FUZZ_TARGET, &fuzz_sink);
    app_init(); /* protocol_init aborts a transfer the last input left */
    CHECK(!fs.open);
}

static void drain(void)
{
    hal_can_frame f;
    while (sim_can_collect(&f)) {
    }
}

static void ticks(unsigned n)
{
    for (unsigned i = 0; i < n; i++) {
        g_hw.tick_fn();
        g_hw.ticks++;
        if (g_hw.ticks % 8 == 0) {
            app_poll();
        }
    }
}

static void handle_checked(const hal_can_frame *f)
{
    drain();
    snapshot before, after;
    protocol_stats s0, s1;
    take(&before);
    protocol_get_stats(&s0);
    protocol_handle(f);
    protocol_get_stats(&s1);
    take(&after);
    unsigned node = proto_id_node(f->id), cmd = proto_id_cmd(f->id);
    /* NodeAssign (0x1F at node 0) is a command too; a Select, or an Assign
     * for another serial, is ignored though it is for us */
    bool assign = !(f->flags & HAL_CAN_FLAG_EXT) && f->id == proto_id(PROTO_NODE_BROADCAST, PROTO_NODE_ASSIGN);
    bool for_us = !(f->flags & HAL_CAN_FLAG_EXT) && f->id <= 0x7FF &&
                  (((node == protocol_node() || node == PROTO_NODE_BROADCAST) &&
                    (cmd < PROTO_TO_FEEDER_LIMIT || assign)) ||
                   (node == protocol_node() && cmd == PROTO_SET_FEED_RATE));
    uint32_t ignored = s1.ignored - s0.ignored, rejected = s1.rejected - s0.rejected,
             accepted = s1.accepted - s0.accepted;
    CHECK(ignored + rejected + accepted == 1);
    CHECK(ignored == !for_us || (assign && ignored));
    if (!accepted) {
        CHECK(same(&before, &after));
    }
    int n = 0, rejects = 0, hbs = 0, sts = 0, exts = 0, others = 0, xacks = 0;
    bool xfer_cmd = cmd == PROTO_TRANSFER_CONTROL || cmd == PROTO_TRANSFER_DATA;
    hal_can_frame out;
    while (sim_can_collect(&out)) {
        proto_msg m;
        CHECK(proto_decode(&out, &m) == FW_OK);
        CHECK(m.node == protocol_node());
        n++;
        if (m.cmd == PROTO_COMMAND_REJECT) {
            rejects++;
            CHECK(m.u.answer.command == cmd && m.u.answer.reason != FW_OK);
        } else if (m.cmd == PROTO_HEARTBEAT) {
            hbs++;
        } else if (m.cmd == PROTO_STATUS) {
            sts++;
        } else if (m.cmd == PROTO_TRANSFER_ACK) {
            CHECK(xfer_cmd && m.u.xfer_ack.window == TRANSFER_WINDOW);
            xacks++;
        } else if (m.cmd == PROTO_STATUS_EXT) {
            exts++; /* with every Status */
        } else {
            CHECK(m.cmd == PROTO_COMMAND_ACK || m.cmd == PROTO_PARAM_VALUE || m.cmd == PROTO_DIAG ||
                  m.cmd == PROTO_DEVICE_INFO);
            /* a Diag answers a DiagRequest for its page, a DeviceInfo an InfoRequest */
            CHECK((m.cmd == PROTO_DIAG) == (cmd == PROTO_DIAG_REQUEST));
            CHECK((m.cmd == PROTO_DEVICE_INFO) == (cmd == PROTO_INFO_REQUEST));
            if (m.cmd == PROTO_DIAG) {
                CHECK(m.u.diag.page == f->data[0]);
            }
            if (m.cmd == PROTO_DEVICE_INFO) {
                CHECK(m.u.info.page == f->data[0]);
            }
            if (m.cmd == PROTO_COMMAND_ACK) {
                CHECK(m.u.answer.command == cmd);
            }
            others++;
        }
    }
    /* a stopped controller sends nothing (the answers are counted lost) */
    if (g_hw.can.state == HAL_CAN_STOPPED) {
        CHECK(n == 0);
        return;
    }
    if (ignored) {
        CHECK(n == 0);
    } else if (rejected) {
        CHECK(n == 1 && rejects == 1);
    } else if (xfer_cmd) { /* TransferData: silent but for a window, a gap, an error */
        CHECK(n == xacks && (cmd == PROTO_TRANSFER_DATA ? n <= 1 : n == 1));
    } else if (cmd == PROTO_HEARTBEAT_REQUEST) {
        CHECK(others == 0 && hbs == (f->data[0] & 1) && sts == ((f->data[0] >> 1) & 1) && exts == sts &&
              same(&before, &after));
    } else {
        CHECK(n == 1 && others == 1 &&
              ((cmd != PROTO_GET_PARAM && cmd != PROTO_DIAG_REQUEST && cmd != PROTO_INFO_REQUEST) ||
               same(&before, &after)));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    boot();
    size_t records = size / RECORD;
    if (records > MAX_RECORDS) {
        records = MAX_RECORDS;
    }
    for (size_t r = 0; r < records; r++) {
        const uint8_t *p = data + r * RECORD;
        unsigned op = p[0] & 3u;
        if (op <= 1) {
            hal_can_frame f;
            memset(&f, 0, sizeof f);
            f.flags = (uint8_t)((p[0] >> 2) & 3u); /* HAL_CAN_FLAG_RTR | HAL_CAN_FLAG_EXT */
            f.id = (uint32_t)(p[1] | p[2] << 8) & ((f.flags & HAL_CAN_FLAG_EXT) ? 0x1FFFFFFFu : 0x7FFu);
            f.len = p[3] & 15u;
            memcpy(f.data, p + 4, 8);
            if (op == 0) {
                handle_checked(&f);
            } else {
                sim_can_inject(&f);
                ticks(8);
            }
        } else if (op == 2) {
            if (p[0] & 0x80u) {
                control()->ticks += (uint32_t)(p[1] | p[2] << 8 | p[3] << 16);
                app_poll();
            } else {
                ticks(1u + (p[1] & 63u));
            }
        } else {
            g_hw.can.state = (hal_can_state)(p[1] % 5u);
            g_hw.can.bus_off_count += p[2] & 1u;
            g_hw.break_input = p[3] & 1u;
            if (g_hw.break_input) {
                g_hw.break_latched = true;
                g_hw.enabled = false;
            }
            app_poll();
        }
        drain();
    }
    return 0;
}
