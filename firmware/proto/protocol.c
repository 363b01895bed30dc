/* protocol.c - see protocol.h: the codec, pure, shared by the firmware,
 * the bootloader and the host tools. One encoder and one decoder per
 * message layout (messages.def's fn), and the dispatch over the table. */
#include "firmware/proto/protocol.h"

#include "firmware/base/assert.h"
#include "firmware/base/bytes.h"

/* ---- the table ---- */

int proto_dlc(unsigned cmd)
{
    switch (cmd) {
#define PROTO_MSG(c, name, id, type, member, fn, dlc) \
    case c:                                           \
        return dlc;
#include "firmware/proto/messages.def"
#undef PROTO_MSG
    default:
        return -1;
    }
}

const char *proto_cmd_name(unsigned cmd)
{
    switch (cmd) {
#define PROTO_MSG(c, name, id, type, member, fn, dlc) \
    case c:                                           \
        return #name;
#include "firmware/proto/messages.def"
#undef PROTO_MSG
    default:
        return 0;
    }
}

void proto_frame(hal_can_frame *f, unsigned node, unsigned cmd, const uint8_t *d)
{
    int dlc = proto_dlc(cmd);
    FW_ASSERT(dlc >= 0 && node <= PROTO_NODE_MAX);
    f->id = proto_id(node, cmd);
    f->len = (uint8_t)dlc;
    f->flags = 0;
    for (unsigned i = 0; i < HAL_CAN_MAX_DLC; i++) {
        f->data[i] = i < (unsigned)dlc ? d[i] : 0;
    }
}

/* ---- host -> feeder ---- */

int proto_enc_enable(const proto_enable *e, uint8_t *d)
{
    if (e->run > PROTO_RUN_KEEP || e->clear_faults > 1) {
        return -1;
    }
    d[0] = (uint8_t)(e->run | e->clear_faults << 2);
    return 0;
}

fw_status proto_dec_enable(const uint8_t *d, proto_enable *e)
{
    /* reserved bits must be zero, so they can mean something later */
    if ((d[0] & 0xF8u) || (d[0] & 3u) == 3u) {
        return FW_BAD_VALUE;
    }
    e->run = d[0] & 3u;
    e->clear_faults = (d[0] >> 2) & 1u;
    return FW_OK;
}

int proto_enc_set_drive(const proto_set_drive *s, uint8_t *d)
{
    le_put16(d, s->voltage_dV);
    le_put16(d + 2, s->freq_cHz);
    le_put16(d + 4, s->ramp_ms);
    return 0;
}

fw_status proto_dec_set_drive(const uint8_t *d, proto_set_drive *s)
{
    s->voltage_dV = le_get16(d);
    s->freq_cHz = le_get16(d + 2);
    s->ramp_ms = le_get16(d + 4);
    return FW_OK;
}

int proto_enc_hb_request(const proto_hb_request *h, uint8_t *d)
{
    if (h->heartbeat > 1 || h->status > 1) {
        return -1;
    }
    d[0] = (uint8_t)(h->heartbeat | h->status << 1);
    return 0;
}

fw_status proto_dec_hb_request(const uint8_t *d, proto_hb_request *h)
{
    if (d[0] & 0xFCu) {
        return FW_BAD_VALUE;
    }
    h->heartbeat = d[0] & 1u;
    h->status = (d[0] >> 1) & 1u;
    return FW_OK;
}

/* GetParam: the index alone */
int proto_enc_get_param(const proto_param *p, uint8_t *d)
{
    d[0] = p->index;
    return 0;
}

fw_status proto_dec_get_param(const uint8_t *d, proto_param *p)
{
    p->index = d[0];
    p->value = 0;
    return FW_OK;
}

/* SetParam, ParamValue */
int proto_enc_param(const proto_param *p, uint8_t *d)
{
    d[0] = p->index;
    le_put32(d + 1, (uint32_t)p->value);
    return 0;
}

fw_status proto_dec_param(const uint8_t *d, proto_param *p)
{
    p->index = d[0];
    p->value = (int32_t)le_get32(d + 1);
    return FW_OK;
}

int proto_enc_config_command(const uint8_t *action, uint8_t *d)
{
    d[0] = *action;
    return 0;
}

