/* protocol.c - see protocol.h.
 *
 * First the codec (pure, shared with the host tools), then the handler
 * (firmware only: left out with -DPROTOCOL_CODEC_ONLY). */
#include "firmware/proto/protocol.h"

#include "firmware/base/bytes.h"

/* ---- the codec ---- */

int proto_dlc(unsigned cmd)
{
    switch (cmd) {
    case PROTO_ENABLE:
    case PROTO_HEARTBEAT_REQUEST:
    case PROTO_GET_PARAM:
    case PROTO_CONFIG_COMMAND:
    case PROTO_DIAG_REQUEST:
    case PROTO_INFO_REQUEST:
    case PROTO_BOOT_COMMAND:
    case PROTO_COMMAND_ACK:
        return 1;
    case PROTO_COMMAND_REJECT:
        return 2;
    case PROTO_SET_PARAM:
    case PROTO_PARAM_VALUE:
    case PROTO_HEARTBEAT:
        return 5;
    case PROTO_SET_DRIVE:
    case PROTO_SET_SPEED:
    case PROTO_SET_AMPLITUDE:
        return 6;
    case PROTO_DEVICE_INFO:
    case PROTO_STATUS:
    case PROTO_DIAG:
    case PROTO_SWEEP_START:
    case PROTO_SWEEP_POINT:
    case PROTO_SWEEP_RESULT:
    case PROTO_TRANSFER_CONTROL:
    case PROTO_TRANSFER_DATA:
    case PROTO_TRANSFER_ACK:
    case PROTO_STATUS_EXT:
        return 8;
    default:
        return -1;
    }
}

const char *proto_cmd_name(unsigned cmd)
{
    switch (cmd) {
    case PROTO_ENABLE:
        return "Enable";
    case PROTO_SET_DRIVE:
        return "SetDrive";
    case PROTO_HEARTBEAT_REQUEST:
        return "HeartbeatRequest";
    case PROTO_GET_PARAM:
        return "GetParam";
    case PROTO_INFO_REQUEST:
        return "InfoRequest";
    case PROTO_DEVICE_INFO:
        return "DeviceInfo";
    case PROTO_SET_PARAM:
        return "SetParam";
    case PROTO_CONFIG_COMMAND:
        return "ConfigCommand";
    case PROTO_DIAG_REQUEST:
        return "DiagRequest";
    case PROTO_HEARTBEAT:
        return "Heartbeat";
    case PROTO_COMMAND_REJECT:
        return "CommandReject";
    case PROTO_COMMAND_ACK:
        return "CommandAck";
    case PROTO_STATUS:
        return "Status";
    case PROTO_PARAM_VALUE:
        return "ParamValue";
    case PROTO_DIAG:
        return "Diag";
    case PROTO_SWEEP_START:
        return "SweepStart";
    case PROTO_SWEEP_POINT:
        return "SweepPoint";
    case PROTO_SWEEP_RESULT:
        return "SweepResult";
    case PROTO_TRANSFER_CONTROL:
        return "TransferControl";
    case PROTO_TRANSFER_DATA:
        return "TransferData";
    case PROTO_TRANSFER_ACK:
        return "TransferAck";
    case PROTO_SET_SPEED:
        return "SetSpeed";
    case PROTO_SET_AMPLITUDE:
        return "SetAmplitude";
    case PROTO_STATUS_EXT:
        return "StatusExt";
    case PROTO_BOOT_COMMAND:
        return "BootCommand";
    default:
        return 0;
    }
}

/* Diag's page fields into d[1..7] (d[0] the page); -1 for a page that
 * does not exist or a field beyond its bits. Unused bytes stay zero. */
static int encode_diag(const proto_diag *g, uint8_t *d)
{
    d[0] = g->page;
    switch (g->page) {
    case PROTO_DIAG_RESET:
        d[1] = g->p.reset.cause;
        d[2] = g->p.reset.exception;
        le_put32(d + 3, g->p.reset.pc);
        return 0;
    case PROTO_DIAG_TIMING:
        le_put32(d + 1, g->p.timing.overruns);
        le_put16(d + 5, g->p.timing.worst_ns);
        d[7] = g->p.timing.clock;
        return 0;
    case PROTO_DIAG_CAN:
        d[1] = g->p.can.state;
        d[2] = g->p.can.tec;
        d[3] = g->p.can.rec;
        le_put16(d + 4, g->p.can.bus_off);
        return 0;
    case PROTO_DIAG_QUEUES:
        le_put16(d + 1, g->p.queues.rx_overflow);
        le_put16(d + 3, g->p.queues.tx_overflow);
        le_put16(d + 5, g->p.queues.tx_failed);
        d[7] = g->p.queues.fifo_overruns;
        return 0;
    case PROTO_DIAG_RUN:
        if (g->p.run.health & ~PROTO_HEALTH_MASK) {
            return -1;
        }
        le_put32(d + 1, g->p.run.uptime_s);
        d[5] = g->p.run.health;
        return 0;
    default:
        return -1;
    }
}

/* The inverse; FW_BAD_VALUE for an unknown page or a reserved bit or
 * byte that is not zero. */
