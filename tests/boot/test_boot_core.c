/* test_boot_core.c - the bootloader's portable core
 * (firmware/boot/core/boot_core.c) on a fake board: two RAM slots with
 * flash semantics, the security counter's record, a fake clock and no bus.
 * Images are signed by OpenSSL with test key A, the board's key
 * (image_build.h). Shows, each with the fix it needs:
 *   - a committed image that is not signed by the board's key (CRC-only,
 *     another key's, a signed byte changed) is never started: the check
 *     before the start rejects it and the other image runs (without the
 *     check the CRC-only image ran);
 *   - the watchdog is started before an image is, on the direct start
 *     (QEMU's) and after the JUMP reset (the real board's) (without it the
 *     hook was never called);
 *   - the minimum security counter rises to a confirmed image's counter at
 *     boot, and an image below it is not started (without it the pending
 *     lower one ran). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/base/bytes.h"
#include "firmware/boot/common/boot_shared.h"
#include "firmware/boot/common/image_sig.h"
#include "firmware/boot/core/boot_core.h"
#include "firmware/proto/protocol.h"
#include "hal/hal_time.h"
#include "tests/boot/image_build.h"

enum { SLOT = 4096, BOARD = HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2, COUNTER_BYTES = 256 };
static const uint32_t ADDR[2] = {0x20020000u, 0x20004000u};
#define RAM_START 0x20000000u
#define RAM_END   0x20004000u

static uint8_t mem[2][SLOT];
static uint32_t counter_words[COUNTER_BYTES / 4];
static boot_shared shared;
static uint32_t now;
static int watchdog_starts, starts, resets, quiesces;
static bool watchdog_before_start;
static uint32_t started_pc;

uint32_t hal_time_us(void)
{
    now += 50; /* every look at the clock costs time: the window passes */
    return now;
}

static hal_can_frame last_tx; /* the bootloader's last frame */
static int tx_count;

bool hal_can_send(const hal_can_frame *f)
{
    last_tx = *f;
    tx_count++;
    return true;
}

bool hal_can_receive(hal_can_frame *f)
{
    (void)f;
    return false;
}

static int f_erase(void *ctx, unsigned slot)
{
    (void)ctx;
    memset(mem[slot], 0xFF, SLOT);
    return 0;
}

static int f_program(void *ctx, unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    (void)ctx;
    const uint8_t *d = data;
    for (uint32_t i = 0; i < len; i++) {
        mem[slot][off + i] &= d[i];
    }
    return memcmp(mem[slot] + off, d, len) == 0 ? 0 : -1;
}

static int f_read(void *ctx, unsigned slot, uint32_t off, void *data, uint32_t len)
{
    (void)ctx;
    memcpy(data, mem[slot] + off, len);
    return 0;
}

static const upd_flash FLASH = {0, f_erase, f_program, f_read, 0};

static int c_read(void *ctx, uint32_t off, uint32_t *w)
{
    (void)ctx;
    *w = counter_words[off / 4];
    return 0;
}

static int c_program(void *ctx, uint32_t off, uint32_t w)
{
    (void)ctx;
    counter_words[off / 4] &= w;
    return counter_words[off / 4] == w ? 0 : -1;
}

static const sec_counter_flash COUNTER = {0, COUNTER_BYTES, c_read, c_program};

static void nothing(void)
{
}

static void watchdog_start(void)
{
    watchdog_starts++;
}

static void quiesce(void)
{
    quiesces++;
}

static void do_reset(void)
{
    resets++;
}

static void start(uint32_t vtor, uint32_t sp, uint32_t pc)
{
    (void)vtor, (void)sp;
    starts++;
    started_pc = pc;
    watchdog_before_start = watchdog_starts > 0;
}

static boot_board B;

