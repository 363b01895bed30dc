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

/* Both pages in one pass: the serial's bytes from 0 (SERIAL_A) or from
 * PROTO_SERIAL_A_BYTES (SERIAL_B), SERIAL_B's last two the check (k 12, 13:
 * its low, high byte). */
void serial_addr_info(proto_info *g)
{
    unsigned from = g->page == PROTO_INFO_SERIAL_A ? 0u : PROTO_SERIAL_A_BYTES;
    uint16_t check = proto_serial_check(serial);
    for (unsigned i = 0; i < PROTO_SERIAL_A_BYTES; i++) {
        unsigned k = from + i; /* 0..13 */
        g->p.serial[i] = (uint8_t)(k < HAL_UID_BYTES ? serial[k] : check >> (8u * (k - HAL_UID_BYTES)));
    }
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
