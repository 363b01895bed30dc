/* ed25519.c - see ed25519.h. Written from RFC 8032 (sections 5.1.3 and
 * 5.1.7) and the extended-coordinate formulas of Hisil, Wong, Carter and
 * Dawson, "Twisted Edwards curves revisited" (2008), for a = -1.
 *
 * The field GF(p), p = 2^255 - 19: eight 32-bit limbs, radix 2^32, a
 * value held loosely in [0, 2^256) and brought to [0, p) only when
 * encoded. 2^256 = 38 (mod p) folds what carries out of the top. A
 * product is 64 32x32->64 multiply-accumulates (UMLAL on the Cortex-M4)
 * and a fold: compact code, and 83 % of a verify's fixed part. */
#include "firmware/base/ed25519.h"

/* ---- the field ---- */

typedef struct {
    uint32_t w[8]; /* little-endian limbs; the value is sum w[i] 2^(32 i), mod p */
} fe;

/* d = -121665/121666, 2d, sqrt(-1) = 2^((p-1)/4), the base point B
 * (y = 4/5, x even) and y8^2, the square of an order-8 point's y. */
static const fe FE_D2 = {
    {0x26b2f159u, 0xebd69b94u, 0x8283b156u, 0x00e0149au, 0xeef3d130u, 0x198e80f2u, 0x56dffce7u, 0x2406d9dcu}};
static const fe FE_D = {
    {0x135978a3u, 0x75eb4dcau, 0x4141d8abu, 0x00700a4du, 0x7779e898u, 0x8cc74079u, 0x2b6ffe73u, 0x52036ceeu}};
static const fe FE_SQRTM1 = {
    {0x4a0ea0b0u, 0xc4ee1b27u, 0xad2fe478u, 0x2f431806u, 0x3dfbd7a7u, 0x2b4d0099u, 0x4fc1df0bu, 0x2b832480u}};
static const fe FE_BX = {
    {0x8f25d51au, 0xc9562d60u, 0x9525a7b2u, 0x692cc760u, 0xfdd6dc5cu, 0xc0a4e231u, 0xcd6e53feu, 0x216936d3u}};
static const fe FE_BY = {
    {0x66666658u, 0x66666666u, 0x66666666u, 0x66666666u, 0x66666666u, 0x66666666u, 0x66666666u, 0x66666666u}};
static const fe FE_Y8SQ = {
    {0x9c155291u, 0xae479185u, 0xb4f0a103u, 0x6bdf9e34u, 0xba609c05u, 0xc2c2ebc2u, 0x8bd5b257u, 0x76b9125bu}};
/* L = 2^252 + 27742317777372353535851937790883648493, the group order */
static const uint32_t SC_L[8] = {0x5cf5d3edu, 0x5812631au, 0xa2f79cd6u, 0x14def9deu, 0, 0, 0, 0x10000000u};

/* h += c (c < 2^32); returns the carry out of 2^256 (0 or 1). Stops at the
 * first limb that does not carry. */
static uint32_t fe_add_small(fe *h, uint32_t c)
{
    for (unsigned i = 0; i < 8u && c != 0u; i++) {
        uint32_t s = h->w[i] + c;
        c = s < c;
        h->w[i] = s;
    }
    return c;
}

/* h += 38 c: c times 2^256 folded back, until nothing carries out (twice
 * at most: a carry out of the first fold leaves h below 38 c <= 1444). */
static void fe_fold(fe *h, uint32_t c)
{
    while (c != 0u) {
        c = fe_add_small(h, 38u * c);
    }
}

static void fe_add(fe *h, const fe *f, const fe *g)
{
    uint64_t c = 0;
    for (unsigned i = 0; i < 8u; i++) {
        c += (uint64_t)f->w[i] + g->w[i];
        h->w[i] = (uint32_t)c;
        c >>= 32;
    }
    fe_fold(h, (uint32_t)c);
}

/* h = f - g: a borrow out of the top means h holds f - g + 2^256, which is
 * f - g + 38; take 38 off (again if that borrows). */
