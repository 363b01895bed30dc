/* test_update_writer.c - the update writer (firmware/boot/common/update_writer.c) on
 * a fake flash with real flash semantics (erase sets a slot to 0xFF,
 * programming only clears bits, word-aligned): the header checks before
 * anything is erased (board, slot, key id, security counter), the
 * commit's read-back and signature check (a CRC-only image, another key's,
 * refused before the commit words), and a power cut after every word of
 * an update (every word of a small image, a sample of a large one): the
 * other slot stays intact and is chosen, and the target is never runnable
 * unless it holds the whole new, signed image. Images signed by OpenSSL
 * with a test key (image_build.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/boot/common/update_writer.h"
#include "firmware/base/bytes.h"
#include "tests/boot/image_build.h"

enum { SLOT_SIZE = 128 * 1024, BOARD = HAL_IMAGE_BOARD_STM32F405_FEEDER };
static const uint32_t ADDR[2] = {0x08020000u, 0x08040000u};

/* ---- the fake flash ---- */
typedef struct {
    uint8_t mem[2][SLOT_SIZE];
    long steps;  /* operations done (an erase, a programmed word) */
    long cut_at; /* the operation the power is cut at (-1: never) */
    bool dead;   /* after the cut: nothing more happens */
    int erases, programs;
} fake_flash;

static fake_flash F;

/* One operation; false once the power is gone (the cut one not done). */
static bool step(void)
{
    if (F.dead) {
        return false;
    }
    if (F.steps++ == F.cut_at) {
        F.dead = true;
        return false;
    }
    return true;
}

static int f_erase(void *ctx, unsigned slot)
{
    (void)ctx;
    assert_true(slot < 2);
    F.erases++;
    if (F.dead) {
        return -1;
    }
    if (F.steps++ == F.cut_at) {
        /* cut during the erase: part of the sector erased, the rest as it
         * was (the order is not documented: either end first) */
        F.dead = true;
        if (F.cut_at % 2) {
            memset(F.mem[slot], 0xFF, SLOT_SIZE / 2);
        } else {
            memset(F.mem[slot] + SLOT_SIZE / 2, 0xFF, SLOT_SIZE / 2);
        }
        return -1;
    }
    memset(F.mem[slot], 0xFF, SLOT_SIZE);
    return 0;
}

static int f_program(void *ctx, unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    (void)ctx;
    assert_true(slot < 2);
    assert_int_equal(off % 4, 0);
    assert_int_equal(len % 4, 0);
    assert_true(off + len <= SLOT_SIZE);
    F.programs++;
    const uint8_t *d = data;
    for (uint32_t i = 0; i < len; i += 4) {
        if (!step()) {
            return -1;
        }
        for (int b = 0; b < 4; b++) {
            F.mem[slot][off + i + b] &= d[i + b]; /* only clears bits */
        }
    }
    return 0;
}

static int f_read(void *ctx, unsigned slot, uint32_t off, void *data, uint32_t len)
{
    (void)ctx;
    if (slot >= 2 || off + len > SLOT_SIZE) {
        return -1;
    }
    memcpy(data, F.mem[slot] + off, len);
    return 0;
}

/* the bootloader's header rules for this board and slot (boot_core.c's) */
static int f_header_ok(void *ctx, unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    (void)ctx;
    return slot < 2 && boot_header_ok(bytes, BOARD, slot, ADDR[slot], SLOT_SIZE);
}

static const upd_flash FLASH = {
    .ctx = 0, .erase = f_erase, .program = f_program, .read = f_read, .header_ok = f_header_ok};

/* the board's key (test key A) and minimum counter */
static upd_trust TRUST;

static void flash_reset(long cut_at)
{
    F.steps = 0;
    F.cut_at = cut_at;
    F.dead = false;
    F.erases = F.programs = 0;
}

/* ---- images ---- */
static uint8_t file[SLOT_SIZE];
static uint8_t saved_a[SLOT_SIZE];