static fw_status decode_diag(const uint8_t *d, proto_diag *g)
{
    g->page = d[0];
    switch (d[0]) {
    case PROTO_DIAG_RESET:
        g->p.reset.cause = d[1];
        g->p.reset.exception = d[2];
        g->p.reset.pc = le_get32(d + 3);
        return d[7] ? FW_BAD_VALUE : FW_OK;
    case PROTO_DIAG_TIMING:
        g->p.timing.overruns = le_get32(d + 1);
        g->p.timing.worst_ns = le_get16(d + 5);
        g->p.timing.clock = d[7];
        return FW_OK;
    case PROTO_DIAG_CAN:
        g->p.can.state = d[1];
        g->p.can.tec = d[2];
        g->p.can.rec = d[3];
        g->p.can.bus_off = le_get16(d + 4);
        return (d[6] | d[7]) ? FW_BAD_VALUE : FW_OK;
    case PROTO_DIAG_QUEUES:
        g->p.queues.rx_overflow = le_get16(d + 1);
        g->p.queues.tx_overflow = le_get16(d + 3);
        g->p.queues.tx_failed = le_get16(d + 5);
        g->p.queues.fifo_overruns = d[7];
        return FW_OK;
    case PROTO_DIAG_RUN:
        g->p.run.uptime_s = le_get32(d + 1);
        g->p.run.health = d[5];
        return ((d[5] & ~PROTO_HEALTH_MASK) | d[6] | d[7]) ? FW_BAD_VALUE : FW_OK;
    default:
        return FW_BAD_VALUE;
    }
}

/* ---- the block transfer's messages ---- */

static bool xfer_op_valid(unsigned op)
{
    return op >= PROTO_XFER_BEGIN && op <= PROTO_XFER_QUERY;
}

/* TransferControl: only Begin carries fields (the others: bytes 1-7 and the
 * Target bits zero), so a frame has one meaning. -1 if a field does not fit. */
static int encode_xfer_control(const proto_xfer_control *c, uint8_t *d)
{
    if (!xfer_op_valid(c->op) || c->target > PROTO_XFER_TARGET_MAX || c->length > PROTO_XFER_LENGTH_MAX) {
        return -1;
    }
    if (c->op != PROTO_XFER_BEGIN && (c->target | c->length | c->crc32)) {
        return -1;
    }
    d[0] = (uint8_t)(c->op | c->target << 4);
    le_put24(d + 1, c->length);
    le_put32(d + 4, c->crc32);
    return 0;
}

static fw_status decode_xfer_control(const uint8_t *d, proto_xfer_control *c)
{
    c->op = d[0] & PROTO_XFER_OP_MASK;
    c->target = d[0] >> 4;
    c->length = le_get24(d + 1);
    c->crc32 = le_get32(d + 4);
    if (!xfer_op_valid(c->op)) {
        return FW_BAD_VALUE;
    }
    if (c->op != PROTO_XFER_BEGIN && (c->target | c->length | c->crc32)) {
        return FW_BAD_VALUE;
    }
    return FW_OK;
}

static int encode_xfer_ack(const proto_xfer_ack *a, uint8_t *d)
{
    if (a->state > PROTO_XFER_STATE_MAX) {
        return -1;
    }
    d[0] = a->state;
    d[1] = a->target;
    le_put16(d + 2, a->next_segment);
    d[4] = a->error;
    d[5] = a->detail;
    d[6] = a->window;
    return 0;
}

static fw_status decode_xfer_ack(const uint8_t *d, proto_xfer_ack *a)
{
    a->state = d[0];
    a->target = d[1];
    a->next_segment = le_get16(d + 2);
    a->error = d[4];
    a->detail = d[5];
    a->window = d[6];
    return (d[0] > PROTO_XFER_STATE_MAX || d[7]) ? FW_BAD_VALUE : FW_OK;
}

/* ---- DeviceInfo pages (the coefficient sets, the image slots) ---- */
static int encode_info(const proto_info *g, uint8_t *d)
{
    d[0] = g->page;
    switch (g->page) {
    case PROTO_INFO_IDENTITY:
        le_put32(d + 1, g->p.identity.tick_hz);
        d[5] = g->p.identity.pages;
        d[6] = g->p.identity.board_id;
        d[7] = g->p.identity.mode;
        return 0;
    case PROTO_INFO_SLOT_A:
    case PROTO_INFO_SLOT_B:
        if (g->p.slot.flags & ~PROTO_SLOT_FLAG_MASK) {
            return -1;
        }
        d[1] = g->p.slot.flags;
        le_put32(d + 2, g->p.slot.body_crc);
        le_put16(d + 6, g->p.slot.commit);
        return 0;
    case PROTO_INFO_VERSION_A:
    case PROTO_INFO_VERSION_B:
    case PROTO_INFO_BOARD_A:
    case PROTO_INFO_BOARD_B:
    case PROTO_INFO_SLOT_A_VER_A:
    case PROTO_INFO_SLOT_A_VER_B:
    case PROTO_INFO_SLOT_B_VER_A:
    case PROTO_INFO_SLOT_B_VER_B:
        for (unsigned i = 0; i < PROTO_INFO_TEXT; i++) {
            d[1 + i] = (uint8_t)g->p.text[i];
        }
        return 0;
    case PROTO_INFO_SET:
        if (g->p.set.flags & ~PROTO_SET_FLAG_MASK) {
            return -1;
        }
        d[1] = g->p.set.flags;
        d[2] = g->p.set.stored_state;
        le_put32(d + 3, g->p.set.set_id);
        return 0;
    case PROTO_INFO_SET_CRC:
        if (g->p.set_crc.resonance_cHz > 0xFFFFFFu) {
            return -1;
        }
        le_put24(d + 1, g->p.set_crc.resonance_cHz);
        le_put32(d + 4, g->p.set_crc.crc);
        return 0;
    default:
        return -1;
    }
}