static void fe_sub(fe *h, const fe *f, const fe *g)
{
    uint32_t b = 0;
    for (unsigned i = 0; i < 8u; i++) {
        uint64_t d = (uint64_t)f->w[i] - g->w[i] - b;
        h->w[i] = (uint32_t)d;
        b = (uint32_t)(d >> 63);
    }
    while (b != 0u) {
        uint32_t s = 38u;
        for (unsigned i = 0; i < 8u && s != 0u; i++) {
            uint32_t v = h->w[i];
            h->w[i] = v - s;
            s = v < s;
        }
        b = s;
    }
}

static void fe_mul(fe *h, const fe *f, const fe *g)
{
    uint32_t t[16];
    for (unsigned i = 0; i < 16u; i++) {
        t[i] = 0;
    }
    for (unsigned i = 0; i < 8u; i++) {
        uint32_t fi = f->w[i], c = 0;
#pragma GCC unroll 8
        for (unsigned j = 0; j < 8u; j++) {
            /* at most (2^32 - 1)^2 + 2 (2^32 - 1) = 2^64 - 1: no overflow */
            uint64_t u = (uint64_t)fi * g->w[j] + t[i + j] + c;
            t[i + j] = (uint32_t)u;
            c = (uint32_t)(u >> 32);
        }
        t[i + 8u] = c;
    }
    uint64_t c = 0;
    for (unsigned i = 0; i < 8u; i++) {
        c += (uint64_t)t[i + 8u] * 38u + t[i];
        h->w[i] = (uint32_t)c;
        c >>= 32;
    }
    fe_fold(h, (uint32_t)c);
}

static void fe_sq(fe *h, const fe *f)
{
    fe_mul(h, f, f);
}

/* h = f^(2^n) g */
static void fe_sqn_mul(fe *h, const fe *f, unsigned n, const fe *g)
{
    fe t = *f;
    while (n-- != 0u) {
        fe_sq(&t, &t);
    }
    fe_mul(h, &t, g);
}

/* a = z^(2^250 - 1), z11 = z^11: the common part of the inverse and of the
 * square root's power (249 squarings, 10 products). a_k = z^(2^k - 1). */
static void fe_pow250(fe *a, fe *z11, const fe *z)
{
    fe z9, a5, a10, a50;
    fe_sqn_mul(&z9, z, 3, z); /* z^9 */
    fe_sq(z11, z);
    fe_mul(z11, z11, &z9);        /* z^11 */
    fe_sqn_mul(&a5, z11, 1, &z9); /* z^22 z^9 = z^31 */
    fe_sqn_mul(&a10, &a5, 5, &a5);
    fe_sqn_mul(a, &a10, 10, &a10); /* a20 */
    fe_sqn_mul(a, a, 20, a);       /* a40 */
    fe_sqn_mul(&a50, a, 10, &a10);
    fe_sqn_mul(a, &a50, 50, &a50); /* a100 */
    fe_sqn_mul(a, a, 100, a);      /* a200 */
    fe_sqn_mul(a, a, 50, &a50);    /* a250 */
}

/* h = 1/z = z^(p - 2) = z^(2^255 - 21) = (z^(2^250 - 1))^(2^5) z^11 */
static void fe_invert(fe *h, const fe *z)
{
    fe a, z11;
    fe_pow250(&a, &z11, z);
    fe_sqn_mul(h, &a, 5, &z11);
}

/* h = z^((p - 5)/8) = z^(2^252 - 3) = (z^(2^250 - 1))^(2^2) z */
static void fe_pow22523(fe *h, const fe *z)
{
    fe a, z11;
    fe_pow250(&a, &z11, z);
    fe_sqn_mul(h, &a, 2, z);
}

/* The canonical encoding: f mod p in [0, p), 32 bytes little-endian. */
static void fe_tobytes(uint8_t s[32], const fe *f)
{
    fe t = *f;
    /* bit 255 is 2^255 = 19 (mod p): fold it; then t < 2^255 + 19 < 2p */
    uint32_t top = t.w[7] >> 31;
    t.w[7] &= 0x7fffffffu;
    (void)fe_add_small(&t, 19u * top);
    /* t >= p exactly when t + 19 reaches 2^255; then t - p = t + 19 - 2^255 */
    fe u = t;
    (void)fe_add_small(&u, 19u);
    if ((u.w[7] >> 31) != 0u) {
        t = u;
        t.w[7] &= 0x7fffffffu;
    }
    for (unsigned i = 0; i < 32u; i++) {
        s[i] = (uint8_t)(t.w[i / 4u] >> (8u * (i % 4u)));
    }
}

