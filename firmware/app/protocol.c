/* protocol.c - see protocol.h: the command handlers. */
#include "firmware/app/protocol.h"

#include "firmware/app/approach.h"

#include "firmware/base/assert.h"
#include "hal/hal_can.h"
#include "firmware/app/approach.h"
#include "firmware/app/coeff_set.h"
#include "firmware/app/feed_rate.h"
#include "firmware/app/limits.h"
#include "firmware/app/recipes.h"
#include "firmware/app/regulator.h"
#include "firmware/app/reports.h"
#include "firmware/app/sensor_check.h"
#include "firmware/app/serial_addr.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"
#include "firmware/app/update.h"
#include "firmware/base/deadline.h"
#include "firmware/proto/link.h"
#include "firmware/proto/transfer.h"
#include "firmware/store/coeff_store.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

typedef struct {
    uint8_t node;
    uint8_t last_reject; /* Heartbeat.LastReject */
    bool armed;          /* a command was accepted: the timeout watches */
    bool was_bus_off;
    uint32_t ticks_per_ms;
    uint32_t last_cmd; /* tick of the last keep-alive (or of "nothing to watch") */
    uint32_t next_hb, next_status;
    uint32_t hb_period, status_period; /* ticks, as scheduled (0: Status off) */
    uint32_t bus_off_seen;             /* the driver's bus_off_count last seen */
    uint32_t bitrate;                  /* the bit rate CAN runs at */
    protocol_stats st;
} proto_state;

static proto_state P;

static uint32_t ms_ticks(int32_t ms)
{
    return ms > 0 ? (uint32_t)ms * P.ticks_per_ms : 0;
}

static void answer(uint8_t out_cmd, unsigned cmd, fw_status reason)
{
    proto_msg m = {.cmd = out_cmd};
    m.u.answer.command = (uint8_t)cmd;
    m.u.answer.reason = (uint8_t)reason;
    proto_link_send(&m);
}

static void send_param(uint8_t index)
{
    proto_msg m = {.cmd = PROTO_PARAM_VALUE};
    m.u.param.index = index;
    m.u.param.value = cfg_get((cfg_index)index);
    proto_link_send(&m);
}

/* An accepted SetDrive / Enable / HeartbeatRequest: the host is there. */
static void keep_alive(void)
{
    P.armed = true;
    P.last_cmd = tick_count();
}

/* ---- the block transfer's frames (transfer.h: the state machine) ---- */

/* Every op is answered with a TransferAck, or refused. A transfer is
 * point to point: broadcast frames are refused (BadValue), as every
 * node's answers would collide. */
/* Read: the stored coefficient set's blob, as sent (coeff_blob_read),
 * Count segments from FirstSegment, one ReadData each (a backup). */
static fw_status do_xfer_read(const proto_xfer_control *c)
{
    coeff_src src;
    if (c->target != TRANSFER_TARGET_COEFFS) {
        return FW_OUT_OF_RANGE;
    }
    if (coeff_store_find(&src, false) < 0) {
        return FW_BAD_DATA; /* none stored */
    }
    uint32_t segments = (src.len + PROTO_XFER_SEGMENT_BYTES - 1u) / PROTO_XFER_SEGMENT_BYTES;
    if (c->length >= segments || c->count > segments - c->length) {
        return FW_OUT_OF_RANGE;
    }
    for (uint32_t i = 0; i < c->count; i++) {
        proto_msg m = {.cmd = PROTO_READ_DATA};
        uint32_t seg = c->length + i, off = seg * PROTO_XFER_SEGMENT_BYTES;
        uint32_t n = src.len - off < PROTO_XFER_SEGMENT_BYTES ? src.len - off : PROTO_XFER_SEGMENT_BYTES;
        m.u.xfer_data.segment = (uint16_t)seg;
        coeff_blob_read(&src, off, m.u.xfer_data.data, n);
        proto_link_send(&m);
    }
    return FW_OK;
}

