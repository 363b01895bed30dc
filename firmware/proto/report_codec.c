/* report_codec.c - the coders of the messages a feeder sends (messages.h;
 * cmd 0x10..0x1E but ReadData, whose layout is TransferData's:
 * command_codec.c): Heartbeat, the answers, Status and StatusExt, Diag and
 * DeviceInfo's pages, the sweep's points and result, TransferAck,
 * FeedRateStatus. Pure; any context. */
#include "firmware/proto/messages.h"

#include "firmware/base/bytes.h"

/* ---- the identification sweep's points and result (sweep.h) ---- */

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

/* ---- the block transfer's acknowledgement (transfer.h) ---- */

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

/* ---- the state, the answers, the figures, the diagnostics ---- */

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
