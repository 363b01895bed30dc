/* sha512.c - see sha512.h. Written from FIPS 180-4: the constants are
 * the first 64 bits of the fractional parts of the cube roots of the
 * first 80 primes (K) and of the square roots of the first 8 (H0). */
#include "firmware/base/sha512.h"

static const uint64_t K[80] = {
    0x428a2f98d728ae22ull, 0x7137449123ef65cdull, 0xb5c0fbcfec4d3b2full, 0xe9b5dba58189dbbcull, 0x3956c25bf348b538ull,
    0x59f111f1b605d019ull, 0x923f82a4af194f9bull, 0xab1c5ed5da6d8118ull, 0xd807aa98a3030242ull, 0x12835b0145706fbeull,
    0x243185be4ee4b28cull, 0x550c7dc3d5ffb4e2ull, 0x72be5d74f27b896full, 0x80deb1fe3b1696b1ull, 0x9bdc06a725c71235ull,
    0xc19bf174cf692694ull, 0xe49b69c19ef14ad2ull, 0xefbe4786384f25e3ull, 0x0fc19dc68b8cd5b5ull, 0x240ca1cc77ac9c65ull,
    0x2de92c6f592b0275ull, 0x4a7484aa6ea6e483ull, 0x5cb0a9dcbd41fbd4ull, 0x76f988da831153b5ull, 0x983e5152ee66dfabull,
    0xa831c66d2db43210ull, 0xb00327c898fb213full, 0xbf597fc7beef0ee4ull, 0xc6e00bf33da88fc2ull, 0xd5a79147930aa725ull,
    0x06ca6351e003826full, 0x142929670a0e6e70ull, 0x27b70a8546d22ffcull, 0x2e1b21385c26c926ull, 0x4d2c6dfc5ac42aedull,
    0x53380d139d95b3dfull, 0x650a73548baf63deull, 0x766a0abb3c77b2a8ull, 0x81c2c92e47edaee6ull, 0x92722c851482353bull,
    0xa2bfe8a14cf10364ull, 0xa81a664bbc423001ull, 0xc24b8b70d0f89791ull, 0xc76c51a30654be30ull, 0xd192e819d6ef5218ull,
    0xd69906245565a910ull, 0xf40e35855771202aull, 0x106aa07032bbd1b8ull, 0x19a4c116b8d2d0c8ull, 0x1e376c085141ab53ull,
    0x2748774cdf8eeb99ull, 0x34b0bcb5e19b48a8ull, 0x391c0cb3c5c95a63ull, 0x4ed8aa4ae3418acbull, 0x5b9cca4f7763e373ull,
    0x682e6ff3d6b2b8a3ull, 0x748f82ee5defb2fcull, 0x78a5636f43172f60ull, 0x84c87814a1f0ab72ull, 0x8cc702081a6439ecull,
    0x90befffa23631e28ull, 0xa4506cebde82bde9ull, 0xbef9a3f7b2c67915ull, 0xc67178f2e372532bull, 0xca273eceea26619cull,
    0xd186b8c721c0c207ull, 0xeada7dd6cde0eb1eull, 0xf57d4f7fee6ed178ull, 0x06f067aa72176fbaull, 0x0a637dc5a2c898a6ull,
    0x113f9804bef90daeull, 0x1b710b35131c471bull, 0x28db77f523047d84ull, 0x32caab7b40c72493ull, 0x3c9ebe0a15c9bebcull,
    0x431d67c49c100d4cull, 0x4cc5d4becb3e42b6ull, 0x597f299cfc657e2aull, 0x5fcb6fab3ad6faecull, 0x6c44198c4a475817ull,
};

static const uint64_t H0[8] = {
    0x6a09e667f3bcc908ull, 0xbb67ae8584caa73bull, 0x3c6ef372fe94f82bull, 0xa54ff53a5f1d36f1ull,
    0x510e527fade682d1ull, 0x9b05688c2b3e6c1full, 0x1f83d9abfb41bd6bull, 0x5be0cd19137e2179ull,
};

/* The four functions of FIPS 180-4 (4.10 to 4.13) on the two 32-bit
 * halves of a word, as a 32-bit core does them: a 64-bit rotation is two
 * shifts per half, whose bits do not overlap, so each half is one
 * exclusive-or of shifted terms (a shift folds into EOR on Thumb-2). A
 * rotation by 32 + n swaps the halves, then rotates by n. */
static uint64_t pair(uint32_t hi, uint32_t lo)
{
    return (uint64_t)hi << 32 | lo;
}

static uint64_t big_sigma0(uint64_t x) /* ror 28 ^ ror 34 ^ ror 39 */
{
    uint32_t h = (uint32_t)(x >> 32), l = (uint32_t)x;
    return pair(h >> 28 ^ l << 4 ^ l >> 2 ^ h << 30 ^ l >> 7 ^ h << 25,
                l >> 28 ^ h << 4 ^ h >> 2 ^ l << 30 ^ h >> 7 ^ l << 25);
}

static uint64_t big_sigma1(uint64_t x) /* ror 14 ^ ror 18 ^ ror 41 */
{
    uint32_t h = (uint32_t)(x >> 32), l = (uint32_t)x;
    return pair(h >> 14 ^ l << 18 ^ h >> 18 ^ l << 14 ^ l >> 9 ^ h << 23,
                l >> 14 ^ h << 18 ^ l >> 18 ^ h << 14 ^ h >> 9 ^ l << 23);
}