fw_status proto_dec_config_command(const uint8_t *d, uint8_t *action)
{
    *action = d[0];
    return FW_OK;
}

int proto_enc_diag_request(const uint8_t *page, uint8_t *d)
{
    if (*page > PROTO_DIAG_PAGE_MASK) {
        return -1;
    }
    d[0] = *page;
    return 0;
}

fw_status proto_dec_diag_request(const uint8_t *d, uint8_t *page)
{
    if (d[0] & ~(unsigned)PROTO_DIAG_PAGE_MASK) {
        return FW_BAD_VALUE;
    }
    *page = d[0];
    return FW_OK;
}

/* ---- the identification sweep (sweep.h) ---- */

int proto_enc_sweep_start(const proto_sweep_start *q, uint8_t *d)
{
    le_put16(d, q->f0_cHz);
    le_put16(d + 2, q->f1_cHz);
    le_put16(d + 4, q->step_cHz);
    d[6] = q->dwell_4ms;
    d[7] = q->voltage_500mV;
    return 0;
}

fw_status proto_dec_sweep_start(const uint8_t *d, proto_sweep_start *q)
{
    q->f0_cHz = le_get16(d);
    q->f1_cHz = le_get16(d + 2);
    q->step_cHz = le_get16(d + 4);
    q->dwell_4ms = d[6];
    q->voltage_500mV = d[7];
    return FW_OK;
}

int proto_enc_sweep_point(const proto_sweep_point *p, uint8_t *d)
{
    if (p->gain_10u > PROTO_GAIN24_MAX) {
        return -1;
    }
    le_put16(d, p->freq_cHz);
    le_put24(d + 2, p->gain_10u);
    le_put16(d + 5, (uint16_t)p->phase_cdeg);
    d[7] = p->voltage_500mV;
    return 0;
}

fw_status proto_dec_sweep_point(const uint8_t *d, proto_sweep_point *p)
{
    p->freq_cHz = le_get16(d);
    p->gain_10u = le_get24(d + 2);
    p->phase_cdeg = (int16_t)le_get16(d + 5);
    p->voltage_500mV = d[7];
    return FW_OK;
}

int proto_enc_sweep_result(const proto_sweep_result *r, uint8_t *d)
{
    d[0] = r->status;
    d[1] = r->reason;
    le_put16(d + 2, r->resonance_cHz);
    le_put16(d + 4, r->peak_gain_mg);
    d[6] = r->points;
    d[7] = (uint8_t)r->cross_offset_dHz;
    return 0;
}

fw_status proto_dec_sweep_result(const uint8_t *d, proto_sweep_result *r)
{
    r->status = d[0];
    r->reason = d[1];
    r->resonance_cHz = le_get16(d + 2);
    r->peak_gain_mg = le_get16(d + 4);
    r->points = d[6];
    r->cross_offset_dHz = (int8_t)d[7];
    return FW_OK;
}

/* ---- the block transfer (transfer.h: the state machine) ---- */

static bool xfer_op_valid(unsigned op)
{
    return op >= PROTO_XFER_BEGIN && op <= PROTO_XFER_READ;
}

/* TransferControl: only Begin carries fields (the others: bytes 1-7 and the
 * Target bits zero), so a frame has one meaning. -1 if a field does not fit. */
int proto_enc_xfer_control(const proto_xfer_control *c, uint8_t *d)
{
    if (!xfer_op_valid(c->op) || c->target > PROTO_XFER_TARGET_MAX || c->length > PROTO_XFER_LENGTH_MAX) {
        return -1;
    }
    if (c->op == PROTO_XFER_READ) {
        if (c->crc32 || c->count == 0 || c->count > PROTO_XFER_READ_MAX) {
            return -1;
        }
    } else if ((c->op != PROTO_XFER_BEGIN && (c->target | c->length | c->crc32)) || c->count) {
        return -1;
    }
    d[0] = (uint8_t)(c->op | c->target << 4);
    le_put24(d + 1, c->length);
    le_put32(d + 4, c->op == PROTO_XFER_READ ? c->count : c->crc32);
    return 0;
}

