/* command_codec.c - the coders of the messages a host sends a feeder
 * (messages.h; cmd 0x01..0x0E, SetFeedRate), and of the two a feeder
 * answers in a command's layout (ParamValue: SetParam's, ReadData:
 * TransferData's). Pure; any context. */
#include "firmware/proto/messages.h"

#include <stdbool.h>

#include "firmware/base/bytes.h"

/* ---- the drive, the parameters, the diagnostics ---- */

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

/* ---- device information, the closed loop, the bootloader ---- */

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
