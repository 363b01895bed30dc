/* counter_ram.h - the minimum security counter's record
 * (firmware/boot/common/sec_counter.h) under QEMU: RAM with flash
 * semantics at __sec_counter (slots.ld, 1 KiB: 128 raises), shared by the
 * bootloader and the application, never erased but by the bootloader's
 * cold start (QEMU restarted: RAM came up zero, as a new chip's flash is
 * erased). BACKGROUND. */
#ifndef QEMU_COUNTER_RAM_H
#define QEMU_COUNTER_RAM_H

#include "firmware/boot/common/sec_counter.h"

const sec_counter_flash *qemu_counter_flash(void);

/* The cold start's erase (the bootloader only). */
void qemu_counter_erase(void);

#endif