/* The low 255 bits of s (the top bit, a point's sign, dropped). */
static void fe_frombytes(fe *h, const uint8_t s[32])
{
    for (unsigned i = 0; i < 8u; i++) {
        const uint8_t *p = s + (size_t)4u * i;
        h->w[i] = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
    }
    h->w[7] &= 0x7fffffffu;
}

static bool fe_iszero(const fe *f)
{
    uint8_t s[32], acc = 0;
    fe_tobytes(s, f);
    for (unsigned i = 0; i < 32u; i++) {
        acc |= s[i];
    }
    return acc == 0u;
}

/* The sign of x in an encoding: the low bit of its canonical value. */
static uint32_t fe_isodd(const fe *f)
{
    uint8_t s[32];
    fe_tobytes(s, f);
    return s[0] & 1u;
}

/* ---- the curve: -x^2 + y^2 = 1 + d x^2 y^2 ---- */

typedef struct {
    fe x, y, z, t; /* extended coordinates: x = X/Z, y = Y/Z, x y = T/Z */
} ge;

typedef struct {
    fe ypx, ymx, z2, t2d; /* a point ready to add: Y + X, Y - X, 2 Z, 2 d T */
} ge_cached;

static void ge_to_cached(ge_cached *c, const ge *p)
{
    fe_add(&c->ypx, &p->y, &p->x);
    fe_sub(&c->ymx, &p->y, &p->x);
    fe_add(&c->z2, &p->z, &p->z);
    fe_mul(&c->t2d, &p->t, &FE_D2);
}

/* r = p + q, or p - q if neg (-(X, Y, Z, T) = (-X, Y, Z, -T): Y + X and
 * Y - X trade places, 2dT changes sign): 8 products, 7 if !need_t (T is
 * left stale; only an addition reads it). r may be p. With
 * A = (Y1 - X1)(Y2 - X2), B = (Y1 + X1)(Y2 + X2), C = 2d T1 T2, D = 2 Z1 Z2:
 * E = B - A, H = B + A, F = D - C, G = D + C; X3 = E F, Y3 = G H,
 * Z3 = F G, T3 = E H. */
static void ge_add(ge *r, const ge *p, const ge_cached *q, bool neg, bool need_t)
{
    fe a, b, c, e, f;
    fe_sub(&a, &p->y, &p->x);
    fe_mul(&a, &a, neg ? &q->ypx : &q->ymx); /* A */
    fe_add(&b, &p->y, &p->x);
    fe_mul(&b, &b, neg ? &q->ymx : &q->ypx); /* B */
    fe_sub(&e, &b, &a);                      /* E */
    fe_add(&b, &b, &a);                      /* H */
    fe_mul(&a, &p->t, &q->t2d);              /* C, negated if neg */
    fe_mul(&c, &p->z, &q->z2);               /* D */
    if (neg) {
        fe_add(&f, &c, &a);
        fe_sub(&c, &c, &a);
    } else {
        fe_sub(&f, &c, &a);
        fe_add(&c, &c, &a);
    } /* F, G */
    fe_mul(&r->x, &e, &f);
    fe_mul(&r->y, &c, &b);
    fe_mul(&r->z, &f, &c);
    if (need_t) {
        fe_mul(&r->t, &e, &b);
    }
}

/* r = 2 p: 4 squarings and 4 products (3 if !need_t). Reads no T. r may
 * be p. With a = -1 and the signs folded: A = X^2, B = Y^2, H = A + B,
 * E = H - (X + Y)^2, G = A - B, F = 2 Z^2 + G. */
