/* fuzz_boot.c - libFuzzer target for the bootloader's frame handler
 * (firmware/boot/core/boot_core.c) with its image sink (update_writer.c through
 * firmware/proto/transfer.c), on a fake board: two 4 KiB RAM slots with flash
 * semantics (erase = 0xFF, programming only clears bits), a fake clock,
 * hal_can_send collecting what it answers.
 *
 * The board's key is test key A (tests/boot/image_build.h: RFC 8032's
 * TEST 1 key, signed by OpenSSL), its minimum security counter a fake
 * record (RAM with flash semantics, empty at the start).
 *
 * Input: byte 0 picks the slots' start (bits 0-1 slot A, 2-3 slot B: empty,
 * a confirmed image, a pending one, noise; bit 4: slot A read-only; bit 5:
 * a stay request in the shared block; bit 6: slot B's image signed by
 * another key; bit 7: slot A's image with security counter 2, B's 1), then
 * 12-byte records:
 *   byte 0 bits 0-1: 0 a frame (boot_frame); 1 the clock on by bytes 1-3
 *     (us); 2 boot_poll (and, when it says RUN, boot_prepare_run: once that
 *     returns true the input ends there, as the real loop jumps to the
 *     image or resets: feeding frames to a bootloader that has handed over
 *     found false failures);
 *   frames: byte 0 bits 2-3 RTR/EXT, bytes 1-2 the id, byte 3 the length
 *     (0..15), bytes 4-11 the data.
 * Besides ASan/UBSan and the time limit, for every frame:
 *   - what it sends is from node 1 with one of the bootloader's messages at
 *     its length (Heartbeat 5, CommandReject 2, CommandAck 1, TransferAck
 *     8, DeviceInfo 8);
 *   - a frame not for it (another node, the feeder -> host range,
 *     extended) gets no answer and changes nothing;
 *   - a command for it gets one answer (a reject, an ack, a DeviceInfo, a
 *     TransferAck; TransferData at most one; HeartbeatRequest its
 *     Heartbeat or nothing);
 *   - a rejected command changes neither slot nor the transfer's state;
 * and always: the slot holding the known-good image at the start (the
 * newer confirmed one) keeps its bytes but its reject word, a slot is
 * only written while it is the transfer's target (or a state word by the
 * boot decision), the minimum counter never falls, and a slot the
 * bootloader hands over to (boot_prepare_run true) is ON_TRIAL or
 * CONFIRMED, signed by the board's key and at or above the minimum.
 * Run by tests/protocol/fuzz-boot.sh (make test: short; make fuzz). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/boot/core/boot_core.h"
#include "firmware/boot/common/boot_shared.h"
#include "firmware/proto/transfer.h"
#include "hal/hal_time.h"
#include "tests/boot/image_build.h"

#define CHECK(c)     \
    do {             \
        if (!(c)) {  \
            abort(); \
        }            \
    } while (0)

enum { RECORD = 12, MAX_RECORDS = 200, SLOT = 4096, NODE = 1 };
static const uint32_t ADDR[2] = {0x20020000u, 0x20004000u}; /* the QEMU board's slots */

static uint8_t mem[2][SLOT];
static uint32_t counter_words[64];
static uint32_t now;
static boot_shared shared;
static int writes[2]; /* programs and erases per slot since the last check */
static hal_can_frame sent[64];
static int n_sent;

uint32_t hal_time_us(void)
{
    return now;
}

bool hal_can_send(const hal_can_frame *f)
{
    if (n_sent < 64) {
        sent[n_sent++] = *f;
    }
    return true;
}

bool hal_can_receive(hal_can_frame *f)
{
    (void)f;
    return false;
}

static bool writable[2];

static int f_erase(void *ctx, unsigned slot)
{
    (void)ctx;
    CHECK(slot < 2);
    if (!writable[slot]) {
        return -1;
    }
    writes[slot]++;
    memset(mem[slot], 0xFF, SLOT);
    return 0;
}

static int f_program(void *ctx, unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    (void)ctx;
    CHECK(slot < 2 && off % 4 == 0 && len % 4 == 0 && off <= SLOT && len <= SLOT - off);
    if (!writable[slot]) {
        return -1;
    }
    writes[slot]++;
    const uint8_t *d = data;
    for (uint32_t i = 0; i < len; i++) {
        mem[slot][off + i] &= d[i];
    }
    for (uint32_t i = 0; i < len; i++) {
        if (mem[slot][off + i] != d[i]) {
            return -1; /* not erased where d has ones */
        }
    }
    return 0;
}