static void put_slot_image(unsigned slot, uint32_t len, uint32_t commit, bool confirmed, bool rejected)
{
    tb_build_file(F.mem[slot], len, BOARD, slot, ADDR[slot], "old");
    memset(F.mem[slot] + len, 0xFF, SLOT_SIZE - len);
    tb_commit(F.mem[slot], commit);
    if (confirmed || rejected) {
        tb_put32(F.mem[slot] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
        tb_put32(F.mem[slot] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
    }
    if (rejected) {
        tb_put32(F.mem[slot] + HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT);
    }
}

static void inspect(hal_image_slot_info info[2])
{
    for (unsigned s = 0; s < 2; s++) {
        boot_image_inspect(F.mem[s], SLOT_SIZE, s, BOARD, ADDR[s], TRUST.min_counter, &info[s]);
    }
}

/* The transfer's calls: 72-byte blocks, then the commit. Stops at the
 * first refusal; returns it (FW_OK: committed). */
static fw_status run_update(const uint8_t *img, uint32_t len, unsigned slot, uint32_t commit)
{
    upd_writer w;
    fw_status r = upd_begin(&w, &FLASH, (int)slot, SLOT_SIZE, commit, len, &TRUST);
    for (uint32_t at = 0; r == FW_OK && at < len; at += 72) {
        r = upd_write(&w, at, img + at, len - at < 72 ? len - at : 72);
    }
    if (r == FW_OK) {
        r = upd_commit(&w);
    } else {
        upd_abort(&w);
    }
    return r;
}

/* A: confirmed (commit 5); B: old_b (0 empty, 1 an old rejected image). */
static void setup(int old_b)
{
    TRUST = (upd_trust){.pub = tb_pub(TB_KEY_A), .min_counter = 0};
    memset(F.mem, 0xFF, sizeof F.mem);
    put_slot_image(0, 40000, 5, true, false);
    if (old_b) {
        put_slot_image(1, 30000, 4, true, true);
    }
    memcpy(saved_a, F.mem[0], SLOT_SIZE);
}

/* After a cut at operation cut (or none): "reset" and check. */
static void check_after(uint32_t len, long cut, bool done)
{
    hal_image_slot_info info[2];
    inspect(info);
    if (memcmp(F.mem[0], saved_a, SLOT_SIZE) != 0) {
        fail_msg("cut at %ld: slot A changed", cut);
    }
    assert_int_equal(info[0].state, HAL_IMAGE_CONFIRMED);
    boot_plan p = boot_decide(info, false);
    bool whole = memcmp(F.mem[1], file, HAL_IMAGE_OFF_COMMIT) == 0 &&
                 memcmp(F.mem[1] + HAL_IMAGE_HEADER_BYTES, file + HAL_IMAGE_HEADER_BYTES,
                        len - HAL_IMAGE_HEADER_BYTES) == 0;
    if (info[1].state == HAL_IMAGE_PENDING) {
        if (!whole || !image_signature_ok_mem(F.mem[1], len, TRUST.pub)) {
            fail_msg("cut at %ld: B runnable with other bytes", cut);
        }
        assert_int_equal(info[1].commit, 6u);
        assert_int_equal(p.run_slot, 1);
    } else {
        if (done) {
            fail_msg("no cut, committed: B state %d", info[1].state);
        }
        assert_true(info[1].state != HAL_IMAGE_CONFIRMED && info[1].state != HAL_IMAGE_ON_TRIAL);
        if (p.run_slot != 0) {
            fail_msg("cut at %ld: run %d (B state %d)", cut, p.run_slot, info[1].state);
        }
    }
}

static void cut_sweep(uint32_t len, bool every, int samples)
{
    tb_build_file(file, len, BOARD, 1, ADDR[1], "2.0.0");
    long total = 1 + len / 4 + 2; /* the erase, the words, the two commit words */
    /* no cut: the update goes in */
    for (int old_b = 0; old_b < 2; old_b++) {
        setup(old_b);
        flash_reset(-1);
        assert_int_equal(run_update(file, len, 1, 6), FW_OK);
        assert_int_equal(F.steps, total);
        check_after(len, -1, true);
    }
    int cuts = 0;
    for (long n = 0; n < (every ? total : samples); n++) {
        long cut = every ? n : (n < 20 ? n : n < 40 ? total - (n - 19) : (long)(tb_rand() % (uint32_t)total));
        int old_b = (int)(n % 2);
        setup(old_b);
        flash_reset(cut);
        fw_status r = run_update(file, len, 1, 6);
        assert_true(F.dead);
        if (r == FW_OK) {
            fail_msg("cut at %ld of %ld: the update reported success", cut, total);
        }
        check_after(len, cut, false);
        cuts++;
    }
    printf("  image of %u bytes: %d cuts of %ld operations checked\n", (unsigned)len, cuts, total);
}

static void test_cut_every_word_small(void **st)
{
    (void)st;
    cut_sweep(512 + 1024, true, 0);
}

static void test_cut_sample_large(void **st)
{
    (void)st;
    cut_sweep(100 * 1024, false, 400);
}

/* Headers that must not touch the flash: refused at offset 0, BadData,
 * nothing erased or programmed, B as it was. */
static void test_first_block_refusals(void **st)
{
    (void)st;
    const uint32_t len = 4096;
    static uint8_t img[4096];
    static const struct {
        unsigned off;
        uint32_t value;
        bool reseal;
        const char *what;
    } bad[] = {
        {8, HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2, true, "another board"},
        {36, 0, true, "linked for slot A"},
        {40, 0x08020000u, true, "linked at A's address"},
        {28, 4092, true, "length not Begin's"},
        {16, 0x41414141u, false, "a corrupted version (header CRC)"},
        {56, 0, false, "header CRC"},
        {0, 0x12345678u, true, "magic"},
        {4, 1u | 512u << 16, true, "format 1 (a CRC-only image of before)"},
    };
    for (unsigned n = 0; n < sizeof bad / sizeof bad[0]; n++) {
        setup(1);
        uint8_t before_b[SLOT_SIZE];
        memcpy(before_b, F.mem[1], SLOT_SIZE);
        tb_build_file(img, len, BOARD, 1, ADDR[1], "2.0.0");
        tb_put32(img + bad[n].off, bad[n].value);
        if (bad[n].reseal) {
            tb_reseal(img);
        }
        flash_reset(-1);
        fw_status r = run_update(img, len, 1, 6);
        if (r != FW_BAD_DATA || F.erases || F.programs) {
            fail_msg("%s: %d, %d erases, %d programs", bad[n].what, r, F.erases, F.programs);
        }
        assert_memory_equal(F.mem[1], before_b, SLOT_SIZE);
        check_after(len, -1, false);
    }
}

static void test_begin_and_order(void **st)
{
    (void)st;
    upd_writer w;
    setup(0);
    assert_int_equal(upd_begin(&w, &FLASH, -1, SLOT_SIZE, 1, 4096, &TRUST), FW_SLOT_READ_ONLY);
    assert_int_equal(upd_begin(&w, &FLASH, 1, SLOT_SIZE, 1, 519, &TRUST), FW_OUT_OF_RANGE);
    assert_int_equal(upd_begin(&w, &FLASH, 1, SLOT_SIZE, 1, SLOT_SIZE + 4, &TRUST), FW_OUT_OF_RANGE);
    assert_int_equal(upd_begin(&w, &FLASH, 1, SLOT_SIZE, 0, 4096, &TRUST), FW_OUT_OF_RANGE);
    const upd_trust no_key = {.pub = NULL};
    assert_int_equal(upd_begin(&w, &FLASH, 1, SLOT_SIZE, 1, 4096, &no_key), FW_SIGNATURE);
    assert_int_equal(upd_write(&w, 0, file, 72), FW_WRONG_STATE);
    assert_int_equal(upd_begin(&w, &FLASH, 1, SLOT_SIZE, 6, SLOT_SIZE, &TRUST), FW_OK);
    upd_abort(&w);
    assert_int_equal(upd_commit(&w), FW_WRONG_STATE);

    const uint32_t len = 2048;
    tb_build_file(file, len, BOARD, 1, ADDR[1], "2.0.0");
    setup(0);
    flash_reset(-1);
    assert_int_equal(upd_begin(&w, &FLASH, 1, SLOT_SIZE, 6, len, &TRUST), FW_OK);
    assert_int_equal(upd_write(&w, 72, file + 72, 72), FW_BAD_VALUE); /* not in order */
    assert_int_equal(F.erases + F.programs, 0);
    assert_int_equal(upd_write(&w, 0, file, 72), FW_OK);
    assert_int_equal(upd_write(&w, 72, file + 72, 70), FW_BAD_VALUE); /* not words */
    assert_int_equal(upd_commit(&w), FW_WRONG_STATE);                 /* not all in */
    upd_abort(&w);
    hal_image_slot_info info[2];
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_INVALID);
    assert_int_equal(boot_decide(info, false).run_slot, 0);
}

/* State words set in the file (a file that would make itself committed
 * or confirmed): the block holding them is refused (BadData), the slot
 * left without a commit, A runs. */
static void test_state_words_in_file(void **st)
{
    (void)st;
    const uint32_t len = 4096;
    static uint8_t img[4096];
    static const unsigned offs[] = {HAL_IMAGE_OFF_COMMIT,       HAL_IMAGE_OFF_COMMIT_CHECK, HAL_IMAGE_OFF_TRIAL,
                                    HAL_IMAGE_OFF_CONFIRM,      HAL_IMAGE_OFF_REJECT + 3,   300,
                                    HAL_IMAGE_OFF_SIGNATURE - 1};
    for (unsigned n = 0; n < sizeof offs / sizeof offs[0]; n++) {
        setup(1);
        tb_build_file(img, len, BOARD, 1, ADDR[1], "2.0.0");
        img[offs[n]] = 0x00;
        flash_reset(-1);
        assert_int_equal(run_update(img, len, 1, 6), FW_BAD_DATA);
        assert_int_equal(le_get32(F.mem[1] + HAL_IMAGE_OFF_COMMIT), HAL_IMAGE_ERASED);
        check_after(len, -1, false);
    }
}

/* A body that is not the header's (corrupted on the way, the transfer's
 * CRC notwithstanding): the commit refuses, no commit words. */
static void test_commit_verifies(void **st)
{
    (void)st;
    const uint32_t len = 8192;
    static uint8_t img[8192];
    tb_build_file(img, len, BOARD, 1, ADDR[1], "2.0.0");
    img[5000] ^= 1;
    setup(1);
    flash_reset(-1);
    assert_int_equal(run_update(img, len, 1, 6), FW_BAD_DATA);
    assert_int_equal(le_get32(F.mem[1] + HAL_IMAGE_OFF_COMMIT), HAL_IMAGE_ERASED);
    hal_image_slot_info info[2];
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_INVALID);
    assert_int_equal(boot_decide(info, false).run_slot, 0);
    /* a flash that does not hold what was programmed: read-back refuses */
    img[5000] ^= 1;
    setup(1);
    flash_reset(-1);
    upd_writer w;
    assert_int_equal(upd_begin(&w, &FLASH, 1, SLOT_SIZE, 6, len, &TRUST), FW_OK);
    for (uint32_t at = 0; at < len; at += 72) {
        assert_int_equal(upd_write(&w, at, img + at, len - at < 72 ? len - at : 72), FW_OK);
    }
    uint32_t bad = 3000;
    while (F.mem[1][bad] == 0) {
        bad++;
    }
    F.mem[1][bad] = 0; /* bits that did not hold */
    assert_int_equal(upd_commit(&w), FW_BAD_DATA);
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_INVALID);
}