fw_status proto_dec_xfer_control(const uint8_t *d, proto_xfer_control *c)
{
    c->op = d[0] & PROTO_XFER_OP_MASK;
    c->target = d[0] >> 4;
    c->length = le_get24(d + 1);
    c->crc32 = le_get32(d + 4);
    c->count = 0;
    if (!xfer_op_valid(c->op)) {
        return FW_BAD_VALUE;
    }
    if (c->op == PROTO_XFER_READ) {
        /* Count in byte 4, bytes 5-7 zero */
        if (c->crc32 > 0xFFu || c->crc32 == 0 || c->crc32 > PROTO_XFER_READ_MAX) {
            return FW_BAD_VALUE;
        }
        c->count = (uint8_t)c->crc32;
        c->crc32 = 0;
        return FW_OK;
    }
    if (c->op != PROTO_XFER_BEGIN && (c->target | c->length | c->crc32)) {
        return FW_BAD_VALUE;
    }
    return FW_OK;
}

int proto_enc_xfer_ack(const proto_xfer_ack *a, uint8_t *d)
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

fw_status proto_dec_xfer_ack(const uint8_t *d, proto_xfer_ack *a)
{
    a->state = d[0];
    a->target = d[1];
    a->next_segment = le_get16(d + 2);
    a->error = d[4];
    a->detail = d[5];
    a->window = d[6];
    return (d[0] > PROTO_XFER_STATE_MAX || d[7]) ? FW_BAD_VALUE : FW_OK;
}

int proto_enc_xfer_data(const proto_xfer_data *x, uint8_t *d)
{
    le_put16(d, x->segment);
    for (unsigned i = 0; i < PROTO_XFER_SEGMENT_BYTES; i++) {
        d[2 + i] = x->data[i];
    }
    return 0;
}

fw_status proto_dec_xfer_data(const uint8_t *d, proto_xfer_data *x)
{
    x->segment = le_get16(d);
    for (unsigned i = 0; i < PROTO_XFER_SEGMENT_BYTES; i++) {
        x->data[i] = d[2 + i];
    }
    return FW_OK;
}

int proto_enc_info_request(const uint8_t *page, uint8_t *d)
{
    if (*page > PROTO_INFO_PAGE_MASK) {
        return -1;
    }
    d[0] = *page;
    return 0;
}

fw_status proto_dec_info_request(const uint8_t *d, uint8_t *page)
{
    if (d[0] & ~(unsigned)PROTO_INFO_PAGE_MASK) {
        return FW_BAD_VALUE;
    }
    *page = d[0];
    return FW_OK;
}

/* SetSpeed, SetAmplitude: the closed loop's setpoints */
int proto_enc_setpoint(const proto_setpoint *p, uint8_t *d)
{
    le_put16(d, p->value);
    le_put16(d + 2, p->freq_cHz);
    le_put16(d + 4, p->ramp_ms);
    return 0;
}

fw_status proto_dec_setpoint(const uint8_t *d, proto_setpoint *p)
{
    p->value = le_get16(d);
    p->freq_cHz = le_get16(d + 2);
    p->ramp_ms = le_get16(d + 4);
    return FW_OK;
}

/* bits 4-7: 0 (to one node) or the all-nodes form; the rest reserved */
static bool boot_form_ok(uint8_t byte)
{
    unsigned form = byte & ~(unsigned)PROTO_BOOT_ACTION_MASK;
    return form == 0u || form == PROTO_BOOT_ALL_NODES;
}

int proto_enc_boot_command(const uint8_t *action, uint8_t *d)
{
    if (!boot_form_ok(*action)) {
        return -1;
    }
    d[0] = *action;
    return 0;
}

fw_status proto_dec_boot_command(const uint8_t *d, uint8_t *action)
{
    if (!boot_form_ok(d[0])) {
        return FW_BAD_VALUE;
    }
    *action = d[0];
    return FW_OK;
}

/* ---- feeder -> host ---- */

int proto_enc_heartbeat(const proto_heartbeat *h, uint8_t *d)
{
    /* State is 0..5 (sup_state, the bootloader's 5): bit 7 is TrackFull */
    d[0] = (uint8_t)((h->state & 0x7Fu) | (h->track_full ? 0x80u : 0u));
    le_put16(d + 1, h->faults);
    d[3] = h->last_reject;
    d[4] = h->counter;
    return 0;
}

