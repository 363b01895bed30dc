/* mkimage.c - the image tool of the build (host C, build/host/mkimage).
 * Signs with OpenSSL (libcrypto: Ed25519, RFC 8032); every signature it
 * makes is checked with the board's own verifier (image_sig.c) before it
 * is written. Private keys are read, never printed nor written.
 *
 *   mkimage seal ELF --board-id N --version V --counter C --key KEY.pem
 *                --slot S --addr A --size SZ
 *       fills the header (hal_image.h, format 2: magic, format,
 *       header_bytes, board, version, length, body CRC, link slot/address,
 *       security counter, key id, header CRC, the signer's public key) and
 *       the Ed25519 signature into the linked image ELF, in place: the
 *       bytes of its .image_header at A. The image is the ELF's loaded
 *       bytes from A on (PT_LOAD segments by load address, gaps 0xFF, up to
 *       a multiple of 4): what a flash holds after programming the ELF.
 *       Refuses an ELF whose first loaded byte is not at A, a header block
 *       that is not erased (0xFF), an image over SZ, a version over 15
 *       characters, a counter of 0xFFFFFFFF, a key that is not Ed25519.
 *   mkimage bin ELF --board-id N --slot S --addr A --size SZ [--factory] -o OUT
 *       the image's bytes (as above) into OUT, checked (sealed for this
 *       board and slot, its signature by the key its header names);
 *       --factory with the state words of an image flashed at the factory:
 *       commit 1, trial, confirm (CONFIRMED: the first flash).
 *   mkimage update --board-id N -o OUT ELF_A ADDR_A SZ_A ELF_B ADDR_B SZ_B
 *       the update file (firmware/boot/common/update_file.h) with both
 *       images, each checked as for bin, both signed by the same key.
 *   mkimage resign IN --key KEY.pem [--counter C] -o OUT
 *       an update file (or one slot image, as bin writes it) signed again
 *       by another key, with another counter if given: for tests (a file
 *       for another key, a lower counter) without another build.
 *   mkimage check FILE --board-id N --slot S --addr A --size SZ
 *                 [--min-counter M] [--key KEY.pem | --pub PUB.pem]
 *       prints the state boot_image_inspect gives the bytes of FILE as a
 *       slot; with a key, then " signature ok" or " signature bad" (the
 *       header's fields right for the slot and the signature by that key;
 *       an image from a file, not committed, too).
 *   mkimage key-header (--key KEY.pem | --pub PUB.pem) -o OUT.h
 *       the bootloader's key block (firmware/boot/common/boot_key.h) for
 *       that key's public half, as C initialisers (BOOT_KEY_BLOCK_INIT,
 *       BOOT_KEY_PUB_INIT, BOOT_KEY_ID_HEX).
 *   mkimage key-id (--key KEY.pem | --pub PUB.pem)
 *       prints the key id (16 hex digits).
 * Exit 0, 1 on a refusal (with the reason on stderr), 2 on usage. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <openssl/evp.h>
#include <openssl/pem.h>

#include "firmware/base/bytes.h"
#include "firmware/base/crc32.h"
#include "firmware/boot/common/boot_key.h"
#include "firmware/boot/common/image.h"
#include "firmware/boot/common/image_sig.h"
#include "firmware/boot/common/update_file.h"

enum { MAX_IMAGE = 1024 * 1024 };

/* "mkimage: [what: ]msg" on stderr; 1. */
static int fail(const char *what, const char *msg)
{
    fprintf(stderr, "mkimage: %s%s%s\n", what ? what : "", what ? ": " : "", msg);
    return 1;
}

static uint8_t *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        return NULL;
    }
    size_t cap = 1 << 16, n = 0;
    uint8_t *buf = malloc(cap);
    while (buf) {
        size_t r = fread(buf + n, 1, cap - n, f);
        n += r;
        if (n < cap) {
            break;
        }
        uint8_t *nb = realloc(buf, cap * 2);
        if (!nb) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = nb;
        cap *= 2;
    }
    fclose(f);
    *len = n;
    return buf;
}

static int write_file(const char *path, const uint8_t *d, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(d, 1, n, f) != n) {
        if (f) {
            fclose(f);
        }
        return fail(path, "can not write");
    }
    return fclose(f) == 0 ? 0 : fail(path, "can not write");
}

