/* qemu.ld - the qemu-netduinoplus2 image: the STM32F405xG memory map and
 * the common output sections (boards/stm32f4-common/, on the linker's -L
 * path), as on the real board. QEMU loads the flash parts as ROM; the two
 * flash configuration sectors stay empty (the slots are RAM, hal_nvm.c). */

STACK_SIZE = 4K;     /* main loop + the tick + the USART interrupt, with margin */
NOINIT_SIZE = 2176;  /* the fault record (36 bytes) and the RAM slots (4 + 2 x 1 KiB) */

INCLUDE stm32f405xg-memory.ld
INCLUDE sections.ld

/* The coefficient-set slots (hal_cset_nvm.c): the flash sectors 3 and 4
 * of the real board, emulated in RAM as the configuration slots are, but
 * in the SRAM QEMU models beyond the chip's 128 KiB (its STM32F405.sram is
 * 192 KiB at 0x20000000): emulated flash, not the firmware's RAM, so the
 * RAM budget (check-budget.sh: 0x20000000..0x2001FFFF) stays the
 * product's. NOLOAD and never zeroed by the start-up code: a set survives
 * a system reset, not a restart of QEMU. */
MEMORY
{
    QEMU_CSET (rw) : ORIGIN = 0x20020000, LENGTH = 64K
}
SECTIONS
{
    .cset_slots (NOLOAD) : ALIGN(8)
    {
        KEEP(*(.cset_slots))
    } > QEMU_CSET
}
