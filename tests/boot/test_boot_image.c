/* test_boot_image.c - the boot core (firmware/boot/common/image.c,
 * image_sig.c): a slot's state from its bytes, the boot decision over
 * every combination of the two slots' states, the update target (never
 * the only confirmed image), the security counter's floor, the signature
 * over the signed bytes, and random bit flips that never make the
 * bootloader run a slot (its decision and its signature check). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/base/bytes.h"
#include "tests/boot/image_build.h"

enum { SLOT_SIZE = 4096, BOARD = HAL_IMAGE_BOARD_STM32F405_FEEDER, OTHER_BOARD = HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2 };
static const uint32_t ADDR[2] = {0x08020000u, 0x08040000u};

/* The kinds of slot content the tests build. */
typedef enum {
    K_EMPTY,
    K_PARTIAL,     /* the body written, no commit (a cut update) */
    K_PARTIAL_HDR, /* only the header block written */
    K_BAD_CRC,     /* committed, one body byte wrong */
    K_WRONG_BOARD, /* a sealed header for another board */
    K_WRONG_SLOT,  /* linked for the other slot (and its address) */
    K_WRONG_ADDR,  /* link_slot right, link_addr wrong */
    K_PENDING,
    K_ON_TRIAL,
    K_CONFIRMED,
    K_REJECTED,
    K_COUNT
} kind;

static const char *const KIND_NAME[K_COUNT] = {"empty",       "partial",    "partial-hdr", "bad-crc",
                                               "wrong-board", "wrong-slot", "wrong-addr",  "pending",
                                               "on-trial",    "confirmed",  "rejected"};

static const hal_image_state KIND_STATE[K_COUNT] = {
    HAL_IMAGE_EMPTY,    HAL_IMAGE_INVALID,   HAL_IMAGE_INVALID,  HAL_IMAGE_INVALID,
    HAL_IMAGE_INVALID,  HAL_IMAGE_INVALID,   HAL_IMAGE_INVALID,  HAL_IMAGE_PENDING,
    HAL_IMAGE_ON_TRIAL, HAL_IMAGE_CONFIRMED, HAL_IMAGE_REJECTED,
};

static uint8_t mem[2][SLOT_SIZE];

