/* counter_flash.h - the minimum security counter's record
 * (firmware/boot/common/sec_counter.h) on an STM32F405's flash: the region
 * __sec_counter / __sec_counter_size of the board's slots.ld (a sector the
 * firmware never erases), read where it is mapped, programmed a word at a
 * time through flash.c. The bootloader's and the application's
 * (hal_image_min_counter, hal_image_raise_counter). BACKGROUND, the outputs
 * off for a raise (a flash write stalls every fetch for ~16 us a word). */
#ifndef STM32F4_COUNTER_FLASH_H
#define STM32F4_COUNTER_FLASH_H

#include "firmware/boot/common/sec_counter.h"

/* The record's region on this board. */
const sec_counter_flash *stm32f4_counter_flash(void);

#endif