static fw_status do_xfer_control(const proto_msg *m)
{
    const proto_xfer_control *c = &m->u.xfer_control;
    if (m->node == PROTO_NODE_BROADCAST) {
        return FW_BAD_VALUE;
    }
    fw_status r = FW_OK;
    switch (c->op) {
    case PROTO_XFER_READ:
        return do_xfer_read(c);
    case PROTO_XFER_BEGIN:
        r = transfer_begin(c->target, c->length, c->crc32);
        break;
    case PROTO_XFER_END:
        r = transfer_end();
        break;
    case PROTO_XFER_ABORT:
        transfer_abort();
        break;
    default: /* PROTO_XFER_QUERY (the codec admits no other) */
        transfer_query();
        break;
    }
    if (r == FW_OK) {
        reports_xfer_ack();
    }
    return r;
}

static fw_status do_xfer_data(const proto_msg *m)
{
    if (m->node == PROTO_NODE_BROADCAST) {
        return FW_BAD_VALUE;
    }
    transfer_answer a;
    fw_status r = transfer_data(m->u.xfer_data.segment, m->u.xfer_data.data, &a);
    if (r == FW_OK && a == TRANSFER_ANSWER_ACK) {
        reports_xfer_ack();
    }
    return r;
}

static fw_status do_enable(const proto_enable *e)
{
    /* Clearing could succeed and the start then fail: the frame would be
     * rejected having changed something. So a frame does one or the other. */
    if (e->clear_faults && e->run == PROTO_RUN_START) {
        return FW_BAD_VALUE;
    }
    /* no tick to supervise them, or a main loop the tick gave up on */
    if (e->run == PROTO_RUN_START && !tick_supervising()) {
        return FW_FAULT_ACTIVE;
    }
    /* a transfer writes flash, which needs the outputs off (transfer.h) */
    if (e->run == PROTO_RUN_START && transfer_receiving()) {
        return FW_WRONG_STATE;
    }
    /* a BootCommand's reset is on its way (update.h): no new start */
    if (e->run == PROTO_RUN_START && update_reset_pending()) {
        return FW_WRONG_STATE;
    }
    if (e->clear_faults) {
        fw_status r = sup_clear_faults();
        if (r != FW_OK) {
            return r;
        }
        P.last_reject = FW_OK;
    }
    if (e->run != PROTO_RUN_KEEP) {
        /* a stop is always accepted, so after a clear nothing can fail */
        fw_status r = sup_enable(e->run == PROTO_RUN_START);
        if (r != FW_OK) {
            return r;
        }
    }
    return FW_OK;
}

static fw_status do_config(uint8_t action)
{
    if (action == PROTO_ACTION_SAVE) {
        return cfg_save();
    }
    /* the coefficient sets: IDLE only, checked there */
    if (action == PROTO_ACTION_USE_STORED_COEFFS) {
        return coeff_set_activate();
    }
    if (action == PROTO_ACTION_USE_BUILTIN_COEFFS) {
        return coeff_set_use_builtin();
    }
    if (action != PROTO_ACTION_RESET_DEFAULTS) {
        return FW_BAD_VALUE;
    }
    /* the defaults' limits need not admit a running drive's setpoint */
    if (!tick_outputs_off()) {
        return FW_WRONG_STATE;
    }
    cfg_reset_defaults();
    cfg_apply();
    return FW_OK;
}

/* ---- the identification sweep (sweep.h) ---- */
static fw_status do_sweep_start(const proto_sweep_start *q)
{
    /* as Enable's start: a transfer writes flash with the outputs off, and
     * a reset on its way would cut the sweep short */
    if (transfer_receiving() || update_reset_pending()) {
        return FW_WRONG_STATE;
    }
    sweep_request r = {.f0_cHz = q->f0_cHz,
                       .f1_cHz = q->f1_cHz,
                       .step_cHz = q->step_cHz,
                       .dwell_4ms = q->dwell_4ms,
                       .voltage_500mV = q->voltage_500mV};
    return sweep_start(&r);
}

/* BootCommand (update.h): to this node, or broadcast in the all-nodes form
 * only (proto_boot_action: a plain broadcast, or the all-nodes form to one
 * node, is BadValue); the ack goes out before the reset update_poll makes
 * later. */
static fw_status do_boot_command(const proto_msg *m)
{
    int a = proto_boot_action(m->u.action, m->node == PROTO_NODE_BROADCAST);
    if (a < 0) {
        return FW_BAD_VALUE;
    }
    fw_status r = update_boot_command((uint8_t)a);
    if (r == FW_OK) {
        answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
    }
    return r;
}

/* RecipeCommand (recipes.h): point to point but for Select (each node
 * selects its own slot; the other ops' answers would collide). */
