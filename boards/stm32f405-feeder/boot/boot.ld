/* boot.ld - the stm32f405-feeder bootloader: flash sector 0, its RAM at
 * the top of the SRAM below the shared block (so it never touches the
 * application's .noinit at the bottom: the fault record survives it). */

STACK_SIZE = 4K;     /* the signature check: ed25519_verify_final 2 024 B, its callers and the interrupts */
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

/* the key block (boards/stm32f4/boot_key_block.c) at __boot_key */
SECTIONS
{
    .boot_key :
    {
        KEEP(*(.boot_key))
    } > FLASH_BOOT_KEY
}
ASSERT(SIZEOF(.boot_key) == 64 && ADDR(.boot_key) == __boot_key, "the key block fills the last 64 bytes of sector 0")
