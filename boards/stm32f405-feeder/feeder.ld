/* feeder.ld - the stm32f405-feeder application image, linked for slot
 * IMAGE_SLOT (0 = A, sector 5; 1 = B, sector 6: the makefile passes
 * --defsym=IMAGE_SLOT=N), with the STM32F405xG memory map and the common
 * output sections (boards/stm32f4/, on the linker's -L path). */

STACK_SIZE = 6K;     /* main loop (a signature check: 2.5 KiB) + the tick + one CAN interrupt, with margin */
NOINIT_SIZE = 64;    /* the fault record */
IMAGE_HEADER_BYTES = 512;

INCLUDE stm32f405xg-memory.ld
INCLUDE slots.ld

MEMORY
{
    IMAGE (rx) : ORIGIN = IMAGE_SLOT == 0 ? 0x08020000 : 0x08040000, LENGTH = 128K
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 128K - 64   /* up to the shared block */
}

__image_slot = ABSOLUTE(IMAGE_SLOT);
ASSERT(IMAGE_SLOT == 0 || IMAGE_SLOT == 1, "IMAGE_SLOT is 0 or 1")
ASSERT(ORIGIN(IMAGE) == (IMAGE_SLOT == 0 ? IMAGE_SLOT_A : IMAGE_SLOT_B) && LENGTH(IMAGE) == IMAGE_SLOT_SIZE,
       "IMAGE is the slot of slots.ld")

INCLUDE sections.ld