static fw_status decode_info(const uint8_t *d, proto_info *g)
{
    g->page = d[0];
    switch (d[0]) {
    case PROTO_INFO_IDENTITY:
        g->p.identity.tick_hz = le_get32(d + 1);
        g->p.identity.pages = d[5];
        g->p.identity.board_id = d[6];
        g->p.identity.mode = d[7];
        return d[7] > PROTO_MODE_BOOTLOADER ? FW_BAD_VALUE : FW_OK;
    case PROTO_INFO_SLOT_A:
    case PROTO_INFO_SLOT_B:
        g->p.slot.flags = d[1];
        g->p.slot.body_crc = le_get32(d + 2);
        g->p.slot.commit = le_get16(d + 6);
        return (d[1] & ~PROTO_SLOT_FLAG_MASK) || (d[1] & PROTO_SLOT_STATE_MASK) > 5u ? FW_BAD_VALUE : FW_OK;
    case PROTO_INFO_VERSION_A:
    case PROTO_INFO_VERSION_B:
    case PROTO_INFO_BOARD_A:
    case PROTO_INFO_BOARD_B:
    case PROTO_INFO_SLOT_A_VER_A:
    case PROTO_INFO_SLOT_A_VER_B:
    case PROTO_INFO_SLOT_B_VER_A:
    case PROTO_INFO_SLOT_B_VER_B:
        for (unsigned i = 0; i < PROTO_INFO_TEXT; i++) {
            g->p.text[i] = (char)d[1 + i];
        }
        return FW_OK;
    case PROTO_INFO_SET:
        g->p.set.flags = d[1];
        g->p.set.stored_state = d[2];
        g->p.set.set_id = le_get32(d + 3);
        return ((d[1] & ~PROTO_SET_FLAG_MASK) || d[7]) ? FW_BAD_VALUE : FW_OK;
    case PROTO_INFO_SET_CRC:
        g->p.set_crc.resonance_cHz = le_get24(d + 1);
        g->p.set_crc.crc = le_get32(d + 4);
        return FW_OK;
    default:
        return FW_BAD_VALUE;
    }
}

/* The commissioning messages (the device information, the sweep,
 * the closed loop's setpoints and StatusExt), apart so each encoder stays small. -1 for a
 * field that does not fit or another message. */
static int encode_commissioning(const proto_msg *m, uint8_t *d)
{
    switch (m->cmd) {
    case PROTO_INFO_REQUEST:
        if (m->u.info_page > PROTO_INFO_PAGE_MASK) {
            return -1;
        }
        d[0] = m->u.info_page;
        break;
    case PROTO_DEVICE_INFO:
        if (encode_info(&m->u.info, d) != 0) {
            return -1;
        }
        break;
    case PROTO_SET_SPEED: /* the closed loop's setpoints */
    case PROTO_SET_AMPLITUDE:
        le_put16(d, m->u.setpoint.value);
        le_put16(d + 2, m->u.setpoint.freq_cHz);
        le_put16(d + 4, m->u.setpoint.ramp_ms);
        break;
    case PROTO_STATUS_EXT:
        if (m->u.status_ext.mode > 2 || (m->u.status_ext.flags & ~PROTO_STATUS_EXT_FLAGS_MASK)) {
            return -1;
        }
        d[0] = m->u.status_ext.mode;
        d[1] = m->u.status_ext.flags;
        le_put16(d + 2, m->u.status_ext.resonance_cHz);
        le_put16(d + 4, m->u.status_ext.setpoint);
        le_put16(d + 6, m->u.status_ext.meas_amplitude_cum);
        break;
    /* ---- the identification sweep (sweep.h) ---- */
    case PROTO_SWEEP_START:
        le_put16(d, m->u.sweep_start.f0_cHz);
        le_put16(d + 2, m->u.sweep_start.f1_cHz);
        le_put16(d + 4, m->u.sweep_start.step_cHz);
        d[6] = m->u.sweep_start.dwell_4ms;
        d[7] = m->u.sweep_start.voltage_500mV;
        break;
    case PROTO_SWEEP_POINT:
        if (m->u.sweep_point.gain_10u > PROTO_GAIN24_MAX) {
            return -1;
        }
        le_put16(d, m->u.sweep_point.freq_cHz);
        le_put24(d + 2, m->u.sweep_point.gain_10u);
        le_put16(d + 5, (uint16_t)m->u.sweep_point.phase_cdeg);
        d[7] = m->u.sweep_point.voltage_500mV;
        break;
    case PROTO_SWEEP_RESULT:
        d[0] = m->u.sweep_result.status;
        d[1] = m->u.sweep_result.reason;
        le_put16(d + 2, m->u.sweep_result.resonance_cHz);
        le_put16(d + 4, m->u.sweep_result.peak_gain_mg);
        d[6] = m->u.sweep_result.points;
        d[7] = (uint8_t)m->u.sweep_result.cross_offset_dHz;
        break;
    default:
        return -1;
    }
    return 0;
}

