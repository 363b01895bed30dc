/* twin_feeder.c - test_twin_feeder's fixture (see twin_feeder.h). */
#include "tests/twin/twin_feeder.h"

#include <elf.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint8_t coverage[TWIN_FLASH_SIZE / 16];

static void keep_coverage(th *h)
{
    for (uint32_t a = TWIN_FLASH_BASE; a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE; a += 2) {
        if (twin_executed(h->t, a)) {
            uint32_t i = (a - TWIN_FLASH_BASE) / 2;
            coverage[i >> 3] |= (uint8_t)(1u << (i & 7u));
        }
    }
}

/* The booted board the scenarios that start from one share: powered on
 * and booted once (the bootloader's 300 ms window, the JUMP reset, the
 * slot's CRC at 16 MHz, the application's start: its first Heartbeat),
 * then for each scenario restored from the snapshot taken there (the
 * CPU's context, the memories, every model, the plant; th_save), so each
 * starts from the same booted board, whatever the one before it did
 * (test_snapshot_replays shows a run from the snapshot is the same run
 * twice). test_boot_drive and the clock tests power on boards of their
 * own: they check the boot itself. */
static th *booted;
static th_snapshot *booted_at;

void done(th *h)
{
    keep_coverage(h);
    if (h != booted) {
        th_free(h);
    }
}

th *boot(void)
{
    if (booted_at) {
        assert_int_equal(th_restore(booted, booted_at), 0);
        return booted;
    }
    th *h = th_new(HEX, NULL);
    assert_non_null(h);
    proto_msg hb;
    bool app = false;
    for (int i = 0; i < 20 && !app; i++) {
        app = th_wait(h, PROTO_HEARTBEAT, 0.1, &hb) && hb.u.heartbeat.state != PROTO_HB_STATE_BOOTLOADER;
    }
    assert_true(app);
    booted = h;
    booted_at = th_save(h);
    assert_non_null(booted_at);
    return h;
}

int32_t heartbeat_faults(th *h)
{
    proto_msg m;
    th_drain(h);
    if (!th_wait(h, PROTO_HEARTBEAT, 0.5, &m)) {
        return -1;
    }
    return m.u.heartbeat.faults;
}

void set_drive(th *h, unsigned dv, unsigned chz)
{
    proto_msg m = {.cmd = PROTO_SET_DRIVE, .u.set_drive = {.voltage_dV = (uint16_t)dv, .freq_cHz = (uint16_t)chz}};
    assert_int_equal(th_command(h, &m, 0.5), 0);
}

int enable(th *h, unsigned run, bool clear)
{
    proto_msg m = {.cmd = PROTO_ENABLE, .u.enable = {.run = (uint8_t)run, .clear_faults = clear}};
    return th_command(h, &m, 0.5);
}

int set_param(th *h, uint8_t index, int32_t value)
{
    return th_set_param(h, index, value);
}

bool heartbeat_from(th *h, unsigned node, unsigned state_is_boot, double within)
{
    unsigned old = h->node;
    h->node = node;
    proto_msg hb;
    bool ok = false;
    twin_time end = twin_now(h->t) + (twin_time)(within * (double)TWIN_TU_HZ);
    while (!ok && twin_now(h->t) < end && th_wait(h, PROTO_HEARTBEAT, within, &hb)) {
        ok = (hb.u.heartbeat.state == PROTO_HB_STATE_BOOTLOADER) == (state_is_boot != 0);
    }
    h->node = old;
    return ok;
}

/* After a reset (or a command that resets): the bootloader's Heartbeat
 * from h->node, then the application's, within the time given (the
 * frames before forgotten): a scenario waits for the board to be up,
 * never runs past it. */
bool app_started(th *h, double within)
{
    th_drain(h);
    twin_time end = twin_now(h->t) + (twin_time)(within * (double)TWIN_TU_HZ);
    if (!heartbeat_from(h, h->node, 1, within) || twin_now(h->t) >= end) {
        return false;
    }
    return heartbeat_from(h, h->node, 0, (double)(end - twin_now(h->t)) / (double)TWIN_TU_HZ);
}

uint8_t *read_file(const char *path, uint32_t *len)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static uint8_t buf[TWIN_FLASH_SIZE];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    *len = (uint32_t)n;
    return buf;
}

bool slot(th *h, unsigned page, proto_info *info)
{
    return th_info(h, (uint8_t)page, info);
}

void feeder_finish(void)
{
    th_snapshot_free(booted_at);
    th_free(booted);
    booted_at = NULL;
    booted = NULL;
    const char *path = getenv("TWIN_COVERAGE");
    if (!path) {
        path = "build/host/tests/twin/coverage.txt";
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        return;
    }
    bool in = false;
    uint32_t start = 0;
    for (uint32_t a = TWIN_FLASH_BASE; a <= TWIN_FLASH_BASE + TWIN_FLASH_SIZE; a += 2) {
        uint32_t i = (a - TWIN_FLASH_BASE) / 2;
        bool e = a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE && ((coverage[i >> 3] >> (i & 7u)) & 1u);
        if (e && !in) {
            start = a;
            in = true;
        } else if (!e && in) {
            fprintf(f, "0x%08X 0x%08X\n", start, a);
            in = false;
        }
    }
    fclose(f);
}

uint32_t elf_function(const char *path, const char *prefix)
{
    uint32_t len;
    const uint8_t *f = read_file(path, &len);
    Elf32_Ehdr eh;
    if (len < sizeof eh) {
        return 0;
    }
    memcpy(&eh, f, sizeof eh);
    for (unsigned i = 0; i < eh.e_shnum; i++) {
        Elf32_Shdr sh, strh;
        if (eh.e_shoff + (i + 1u) * sizeof sh > len) {
            return 0;
        }
        memcpy(&sh, f + eh.e_shoff + i * sizeof sh, sizeof sh);
        if (sh.sh_type != SHT_SYMTAB || sh.sh_link >= eh.e_shnum) {
            continue;
        }
        memcpy(&strh, f + eh.e_shoff + sh.sh_link * sizeof strh, sizeof strh);
        for (uint32_t o = 0; o + sizeof(Elf32_Sym) <= sh.sh_size && sh.sh_offset + o + sizeof(Elf32_Sym) <= len;
             o += sizeof(Elf32_Sym)) {
            Elf32_Sym sym;
            memcpy(&sym, f + sh.sh_offset + o, sizeof sym);
            if (ELF32_ST_TYPE(sym.st_info) != STT_FUNC || strh.sh_offset + sym.st_name >= len) {
                continue;
            }
            const char *name = (const char *)f + strh.sh_offset + sym.st_name;
            if (strncmp(name, prefix, strlen(prefix)) == 0) {
                return sym.st_value & ~1u;
            }
        }
    }
    return 0;
}
