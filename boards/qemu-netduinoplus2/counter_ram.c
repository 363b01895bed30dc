/* counter_ram.c - see counter_ram.h. */
#include "boards/qemu-netduinoplus2/counter_ram.h"

#include <stddef.h>
#include <stdint.h>

#include "boards/qemu-netduinoplus2/ram_flash.h"

extern uint32_t __sec_counter[]; /* slots.ld */
extern const uint8_t __sec_counter_size[];

static uint32_t bytes(void)
{
    return (uint32_t)(uintptr_t)__sec_counter_size;
}

static int c_read(void *ctx, uint32_t off, uint32_t *word)
{
    (void)ctx;
    return ram_flash_read(__sec_counter, bytes(), off, word, 4);
}

static int c_program(void *ctx, uint32_t off, uint32_t word)
{
    (void)ctx;
    return ram_flash_program(__sec_counter, bytes(), off, &word, 4);
}

const sec_counter_flash *qemu_counter_flash(void)
{
    static sec_counter_flash f;
    f = (sec_counter_flash){.ctx = NULL, .bytes = bytes(), .read = c_read, .program = c_program};
    return &f;
}

void qemu_counter_erase(void)
{
    ram_flash_erase(__sec_counter, bytes());
}
