/* cmd_info.c - info (every DeviceInfo page: the firmware, the board, the
 * tick, the coefficient set running, the image slots) and diag (every Diag
 * page: why the last run ended, the tick's timing, the CAN controller, the
 * frames lost, the set-up's results), as text or JSON. */
#include <stdio.h>
#include <string.h>

#include "host-sim/feederctl/bus_scan.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/request.h"
#include "host-sim/feederctl/slots.h"
#include "host-sim/feederctl/wire_names.h"

/* The serial from pages 15 and 16 into out; false if the node has no such
 * pages (an older firmware, the bootloader) or they do not pair. */
static bool info_serial(const proto_info p[PROTO_INFO_PAGES], char out[BUS_SERIAL_TEXT])
{
    const proto_info *a = &p[PROTO_INFO_SERIAL_A], *b = &p[PROTO_INFO_SERIAL_B];
    if (a->page != PROTO_INFO_SERIAL_A || b->page != PROTO_INFO_SERIAL_B ||
        proto_serial_check(a->p.serial) != (b->p.serial[5] | b->p.serial[6] << 8)) {
        return false;
    }
    uint8_t serial[PROTO_SERIAL_BYTES];
    memcpy(serial, a->p.serial, PROTO_SERIAL_A_BYTES);
    memcpy(serial + PROTO_SERIAL_A_BYTES, b->p.serial, PROTO_SERIAL_B_BYTES);
    bus_serial_text(serial, out);
    return true;
}

static void info_json(unsigned node, const proto_info p[PROTO_INFO_PAGES], const char *ver, const char *board)
{
    const proto_info *st = &p[PROTO_INFO_SET], *sc = &p[PROTO_INFO_SET_CRC];
    json_out j;
    json_begin(&j, stdout);
    json_uint(&j, "node", node);
    json_str(&j, "version", ver);
    json_str(&j, "firmware_version", ver);
    json_str(&j, "board", board);
    char serial[BUS_SERIAL_TEXT];
    json_str(&j, "serial", info_serial(p, serial) ? serial : NULL);
    json_uint(&j, "tick_hz", p[PROTO_INFO_IDENTITY].p.identity.tick_hz);
    json_str(&j, "set_source", (st->p.set.flags & PROTO_SET_STORED) ? "stored" : "built-in");
    json_uint(&j, "set_id", st->p.set.set_id);
    json_uint(&j, "set_crc", sc->p.set_crc.crc);
    json_fixed(&j, "resonance_hz", 2, sc->p.set_crc.resonance_cHz / 100.0);
    json_bool(&j, "boot_fallback", st->p.set.flags & PROTO_SET_BOOT_FALLBACK);
    json_str(&j, "stored_set", wire_stored_state(st->p.set.stored_state));
    slots_print_json(&j, p);
    json_end(&j);
}

int info_run(session *s, fc_call *c)
{
    proto_info p[PROTO_INFO_PAGES];
    int rc = req_info(s, p);
    if (rc) {
        return rc;
    }
    char ver[OUT_TEXT_MAX], board[OUT_TEXT_MAX];
    out_info_text(&p[PROTO_INFO_VERSION_A], &p[PROTO_INFO_VERSION_B], ver);
    out_info_text(&p[PROTO_INFO_BOARD_A], &p[PROTO_INFO_BOARD_B], board);
    if (opt_given(c->opt, OPT_JSON)) {
        info_json(s->node, p, ver, board);
        return 0;
    }
    if (p[PROTO_INFO_IDENTITY].p.identity.mode != PROTO_MODE_APPLICATION) {
        /* the bootloader: no tick, no coefficient set; its slots say what it would run */
        printf("node %u: bootloader %s on %s (no application running)\n", s->node, ver, board);
        slots_print_text(s->node, p);
        return 0;
    }
    const proto_info *st = &p[PROTO_INFO_SET], *sc = &p[PROTO_INFO_SET_CRC];
    printf("node %u: firmware %s on %s, tick %lu Hz\n", s->node, ver, board,
           (unsigned long)p[PROTO_INFO_IDENTITY].p.identity.tick_hz);
    char serial[BUS_SERIAL_TEXT];
    if (info_serial(p, serial)) {
        printf("node %u: serial %s\n", s->node, serial);
    }
    printf("node %u: coefficient set: %s, id 0x%08lX, CRC 0x%08lX, resonance %.2f Hz%s; stored set: %s\n", s->node,
           (st->p.set.flags & PROTO_SET_STORED) ? "stored" : "built-in", (unsigned long)st->p.set.set_id,
           (unsigned long)sc->p.set_crc.crc, sc->p.set_crc.resonance_cHz / 100.0,
           (st->p.set.flags & PROTO_SET_BOOT_FALLBACK) ? " (the activated stored set was refused at boot)" : "",
           wire_stored_state(st->p.set.stored_state));
    slots_print_text(s->node, p);
    return 0;
}

