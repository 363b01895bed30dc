/* counter_flash.c - see counter_flash.h. */
#include "boards/stm32f4/counter_flash.h"

#include <stddef.h>
#include <stdint.h>

#include "boards/stm32f4/flash.h"
#include "boards/stm32f4/regs_flash.h"

/* slots.ld's */
extern const uint8_t __sec_counter[], __sec_counter_size[];

static const stm32f4_flash flash = {.regs = STM32F4_FLASH_REGS, .mem = STM32F4_FLASH_MEM_BASE};

static int c_read(void *ctx, uint32_t off, uint32_t *word)
{
    (void)ctx;
    const volatile uint8_t *p = __sec_counter + off;
    *word = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
    return 0;
}

static int c_program(void *ctx, uint32_t off, uint32_t word)
{
    (void)ctx;
    const uint8_t b[4] = {(uint8_t)word, (uint8_t)(word >> 8), (uint8_t)(word >> 16), (uint8_t)(word >> 24)};
    return stm32f4_flash_program(&flash, (uint32_t)(uintptr_t)__sec_counter - STM32F4_FLASH_MEM_BASE + off, b, 4);
}

const sec_counter_flash *stm32f4_counter_flash(void)
{
    static sec_counter_flash f;
    f = (sec_counter_flash){
        .ctx = NULL, .bytes = (uint32_t)(uintptr_t)__sec_counter_size, .read = c_read, .program = c_program};
    return &f;
}