fw_status proto_dec_heartbeat(const uint8_t *d, proto_heartbeat *h)
{
    h->state = d[0] & 0x7Fu;
    h->track_full = d[0] >> 7;
    h->faults = le_get16(d + 1);
    h->last_reject = d[3];
    h->counter = d[4];
    return FW_OK;
}

int proto_enc_command_reject(const proto_answer *a, uint8_t *d)
{
    d[0] = a->command;
    d[1] = a->reason;
    return 0;
}

fw_status proto_dec_command_reject(const uint8_t *d, proto_answer *a)
{
    a->command = d[0];
    a->reason = d[1];
    return FW_OK;
}

int proto_enc_command_ack(const proto_answer *a, uint8_t *d)
{
    d[0] = a->command;
    return 0;
}

fw_status proto_dec_command_ack(const uint8_t *d, proto_answer *a)
{
    a->command = d[0];
    a->reason = 0;
    return FW_OK;
}

int proto_enc_status(const proto_status *s, uint8_t *d)
{
    le_put16(d, s->voltage_dV);
    le_put16(d + 2, s->freq_cHz);
    le_put16(d + 4, s->amplitude_cum);
    le_put16(d + 6, (uint16_t)s->speed_cmm_s);
    return 0;
}

fw_status proto_dec_status(const uint8_t *d, proto_status *s)
{
    s->voltage_dV = le_get16(d);
    s->freq_cHz = le_get16(d + 2);
    s->amplitude_cum = le_get16(d + 4);
    s->speed_cmm_s = (int16_t)le_get16(d + 6);
    return FW_OK;
}

/* Diag's page fields into d[1..7] (d[0] the page); -1 for a page that
 * does not exist or a field beyond its bits. Unused bytes stay zero. */
int proto_enc_diag(const proto_diag *g, uint8_t *d)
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
fw_status proto_dec_diag(const uint8_t *d, proto_diag *g)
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

/* ---- DeviceInfo pages (the coefficient sets, the image slots) ---- */

int proto_enc_info(const proto_info *g, uint8_t *d)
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
    case PROTO_INFO_KEY:
    case PROTO_INFO_SERIAL_A: /* p.serial overlays p.key.id: 7 bytes, as they are */
    case PROTO_INFO_SERIAL_B:
        for (unsigned i = 0; i < PROTO_INFO_KEY_BYTES; i++) {
            d[1 + i] = g->p.key.id[i];
        }
        return 0;
    case PROTO_INFO_SECURITY:
        if (g->p.security.flags & ~PROTO_SEC_FLAG_MASK) {
            return -1;
        }
        d[1] = g->p.security.id_last;
        le_put32(d + 2, g->p.security.min_counter);
        d[6] = g->p.security.flags;
        return 0;
    default:
        return -1;
    }
}

fw_status proto_dec_info(const uint8_t *d, proto_info *g)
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
    case PROTO_INFO_KEY:
    case PROTO_INFO_SERIAL_A:
    case PROTO_INFO_SERIAL_B:
        for (unsigned i = 0; i < PROTO_INFO_KEY_BYTES; i++) {
            g->p.key.id[i] = d[1 + i];
        }
        return FW_OK;
    case PROTO_INFO_SECURITY:
        g->p.security.id_last = d[1];
        g->p.security.min_counter = le_get32(d + 2);
        g->p.security.flags = d[6];
        return ((d[6] & ~PROTO_SEC_FLAG_MASK) || d[7]) ? FW_BAD_VALUE : FW_OK;
    default:
        return FW_BAD_VALUE;
    }
}

int proto_enc_feed_rate(const proto_feed_rate *x, uint8_t *d)
{
    if (x->flags & ~PROTO_FEED_RATE_FLAGS_MASK) {
        return -1;
    }
    le_put16(d, x->per_min_c);
    le_put16(d + 2, (uint16_t)x->speed_cmm_s);
    le_put16(d + 4, x->corr_e4);
    d[6] = x->flags;
    d[7] = x->pitch_mm;
    return 0;
}

fw_status proto_dec_feed_rate(const uint8_t *d, proto_feed_rate *x)
{
    if (d[6] & ~PROTO_FEED_RATE_FLAGS_MASK) {
        return FW_BAD_VALUE;
    }
    x->per_min_c = le_get16(d);
    x->speed_cmm_s = (int16_t)le_get16(d + 2);
    x->corr_e4 = le_get16(d + 4);
    x->flags = d[6];
    x->pitch_mm = d[7];
    return FW_OK;
}

