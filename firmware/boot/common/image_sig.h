/* image_sig.h - an image's signature (hal/hal_image.h, format 2): what
 * is signed, the check, the key id. One definition for the update writer
 * (before it programs the commit words), the bootloader (before it starts
 * an image), the boards' image HALs and mkimage's own check.
 *
 * The signed message: the header block's bytes 0..255 (every field, and
 * the erased rest of the signed part), then the body, bytes
 * [HAL_IMAGE_HEADER_BYTES, length). Not signed: the state words and the
 * rest of bytes 256..511, the signature itself at 448..511.
 *
 * The key id: the first HAL_IMAGE_KEY_ID_BYTES (8) bytes of SHA-512 of the
 * 32-byte public key, in the header (the signer's) and in DeviceInfo (the
 * board's), so a host tells a file for another key before it sends it.
 * Not a security check: the signature is.
 *
 * Contexts: any but TICK. boot_signature_ok reads the image once through
 * read, in IMAGE_SIG_CHUNK-byte pieces (a stack buffer), and runs the
 * verifier (firmware/base/ed25519.h): about 12 900 Cortex-M4 instructions
 * per 128 bytes plus 2.4 million, 44 ms for 48 KiB at 168 MHz; stack about
 * 2.5 KiB (ed25519_verify_final's 2 024 bytes, the 304-byte context, the
 * buffer). No allocation. */
#ifndef BOOT_IMAGE_SIG_H
#define BOOT_IMAGE_SIG_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_image.h"

enum { IMAGE_SIG_CHUNK = 128 };

/* Reads len bytes of the image from offset off into buf: 0, or -1. */
typedef int (*image_sig_read)(void *ctx, uint32_t off, void *buf, uint32_t len);

/* Whether the image of length bytes (the header's, already checked to be
 * within the slot and at least HAL_IMAGE_HEADER_BYTES + 8) read through
 * read carries a valid Ed25519 signature by pub over its signed bytes.
 * false too if a read fails or pub is NULL. */
bool image_signature_ok(image_sig_read read, void *ctx, uint32_t length, const uint8_t *pub);

/* The same over mapped memory image[0..length). */
bool image_signature_ok_mem(const uint8_t *image, uint32_t length, const uint8_t *pub);

/* The key id of the public key pub (32 bytes) into id (8 bytes). */
void image_key_id(const uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES], uint8_t id[HAL_IMAGE_KEY_ID_BYTES]);

#endif
