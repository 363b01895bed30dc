/* stm32f405xg-memory.ld - memory map of the STM32F405xG (1 MiB flash,
 * 128 KiB SRAM1+SRAM2 contiguous at 0x20000000; RM0090 2.3 and 3.3,
 * Table 5: sectors 0..3 are 16 KiB, 4 is 64 KiB, 5..11 are 128 KiB).
 *
 * Flash is cut in four so that nothing is ever linked into the
 * configuration or the coefficient-set sectors (issue 10's final layout:
 * sector 0 bootloader, 1-2 configuration, 3-4 coefficient sets, 5 and 6
 * application slots A and B; today the application runs from sector 5 on):
 *   FLASH_S0   sector 0        vector table and early code (.text.early)
 *   FLASH_CFG  sectors 1 and 2 the two hal_nvm slots (no sections)
 *   FLASH_CSET sectors 3 and 4 the two hal_cset_nvm slots (no sections)
 *   FLASH      sectors 5..11   the rest of the code and constants
 * The 64 KiB CCM RAM at 0x10000000 is not used (no DMA, and an emulator
 * may not model it). */

MEMORY
{
    FLASH_S0  (rx)  : ORIGIN = 0x08000000, LENGTH = 16K
    FLASH_CFG (r)   : ORIGIN = 0x08004000, LENGTH = 32K
    FLASH_CSET (r)  : ORIGIN = 0x0800C000, LENGTH = 80K
    FLASH     (rx)  : ORIGIN = 0x08020000, LENGTH = 1024K - 128K
    RAM       (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

/* The configuration slots (boards/stm32f4-common/nvm.c): one sector each. */
__nvm_slot0 = ORIGIN(FLASH_CFG);
__nvm_slot1 = ORIGIN(FLASH_CFG) + 16K;
__nvm_slot_size = 16K;

/* The coefficient-set slots (boards/stm32f4-common/cset_nvm.c): sector 3
 * (16 KiB) and sector 4 (64 KiB); both used up to the smaller size. */
feeder_cset_slot0 = ORIGIN(FLASH_CSET);
feeder_cset_slot1 = ORIGIN(FLASH_CSET) + 16K;
feeder_cset_slot_size = 16K;

__ram_start = ORIGIN(RAM);
__ram_end = ORIGIN(RAM) + LENGTH(RAM);

/* nvm.c assumes the slots are sectors 1 and 2 exactly. */
ASSERT(ORIGIN(FLASH_CFG) == 0x08004000 && LENGTH(FLASH_CFG) == 32K,
       "configuration slots must be flash sectors 1 and 2")
ASSERT(ORIGIN(FLASH_CSET) == 0x0800C000 && LENGTH(FLASH_CSET) == 80K,
       "coefficient-set slots must be flash sectors 3 and 4")
ASSERT(ORIGIN(FLASH) == ORIGIN(FLASH_CSET) + LENGTH(FLASH_CSET),
       "code must start at sector 5")