static void board(bool direct)
{
    B = (boot_board){.board_id = BOARD,
                     .board_name = "test",
                     .version = "9.9.9",
                     .slot_addr = {ADDR[0], ADDR[1]},
                     .slot_size = {SLOT, SLOT},
                     .writable = {true, true},
                     .slot_mem = {mem[0], mem[1]},
                     .ram_start = RAM_START,
                     .ram_end = RAM_END,
                     .flash = &FLASH,
                     .pub = tb_pub(TB_KEY_A),
                     .counter = &COUNTER,
                     .kick = nothing,
                     .watchdog_start = watchdog_start,
                     .idle = NULL,
                     .reset = do_reset,
                     .quiesce = direct ? quiesce : NULL,
                     .start = start,
                     .shared = &shared};
    watchdog_starts = starts = resets = quiesces = 0;
    watchdog_before_start = false;
}

/* A signed image for slot s with a vector table the start accepts (its
 * stack in RAM, a Thumb entry inside it), committed; confirmed if asked. */
static void put_image(unsigned s, uint32_t commit, uint32_t counter, unsigned key, bool confirmed)
{
    memset(mem[s], 0xFF, SLOT);
    const uint32_t len = 2048;
    tb_build_signed(mem[s], len, BOARD, s, ADDR[s], "5.0.0", counter, key);
    tb_put32(mem[s] + HAL_IMAGE_HEADER_BYTES, RAM_END);                                      /* SP */
    tb_put32(mem[s] + HAL_IMAGE_HEADER_BYTES + 4, ADDR[s] + HAL_IMAGE_HEADER_BYTES + 0x101); /* reset vector */
    tb_put32(mem[s] + 32, crc32_update(0, mem[s] + HAL_IMAGE_HEADER_BYTES, len - HAL_IMAGE_HEADER_BYTES));
    tb_sign(mem[s], key);
    tb_commit(mem[s], commit);
    if (confirmed) {
        tb_put32(mem[s] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
        tb_put32(mem[s] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
    }
}

static void fresh(void)
{
    memset(mem, 0xFF, sizeof mem);
    memset(counter_words, 0xFF, sizeof counter_words);
    memset(&shared, 0, sizeof shared);
    now = 1000;
}

static boot_ctx C;

/* boot_init, then polls past the window: the slot prepare_run starts
 * (its JUMP request), or -1 (staying). */
static int boot_once(void)
{
    boot_init(&C, &B, 1, hal_time_us());
    for (int i = 0; i < 100000; i++) {
        boot_next n = boot_poll(&C, hal_time_us());
        if (n == BOOT_NEXT_RUN) {
            if (!boot_prepare_run(&C)) {
                return -1;
            }
            uint32_t req = 0, s = 0;
            assert_true(boot_shared_get(&shared, &req, &s));
            assert_int_equal(req, BOOT_SHARED_JUMP);
            return (int)s;
        }
        if (C.staying) {
            return -1;
        }
    }
    fail_msg("the window never passed");
    return -2;
}

static uint32_t word(unsigned s, uint32_t off)
{
    return le_get32(mem[s] + off);
}

/* A confirmed A, and in B a newer committed image that is not signed by
 * the board's key: B is rejected (its reject word), A runs. */
static void test_unsigned_pending_refused(void **st)
{
    (void)st;
    for (int kind = 0; kind < 4; kind++) {
        fresh();
        board(false);
        put_image(0, 1, 0, TB_KEY_A, true);
        put_image(1, 2, 0, kind == 1 ? TB_KEY_B : TB_KEY_A, false);
        if (kind == 0) {
            /* CRC-only: every CRC right, the signature zeroed */
            memset(mem[1] + HAL_IMAGE_OFF_SIGNATURE, 0, HAL_IMAGE_SIGNATURE_BYTES);
        } else if (kind == 1) {
            /* another key's, its key id forged to the board's */
            image_key_id(tb_pub(TB_KEY_A), mem[1] + BOOT_OFF_KEY_ID);
            tb_reseal(mem[1]);
        } else if (kind == 2) {
            mem[1][200] ^= 0x01; /* a signed byte outside the CRCs' cover */
        } else {
            /* the control: signed, so B runs on trial */
        }
        int run = boot_once();
        if (kind == 3) {
            assert_int_equal(run, 1);
            assert_int_equal(word(1, HAL_IMAGE_OFF_TRIAL), HAL_IMAGE_TRIAL);
            assert_int_equal(word(1, HAL_IMAGE_OFF_REJECT), HAL_IMAGE_ERASED);
            continue;
        }
        if (run != 0) {
            fail_msg("kind %d: slot %d started (B is not signed by the board's key)", kind, run);
        }
        assert_int_equal(word(1, HAL_IMAGE_OFF_REJECT), HAL_IMAGE_REJECT);
        assert_int_equal(word(1, HAL_IMAGE_OFF_TRIAL), HAL_IMAGE_ERASED); /* never tried */
        assert_int_equal(C.info[1].state, HAL_IMAGE_REJECTED);
    }
}

/* Neither slot signed by the board's key (a board whose key block was
 * replaced, say): nothing starts, the bootloader stays. */
static void test_nothing_signed_stays(void **st)
{
    (void)st;
    fresh();
    board(false);
    put_image(0, 1, 0, TB_KEY_B, true);
    put_image(1, 2, 0, TB_KEY_B, false);
    assert_int_equal(boot_once(), -1);
    assert_true(C.staying);
    /* no key at all (an erased key block): the same */
    fresh();
    board(false);
    B.pub = NULL;
    put_image(0, 1, 0, TB_KEY_A, true);
    assert_int_equal(boot_once(), -1);
}

/* The watchdog runs before the first instruction of an image: on the
 * direct start (QEMU: quiesce, boot_early, start) and on the start after
 * the JUMP reset (the real board: boot_early at reset). */
static void test_watchdog_before_start(void **st)
{
    (void)st;
    /* direct: boot_main runs the window, starts B on trial */
    fresh();
    board(true);
    put_image(0, 1, 0, TB_KEY_A, true);
    put_image(1, 2, 0, TB_KEY_A, false);
    boot_main(&B, 1);
    assert_int_equal(quiesces, 1);
    assert_int_equal(starts, 1);
    assert_int_equal(started_pc, ADDR[1] + HAL_IMAGE_HEADER_BYTES + 0x101);
    assert_int_equal(word(1, HAL_IMAGE_OFF_TRIAL), HAL_IMAGE_TRIAL);
    if (!watchdog_before_start) {
        fail_msg("slot B started on trial with no watchdog running");
    }
    /* through a reset: boot_main asks for it, boot_early starts the image */
    board(false);
    boot_shared_put(&shared, HAL_BOOT_RUN, BOOT_SHARED_NONE);
    put_image(1, 2, 0, TB_KEY_A, false);
    boot_main(&B, 1);
    assert_int_equal(resets, 1);
    assert_int_equal(starts, 0);
    assert_int_equal(watchdog_starts, 0);
    uint32_t vtor, sp, pc;
    assert_int_equal(boot_early(&B, &vtor, &sp, &pc), 1);
    assert_int_equal(watchdog_starts, 1);
    assert_int_equal(pc, ADDR[1] + HAL_IMAGE_HEADER_BYTES + 0x101);
    /* no request (a cold reset): nothing starts, no watchdog */
    board(false);
    assert_int_equal(boot_early(&B, &vtor, &sp, &pc), -1);
    assert_int_equal(watchdog_starts, 0);
}

/* A confirmed image with counter 3 and an empty record (its raise cut
 * off): the bootloader raises the minimum to 3; a newer pending image
 * with counter 2 is then below it and never started. */
static void test_counter_raised_at_boot(void **st)
{
    (void)st;
    fresh();
    board(false);
    put_image(0, 1, 3, TB_KEY_A, true);
    put_image(1, 2, 2, TB_KEY_A, false);
    int run = boot_once();
    assert_int_equal(sec_counter_get(&COUNTER), 3u);
    assert_int_equal(C.min_counter, 3u);
    if (run != 0) {
        fail_msg("slot %d started: B's counter 2 is below the confirmed A's 3", run);
    }
    assert_int_equal(C.info[1].state, HAL_IMAGE_REJECTED);
    /* an equal counter with a lower version is allowed (the policy) */
    put_image(1, 3, 3, TB_KEY_A, false);
    assert_int_equal(boot_once(), 1);
}

/* One frame to the bootloader; the answer it sent (exactly one). */
static proto_msg ask(unsigned node, unsigned cmd, uint8_t byte0)
{
    hal_can_frame f = {.id = proto_id(node, cmd), .len = 1, .data = {byte0}};
    tx_count = 0;
    boot_frame(&C, &f, hal_time_us());
    assert_int_equal(tx_count, 1);
    proto_msg m;
    assert_int_equal(proto_decode(&last_tx, &m), FW_OK);
    return m;
}

/* BootCommand broadcast: refused in the plain form (before, the
 * bootloader carried out a broadcast Reset, Stay or Boot: this failed),
 * carried out in the all-nodes form; the all-nodes form to one node
 * refused. DeviceInfo's key pages: the key block's id, the minimum. */
static void test_broadcast_and_key_pages(void **st)
{
    (void)st;
    fresh();
    board(false);
    put_image(0, 1, 2, TB_KEY_A, true);
    boot_init(&C, &B, 1, hal_time_us());
    for (uint8_t a = PROTO_BOOT_RESET; a <= PROTO_BOOT_BOOT; a++) {
        proto_msg m = ask(PROTO_NODE_BROADCAST, PROTO_BOOT_COMMAND, a);
        assert_int_equal(m.cmd, PROTO_COMMAND_REJECT);
        assert_int_equal(m.u.answer.reason, FW_BAD_VALUE);
        m = ask(1, PROTO_BOOT_COMMAND, (uint8_t)(PROTO_BOOT_ALL_NODES | a));
        assert_int_equal(m.cmd, PROTO_COMMAND_REJECT);
        assert_int_equal(m.u.answer.reason, FW_BAD_VALUE);
    }
    assert_false(C.staying);
    proto_msg m = ask(PROTO_NODE_BROADCAST, PROTO_BOOT_COMMAND, PROTO_BOOT_ALL_NODES | PROTO_BOOT_STAY);
    assert_int_equal(m.cmd, PROTO_COMMAND_ACK);
    assert_true(C.staying);
    /* the key and the counter, as the application reports them */
    (void)boot_poll(&C, hal_time_us()); /* the decision: the minimum raised to A's 2 */
    uint8_t id[HAL_IMAGE_KEY_ID_BYTES];
    image_key_id(B.pub, id);
    proto_msg k = ask(1, PROTO_INFO_REQUEST, PROTO_INFO_KEY);
    assert_int_equal(k.cmd, PROTO_DEVICE_INFO);
    assert_memory_equal(k.u.info.p.key.id, id, PROTO_INFO_KEY_BYTES);
    proto_msg s = ask(1, PROTO_INFO_REQUEST, PROTO_INFO_SECURITY);
    assert_int_equal(s.u.info.p.security.id_last, id[PROTO_INFO_KEY_BYTES]);
    assert_int_equal(s.u.info.p.security.min_counter, C.min_counter);
    assert_int_equal(s.u.info.p.security.flags, PROTO_SEC_KEY);
    proto_msg z = ask(1, PROTO_INFO_REQUEST, 0);
    assert_int_equal(z.u.info.p.identity.pages, BOOT_INFO_PAGES); /* the bootloader has no serial pages */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_broadcast_and_key_pages), cmocka_unit_test(test_unsigned_pending_refused),
        cmocka_unit_test(test_nothing_signed_stays),    cmocka_unit_test(test_watchdog_before_start),
        cmocka_unit_test(test_counter_raised_at_boot),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
