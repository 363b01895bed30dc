/* bus_scan.c - see bus_scan.h. */
#include "host-sim/feederctl/bus_scan.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the serial pages of one id as they arrive, before the pairing */
enum { HALVES_MAX = 32 };
typedef struct {
    uint8_t a[HALVES_MAX][PROTO_SERIAL_A_BYTES];
    uint8_t b[HALVES_MAX][PROTO_INFO_KEY_BYTES];
    unsigned na, nb;
} halves;

static void add_serial(bus_node *n, const uint8_t *serial)
{
    for (unsigned i = 0; i < bus_kept(n); i++) {
        if (memcmp(n->serial[i], serial, PROTO_SERIAL_BYTES) == 0) {
            return; /* the same node twice (another host scanning too) */
        }
    }
    if (n->serials < BUS_SERIALS_PER_ID) {
        memcpy(n->serial[n->serials], serial, PROTO_SERIAL_BYTES);
    }
    n->serials++;
}

/* each SERIAL_A with every SERIAL_B whose check is its bytes' */
static void pair(bus_node *n, const halves *h)
{
    for (unsigned i = 0; i < h->na; i++) {
        uint16_t check = proto_serial_check(h->a[i]);
        for (unsigned k = 0; k < h->nb; k++) {
            uint16_t got = (uint16_t)(h->b[k][PROTO_SERIAL_B_BYTES] | h->b[k][PROTO_SERIAL_B_BYTES + 1] << 8);
            if (got == check) {
                uint8_t serial[PROTO_SERIAL_BYTES];
                memcpy(serial, h->a[i], PROTO_SERIAL_A_BYTES);
                memcpy(serial + PROTO_SERIAL_A_BYTES, h->b[k], PROTO_SERIAL_B_BYTES);
                add_serial(n, serial);
            }
        }
    }
}

static int by_serial(const void *a, const void *b)
{
    return memcmp(a, b, PROTO_SERIAL_BYTES);
}

int bus_scan(session *s, bus_view *v)
{
    memset(v, 0, sizeof *v);
    proto_msg hb = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = PROTO_NODE_BROADCAST};
    hb.u.hb_request.heartbeat = 1;
    proto_msg ia = {.cmd = PROTO_INFO_REQUEST, .node = PROTO_NODE_BROADCAST};
    ia.u.info_page = PROTO_INFO_SERIAL_A;
    proto_msg ib = ia;
    ib.u.info_page = PROTO_INFO_SERIAL_B;
    int rc = session_send(s, &hb);
    if (!rc) {
        rc = session_send(s, &ia);
    }
    if (!rc) {
        rc = session_send(s, &ib);
    }
    if (rc) {
        return rc;
    }
    static halves h[PROTO_NODE_MAX + 1];
    memset(h, 0, sizeof h);
    double deadline = session_deadline(s);
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (m.node < PROTO_NODE_MIN) {
            continue;
        }
        bus_node *n = &v->id[m.node];
        halves *hn = &h[m.node];
        if (m.cmd == PROTO_HEARTBEAT) {
            n->seen = true;
            n->hb = m.u.heartbeat;
        } else if (m.cmd == PROTO_DEVICE_INFO && m.u.info.page == PROTO_INFO_SERIAL_A) {
            n->seen = true;
            n->halves_a++;
            if (hn->na < HALVES_MAX) {
                memcpy(hn->a[hn->na++], m.u.info.p.serial, PROTO_SERIAL_A_BYTES);
            }
        } else if (m.cmd == PROTO_DEVICE_INFO && m.u.info.page == PROTO_INFO_SERIAL_B) {
            n->seen = true;
            n->halves_b++;
            if (hn->nb < HALVES_MAX) {
                memcpy(hn->b[hn->nb++], m.u.info.p.serial, PROTO_INFO_KEY_BYTES);
            }
        }
    }
    if (r < 0) {
        return session_failed(s);
    }
    for (unsigned id = PROTO_NODE_MIN; id <= PROTO_NODE_MAX; id++) {
        bus_node *n = &v->id[id];
        pair(n, &h[id]);
        /* in serial order, whatever order they answered in */
        qsort(n->serial, bus_kept(n), PROTO_SERIAL_BYTES, by_serial);
    }
    return 0;
}

unsigned bus_kept(const bus_node *n)
{
    return n->serials < BUS_SERIALS_PER_ID ? n->serials : BUS_SERIALS_PER_ID;
}

bool bus_duplicate(const bus_node *n)
{
    return n->serials > 1;
}

unsigned bus_find(const bus_view *v, const uint8_t serial[PROTO_SERIAL_BYTES])
{
    for (unsigned id = PROTO_NODE_MIN; id <= PROTO_NODE_MAX; id++) {
        const bus_node *n = &v->id[id];
        for (unsigned i = 0; i < bus_kept(n); i++) {
            if (memcmp(n->serial[i], serial, PROTO_SERIAL_BYTES) == 0) {
                return id;
            }
        }
    }
    return 0;
}

void bus_serial_text(const uint8_t serial[PROTO_SERIAL_BYTES], char out[BUS_SERIAL_TEXT])
{
    for (unsigned i = 0; i < PROTO_SERIAL_BYTES; i++) {
        snprintf(out + (size_t)2 * i, 3, "%02x", serial[i]);
    }
}

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

int bus_serial_parse(const char *text, uint8_t serial[PROTO_SERIAL_BYTES])
{
    if (strlen(text) != (size_t)2 * PROTO_SERIAL_BYTES) {
        return -1;
    }
    for (unsigned i = 0; i < PROTO_SERIAL_BYTES; i++) {
        size_t at = (size_t)2 * i;
        int hi = hex_digit(text[at]), lo = hex_digit(text[at + 1]);
        if (hi < 0 || lo < 0) {
            return -1;
        }
        serial[i] = (uint8_t)(hi << 4 | lo);
    }
    return 0;
}