static fw_status do_recipe(const proto_msg *m)
{
    if (m->node == PROTO_NODE_BROADCAST && m->u.recipe.op != PROTO_RECIPE_SELECT) {
        return FW_BAD_VALUE;
    }
    fw_status r = recipes_command(&m->u.recipe);
    if (r == FW_OK && m->u.recipe.op == PROTO_RECIPE_SELECT) {
        keep_alive(); /* a set point, as SetDrive's */
    }
    return r;
}

/* CAN at rate with the filters of this node's commands, the broadcast
 * ones and NodeAssign (node 0 only: no feeder sends from node 0); the cmd
 * range 0x10..0x1F (feeders' output) never reaches the handler. */
static bool can_start(uint32_t rate)
{
    /* This node's commands and the broadcast ones; of the cmd range
     * 0x10..0x1F (feeders' output) only NodeAssign at node 0 and
     * SetFeedRate (0x1D, the host's range being full) to this node. */
    const hal_can_filter filters[4] = {
        {.match = (uint16_t)proto_id(P.node, 0), .mask = PROTO_NODE_MASK | PROTO_TO_FEEDER_LIMIT},
        {.match = (uint16_t)proto_id(PROTO_NODE_BROADCAST, 0), .mask = PROTO_NODE_MASK | PROTO_TO_FEEDER_LIMIT},
        {.match = (uint16_t)proto_id(PROTO_NODE_BROADCAST, PROTO_NODE_ASSIGN), .mask = 0x7FFu},
        {.match = (uint16_t)proto_id(P.node, PROTO_SET_FEED_RATE), .mask = 0x7FFu},
    };
    P.bitrate = rate;
    return hal_can_start(rate, filters, 4) == 0;
}

/* NodeAssign addressed to this node (serial_addr.h): the id stored
 * (power-safe, the rest of the stored configuration as it was) and in use
 * at once: the controller restarted with the new filters, the answer and a
 * Heartbeat from the new id. Refused (from the old id, nothing changed):
 * an id outside 1..63, the outputs on, a transfer writing or a reset on
 * its way (WrongState), a flash error (Storage). */
static fw_status do_node_assign(uint8_t node)
{
    if (transfer_receiving() || update_reset_pending()) {
        return FW_WRONG_STATE;
    }
    fw_status r = cfg_save_node_id(node);
    if (r != FW_OK) {
        return r;
    }
    P.node = node;
    proto_link_set_node(node);
    P.st.can_started = can_start(P.bitrate);
    P.next_hb = tick_count();
    answer(PROTO_COMMAND_ACK, PROTO_NODE_ASSIGN, FW_OK);
    return FW_OK;
}

/* Carries out a decoded command and sends its answer; or returns why not
 * (nothing done, nothing sent). */
