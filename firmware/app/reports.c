/* reports.c - see reports.h. */
#include "firmware/app/reports.h"

#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "hal/hal_image.h"
#include "firmware/app/coeff_set.h"
#include "firmware/app/feed_rate.h"
#include "firmware/app/gate.h"
#include "firmware/store/config.h"
#include "firmware/app/health.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/serial_addr.h"
#include "firmware/app/track_control.h"
#include "firmware/app/update.h"
#include "firmware/boot/common/image_sig.h"
#include "firmware/proto/link.h"
#include "firmware/proto/transfer.h"
#include "firmware/store/coeff_store.h"
#include "firmware/tick/tick.h"

/* The firmware's version (the Makefile's VERSION; DeviceInfo). */
#ifndef FW_VERSION
#define FW_VERSION "0.0.0-dev"
#endif

static uint8_t hb_counter; /* Heartbeat.Counter: +1 per Heartbeat sent */

void reports_init(void)
{
    hb_counter = 0;
}

void reports_heartbeat(uint8_t last_reject)
{
    sup_status s;
    sup_get_status(&s);
    proto_msg m = {.cmd = PROTO_HEARTBEAT};
    m.u.heartbeat.state = (uint8_t)s.state;
    track_control_status ts;
    track_control_get(&ts);
    m.u.heartbeat.track_full = ts.full ? 1u : 0u;
    m.u.heartbeat.faults = s.faults;
    m.u.heartbeat.last_reject = last_reject;
    m.u.heartbeat.counter = hb_counter++;
    proto_link_send(&m);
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
    proto_msg m = {.cmd = PROTO_STATUS};
    m.u.status.voltage_dV = s.voltage_dV;
    m.u.status.freq_cHz = sat_u16(s.freq_cHz);
    m.u.status.amplitude_cum = sat_u16(s.amplitude_cum);
    m.u.status.speed_cmm_s = sat_s16(regulator_reported_speed(&s));
    proto_link_send(&m);
}

/* the closed loop's mode and flags, the tracked resonance; sent with
 * every Status, so a host that reads one has the other of the same instant */
static void send_status_ext(void)
{
    reg_status r;
    regulator_get(&r);
    proto_msg m = {.cmd = PROTO_STATUS_EXT};
    m.u.status_ext.mode = (uint8_t)r.mode;
    track_control_status ts;
    track_control_get(&ts);
    m.u.status_ext.flags = (uint8_t)((r.flags &
                                      (PROTO_STATUS_EXT_FLAGS_MASK & ~(PROTO_EXT_TRACK_FULL | PROTO_EXT_TRACK_STUCK))) |
                                     (ts.full ? PROTO_EXT_TRACK_FULL : 0u) | (ts.stuck ? PROTO_EXT_TRACK_STUCK : 0u));
    m.u.status_ext.resonance_cHz = sat_u16(r.resonance_cHz);
    m.u.status_ext.setpoint = sat_u16(r.setpoint);
    m.u.status_ext.meas_amplitude_cum = (uint16_t)(r.measured_cum == REG_MEAS_NONE         ? PROTO_MEAS_AMP_NONE
                                                   : r.measured_cum >= PROTO_MEAS_AMP_NONE ? PROTO_MEAS_AMP_NONE - 1u
                                                                                           : r.measured_cum);
    proto_link_send(&m);
}

/* the gates' counts and speed, the feed rate's state: with every Status
 * while a feed rate runs or the gates are set up to measure (a node
 * without gates sends what it always sent) */
