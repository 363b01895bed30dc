/* models_tim.c - the timers (RM0090 17, 18): TIM1/TIM8 and TIM2 reset
 * values, TIM2 as the microsecond clock, centre-aligned update events
 * with RCR written before the start, RCR after it, the break and LOCK,
 * the complementary outputs. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void test_tim_reset_values(void **state)
{
    (void)state;
    wr(RCC + 0x44, 3u);
    wr(RCC + 0x40, 1u);
    assert_int_equal(rd(TIM1 + 0x2C), 0xFFFFu);
    assert_int_equal(rd(TIM1 + 0x00), 0);
    assert_int_equal(rd(TIM1 + 0x44), 0);
    assert_int_equal(rd(TIM1 + 0x30), 0);
    assert_int_equal(rd(TIM2 + 0x2C), 0xFFFFFFFFu);
    assert_int_equal(rd(TIM2 + 0x24), 0);
}

static void test_tim2_microseconds(void **state)
{
    (void)state;
    clocks_168();
    wr(RCC + 0x40, 1u);
    wr(TIM2 + 0x28, 83); /* PSC, preloaded */
    wr(TIM2 + 0x2C, 0xFFFFFFFFu);
    wr(TIM2 + 0x14, 1); /* UG loads it */
    wr(TIM2 + 0x10, 0);
    wr(TIM2 + 0x00, 1);
    run_us(1000);
    assert_in_range(rd(TIM2 + 0x24), 999, 1000);
    /* without UG the prescaler would still be 0 */
    wr(TIM2 + 0x00, 0);
    wr(TIM2 + 0x28, 167);
    wr(TIM2 + 0x24, 0);
    wr(TIM2 + 0x00, 1);
    run_us(10);
    assert_in_range(rd(TIM2 + 0x24), 10, 11); /* still 1 MHz: PSC takes effect at the UEV */
}

static void bridge_init(uint32_t base, bool master)
{
    wr(base + 0x00, 0);
    wr(base + 0x04, master ? (1u << 4) : 0u);
    wr(base + 0x44, 84u | (1u << 8) | (1u << 10) | (1u << 11) | (1u << 12));
    wr(base + 0x08, master ? 0u : 0u);
    if (!master) {
        wr(base + 0x08, 6u); /* trigger mode on ITR0 */
    }
    wr(base + 0x28, 0);
    wr(base + 0x2C, 2100);
    wr(base + 0x30, 1); /* RCR before the start */
    wr(base + 0x18, (6u << 4) | (1u << 3) | (6u << 12) | (1u << 11));
    wr(base + 0x34, 1050);
    wr(base + 0x38, 1050);
    wr(base + 0x20, 0x55u);
    wr(base + 0x00, (1u << 5) | (1u << 7));
    wr(base + 0x14, 1);
    wr(base + 0x10, 0);
}

static void test_tim_centre_aligned_updates(void **state)
{
    (void)state;
    clocks_168();
    wr(RCC + 0x44, 3u);
    bridge_init(TIM1, true);
    bridge_init(TIM8, false);
    unsigned before = M.tim1.updates;
    wr(TIM1 + 0x00, rd(TIM1) | 1u); /* CEN: TRGO = enable starts TIM8 */
    assert_true(rd(TIM8 + 0x00) & 1u);
    assert_true(rd(TIM8 + 0x10) & (1u << 6)); /* TIF */
    /* one update per 2 x ARR counts at 168 MHz: 25 us; at the overflow
     * (RCR written before the start, RM0090 17.3.3) */
    run_us(12.6);
    assert_int_equal(M.tim1.updates - before, 1u);
    uint32_t cnt = rd(TIM1 + 0x24);
    assert_true(cnt > 2000 && cnt <= 2100);   /* just past the top, counting down */
    assert_true(rd(TIM1 + 0x00) & (1u << 4)); /* DIR reads down */
    run_us(25 * 40);
    assert_int_equal(M.tim1.updates - before, 41u);
    assert_int_equal(M.tim8.updates, M.tim1.updates);
    assert_true(rd(TIM1 + 0x10) & 1u); /* UIF */
    /* CCR1 preloaded: the active value changes at the next UEV */
    wr(TIM1 + 0x34, 2000);
    assert_int_equal(M.tim1.ccr_sh[0], 1050u);
    run_us(25);
    assert_int_equal(M.tim1.ccr_sh[0], 2000u);
    assert_false(M.stopped);
}