int proto_encode(const proto_msg *m, hal_can_frame *f)
{
    int dlc = proto_dlc(m->cmd);
    if (dlc < 0 || m->node > PROTO_NODE_MAX) {
        return -1;
    }
    uint8_t d[HAL_CAN_MAX_DLC] = {0};
    switch (m->cmd) {
    case PROTO_ENABLE:
        if (m->u.enable.run > PROTO_RUN_KEEP || m->u.enable.clear_faults > 1) {
            return -1;
        }
        d[0] = (uint8_t)(m->u.enable.run | m->u.enable.clear_faults << 2);
        break;
    case PROTO_SET_DRIVE:
        le_put16(d, m->u.set_drive.voltage_dV);
        le_put16(d + 2, m->u.set_drive.freq_cHz);
        le_put16(d + 4, m->u.set_drive.ramp_ms);
        break;
    case PROTO_HEARTBEAT_REQUEST:
        if (m->u.hb_request.heartbeat > 1 || m->u.hb_request.status > 1) {
            return -1;
        }
        d[0] = (uint8_t)(m->u.hb_request.heartbeat | m->u.hb_request.status << 1);
        break;
    case PROTO_GET_PARAM:
        d[0] = m->u.param.index;
        break;
    case PROTO_SET_PARAM:
    case PROTO_PARAM_VALUE:
        d[0] = m->u.param.index;
        le_put32(d + 1, (uint32_t)m->u.param.value);
        break;
    case PROTO_BOOT_COMMAND:
        if (m->u.action & 0xF0u) {
            return -1;
        }
        d[0] = m->u.action;
        break;
    case PROTO_CONFIG_COMMAND:
        d[0] = m->u.action;
        break;
    case PROTO_DIAG_REQUEST:
        if (m->u.diag_page > PROTO_DIAG_PAGE_MASK) {
            return -1;
        }
        d[0] = m->u.diag_page;
        break;
    case PROTO_DIAG:
        if (encode_diag(&m->u.diag, d) != 0) {
            return -1;
        }
        break;
    case PROTO_HEARTBEAT:
        d[0] = m->u.heartbeat.state;
        le_put16(d + 1, m->u.heartbeat.faults);
        d[3] = m->u.heartbeat.last_reject;
        d[4] = m->u.heartbeat.counter;
        break;
    case PROTO_COMMAND_REJECT:
        d[0] = m->u.answer.command;
        d[1] = m->u.answer.reason;
        break;
    case PROTO_COMMAND_ACK:
        d[0] = m->u.answer.command;
        break;
    case PROTO_STATUS:
        le_put16(d, m->u.status.voltage_dV);
        le_put16(d + 2, m->u.status.freq_cHz);
        le_put16(d + 4, m->u.status.amplitude_cum);
        le_put16(d + 6, (uint16_t)m->u.status.speed_cmm_s);
        break;
    case PROTO_TRANSFER_CONTROL:
        if (encode_xfer_control(&m->u.xfer_control, d) != 0) {
            return -1;
        }
        break;
    case PROTO_TRANSFER_DATA:
        le_put16(d, m->u.xfer_data.segment);
        for (unsigned i = 0; i < PROTO_XFER_SEGMENT_BYTES; i++) {
            d[2 + i] = m->u.xfer_data.data[i];
        }
        break;
    case PROTO_TRANSFER_ACK:
        if (encode_xfer_ack(&m->u.xfer_ack, d) != 0) {
            return -1;
        }
        break;
    default:
        if (encode_commissioning(m, d) != 0) {
            return -1;
        }
        break;
    }
    f->id = proto_id(m->node, m->cmd);
    f->len = (uint8_t)dlc;
    f->flags = 0;
    for (unsigned i = 0; i < HAL_CAN_MAX_DLC; i++) {
        f->data[i] = d[i];
    }
    return 0;
}

