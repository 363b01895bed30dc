/* boot_key.h - the bootloader's key block: the public key a board
 * verifies every image with, built into the bootloader (the build's
 * signing key's public half, or BOOT_PUBKEY) at a fixed address, so that
 * the application, which writes updates too, checks them against the same
 * key: the board's, not its own build's.
 *
 *   stm32f405-feeder, qemu-netduinoplus2: the last 64 bytes of flash
 *   sector 0 (0x08003FC0, __boot_key in stm32f405xg-memory.ld), written
 *   with the bootloader and never by the firmware.
 *
 * Little-endian, 64 bytes:
 *    0  u32 magic       BOOT_KEY_MAGIC
 *    4  u32 algorithm   BOOT_KEY_ED25519
 *    8  u8  pub[32]     the Ed25519 public key (RFC 8032 encoding)
 *   40  u8  key_id[8]   image_key_id(pub): DeviceInfo reports it
 *   48  u32 reserved[3] 0xFFFFFFFF
 *   60  u32 crc         CRC-32 (zlib's) of bytes 0..59
 * Written by host-sim/mkimage (mkimage key-header); read by the boards'
 * hal_image_boot_key and the bootloaders. Header-only: any context. */
#ifndef BOOT_KEY_H
#define BOOT_KEY_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/crc32.h"
#include "hal/hal_image.h"

#define BOOT_KEY_MAGIC   0x5945424Bu /* "KBEY" */
#define BOOT_KEY_ED25519 1u

typedef struct {
    uint32_t magic;
    uint32_t algorithm;
    uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES];
    uint8_t key_id[HAL_IMAGE_KEY_ID_BYTES];
    uint32_t reserved[3];
    uint32_t crc;
} boot_key_block;

_Static_assert(sizeof(boot_key_block) == 64, "the key block is 64 bytes");

/* The block's key if it is whole (magic, algorithm, CRC), else NULL (an
 * erased sector, a damaged block): then nothing verifies. */
static inline const uint8_t *boot_key_of(const boot_key_block *k)
{
    if (k->magic != BOOT_KEY_MAGIC || k->algorithm != BOOT_KEY_ED25519 ||
        crc32_update(0, k, (uint32_t)sizeof *k - 4u) != k->crc) {
        return 0;
    }
    return k->pub;
}

#endif
