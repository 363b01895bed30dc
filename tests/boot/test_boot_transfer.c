/* test_boot_transfer.c - firmware/proto/transfer.c linked without the
 * application (as the bootloader links it): a fake clock for hal_time_us,
 * this test's may-write predicate (transfer_set_may_write), and the bootloader's image sink path
 * (update_writer on a fake flash with flash semantics). Shows: the receive
 * timeout counts from the return of a sink call (a 2 s erase is not the
 * host's silence), the may-write predicate is asked at Begin, before each
 * block and before the commit, and a whole image goes in and is PENDING. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/boot/common/update_writer.h"
#include "firmware/base/crc32.h"
#include "firmware/proto/transfer.h"
#include "hal/hal_time.h"
#include "tests/boot/image_build.h"

enum { SLOT_SIZE = 16384, BOARD = HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2 };
static const uint32_t ADDR[2] = {0x08020000u, 0x20008000u};

static uint32_t now_us;
static bool may_write = true;
static uint32_t erase_us = 2000000; /* what an erase costs on the clock */

uint32_t hal_time_us(void)
{
    return now_us;
}

static bool test_may_write(void)
{
    return may_write;
}

/* ---- a fake flash: erase = 0xFF, programming clears bits ---- */
static uint8_t mem[2][SLOT_SIZE];
static int erases;

static int f_erase(void *ctx, unsigned slot)
{
    (void)ctx;
    erases++;
    now_us += erase_us;
    memset(mem[slot], 0xFF, SLOT_SIZE);
    return 0;
}

static int f_program(void *ctx, unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    (void)ctx;
    const uint8_t *d = data;
    for (uint32_t i = 0; i < len; i++) {
        mem[slot][off + i] &= d[i];
    }
    now_us += 300u * len / 4u; /* slow words too */
    return 0;
}

static int f_read(void *ctx, unsigned slot, uint32_t off, void *data, uint32_t len)
{
    (void)ctx;
    memcpy(data, mem[slot] + off, len);
    return 0;
}

static int f_header_ok(void *ctx, unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    (void)ctx;
    return slot < 2 && boot_header_ok(bytes, BOARD, slot, ADDR[slot], SLOT_SIZE);
}

static const upd_flash FLASH = {0, f_erase, f_program, f_read, f_header_ok};
static upd_writer W;

/* the bootloader's kind of sink: into slot B, commit after A's */
static fw_status s_begin(uint32_t len, uint32_t crc)
{
    (void)crc;
    const upd_trust trust = {.pub = tb_pub(TB_KEY_A), .min_counter = 0};
    return upd_begin(&W, &FLASH, 1, SLOT_SIZE, 2, len, &trust);
}
static fw_status s_write(uint32_t off, const uint8_t *d, uint32_t len)
{
    return upd_write(&W, off, d, len);
}
static fw_status s_commit(void)
{
    return upd_commit(&W);
}
static void s_abort(void)
{
    upd_abort(&W);
}
static const transfer_sink sink = {s_begin, s_write, s_commit, s_abort};

static uint8_t img[8192];

/* Sends segments [from, to) as the host would, 1 ms apart. */
static void send(uint32_t len, uint32_t from, uint32_t to)
{
    for (uint32_t s = from; s < to; s++) {
        uint8_t d[6] = {0};
        for (uint32_t i = 0; i < 6 && 6 * s + i < len; i++) {
            d[i] = img[6 * s + i];
        }
        transfer_answer a;
        assert_int_equal(transfer_data(s, d, &a), FW_OK);
        now_us += 1000;
        assert_false(transfer_poll());
    }
}

static void setup(void)
{
    memset(mem, 0xFF, sizeof mem);
    tb_build_file(mem[0], 4096, BOARD, 0, ADDR[0], "1.0.0");
    tb_commit(mem[0], 1);
    tb_put32(mem[0] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
    tb_put32(mem[0] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
    transfer_reset();
    transfer_register(TRANSFER_TARGET_IMAGE, &sink);
    transfer_set_may_write(test_may_write);
    may_write = true;
    erases = 0;
}

static void test_image_through_transfer(void **st)
{
    (void)st;
    const uint32_t len = 6000;
    setup();
    tb_build_file(img, len, BOARD, 1, ADDR[1], "1.1.0");
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, len, crc32_update(0, img, len)), FW_OK);
    assert_int_equal(erases, 0); /* nothing erased at Begin */
    /* the first window: the header checked, then a 2 s erase inside the
     * write: not silence */
    send(len, 0, 12);
    assert_int_equal(erases, 1);
    assert_true(transfer_receiving());
    uint32_t segs = (len + 5) / 6;
    send(len, 12, segs);
    /* silent just under the timeout after the last block's write: still on */
    now_us += TRANSFER_TIMEOUT_MS * 1000u - 1001u; /* send() waited 1 ms already */
    assert_false(transfer_poll());
    assert_int_equal(transfer_end(), FW_OK);
    transfer_status ts;
    transfer_get(&ts);
    assert_int_equal(ts.state, TRANSFER_COMPLETE);
    hal_image_slot_info info[2];
    for (unsigned s = 0; s < 2; s++) {
        boot_image_inspect(mem[s], SLOT_SIZE, s, BOARD, ADDR[s], 0, &info[s]);
    }
    assert_int_equal(info[1].state, HAL_IMAGE_PENDING);
    assert_int_equal(info[1].commit, 2u);
    boot_plan p = boot_decide(info, false);
    assert_int_equal(p.run_slot, 1);
}

static void test_timeout_and_gate(void **st)
{
    (void)st;
    const uint32_t len = 6000;
    setup();
    tb_build_file(img, len, BOARD, 1, ADDR[1], "1.1.0");
    uint32_t crc = crc32_update(0, img, len);
    /* the gate at Begin */
    may_write = false;
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, len, crc), FW_WRONG_STATE);
    may_write = true;
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, len, crc), FW_OK);
    send(len, 0, 24);
    /* the timeout: TRANSFER_TIMEOUT_MS of silence after the last frame */
    now_us += TRANSFER_TIMEOUT_MS * 1000u - 1001u;
    assert_false(transfer_poll());
    now_us += 2000u;
    assert_true(transfer_poll());
    transfer_status ts;
    transfer_get(&ts);
    assert_int_equal(ts.error, TRANSFER_ERR_TIMEOUT);
    /* the gate before a block: ERROR(drive), nothing more written */
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, len, crc), FW_OK);
    send(len, 0, 12);
    may_write = false;
    for (uint32_t s = 12; s < 24; s++) {
        uint8_t d[6];
        memcpy(d, img + 6 * s, 6);
        transfer_answer a;
        assert_int_equal(transfer_data(s, d, &a), FW_OK);
    }
    transfer_get(&ts);
    assert_int_equal(ts.state, TRANSFER_ERROR);
    assert_int_equal(ts.error, TRANSFER_ERR_DRIVE);
    /* an erase five times the timeout inside the first block's write: the
     * transfer goes on (send() polls after every frame) */
    may_write = true;
    erase_us = 5000000;
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, len, crc), FW_OK);
    send(len, 0, 13);
    transfer_get(&ts);
    assert_int_equal(ts.state, TRANSFER_RECEIVING);
    erase_us = 2000000;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_image_through_transfer),
        cmocka_unit_test(test_timeout_and_gate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
