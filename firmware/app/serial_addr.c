/* serial_addr.c - see serial_addr.h. */
#include "firmware/app/serial_addr.h"

#include "firmware/base/assert.h"
#include "firmware/base/deadline.h"

static const uint8_t unset[HAL_UID_BYTES]; /* before serial_addr_init (unit tests) */
static const uint8_t *serial = unset;
static bool selected;
static uint32_t selected_at; /* tick of the Select */

void serial_addr_init(const uint8_t uid[HAL_UID_BYTES])
{
    FW_ASSERT(uid != 0);
    serial = uid;
    selected = false;
}

void serial_addr_info(proto_info *g)
{
    if (g->page == PROTO_INFO_SERIAL_A) {
        for (unsigned i = 0; i < PROTO_SERIAL_A_BYTES; i++) {
            g->p.serial[i] = serial[i];
        }
        return;
    }
    for (unsigned i = 0; i < PROTO_SERIAL_B_BYTES; i++) {
        g->p.serial[i] = serial[PROTO_SERIAL_A_BYTES + i];
    }
    uint16_t check = proto_serial_check(serial);
    g->p.serial[PROTO_SERIAL_B_BYTES] = (uint8_t)check;
    g->p.serial[PROTO_SERIAL_B_BYTES + 1] = (uint8_t)(check >> 8);
}

static bool same(const uint8_t *a, const uint8_t *b, unsigned n)
{
    unsigned diff = 0;
    for (unsigned i = 0; i < n; i++) {
        diff |= a[i] ^ b[i];
    }
    return diff == 0;
}

bool serial_addr_match(const proto_node_assign *a, uint32_t now, uint32_t ticks_per_ms)
{
    if (a->op == PROTO_ASSIGN_SELECT) {
        selected = same(a->serial, serial, PROTO_SERIAL_A_BYTES);
        selected_at = now;
        return false;
    }
    bool fresh = !deadline_reached(now, selected_at + PROTO_ASSIGN_SELECT_MS * ticks_per_ms);
    bool mine = selected && fresh && same(a->serial, serial + PROTO_SERIAL_A_BYTES, PROTO_SERIAL_B_BYTES);
    selected = false;
    return mine;
}
