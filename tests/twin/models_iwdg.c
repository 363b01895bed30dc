/* models_iwdg.c - the IWDG (RM0090 section 21): its keys, PR/RLR
 * updates and the expiry reset, a starved watchdog, the hardware
 * option. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void test_iwdg_keys_and_expiry(void **state)
{
    (void)state;
    assert_int_equal(rd(IWDG + 0x04), 0);
    assert_int_equal(rd(IWDG + 0x08), 0xFFFu);
    assert_int_equal(rd(IWDG + 0x0C), 0);
    wr(IWDG + 0x04, 3); /* without 0x5555: ignored */
    assert_int_equal(rd(IWDG + 0x04), 0);
    wr(IWDG + 0x00, 0xCCCC);
    assert_true(M.iwdg.running);
    assert_true(M.rcc.lsi_ready_at != TWIN_NEVER || (M.rcc.csr & 2u)); /* the LSI forced on */
    wr(IWDG + 0x00, 0x5555);
    wr(IWDG + 0x04, 3);
    wr(IWDG + 0x08, 2203);
    assert_int_equal(rd(IWDG + 0x0C), 3u); /* PVU, RVU */
    run_us(150);                           /* 5 LSI cycles at 32 kHz: 156 us */
    assert_int_equal(rd(IWDG + 0x0C), 3u);
    run_us(10);
    assert_int_equal(rd(IWDG + 0x0C), 0u);
    wr(IWDG + 0x00, 0xAAAA); /* reload: (2203 + 1) * 32 / 32 kHz = 2.204 s */
    assert_int_equal(twin_iwdg_timeout_us(&M), 2204000u);
    run_us(2200000);
    assert_false(M.reset_pending);
    wr(IWDG + 0x00, 0xAAAA);
    run_us(2200000);
    assert_false(M.reset_pending);
    run_us(10000);
    assert_true(M.reset_pending);
    assert_int_equal(M.reset_kind, TWIN_RESET_IWDG);
    twin_mcu_reset(&M, TWIN_RESET_IWDG);
    assert_false(M.iwdg.running);             /* a reset stops it (WDG_SW = 1) */
    assert_true(rd(RCC + 0x74) & (1u << 29)); /* IWDGRSTF */
}

static void test_iwdg_starved(void **state)
{
    (void)state;
    wr(IWDG + 0x00, 0xCCCC); /* 4096 * 4 / 32 kHz = 512 ms */
    M.faults.iwdg_starved = true;
    for (int i = 0; i < 10; i++) {
        wr(IWDG + 0x00, 0xAAAA);
        run_us(100000);
    }
    assert_true(M.reset_pending);
}

static void test_iwdg_hardware_option(void **state)
{
    (void)state;
    M.fl.optcr &= ~(1u << 5); /* WDG_SW = 0 */
    twin_mcu_reset(&M, TWIN_RESET_PIN);
    assert_true(M.iwdg.running);
}

const struct CMUnitTest twin_models_iwdg[] = {
    T(test_iwdg_keys_and_expiry),
    T(test_iwdg_starved),
    T(test_iwdg_hardware_option),
};
const size_t twin_models_iwdg_count = sizeof twin_models_iwdg / sizeof twin_models_iwdg[0];
