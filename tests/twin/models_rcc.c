/* models_rcc.c - RCC and PWR: the reset values, the oscillators, the
 * PLL and the clock switch (RM0090 7.2/7.3), the rules a clock set-up
 * must keep (ranges, flash latency), the reset flags, the peripheral
 * clock gating, and an access to a register no model has. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void test_rcc_reset_values(void **state)
{
    (void)state;
    assert_int_equal(rd(RCC + 0x00) & 0xFFu, 0x83u); /* HSION, HSIRDY, HSITRIM 16 */
    assert_int_equal(rd(RCC + 0x04), 0x24003010u);
    assert_int_equal(rd(RCC + 0x08), 0);
    assert_int_equal(rd(RCC + 0x30), 0x00100000u);
    assert_int_equal(rd(RCC + 0x40), 0);
    assert_int_equal(rd(RCC + 0x44), 0);
    assert_int_equal(rd(RCC + 0x50), 0x7E6791FFu);
    assert_int_equal(rd(RCC + 0x60), 0x36FEC9FFu);
    assert_int_equal(rd(RCC + 0x64), 0x00075F33u);
    assert_int_equal(rd(RCC + 0x84), 0x20003000u);
    assert_int_equal(rd(RCC + 0x74), 0x0E000000u); /* PORRSTF, PINRSTF, BORRSTF after power-on */
    assert_int_equal(M.clk.hclk, 16000000u);
    wr(RCC + 0x40, 1u << 28);                       /* PWREN */
    assert_int_equal(rd(0x40007000u), 0x00004000u); /* PWR_CR: VOS scale 1 */
    assert_false(M.stopped);
}

static void test_rcc_hse_pll_switch(void **state)
{
    (void)state;
    wr(RCC + 0x00, rd(RCC) | (1u << 16));
    run_us(1900);
    assert_int_equal(rd(RCC) & (1u << 17), 0); /* HSERDY: t_SU(HSE) 2 ms */
    run_us(200);
    assert_int_equal(rd(RCC) & (1u << 17), 1u << 17);
    /* SW = HSE: SWS follows, the bus clocks with it */
    wr(RCC + 0x08, 1u);
    assert_int_equal((rd(RCC + 0x08) >> 2) & 3u, 1u);
    assert_int_equal(M.clk.hclk, 8000000u);
    wr(RCC + 0x08, 0u);
    wr(RCC + 0x04, 8u | 336u << 6 | 1u << 22 | 7u << 24);
    wr(RCC + 0x00, rd(RCC) | (1u << 24));
    /* PLLCFGR only with the PLL off (7.3.2) */
    wr(RCC + 0x04, 4u | 100u << 6 | 1u << 22 | 7u << 24);
    assert_int_equal(rd(RCC + 0x04), 8u | 336u << 6 | 1u << 22 | 7u << 24);
    assert_int_equal(M.rcc.pllcfgr_writes_while_on, 1u);
    run_us(90);
    assert_int_equal(rd(RCC) & (1u << 25), 0); /* PLLRDY: t_LOCK 100 us */
    run_us(20);
    assert_int_equal(rd(RCC) & (1u << 25), 1u << 25);
    wr(FLASH_R, 5u);
    wr(RCC + 0x08, (5u << 10) | (4u << 13) | 2u);
    assert_int_equal((rd(RCC + 0x08) >> 2) & 3u, 2u);
    assert_int_equal(M.clk.sysclk, 168000000u);
    assert_int_equal(M.clk.pclk1, 42000000u);
    assert_int_equal(M.clk.pclk2, 84000000u);
    assert_int_equal(M.clk.tim_apb1, 84000000u);
    assert_int_equal(M.clk.tim_apb2, 168000000u);
    assert_int_equal(M.clk.tu_hclk, 6u);
    /* the PLL in use can not be switched off */
    wr(RCC + 0x00, rd(RCC) & ~(1u << 24));
    assert_int_equal(rd(RCC) & (1u << 24), 1u << 24);
    assert_false(M.stopped);
}

