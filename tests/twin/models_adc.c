/* models_adc.c - ADC1's injected group (RM0090 section 13): the
 * sequence triggered by TIM1's TRGO, its timing and order, short
 * sequences, a stuck trigger and the modes no model implements. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void adc_setup(uint32_t jsqr, bool scan)
{
    clocks_168();
    wr(RCC + 0x44, 1u << 8);
    wr(ADC1 + 0x304, 1u << 16); /* ADCCLK = PCLK2 / 4 = 21 MHz */
    wr(ADC1 + 0x04, (scan ? (1u << 8) : 0u) | (1u << 7));
    wr(ADC1 + 0x0C, (1u << 0) | (1u << 3) | (1u << 6)); /* channels 10..12: 15 cycles */
    wr(ADC1 + 0x38, jsqr);
    wr(ADC1 + 0x08, (1u << 16) | 1u); /* JEXTSEL TIM1 TRGO, ADON */
    run_us(10);
    wr(ADC1 + 0x08, rd(ADC1 + 0x08) | (1u << 20)); /* JEXTEN rising */
}

static void test_adc_injected_sequence(void **state)
{
    (void)state;
    assert_int_equal(M.adc.htr, 0xFFFu);
    adc_setup((3u << 20) | 12u | (10u << 5) | (11u << 10) | (12u << 15), true);
    assert_int_equal(rd(ADC1 + 0x00), 0);
    twin_adc_trigger(&M, 1);
    assert_true(rd(ADC1 + 0x00) & (1u << 3)); /* JSTRT */
    /* 2 + 4 x (15 + 12) ADCCLK at 21 MHz = 5.24 us */
    run_us(5.2);
    assert_false(rd(ADC1 + 0x00) & (1u << 2));
    twin_adc_trigger(&M, 1); /* during the sequence: ignored */
    assert_int_equal(M.adc.triggers_ignored, 1u);
    run_us(0.1);
    assert_true(rd(ADC1 + 0x00) & (1u << 2)); /* JEOC */
    assert_int_equal(rd(ADC1 + 0x3C), 1200u); /* JDR1..4 = channels 12, 10, 11, 12 */
    assert_int_equal(rd(ADC1 + 0x40), 1000u);
    assert_int_equal(rd(ADC1 + 0x44), 1100u);
    assert_int_equal(rd(ADC1 + 0x48), 1200u);
    assert_true(M.core.level[TWIN_IRQ_ADC]);   /* JEOCIE */
    wr(ADC1 + 0x00, ~((1u << 2) | (1u << 3))); /* rc_w0 */
    assert_false(M.core.level[TWIN_IRQ_ADC]);
    /* the offset is subtracted, sign-extended */
    wr(ADC1 + 0x14, 1300);
    twin_adc_trigger(&M, 1);
    run_us(6);
    assert_int_equal(rd(ADC1 + 0x3C), 0xFF9Cu); /* 1200 - 1300 = -100 */
}

static void test_adc_short_sequences(void **state)
{
    (void)state;
    /* JL = 1: JSQ3, JSQ4 into JDR1, JDR2 */
    adc_setup((1u << 20) | 5u | (6u << 5) | (11u << 10) | (12u << 15), true);
    twin_adc_trigger(&M, 1);
    run_us(6);
    assert_int_equal(rd(ADC1 + 0x3C), 1100u);
    assert_int_equal(rd(ADC1 + 0x40), 1200u);
    /* without SCAN one conversion: the first of the sequence */
    wr(ADC1 + 0x04, 1u << 7);
    wr(ADC1 + 0x00, 0);
    analog_value[11] = 777;
    twin_adc_trigger(&M, 1);
    run_us(3);
    assert_true(rd(ADC1 + 0x00) & (1u << 2));
    assert_int_equal(rd(ADC1 + 0x3C), 777u);
}

static void test_adc_stuck_and_unmodelled(void **state)
{
    (void)state;
    adc_setup((3u << 20) | 12u | (10u << 5) | (11u << 10) | (12u << 15), true);
    M.faults.adc_trigger_stuck = true;
    twin_adc_trigger(&M, 1);
    run_us(10);
    assert_false(rd(ADC1 + 0x00) & (1u << 2));
    wr(ADC1 + 0x08, rd(ADC1 + 0x08) | (1u << 30)); /* SWSTART: the regular group */
    assert_true(M.stopped);
}

const struct CMUnitTest twin_models_adc[] = {
    T(test_adc_injected_sequence),
    T(test_adc_short_sequences),
    T(test_adc_stuck_and_unmodelled),
};
const size_t twin_models_adc_count = sizeof twin_models_adc / sizeof twin_models_adc[0];