fw_status proto_decode(const hal_can_frame *f, proto_msg *m)
{
    if ((f->flags & HAL_CAN_FLAG_EXT) || f->id > 0x7FFu) {
        return FW_UNKNOWN_COMMAND;
    }
    unsigned cmd = proto_id_cmd(f->id);
    int dlc = proto_dlc(cmd);
    if (dlc < 0) {
        return FW_UNKNOWN_COMMAND;
    }
    /* a remote frame carries no data, so no message fits it */
    if ((f->flags & HAL_CAN_FLAG_RTR) || f->len != (unsigned)dlc) {
        return FW_BAD_LENGTH;
    }
    const uint8_t *d = f->data;
    m->cmd = (uint8_t)cmd;
    m->node = (uint8_t)proto_id_node(f->id);
    switch (cmd) {
    case PROTO_ENABLE:
        /* reserved bits must be zero, so they can mean something later */
        if ((d[0] & 0xF8u) || (d[0] & 3u) == 3u) {
            return FW_BAD_VALUE;
        }
        m->u.enable.run = d[0] & 3u;
        m->u.enable.clear_faults = (d[0] >> 2) & 1u;
        break;
    case PROTO_SET_DRIVE:
        m->u.set_drive.voltage_dV = le_get16(d);
        m->u.set_drive.freq_cHz = le_get16(d + 2);
        m->u.set_drive.ramp_ms = le_get16(d + 4);
        break;
    case PROTO_HEARTBEAT_REQUEST:
        if (d[0] & 0xFCu) {
            return FW_BAD_VALUE;
        }
        m->u.hb_request.heartbeat = d[0] & 1u;
        m->u.hb_request.status = (d[0] >> 1) & 1u;
        break;
    case PROTO_GET_PARAM:
        m->u.param.index = d[0];
        m->u.param.value = 0;
        break;
    case PROTO_SET_PARAM:
    case PROTO_PARAM_VALUE:
        m->u.param.index = d[0];
        m->u.param.value = (int32_t)le_get32(d + 1);
        break;
    case PROTO_CONFIG_COMMAND:
        m->u.action = d[0];
        break;
    case PROTO_BOOT_COMMAND:
        if (d[0] & 0xF0u) { /* the Action's 4 bits only: the rest is reserved */
            return FW_BAD_VALUE;
        }
        m->u.action = d[0];
        break;
    case PROTO_DIAG_REQUEST:
        if (d[0] & ~(unsigned)PROTO_DIAG_PAGE_MASK) {
            return FW_BAD_VALUE;
        }
        m->u.diag_page = d[0];
        break;
    case PROTO_DIAG:
        return decode_diag(d, &m->u.diag);
    case PROTO_INFO_REQUEST:
        if (d[0] & ~(unsigned)PROTO_INFO_PAGE_MASK) {
            return FW_BAD_VALUE;
        }
        m->u.info_page = d[0];
        break;
    case PROTO_DEVICE_INFO:
        return decode_info(d, &m->u.info);
    case PROTO_HEARTBEAT:
        m->u.heartbeat.state = d[0];
        m->u.heartbeat.faults = le_get16(d + 1);
        m->u.heartbeat.last_reject = d[3];
        m->u.heartbeat.counter = d[4];
        break;
    case PROTO_COMMAND_REJECT:
        m->u.answer.command = d[0];
        m->u.answer.reason = d[1];
        break;
    case PROTO_COMMAND_ACK:
        m->u.answer.command = d[0];
        m->u.answer.reason = 0;
        break;
    /* ---- the identification sweep (sweep.h) ---- */
    case PROTO_SWEEP_START:
        m->u.sweep_start.f0_cHz = le_get16(d);
        m->u.sweep_start.f1_cHz = le_get16(d + 2);
        m->u.sweep_start.step_cHz = le_get16(d + 4);
        m->u.sweep_start.dwell_4ms = d[6];
        m->u.sweep_start.voltage_500mV = d[7];
        break;
    case PROTO_SWEEP_POINT:
        m->u.sweep_point.freq_cHz = le_get16(d);
        m->u.sweep_point.gain_10u = (uint32_t)le_get16(d + 2) | (uint32_t)d[4] << 16;
        m->u.sweep_point.phase_cdeg = (int16_t)le_get16(d + 5);
        m->u.sweep_point.voltage_500mV = d[7];
        break;
    case PROTO_SWEEP_RESULT:
        m->u.sweep_result.status = d[0];
        m->u.sweep_result.reason = d[1];
        m->u.sweep_result.resonance_cHz = le_get16(d + 2);
        m->u.sweep_result.peak_gain_mg = le_get16(d + 4);
        m->u.sweep_result.points = d[6];
        m->u.sweep_result.cross_offset_dHz = (int8_t)d[7];
        break;
    case PROTO_TRANSFER_CONTROL:
        return decode_xfer_control(d, &m->u.xfer_control);
    case PROTO_TRANSFER_DATA:
        m->u.xfer_data.segment = le_get16(d);
        for (unsigned i = 0; i < PROTO_XFER_SEGMENT_BYTES; i++) {
            m->u.xfer_data.data[i] = d[2 + i];
        }
        break;
    case PROTO_TRANSFER_ACK:
        return decode_xfer_ack(d, &m->u.xfer_ack);
    case PROTO_SET_SPEED: /* the closed loop's setpoints */
    case PROTO_SET_AMPLITUDE:
        m->u.setpoint.value = le_get16(d);
        m->u.setpoint.freq_cHz = le_get16(d + 2);
        m->u.setpoint.ramp_ms = le_get16(d + 4);
        break;
    case PROTO_STATUS_EXT:
        if (d[0] > 2 || (d[1] & ~PROTO_STATUS_EXT_FLAGS_MASK)) {
            return FW_BAD_VALUE;
        }
        m->u.status_ext.mode = d[0];
        m->u.status_ext.flags = d[1];
        m->u.status_ext.resonance_cHz = le_get16(d + 2);
        m->u.status_ext.setpoint = le_get16(d + 4);
        m->u.status_ext.meas_amplitude_cum = le_get16(d + 6);
        break;
    default: /* PROTO_STATUS: the only one left with a length */
        m->u.status.voltage_dV = le_get16(d);
        m->u.status.freq_cHz = le_get16(d + 2);
        m->u.status.amplitude_cum = le_get16(d + 4);
        m->u.status.speed_cmm_s = (int16_t)le_get16(d + 6);
        break;
    }
    return FW_OK;
}

#ifndef PROTOCOL_CODEC_ONLY
/* ---- the handler ---- */

#include "hal/hal_board.h"
#include "firmware/base/deadline.h"
#include "firmware/app.h"
#include "firmware/app/coeff_set.h"
#include "firmware/store/coeff_store.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/sweep.h"
#include "firmware/proto/transfer.h"
#include "firmware/app/regulator.h"
#include "firmware/app/update.h"

/* The firmware's version (the Makefile's VERSION; DeviceInfo). */
#ifndef FW_VERSION
#define FW_VERSION "0.0.0-dev"
#endif

typedef struct {
    uint8_t node;
    uint8_t last_reject; /* Heartbeat.LastReject */
    uint8_t hb_counter;  /* Heartbeat.Counter */
    bool armed;          /* a command was accepted: the timeout watches */
    bool was_bus_off;
    uint32_t ticks_per_ms;
    uint32_t last_cmd; /* tick of the last keep-alive (or of "nothing to watch") */
    uint32_t next_hb, next_status;
    uint32_t hb_period, status_period; /* ticks, as scheduled (0: Status off) */
    uint32_t bus_off_seen;             /* the driver's bus_off_count last seen */
    protocol_stats st;
} proto_state;

