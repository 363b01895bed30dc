/* test_sec_counter.c - the minimum security counter's record
 * (firmware/boot/common/sec_counter.c) on a fake flash with flash
 * semantics (words only lose bits; nothing erases it): the minimum is the
 * highest whole record, raises append, a lower value changes nothing, and
 * a power cut at every word (and halfway through a word: some of its bits
 * cleared) of a run of raises never lowers it below what it was before
 * the cut nor lets it read a value nobody wrote; the next raise after a
 * cut goes in. A full region refuses a raise and keeps its minimum. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/boot/common/sec_counter.h"

enum { BYTES = 256 }; /* 32 records */

static struct {
    uint32_t w[BYTES / 4];
    long steps, cut_at; /* programmed words so far; the one the power is cut at (-1 never) */
    uint32_t half_mask; /* the bits a cut word gets cleared (of those it would) */
    int dead;
} M;

static int m_read(void *ctx, uint32_t off, uint32_t *word)
{
    (void)ctx;
    assert_true(off % 4 == 0 && off < BYTES);
    *word = M.w[off / 4];
    return 0;
}

static int m_program(void *ctx, uint32_t off, uint32_t word)
{
    (void)ctx;
    assert_true(off % 4 == 0 && off < BYTES);
    if (M.dead) {
        return -1;
    }
    if (M.steps++ == M.cut_at) {
        M.dead = 1;
        M.w[off / 4] &= word | ~M.half_mask; /* part of the word's bits cleared */
        return -1;
    }
    M.w[off / 4] &= word;
    return M.w[off / 4] == word ? 0 : -1;
}

static const sec_counter_flash F = {.ctx = NULL, .bytes = BYTES, .read = m_read, .program = m_program};

static void erase(void)
{
    memset(&M, 0xFF, sizeof M.w);
    M.steps = 0;
    M.cut_at = -1;
    M.dead = 0;
}

static void test_raises(void **st)
{
    (void)st;
    erase();
    assert_int_equal(sec_counter_get(&F), 0u);
    assert_int_equal(sec_counter_raise(&F, 0), 0); /* nothing to do */
    assert_int_equal(M.steps, 0);
    assert_int_equal(sec_counter_raise(&F, 1), 0);
    assert_int_equal(sec_counter_get(&F), 1u);
    assert_int_equal(sec_counter_raise(&F, 7), 0);
    assert_int_equal(sec_counter_get(&F), 7u);
    long steps = M.steps;
    assert_int_equal(sec_counter_raise(&F, 3), 0); /* lower: nothing written */
    assert_int_equal(sec_counter_raise(&F, 7), 0); /* equal: nothing written */
    assert_int_equal(M.steps, steps);
    assert_int_equal(sec_counter_get(&F), 7u);
    assert_int_equal(sec_counter_raise(&F, 0xFFFFFFFFu), -1); /* reads as erased: refused */
    assert_int_equal(sec_counter_get(&F), 7u);
    /* full: 32 records */
    for (uint32_t v = 8; v < 8 + 30; v++) {
        assert_int_equal(sec_counter_raise(&F, v), 0);
    }
    assert_int_equal(sec_counter_get(&F), 37u);
    assert_int_equal(sec_counter_raise(&F, 40), -1);
    assert_int_equal(sec_counter_get(&F), 37u);
}

/* Raises 1, 2, 5, 6, 9 from erased, the power cut at word n (whole and
 * halfway), for every n: the minimum read after the cut is the last value
 * whose raise had returned or the one being raised, never less, never
 * another; raising the cut one again then works. */
static void test_power_cuts(void **st)
{
    (void)st;
    static const uint32_t values[] = {1, 2, 5, 6, 9};
    int cuts = 0;
    for (int half = 0; half < 2; half++) {
        for (long cut = 0; cut < 2 * 5; cut++) {
            erase();
            M.cut_at = cut;
            M.half_mask = half ? 0x0F0F0F0Fu : 0xFFFFFFFFu;
            uint32_t done = 0, doing = 0;
            for (unsigned i = 0; i < 5; i++) {
                doing = values[i];
                if (sec_counter_raise(&F, values[i]) != 0) {
                    break;
                }
                done = values[i];
            }
            assert_true(M.dead);
            uint32_t got = sec_counter_get(&F);
            if (got != done && got != doing) {
                fail_msg("cut at word %ld (half %d): read %u, raised %u, raising %u", cut, half, got, done, doing);
            }
            /* the power is back: the cut raise again, and the next */
            M.dead = 0;
            M.cut_at = -1;
            assert_int_equal(sec_counter_raise(&F, doing), 0);
            assert_int_equal(sec_counter_get(&F), doing);
            assert_int_equal(sec_counter_raise(&F, doing + 10), 0);
            assert_int_equal(sec_counter_get(&F), doing + 10);
            cuts++;
        }
    }
    printf("  %d power cuts checked\n", cuts);
}

/* A record whose check is not ~value (a partial one, a corrupted one) is
 * ignored, and a raise goes after it. */
static void test_partial_records(void **st)
{
    (void)st;
    erase();
    assert_int_equal(sec_counter_raise(&F, 4), 0);
    M.w[2] = 9; /* record 1: value 9, check erased (a cut after the value) */
    assert_int_equal(sec_counter_get(&F), 4u);
    M.w[5] = ~3u; /* record 2: value erased, check of 3 */
    assert_int_equal(sec_counter_get(&F), 4u);
    assert_int_equal(sec_counter_raise(&F, 6), 0);
    assert_int_equal(M.w[6], 6u); /* after both */
    assert_int_equal(M.w[7], ~6u);
    assert_int_equal(sec_counter_get(&F), 6u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_raises),
        cmocka_unit_test(test_power_cuts),
        cmocka_unit_test(test_partial_records),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