static void test_tim_rcr_after_start(void **state)
{
    (void)state;
    clocks_168();
    wr(RCC + 0x44, 1u);
    bridge_init(TIM1, true);
    wr(TIM1 + 0x00, rd(TIM1) | 1u);
    wr(TIM1 + 0x30, 1); /* written while running */
    wr(TIM1 + 0x14, 1); /* UG: loads it */
    unsigned before = M.tim1.updates;
    run_us(12.6);
    assert_int_equal(M.tim1.updates - before, 0u); /* not at this overflow: at the underflow */
    run_us(12.5);
    assert_int_equal(M.tim1.updates - before, 1u);
    assert_true(rd(TIM1 + 0x24) < 100);
}

static void test_tim_break_and_lock(void **state)
{
    (void)state;
    clocks_168();
    wr(RCC + 0x44, 1u);
    bridge_init(TIM1, true);
    wr(TIM1 + 0x00, rd(TIM1) | 1u);
    wr(TIM1 + 0x44, rd(TIM1 + 0x44) | (1u << 15));
    assert_true(rd(TIM1 + 0x44) & (1u << 15)); /* MOE */
    twin_tim_break_input(&M, &M.tim1, false);  /* BKIN low: active (BKP = 0) */
    assert_false(rd(TIM1 + 0x44) & (1u << 15));
    assert_true(rd(TIM1 + 0x10) & (1u << 7));      /* BIF */
    wr(TIM1 + 0x44, rd(TIM1 + 0x44) | (1u << 15)); /* MOE can not be set while active */
    assert_false(rd(TIM1 + 0x44) & (1u << 15));
    wr(TIM1 + 0x10, ~(1u << 7)); /* BIF can not be cleared while active */
    assert_true(rd(TIM1 + 0x10) & (1u << 7));
    twin_tim_break_input(&M, &M.tim1, true);
    wr(TIM1 + 0x10, ~(1u << 7));
    assert_false(rd(TIM1 + 0x10) & (1u << 7));
    assert_false(rd(TIM1 + 0x44) & (1u << 15)); /* latched off (AOE = 0) */
    /* LOCK level 1 (written with the first BDTR write): DTG, BKE frozen */
    wr(TIM1 + 0x44, 10u);
    assert_int_equal(rd(TIM1 + 0x44) & 0xFFu, 84u);
    assert_true(rd(TIM1 + 0x44) & (1u << 12));
    assert_int_equal((rd(TIM1 + 0x44) >> 8) & 3u, 1u);
    wr(TIM1 + 0x04, rd(TIM1 + 0x04) | (1u << 8)); /* OIS1 frozen too */
    assert_false(rd(TIM1 + 0x04) & (1u << 8));
    wr(TIM1 + 0x44, rd(TIM1 + 0x44) | (1u << 15)); /* MOE is never locked */
    assert_true(rd(TIM1 + 0x44) & (1u << 15));
}

static void test_tim_outputs(void **state)
{
    (void)state;
    clocks_168();
    wr(RCC + 0x44, 1u);
    bridge_init(TIM1, true);
    wr(TIM1 + 0x34, 525); /* leg A 25 % */
    wr(TIM1 + 0x00, rd(TIM1) | 1u);
    run_us(30);
    wr(TIM1 + 0x44, rd(TIM1 + 0x44) | (1u << 15));
    run_us(50);
    twin_leg l;
    twin_tim_leg(&M, &M.tim1, 0, &l);
    assert_true(l.driven);
    assert_false(l.shoot_through);
    assert_true(l.high_frac > 0.2 && l.high_frac < 0.3);
    assert_true(l.dead_ns >= 500.0 && l.dead_ns < 510.0); /* DTG 84 at 168 MHz */
    /* CC1NP = 1: both switches on together with active-high drivers */
    wr(TIM1 + 0x20, 0x55u | (1u << 3));
    twin_tim_leg(&M, &M.tim1, 0, &l);
    assert_true(l.shoot_through);
    /* compare interrupts are not modelled: the run stops */
    wr(TIM1 + 0x0C, 2u);
    assert_true(M.stopped);
}

const struct CMUnitTest twin_models_tim[] = {
    T(test_tim_reset_values),    T(test_tim2_microseconds),  T(test_tim_centre_aligned_updates),
    T(test_tim_rcr_after_start), T(test_tim_break_and_lock), T(test_tim_outputs),
};
const size_t twin_models_tim_count = sizeof twin_models_tim / sizeof twin_models_tim[0];