static void hex(char *out, const uint8_t *b, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        snprintf(out + 2 * i, 3, "%02x", b[i]);
    }
}

/* ---- keys (OpenSSL) ---- */

/* No passphrase prompt: a key that needs one is refused. */
static int no_passphrase(char *buf, int size, int rwflag, void *u)
{
    (void)buf, (void)size, (void)rwflag, (void)u;
    return -1;
}

/* An Ed25519 key from a PEM file: the private key (private != 0) or the
 * public one (either half of a pair's file is accepted for a public key).
 * Its raw 32-byte public key in pub. NULL on failure, said on stderr. */
static EVP_PKEY *load_key(const char *path, int private, uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES])
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fail(path, "can not read the key");
        return NULL;
    }
    EVP_PKEY *k = private ? PEM_read_PrivateKey(f, NULL, no_passphrase, NULL) : PEM_read_PUBKEY(f, NULL, NULL, NULL);
    if (!k && !private) {
        rewind(f);
        k = PEM_read_PrivateKey(f, NULL, no_passphrase, NULL);
    }
    fclose(f);
    if (!k) {
        fail(path, private ? "not a PEM private key (openssl genpkey -algorithm ed25519; no passphrase)"
                           : "not a PEM public key (openssl pkey -pubout)");
        return NULL;
    }
    size_t n = HAL_IMAGE_PUBLIC_KEY_BYTES;
    if (EVP_PKEY_get_id(k) != EVP_PKEY_ED25519 || EVP_PKEY_get_raw_public_key(k, pub, &n) != 1 ||
        n != HAL_IMAGE_PUBLIC_KEY_BYTES) {
        EVP_PKEY_free(k);
        fail(path, "not an Ed25519 key");
        return NULL;
    }
    return k;
}

/* Ed25519 (pure) over msg: 0, or 1 said on stderr. */
static int sign(EVP_PKEY *k, const uint8_t *msg, size_t len, uint8_t sig[HAL_IMAGE_SIGNATURE_BYTES])
{
    EVP_MD_CTX *m = EVP_MD_CTX_new();
    size_t n = HAL_IMAGE_SIGNATURE_BYTES;
    int ok = m && EVP_DigestSignInit(m, NULL, NULL, NULL, k) == 1 && EVP_DigestSign(m, sig, &n, msg, len) == 1 &&
             n == HAL_IMAGE_SIGNATURE_BYTES;
    EVP_MD_CTX_free(m);
    return ok ? 0 : fail(NULL, "OpenSSL could not sign");
}

/* Signs the image img[0..len) (header fields filled but the key's):
 * key id, public key, header CRC, then the signature over the signed
 * bytes, checked with image_sig.c. 0 or 1. */
static int sign_image(uint8_t *img, uint32_t len, EVP_PKEY *k, const uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES])
{
    image_key_id(pub, img + BOOT_OFF_KEY_ID);
    memcpy(img + HAL_IMAGE_OFF_PUBLIC_KEY, pub, HAL_IMAGE_PUBLIC_KEY_BYTES);
    le_put32(img + BOOT_OFF_HEADER_CRC, crc32_update(0, img, BOOT_HEADER_CRC_BYTES));
    static uint8_t msg[MAX_IMAGE];
    memcpy(msg, img, HAL_IMAGE_SIGNED_HEADER);
    memcpy(msg + HAL_IMAGE_SIGNED_HEADER, img + HAL_IMAGE_HEADER_BYTES, len - HAL_IMAGE_HEADER_BYTES);
    if (sign(k, msg, HAL_IMAGE_SIGNED_HEADER + len - HAL_IMAGE_HEADER_BYTES, img + HAL_IMAGE_OFF_SIGNATURE) != 0) {
        return 1;
    }
    if (!image_signature_ok_mem(img, len, pub)) {
        return fail(NULL, "the signature made does not verify (image_sig.c)");
    }
    return 0;
}

/* ---- ELF ---- */

/* The loaded bytes of an ELF32 little-endian ARM file from addr on, at
 * most size: img (0xFF where nothing loads), *len up to a multiple of 4;
 * file_off[i] the file offset of image byte i (or -1: a gap). */
