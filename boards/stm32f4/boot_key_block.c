/* boot_key_block.c - the bootloader's key block (firmware/boot/common/
 * boot_key.h) in its own section, which the bootloader's linker script
 * places in the last 64 bytes of flash sector 0 (__boot_key): the public
 * key the build embeds (mkimage key-header: the signing key's public half,
 * or BOOT_PUBKEY). Read there by the bootloader and by the application. */
#include "firmware/boot/common/boot_key.h"

#include "boot_key_gen.h" /* generated: $(P_OUT)/key/ */

__attribute__((section(".boot_key"), used)) const boot_key_block boot_key_block_rom = BOOT_KEY_BLOCK_INIT;
