/* boot_core.c - see boot_core.h. */
#include "firmware/boot/core/boot_core.h"

#include "firmware/base/assert.h"
#include "firmware/base/bytes.h"
#include "firmware/base/deadline.h"

#include "hal/hal_time.h"
#include "firmware/boot/common/boot_shared.h"
#include "firmware/boot/common/image_sig.h"
#include "firmware/proto/protocol.h"
#include "firmware/proto/transfer.h"

/* The application's commands: WrongState here (the bootloader answers
 * HeartbeatRequest, InfoRequest, TransferControl, TransferData and
 * BootCommand; their numbers and fields are the codec's, protocol.h). */
enum {
    APP_COMMANDS = 1u << PROTO_ENABLE | 1u << PROTO_SET_DRIVE | 1u << PROTO_GET_PARAM | 1u << PROTO_SET_PARAM |
                   1u << PROTO_CONFIG_COMMAND | 1u << PROTO_DIAG_REQUEST | 1u << PROTO_SWEEP_START |
                   1u << PROTO_SET_SPEED | 1u << PROTO_SET_AMPLITUDE,
};

/* The one context the image sink works on (transfer.c's sinks take no
 * argument); set by boot_init. */
static boot_ctx *sink_ctx;

/* A frame of cmd with data d from this node; a full queue loses it (the
 * host asks again). */
static void send(const boot_ctx *c, unsigned cmd, const uint8_t *d)
{
    hal_can_frame f;
    proto_frame(&f, c->node, cmd, d);
    if (!hal_can_send(&f)) {
        return; /* lost: the host asks again */
    }
}

static void reject(boot_ctx *c, uint8_t cmd, fw_status r)
{
    uint8_t d[HAL_CAN_MAX_DLC] = {0};
    proto_answer a = {.command = cmd, .reason = (uint8_t)r};
    c->last_reject = (uint8_t)r;
    (void)proto_enc_command_reject(&a, d);
    send(c, PROTO_COMMAND_REJECT, d);
}

static void ack(const boot_ctx *c, uint8_t cmd)
{
    uint8_t d[HAL_CAN_MAX_DLC] = {0};
    proto_answer a = {.command = cmd};
    (void)proto_enc_command_ack(&a, d);
    send(c, PROTO_COMMAND_ACK, d);
}

static void heartbeat(boot_ctx *c)
{
    uint8_t d[HAL_CAN_MAX_DLC] = {0};
    proto_heartbeat h = {.state = PROTO_HB_STATE_BOOTLOADER, .last_reject = c->last_reject, .counter = c->hb_counter++};
    (void)proto_enc_heartbeat(&h, d);
    send(c, PROTO_HEARTBEAT, d);
}

static void inspect(boot_ctx *c)
{
    const boot_board *b = c->b;
    for (unsigned s = 0; s < HAL_IMAGE_SLOTS; s++) {
        boot_image_inspect(b->slot_mem[s], b->slot_size[s], s, b->board_id, b->slot_addr[s], c->min_counter,
                           &c->info[s]);
    }
}

static uint32_t stored_counter(const boot_board *b)
{
    return b->counter ? sec_counter_get(b->counter) : 0u;
}

/* The slots inspected; the minimum counter raised to a CONFIRMED slot's
 * above it (its confirmation's raise may have been lost), and the slots
 * inspected again with it (a slot below it is REJECTED). */