static proto_state P;

static uint32_t ms_ticks(int32_t ms)
{
    return ms > 0 ? (uint32_t)ms * P.ticks_per_ms : 0;
}

static void send(const proto_msg *m)
{
    hal_can_frame f;
    if (proto_encode(m, &f) != 0 || !hal_can_send(&f)) {
        P.st.tx_dropped++;
    }
}

static void send_heartbeat(void)
{
    sup_status s;
    sup_get_status(&s);
    proto_msg m = {.cmd = PROTO_HEARTBEAT, .node = P.node};
    m.u.heartbeat.state = (uint8_t)s.state;
    m.u.heartbeat.faults = s.faults;
    m.u.heartbeat.last_reject = P.last_reject;
    m.u.heartbeat.counter = P.hb_counter++;
    send(&m);
}

static uint16_t sat_u16(int64_t v)
{
    return (uint16_t)(v < 0 ? 0 : v > 0xFFFF ? 0xFFFF : v);
}

static int16_t sat_s16(int32_t v)
{
    return (int16_t)(v < -32768 ? -32768 : v > 32767 ? 32767 : v);
}

static void send_status(void)
{
    sup_status s;
    sup_get_status(&s);
    proto_msg m = {.cmd = PROTO_STATUS, .node = P.node};
    m.u.status.voltage_dV = s.voltage_dV;
    m.u.status.freq_cHz = sat_u16(s.freq_cHz);
    m.u.status.amplitude_cum = sat_u16(s.amplitude_cum);
    m.u.status.speed_cmm_s = sat_s16(s.speed_cmm_s);
    send(&m);
}

/* the closed loop's mode and flags, the tracked resonance; sent with
 * every Status, so a host that reads one has the other of the same instant */
static void send_status_ext(void)
{
    reg_status r;
    regulator_get(&r);
    proto_msg m = {.cmd = PROTO_STATUS_EXT, .node = P.node};
    m.u.status_ext.mode = (uint8_t)r.mode;
    m.u.status_ext.flags = (uint8_t)(r.flags & PROTO_STATUS_EXT_FLAGS_MASK);
    m.u.status_ext.resonance_cHz = sat_u16(r.resonance_cHz);
    m.u.status_ext.setpoint = sat_u16(r.setpoint);
    m.u.status_ext.meas_amplitude_cum = sat_u16(r.measured_cum);
    send(&m);
}

static void answer(uint8_t out_cmd, unsigned cmd, fw_status reason)
{
    proto_msg m = {.cmd = out_cmd, .node = P.node};
    m.u.answer.command = (uint8_t)cmd;
    m.u.answer.reason = (uint8_t)reason;
    send(&m);
}

static void send_param(uint8_t index)
{
    proto_msg m = {.cmd = PROTO_PARAM_VALUE, .node = P.node};
    m.u.param.index = index;
    m.u.param.value = cfg_get((cfg_index)index);
    send(&m);
}

/* An accepted SetDrive / Enable / HeartbeatRequest: the host is there. */
static void keep_alive(void)
{
    P.armed = true;
    P.last_cmd = app_ticks();
}

static uint16_t sat16(uint32_t v)
{
    return (uint16_t)(v > 0xFFFFu ? 0xFFFFu : v);
}

static fw_status send_diag(uint8_t page)
{
    if (page >= PROTO_DIAG_PAGES) {
        return FW_OUT_OF_RANGE;
    }
    proto_msg m = {.cmd = PROTO_DIAG, .node = P.node};
    proto_diag *g = &m.u.diag;
    g->page = page;
    app_health h;
    app_get_health(&h);
    hal_can_status cs;
    hal_can_get_status(&cs);
    switch (page) {
    case PROTO_DIAG_RESET:
        g->p.reset.cause = (uint8_t)h.reset_cause;
        g->p.reset.exception = (uint8_t)(h.fault_exception > 0xFFu ? 0xFFu : h.fault_exception);
        g->p.reset.pc = h.fault_pc;
        break;
    case PROTO_DIAG_TIMING:
        g->p.timing.overruns = h.tick_overruns;
        g->p.timing.worst_ns = sat16(h.tick_worst_ns);
        g->p.timing.clock = (uint8_t)h.clock_source;
        break;
    case PROTO_DIAG_CAN:
        g->p.can.state = (uint8_t)cs.state;
        g->p.can.tec = cs.tec;
        g->p.can.rec = cs.rec;
        g->p.can.bus_off = sat16(cs.bus_off_count);
        break;
    case PROTO_DIAG_QUEUES:
        g->p.queues.rx_overflow = sat16(cs.rx_overflow);
        g->p.queues.tx_overflow = sat16(cs.tx_overflow);
        g->p.queues.tx_failed = sat16(cs.tx_failed);
        g->p.queues.fifo_overruns = (uint8_t)(cs.rx_fifo_overruns > 0xFFu ? 0xFFu : cs.rx_fifo_overruns);
        break;
    default: /* PROTO_DIAG_RUN */
        g->p.run.uptime_s = h.uptime_s;
        g->p.run.health = (uint8_t)((h.tick_running ? PROTO_HEALTH_TICK_RUNNING : 0u) |
                                    (h.watchdog_ok ? PROTO_HEALTH_WATCHDOG_OK : 0u) |
                                    (h.main_stalled ? PROTO_HEALTH_MAIN_STALLED : 0u) |
                                    (P.st.can_started ? PROTO_HEALTH_CAN_STARTED : 0u));
        break;
    }
    send(&m);
    return FW_OK;
}