typedef struct {
    uint8_t *elf;
    size_t elf_len;
    uint8_t img[MAX_IMAGE];
    long off[MAX_IMAGE];
    uint32_t len;
} elf_image;

static int load_elf(elf_image *e, const char *path, uint32_t addr, uint32_t size)
{
    e->elf = read_file(path, &e->elf_len);
    if (!e->elf) {
        return fail(path, "can not read");
    }
    const uint8_t *h = e->elf;
    if (e->elf_len < 52 || memcmp(h, "\177ELF\001\001", 6) != 0 || le_get16(h + 18) != 40) {
        return fail(path, "not a little-endian 32-bit ARM ELF");
    }
    uint32_t phoff = le_get32(h + 28);
    uint16_t phentsize = le_get16(h + 42), phnum = le_get16(h + 44);
    if (size > MAX_IMAGE || phentsize < 32 || phoff + (uint64_t)phnum * phentsize > e->elf_len) {
        return fail(path, "bad program headers");
    }
    memset(e->img, 0xFF, size);
    for (uint32_t i = 0; i < size; i++) {
        e->off[i] = -1;
    }
    uint32_t end = 0;
    for (unsigned k = 0; k < phnum; k++) {
        const uint8_t *p = h + phoff + (size_t)k * phentsize;
        uint32_t type = le_get32(p), off = le_get32(p + 4), paddr = le_get32(p + 12), filesz = le_get32(p + 16);
        if (type != 1 || filesz == 0 || paddr < addr || paddr - addr >= size) {
            continue; /* not loaded, or not into this slot */
        }
        if (paddr - addr + (uint64_t)filesz > size || off + (uint64_t)filesz > e->elf_len) {
            return fail(path, "a segment runs over the slot");
        }
        for (uint32_t i = 0; i < filesz; i++) {
            e->img[paddr - addr + i] = h[off + i];
            e->off[paddr - addr + i] = (long)off + (long)i;
        }
        if (paddr - addr + filesz > end) {
            end = paddr - addr + filesz;
        }
    }
    e->len = (end + 3u) & ~3u;
    if (e->len > size) {
        return fail(path, "the image is larger than the slot");
    }
    if (e->len < BOOT_IMAGE_MIN_BYTES || e->off[0] < 0) {
        return fail(path, "nothing loaded at the slot's start (its .image_header)");
    }
    return 0;
}

static int parse_u32(const char *s, uint32_t *v)
{
    char *end;
    errno = 0;
    unsigned long x = strtoul(s, &end, 0);
    if (errno || *end || end == s || x > 0xFFFFFFFFul) {
        return -1;
    }
    *v = (uint32_t)x;
    return 0;
}

typedef struct {
    const char *elf, *out, *version, *key, *pub;
    uint32_t board, slot, addr, size, counter, min_counter;
    int factory;
    int have;
} opts;

enum {
    HAVE_BOARD = 1,
    HAVE_SLOT = 2,
    HAVE_ADDR = 4,
    HAVE_SIZE = 8,
    HAVE_VERSION = 16,
    HAVE_COUNTER = 32,
    HAVE_MIN_COUNTER = 64
};

static int parse(int argc, char **argv, opts *o)
{
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        uint32_t *dst = NULL;
        int bit = 0;
        if (!strcmp(a, "--board-id")) {
            dst = &o->board, bit = HAVE_BOARD;
        } else if (!strcmp(a, "--slot")) {
            dst = &o->slot, bit = HAVE_SLOT;
        } else if (!strcmp(a, "--addr")) {
            dst = &o->addr, bit = HAVE_ADDR;
        } else if (!strcmp(a, "--size")) {
            dst = &o->size, bit = HAVE_SIZE;
        } else if (!strcmp(a, "--counter")) {
            dst = &o->counter, bit = HAVE_COUNTER;
        } else if (!strcmp(a, "--min-counter")) {
            dst = &o->min_counter, bit = HAVE_MIN_COUNTER;
        }
        if (dst) {
            if (i + 1 >= argc || parse_u32(argv[++i], dst) != 0) {
                return fail(a, "needs a number") + 1;
            }
            o->have |= bit;
        } else if (!strcmp(a, "--version") && i + 1 < argc) {
            o->version = argv[++i];
            o->have |= HAVE_VERSION;
        } else if (!strcmp(a, "--key") && i + 1 < argc) {
            o->key = argv[++i];
        } else if (!strcmp(a, "--pub") && i + 1 < argc) {
            o->pub = argv[++i];
        } else if (!strcmp(a, "-o") && i + 1 < argc) {
            o->out = argv[++i];
        } else if (!strcmp(a, "--factory")) {
            o->factory = 1;
        } else if (a[0] != '-' && !o->elf) {
            o->elf = a;
        } else {
            return fail(a, "unknown argument or missing value") + 1;
        }
    }
    return 0;
}