static fw_status execute(const proto_msg *m)
{
    fw_status r = FW_OK;
    switch (m->cmd) {
    case PROTO_SET_DRIVE:
        r = sup_set_drive(m->u.set_drive.voltage_dV, m->u.set_drive.freq_cHz, m->u.set_drive.ramp_ms);
        if (r == FW_OK) {
            regulator_stop(); /* SetDrive is the open loop: it ends a closed one */
            approach_set_drive(m->u.set_drive.voltage_dV, m->u.set_drive.freq_cHz); /* a band: the flag */
            keep_alive();
            answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
        }
        return r;
    case PROTO_SET_SPEED: /* the closed loop (regulator.h) */
    case PROTO_SET_AMPLITUDE:
        r = m->cmd == PROTO_SET_SPEED
                ? regulator_set_speed(m->u.setpoint.value, m->u.setpoint.freq_cHz, m->u.setpoint.ramp_ms)
                : regulator_set_amplitude(m->u.setpoint.value, m->u.setpoint.freq_cHz, m->u.setpoint.ramp_ms);
        if (r == FW_OK) {
            keep_alive();
            answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
        }
        return r;
    case PROTO_SET_FEED_RATE: /* parts per minute (feed_rate.h) */
        r = feed_rate_set(m->u.setpoint.value, m->u.setpoint.freq_cHz, m->u.setpoint.ramp_ms);
        if (r == FW_OK) {
            keep_alive();
            answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
        }
        return r;
    case PROTO_ENABLE:
        r = do_enable(&m->u.enable);
        if (r == FW_OK) {
            keep_alive();
            answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
        }
        return r;
    case PROTO_INFO_REQUEST:
        return reports_info(m->u.info_page);
    case PROTO_HEARTBEAT_REQUEST:
        keep_alive();
        if (m->u.hb_request.heartbeat) {
            reports_heartbeat(P.last_reject);
        }
        if (m->u.hb_request.status) {
            reports_status();
        }
        return FW_OK;
    case PROTO_GET_PARAM:
        if (!cfg_describe(m->u.param.index)) {
            return FW_UNKNOWN_COMMAND;
        }
        send_param(m->u.param.index);
        return FW_OK;
    case PROTO_SET_PARAM:
        r = cfg_set(m->u.param.index, m->u.param.value);
        if (r == FW_OK) {
            if (m->u.param.index == CFG_CMD_TIMEOUT_MS) {
                P.last_cmd = tick_count();
            }
            send_param(m->u.param.index);
        }
        return r;
    case PROTO_CONFIG_COMMAND:
        r = do_config(m->u.action);
        if (r == FW_OK) {
            answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
        }
        return r;
    case PROTO_DIAG_REQUEST:
        return reports_diag(m->u.diag_page, P.st.can_started);
    case PROTO_SWEEP_START:
        r = do_sweep_start(&m->u.sweep_start);
        if (r == FW_OK) {
            keep_alive(); /* the sweep drives: the command timeout watches it */
            answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
        }
        return r;
    case PROTO_TRANSFER_CONTROL:
        return do_xfer_control(m);
    case PROTO_TRANSFER_DATA:
        return do_xfer_data(m);
    case PROTO_BOOT_COMMAND:
        return do_boot_command(m);
    case PROTO_RECIPE_COMMAND:
        return do_recipe(m);
    case PROTO_NODE_ASSIGN: /* protocol_handle let only this node's Assign through */
        return do_node_assign(m->u.node_assign.node);
    default: /* decoded, so a feeder -> host message, which protocol_handle ignores */
        return FW_UNKNOWN_COMMAND;
    }
}

void protocol_handle(const hal_can_frame *f)
{
    FW_ASSERT(f != 0);
    unsigned node = proto_id_node(f->id), cmd = proto_id_cmd(f->id);
    /* Not a command for us: stay silent (a feeder that answered another's
     * output would start an endless exchange with a duplicate node id).
     * Which cmds are commands at which id: messages.def's rule
     * (protocol.h: PROTO_RX_ONE, PROTO_RX_ALL; NodeAssign only at node 0,
     * SetFeedRate only at this node's id). */
    bool assign = f->id == proto_id(PROTO_NODE_BROADCAST, PROTO_NODE_ASSIGN);
    if ((f->flags & HAL_CAN_FLAG_EXT) || f->id > 0x7FFu || (node != P.node && node != PROTO_NODE_BROADCAST) ||
        (cmd >= PROTO_TO_FEEDER_LIMIT &&
         (((unsigned)(node == P.node ? PROTO_RX_ONE : PROTO_RX_ALL) >> (cmd - PROTO_TO_FEEDER_LIMIT)) & 1u) == 0)) {
        P.st.ignored++;
        return;
    }
    proto_msg m = {0}; /* every field defined, whatever the decoder fills */
    fw_status r = proto_decode_command(f, &m);
    /* a Select, or an Assign for another serial: no answer */
    if (r == FW_OK && assign && !serial_addr_match(&m.u.node_assign, tick_count(), P.ticks_per_ms)) {
        P.st.ignored++;
        return;
    }
    if (r == FW_OK) {
        r = execute(&m);
    }
    if (r == FW_OK) {
        P.st.accepted++;
        /* the self-confirmation's "heard the bus": a command carried out,
         * addressed to this node or broadcast (a host that only broadcasts
         * confirms its nodes too) */
        update_heard_bus();
        return;
    }
    P.st.rejected++;
    P.last_reject = (uint8_t)r;
    answer(PROTO_COMMAND_REJECT, cmd, r);
}