static int f_read(void *ctx, unsigned slot, uint32_t off, void *data, uint32_t len)
{
    (void)ctx;
    CHECK(slot < 2 && off <= SLOT && len <= SLOT - off);
    memcpy(data, mem[slot] + off, len);
    return 0;
}

/* header_ok: boot_core.c sets its own (the board's header rules) */
static const upd_flash FLASH = {0, f_erase, f_program, f_read, 0};

static int c_read(void *ctx, uint32_t off, uint32_t *w)
{
    (void)ctx;
    CHECK(off % 4 == 0 && off < sizeof counter_words);
    *w = counter_words[off / 4];
    return 0;
}

static int c_program(void *ctx, uint32_t off, uint32_t w)
{
    (void)ctx;
    CHECK(off % 4 == 0 && off < sizeof counter_words);
    counter_words[off / 4] &= w;
    return counter_words[off / 4] == w ? 0 : -1;
}

static const sec_counter_flash COUNTER = {0, sizeof counter_words, c_read, c_program};

static void nothing(void)
{
}

static void start(uint32_t vtor, uint32_t sp, uint32_t pc)
{
    (void)vtor, (void)sp, (void)pc;
}

/* A slot's start: deterministic in (slot, kind, counter, key), so built
 * (and signed, which is slow) once and then copied. */