static void build(unsigned slot, kind k, uint32_t commit)
{
    uint8_t *m = mem[slot];
    memset(m, 0xFF, SLOT_SIZE);
    if (k == K_EMPTY) {
        return;
    }
    uint32_t len = 2048 + 4 * (tb_rand() % 256);
    uint32_t board = k == K_WRONG_BOARD ? OTHER_BOARD : BOARD;
    unsigned link = k == K_WRONG_SLOT ? 1 - slot : slot;
    uint32_t addr = k == K_WRONG_ADDR ? ADDR[slot] + 0x100u : ADDR[link];
    tb_build_file(m, len, board, link, addr, "1.2.3");
    if (k == K_PARTIAL_HDR) {
        memset(m + HAL_IMAGE_HEADER_BYTES, 0xFF, len - HAL_IMAGE_HEADER_BYTES);
    }
    if (k == K_PARTIAL || k == K_PARTIAL_HDR) {
        return;
    }
    if (k == K_BAD_CRC) {
        m[HAL_IMAGE_HEADER_BYTES + 100] ^= 0x40;
    }
    tb_commit(m, commit);
    if (k == K_ON_TRIAL || k == K_CONFIRMED || k == K_REJECTED) {
        tb_put32(m + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
    }
    if (k == K_CONFIRMED || k == K_REJECTED) {
        tb_put32(m + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
    }
    if (k == K_REJECTED) {
        tb_put32(m + HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT);
    }
}

static void inspect(hal_image_slot_info info[2])
{
    for (unsigned s = 0; s < 2; s++) {
        boot_image_inspect(mem[s], SLOT_SIZE, s, BOARD, ADDR[s], 0, &info[s]);
    }
}

/* Each kind is seen as its state, in either slot. */
static void test_inspect_kinds(void **st)
{
    (void)st;
    for (unsigned s = 0; s < 2; s++) {
        for (int k = 0; k < K_COUNT; k++) {
            build(s, (kind)k, 7);
            hal_image_slot_info i;
            boot_image_inspect(mem[s], SLOT_SIZE, s, BOARD, ADDR[s], 0, &i);
            if (i.state != KIND_STATE[k]) {
                fail_msg("slot %u %s: state %d, expected %d", s, KIND_NAME[k], i.state, KIND_STATE[k]);
            }
            bool committed = i.state >= HAL_IMAGE_PENDING;
            assert_int_equal(i.commit, committed ? 7u : 0u);
            if (k != K_EMPTY) {
                assert_string_equal((const char *)i.header.version, "1.2.3");
            }
        }
    }
}

/* The oracle, from hal_image.h's list in its words. */
static boot_plan expected(kind ka, uint32_t ca, kind kb, uint32_t cb, bool stay)
{
    boot_plan p = {-1, -1, -1};
    if (stay) {
        return p;
    }
    kind k[2] = {ka, kb};
    uint32_t c[2] = {ca, cb};
    /* 2. a slot on trial: reject (the newer first, if both) */
    if (k[0] == K_ON_TRIAL && k[1] == K_ON_TRIAL) {
        p.reject_slot = c[1] > c[0];
    } else if (k[0] == K_ON_TRIAL) {
        p.reject_slot = 0;
    } else if (k[1] == K_ON_TRIAL) {
        p.reject_slot = 1;
    }
    /* 3. pending, the higher commit if both: trial, run */
    if (k[0] == K_PENDING && k[1] == K_PENDING) {
        p.run_slot = c[1] > c[0];
    } else if (k[0] == K_PENDING) {
        p.run_slot = 0;
    } else if (k[1] == K_PENDING) {
        p.run_slot = 1;
    }
    if (p.run_slot >= 0) {
        p.trial_slot = p.run_slot;
        return p;
    }
    /* 4. the newer confirmed */
    if (k[0] == K_CONFIRMED && k[1] == K_CONFIRMED) {
        p.run_slot = c[1] > c[0];
    } else if (k[0] == K_CONFIRMED) {
        p.run_slot = 0;
    } else if (k[1] == K_CONFIRMED) {
        p.run_slot = 1;
    }
    return p;
}

/* Every pair of kinds, both commit orders, with and without a stay. */
static void test_decide_every_combination(void **st)
{
    (void)st;
    int runs = 0;
    for (int ka = 0; ka < K_COUNT; ka++) {
        for (int kb = 0; kb < K_COUNT; kb++) {
            for (int order = 0; order < 2; order++) {
                for (int stay = 0; stay < 2; stay++) {
                    uint32_t ca = order ? 5 : 4, cb = order ? 4 : 5;
                    build(0, (kind)ka, ca);
                    build(1, (kind)kb, cb);
                    hal_image_slot_info info[2];
                    inspect(info);
                    boot_plan p = boot_decide(info, stay);
                    boot_plan e = expected((kind)ka, ca, (kind)kb, cb, stay);
                    if (p.run_slot != e.run_slot || p.reject_slot != e.reject_slot || p.trial_slot != e.trial_slot) {
                        fail_msg("A %s(%u) B %s(%u) stay %d: run %d reject %d trial %d, expected %d %d %d",
                                 KIND_NAME[ka], ca, KIND_NAME[kb], cb, stay, p.run_slot, p.reject_slot, p.trial_slot,
                                 e.run_slot, e.reject_slot, e.trial_slot);
                    }
                    /* never a slot that is not PENDING or CONFIRMED */
                    if (p.run_slot >= 0) {
                        hal_image_state s = info[p.run_slot].state;
                        assert_true(s == HAL_IMAGE_PENDING || s == HAL_IMAGE_CONFIRMED);
                    }
                    runs++;
                }
            }
        }
    }
    assert_int_equal(runs, K_COUNT * K_COUNT * 4);
}

/* The update's life: the cases by hand, as the bootloader sees them. */
static void test_decide_update_sequence(void **st)
{
    (void)st;
    hal_image_slot_info info[2];
    build(0, K_CONFIRMED, 1);
    build(1, K_PENDING, 2); /* an update committed into B */
    inspect(info);
    boot_plan p = boot_decide(info, false);
    assert_int_equal(p.run_slot, 1);
    assert_int_equal(p.trial_slot, 1);
    assert_int_equal(p.reject_slot, -1);
    /* the bootloader programs B's trial and runs it; B never confirms:
     * after the watchdog's reset, B is rejected and A runs */
    tb_put32(mem[1] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_ON_TRIAL);
    p = boot_decide(info, false);
    assert_int_equal(p.reject_slot, 1);
    assert_int_equal(p.run_slot, 0);
    assert_int_equal(p.trial_slot, -1);
    tb_put32(mem[1] + HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT);
    inspect(info);
    assert_int_equal(info[1].state, HAL_IMAGE_REJECTED);
    p = boot_decide(info, false);
    assert_int_equal(p.run_slot, 0);
    assert_int_equal(p.reject_slot, -1);
    /* had B confirmed: B (commit 2) runs, not A */
    build(1, K_CONFIRMED, 2);
    inspect(info);
    assert_int_equal(boot_decide(info, false).run_slot, 1);
    /* a stay: nothing runs, nothing is programmed */
    p = boot_decide(info, true);
    assert_int_equal(p.run_slot, -1);
    assert_int_equal(p.reject_slot, -1);
    assert_int_equal(p.trial_slot, -1);
}

static void test_update_target(void **st)
{
    (void)st;
    hal_image_slot_info info[2];
    const bool both[2] = {true, true}, only_b[2] = {false, true}, none[2] = {false, false};
    /* the application: the other slot, if writable */
    build(0, K_CONFIRMED, 1);
    build(1, K_EMPTY, 0);
    inspect(info);
    assert_int_equal(boot_update_target(info, 0, both), 1);
    /* running from B, which is not confirmed (on trial): A holds the only
     * confirmed image and is never the target (without the rule an update
     * from a trial image erased it: this assertion failed, 0) */
    assert_int_equal(boot_update_target(info, 1, both), -1);
    build(1, K_ON_TRIAL, 2);
    inspect(info);
    assert_int_equal(boot_update_target(info, 1, both), -1);
    /* B confirmed too: A (the older) may go */
    build(1, K_CONFIRMED, 2);
    inspect(info);
    assert_int_equal(boot_update_target(info, 1, both), 0);
    build(1, K_EMPTY, 0);
    inspect(info);
    assert_int_equal(boot_update_target(info, 1, only_b), -1); /* A is not writable */
    assert_int_equal(boot_update_target(info, 0, only_b), 1);
    assert_int_equal(boot_update_target(info, 0, none), -1);
    /* the bootloader: not the known-good image */
    assert_int_equal(boot_update_target(info, -1, both), 1);
    build(0, K_REJECTED, 1);
    build(1, K_CONFIRMED, 2);
    inspect(info);
    assert_int_equal(boot_update_target(info, -1, both), 0);
    assert_int_equal(boot_update_target(info, -1, only_b), -1); /* B holds the only good image */
    /* confirmed A and an untried pending B: the confirmed one is kept */
    build(0, K_CONFIRMED, 1);
    build(1, K_PENDING, 2);
    inspect(info);
    assert_int_equal(boot_update_target(info, -1, both), 1);
    /* only a pending one: not that */
    build(0, K_PARTIAL, 0);
    inspect(info);
    assert_int_equal(boot_update_target(info, -1, both), 0);
    /* nothing runnable: the first writable slot */
    build(1, K_BAD_CRC, 3);
    inspect(info);
    assert_int_equal(boot_update_target(info, -1, both), 0);
    assert_int_equal(boot_update_target(info, -1, only_b), 1);
    assert_int_equal(boot_update_target(info, -1, none), -1);
    /* the next commit */
    assert_int_equal(boot_next_commit(&info[0]), 1u);
    hal_image_slot_info top = {.state = HAL_IMAGE_CONFIRMED, .commit = 0xFFFFFFFEu};
    assert_int_equal(boot_next_commit(&top), 0u);
}

/* Headers that must not pass: each field wrong, resealed (the CRC right). */
static void test_header_fields(void **st)
{
    (void)st;
    static const struct {
        unsigned off;
        uint32_t value;
        const char *what;
    } bad[] = {
        {0, 0x474D4947u, "magic"},
        {4, 0x00000001u | (512u << 16), "format 1 (CRC-only)"},
        {4, 0x00000003u | (512u << 16), "format 3"},
        {4, 2u | (256u << 16), "header_bytes"},
        {28, 4096u + 4, "length over the slot"},
        {28, 2050u, "length not a multiple of 4"},
        {28, 516u, "length under a vector table"},
        {36, 2u, "link_slot 2"},
    };
    hal_image_slot_info i;
    for (unsigned n = 0; n < sizeof bad / sizeof bad[0]; n++) {
        build(0, K_CONFIRMED, 1);
        tb_put32(mem[0] + bad[n].off, bad[n].value);
        tb_reseal(mem[0]);
        boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], 0, &i);
        if (i.state != HAL_IMAGE_INVALID) {
            fail_msg("%s: state %d", bad[n].what, i.state);
        }
    }
    /* a version without its NUL */
    build(0, K_CONFIRMED, 1);
    memset(mem[0] + 12, 'x', 16);
    tb_reseal(mem[0]);
    boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], 0, &i);
    assert_int_equal(i.state, HAL_IMAGE_INVALID);
    /* the commit words: 0, erased, check not ~commit */
    const uint32_t commits[][2] = {{0, 0xFFFFFFFFu}, {0xFFFFFFFFu, 0}, {3, ~3u ^ 1u}, {3, 0xFFFFFFFFu}};
    for (unsigned n = 0; n < 4; n++) {
        build(0, K_CONFIRMED, 1);
        tb_put32(mem[0] + HAL_IMAGE_OFF_COMMIT, commits[n][0]);
        tb_put32(mem[0] + HAL_IMAGE_OFF_COMMIT_CHECK, commits[n][1]);
        boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], 0, &i);
        assert_int_equal(i.state, HAL_IMAGE_INVALID);
    }
    /* a slot too small to hold an image */
    build(0, K_CONFIRMED, 1);
    boot_image_inspect(mem[0], 100, 0, BOARD, ADDR[0], 0, &i);
    assert_int_equal(i.state, HAL_IMAGE_INVALID);
    /* state words in the safe direction: garbage reject = rejected,
     * garbage confirm or trial = tried, not confirmed */
    build(0, K_CONFIRMED, 1);
    tb_put32(mem[0] + HAL_IMAGE_OFF_REJECT, 0x12345678u);
    boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], 0, &i);
    assert_int_equal(i.state, HAL_IMAGE_REJECTED);
    build(0, K_CONFIRMED, 1);
    tb_put32(mem[0] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM ^ 4u);
    boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], 0, &i);
    assert_int_equal(i.state, HAL_IMAGE_ON_TRIAL);
    build(0, K_PENDING, 1);
    tb_put32(mem[0] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM); /* confirm without trial */
    boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], 0, &i);
    assert_int_equal(i.state, HAL_IMAGE_ON_TRIAL);
}

