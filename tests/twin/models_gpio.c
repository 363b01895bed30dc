/* models_gpio.c - GPIO (RM0090 section 8): modes, BSRR, IDR from the
 * pins and the pulls, the lock sequence. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void test_gpio(void **state)
{
    (void)state;
    wr(RCC + 0x30, 0x7u);
    assert_int_equal(rd(GPIOA + 0x00), 0xA8000000u);
    assert_int_equal(rd(GPIOA + 0x0C), 0x64000000u);
    assert_int_equal(rd(GPIOB + 0x00), 0x00000280u);
    assert_int_equal(rd(GPIOB + 0x08), 0x000000C0u);
    assert_int_equal(rd(GPIOB + 0x0C), 0x00000100u);
    assert_int_equal(rd(GPIOC + 0x00), 0);
    wr(GPIOC + 0x00, 1u << 12); /* PC6 output */
    wr(GPIOC + 0x18, 1u << 6);
    assert_int_equal(rd(GPIOC + 0x14), 1u << 6);
    assert_true(rd(GPIOC + 0x10) & (1u << 6));
    wr(GPIOC + 0x18, (1u << 6) | (1u << 22)); /* set and reset: set wins */
    assert_int_equal(rd(GPIOC + 0x14), 1u << 6);
    twin_mcu_write(&M, GPIOC + 0x1A, 2, 1u << 6); /* half-word BSRR: reset */
    assert_int_equal(rd(GPIOC + 0x14), 0);
    assert_int_equal(rd(GPIOC + 0x18), 0); /* BSRR reads 0 */
    wr(GPIOC + 0x0C, 1u << 2);             /* PC1 pull-up */
    assert_true(rd(GPIOC + 0x10) & (1u << 1));
    ext_pin[2][1] = 0; /* driven low from outside */
    assert_false(rd(GPIOC + 0x10) & (1u << 1));
    wr(GPIOC + 0x00, (1u << 12) | (3u << 2)); /* PC1 analog: IDR 0 */
    ext_pin[2][1] = 1;
    assert_false(rd(GPIOC + 0x10) & (1u << 1));
    /* LCKR: 1, 0, 1, read, read locks PC6 */
    wr(GPIOC + 0x1C, (1u << 16) | (1u << 6));
    wr(GPIOC + 0x1C, 1u << 6);
    wr(GPIOC + 0x1C, (1u << 16) | (1u << 6));
    (void)rd(GPIOC + 0x1C);
    assert_true(rd(GPIOC + 0x1C) & (1u << 16));
    wr(GPIOC + 0x00, 0);
    assert_int_equal(rd(GPIOC + 0x00), 1u << 12); /* PC6's mode kept, PC1's changed */
}

const struct CMUnitTest twin_models_gpio[] = {
    T(test_gpio),
};
const size_t twin_models_gpio_count = sizeof twin_models_gpio / sizeof twin_models_gpio[0];
