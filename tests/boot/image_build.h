/* image_build.h - test images for the boot core's tests: a slot's bytes
 * built as mkimage and the update writer would leave them, signed by
 * OpenSSL (libcrypto, an implementation independent of the board's
 * verifier) with one of two fixed test keys: RFC 8032 7.1's TEST 1 and
 * TEST 2 secret keys, public test vectors, never a product's key.
 * Header-only (static functions), for tests/boot/test_*.c and the boot
 * fuzz harness; link -lcrypto. */
#ifndef TESTS_BOOT_IMAGE_BUILD_H
#define TESTS_BOOT_IMAGE_BUILD_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <openssl/evp.h>

#include "firmware/base/crc32.h"
#include "firmware/boot/common/image.h"
#include "firmware/boot/common/image_sig.h"

enum { TB_KEY_A = 0, TB_KEY_B = 1, TB_KEYS = 2 };

/* RFC 8032, 7.1: TEST 1 and TEST 2's secret keys */
static const uint8_t TB_SECRET[TB_KEYS][32] = {
    {0x9d, 0x61, 0xb1, 0x9d, 0xef, 0xfd, 0x5a, 0x60, 0xba, 0x84, 0x4a, 0xf4, 0x92, 0xec, 0x2c, 0xc4,
     0x44, 0x49, 0xc5, 0x69, 0x7b, 0x32, 0x69, 0x19, 0x70, 0x3b, 0xac, 0x03, 0x1c, 0xae, 0x7f, 0x60},
    {0x4c, 0xcd, 0x08, 0x9b, 0x28, 0xff, 0x96, 0xda, 0x9d, 0xb6, 0xc3, 0x46, 0xec, 0x11, 0x4e, 0x0f,
     0x5b, 0x8a, 0x31, 0x9f, 0x35, 0xab, 0xa6, 0x24, 0xda, 0x8c, 0xf6, 0xed, 0x4f, 0xb8, 0xa6, 0xfb},
};

static inline void tb_put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) {
        p[i] = (uint8_t)(v >> (8 * i));
    }
}

static uint32_t tb_rng_state = 12345u;
static inline uint32_t tb_rand(void)
{
    /* xorshift32: reproducible */
    uint32_t x = tb_rng_state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return tb_rng_state = x;
}

static inline EVP_PKEY *tb_key(unsigned k)
{
    static EVP_PKEY *keys[TB_KEYS];
    if (!keys[k]) {
        keys[k] = EVP_PKEY_new_raw_private_key(EVP_PKEY_ED25519, NULL, TB_SECRET[k], 32);
        if (!keys[k]) {
            fprintf(stderr, "image_build.h: OpenSSL refused a test key\n");
            abort();
        }
    }
    return keys[k];
}

/* The public key of test key k (32 bytes, static). */
static inline const uint8_t *tb_pub(unsigned k)
{
    static uint8_t pub[TB_KEYS][32];
    size_t n = 32;
    if (EVP_PKEY_get_raw_public_key(tb_key(k), pub[k], &n) != 1 || n != 32) {
        abort();
    }
    return pub[k];
}

/* Signs the image img (its header's length) with test key k: key id,
 * public key, header CRC, then the signature over the signed bytes
 * (hal_image.h), made by OpenSSL. */
static inline void tb_sign(uint8_t *img, unsigned k)
{
    uint32_t len = (uint32_t)img[28] | (uint32_t)img[29] << 8 | (uint32_t)img[30] << 16 | (uint32_t)img[31] << 24;
    image_key_id(tb_pub(k), img + BOOT_OFF_KEY_ID);
    memcpy(img + HAL_IMAGE_OFF_PUBLIC_KEY, tb_pub(k), 32);
    tb_put32(img + BOOT_OFF_HEADER_CRC, crc32_update(0, img, BOOT_HEADER_CRC_BYTES));
    static uint8_t msg[1u << 20];
    memcpy(msg, img, HAL_IMAGE_SIGNED_HEADER);
    memcpy(msg + HAL_IMAGE_SIGNED_HEADER, img + HAL_IMAGE_HEADER_BYTES, len - HAL_IMAGE_HEADER_BYTES);
    EVP_MD_CTX *m = EVP_MD_CTX_new();
    size_t n = 64;
    if (!m || EVP_DigestSignInit(m, NULL, NULL, NULL, tb_key(k)) != 1 ||
        EVP_DigestSign(m, img + HAL_IMAGE_OFF_SIGNATURE, &n, msg,
                       HAL_IMAGE_SIGNED_HEADER + len - HAL_IMAGE_HEADER_BYTES) != 1 ||
        n != 64) {
        fprintf(stderr, "image_build.h: OpenSSL could not sign\n");
        abort();
    }
    EVP_MD_CTX_free(m);
}

/* The image file's bytes of an image linked for slot at addr, of length
 * bytes (header block included; a multiple of 4), a random body, the
 * security counter given: header fields filled, the rest of the header
 * block erased, signed by test key k. */
static inline void tb_build_signed(uint8_t *img, uint32_t length, uint32_t board, unsigned slot, uint32_t addr,
                                   const char *version, uint32_t counter, unsigned k)
{
    memset(img, 0xFF, HAL_IMAGE_HEADER_BYTES);
    for (uint32_t i = HAL_IMAGE_HEADER_BYTES; i < length; i++) {
        img[i] = (uint8_t)tb_rand();
    }
    tb_put32(img + 0, HAL_IMAGE_MAGIC);
    img[4] = HAL_IMAGE_FORMAT & 0xFF;
    img[5] = 0;
    img[6] = HAL_IMAGE_HEADER_BYTES & 0xFF;
    img[7] = HAL_IMAGE_HEADER_BYTES >> 8;
    tb_put32(img + 8, board);
    memset(img + 12, 0, HAL_IMAGE_VERSION_BYTES);
    memcpy(img + 12, version, strlen(version));
    tb_put32(img + 28, length);
    tb_put32(img + 32, crc32_update(0, img + HAL_IMAGE_HEADER_BYTES, length - HAL_IMAGE_HEADER_BYTES));
    tb_put32(img + 36, slot);
    tb_put32(img + 40, addr);
    tb_put32(img + BOOT_OFF_SECURITY_COUNTER, counter);
    tb_sign(img, k);
}

/* The same with counter 0 and test key A. */
static inline void tb_build_file(uint8_t *img, uint32_t length, uint32_t board, unsigned slot, uint32_t addr,
                                 const char *version)
{
    tb_build_signed(img, length, board, slot, addr, version, 0, TB_KEY_A);
}

/* Recomputes the header CRC only (after a test changed a field on
 * purpose): the signature no longer holds. */
static inline void tb_reseal(uint8_t *img)
{
    tb_put32(img + BOOT_OFF_HEADER_CRC, crc32_update(0, img, BOOT_HEADER_CRC_BYTES));
}

static inline void tb_commit(uint8_t *slot_mem, uint32_t commit)
{
    tb_put32(slot_mem + HAL_IMAGE_OFF_COMMIT, commit);
    tb_put32(slot_mem + HAL_IMAGE_OFF_COMMIT_CHECK, ~commit);
}

#endif