static void ge_dbl(ge *r, const ge *p, bool need_t)
{
    fe a, b, e, h;
    fe_sq(&a, &p->x);
    fe_sq(&b, &p->y);
    fe_add(&h, &a, &b); /* H */
    fe_sub(&a, &a, &b); /* G */
    fe_add(&e, &p->x, &p->y);
    fe_sq(&e, &e);
    fe_sub(&e, &h, &e); /* E */
    fe_sq(&b, &p->z);
    fe_add(&b, &b, &b);
    fe_add(&b, &b, &a); /* F */
    fe_mul(&r->x, &e, &b);
    fe_mul(&r->y, &a, &h);
    fe_mul(&r->z, &b, &a);
    if (need_t) {
        fe_mul(&r->t, &e, &h);
    }
}

/* Decodes a point (RFC 8032 5.1.3) whose y the caller has found canonical:
 * x^2 = u/v with u = y^2 - 1, v = d y^2 + 1, by x = u v^3 (u v^7)^((p-5)/8)
 * and, if v x^2 = -u, x sqrt(-1). False if u/v is not a square, or x = 0
 * with the sign bit set. */
__attribute__((noinline)) static bool ge_decode(ge *r, const uint8_t s[32])
{
    fe u, v, v3, x, vxx;
    fe_frombytes(&r->y, s);
    for (unsigned i = 0; i < 8u; i++) {
        r->z.w[i] = i == 0u;
    }
    fe_sq(&u, &r->y);
    fe_mul(&v, &u, &FE_D);
    fe_sub(&u, &u, &r->z);
    fe_add(&v, &v, &r->z);
    fe_sq(&v3, &v);
    fe_mul(&v3, &v3, &v);
    fe_sq(&x, &v3);
    fe_mul(&x, &x, &v);
    fe_mul(&x, &x, &u);
    fe_pow22523(&x, &x);
    fe_mul(&x, &x, &v3);
    fe_mul(&x, &x, &u);
    fe_sq(&vxx, &x);
    fe_mul(&vxx, &vxx, &v);
    fe_sub(&v, &vxx, &u);
    if (!fe_iszero(&v)) {
        fe_add(&v, &vxx, &u);
        if (!fe_iszero(&v)) {
            return false;
        }
        fe_mul(&x, &x, &FE_SQRTM1);
    }
    uint32_t sign = (uint32_t)s[31] >> 7;
    if (sign != 0u && fe_iszero(&x)) {
        return false;
    }
    if (fe_isodd(&x) != sign) {
        fe zero = {{0}};
        fe_sub(&x, &zero, &x);
    }
    r->x = x;
    fe_mul(&r->t, &x, &r->y);
    return true;
}

/* An encoding's form, before any arithmetic: y (the sign bit dropped)
 * canonical, y < p; and the point not of small order. The eight torsion
 * points have y in {0, 1, -1, y8, -y8}, the roots of
 * y^2 (y^2 - 1) (y^2 - y8^2): libsodium's blacklist, whose two other
 * entries (y = p, p + 1) are the non-canonical ones. */
static bool point_form_ok(const uint8_t s[32])
{
    fe y, y2, t;
    uint8_t c[32];
    fe_frombytes(&y, s);
    fe_tobytes(c, &y);
    /* y >= p changes the low 31 bytes (y mod p = y + 19 - 2^255); y < p
     * leaves all of them, and the top one, as they were */
    for (unsigned i = 0; i < 31u; i++) {
        if (c[i] != s[i]) {
            return false;
        }
    }
    fe one = {{1u}};
    fe_sq(&y2, &y);
    fe_sub(&t, &y2, &one);
    fe_mul(&t, &t, &y2);
    fe_sub(&y2, &y2, &FE_Y8SQ);
    fe_mul(&t, &t, &y2);
    return !fe_iszero(&t);
}

/* ---- scalars mod L ---- */

static void sc_load(uint32_t w[8], const uint8_t s[32])
{
    fe f;
    fe_frombytes(&f, s);
    for (unsigned i = 0; i < 8u; i++) {
        w[i] = f.w[i];
    }
    w[7] |= (uint32_t)(s[31] & 0x80u) << 24;
}

