/* boot_core.c - see boot_core.h. */
#include "firmware/boot/core/boot_core.h"

#include "firmware/base/bytes.h"
#include "firmware/base/deadline.h"

#include "firmware/proto/transfer.h"
#include "hal/hal_time.h"
#include "firmware/boot/common/boot_shared.h"

/* The protocol's numbers (docs/protocol.md; the same bytes as
 * firmware/app/protocol.c, which the bootloader does not link). */
enum {
    CMD_HEARTBEAT_REQUEST = 0x03,
    CMD_TRANSFER_CONTROL = 0x09,
    CMD_TRANSFER_DATA = 0x0A,
    CMD_INFO_REQUEST = 0x0B,
    CMD_BOOT_COMMAND = 0x0E,
    CMD_HEARTBEAT = 0x10,
    CMD_COMMAND_REJECT = 0x11,
    CMD_COMMAND_ACK = 0x12,
    CMD_TRANSFER_ACK = 0x18,
    CMD_DEVICE_INFO = 0x19,
    /* the application's commands: WrongState here */
    APP_COMMANDS = 1u << 0x01 | 1u << 0x02 | 1u << 0x04 | 1u << 0x05 | 1u << 0x06 | 1u << 0x07 | 1u << 0x08 |
                   1u << 0x0C | 1u << 0x0D,
    XFER_BEGIN = 1,
    XFER_END = 2,
    XFER_ABORT = 3,
    XFER_QUERY = 4,
    ACT_RESET = 1,
    ACT_STAY = 2,
    ACT_ROLLBACK = 3,
    ACT_BOOT = 4,
    INFO_IDENTITY = 0,
    INFO_VERSION_A = 1,
    INFO_BOARD_A = 3,
    INFO_BOARD_B = 4,
    INFO_SLOT_A = 7,
    INFO_SLOT_B = 8,
    INFO_SLOT_VER = 9, /* 9, 10 slot A; 11, 12 slot B */
    INFO_TEXT = 7,
    SLOT_RUNNING = 0x08,
    SLOT_WRITABLE = 0x10,
    SLOT_TARGET = 0x20,
};

/* The one context the image sink works on (transfer.c's sinks take no
 * argument); set by boot_init. */
static boot_ctx *sink_ctx;

static void send(const boot_ctx *c, uint8_t cmd, const uint8_t *data, uint8_t len)
{
    hal_can_frame f = {.id = c->node << 5 | cmd, .len = len};
    for (uint8_t i = 0; i < len; i++) {
        f.data[i] = data[i];
    }
    if (!hal_can_send(&f)) {
        return; /* a full queue loses the frame: the host asks again */
    }
}

static void reject(boot_ctx *c, uint8_t cmd, fw_status r)
{
    uint8_t d[2] = {cmd, (uint8_t)r};
    c->last_reject = (uint8_t)r;
    send(c, CMD_COMMAND_REJECT, d, 2);
}

static void ack(const boot_ctx *c, uint8_t cmd)
{
    send(c, CMD_COMMAND_ACK, &cmd, 1);
}

static void heartbeat(boot_ctx *c)
{
    uint8_t d[5] = {BOOT_HB_STATE, 0, 0, c->last_reject, c->hb_counter++};
    send(c, CMD_HEARTBEAT, d, 5);
}

static void inspect(boot_ctx *c)
{
    const boot_board *b = c->b;
    for (unsigned s = 0; s < HAL_IMAGE_SLOTS; s++) {
        boot_image_inspect(b->slot_mem[s], b->slot_size[s], s, b->board_id, b->slot_addr[s], &c->info[s]);
    }
}

static int program_word(const boot_board *b, unsigned slot, uint32_t off, uint32_t v)
{
    uint8_t w[4];
    le_put32(w, v);
    return b->flash->program(b->flash->ctx, slot, off, w, 4);
}

/* Rejects every slot left ON_TRIAL (at most two: bounded), then decides.
 * A reject that can not be programmed (QEMU's slot A) leaves the slot
 * ON_TRIAL: never run (boot_decide runs only PENDING and CONFIRMED). */
static void decide(boot_ctx *c, bool stay)
{
    inspect(c);
    boot_plan p = boot_decide(c->info, stay);
    for (int n = 0; n < HAL_IMAGE_SLOTS && p.reject_slot >= 0; n++) {
        unsigned s = (unsigned)p.reject_slot;
        if (!c->b->writable[s] || program_word(c->b, s, HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT) != 0) {
            break;
        }
        inspect(c);
        p = boot_decide(c->info, stay);
    }
    c->run_slot = p.run_slot;
}

/* ---- the image sink (TRANSFER_TARGET_IMAGE) ---- */