/* A random bit in the header's fields (0..59), the rest of the signed
 * header (60..255), the state words, the signature or the body: every
 * byte that counts (276..447 are erased padding, neither signed nor
 * read). */
static uint32_t random_bit(uint32_t length)
{
    uint32_t r = tb_rand() % 5;
    uint32_t byte;
    if (r == 0) {
        byte = tb_rand() % HAL_IMAGE_FIELD_BYTES;
    } else if (r == 1) {
        byte = HAL_IMAGE_FIELD_BYTES + tb_rand() % (HAL_IMAGE_SIGNED_HEADER - HAL_IMAGE_FIELD_BYTES);
    } else if (r == 2) {
        byte = HAL_IMAGE_OFF_COMMIT + tb_rand() % (HAL_IMAGE_OFF_REJECT + 4 - HAL_IMAGE_OFF_COMMIT);
    } else if (r == 3) {
        byte = HAL_IMAGE_OFF_SIGNATURE + tb_rand() % HAL_IMAGE_SIGNATURE_BYTES;
    } else {
        byte = HAL_IMAGE_HEADER_BYTES + tb_rand() % (length - HAL_IMAGE_HEADER_BYTES);
    }
    return 8 * byte + tb_rand() % 8;
}

/* 10 000 flips, each in a fresh slot B of a random kind beside a confirmed
 * A (commit 1; B's commit 2, so a B that still counted would win): a flip
 * never makes the bootloader run B (its decision, then the signature it
 * checks before a start); a flip of a valid B makes it unrunnable (CRC-32
 * over the fields and the body, the exact words, the signature over the
 * rest catch every single-bit error), a flip of an unrunnable B leaves it
 * unrunnable. A then runs. */