static void diag_json(unsigned node, const proto_diag p[PROTO_DIAG_PAGES])
{
    const proto_diag *r = &p[PROTO_DIAG_RESET], *t = &p[PROTO_DIAG_TIMING], *c = &p[PROTO_DIAG_CAN],
                     *q = &p[PROTO_DIAG_QUEUES], *u = &p[PROTO_DIAG_RUN];
    unsigned h = u->p.run.health;
    json_out j;
    json_begin(&j, stdout);
    json_uint(&j, "node", node);
    json_str(&j, "reset_cause", wire_reset_cause(r->p.reset.cause));
    json_uint(&j, "fault_exception", r->p.reset.exception);
    json_str(&j, "fault_exception_name", wire_exception(r->p.reset.exception));
    json_uint(&j, "fault_pc", r->p.reset.pc);
    json_uint(&j, "tick_overruns", t->p.timing.overruns);
    json_uint(&j, "tick_worst_ns", t->p.timing.worst_ns);
    json_str(&j, "clock_source", wire_clock_source(t->p.timing.clock));
    json_str(&j, "can_state", wire_can_state(c->p.can.state));
    json_uint(&j, "tec", c->p.can.tec);
    json_uint(&j, "rec", c->p.can.rec);
    json_uint(&j, "bus_off_count", c->p.can.bus_off);
    json_uint(&j, "rx_overflow", q->p.queues.rx_overflow);
    json_uint(&j, "tx_overflow", q->p.queues.tx_overflow);
    json_uint(&j, "tx_failed", q->p.queues.tx_failed);
    json_uint(&j, "rx_fifo_overruns", q->p.queues.fifo_overruns);
    json_uint(&j, "uptime_s", u->p.run.uptime_s);
    json_bool(&j, "tick_running", h & PROTO_HEALTH_TICK_RUNNING);
    json_bool(&j, "watchdog_ok", h & PROTO_HEALTH_WATCHDOG_OK);
    json_bool(&j, "main_loop_stalled", h & PROTO_HEALTH_MAIN_STALLED);
    json_bool(&j, "can_started", h & PROTO_HEALTH_CAN_STARTED);
    json_end(&j);
}

static void diag_text(unsigned node, const proto_diag p[PROTO_DIAG_PAGES])
{
    const proto_diag *r = &p[PROTO_DIAG_RESET], *t = &p[PROTO_DIAG_TIMING], *c = &p[PROTO_DIAG_CAN],
                     *q = &p[PROTO_DIAG_QUEUES], *u = &p[PROTO_DIAG_RUN];
    unsigned h = u->p.run.health;
    printf("node %u: reset cause: %s (fault exception %u %s, fault PC 0x%08lX)\n", node,
           wire_reset_cause(r->p.reset.cause), r->p.reset.exception, wire_exception(r->p.reset.exception),
           (unsigned long)r->p.reset.pc);
    printf("node %u: tick: %lu overruns, worst %u ns%s; clock source %s\n", node, (unsigned long)t->p.timing.overruns,
           t->p.timing.worst_ns, t->p.timing.worst_ns ? "" : " (not measured on this board)",
           wire_clock_source(t->p.timing.clock));
    printf("node %u: CAN: %s, TEC %u, REC %u, %u bus-off events\n", node, wire_can_state(c->p.can.state), c->p.can.tec,
           c->p.can.rec, c->p.can.bus_off);
    printf("node %u: CAN frames lost: %u received (rx overflow, %u of them controller FIFO overruns), %u refused "
           "(tx overflow), %u failed (tx failed)\n",
           node, q->p.queues.rx_overflow, q->p.queues.fifo_overruns, q->p.queues.tx_overflow, q->p.queues.tx_failed);
    printf("node %u: uptime %lu s; tick %s, watchdog %s, main loop %s, CAN %s\n", node,
           (unsigned long)u->p.run.uptime_s, (h & PROTO_HEALTH_TICK_RUNNING) ? "running" : "NOT RUNNING",
           (h & PROTO_HEALTH_WATCHDOG_OK) ? "ok" : "SET-UP FAILED", (h & PROTO_HEALTH_MAIN_STALLED) ? "STALLED" : "ok",
           (h & PROTO_HEALTH_CAN_STARTED) ? "started" : "NOT STARTED");
}

/* DiagRequest for each page in turn; each answered by Diag or CommandReject. */
int diag_run(session *s, fc_call *c)
{
    proto_diag pages[PROTO_DIAG_PAGES];
    for (unsigned page = 0; page < PROTO_DIAG_PAGES; page++) {
        proto_msg m;
        int rc = req_page(s, PROTO_DIAG_REQUEST, page, "diag", &m);
        if (rc) {
            return rc;
        }
        pages[page] = m.u.diag;
    }
    if (opt_given(c->opt, OPT_JSON)) {
        diag_json(s->node, pages);
    } else {
        diag_text(s->node, pages);
    }
    return 0;
}