static void inspect_and_sync(boot_ctx *c)
{
    inspect(c);
    uint32_t floor = boot_counter_floor(c->info, c->min_counter);
    if (floor > c->min_counter && c->b->counter && sec_counter_raise(c->b->counter, floor) == 0) {
        c->min_counter = stored_counter(c->b);
        inspect(c);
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
    inspect_and_sync(c);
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
static int header_ok(void *ctx, unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    (void)ctx;
    const boot_board *b = sink_ctx->b;
    if (slot >= HAL_IMAGE_SLOTS) {
        return 0;
    }
    return boot_header_ok(bytes, b->board_id, slot, b->slot_addr[slot], b->slot_size[slot]);
}

static fw_status sink_begin(uint32_t len, uint32_t crc)
{
    (void)crc; /* transfer.c checks the total CRC; the writer the image's own */
    boot_ctx *c = sink_ctx;
    inspect_and_sync(c);
    c->wflash = *c->b->flash;
    c->wflash.header_ok = header_ok;
    const upd_trust trust = {.pub = c->b->pub, .min_counter = c->min_counter};
    int t = boot_update_target(c->info, -1, c->b->writable);
    if (t < 0) {
        return upd_begin(&c->writer, &c->wflash, -1, 0, 0, len, &trust);
    }
    uint32_t commit = boot_next_commit(&c->info[1 - t]);
    return upd_begin(&c->writer, &c->wflash, t, c->b->slot_size[t], commit, len, &trust);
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
    uint8_t d[HAL_CAN_MAX_DLC] = {0};
    proto_xfer_ack a = {.state = (uint8_t)s.state,
                        .target = s.target,
                        .next_segment = (uint16_t)s.next_segment,
                        .error = s.error,
                        .detail = s.detail,
                        .window = TRANSFER_WINDOW};
    (void)proto_enc_xfer_ack(&a, d);
    send(c, PROTO_TRANSFER_ACK, d);
}

static fw_status transfer_control(const boot_ctx *c, const uint8_t *d)
{
    proto_xfer_control x;
    fw_status r = proto_dec_xfer_control(d, &x);
    if (r != FW_OK) {
        return r;
    }
    if (x.op == PROTO_XFER_BEGIN) {
        if (x.target != TRANSFER_TARGET_IMAGE) {
            return FW_OUT_OF_RANGE; /* no sink for it here */
        }
        r = transfer_begin(x.target, x.length, x.crc32);
    } else if (x.op == PROTO_XFER_END) {
        r = transfer_end();
    } else if (x.op == PROTO_XFER_ABORT) {
        transfer_abort();
    } else if (x.op == PROTO_XFER_READ) {
        return FW_OUT_OF_RANGE; /* nothing here to read back */
    } else {
        transfer_query(); /* the codec admits no other op */
    }
    if (r == FW_OK) {
        xfer_ack(c);
    }
    return r;
}

static fw_status transfer_data_frame(const boot_ctx *c, const uint8_t *d)
{
    proto_xfer_data x;
    (void)proto_dec_xfer_data(d, &x);
    transfer_answer a;
    fw_status r = transfer_data(x.segment, x.data, &a);
    if (r == FW_OK && a == TRANSFER_ANSWER_ACK) {
        xfer_ack(c);
    }
    return r;
}

static void text(char *dst, const char *src, unsigned from)
{
    unsigned n = 0, i = 0;
    while (n < from && src[n] != '\0') {
        n++;
    }
    for (; i < PROTO_INFO_TEXT && src[n] != '\0'; i++, n++) {
        dst[i] = src[n];
    }
    for (; i < PROTO_INFO_TEXT; i++) {
        dst[i] = '\0';
    }
}

/* DeviceInfo KEY and SECURITY: the key block's key, as the application
 * reports it. */
static void key_page(const boot_ctx *c, proto_info *g)
{
    const boot_board *b = c->b;
    uint8_t id[HAL_IMAGE_KEY_ID_BYTES] = {0};
    if (b->pub) {
        image_key_id(b->pub, id);
    }
    for (unsigned k = 0; k < PROTO_INFO_KEY_BYTES; k++) {
        g->p.key.id[k] = id[k]; /* KEY */
    }
    if (g->page == PROTO_INFO_SECURITY) {
        g->p.security.id_last = id[PROTO_INFO_KEY_BYTES];
        g->p.security.min_counter = c->min_counter;
        g->p.security.flags = b->pub ? PROTO_SEC_KEY : 0u;
    }
}

static fw_status info(boot_ctx *c, const uint8_t *d)
{
    uint8_t page;
    fw_status r = proto_dec_info_request(d, &page);
    if (r != FW_OK) {
        return r;
    }
    if (page >= BOOT_INFO_PAGES || page == PROTO_INFO_SET || page == PROTO_INFO_SET_CRC) {
        return FW_OUT_OF_RANGE;
    }
    proto_info g = {.page = page};
    const boot_board *b = c->b;
    if (page == PROTO_INFO_IDENTITY) {
        g.p.identity.tick_hz = 0; /* no tick */
        g.p.identity.pages = BOOT_INFO_PAGES;
        g.p.identity.board_id = (uint8_t)b->board_id;
        g.p.identity.mode = PROTO_MODE_BOOTLOADER;
    } else if (page <= PROTO_INFO_VERSION_B) {
        text(g.p.text, b->version, (page - PROTO_INFO_VERSION_A) * PROTO_INFO_TEXT);
    } else if (page <= PROTO_INFO_BOARD_B) {
        text(g.p.text, b->board_name, (page - PROTO_INFO_BOARD_A) * PROTO_INFO_TEXT);
    } else if (page >= PROTO_INFO_KEY) {
        key_page(c, &g);
    } else if (page <= PROTO_INFO_SLOT_B) {
        unsigned s = page - PROTO_INFO_SLOT_A;
        const hal_image_slot_info *i = &c->info[s];
        int t = boot_update_target(c->info, -1, b->writable);
        g.p.slot.flags = (uint8_t)((unsigned)i->state | (b->writable[s] ? PROTO_SLOT_WRITABLE : 0u) |
                                   (t == (int)s ? PROTO_SLOT_TARGET : 0u));
        g.p.slot.body_crc = i->state == HAL_IMAGE_EMPTY ? 0u : i->header.body_crc;
        g.p.slot.commit = (uint16_t)i->commit;
    } else {
        unsigned s = (page - PROTO_INFO_SLOT_A_VER_A) / 2u, half = (page - PROTO_INFO_SLOT_A_VER_A) % 2u;
        const hal_image_slot_info *i = &c->info[s];
        for (unsigned k = 0; k < PROTO_INFO_TEXT; k++) {
            g.p.text[k] = i->state == HAL_IMAGE_EMPTY ? '\0' : (char)i->header.version[half * PROTO_INFO_TEXT + k];
        }
    }
    uint8_t out[HAL_CAN_MAX_DLC] = {0};
    if (proto_enc_info(&g, out) != 0) {
        return FW_BAD_VALUE; /* a field beyond its bits: nothing sent */
    }
    send(c, PROTO_DEVICE_INFO, out);
    return FW_OK;
}

/* BootCommand: to this node, or broadcast in the all-nodes form only
 * (proto_boot_action). */
static fw_status boot_command(boot_ctx *c, const uint8_t *d, bool broadcast, uint32_t now_us)
{
    uint8_t byte;
    fw_status r = proto_dec_boot_command(d, &byte);
    if (r != FW_OK) {
        return r;
    }
    int a = proto_boot_action(byte, broadcast);
    if (a <= 0 || a > PROTO_BOOT_BOOT) {
        return FW_BAD_VALUE;
    }
    if (a == PROTO_BOOT_ROLLBACK || transfer_receiving() || c->action_due) {
        return FW_WRONG_STATE;
    }
    if (a == PROTO_BOOT_STAY) {
        c->staying = true;
        return FW_OK;
    }
    if (a == PROTO_BOOT_BOOT) {
        decide(c, false);
        if (c->run_slot < 0) {
            return FW_NO_IMAGE;
        }
    }
    c->action = a == PROTO_BOOT_BOOT ? BOOT_NEXT_RUN : BOOT_NEXT_RESET;
    c->action_due = true;
    c->t_action = now_us + BOOT_ACTION_DELAY_US;
    return FW_OK;
}

/* One of the bootloader's commands. */
static bool carried(uint8_t cmd)
{
    return cmd == PROTO_HEARTBEAT_REQUEST || cmd == PROTO_INFO_REQUEST || cmd == PROTO_TRANSFER_CONTROL ||
           cmd == PROTO_TRANSFER_DATA || cmd == PROTO_BOOT_COMMAND;
}

/* A command for this node of the right length: its answer sent (an
 * acknowledgement, a DeviceInfo, a TransferAck, a Heartbeat), or the
 * reason to refuse it. */
static fw_status command(boot_ctx *c, uint8_t cmd, bool broadcast, const uint8_t *d, uint32_t now_us)
{
    switch (cmd) {
    case PROTO_HEARTBEAT_REQUEST: {
        proto_hb_request h;
        fw_status r = proto_dec_hb_request(d, &h);
        if (r == FW_OK && h.heartbeat) {
            heartbeat(c);
        }
        return r;
    }
    case PROTO_INFO_REQUEST:
        return info(c, d);
    case PROTO_TRANSFER_CONTROL:
    case PROTO_TRANSFER_DATA:
        if (broadcast) {
            return FW_BAD_VALUE; /* every node's answers would collide */
        }
        return cmd == PROTO_TRANSFER_CONTROL ? transfer_control(c, d) : transfer_data_frame(c, d);
    default: {
        fw_status r = boot_command(c, d, broadcast, now_us);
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
    uint32_t node = proto_id_node(f->id);
    uint8_t cmd = (uint8_t)proto_id_cmd(f->id);
    if ((node != c->node && node != PROTO_NODE_BROADCAST) || cmd >= PROTO_TO_FEEDER_LIMIT) {
        return; /* not for this node, or another node's output */
    }
    fw_status r;
    if (!carried(cmd)) {
        r = APP_COMMANDS >> cmd & 1u ? FW_WRONG_STATE : FW_UNKNOWN_COMMAND;
    } else if (f->flags & HAL_CAN_FLAG_RTR || f->len != (unsigned)proto_dlc(cmd)) {
        r = FW_BAD_LENGTH;
    } else {
        r = command(c, cmd, node == PROTO_NODE_BROADCAST, f->data, now_us);
    }
    if (r != FW_OK) {
        reject(c, cmd, r);
    }
}

void boot_init(boot_ctx *c, const boot_board *b, uint32_t node, uint32_t now_us)
{
    FW_ASSERT(c != 0 && b != 0 && b->flash != 0 && b->kick && b->reset && b->start && b->shared != 0 &&
              node >= PROTO_NODE_MIN && node <= PROTO_NODE_MAX);
    *c = (boot_ctx){.b = b,
                    .node = node,
                    .min_counter = stored_counter(b),
                    .t_start = now_us,
                    .t_heartbeat = now_us,
                    .run_slot = -1};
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
    /* a slot whose signature fails is rejected and the decision taken
     * again: at most once per slot (bounded) */
    for (int n = 0; n <= HAL_IMAGE_SLOTS; n++) {
        int s = c->run_slot;
        if (s < 0) {
            break;
        }
        const boot_board *b = c->b;
        b->kick(); /* the check takes tens of ms */
        if (image_signature_ok_mem(b->slot_mem[s], c->info[s].header.length, b->pub)) {
            if (c->info[s].state == HAL_IMAGE_PENDING &&
                program_word(b, (unsigned)s, HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL) != 0) {
                break;
            }
            inspect(c);
            hal_image_state st = c->info[s].state;
            if (st != HAL_IMAGE_ON_TRIAL && st != HAL_IMAGE_CONFIRMED) {
                break;
            }
            boot_shared_put(b->shared, BOOT_SHARED_JUMP, (uint32_t)s);
            return true;
        }
        /* not signed by this board's key (a CRC-only image, another key's,
         * or changed since it was written): never run it */
        if (!b->writable[s] || program_word(b, (unsigned)s, HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT) != 0) {
            break;
        }
        decide(c, false);
    }
    c->run_slot = -1;
    c->staying = true;
    return false;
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
    boot_image_inspect(b->slot_mem[s], b->slot_size[s], s, b->board_id, b->slot_addr[s], stored_counter(b), &i);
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
    if (b->watchdog_start) {
        b->watchdog_start(); /* before the image runs a single instruction */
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
        if (b->idle && (!ctx.staying || transfer_receiving())) {
            b->idle(); /* the window and a transfer: see boot_board.idle */
        }
    }
}
