/* boot.ld - the stm32f405-feeder bootloader: flash sector 0, its RAM at
 * the top of the SRAM below the shared block (so it never touches the
 * application's .noinit at the bottom: the fault record survives it). */

STACK_SIZE = 2K;
NOINIT_SIZE = 64;    /* its own fault record */
IMAGE_HEADER_BYTES = 0;

INCLUDE stm32f405xg-memory.ld
INCLUDE slots.ld

MEMORY
{
    RAM (rwx) : ORIGIN = 0x2001C000, LENGTH = 16K - 64
}
REGION_ALIAS("IMAGE", FLASH_BOOT);

INCLUDE sections.ld
