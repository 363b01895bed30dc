/* protocol.c - see protocol.h: the codec, pure, shared by the firmware,
 * the bootloader and the host tools. */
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
