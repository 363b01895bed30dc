/* slots.ld - the qemu-netduinoplus2's memory beyond the application's
 * RAM: what is flash on the reference board is RAM with flash semantics
 * here (ram_flash.c: QEMU loads the flash as ROM and models no flash
 * interface), at fixed addresses both images share. QEMU keeps SRAM
 * across its system reset, not across a restart (then it is zero: the
 * bootloader erases it all on a cold start, as new flash, and copies the
 * factory image from its staging ROM into slot A). Included by the
 * application's script (qemu.ld) and the bootloader's (boot/boot.ld).
 * Addresses only, no sections: nothing here counts as the firmware's RAM.
 *
 *   0x20000000  16 KiB  the application's RAM (qemu.ld)
 *   0x20004000  64 KiB  slot B
 *   0x20014000   4 KiB  the configuration slots (hal_nvm.c; 4 + 2 x 1 KiB)
 *   0x20015000   1 KiB  the minimum security counter's record (counter_ram.c)
 *   0x20016000  24 KiB  the coefficient-set slots (hal_cset_nvm.c; 2 x 10.5 KiB + 4)
 *   0x2001C000  16 KiB  the bootloader's RAM, the adapter's and the watchdog's
 *                       blocks, the shared block (boot/boot.ld, keep.ld)
 *   0x20020000  64 KiB  slot A (QEMU's SRAM is 192 KiB)
 *   0x08020000 128 KiB  (ROM) the factory image's staging: make qemu loads
 *                       feeder-factory.bin there, the bootloader copies it
 *                       into slot A on a cold start (the factory's flashing) */
IMAGE_SLOT_A = 0x20020000;
IMAGE_SLOT_A_SIZE = 64K;
IMAGE_SLOT_B = 0x20004000;
IMAGE_SLOT_B_SIZE = 64K;
__image_slot_a = IMAGE_SLOT_A;
__image_slot_b = IMAGE_SLOT_B;
__image_slot_a_size = IMAGE_SLOT_A_SIZE;
__image_slot_b_size = IMAGE_SLOT_B_SIZE;
__qemu_nvm = 0x20014000;
__qemu_nvm_size = 4K;
__sec_counter = 0x20015000;
__sec_counter_size = 1K;
__qemu_cset = 0x20016000;
__qemu_cset_size = 24K;
__factory_staging = 0x08020000;
__factory_staging_size = 128K;
ASSERT(__qemu_cset + __qemu_cset_size <= 0x2001C000, "the emulated flash ends below the bootloader's RAM")
ASSERT(IMAGE_SLOT_B + IMAGE_SLOT_B_SIZE <= __qemu_nvm, "slot B ends below the emulated flash")
