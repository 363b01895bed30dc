/* qemu.ld - the qemu-netduinoplus2 application image, linked for slot
 * IMAGE_SLOT (0 = A at 0x20020000, 1 = B at 0x20004000, both SRAM written
 * with flash semantics: the makefile passes --defsym=IMAGE_SLOT=N), with
 * the STM32F405xG memory map and the common output sections
 * (boards/stm32f4/, on the linker's -L path), as on the real board. Its
 * RAM is 0x20000000..0x20003FFF, the budget's 16 KiB (slot B follows; the
 * rest of the memory map: slots.ld). */

STACK_SIZE = 6K;     /* main loop (a signature check: 2.5 KiB) + the tick + the USART interrupt, with margin */
NOINIT_SIZE = 64;    /* the fault record (36 bytes) and the uid block (8) */
IMAGE_HEADER_BYTES = 512;

INCLUDE stm32f405xg-memory.ld
INCLUDE slots.ld

MEMORY
{
    IMAGE (rwx) : ORIGIN = IMAGE_SLOT == 0 ? 0x20020000 : 0x20004000, LENGTH = 64K
    RAM (rwx)   : ORIGIN = 0x20000000, LENGTH = 16K
}

__image_slot = ABSOLUTE(IMAGE_SLOT);
ASSERT(IMAGE_SLOT == 0 || IMAGE_SLOT == 1, "IMAGE_SLOT is 0 or 1")
ASSERT(ORIGIN(IMAGE) == (IMAGE_SLOT == 0 ? IMAGE_SLOT_A : IMAGE_SLOT_B), "IMAGE is the slot of slots.ld")
ASSERT(ORIGIN(RAM) + LENGTH(RAM) <= IMAGE_SLOT_B, "the application's RAM ends below slot B")

INCLUDE sections.ld
INCLUDE keep.ld