/* The writer's header check: the bootloader's rules for this board. */
static int header_ok(void *ctx, unsigned slot, const uint8_t bytes[48])
{
    (void)ctx;
    const boot_board *b = sink_ctx->b;
    if (slot >= HAL_IMAGE_SLOTS) {
        return 0;
    }
    hal_image_header h;
    boot_header_parse(bytes, &h);
    return boot_header_ok(&h, b->board_id, slot, b->slot_addr[slot], b->slot_size[slot]);
}

static fw_status sink_begin(uint32_t len, uint32_t crc)
{
    (void)crc; /* transfer.c checks the total CRC; the writer the image's own */
    boot_ctx *c = sink_ctx;
    inspect(c);
    c->wflash = *c->b->flash;
    c->wflash.header_ok = header_ok;
    int t = boot_update_target(c->info, -1, c->b->writable);
    if (t < 0) {
        return upd_begin(&c->writer, &c->wflash, -1, 0, 0, len);
    }
    uint32_t commit = boot_next_commit(&c->info[1 - t]);
    return upd_begin(&c->writer, &c->wflash, t, c->b->slot_size[t], commit, len);
}

static fw_status sink_write(uint32_t off, const uint8_t *d, uint32_t len)
{
    return upd_write(&sink_ctx->writer, off, d, len);
}

static fw_status sink_commit(void)
{
    fw_status r = upd_commit(&sink_ctx->writer);
    inspect(sink_ctx);
    return r;
}

static void sink_abort(void)
{
    upd_abort(&sink_ctx->writer);
    inspect(sink_ctx);
}

static const transfer_sink image_sink = {sink_begin, sink_write, sink_commit, sink_abort};

/* ---- commands ---- */
static void xfer_ack(const boot_ctx *c)
{
    transfer_status s;
    transfer_get(&s);
    uint8_t d[8] = {(uint8_t)s.state, s.target, (uint8_t)s.next_segment, (uint8_t)(s.next_segment >> 8),
                    s.error,          s.detail, TRANSFER_WINDOW,         0};
    send(c, CMD_TRANSFER_ACK, d, 8);
}

static fw_status transfer_control(const boot_ctx *c, const uint8_t *d)
{
    uint8_t op = d[0] & 0x0Fu, target = d[0] >> 4;
    fw_status r = FW_OK;
    if (op == XFER_BEGIN) {
        uint32_t len = le_get24(d + 1);
        if (target != TRANSFER_TARGET_IMAGE) {
            return FW_OUT_OF_RANGE; /* no sink for it here */
        }
        r = transfer_begin(target, len, le_get32(d + 4));
    } else if (op >= XFER_END && op <= XFER_QUERY) {
        if (target | d[1] | d[2] | d[3] | d[4] | d[5] | d[6] | d[7]) {
            return FW_BAD_VALUE;
        }
        if (op == XFER_END) {
            r = transfer_end();
        } else if (op == XFER_ABORT) {
            transfer_abort();
        } else {
            transfer_query();
        }
    } else {
        return FW_BAD_VALUE;
    }
    if (r == FW_OK) {
        xfer_ack(c);
    }
    return r;
}

static fw_status transfer_data_frame(const boot_ctx *c, const uint8_t *d)
{
    transfer_answer a;
    fw_status r = transfer_data(le_get16(d), d + 2, &a);
    if (r == FW_OK && a == TRANSFER_ANSWER_ACK) {
        xfer_ack(c);
    }
    return r;
}

static void text(uint8_t *dst, const char *src, unsigned from)
{
    unsigned n = 0, i = 0;
    while (n < from && src[n] != '\0') {
        n++;
    }
    for (; i < INFO_TEXT && src[n] != '\0'; i++, n++) {
        dst[i] = (uint8_t)src[n];
    }
    for (; i < INFO_TEXT; i++) {
        dst[i] = 0;
    }
}

static fw_status info(boot_ctx *c, uint8_t page)
{
    if (page & 0xF0u) {
        return FW_BAD_VALUE;
    }
    if (page >= BOOT_INFO_PAGES || page == 5 || page == 6) {
        return FW_OUT_OF_RANGE;
    }
    uint8_t d[8] = {page};
    const boot_board *b = c->b;
    if (page == INFO_IDENTITY) {
        d[5] = BOOT_INFO_PAGES;
        d[6] = (uint8_t)b->board_id;
        d[7] = 1; /* mode: the bootloader */
    } else if (page < INFO_BOARD_A) {
        text(d + 1, b->version, (page - INFO_VERSION_A) * INFO_TEXT);
    } else if (page <= INFO_BOARD_B) {
        text(d + 1, b->board_name, (page - INFO_BOARD_A) * INFO_TEXT);
    } else if (page <= INFO_SLOT_B) {
        unsigned s = page - INFO_SLOT_A;
        const hal_image_slot_info *i = &c->info[s];
        int t = boot_update_target(c->info, -1, b->writable);
        d[1] = (uint8_t)((unsigned)i->state | (b->writable[s] ? SLOT_WRITABLE : 0u) | (t == (int)s ? SLOT_TARGET : 0u));
        le_put32(d + 2, i->state == HAL_IMAGE_EMPTY ? 0u : i->header.body_crc);
        d[6] = (uint8_t)i->commit;
        d[7] = (uint8_t)(i->commit >> 8);
    } else {
        unsigned s = (page - INFO_SLOT_VER) / 2u, half = (page - INFO_SLOT_VER) % 2u;
        const hal_image_slot_info *i = &c->info[s];
        for (unsigned k = 0; k < INFO_TEXT; k++) {
            d[1 + k] = i->state == HAL_IMAGE_EMPTY ? 0 : i->header.version[half * INFO_TEXT + k];
        }
    }
    send(c, CMD_DEVICE_INFO, d, 8);
    return FW_OK;
}