/* Signed by another key: refused at the first block (its key id),
 * nothing erased; the same with the key id forged to the board's: the
 * slot is written, the signature refused at the commit, no commit words
 * (an image that fails never becomes pending). Without the signature
 * check the forged one was committed (PENDING): this failed. */
static void test_signature_refused(void **st)
{
    (void)st;
    const uint32_t len = 4096;
    static uint8_t img[4096];
    hal_image_slot_info info[2];
    /* another key's image */
    setup(1);
    uint8_t before_b[SLOT_SIZE];
    memcpy(before_b, F.mem[1], SLOT_SIZE);
    tb_build_signed(img, len, BOARD, 1, ADDR[1], "2.0.0", 0, TB_KEY_B);
    flash_reset(-1);
    assert_int_equal(run_update(img, len, 1, 6), FW_SIGNATURE);
    assert_int_equal(F.erases + F.programs, 0);
    assert_memory_equal(F.mem[1], before_b, SLOT_SIZE);
    /* its key id (and the public key it carries) forged to the board's:
     * the header CRC resealed, the signature still B's */
    image_key_id(tb_pub(TB_KEY_A), img + BOOT_OFF_KEY_ID);
    memcpy(img + HAL_IMAGE_OFF_PUBLIC_KEY, tb_pub(TB_KEY_A), 32);
    tb_reseal(img);
    setup(1);
    flash_reset(-1);
    assert_int_equal(run_update(img, len, 1, 6), FW_SIGNATURE);
    assert_int_equal(F.erases, 1);
    assert_int_equal(le_get32(F.mem[1] + HAL_IMAGE_OFF_COMMIT), HAL_IMAGE_ERASED);
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_INVALID);
    assert_int_equal(boot_decide(info, false).run_slot, 0);
    /* a CRC-only image (the review's: every CRC right, no signature) */
    tb_build_file(img, len, BOARD, 1, ADDR[1], "2.0.0");
    memset(img + HAL_IMAGE_OFF_SIGNATURE, 0xFF, HAL_IMAGE_SIGNATURE_BYTES);
    setup(1);
    flash_reset(-1);
    assert_int_equal(run_update(img, len, 1, 6), FW_SIGNATURE);
    assert_int_equal(le_get32(F.mem[1] + HAL_IMAGE_OFF_COMMIT), HAL_IMAGE_ERASED);
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_INVALID);
    /* one signed byte changed after signing, resealed (the CRCs right):
     * Signature, not BadData */
    tb_build_file(img, len, BOARD, 1, ADDR[1], "2.0.0");
    img[100] ^= 1;
    setup(1);
    flash_reset(-1);
    assert_int_equal(run_update(img, len, 1, 6), FW_SIGNATURE);
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_INVALID);
    /* and the image as signed goes in */
    tb_build_file(img, len, BOARD, 1, ADDR[1], "2.0.0");
    setup(1);
    flash_reset(-1);
    assert_int_equal(run_update(img, len, 1, 6), FW_OK);
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_PENDING);
}