static elf_image E;

static int seal(const opts *o)
{
    if (strlen(o->version) >= HAL_IMAGE_VERSION_BYTES) {
        return fail(o->version, "the version is over 15 characters");
    }
    if (o->slot >= HAL_IMAGE_SLOTS) {
        return fail(NULL, "slot must be 0 or 1");
    }
    if (o->counter == HAL_IMAGE_ERASED) {
        return fail(NULL, "the security counter is 0..4294967294");
    }
    uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES];
    EVP_PKEY *k = load_key(o->key, 1, pub);
    if (!k || load_elf(&E, o->elf, o->addr, o->size) != 0) {
        EVP_PKEY_free(k);
        return 1;
    }
    for (uint32_t i = 0; i < HAL_IMAGE_HEADER_BYTES; i++) {
        if (E.off[i] < 0 || E.img[i] != 0xFF) {
            EVP_PKEY_free(k);
            return fail(o->elf, "the header block is not 512 erased bytes (.image_header)");
        }
    }
    uint8_t *h = E.img;
    le_put32(h + 0, HAL_IMAGE_MAGIC);
    h[4] = HAL_IMAGE_FORMAT;
    h[5] = 0;
    h[6] = HAL_IMAGE_HEADER_BYTES & 0xFF;
    h[7] = HAL_IMAGE_HEADER_BYTES >> 8;
    le_put32(h + 8, o->board);
    memset(h + 12, 0, HAL_IMAGE_VERSION_BYTES);
    memcpy(h + 12, o->version, strlen(o->version));
    le_put32(h + BOOT_OFF_LENGTH, E.len);
    le_put32(h + 32, crc32_update(0, h + HAL_IMAGE_HEADER_BYTES, E.len - HAL_IMAGE_HEADER_BYTES));
    le_put32(h + 36, o->slot);
    le_put32(h + 40, o->addr);
    le_put32(h + BOOT_OFF_SECURITY_COUNTER, o->counter);
    int r = sign_image(h, E.len, k, pub);
    EVP_PKEY_free(k);
    if (r != 0) {
        return 1;
    }
    for (uint32_t i = 0; i < HAL_IMAGE_HEADER_BYTES; i++) {
        E.elf[E.off[i]] = h[i];
    }
    if (write_file(o->elf, E.elf, E.elf_len) != 0) {
        return 1;
    }
    char id[2 * HAL_IMAGE_KEY_ID_BYTES + 1];
    hex(id, h + BOOT_OFF_KEY_ID, HAL_IMAGE_KEY_ID_BYTES);
    printf("mkimage: %s: slot %u at 0x%08x, %u bytes (%u%% of %u), version %s, counter %u, signed by key %s, "
           "body CRC 0x%08x\n",
           o->elf, (unsigned)o->slot, (unsigned)o->addr, (unsigned)E.len, (unsigned)(E.len * 100u / o->size),
           (unsigned)o->size, o->version, (unsigned)o->counter, id, (unsigned)le_get32(h + 32));
    free(E.elf);
    return 0;
}

/* img[0..len) checked: sealed for board and slot at addr, its length, its
 * body CRC, and its signature by the public key its header carries
 * (whose id it names). */
static int image_ok(const char *what, const uint8_t *img, uint32_t len, uint32_t board, uint32_t slot, uint32_t addr,
                    uint32_t size)
{
    hal_image_header hd;
    boot_header_parse(img, &hd);
    if (!boot_header_ok(img, board, slot, addr, size) || hd.length != len ||
        crc32_update(0, img + HAL_IMAGE_HEADER_BYTES, len - HAL_IMAGE_HEADER_BYTES) != hd.body_crc) {
        return fail(what, "not a sealed image for this board and slot (mkimage seal)");
    }
    uint8_t id[HAL_IMAGE_KEY_ID_BYTES];
    image_key_id(img + HAL_IMAGE_OFF_PUBLIC_KEY, id);
    if (memcmp(id, hd.key_id, sizeof id) != 0 || !image_signature_ok_mem(img, len, img + HAL_IMAGE_OFF_PUBLIC_KEY)) {
        return fail(what, "its signature does not verify");
    }
    return 0;
}