static void test_rcc_switch_waits_for_ready(void **state)
{
    (void)state;
    wr(RCC + 0x08, 1u); /* HSE selected while off */
    assert_int_equal((rd(RCC + 0x08) >> 2) & 3u, 0u);
    wr(RCC + 0x00, rd(RCC) | (1u << 16));
    run_us(2100);
    assert_int_equal((rd(RCC + 0x08) >> 2) & 3u, 1u); /* the switch happens when it is ready (7.2.6) */
}

static void test_rcc_dead_clocks(void **state)
{
    (void)state;
    M.faults.hse_dead = true;
    wr(RCC + 0x00, rd(RCC) | (1u << 16));
    run_us(100000);
    assert_int_equal(rd(RCC) & (1u << 17), 0);
    M.faults.pll_dead = true;
    wr(RCC + 0x04, 16u | 336u << 6 | 7u << 24); /* from the HSI */
    wr(RCC + 0x00, rd(RCC) | (1u << 24));
    run_us(100000);
    assert_int_equal(rd(RCC) & (1u << 25), 0);
}

static void test_rcc_rules(void **state)
{
    (void)state;
    clocks_168();
    assert_false(M.stopped);
    wr(RCC + 0x08, (rd(RCC + 0x08) & ~(7u << 10))); /* APB1 /1 at 168 MHz: beyond 42 MHz */
    assert_true(M.stopped);
    assert_non_null(strstr(M.stop_msg, "PCLK1"));
}

static void test_rcc_flash_latency_rule(void **state)
{
    (void)state;
    wr(RCC + 0x00, rd(RCC) | (1u << 16));
    run_us(2100);
    wr(RCC + 0x04, 8u | 336u << 6 | 1u << 22 | 7u << 24);
    wr(RCC + 0x00, rd(RCC) | (1u << 24));
    run_us(150);
    wr(RCC + 0x08, (5u << 10) | (4u << 13) | 2u); /* 168 MHz with 0 wait states */
    assert_true(M.stopped);
    assert_non_null(strstr(M.stop_msg, "Table 10"));
}

static void test_rcc_reset_flags(void **state)
{
    (void)state;
    wr(RCC + 0x74, 1u << 24); /* RMVF */
    assert_int_equal(rd(RCC + 0x74) & 0xFE000000u, 0);
    twin_mcu_reset(&M, TWIN_RESET_SOFTWARE);
    assert_int_equal(rd(RCC + 0x74) & 0xFE000000u, (1u << 28) | (1u << 26)); /* SFTRSTF, PINRSTF */
    twin_mcu_reset(&M, TWIN_RESET_IWDG);
    assert_int_equal(rd(RCC + 0x74) & 0xFE000000u, (1u << 29) | (1u << 28) | (1u << 26));
    twin_mcu_reset(&M, TWIN_RESET_POWER_ON);
    assert_int_equal(rd(RCC + 0x74), 0x0E000000u);
}

static void test_clock_gating(void **state)
{
    (void)state;
    wr(TIM1 + 0x2C, 1234); /* TIM1 without its clock: ignored */
    assert_int_equal(M.clock_off_accesses, 1u);
    wr(RCC + 0x44, 1u);
    assert_int_equal(rd(TIM1 + 0x2C), 0xFFFFu); /* its reset value */
    wr(TIM1 + 0x2C, 1234);
    assert_int_equal(rd(TIM1 + 0x2C), 1234u);
    wr(RCC + 0x24, 1u); /* held in reset by TIM1RST */
    wr(RCC + 0x24, 0u);
    assert_int_equal(rd(TIM1 + 0x2C), 0xFFFFu);
}

static void test_unmodelled_stops(void **state)
{
    (void)state;
    (void)rd(0x40011000u); /* USART1: no model */
    assert_true(M.stopped);
    assert_int_equal(M.stop_addr, 0x40011000u);
}

const struct CMUnitTest twin_models_rcc[] = {
    T(test_rcc_reset_values), T(test_rcc_hse_pll_switch), T(test_rcc_switch_waits_for_ready),
    T(test_rcc_dead_clocks),  T(test_rcc_rules),          T(test_rcc_flash_latency_rule),
    T(test_rcc_reset_flags),  T(test_clock_gating),       T(test_unmodelled_stops),
};
const size_t twin_models_rcc_count = sizeof twin_models_rcc / sizeof twin_models_rcc[0];