static bool sc_below_l(const uint32_t w[8])
{
    for (unsigned i = 8; i-- > 0u;) {
        if (w[i] != SC_L[i]) {
            return w[i] < SC_L[i];
        }
    }
    return false;
}

/* r = x mod L for a 512-bit little-endian x, by binary long division: a
 * bit at a time, r = 2 r + bit, less L when that reaches L (r < 2L <
 * 2^254 throughout). About 40 000 instructions: a small part of a verify. */
static void sc_reduce(uint32_t r[8], const uint8_t x[64])
{
    for (unsigned i = 0; i < 8u; i++) {
        r[i] = 0;
    }
    for (unsigned bit = 512; bit-- > 0u;) {
        uint32_t in = (uint32_t)(x[bit / 8u] >> (bit % 8u)) & 1u;
        for (unsigned i = 0; i < 8u; i++) {
            uint32_t out = r[i] >> 31;
            r[i] = r[i] << 1 | in;
            in = out;
        }
        if (!sc_below_l(r)) {
            uint32_t b = 0;
            for (unsigned i = 0; i < 8u; i++) {
                uint64_t d = (uint64_t)r[i] - SC_L[i] - b;
                r[i] = (uint32_t)d;
                b = (uint32_t)(d >> 63);
            }
        }
    }
}

/* The width-4 non-adjacent form of s < 2^253: digits in {0, +-1, +-3,
 * +-5, +-7}, at least three zeros after each non-zero one, s = sum
 * d_i 2^i. Each odd remainder takes its low four bits as a signed digit
 * and is shifted on. Stored as d_i + 8 in the nibble of naf[i] at shift
 * (two scalars share the array: 256 bytes, not 512). */
static void sc_wnaf(uint8_t naf[256], const uint32_t s[8], unsigned shift)
{
    uint32_t w[8];
    for (unsigned i = 0; i < 8u; i++) {
        w[i] = s[i];
    }
    for (unsigned i = 0; i < 256u; i++) {
        uint32_t m = 8u;
        if ((w[0] & 1u) != 0u) {
            m = w[0] & 15u;
            if (m < 8u) {
                w[0] -= m;
            } else {
                /* w + 16 - m < 2^254: no carry out of the top */
                for (unsigned k = 0, c = 16u - m; k < 8u && c != 0u; k++) {
                    w[k] += c;
                    c = w[k] < c;
                }
                m -= 16u; /* the digit, negative (mod 2^32) */
            }
            m += 8u;
        }
        naf[i] = (uint8_t)(naf[i] | m << shift);
        for (unsigned k = 0; k < 8u; k++) {
            w[k] = w[k] >> 1 | (k < 7u ? w[k + 1u] << 31 : 0u);
        }
    }
}

/* The odd multiples P, 3P, 5P, 7P, ready to add, built in place (p is
 * left holding 7P): 2P waits in tab[3] until 7P replaces it. */
static void ge_odd_multiples(ge_cached tab[4], ge *p)
{
    ge_to_cached(&tab[0], p);
    ge_dbl(p, p, true);
    ge_to_cached(&tab[3], p);
    ge_add(p, p, &tab[0], false, true);
    ge_to_cached(&tab[1], p);
    ge_add(p, p, &tab[3], false, true);
    ge_to_cached(&tab[2], p);
    ge_add(p, p, &tab[3], false, true);
    ge_to_cached(&tab[3], p);
}

/* r = [s]B - [k]A by Straus' method: one chain of doublings, each
 * scalar's digits added from its own table of odd multiples (A's
 * subtracted). a is used up (left holding 7A). */
