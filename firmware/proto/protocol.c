/* protocol.c - see protocol.h: the codec's table and its dispatch, pure,
 * shared by the firmware, the bootloader and the host tools. The per-layout
 * coders it dispatches to (messages.def's fn) are command_codec.c,
 * report_codec.c, recipe_codec.c and assign.c. */
#include "firmware/proto/protocol.h"

#include "firmware/base/assert.h"

/* ---- the table ---- */

/* The host's range is commands to one node or to all (PROTO_RX_ONE and
 * PROTO_RX_ALL take the whole range, so its rows must say so). */
#define PROTO_MSG(c, name, id, type, member, fn, dlc, to)                                \
    _Static_assert((c) >= PROTO_TO_FEEDER_LIMIT || PROTO_TO_##to == PROTO_TO_ONE_OR_ALL, \
                   #name " is a command to one or all");
#include "firmware/proto/messages.def"
#undef PROTO_MSG

int proto_dlc(unsigned cmd)
{
    switch (cmd) {
#define PROTO_MSG(c, name, id, type, member, fn, dlc, to) \
    case c:                                               \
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
#define PROTO_MSG(c, name, id, type, member, fn, dlc, to) \
    case c:                                               \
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
#define PROTO_MSG(c, name, id, type, member, fn, dlc, to)                                           \
    case c:                                                                                         \
        rc = reports_only && PROTO_TO_##to != PROTO_TO_HOST ? -1 : proto_enc_##fn(&m->u.member, d); \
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
#define PROTO_MSG(c, name, id, type, member, fn, dlc, to)                           \
    case c:                                                                         \
        return commands_only && PROTO_TO_##to == PROTO_TO_HOST ? FW_UNKNOWN_COMMAND \
                                                               : proto_dec_##fn(f->data, &m->u.member);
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