/* The image of ELF at addr, checked as image_ok. */
static int sealed_image(const char *elf, uint32_t board, uint32_t slot, uint32_t addr, uint32_t size)
{
    if (load_elf(&E, elf, addr, size) != 0) {
        return 1;
    }
    return image_ok(elf, E.img, E.len, board, slot, addr, size);
}

static int bin(const opts *o)
{
    if (!(o->have & HAVE_BOARD) || !(o->have & HAVE_SLOT) || !o->out) {
        return fail(NULL, "bin needs --board-id, --slot and -o");
    }
    if (sealed_image(o->elf, o->board, o->slot, o->addr, o->size) != 0) {
        return 1;
    }
    if (o->factory) {
        le_put32(E.img + HAL_IMAGE_OFF_COMMIT, 1);
        le_put32(E.img + HAL_IMAGE_OFF_COMMIT_CHECK, ~1u);
        le_put32(E.img + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
        le_put32(E.img + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
    }
    free(E.elf);
    return write_file(o->out, E.img, E.len);
}

static uint8_t file_buf[2 * MAX_IMAGE + 64];

static int update(int argc, char **argv)
{
    /* update --board-id N -o OUT ELF_A ADDR_A SIZE_A ELF_B ADDR_B SIZE_B */
    if (argc != 10 || strcmp(argv[0], "--board-id") != 0 || strcmp(argv[2], "-o") != 0) {
        return fail(NULL, "usage: update --board-id N -o OUT ELF_A ADDR_A SIZE_A ELF_B ADDR_B SIZE_B") + 1;
    }
    uint32_t board, v[4];
    if (parse_u32(argv[1], &board) || parse_u32(argv[5], &v[0]) || parse_u32(argv[6], &v[1]) ||
        parse_u32(argv[8], &v[2]) || parse_u32(argv[9], &v[3])) {
        return fail(NULL, "update: bad number") + 1;
    }
    size_t at = UPDATE_FILE_HEAD_BYTES + UPDATE_FILE_IMAGES * UPDATE_FILE_ENTRY_BYTES;
    memset(file_buf, 0, sizeof file_buf);
    memcpy(file_buf, UPDATE_FILE_MAGIC, UPDATE_FILE_MAGIC_BYTES);
    le_put32(file_buf + 8, board);
    le_put32(file_buf + 12, UPDATE_FILE_IMAGES);
    uint8_t key[HAL_IMAGE_PUBLIC_KEY_BYTES];
    for (size_t s = 0; s < UPDATE_FILE_IMAGES; s++) {
        const char *elf = argv[4 + 3 * s];
        if (sealed_image(elf, board, (uint32_t)s, v[2 * s], v[2 * s + 1]) != 0) {
            return 1;
        }
        if (s == 0) {
            memcpy(key, E.img + HAL_IMAGE_OFF_PUBLIC_KEY, sizeof key);
        } else if (memcmp(key, E.img + HAL_IMAGE_OFF_PUBLIC_KEY, sizeof key) != 0) {
            return fail(elf, "signed by another key than slot A's image");
        }
        uint8_t *e = file_buf + UPDATE_FILE_HEAD_BYTES + s * UPDATE_FILE_ENTRY_BYTES;
        le_put32(e, (uint32_t)s);
        le_put32(e + 4, (uint32_t)at);
        le_put32(e + 8, E.len);
        memcpy(file_buf + at, E.img, E.len);
        at += E.len;
        free(E.elf);
    }
    le_put32(file_buf + at, crc32_update(0, file_buf, (uint32_t)at));
    at += UPDATE_FILE_CRC_BYTES;
    if (write_file(argv[3], file_buf, at) != 0) {
        return 1;
    }
    printf("mkimage: %s: %zu bytes, board %u, images for slot A and B\n", argv[3], at, (unsigned)board);
    return 0;
}

/* Re-signs the image img[0..len) with k (and counter, if have_counter). */
static int resign_image(uint8_t *img, uint32_t len, EVP_PKEY *k, const uint8_t *pub, int have_counter, uint32_t counter)
{
    if (len < BOOT_IMAGE_MIN_BYTES || le_get32(img) != HAL_IMAGE_MAGIC || le_get16(img + 4) != HAL_IMAGE_FORMAT ||
        le_get32(img + BOOT_OFF_LENGTH) != len) {
        return fail(NULL, "not a format-2 image of its own length");
    }
    if (have_counter) {
        le_put32(img + BOOT_OFF_SECURITY_COUNTER, counter);
    }
    return sign_image(img, len, k, pub);
}

static int resign(const opts *o)
{
    if (!o->key || !o->out) {
        return fail(NULL, "resign needs --key and -o") + 1;
    }
    uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES];
    EVP_PKEY *k = load_key(o->key, 1, pub);
    if (!k) {
        return 1;
    }
    size_t n;
    uint8_t *d = read_file(o->elf, &n);
    int r = 1;
    if (!d) {
        r = fail(o->elf, "can not read");
    } else if (n >= UPDATE_FILE_HEAD_BYTES && memcmp(d, UPDATE_FILE_MAGIC, UPDATE_FILE_MAGIC_BYTES) == 0) {
        uint32_t count = le_get32(d + 12);
        size_t table = UPDATE_FILE_HEAD_BYTES + (size_t)count * UPDATE_FILE_ENTRY_BYTES;
        r = count == 0 || count > UPDATE_FILE_IMAGES || table + UPDATE_FILE_CRC_BYTES > n ||
                    crc32_update(0, d, (uint32_t)(n - UPDATE_FILE_CRC_BYTES)) != le_get32(d + n - 4)
                ? fail(o->elf, "not a whole update file")
                : 0;
        for (uint32_t i = 0; r == 0 && i < count; i++) {
            const uint8_t *e = d + UPDATE_FILE_HEAD_BYTES + (size_t)i * UPDATE_FILE_ENTRY_BYTES;
            uint32_t off = le_get32(e + 4), len = le_get32(e + 8);
            r = off >= table && off + (uint64_t)len <= n - UPDATE_FILE_CRC_BYTES
                    ? resign_image(d + off, len, k, pub, o->have & HAVE_COUNTER, o->counter)
                    : fail(o->elf, "an image outside the file");
        }
        if (r == 0) {
            le_put32(d + n - 4, crc32_update(0, d, (uint32_t)(n - UPDATE_FILE_CRC_BYTES)));
        }
    } else {
        r = resign_image(d, (uint32_t)n, k, pub, o->have & HAVE_COUNTER, o->counter);
    }
    if (r == 0) {
        r = write_file(o->out, d, n);
    }
    free(d);
    EVP_PKEY_free(k);
    return r;
}

static int check(const opts *o)
{
    size_t n;
    uint8_t *d = read_file(o->elf, &n);
    if (!d) {
        return fail(o->elf, "can not read");
    }
    static uint8_t slot[MAX_IMAGE];
    if (o->size > MAX_IMAGE) {
        free(d);
        return fail(NULL, "--size too large");
    }
    memset(slot, 0xFF, o->size);
    memcpy(slot, d, n < o->size ? n : o->size);
    free(d);
    hal_image_slot_info i;
    boot_image_inspect(slot, o->size, o->slot, o->board, o->addr, o->min_counter, &i);
    static const char *const names[] = {"empty", "invalid", "pending", "on-trial", "confirmed", "rejected"};
    printf("%s", names[i.state]);
    if (o->key || o->pub) {
        uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES];
        EVP_PKEY *k = load_key(o->key ? o->key : o->pub, o->key != NULL, pub);
        if (!k) {
            return 1;
        }
        EVP_PKEY_free(k);
        hal_image_header h;
        boot_header_parse(slot, &h);
        bool ok = boot_header_ok(slot, o->board, o->slot, o->addr, o->size) &&
                  image_signature_ok_mem(slot, h.length, pub); /* a file's image too: no commit needed */
        printf(" signature %s", ok ? "ok" : "bad");
    }
    printf("\n");
    return 0;
}