/* A security counter below the board's minimum: refused at the first
 * block, nothing erased; equal or above: written. A version below the
 * running one with an equal counter is allowed (the policy: only the
 * counter is compared). Without the check a lower counter was accepted:
 * this failed. */
static void test_counter_refused(void **st)
{
    (void)st;
    const uint32_t len = 4096;
    static uint8_t img[4096];
    for (uint32_t counter = 0; counter < 4; counter++) {
        setup(1);
        TRUST.min_counter = 2;
        tb_build_signed(img, len, BOARD, 1, ADDR[1], "0.9.0", counter, TB_KEY_A);
        flash_reset(-1);
        fw_status r = run_update(img, len, 1, 6);
        if (counter < 2) {
            assert_int_equal(r, FW_SECURITY_COUNTER);
            assert_int_equal(F.erases + F.programs, 0);
        } else {
            assert_int_equal(r, FW_OK);
            hal_image_slot_info info[2];
            inspect(info);
            assert_int_equal(info[1].state, HAL_IMAGE_PENDING);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_begin_and_order),      cmocka_unit_test(test_first_block_refusals),
        cmocka_unit_test(test_state_words_in_file),  cmocka_unit_test(test_commit_verifies),
        cmocka_unit_test(test_cut_every_word_small), cmocka_unit_test(test_cut_sample_large),
        cmocka_unit_test(test_signature_refused),    cmocka_unit_test(test_counter_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
