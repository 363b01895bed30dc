/* assign.c - see assign.h: the codec of a node's serial on the bus
 * (DeviceInfo SERIAL_B's pairing check) and of NodeAssign. Pure, shared
 * by the firmware and the host tools. */
#include "firmware/proto/assign.h"

#include <stdbool.h>

#include "firmware/base/crc32.h"

uint16_t proto_serial_check(const uint8_t serial_a[PROTO_SERIAL_A_BYTES])
{
    return (uint16_t)crc32_update(0, serial_a, PROTO_SERIAL_A_BYTES);
}

/* NodeAssign: Select carries 7 serial bytes, Assign 5 and the node id
 * (its byte 7 zero); any other Op BadValue */
int proto_enc_node_assign(const proto_node_assign *a, uint8_t *d)
{
    bool sel = a->op == PROTO_ASSIGN_SELECT;
    if (!sel && a->op != PROTO_ASSIGN_ASSIGN) {
        return -1;
    }
    d[0] = a->op;
    for (unsigned i = 0; i < (sel ? PROTO_SERIAL_A_BYTES : PROTO_SERIAL_B_BYTES); i++) {
        d[1 + i] = a->serial[i];
    }
    if (!sel) {
        d[6] = a->node;
    }
    return 0;
}

fw_status proto_dec_node_assign(const uint8_t *d, proto_node_assign *a)
{
    *a = (proto_node_assign){.op = d[0]};
    bool sel = a->op == PROTO_ASSIGN_SELECT;
    if ((!sel && a->op != PROTO_ASSIGN_ASSIGN) || (!sel && d[7])) {
        return FW_BAD_VALUE;
    }
    for (unsigned i = 0; i < (sel ? PROTO_SERIAL_A_BYTES : PROTO_SERIAL_B_BYTES); i++) {
        a->serial[i] = d[1 + i];
    }
    a->node = sel ? 0u : d[6];
    return FW_OK;
}