/* ---- the block transfer's frames (transfer.h: the state machine) ---- */

_Static_assert(TRANSFER_MAX_SEGMENTS <= 0xFFFF, "TransferAck.NextSegment names every segment and the end");

static void send_xfer_ack(void)
{
    transfer_status t;
    transfer_get(&t);
    proto_msg m = {.cmd = PROTO_TRANSFER_ACK, .node = P.node};
    m.u.xfer_ack.state = (uint8_t)t.state;
    m.u.xfer_ack.target = t.target;
    m.u.xfer_ack.next_segment = (uint16_t)t.next_segment; /* <= TRANSFER_MAX_SEGMENTS = 0xFFFF */
    m.u.xfer_ack.error = t.error;
    m.u.xfer_ack.detail = t.detail;
    m.u.xfer_ack.window = TRANSFER_WINDOW;
    send(&m);
}

/* Every op is answered with a TransferAck, or refused. A transfer is
 * point to point: broadcast frames are refused (BadValue), as every
 * node's answers would collide. */
static fw_status do_xfer_control(const proto_msg *m)
{
    const proto_xfer_control *c = &m->u.xfer_control;
    if (m->node == PROTO_NODE_BROADCAST) {
        return FW_BAD_VALUE;
    }
    fw_status r = FW_OK;
    switch (c->op) {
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
        send_xfer_ack();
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
        send_xfer_ack();
    }
    return r;
}

/* ---- DeviceInfo (the coefficient sets, the image slots) ---- */
static void text_page(char *dst, const char *src, unsigned from)
{
    unsigned i = 0, n = 0;
    while (n < from && src[n] != '\0') { /* bounded by the string's end */
        n++;
    }
    for (; i < PROTO_INFO_TEXT && src[n] != '\0'; i++, n++) {
        dst[i] = src[n];
    }
    for (; i < PROTO_INFO_TEXT; i++) {
        dst[i] = '\0';
    }
}

/* A slot's header version (NUL-padded, at most 15 characters), in text
 * pages; zeros for an EMPTY slot. */
static void slot_version_page(char *dst, uint8_t page)
{
    unsigned k = page - PROTO_INFO_SLOT_A_VER_A; /* 0..3 */
    const hal_image_slot_info *si = update_slot(k / 2u);
    unsigned from = (k % 2u) * PROTO_INFO_TEXT;
    bool empty = si->state == HAL_IMAGE_EMPTY;
    for (unsigned i = 0; i < PROTO_INFO_TEXT; i++) {
        char c = '\0';
        if (!empty) {
            c = (char)si->header.version[from + i];
        }
        dst[i] = c;
    }
}

static fw_status send_info(uint8_t page)
{
    if (page >= PROTO_INFO_PAGES) {
        return FW_OUT_OF_RANGE;
    }
    proto_msg m = {.cmd = PROTO_DEVICE_INFO, .node = P.node};
    proto_info *g = &m.u.info;
    g->page = page;
    coeff_active_info a;
    coeff_set_active(&a);
    const char *board = hal_board_name();
    switch (page) {
    case PROTO_INFO_IDENTITY:
        g->p.identity.tick_hz = control()->c->tick_hz;
        g->p.identity.pages = PROTO_INFO_PAGES;
        g->p.identity.board_id = (uint8_t)hal_image_board_id();
        g->p.identity.mode = PROTO_MODE_APPLICATION;
        break;
    case PROTO_INFO_SLOT_A: /* the image slots (update.h) */
    case PROTO_INFO_SLOT_B: {
        const hal_image_slot_info *si = update_slot(page - PROTO_INFO_SLOT_A);
        g->p.slot.flags = update_slot_flags(page - PROTO_INFO_SLOT_A);
        g->p.slot.body_crc = si->state == HAL_IMAGE_EMPTY ? 0 : si->header.body_crc;
        g->p.slot.commit = (uint16_t)si->commit;
        break;
    }
    case PROTO_INFO_SLOT_A_VER_A:
    case PROTO_INFO_SLOT_A_VER_B:
    case PROTO_INFO_SLOT_B_VER_A:
    case PROTO_INFO_SLOT_B_VER_B:
        slot_version_page(g->p.text, page);
        break;
    case PROTO_INFO_VERSION_A:
    case PROTO_INFO_VERSION_B:
        text_page(g->p.text, FW_VERSION, (page - PROTO_INFO_VERSION_A) * PROTO_INFO_TEXT);
        break;
    case PROTO_INFO_BOARD_A:
    case PROTO_INFO_BOARD_B:
        text_page(g->p.text, board ? board : "", (page - PROTO_INFO_BOARD_A) * PROTO_INFO_TEXT);
        break;
    case PROTO_INFO_SET:
        g->p.set.flags = (uint8_t)((a.stored ? PROTO_SET_STORED : 0u) |
                                   (a.boot_fallback ? PROTO_SET_BOOT_FALLBACK : 0u));
        g->p.set.stored_state = (uint8_t)coeff_store_state();
        g->p.set.set_id = a.set_id;
        break;
    default: /* PROTO_INFO_SET_CRC */
        g->p.set_crc.resonance_cHz = a.resonance_cHz > 0xFFFFFFu ? 0xFFFFFFu : a.resonance_cHz;
        g->p.set_crc.crc = a.crc;
        break;
    }
    send(&m);
    return FW_OK;
}