/* key-header, key-id: the public half of --key or --pub. */
static int key_of(const opts *o, uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES])
{
    if (!!o->key == !!o->pub) {
        return fail(NULL, "give one of --key PRIVATE.pem, --pub PUBLIC.pem") + 1;
    }
    EVP_PKEY *k = load_key(o->key ? o->key : o->pub, o->key != NULL, pub);
    if (!k) {
        return 1;
    }
    EVP_PKEY_free(k);
    return 0;
}

static void print_bytes(FILE *f, const uint8_t *b, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        fprintf(f, "%s0x%02x", i ? ", " : "", b[i]);
    }
}

static int key_header(const opts *o)
{
    uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES];
    int r = key_of(o, pub);
    if (r != 0) {
        return r;
    }
    if (!o->out) {
        return fail(NULL, "key-header needs -o") + 1;
    }
    boot_key_block b = {.magic = BOOT_KEY_MAGIC, .algorithm = BOOT_KEY_ED25519, .reserved = {~0u, ~0u, ~0u}};
    memcpy(b.pub, pub, sizeof pub);
    image_key_id(pub, b.key_id);
    b.crc = crc32_update(0, &b, (uint32_t)sizeof b - 4u);
    char id[2 * HAL_IMAGE_KEY_ID_BYTES + 1];
    hex(id, b.key_id, sizeof b.key_id);
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", o->out);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        return fail(tmp, "can not write");
    }
    fprintf(f,
            "/* generated by mkimage key-header: the public key every image must be signed with\n"
            " * (firmware/boot/common/boot_key.h). Key id %s. */\n",
            id);
    fprintf(f, "#define BOOT_KEY_ID_HEX \"%s\"\n#define BOOT_KEY_PUB_INIT {", id);
    print_bytes(f, pub, sizeof pub);
    fprintf(f, "}\n#define BOOT_KEY_BLOCK_INIT {0x%08xu, %uu, BOOT_KEY_PUB_INIT, {", (unsigned)b.magic,
            (unsigned)b.algorithm);
    print_bytes(f, b.key_id, sizeof b.key_id);
    fprintf(f, "}, {0xFFFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFFFu}, 0x%08xu}\n", (unsigned)b.crc);
    if (fclose(f) != 0 || rename(tmp, o->out) != 0) {
        return fail(o->out, "can not write");
    }
    return 0;
}