static void test_random_bit_flips(void **st)
{
    (void)st;
    static const kind kinds[] = {K_PENDING, K_CONFIRMED,   K_ON_TRIAL,   K_REJECTED,
                                 K_PARTIAL, K_WRONG_BOARD, K_WRONG_SLOT, K_WRONG_ADDR};
    build(0, K_CONFIRMED, 1);
    int per_kind[sizeof kinds / sizeof kinds[0]] = {0};
    int flips_caught_by_signature = 0;
    for (int n = 0; n < 10000; n++) {
        unsigned ki = tb_rand() % (sizeof kinds / sizeof kinds[0]);
        build(1, kinds[ki], 2);
        uint32_t length = le_get32(mem[1] + 28);
        uint32_t bit = random_bit(length);
        mem[1][bit / 8] ^= (uint8_t)(1u << (bit % 8));
        hal_image_slot_info info[2];
        inspect(info);
        assert_int_equal(info[0].state, HAL_IMAGE_CONFIRMED);
        boot_plan p = boot_decide(info, false);
        bool runs_b = p.run_slot == 1 && image_signature_ok_mem(mem[1], info[1].header.length, tb_pub(TB_KEY_A));
        if (p.run_slot < 0 || runs_b) {
            fail_msg("flip %d: %s B, bit %u of byte %u: B state %d, run %d", n, KIND_NAME[kinds[ki]], bit % 8, bit / 8,
                     info[1].state, p.run_slot);
        }
        if (p.run_slot == 1) {
            flips_caught_by_signature++; /* a signed byte outside the CRCs' cover */
        }
        per_kind[ki]++;
    }
    for (unsigned k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
        assert_true(per_kind[k] > 1000);
    }
    printf("  10000 flips: none runs; %d of them caught by the signature alone\n", flips_caught_by_signature);
    assert_true(flips_caught_by_signature > 100);
}