/* Bus-off: raise the flag on each new one; report at once when back. */
static bool check_bus(uint32_t now)
{
    hal_can_status cs;
    hal_can_get_status(&cs);
    bool off = cs.state == HAL_CAN_BUS_OFF;
    bool new_event = cs.bus_off_count != P.bus_off_seen || (off && !P.was_bus_off);
    if (new_event) {
        P.bus_off_seen = cs.bus_off_count;
        P.st.bus_off_events++;
        sup_set_flag(SUP_FLAG_CAN_BUS_OFF, true);
    }
    if (!off && (P.was_bus_off || new_event)) {
        P.next_hb = now;
    }
    P.was_bus_off = off;
    return off;
}

static void check_timeout(uint32_t now)
{
    int32_t ms = cfg_get(CFG_CMD_TIMEOUT_MS);
    /* nothing to watch: the interval starts afresh when there is */
    if (!P.armed || ms <= 0 || tick_outputs_off()) {
        P.last_cmd = now;
        return;
    }
    /* Signed, as deadline_reached(): a keep-alive handled in this poll is stamped with a
     * later tick than now (the tick runs on meanwhile), and an unsigned
     * now - last_cmd would wrap to a huge interval. */
    if (!deadline_reached(now, P.last_cmd + ms_ticks(ms))) {
        return;
    }
    P.last_cmd = now;
    sup_status s;
    sup_get_status(&s);
    /* a drive already stopping is left to its ramp */
    if (s.state == SUP_RAMPING || s.state == SUP_RUNNING) {
        sup_command_timeout();
        P.st.timeouts++;
    }
}

/* The deadline after a send: one period after the last deadline (a late
 * poll does not make the period drift); more than a period late, one
 * period from now (the missed one is skipped, not sent in a burst). */
static uint32_t after_send(uint32_t deadline, uint32_t period, uint32_t now)
{
    deadline += period;
    return deadline_reached(now, deadline) ? now + period : deadline;
}

static void periodic(uint32_t now, bool bus_off)
{
    /* a changed period counts from the last send (unsigned: wraps right) */
    uint32_t hb = ms_ticks(cfg_get(CFG_HEARTBEAT_MS));
    if (hb != P.hb_period) {
        P.next_hb += hb - P.hb_period;
        P.hb_period = hb;
    }
    if (deadline_reached(now, P.next_hb)) {
        /* frames queued while off the bus would go out stale */
        if (!bus_off) {
            reports_heartbeat(P.last_reject);
        }
        P.next_hb = after_send(P.next_hb, hb, now);
    }
    uint32_t st = ms_ticks(cfg_get(CFG_STATUS_MS)); /* 0: off */
    if (st != P.status_period) {
        P.next_status = P.status_period ? P.next_status + (st - P.status_period) : now;
        P.status_period = st;
    }
    if (st && deadline_reached(now, P.next_status)) {
        if (!bus_off) {
            reports_status();
        }
        P.next_status = after_send(P.next_status, st, now);
    }
}

void protocol_poll(void)
{
    uint32_t now = tick_count();
    bool off = check_bus(now);
    hal_can_frame f;
    for (unsigned i = 0; i < PROTO_RX_PER_POLL && hal_can_receive(&f); i++) {
        P.st.rx_frames++;
        protocol_handle(&f);
    }
    check_timeout(now);
    if (transfer_poll()) {
        reports_xfer_ack(); /* timed out: the host hears why */
    }
    periodic(now, off);
}

void protocol_init(void)
{
    P = (proto_state){0};
    P.node = (uint8_t)cfg_get(CFG_NODE_ID);
    proto_link_init(P.node);
    reports_init();
    P.ticks_per_ms = tick_coeffs()->tick_hz / 1000u;
    uint32_t now = tick_count();
    P.last_cmd = now;
    /* the first Heartbeat (and Status) at the first poll: "I am here" */
    P.hb_period = ms_ticks(cfg_get(CFG_HEARTBEAT_MS));
    P.next_hb = now;
    P.status_period = ms_ticks(cfg_get(CFG_STATUS_MS));
    P.next_status = now;
    P.st.can_started = can_start((uint32_t)cfg_get(CFG_BITRATE)) || can_start(500000u);
    hal_can_status cs;
    hal_can_get_status(&cs);
    P.bus_off_seen = cs.bus_off_count;
    transfer_reset();
    recipes_init();
}

uint8_t protocol_node(void)
{
    return P.node;
}

void protocol_get_stats(protocol_stats *s)
{
    *s = P.st;
    s->tx_dropped = proto_link_dropped();
}

bool protocol_can_started(void)
{
    return P.st.can_started;
}