__attribute__((noinline)) static void ge_double_scalarmult(ge *r, ge *a, const uint32_t k[8], const uint32_t s[8])
{
    ge_cached ta[4], tb[4];
    uint8_t naf[256];
    ge_odd_multiples(ta, a);
    r->x = FE_BX;
    r->y = FE_BY;
    for (unsigned i = 0; i < 8u; i++) {
        r->z.w[i] = i == 0u;
    }
    fe_mul(&r->t, &r->x, &r->y);
    ge_odd_multiples(tb, r);

    for (unsigned i = 0; i < 256u; i++) {
        naf[i] = 0;
    }
    sc_wnaf(naf, s, 0);
    sc_wnaf(naf, k, 4);
    unsigned top = 256;
    while (top > 0u && naf[top - 1u] == 0x88u) {
        top--;
    }
    for (unsigned i = 0; i < 8u; i++) {
        r->x.w[i] = 0;
        r->y.w[i] = r->z.w[i] = i == 0u;
    }
    for (unsigned i = top; i-- > 0u;) {
        int32_t ds = (int32_t)(naf[i] & 15u) - 8, dk = (int32_t)(naf[i] >> 4) - 8;
        ge_dbl(r, r, ds != 0 || dk != 0);
        if (ds != 0) {
            ge_add(r, r, &tb[(ds < 0 ? -ds : ds) / 2], ds < 0, dk != 0);
        }
        if (dk != 0) {
            ge_add(r, r, &ta[(dk < 0 ? -dk : dk) / 2], dk > 0, false);
        }
    }
}

/* ---- verification ---- */

enum { CTX_READY = 0x45643235u };

bool ed25519_verify_init(ed25519_verify_ctx *ctx, const uint8_t sig[ED25519_SIGNATURE_BYTES],
                         const uint8_t pub[ED25519_PUBLIC_KEY_BYTES])
{
    ctx->state = 0;
    for (unsigned i = 0; i < ED25519_SIGNATURE_BYTES; i++) {
        ctx->sig[i] = sig[i];
    }
    for (unsigned i = 0; i < ED25519_PUBLIC_KEY_BYTES; i++) {
        ctx->pub[i] = pub[i];
    }
    uint32_t s[8];
    sc_load(s, ctx->sig + 32);
    if (!sc_below_l(s) || !point_form_ok(ctx->sig) || !point_form_ok(ctx->pub)) {
        return false;
    }
    sha512_init(&ctx->sha);
    sha512_update(&ctx->sha, ctx->sig, 32);
    sha512_update(&ctx->sha, ctx->pub, 32);
    ctx->state = CTX_READY;
    return true;
}

void ed25519_verify_update(ed25519_verify_ctx *ctx, const void *data, size_t len)
{
    if (ctx->state == CTX_READY) {
        sha512_update(&ctx->sha, data, len);
    }
}

/* Whether r encodes to exactly enc: y = Y/Z canonical, x's sign on top. */
__attribute__((noinline)) static bool ge_encodes_to(const ge *r, const uint8_t enc[32])
{
    fe zi, x, y;
    uint8_t e[32];
    fe_invert(&zi, &r->z);
    fe_mul(&x, &r->x, &zi);
    fe_mul(&y, &r->y, &zi);
    fe_tobytes(e, &y);
    e[31] |= (uint8_t)(fe_isodd(&x) << 7);
    uint8_t diff = 0;
    for (unsigned i = 0; i < 32u; i++) {
        diff |= e[i] ^ enc[i];
    }
    return diff == 0u;
}

bool ed25519_verify_final(ed25519_verify_ctx *ctx)
{
    if (ctx->state != CTX_READY) {
        return false;
    }
    ctx->state = 0;

    uint32_t k[8], s[8];
    {
        uint8_t h[SHA512_DIGEST_BYTES];
        sha512_final(&ctx->sha, h);
        sc_reduce(k, h); /* k = SHA-512(R || A || M) mod L */
    }
    sc_load(s, ctx->sig + 32);
    ge a, r;
    if (!ge_decode(&a, ctx->pub)) {
        return false;
    }
    ge_double_scalarmult(&r, &a, k, s);
    return ge_encodes_to(&r, ctx->sig);
}

bool ed25519_verify(const uint8_t sig[ED25519_SIGNATURE_BYTES], const uint8_t pub[ED25519_PUBLIC_KEY_BYTES],
                    const void *msg, size_t len)
{
    ed25519_verify_ctx ctx;
    if (!ed25519_verify_init(&ctx, sig, pub)) {
        return false;
    }
    ed25519_verify_update(&ctx, msg, len);
    return ed25519_verify_final(&ctx);
}
