/* boot.ld - the qemu-netduinoplus2 bootloader: flash sector 0, its RAM at
 * the top of the SRAM below the shared block, above slot B (so it never
 * touches the application's .noinit, the fault record and the RAM
 * configuration slots, nor slot B but through its driver). */

STACK_SIZE = 2K;
NOINIT_SIZE = 64;    /* its own fault record */
IMAGE_HEADER_BYTES = 0;

INCLUDE stm32f405xg-memory.ld
INCLUDE slots.ld

MEMORY
{
    RAM (rwx) : ORIGIN = 0x2001C000, LENGTH = 16K - 128   /* below keep.ld and the shared block */
}
REGION_ALIAS("IMAGE", FLASH_BOOT);

INCLUDE sections.ld
INCLUDE keep.ld
ASSERT(ORIGIN(RAM) >= IMAGE_SLOT_B + IMAGE_SLOT_B_SIZE, "the bootloader's RAM is above slot B")