static fw_status do_enable(const proto_enable *e)
{
    /* Clearing could succeed and the start then fail: the frame would be
     * rejected having changed something. So a frame does one or the other. */
    if (e->clear_faults && e->run == PROTO_RUN_START) {
        return FW_BAD_VALUE;
    }
    /* no tick to supervise them, or a main loop the tick gave up on */
    if (e->run == PROTO_RUN_START && !app_outputs_allowed()) {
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
    if (!sup_outputs_off()) {
        return FW_WRONG_STATE;
    }
    cfg_reset_defaults();
    sup_apply_config();
    return FW_OK;
}

/* ---- the identification sweep (sweep.h) ---- */
static fw_status do_sweep_start(const proto_sweep_start *q)
{
    sweep_request r = {.f0_cHz = q->f0_cHz,
                       .f1_cHz = q->f1_cHz,
                       .step_cHz = q->step_cHz,
                       .dwell_4ms = q->dwell_4ms,
                       .voltage_500mV = q->voltage_500mV};
    return sweep_start(&r);
}

/* BootCommand (update.h): point to point, as the transfer; the ack goes out
 * before the reset update_poll makes later. */
static fw_status do_boot_command(const proto_msg *m)
{
    if (m->node == PROTO_NODE_BROADCAST) {
        return FW_BAD_VALUE;
    }
    fw_status r = update_boot_command(m->u.action);
    if (r == FW_OK) {
        answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
    }
    return r;
}

void protocol_send(proto_msg *m)
{
    m->node = P.node;
    send(m);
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
    case PROTO_ENABLE:
        r = do_enable(&m->u.enable);
        if (r == FW_OK) {
            keep_alive();
            answer(PROTO_COMMAND_ACK, m->cmd, FW_OK);
        }
        return r;
    case PROTO_INFO_REQUEST:
        return send_info(m->u.info_page);
    case PROTO_HEARTBEAT_REQUEST:
        keep_alive();
        if (m->u.hb_request.heartbeat) {
            send_heartbeat();
        }
        if (m->u.hb_request.status) {
            send_status();
            send_status_ext(); /* with every Status */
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
                P.last_cmd = app_ticks();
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
        return send_diag(m->u.diag_page);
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
    default: /* decoded, so a feeder -> host message, which protocol_handle ignores */
        return FW_UNKNOWN_COMMAND;
    }
}

void protocol_handle(const hal_can_frame *f)
{
    unsigned node = proto_id_node(f->id), cmd = proto_id_cmd(f->id);
    /* Not a command for us: stay silent (a feeder that answered another's
     * output would start an endless exchange with a duplicate node id). */
    if ((f->flags & HAL_CAN_FLAG_EXT) || f->id > 0x7FFu || (node != P.node && node != PROTO_NODE_BROADCAST) ||
        cmd >= PROTO_TO_FEEDER_LIMIT) {
        P.st.ignored++;
        return;
    }
    proto_msg m = {0}; /* every field defined, whatever the decoder fills */
    fw_status r = proto_decode(f, &m);
    if (r == FW_OK) {
        r = execute(&m);
    }
    if (r == FW_OK) {
        P.st.accepted++;
        if (node == P.node) {
            update_heard_bus(); /* the self-confirmation's "heard the bus" */
        }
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
    if (!P.armed || ms <= 0 || sup_outputs_off()) {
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
            send_heartbeat();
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
            send_status();
            send_status_ext(); /* with every Status */
        }
        P.next_status = after_send(P.next_status, st, now);
    }
}

void protocol_poll(void)
{
    uint32_t now = app_ticks();
    bool off = check_bus(now);
    hal_can_frame f;
    for (unsigned i = 0; i < PROTO_RX_PER_POLL && hal_can_receive(&f); i++) {
        P.st.rx_frames++;
        protocol_handle(&f);
    }
    check_timeout(now);
    if (transfer_poll()) {
        send_xfer_ack(); /* timed out: the host hears why */
    }
    periodic(now, off);
}

void protocol_init(void)
{
    P = (proto_state){0};
    P.node = (uint8_t)cfg_get(CFG_NODE_ID);
    P.ticks_per_ms = control()->c->tick_hz / 1000u;
    uint32_t now = app_ticks();
    P.last_cmd = now;
    /* the first Heartbeat (and Status) at the first poll: "I am here" */
    P.hb_period = ms_ticks(cfg_get(CFG_HEARTBEAT_MS));
    P.next_hb = now;
    P.status_period = ms_ticks(cfg_get(CFG_STATUS_MS));
    P.next_status = now;
    /* This node's commands and the broadcast ones; the cmd range 0x10..0x1F
     * (feeders' output) never reaches the handler. */
    const hal_can_filter filters[2] = {
        {.match = (uint16_t)proto_id(P.node, 0), .mask = PROTO_NODE_MASK | PROTO_TO_FEEDER_LIMIT},
        {.match = (uint16_t)proto_id(PROTO_NODE_BROADCAST, 0), .mask = PROTO_NODE_MASK | PROTO_TO_FEEDER_LIMIT},
    };
    P.st.can_started = hal_can_start((uint32_t)cfg_get(CFG_BITRATE), filters, 2) == 0 ||
                       hal_can_start(500000u, filters, 2) == 0;
    hal_can_status cs;
    hal_can_get_status(&cs);
    P.bus_off_seen = cs.bus_off_count;
    transfer_reset();
}

uint8_t protocol_node(void)
{
    return P.node;
}

void protocol_get_stats(protocol_stats *s)
{
    *s = P.st;
}
#endif
