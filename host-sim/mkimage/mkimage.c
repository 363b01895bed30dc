/* mkimage.c - the image tool of the build (host C, build/host/mkimage):
 *
 *   mkimage seal ELF --board-id N --version V --slot S --addr A --size SZ
 *       fills the header (hal_image.h, bytes 0..47: magic, format,
 *       header_bytes, board, version, length, body CRC, link slot/address,
 *       header CRC) into the linked image ELF, in place: the bytes of its
 *       .image_header at A. The image is the ELF's loaded bytes from A on
 *       (PT_LOAD segments by load address, gaps 0xFF, up to a multiple of
 *       4): what a flash holds after programming the ELF. Refuses an ELF
 *       whose first loaded byte is not at A, a header block that is not
 *       erased (0xFF) outside bytes 0..47, an image over SZ, a version over
 *       15 characters.
 *   mkimage bin ELF --addr A --size SZ [--factory] -o OUT
 *       the image's bytes (as above) into OUT; --factory with the state
 *       words of an image flashed at the factory: commit 1, trial, confirm
 *       (CONFIRMED: the first flash, and QEMU's read-only slot A).
 *   mkimage update --board-id N -o OUT ELF_A ADDR_A ELF_B ADDR_B SZ_A SZ_B
 *       the update file (firmware/boot/common/update_file.h) with both images, each
 *       checked (its header sealed for this board and its slot).
 *   mkimage check FILE --board-id N --slot S --addr A --size SZ
 *       prints the state boot_image_inspect gives the bytes of FILE as a
 *       slot (for tests and by hand).
 * Exit 0, 1 on a refusal (with the reason on stderr), 2 on usage. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/base/bytes.h"
#include "firmware/boot/common/image.h"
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
    const char *elf, *out, *version;
    uint32_t board, slot, addr, size;
    int factory;
    int have;
} opts;

enum { HAVE_BOARD = 1, HAVE_SLOT = 2, HAVE_ADDR = 4, HAVE_SIZE = 8, HAVE_VERSION = 16 };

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
        }
        if (dst) {
            if (i + 1 >= argc || parse_u32(argv[++i], dst) != 0) {
                return fail(a, "needs a number") + 1;
            }
            o->have |= bit;
        } else if (!strcmp(a, "--version") && i + 1 < argc) {
            o->version = argv[++i];
            o->have |= HAVE_VERSION;
        } else if (!strcmp(a, "-o") && i + 1 < argc) {
            o->out = argv[++i];
        } else if (!strcmp(a, "--factory")) {
            o->factory = 1;
        } else if (a[0] != '-' && !o->elf) {
            o->elf = a;
        } else {
            return fail(a, "unknown argument") + 1;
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
    if (load_elf(&E, o->elf, o->addr, o->size) != 0) {
        return 1;
    }
    for (uint32_t i = 0; i < HAL_IMAGE_HEADER_BYTES; i++) {
        if (E.off[i] < 0 || (i >= BOOT_HEADER_FILE_BYTES && E.img[i] != 0xFF)) {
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
    le_put32(h + 28, E.len);
    le_put32(h + 32, boot_crc32(0, h + HAL_IMAGE_HEADER_BYTES, E.len - HAL_IMAGE_HEADER_BYTES));
    le_put32(h + 36, o->slot);
    le_put32(h + 40, o->addr);
    le_put32(h + 44, boot_crc32(0, h, BOOT_HEADER_CRC_BYTES));
    for (uint32_t i = 0; i < BOOT_HEADER_FILE_BYTES; i++) {
        E.elf[E.off[i]] = h[i];
    }
    if (write_file(o->elf, E.elf, E.elf_len) != 0) {
        return 1;
    }
    printf("mkimage: %s: slot %u at 0x%08x, %u bytes (%u%% of %u), version %s, body CRC 0x%08x\n", o->elf,
           (unsigned)o->slot, (unsigned)o->addr, (unsigned)E.len, (unsigned)(E.len * 100u / o->size), (unsigned)o->size,
           o->version, (unsigned)le_get32(h + 32));
    free(E.elf);
    return 0;
}

/* The image of ELF at addr, checked: sealed, for board, linked for slot. */
static int sealed_image(const char *elf, uint32_t board, uint32_t slot, uint32_t addr, uint32_t size)
{
    if (load_elf(&E, elf, addr, size) != 0) {
        return 1;
    }
    hal_image_header hd;
    boot_header_parse(E.img, &hd);
    if (!boot_header_ok(&hd, board, slot, addr, size) || hd.length != E.len ||
        boot_crc32(0, E.img + HAL_IMAGE_HEADER_BYTES, E.len - HAL_IMAGE_HEADER_BYTES) != hd.body_crc) {
        return fail(elf, "not a sealed image for this board and slot (mkimage seal)");
    }
    return 0;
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
    for (size_t s = 0; s < UPDATE_FILE_IMAGES; s++) {
        const char *elf = argv[4 + 3 * s];
        if (sealed_image(elf, board, (uint32_t)s, v[2 * s], v[2 * s + 1]) != 0) {
            return 1;
        }
        uint8_t *e = file_buf + UPDATE_FILE_HEAD_BYTES + s * UPDATE_FILE_ENTRY_BYTES;
        le_put32(e, (uint32_t)s);
        le_put32(e + 4, (uint32_t)at);
        le_put32(e + 8, E.len);
        memcpy(file_buf + at, E.img, E.len);
        at += E.len;
        free(E.elf);
    }
    le_put32(file_buf + at, boot_crc32(0, file_buf, (uint32_t)at));
    at += UPDATE_FILE_CRC_BYTES;
    if (write_file(argv[3], file_buf, at) != 0) {
        return 1;
    }
    printf("mkimage: %s: %zu bytes, board %u, images for slot A and B\n", argv[3], at, (unsigned)board);
    return 0;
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
        return fail(NULL, "--size too large");
    }
    memset(slot, 0xFF, o->size);
    memcpy(slot, d, n < o->size ? n : o->size);
    free(d);
    hal_image_slot_info i;
    boot_image_inspect(slot, o->size, o->slot, o->board, o->addr, &i);
    static const char *const names[] = {"empty", "invalid", "pending", "on-trial", "confirmed", "rejected"};
    printf("%s\n", names[i.state]);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: mkimage seal|bin|update|check ... (see host-sim/mkimage/mkimage.c)\n");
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
    if (!o.elf || !(o.have & HAVE_ADDR) || !(o.have & HAVE_SIZE)) {
        return fail(NULL, "needs a file, --addr and --size") + 1;
    }
    if (!strcmp(argv[1], "seal")) {
        if ((o.have & (HAVE_BOARD | HAVE_SLOT | HAVE_VERSION)) != (HAVE_BOARD | HAVE_SLOT | HAVE_VERSION)) {
            return fail(NULL, "seal needs --board-id, --slot, --version") + 1;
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
