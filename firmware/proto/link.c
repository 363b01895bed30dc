/* link.c - see link.h. */
#include "firmware/proto/link.h"

#include "hal/hal_can.h"
#include "firmware/base/assert.h"

typedef struct {
    uint8_t node;
    uint32_t dropped;
} link_state;

static link_state L;

void proto_link_init(uint8_t node)
{
    FW_ASSERT(node >= PROTO_NODE_MIN && node <= PROTO_NODE_MAX);
    L = (link_state){.node = node};
}

void proto_link_set_node(uint8_t node)
{
    FW_ASSERT(node >= PROTO_NODE_MIN && node <= PROTO_NODE_MAX);
    L.node = node;
}

void proto_link_send(proto_msg *m)
{
    FW_ASSERT(m != 0);
    m->node = L.node;
    hal_can_frame f;
    if (proto_encode_report(m, &f) != 0 || !hal_can_send(&f)) {
        L.dropped++;
    }
}

uint8_t proto_link_node(void)
{
    return L.node;
}

uint32_t proto_link_dropped(void)
{
    return L.dropped;
}
