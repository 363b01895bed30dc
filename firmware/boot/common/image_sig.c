/* image_sig.c - see image_sig.h. */
#include "firmware/boot/common/image_sig.h"

#include "firmware/base/ed25519.h"
#include "firmware/base/sha512.h"

/* The signed bytes [from, to) of the image into the verifier, in chunks.
 * false on a read failure. Bounded: the image's length. */
static bool feed(ed25519_verify_ctx *v, image_sig_read read, void *ctx, uint32_t from, uint32_t to)
{
    uint8_t buf[IMAGE_SIG_CHUNK];
    for (uint32_t at = from; at < to; at += IMAGE_SIG_CHUNK) {
        uint32_t n = to - at < IMAGE_SIG_CHUNK ? to - at : IMAGE_SIG_CHUNK;
        if (read(ctx, at, buf, n) != 0) {
            return false;
        }
        ed25519_verify_update(v, buf, n);
    }
    return true;
}

bool image_signature_ok(image_sig_read read, void *ctx, uint32_t length, const uint8_t *pub)
{
    if (pub == 0 || length < HAL_IMAGE_HEADER_BYTES) {
        return false;
    }
    uint8_t sig[HAL_IMAGE_SIGNATURE_BYTES];
    if (read(ctx, HAL_IMAGE_OFF_SIGNATURE, sig, sizeof sig) != 0) {
        return false;
    }
    ed25519_verify_ctx v;
    if (!ed25519_verify_init(&v, sig, pub)) {
        return false; /* refused by its form: nothing to hash */
    }
    if (!feed(&v, read, ctx, 0, HAL_IMAGE_SIGNED_HEADER) || !feed(&v, read, ctx, HAL_IMAGE_HEADER_BYTES, length)) {
        return false;
    }
    return ed25519_verify_final(&v);
}

static int read_mem(void *ctx, uint32_t off, void *buf, uint32_t len)
{
    const uint8_t *src = (const uint8_t *)ctx + off;
    uint8_t *d = buf;
    for (uint32_t i = 0; i < len; i++) {
        d[i] = src[i];
    }
    return 0;
}

bool image_signature_ok_mem(const uint8_t *image, uint32_t length, const uint8_t *pub)
{
    /* (the cast drops const for the callback's context only: read_mem
     * never writes through it) */
    return image_signature_ok(read_mem, (void *)(uintptr_t)image, length, pub);
}

void image_key_id(const uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES], uint8_t id[HAL_IMAGE_KEY_ID_BYTES])
{
    uint8_t d[SHA512_DIGEST_BYTES];
    sha512(pub, HAL_IMAGE_PUBLIC_KEY_BYTES, d);
    for (unsigned i = 0; i < HAL_IMAGE_KEY_ID_BYTES; i++) {
        id[i] = d[i];
    }
}