static int key_id(const opts *o)
{
    uint8_t pub[HAL_IMAGE_PUBLIC_KEY_BYTES], id[HAL_IMAGE_KEY_ID_BYTES];
    int r = key_of(o, pub);
    if (r != 0) {
        return r;
    }
    image_key_id(pub, id);
    char s[2 * HAL_IMAGE_KEY_ID_BYTES + 1];
    hex(s, id, sizeof id);
    printf("%s\n", s);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: mkimage seal|bin|update|resign|check|key-header|key-id ... "
                        "(see host-sim/mkimage/mkimage.c)\n");
        return 2;
    }
    if (!strcmp(argv[1], "update")) {
        return update(argc - 2, argv + 2);
    }
    opts o = {.version = ""};
    int r = parse(argc - 2, argv + 2, &o);
    if (r) {
        return 2;
    }
    if (!strcmp(argv[1], "key-header")) {
        return key_header(&o);
    }
    if (!strcmp(argv[1], "key-id")) {
        return key_id(&o);
    }
    if (!strcmp(argv[1], "resign")) {
        return o.elf ? resign(&o) : fail(NULL, "resign needs a file") + 1;
    }
    if (!o.elf || !(o.have & HAVE_ADDR) || !(o.have & HAVE_SIZE)) {
        return fail(NULL, "needs a file, --addr and --size") + 1;
    }
    if (!strcmp(argv[1], "seal")) {
        if ((o.have & (HAVE_BOARD | HAVE_SLOT | HAVE_VERSION | HAVE_COUNTER)) !=
                (HAVE_BOARD | HAVE_SLOT | HAVE_VERSION | HAVE_COUNTER) ||
            !o.key) {
            return fail(NULL, "seal needs --board-id, --slot, --version, --counter, --key") + 1;
        }
        return seal(&o);
    }
    if (!strcmp(argv[1], "bin")) {
        return bin(&o);
    }
    if (!strcmp(argv[1], "check")) {
        return check(&o);
    }
    return fail(argv[1], "unknown command") + 1;
}