static fw_status boot_command(boot_ctx *c, uint8_t a, uint32_t now_us)
{
    if (a & 0xF0u || a == 0 || a > ACT_BOOT) {
        return FW_BAD_VALUE;
    }
    if (a == ACT_ROLLBACK || transfer_receiving() || c->action_due) {
        return FW_WRONG_STATE;
    }
    if (a == ACT_STAY) {
        c->staying = true;
        return FW_OK;
    }
    if (a == ACT_BOOT) {
        decide(c, false);
        if (c->run_slot < 0) {
            return FW_NO_IMAGE;
        }
    }
    c->action = a == ACT_BOOT ? BOOT_NEXT_RUN : BOOT_NEXT_RESET;
    c->action_due = true;
    c->t_action = now_us + BOOT_ACTION_DELAY_US;
    return FW_OK;
}

/* The message's length, 0 for a command the bootloader does not carry. */
static uint8_t length_of(uint8_t cmd)
{
    switch (cmd) {
    case CMD_HEARTBEAT_REQUEST:
    case CMD_INFO_REQUEST:
    case CMD_BOOT_COMMAND:
        return 1;
    case CMD_TRANSFER_CONTROL:
    case CMD_TRANSFER_DATA:
        return 8;
    default:
        return 0;
    }
}

/* A command for this node of the right length: its answer sent (an
 * acknowledgement, a DeviceInfo, a TransferAck, a Heartbeat), or the
 * reason to refuse it. */
static fw_status command(boot_ctx *c, uint8_t cmd, bool broadcast, const uint8_t *d, uint32_t now_us)
{
    switch (cmd) {
    case CMD_HEARTBEAT_REQUEST:
        if (d[0] & 0xFCu) {
            return FW_BAD_VALUE;
        }
        if (d[0] & 1u) {
            heartbeat(c);
        }
        return FW_OK;
    case CMD_INFO_REQUEST:
        return info(c, d[0]);
    case CMD_TRANSFER_CONTROL:
    case CMD_TRANSFER_DATA:
        if (broadcast) {
            return FW_BAD_VALUE; /* every node's answers would collide */
        }
        return cmd == CMD_TRANSFER_CONTROL ? transfer_control(c, d) : transfer_data_frame(c, d);
    default: {
        fw_status r = boot_command(c, d[0], now_us);
        if (r == FW_OK) {
            ack(c, cmd);
        }
        return r;
    }
    }
}

void boot_frame(boot_ctx *c, const hal_can_frame *f, uint32_t now_us)
{
    if (f->flags & HAL_CAN_FLAG_EXT || f->id > 0x7FFu) {
        return;
    }
    uint32_t node = f->id >> 5;
    uint8_t cmd = (uint8_t)(f->id & 0x1Fu);
    if ((node != c->node && node != 0) || cmd >= CMD_HEARTBEAT) {
        return; /* not for this node, or another node's output */
    }
    uint8_t want = length_of(cmd);
    fw_status r;
    if (want == 0) {
        r = APP_COMMANDS >> cmd & 1u ? FW_WRONG_STATE : FW_UNKNOWN_COMMAND;
    } else if (f->flags & HAL_CAN_FLAG_RTR || f->len != want) {
        r = FW_BAD_LENGTH;
    } else {
        r = command(c, cmd, node == 0, f->data, now_us);
    }
    if (r != FW_OK) {
        reject(c, cmd, r);
    }
}

void boot_init(boot_ctx *c, const boot_board *b, uint32_t node, uint32_t now_us)
{
    *c = (boot_ctx){.b = b, .node = node, .t_start = now_us, .t_heartbeat = now_us, .run_slot = -1};
    sink_ctx = c;
    transfer_reset();
    transfer_register(TRANSFER_TARGET_IMAGE, &image_sink);
    uint32_t req = HAL_BOOT_RUN, started = BOOT_SHARED_NONE;
    volatile boot_shared *sh = b->shared;
    bool stay = boot_shared_get(sh, &req, &started) && req == HAL_BOOT_STAY;
    boot_shared_put(sh, HAL_BOOT_RUN, BOOT_SHARED_NONE); /* a request is acted on once */
    decide(c, stay);
    c->staying = stay || c->run_slot < 0;
}

