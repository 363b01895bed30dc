/* qemu.ld - the qemu-netduinoplus2 application image, linked for slot
 * IMAGE_SLOT (0 = A in flash at 0x08020000, 1 = B in SRAM at 0x20008000:
 * the makefile passes --defsym=IMAGE_SLOT=N), with the STM32F405xG memory
 * map and the common output sections (boards/stm32f4/, on the
 * linker's -L path), as on the real board. Its RAM is 0x20000000..
 * 0x20007FFF (slot B follows). QEMU loads the flash parts as ROM; the two
 * flash configuration sectors stay empty (the slots are RAM, hal_nvm.c). */

STACK_SIZE = 4K;     /* main loop + the tick + the USART interrupt, with margin */
NOINIT_SIZE = 2176;  /* the fault record (36 bytes), the RAM slots (4 + 2 x 1 KiB), the uid block (8) */
IMAGE_HEADER_BYTES = 512;

INCLUDE stm32f405xg-memory.ld
INCLUDE slots.ld

MEMORY
{
    IMAGE (rwx) : ORIGIN = IMAGE_SLOT == 0 ? 0x08020000 : 0x20008000, LENGTH = IMAGE_SLOT == 0 ? 128K : 64K
    RAM (rwx)   : ORIGIN = 0x20000000, LENGTH = 32K
}

__image_slot = ABSOLUTE(IMAGE_SLOT);
ASSERT(IMAGE_SLOT == 0 || IMAGE_SLOT == 1, "IMAGE_SLOT is 0 or 1")
ASSERT(ORIGIN(IMAGE) == (IMAGE_SLOT == 0 ? IMAGE_SLOT_A : IMAGE_SLOT_B), "IMAGE is the slot of slots.ld")
ASSERT(ORIGIN(RAM) + LENGTH(RAM) <= IMAGE_SLOT_B, "the application's RAM ends below slot B")

INCLUDE sections.ld
INCLUDE keep.ld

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