/* The security counter: an image below the board's minimum reads
 * REJECTED whatever its words, at or above it as they say; the floor is
 * the highest of the stored minimum and the CONFIRMED slots' counters. */
static void test_security_counter(void **st)
{
    (void)st;
    hal_image_slot_info i, info[2];
    for (uint32_t min = 0; min < 4; min++) {
        tb_build_signed(mem[0], 2048, BOARD, 0, ADDR[0], "2.0.0", 2, TB_KEY_A);
        tb_commit(mem[0], 3);
        boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], min, &i);
        assert_int_equal(i.state, min <= 2 ? HAL_IMAGE_PENDING : HAL_IMAGE_REJECTED);
        assert_int_equal(i.header.security_counter, 2u);
        tb_put32(mem[0] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
        tb_put32(mem[0] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
        boot_image_inspect(mem[0], SLOT_SIZE, 0, BOARD, ADDR[0], min, &i);
        assert_int_equal(i.state, min <= 2 ? HAL_IMAGE_CONFIRMED : HAL_IMAGE_REJECTED);
    }
    /* the floor: a confirmed A at 2, a pending B at 5 (not confirmed: no rise) */
    tb_build_signed(mem[1], 2048, BOARD, 1, ADDR[1], "2.1.0", 5, TB_KEY_A);
    tb_commit(mem[1], 4);
    inspect(info);
    assert_int_equal(boot_counter_floor(info, 0), 2u);
    assert_int_equal(boot_counter_floor(info, 3), 3u);
    tb_put32(mem[1] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
    tb_put32(mem[1] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
    inspect(info);
    assert_int_equal(boot_counter_floor(info, 0), 5u);
    /* raised to 5: A (2) is revoked, and B holds the only image that runs:
     * the next update goes into A, never B */
    for (unsigned s = 0; s < 2; s++) {
        boot_image_inspect(mem[s], SLOT_SIZE, s, BOARD, ADDR[s], 5, &info[s]);
    }
    assert_int_equal(info[0].state, HAL_IMAGE_REJECTED);
    assert_int_equal(info[1].state, HAL_IMAGE_CONFIRMED);
    const bool both[2] = {true, true};
    assert_int_equal(boot_update_target(info, 1, both), 0);
    assert_int_equal(boot_update_target(info, -1, both), 0);
    assert_int_equal(boot_decide(info, false).run_slot, 1);
}

/* The signature covers the signed bytes and nothing else: a CRC-only
 * image (fields and CRCs right, no valid signature), another key's, and a
 * change of any signed byte are refused; the unsigned state words may
 * change (they are the device's). */
static void test_signature(void **st)
{
    (void)st;
    static uint8_t img[SLOT_SIZE];
    tb_build_file(img, 3000, BOARD, 0, ADDR[0], "3.0.0");
    assert_true(image_signature_ok_mem(img, 3000, tb_pub(TB_KEY_A)));
    assert_false(image_signature_ok_mem(img, 3000, tb_pub(TB_KEY_B))); /* another key */
    assert_false(image_signature_ok_mem(img, 3000, NULL));             /* no key: nothing verifies */
    tb_commit(img, 9);
    tb_put32(img + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
    assert_true(image_signature_ok_mem(img, 3000, tb_pub(TB_KEY_A))); /* the state words are not signed */
    /* CRC-only: the review's forged image (every CRC right, no signature) */
    memset(img + HAL_IMAGE_OFF_SIGNATURE, 0xFF, HAL_IMAGE_SIGNATURE_BYTES);
    assert_false(image_signature_ok_mem(img, 3000, tb_pub(TB_KEY_A)));
    memset(img + HAL_IMAGE_OFF_SIGNATURE, 0x00, HAL_IMAGE_SIGNATURE_BYTES);
    assert_false(image_signature_ok_mem(img, 3000, tb_pub(TB_KEY_A)));
    /* every signed byte of the header's part, a sample of the body */
    tb_build_file(img, 3000, BOARD, 0, ADDR[0], "3.0.0");
    for (uint32_t at = 0; at < 3000; at += at < HAL_IMAGE_SIGNED_HEADER ? 1u : 37u) {
        if (at >= HAL_IMAGE_SIGNED_HEADER && at < HAL_IMAGE_HEADER_BYTES) {
            continue;
        }
        img[at] ^= 0x10;
        if (image_signature_ok_mem(img, 3000, tb_pub(TB_KEY_A))) {
            fail_msg("byte %u changed, the signature still verifies", (unsigned)at);
        }
        img[at] ^= 0x10;
    }
    /* the key id */
    uint8_t id[8];
    image_key_id(tb_pub(TB_KEY_A), id);
    assert_memory_equal(id, img + BOOT_OFF_KEY_ID, 8);
    image_key_id(tb_pub(TB_KEY_B), id);
    assert_memory_not_equal(id, img + BOOT_OFF_KEY_ID, 8);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_inspect_kinds),          cmocka_unit_test(test_decide_every_combination),
        cmocka_unit_test(test_decide_update_sequence), cmocka_unit_test(test_update_target),
        cmocka_unit_test(test_header_fields),          cmocka_unit_test(test_random_bit_flips),
        cmocka_unit_test(test_security_counter),       cmocka_unit_test(test_signature),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