static void put_slot(unsigned s, unsigned kind, uint32_t commit, uint32_t seed, uint32_t counter, unsigned key)
{
    static uint8_t cache[2][4][3][2][SLOT];
    static bool cached[2][4][3][2];
    uint8_t *c = cache[s][kind & 3u][counter % 3u][key & 1u];
    if (!cached[s][kind & 3u][counter % 3u][key & 1u]) {
        memset(c, 0xFF, SLOT);
        tb_rng_state = seed | 1u;
        if (kind == 3) {
            for (unsigned i = 0; i < SLOT; i++) {
                c[i] = (uint8_t)tb_rand();
            }
        } else if (kind != 0) {
            tb_build_signed(c, 1024 + 4 * (seed % 200), HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2, s, ADDR[s], "1.0", counter,
                            key);
            tb_commit(c, commit);
            if (kind == 1) {
                tb_put32(c + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
                tb_put32(c + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
            }
        }
        cached[s][kind & 3u][counter % 3u][key & 1u] = true;
    }
    memcpy(mem[s], c, SLOT);
}

static uint8_t len_of(uint8_t cmd)
{
    switch (cmd) {
    case 0x10:
        return 5;
    case 0x11:
        return 2;
    case 0x12:
        return 1;
    case 0x18:
    case 0x19:
        return 8;
    default:
        return 0;
    }
}

static boot_ctx C;
static boot_board B;
static uint8_t before[2][SLOT];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) {
        return 0;
    }
    uint8_t cfg = data[0];
    put_slot(0, cfg & 3u, 1, 11, cfg & 0x80 ? 2 : 0, TB_KEY_A);
    put_slot(1, cfg >> 2 & 3u, 2, 23, cfg & 0x80 ? 1 : 0, cfg & 0x40 ? TB_KEY_B : TB_KEY_A);
    memset(counter_words, 0xFF, sizeof counter_words);
    writable[0] = !(cfg & 0x10);
    writable[1] = true;
    memset(&shared, 0, sizeof shared);
    if (cfg & 0x20) {
        boot_shared_put(&shared, HAL_BOOT_STAY, BOOT_SHARED_NONE);
    }
    now = 1000;
    B = (boot_board){.board_id = HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2,
                     .board_name = "fuzz-board-name",
                     .version = "9.9.9-fuzz",
                     .slot_addr = {ADDR[0], ADDR[1]},
                     .slot_size = {SLOT, SLOT},
                     .writable = {writable[0], writable[1]},
                     .slot_mem = {mem[0], mem[1]},
                     .ram_start = 0x20000000u,
                     .ram_end = 0x20004000u,
                     .flash = &FLASH,
                     .pub = tb_pub(TB_KEY_A),
                     .counter = &COUNTER,
                     .kick = nothing,
                     .watchdog_start = nothing,
                     .idle = nothing,
                     .reset = nothing,
                     .start = start,
                     .shared = &shared};
    boot_init(&C, &B, NODE, now);
    /* the known-good slot: the newer confirmed one at the start */
    int good = -1;
    for (int s = 0; s < 2; s++) {
        if (C.info[s].state == HAL_IMAGE_CONFIRMED && (good < 0 || C.info[s].commit > C.info[good].commit)) {
            good = s;
        }
    }
    uint8_t good_mem[SLOT];
    if (good >= 0) {
        memcpy(good_mem, mem[good], SLOT);
    }

    uint32_t min_seen = sec_counter_get(&COUNTER);
    size_t n = (size - 1) / RECORD;
    if (n > MAX_RECORDS) {
        n = MAX_RECORDS;
    }
    for (size_t r = 0; r < n; r++) {
        const uint8_t *rec = data + 1 + r * RECORD;
        n_sent = 0;
        writes[0] = writes[1] = 0;
        uint8_t op = rec[0] & 3u;
        if (op == 1) {
            now += (uint32_t)rec[1] | (uint32_t)rec[2] << 8 | (uint32_t)rec[3] << 16;
        } else if (op == 2 || op == 3) {
            if (boot_poll(&C, now) == BOOT_NEXT_RUN && boot_prepare_run(&C)) {
                /* handed over: what it starts is signed and allowed */
                int s = C.run_slot;
                CHECK(s >= 0 && s < 2);
                hal_image_state st = C.info[s].state;
                CHECK(st == HAL_IMAGE_ON_TRIAL || st == HAL_IMAGE_CONFIRMED);
                CHECK(image_signature_ok_mem(mem[s], C.info[s].header.length, tb_pub(TB_KEY_A)));
                CHECK(C.info[s].header.security_counter >= sec_counter_get(&COUNTER));
                break; /* the real loop jumps or resets here */
            }
        } else {
            hal_can_frame f = {
                .id = ((uint32_t)rec[1] | (uint32_t)rec[2] << 8) & (rec[0] & 8u ? 0x1FFFFFFFu : 0x7FFu),
                .len = rec[3] & 15u,
                .flags = (uint8_t)((rec[0] & 4u ? HAL_CAN_FLAG_RTR : 0u) | (rec[0] & 8u ? HAL_CAN_FLAG_EXT : 0u))};
            memcpy(f.data, rec + 4, 8);
            memcpy(before, mem, sizeof mem);
            transfer_status x0, x1;
            transfer_get(&x0);
            bool was_target_open = C.writer.open;
            int target = C.writer.slot;
            boot_frame(&C, &f, now);
            transfer_get(&x1);
            uint32_t node = f.id >> 5;
            uint8_t cmd = f.id & 0x1Fu;
            bool ours = !(f.flags & HAL_CAN_FLAG_EXT) && f.id <= 0x7FFu && (node == NODE || node == 0) && cmd < 0x10;
            for (int i = 0; i < n_sent; i++) {
                CHECK(sent[i].id >> 5 == NODE && !(sent[i].flags & HAL_CAN_FLAG_EXT));
                uint8_t c = sent[i].id & 0x1Fu;
                CHECK(len_of(c) != 0 && sent[i].len == len_of(c));
            }
            if (!ours) {
                CHECK(n_sent == 0 && memcmp(before, mem, sizeof mem) == 0);
                CHECK(memcmp(&x0, &x1, sizeof x0) == 0);
            } else {
                bool hb_req = cmd == 0x03 && f.len == 1 && !(f.flags & HAL_CAN_FLAG_RTR) && !(f.data[0] & 0xFCu);
                if (cmd == 0x0A || (hb_req && !(f.data[0] & 1u))) {
                    CHECK(n_sent <= 1);
                } else {
                    CHECK(n_sent == 1);
                }
                if (n_sent == 1 && (sent[0].id & 0x1Fu) == 0x11) {
                    CHECK(sent[0].data[0] == cmd);
                    CHECK(memcmp(before, mem, sizeof mem) == 0);
                    CHECK(memcmp(&x0, &x1, sizeof x0) == 0);
                }
            }
            /* writes only into the transfer's target (the state words by
             * the decision come through BootCommand Boot: the reject) */
            for (int s = 0; s < 2; s++) {
                if (writes[s] && !(cmd == 0x0E)) {
                    CHECK((C.writer.open || was_target_open) && (target == s || C.writer.slot == s));
                }
            }
        }
        uint32_t min_now = sec_counter_get(&COUNTER);
        CHECK(min_now >= min_seen); /* the minimum never falls */
        min_seen = min_now;
        if (good >= 0) {
            /* everything but the reject word as it was */
            CHECK(memcmp(mem[good], good_mem, HAL_IMAGE_OFF_REJECT) == 0);
            CHECK(memcmp(mem[good] + HAL_IMAGE_OFF_REJECT + 4, good_mem + HAL_IMAGE_OFF_REJECT + 4,
                         SLOT - HAL_IMAGE_OFF_REJECT - 4) == 0);
        }
    }
    return 0;
}
