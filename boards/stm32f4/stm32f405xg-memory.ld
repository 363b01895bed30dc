/* stm32f405xg-memory.ld - memory map of the STM32F405xG (1 MiB flash,
 * 128 KiB SRAM1+SRAM2 contiguous at 0x20000000; RM0090 2.3 and 3.3,
 * Table 5: sectors 0..3 are 16 KiB, 4 is 64 KiB, 5..11 are 128 KiB), and
 * what every image on it shares:
 *   sector 0        0x08000000  16 KiB  the bootloader (boards/<board>/boot/),
 *                   0x08003FC0  64 B    its last 64 bytes: its key block
 *                                       (firmware/boot/common/boot_key.h)
 *   sectors 1, 2    0x08004000  32 KiB  the two hal_nvm slots (configuration)
 *   sectors 3, 4    0x0800C000  80 KiB  the two hal_cset_nvm slots
 *   from sector 5   0x08020000          the application slots (the board's
 *                                       slots.ld: IMAGE_SLOT_A/_B, sizes)
 *   SRAM 0x2001FFC0 64 bytes            the shared block (boot_shared.h)
 * A board's script includes this, its slots.ld, defines the regions IMAGE
 * (the code: a slot, or sector 0 for the bootloader) and RAM, STACK_SIZE,
 * NOINIT_SIZE, IMAGE_HEADER_BYTES (512 for an application, 0 for the
 * bootloader), then includes sections.ld. The 64 KiB CCM RAM at
 * 0x10000000 is not used (no DMA, and an emulator may not model it). */

MEMORY
{
    FLASH_BOOT (rx) : ORIGIN = 0x08000000, LENGTH = 16K - 64
    FLASH_BOOT_KEY (r) : ORIGIN = 0x08003FC0, LENGTH = 64
    FLASH_CFG (r)   : ORIGIN = 0x08004000, LENGTH = 32K
    FLASH_CSET (r)  : ORIGIN = 0x0800C000, LENGTH = 80K
}

/* The bootloader's key block (boot_key.h): the application reads the key
 * every image must be signed with there. */
__boot_key = ORIGIN(FLASH_BOOT_KEY);

/* The configuration slots (boards/stm32f4/nvm.c): one sector each. */
__nvm_slot0 = ORIGIN(FLASH_CFG);
__nvm_slot1 = ORIGIN(FLASH_CFG) + 16K;
__nvm_slot_size = 16K;

/* The coefficient-set slots (boards/stm32f4/cset_nvm.c): sector 3
 * (16 KiB) and sector 4 (64 KiB); both used up to the smaller size. */
feeder_cset_slot0 = ORIGIN(FLASH_CSET);
feeder_cset_slot1 = ORIGIN(FLASH_CSET) + 16K;
feeder_cset_slot_size = 16K;

/* The chip's SRAM and the shared block at its top: the RAM region of
 * every image ends at or below it. */
__sram_start = 0x20000000;
__sram_end = 0x20020000;
__boot_shared = __sram_end - 64;

/* nvm.c assumes the slots are sectors 1 and 2 exactly. */
ASSERT(ORIGIN(FLASH_CFG) == 0x08004000 && LENGTH(FLASH_CFG) == 32K,
       "configuration slots must be flash sectors 1 and 2")
ASSERT(ORIGIN(FLASH_CSET) == 0x0800C000 && LENGTH(FLASH_CSET) == 80K,
       "coefficient-set slots must be flash sectors 3 and 4")