static void send_feed_rate(void)
{
    feed_rate_status fr;
    feed_rate_get(&fr);
    if (!(fr.flags & FEED_RATE_ACTIVE) && cfg_get(CFG_GATE_DIST_DMM) == 0) {
        return;
    }
    gate_status g;
    gate_get(&g);
    proto_msg m = {.cmd = PROTO_FEED_RATE_STATUS};
    m.u.feed_rate.per_min_c = sat_u16(g.per_min_c);
    m.u.feed_rate.speed_cmm_s = sat_s16(g.speed_cmm_s);
    m.u.feed_rate.corr_e4 = sat_u16(g.corr_e4);
    m.u.feed_rate.flags = (uint8_t)(fr.flags & PROTO_FEED_RATE_FLAGS_MASK);
    m.u.feed_rate.pitch_mm = (uint8_t)(g.pitch_dmm / 10u > 255u ? 255u : g.pitch_dmm / 10u);
    proto_link_send(&m);
}

void reports_status(void)
{
    send_status();
    send_status_ext(); /* with every Status */
    send_feed_rate();
}

static uint16_t sat16(uint32_t v)
{
    return (uint16_t)(v > 0xFFFFu ? 0xFFFFu : v);
}

fw_status reports_diag(uint8_t page, bool can_started)
{
    if (page >= PROTO_DIAG_PAGES) {
        return FW_OUT_OF_RANGE;
    }
    proto_msg m = {.cmd = PROTO_DIAG};
    proto_diag *g = &m.u.diag;
    g->page = page;
    health_info h;
    health_get(&h);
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
                                    (can_started ? PROTO_HEALTH_CAN_STARTED : 0u));
        break;
    }
    proto_link_send(&m);
    return FW_OK;
}

_Static_assert(TRANSFER_MAX_SEGMENTS <= 0xFFFF, "TransferAck.NextSegment names every segment and the end");

void reports_xfer_ack(void)
{
    transfer_status t;
    transfer_get(&t);
    proto_msg m = {.cmd = PROTO_TRANSFER_ACK};
    m.u.xfer_ack.state = (uint8_t)t.state;
    m.u.xfer_ack.target = t.target;
    m.u.xfer_ack.next_segment = (uint16_t)t.next_segment; /* <= TRANSFER_MAX_SEGMENTS = 0xFFFF */
    m.u.xfer_ack.error = t.error;
    m.u.xfer_ack.detail = t.detail;
    m.u.xfer_ack.window = TRANSFER_WINDOW;
    proto_link_send(&m);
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

fw_status reports_info(uint8_t page)
{
    if (page >= PROTO_INFO_PAGES) {
        return FW_OUT_OF_RANGE;
    }
    proto_msg m = {.cmd = PROTO_DEVICE_INFO};
    proto_info *g = &m.u.info;
    g->page = page;
    coeff_active_info a;
    coeff_set_active(&a);
    const char *board = hal_board_name();
    switch (page) {
    case PROTO_INFO_IDENTITY:
        g->p.identity.tick_hz = tick_coeffs()->tick_hz;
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
    case PROTO_INFO_KEY:
    case PROTO_INFO_SECURITY: {
        /* the board's key (its bootloader's key block), not this build's */
        const uint8_t *pub = hal_image_boot_key();
        uint8_t id[HAL_IMAGE_KEY_ID_BYTES] = {0};
        if (pub) {
            image_key_id(pub, id);
        }
        if (page == PROTO_INFO_KEY) {
            for (unsigned i = 0; i < PROTO_INFO_KEY_BYTES; i++) {
                g->p.key.id[i] = id[i];
            }
        } else {
            g->p.security.id_last = id[PROTO_INFO_KEY_BYTES];
            g->p.security.min_counter = hal_image_min_counter();
            g->p.security.flags = pub ? PROTO_SEC_KEY : 0u;
        }
        break;
    }
    case PROTO_INFO_SERIAL_A:
    case PROTO_INFO_SERIAL_B:
        serial_addr_info(g);
        break;
    default: /* PROTO_INFO_SET_CRC */
        g->p.set_crc.resonance_cHz = a.resonance_cHz > 0xFFFFFFu ? 0xFFFFFFu : a.resonance_cHz;
        g->p.set_crc.crc = a.crc;
        break;
    }
    proto_link_send(&m);
    return FW_OK;
}
