/* twin_models.c - the model tests' fixture (see twin_models.h). */
#include "tests/twin/twin_models.h"

#include <string.h>

twin_mcu M;
int ext_pin[9][16];
int analog_value[19];

static int pin_drive(void *ctx, unsigned port, unsigned pin)
{
    (void)ctx;
    return ext_pin[port][pin];
}

static int analog(void *ctx, unsigned ch, twin_time t)
{
    (void)ctx;
    (void)t;
    return ch < 19 ? analog_value[ch] : -1;
}

static const twin_board_ops ops = {.pin_drive = pin_drive, .analog = analog};

int twin_models_setup(void **state)
{
    (void)state;
    memset(ext_pin, 0xFF, sizeof ext_pin);
    for (int i = 0; i < 19; i++) {
        analog_value[i] = 100 * i;
    }
    assert_int_equal(twin_mcu_init(&M, &ops, NULL), 0);
    return 0;
}

int twin_models_teardown(void **state)
{
    (void)state;
    twin_mcu_free(&M);
    return 0;
}

uint32_t rd(uint32_t a)
{
    return twin_mcu_read(&M, a, 4);
}

void wr(uint32_t a, uint32_t v)
{
    twin_mcu_write(&M, a, 4, v);
}

void run_us(double us)
{
    twin_mcu_advance(&M, M.now + (twin_time)(us * (double)TWIN_TU_PER_US));
}

/* The feeder's clock set-up, as clock.c does it (RM0090 7.2). */
void clocks_168(void)
{
    wr(RCC + 0x00, rd(RCC) | (1u << 16)); /* HSEON */
    run_us(2100);
    wr(RCC + 0x04, 8u | 336u << 6 | 0u << 16 | 1u << 22 | 7u << 24);
    wr(RCC + 0x00, rd(RCC) | (1u << 24)); /* PLLON */
    run_us(150);
    wr(FLASH_R + 0x00, 5u | (7u << 8));
    wr(RCC + 0x08, (5u << 10) | (4u << 13)); /* APB1 /4, APB2 /2 */
    wr(RCC + 0x08, rd(RCC + 0x08) | 2u);     /* SW = PLL */
}