int proto_enc_status_ext(const proto_status_ext *x, uint8_t *d)
{
    if (x->mode > 2 || (x->flags & ~PROTO_STATUS_EXT_FLAGS_MASK)) {
        return -1;
    }
    d[0] = x->mode;
    d[1] = x->flags;
    le_put16(d + 2, x->resonance_cHz);
    le_put16(d + 4, x->setpoint);
    le_put16(d + 6, x->meas_amplitude_cum);
    return 0;
}

fw_status proto_dec_status_ext(const uint8_t *d, proto_status_ext *x)
{
    if (d[0] > 2 || (d[1] & ~PROTO_STATUS_EXT_FLAGS_MASK)) {
        return FW_BAD_VALUE;
    }
    x->mode = d[0];
    x->flags = d[1];
    x->resonance_cHz = le_get16(d + 2);
    x->setpoint = le_get16(d + 4);
    x->meas_amplitude_cum = le_get16(d + 6);
    return FW_OK;
}

/* ---- the recipes: RecipeCommand and RecipeInfo share the pages ---- */

/* Pages 1-4 (NAME_A .. TRACK) of r into d[1..7]; the flags byte for
 * NAME_B's byte 6. */
static void enc_recipe_page(const proto_recipe *r, uint8_t *d)
{
    switch (r->op) {
    case PROTO_RECIPE_NAME_A:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_A_CHARS; i++) {
            d[1 + i] = (uint8_t)r->name[i];
        }
        break;
    case PROTO_RECIPE_NAME_B:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_B_CHARS; i++) {
            d[1 + i] = (uint8_t)r->name[i];
        }
        d[6] = r->flags;
        break;
    case PROTO_RECIPE_DRIVE:
        d[1] = r->mode;
        le_put16(d + 2, r->value);
        le_put16(d + 4, r->freq_cHz);
        le_put16(d + 6, r->ramp_ms);
        break;
    case PROTO_RECIPE_TRACK:
        d[1] = r->mode;
        le_put16(d + 2, r->on_ms);
        le_put16(d + 4, r->off_ms);
        d[6] = r->coeffs;
        break;
    case PROTO_RECIPE_SAVE:
        le_put16(d + 1, r->ramp_ms);
        break;
    default: /* WRITE, SELECT, DELETE, READ: no fields */
        break;
    }
}

/* d[1..7] of page or op into r; the bytes a page leaves unused must be
 * zero. */
static fw_status dec_recipe_page(const uint8_t *d, proto_recipe *r)
{
    unsigned first_free = 1; /* the first byte the op does not use */
    switch (r->op) {
    case PROTO_RECIPE_NAME_A:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_A_CHARS; i++) {
            r->name[i] = (char)d[1 + i];
        }
        first_free = 8;
        break;
    case PROTO_RECIPE_NAME_B:
        for (unsigned i = 0; i < PROTO_RECIPE_NAME_B_CHARS; i++) {
            r->name[i] = (char)d[1 + i];
        }
        r->flags = d[6];
        if (r->flags & ~PROTO_RECIPE_F_MASK) {
            return FW_BAD_VALUE;
        }
        first_free = 7;
        break;
    case PROTO_RECIPE_DRIVE:
        r->mode = d[1];
        r->value = le_get16(d + 2);
        r->freq_cHz = le_get16(d + 4);
        r->ramp_ms = le_get16(d + 6);
        first_free = 8;
        break;
    case PROTO_RECIPE_TRACK:
        r->mode = d[1];
        r->on_ms = le_get16(d + 2);
        r->off_ms = le_get16(d + 4);
        r->coeffs = d[6];
        first_free = 7;
        break;
    case PROTO_RECIPE_SAVE:
        r->ramp_ms = le_get16(d + 1);
        first_free = 3;
        break;
    default:
        break;
    }
    for (unsigned i = first_free; i < 8; i++) {
        if (d[i]) {
            return FW_BAD_VALUE;
        }
    }
    return FW_OK;
}