boot_next boot_poll(boot_ctx *c, uint32_t now_us)
{
    if (deadline_reached(now_us, c->t_heartbeat)) {
        heartbeat(c);
        c->t_heartbeat += BOOT_HEARTBEAT_MS * 1000u;
        if (deadline_reached(now_us, c->t_heartbeat)) { /* late by more than a period: no burst */
            c->t_heartbeat = now_us + BOOT_HEARTBEAT_MS * 1000u;
        }
    }
    if (transfer_poll()) {
        xfer_ack(c);
    }
    if (c->action_due && deadline_reached(now_us, c->t_action)) {
        c->action_due = false;
        return c->action;
    }
    if (!c->staying && !transfer_receiving() && deadline_reached(now_us, c->t_start + BOOT_WINDOW_MS * 1000u)) {
        decide(c, false); /* again: a transfer in the window may have changed a slot */
        if (c->run_slot >= 0) {
            return BOOT_NEXT_RUN;
        }
        c->staying = true;
    }
    return BOOT_NEXT_NONE;
}

bool boot_prepare_run(boot_ctx *c)
{
    int s = c->run_slot;
    if (s < 0) {
        return false;
    }
    if (c->info[s].state == HAL_IMAGE_PENDING &&
        program_word(c->b, (unsigned)s, HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL) != 0) {
        c->staying = true;
        return false;
    }
    inspect(c);
    hal_image_state st = c->info[s].state;
    if (st != HAL_IMAGE_ON_TRIAL && st != HAL_IMAGE_CONFIRMED) {
        c->staying = true;
        return false;
    }
    boot_shared_put(c->b->shared, BOOT_SHARED_JUMP, (uint32_t)s);
    return true;
}

int boot_early(const boot_board *b, uint32_t *vtor, uint32_t *sp, uint32_t *pc)
{
    uint32_t req, s;
    volatile boot_shared *sh = b->shared;
    if (!boot_shared_get(sh, &req, &s) || req != BOOT_SHARED_JUMP || s >= HAL_IMAGE_SLOTS) {
        return -1;
    }
    /* consumed before the jump: the next reset (the watchdog's, for an
     * image on trial) decides afresh and rejects it */
    boot_shared_put(sh, HAL_BOOT_RUN, s);
    hal_image_slot_info i;
    boot_image_inspect(b->slot_mem[s], b->slot_size[s], s, b->board_id, b->slot_addr[s], &i);
    if (i.state != HAL_IMAGE_ON_TRIAL && i.state != HAL_IMAGE_CONFIRMED) {
        return -1;
    }
    const uint8_t *v = b->slot_mem[s] + HAL_IMAGE_HEADER_BYTES;
    uint32_t stack = le_get32(v), entry = le_get32(v + 4);
    uint32_t lo = b->slot_addr[s] + HAL_IMAGE_HEADER_BYTES, hi = b->slot_addr[s] + i.header.length;
    /* a Thumb entry inside the image, an aligned stack inside RAM */
    if (!(entry & 1u) || entry - 1u < lo || entry - 1u >= hi || stack % 8u || stack <= b->ram_start ||
        stack > b->ram_end) {
        return -1;
    }
    *vtor = lo;
    *sp = stack;
    *pc = entry;
    return (int)s;
}

void boot_main(const boot_board *b, uint32_t node)
{
    static boot_ctx ctx;
    boot_init(&ctx, b, node, hal_time_us());
    for (;;) {
        b->kick();
        hal_can_frame f;
        for (int n = 0; n < BOOT_MAX_FRAMES_PER_POLL && hal_can_receive(&f); n++) {
            boot_frame(&ctx, &f, hal_time_us());
        }
        boot_next next = boot_poll(&ctx, hal_time_us());
        if (next == BOOT_NEXT_RESET) {
            b->reset();
            return;
        }
        if (next == BOOT_NEXT_RUN && boot_prepare_run(&ctx)) {
            if (!b->quiesce) {
                b->reset(); /* boot_early starts it from reset state */
                return;
            }
            b->quiesce();
            uint32_t vtor, sp, pc;
            if (boot_early(b, &vtor, &sp, &pc) >= 0) {
                b->start(vtor, sp, pc);
                return;
            }
            b->reset(); /* the check failed: decide again from reset */
            return;
        }
        if (b->idle && !ctx.staying && !transfer_receiving()) {
            b->idle(); /* the window only: see boot_board.idle */
        }
    }
}