static uint64_t small_sigma0(uint64_t x) /* ror 1 ^ ror 8 ^ shr 7 */
{
    uint32_t h = (uint32_t)(x >> 32), l = (uint32_t)x;
    return pair(h >> 1 ^ l << 31 ^ h >> 8 ^ l << 24 ^ h >> 7, l >> 1 ^ h << 31 ^ l >> 8 ^ h << 24 ^ l >> 7 ^ h << 25);
}

static uint64_t small_sigma1(uint64_t x) /* ror 19 ^ ror 61 ^ shr 6 */
{
    uint32_t h = (uint32_t)(x >> 32), l = (uint32_t)x;
    return pair(h >> 19 ^ l << 13 ^ l >> 29 ^ h << 3 ^ h >> 6, l >> 19 ^ h << 13 ^ h >> 29 ^ l << 3 ^ l >> 6 ^ h << 26);
}

/* Big-endian; written byte by byte, GCC makes it a load and a REV. */
static uint32_t load_be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

/* One block into the chaining value. The message schedule is kept as a
 * ring of 16 words (W[t] overwrites W[t-16]): 128 bytes of stack, not 640.
 * The working variables a..h stay in place while their names move: v[]
 * holds them twice over (v[i] = v[i + 8]), and round t reads a..h as
 * p[0..7] from p = v + (-t mod 8), with no wrap; it writes only the two
 * that change (the new e and a), in both copies. One round of code, and
 * no copying of the other six. */
static void compress(uint64_t h[8], const uint8_t *block)
{
    uint64_t w[16], v[16];
    for (unsigned i = 0; i < 8u; i++) {
        v[i] = v[i + 8u] = h[i];
    }
    for (unsigned t = 0; t < 80u; t++) {
        uint64_t wt;
        if (t < 16u) {
            wt = (uint64_t)load_be32(block + (size_t)8u * t) << 32 | load_be32(block + (size_t)8u * t + 4u);
        } else {
            wt = w[t & 15u] + small_sigma1(w[(t - 2u) & 15u]) + w[(t - 7u) & 15u] + small_sigma0(w[(t - 15u) & 15u]);
        }
        w[t & 15u] = wt;
        unsigned o = (0u - t) & 7u;
        uint64_t *p = v + o;
        uint64_t a = p[0], b = p[1], c = p[2], e = p[4], f = p[5], g = p[6];
        uint64_t t1 = p[7] + big_sigma1(e) + (g ^ (e & (f ^ g))) + K[t] + wt;
        uint64_t t2 = big_sigma0(a) + ((a & b) | (c & (a | b)));
        uint64_t d = p[3] + t1, na = t1 + t2;
        p[3] = v[(o + 11u) & 15u] = d;
        p[7] = v[(o + 15u) & 15u] = na;
    }
    for (unsigned i = 0; i < 8u; i++) {
        h[i] += v[i];
    }
}

void sha512_init(sha512_ctx *ctx)
{
    for (unsigned i = 0; i < 8u; i++) {
        ctx->h[i] = H0[i];
    }
    ctx->bytes = 0;
}

void sha512_update(sha512_ctx *ctx, const void *data, size_t len)
{
    const uint8_t *p = data;
    size_t fill = (size_t)(ctx->bytes % SHA512_BLOCK_BYTES);
    ctx->bytes += len;
    if (fill != 0u) {
        /* complete the partial block first */
        while (len != 0u && fill < SHA512_BLOCK_BYTES) {
            ctx->buf[fill++] = *p++;
            len--;
        }
        if (fill < SHA512_BLOCK_BYTES) {
            return;
        }
        compress(ctx->h, ctx->buf);
    }
    for (; len >= SHA512_BLOCK_BYTES; len -= SHA512_BLOCK_BYTES, p += SHA512_BLOCK_BYTES) {
        compress(ctx->h, p); /* in place: no copy of whole blocks */
    }
    for (size_t i = 0; i < len; i++) {
        ctx->buf[i] = p[i];
    }
}

void sha512_final(sha512_ctx *ctx, uint8_t digest[SHA512_DIGEST_BYTES])
{
    uint64_t bytes = ctx->bytes;
    size_t fill = (size_t)(bytes % SHA512_BLOCK_BYTES);
    /* the padding: 0x80, zeros, then the length in bits as 128 bits big-endian */
    ctx->buf[fill++] = 0x80u;
    if (fill > SHA512_BLOCK_BYTES - 16u) {
        while (fill < SHA512_BLOCK_BYTES) {
            ctx->buf[fill++] = 0;
        }
        compress(ctx->h, ctx->buf);
        fill = 0;
    }
    while (fill < SHA512_BLOCK_BYTES - 16u) {
        ctx->buf[fill++] = 0;
    }
    uint64_t hi = bytes >> 61, lo = bytes << 3;
    for (unsigned i = 0; i < 8u; i++) {
        ctx->buf[SHA512_BLOCK_BYTES - 16u + i] = (uint8_t)(hi >> (56u - 8u * i));
        ctx->buf[SHA512_BLOCK_BYTES - 8u + i] = (uint8_t)(lo >> (56u - 8u * i));
    }
    compress(ctx->h, ctx->buf);
    for (unsigned i = 0; i < SHA512_DIGEST_BYTES; i++) {
        digest[i] = (uint8_t)(ctx->h[i / 8u] >> (56u - 8u * (i % 8u)));
    }
}

void sha512(const void *data, size_t len, uint8_t digest[SHA512_DIGEST_BYTES])
{
    sha512_ctx ctx;
    sha512_init(&ctx);
    sha512_update(&ctx, data, len);
    sha512_final(&ctx, digest);
}