int proto_enc_recipe_command(const proto_recipe *r, uint8_t *d)
{
    if (r->op == 0 || r->op >= PROTO_RECIPE_OPS || r->slot >= PROTO_RECIPE_SLOTS) {
        return -1;
    }
    d[0] = (uint8_t)(r->op | r->slot << 4);
    enc_recipe_page(r, d);
    return 0;
}

fw_status proto_dec_recipe_command(const uint8_t *d, proto_recipe *r)
{
    *r = (proto_recipe){.op = 0}; /* what the op does not carry: zero */
    r->op = d[0] & 0x0Fu;
    r->slot = d[0] >> 4;
    if (r->op == 0 || r->op >= PROTO_RECIPE_OPS) {
        return FW_BAD_VALUE;
    }
    /* the staging ops name no slot; NAME_B's flags are RecipeInfo's */
    if (r->op <= PROTO_RECIPE_TRACK && r->slot != 0) {
        return FW_BAD_VALUE;
    }
    fw_status st = dec_recipe_page(d, r);
    if (st == FW_OK && r->op == PROTO_RECIPE_NAME_B && r->flags != 0) {
        return FW_BAD_VALUE;
    }
    return st;
}

int proto_enc_recipe_info(const proto_recipe *r, uint8_t *d)
{
    if (r->op < PROTO_RECIPE_NAME_A || r->op > PROTO_RECIPE_TRACK || r->slot >= PROTO_RECIPE_SLOTS) {
        return -1;
    }
    d[0] = (uint8_t)(r->op | r->slot << 4);
    enc_recipe_page(r, d);
    return 0;
}

fw_status proto_dec_recipe_info(const uint8_t *d, proto_recipe *r)
{
    *r = (proto_recipe){.op = 0};
    r->op = d[0] & 0x0Fu;
    r->slot = d[0] >> 4;
    if (r->op < PROTO_RECIPE_NAME_A || r->op > PROTO_RECIPE_TRACK) {
        return FW_BAD_VALUE;
    }
    return dec_recipe_page(d, r);
}

/* ---- the dispatch ---- */

/* reports_only: a node's half (proto_encode_report); a constant at each
 * call, so the other half's coders are not linked where it is true */
static inline int encode(const proto_msg *m, hal_can_frame *f, bool reports_only)
{
    FW_ASSERT(m != 0 && f != 0);
    if (proto_dlc(m->cmd) < 0 || m->node > PROTO_NODE_MAX) {
        return -1;
    }
    uint8_t d[HAL_CAN_MAX_DLC] = {0};
    int rc;
    switch (m->cmd) {
#define PROTO_MSG(c, name, id, type, member, fn, dlc)                                 \
    case c:                                                                           \
        rc = reports_only && PROTO_TO_NODE(c) ? -1 : proto_enc_##fn(&m->u.member, d); \
        break;
#include "firmware/proto/messages.def"
#undef PROTO_MSG
    default:
        rc = -1; /* unreachable: proto_dlc said the cmd is assigned */
        break;
    }
    if (rc != 0) {
        return -1; /* the frame untouched */
    }
    proto_frame(f, m->node, m->cmd, d);
    return 0;
}

int proto_encode(const proto_msg *m, hal_can_frame *f)
{
    return encode(m, f, false);
}

int proto_encode_report(const proto_msg *m, hal_can_frame *f)
{
    return encode(m, f, true);
}

/* commands_only: a node's half (proto_decode_command), as encode's */
static inline fw_status decode(const hal_can_frame *f, proto_msg *m, bool commands_only)
{
    FW_ASSERT(f != 0 && m != 0);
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
    m->cmd = (uint8_t)cmd;
    m->node = (uint8_t)proto_id_node(f->id);
    switch (cmd) {
#define PROTO_MSG(c, name, id, type, member, fn, dlc) \
    case c:                                           \
        return commands_only && !PROTO_TO_NODE(c) ? FW_UNKNOWN_COMMAND : proto_dec_##fn(f->data, &m->u.member);
#include "firmware/proto/messages.def"
#undef PROTO_MSG
    default:
        return FW_UNKNOWN_COMMAND; /* unreachable: proto_dlc said the cmd is assigned */
    }
}

fw_status proto_decode(const hal_can_frame *f, proto_msg *m)
{
    return decode(f, m, false);
}

fw_status proto_decode_command(const hal_can_frame *f, proto_msg *m)
{
    return decode(f, m, true);
}
