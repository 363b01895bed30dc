/* twin_flash.c - the embedded flash interface and the flash memory
 * (RM0090 section 3; registers 3.9, map Table 17; the STM32F405xG's 1 MiB
 * single bank, sectors per Table 5; times from the datasheet DS8626,
 * "Flash memory programming", at x32 parallelism unless PSIZE says
 * otherwise).
 *
 *   ACR      LATENCY (checked against HCLK, Table 10), PRFTEN, ICEN, DCEN;
 *            ICRST/DCRST take effect only with their cache off (3.5.2)
 *   KEYR     KEY1 then KEY2 unlocks FLASH_CR; any other sequence locks it
 *            until reset (3.5.1: "a wrong sequence ... locks FLASH_CR until
 *            the next reset"; the bus error it also returns stops the run)
 *   SR       EOP (with EOPIE), OPERR (with ERRIE), WRPERR, PGAERR, PGPERR,
 *            PGSERR: rc_w1; BSY while an operation runs
 *   CR       PG, SER, MER, SNB, PSIZE, STRT, EOPIE, ERRIE, LOCK; ignored
 *            while locked; a write while BSY waits for it (the bus stalls)
 *   OPTCR    the option bytes (nWRP protects sectors; WDG_SW = 0 starts the
 *            IWDG at reset), written after OPTKEYR's two keys
 *
 * Erase (3.6.3): SER, SNB, STRT: BSY for the sector's erase time, then
 * the sector reads 0xFF. Program (3.6.4): PG, then a write of the PSIZE
 * width, aligned: BSY for the program time; the cells only lose bits (new
 * = old AND data). A write with PG clear sets PGSERR, a wrong width
 * PGPERR, a misaligned one PGAERR, a protected sector or a locked OTP
 * block WRPERR; none of them changes a cell. The OTP area (0x1FFF7800,
 * 16 blocks of 32 bytes, 3.8) programs the same way and is never erased;
 * a lock byte (0x1FFF7A00 + block) programmed to 0x00 locks its block.
 *
 * While BSY is set every fetch from flash stalls (3.6): the engine holds
 * the CPU until BSY clears when it runs from flash (twin_hooks.c).
 *
 * Injected faults: erasing a chosen sector ends in WRPERR with nothing
 * erased (as if write-protected); a chosen word does not take its new
 * value (a stuck cell: the status says nothing, the driver's read-back
 * must see it). */
#include <string.h>

#include "host-sim/twin/twin_mcu.h"

#define KIB     1024u
#define KEY1    0x45670123u
#define KEY2    0xCDEF89ABu
#define OPTKEY1 0x08192A3Bu
#define OPTKEY2 0x4C5D6E7Fu

#define SR_EOP    (1u << 0)
#define SR_OPERR  (1u << 1)
#define SR_WRPERR (1u << 4)
#define SR_PGAERR (1u << 5)
#define SR_PGPERR (1u << 6)
#define SR_PGSERR (1u << 7)
#define SR_BSY    (1u << 16)
#define CR_PG     (1u << 0)
#define CR_SER    (1u << 1)
#define CR_MER    (1u << 2)
#define CR_STRT   (1u << 16)
#define CR_EOPIE  (1u << 24)
#define CR_ERRIE  (1u << 25)
#define CR_LOCK   (1u << 31)

int twin_flash_sector_of(uint32_t off, uint32_t *start, uint32_t *size)
{
    if (off >= TWIN_FLASH_SIZE) {
        return -1;
    }
    unsigned n;
    if (off < 64u * KIB) {
        n = off / (16u * KIB);
        *start = n * 16u * KIB;
        *size = 16u * KIB;
    } else if (off < 128u * KIB) {
        n = 4;
        *start = 64u * KIB;
        *size = 64u * KIB;
    } else {
        n = 4u + off / (128u * KIB);
        *start = (n - 4u) * 128u * KIB;
        *size = 128u * KIB;
    }
    return (int)n;
}

static void sector_span(unsigned n, uint32_t *start, uint32_t *size)
{
    if (n < 4) {
        *start = n * 16u * KIB;
        *size = 16u * KIB;
    } else if (n == 4) {
        *start = 64u * KIB;
        *size = 64u * KIB;
    } else {
        *start = (n - 4u) * 128u * KIB;
        *size = 128u * KIB;
    }
}

static unsigned psize_bytes(uint32_t cr)
{
    return 1u << ((cr >> 8) & 3u);
}

/* DS8626 "Flash memory programming": typical (max) per parallelism. */
twin_time twin_flash_erase_tu(const twin_mcu *m, unsigned sector)
{
    static const uint32_t ms16[4][2] = {{400, 800}, {300, 600}, {250, 500}, {250, 500}};
    static const uint32_t ms64[4][2] = {{1200, 2400}, {700, 1400}, {550, 1100}, {550, 1100}};
    static const uint32_t ms128[4][2] = {{2000, 4000}, {1300, 2600}, {1000, 2000}, {1000, 2000}};
    unsigned p = (m->fl.cr >> 8) & 3u, mx = m->fl.datasheet_max ? 1 : 0;
    uint32_t ms = sector < 4 ? ms16[p][mx] : sector == 4 ? ms64[p][mx] : ms128[p][mx];
    return (twin_time)ms * TWIN_TU_PER_MS;
}

static twin_time program_tu(const twin_mcu *m)
{
    return (m->fl.datasheet_max ? 100u : 16u) * TWIN_TU_PER_US;
}

void twin_flash_reset(twin_mcu *m)
{
    twin_flashif *f = &m->fl;
    uint32_t optcr = f->optcr ? f->optcr : 0x0FFFAAEDu;
    bool mx = f->datasheet_max;
    unsigned erases[TWIN_FLASH_SECTORS];
    memcpy(erases, f->erases, sizeof erases);
    unsigned words = f->words_programmed;
    twin_time total = f->erase_time_total, ls = f->last_erase_start, le = f->last_erase_end;
    unsigned lsec = f->last_erase_sector;
    uint32_t dlo = f->dirty_lo, dhi = f->dirty_hi;
    memset(f, 0, sizeof *f);
    f->dirty_lo = dlo;
    f->dirty_hi = dhi;
    f->optcr = optcr | 1u; /* the option bytes stay; OPTLOCK again */
    f->cr = CR_LOCK;
    f->datasheet_max = mx;
    memcpy(f->erases, erases, sizeof erases);
    f->words_programmed = words;
    f->erase_time_total = total;
    f->last_erase_start = ls;
    f->last_erase_end = le;
    f->last_erase_sector = lsec;
}

static void dirty(twin_flashif *f, uint32_t off, uint32_t len)
{
    if (f->dirty_hi <= f->dirty_lo) {
        f->dirty_lo = off;
        f->dirty_hi = off + len;
        return;
    }
    if (off < f->dirty_lo) {
        f->dirty_lo = off;
    }
    if (off + len > f->dirty_hi) {
        f->dirty_hi = off + len;
    }
}

static bool wrp(const twin_mcu *m, unsigned sector)
{
    return !((m->fl.optcr >> (16 + sector)) & 1u);
}

static void update_irq(twin_mcu *m)
{
    const twin_flashif *f = &m->fl;
    bool eop = (f->sr & SR_EOP) && (f->cr & CR_EOPIE);
    bool err = (f->sr & SR_OPERR) && (f->cr & CR_ERRIE);
    twin_mcu_irq(m, TWIN_IRQ_FLASH, eop || err);
}

static void set_error(twin_mcu *m, uint32_t flags)
{
    twin_flashif *f = &m->fl;
    f->sr |= flags;
    if (f->cr & CR_ERRIE) {
        f->sr |= SR_OPERR;
    }
    update_irq(m);
}

static void finish_op(twin_mcu *m)
{
    twin_flashif *f = &m->fl;
    if (f->op == 1 || f->op == 2) {
        unsigned first = f->op == 1 ? f->op_sector : 0, last = f->op == 1 ? f->op_sector : TWIN_FLASH_SECTORS - 1;
        for (unsigned s = first; s <= last; s++) {
            uint32_t start, size;
            sector_span(s, &start, &size);
            memset(m->flash + start, 0xFF, size);
            dirty(f, start, size);
            f->erases[s]++;
        }
        f->last_erase_end = m->now;
        twin_mcu_log(m, "flash: sector %u erased (%.3f s)", f->op_sector,
                     (double)(m->now - f->last_erase_start) / (double)TWIN_TU_HZ);
    }
    f->op = 0;
    f->sr &= ~SR_BSY;
    f->busy_until = 0;
    if (f->cr & CR_EOPIE) {
        f->sr |= SR_EOP;
    }
    update_irq(m);
}

void twin_flash_advance(twin_mcu *m)
{
    if (m->fl.op && m->fl.busy_until <= m->now) {
        finish_op(m);
    }
}

twin_time twin_flash_next(const twin_mcu *m)
{
    return m->fl.op ? m->fl.busy_until : TWIN_NEVER;
}

/* The bus stalls until the running operation ends. */
static void wait_idle(twin_mcu *m)
{
    if (m->fl.op && m->fl.busy_until > m->now) {
        twin_mcu_advance(m, m->fl.busy_until);
    }
    twin_flash_advance(m);
}

static void start_erase(twin_mcu *m)
{
    twin_flashif *f = &m->fl;
    bool ser = f->cr & CR_SER, mer = f->cr & CR_MER;
    if ((ser && mer) || (f->cr & CR_PG) || (!ser && !mer)) {
        set_error(m, SR_PGSERR);
        return;
    }
    unsigned snb = (f->cr >> 3) & 0xFu;
    if (ser && snb >= TWIN_FLASH_SECTORS) {
        set_error(m, SR_PGSERR);
        twin_mcu_log(m, "flash: erase of sector %u: no such sector (PGSERR)", snb);
        return;
    }
    if (psize_bytes(f->cr) == 8) {
        twin_mcu_stop(m, 0x40023C10u, "flash erase at x64 parallelism: needs VPP, which the board does not have");
        return;
    }
    if (mer) {
        for (unsigned s = 0; s < TWIN_FLASH_SECTORS; s++) {
            if (wrp(m, s)) {
                set_error(m, SR_WRPERR);
                return;
            }
        }
    } else if (wrp(m, snb) || ((m->faults.erase_error_sectors >> snb) & 1u)) {
        set_error(m, SR_WRPERR);
        twin_mcu_log(m, "flash: erase of sector %u refused (WRPERR%s)", snb,
                     ((m->faults.erase_error_sectors >> snb) & 1u) ? ", injected" : "");
        return;
    }
    f->op = mer ? 2 : 1;
    f->op_sector = mer ? 0 : snb;
    twin_time d = mer ? 8000u * TWIN_TU_PER_MS : twin_flash_erase_tu(m, snb);
    f->busy_until = m->now + d;
    f->sr |= SR_BSY;
    f->last_erase_start = m->now;
    f->last_erase_sector = f->op_sector;
    f->erase_time_total += d;
    twin_mcu_schedule(m, f->busy_until);
    twin_mcu_log(m, "flash: erasing sector %u (%.3f s)", f->op_sector, (double)d / (double)TWIN_TU_HZ);
}

uint32_t twin_flash_read(twin_mcu *m, uint32_t off)
{
    twin_flashif *f = &m->fl;
    twin_flash_advance(m);
    switch (off) {
    case 0x00:
        return f->acr;
    case 0x04: /* KEYR and OPTKEYR: write only */
    case 0x08:
        return 0;
    case 0x0C:
        return f->sr | (f->op ? SR_BSY : 0u);
    case 0x10:
        return f->cr;
    case 0x14:
        return f->optcr;
    default:
        twin_mcu_stop(m, 0x40023C00u + off, "read of FLASH+0x%02X: no such register (RM0090 Table 17)", off);
        return 0;
    }
}

void twin_flash_write(twin_mcu *m, uint32_t off, uint32_t v)
{
    twin_flashif *f = &m->fl;
    twin_flash_advance(m);
    switch (off) {
    case 0x00: {
        uint32_t ws = v & 7u;
        if (v & 8u) {
            twin_mcu_stop(m, 0x40023C00u, "FLASH_ACR.LATENCY bit 3: reserved on the STM32F405");
        }
        if (ws < m->flash_ws_required) {
            twin_mcu_stop(m, 0x40023C00u, "FLASH_ACR.LATENCY %u at HCLK %u Hz: RM0090 Table 10 needs %u", ws,
                          m->clk.hclk, m->flash_ws_required);
        }
        uint32_t nv = v & 0x1F07u;
        /* The cache resets act only with their cache disabled. */
        if ((nv & (1u << 11)) && (nv & (1u << 9))) {
            nv &= ~(1u << 11);
        }
        if ((nv & (1u << 12)) && (nv & (1u << 10))) {
            nv &= ~(1u << 12);
        }
        f->acr = nv;
        break;
    }
    case 0x04:
        if (f->locked_for_good) {
            break;
        }
        if (!(f->cr & CR_LOCK)) {
            f->locked_for_good = true;
            twin_mcu_stop(m, 0x40023C04u, "FLASH_KEYR written while unlocked: RM0090 3.5.1, a bus error");
            break;
        }
        if (f->key_state == 0 && v == KEY1) {
            f->key_state = 1;
        } else if (f->key_state == 1 && v == KEY2) {
            f->key_state = 0;
            f->cr &= ~CR_LOCK;
        } else {
            f->locked_for_good = true;
            f->key_state = 0;
            twin_mcu_stop(m, 0x40023C04u,
                          "FLASH_KEYR: wrong key sequence (0x%08X): locked until reset and a bus "
                          "error (RM0090 3.5.1)",
                          v);
        }
        break;
    case 0x08:
        if (f->optkey_state == 0 && v == OPTKEY1) {
            f->optkey_state = 1;
        } else if (f->optkey_state == 1 && v == OPTKEY2) {
            f->optkey_state = 0;
            f->optcr &= ~1u;
        } else {
            f->optkey_state = 0;
            twin_mcu_stop(m, 0x40023C08u, "FLASH_OPTKEYR: wrong key sequence");
        }
        break;
    case 0x0C:
        f->sr &= ~(v & (SR_EOP | SR_OPERR | SR_WRPERR | SR_PGAERR | SR_PGPERR | SR_PGSERR));
        update_irq(m);
        break;
    case 0x10:
        if (f->op) {
            wait_idle(m);
        }
        if (f->cr & CR_LOCK) {
            break; /* locked: ignored */
        }
        if (v & (1u << 23)) {
            twin_mcu_stop(m, 0x40023C10u, "FLASH_CR bit 23: reserved");
        }
        f->cr = v & 0x8300037Fu;
        if (((v >> 8) & 3u) != 2u && (v & (CR_PG | CR_SER | CR_MER))) {
            twin_mcu_log(m, "flash: PSIZE x%u (the board's 3.3 V allows x32)", 8u * psize_bytes(v));
        }
        if (v & CR_STRT) {
            start_erase(m);
        }
        update_irq(m);
        break;
    case 0x14:
        if (f->optcr & 1u) {
            break;
        }
        if (v & 2u) {
            twin_mcu_log(m, "option bytes programmed: 0x%08X", v & ~3u);
            f->optcr = (v & ~2u) | (f->optcr & 1u);
        } else {
            f->optcr = (f->optcr & 3u) | (v & ~3u);
        }
        break;
    default:
        twin_mcu_stop(m, 0x40023C00u + off, "write of FLASH+0x%02X: no such register (RM0090 Table 17)", off);
        break;
    }
}

void twin_mcu_flash_store(twin_mcu *m, uint32_t addr, unsigned size, uint32_t value, uint8_t out[4])
{
    twin_flashif *f = &m->fl;
    bool otp = addr >= TWIN_OTP_PAGE && addr < TWIN_OTP_PAGE + TWIN_OTP_PAGE_SIZE;
    uint8_t *cell = otp ? m->otp + (addr - TWIN_OTP_PAGE) : m->flash + (addr - TWIN_FLASH_BASE);
    memcpy(out, cell, size);
    if (f->op) {
        wait_idle(m); /* a second program waits for the first */
    }
    if (otp && addr >= TWIN_OTP_LOCK + 16u) {
        twin_mcu_stop(m, addr, "write to 0x%08X: the unique id and flash size are read-only", addr);
        return;
    }
    if (!(f->cr & CR_PG) || (f->cr & CR_LOCK) || (f->cr & (CR_SER | CR_MER))) {
        set_error(m, SR_PGSERR);
        twin_mcu_log(m, "flash: write to 0x%08X without PG (PGSERR): cells unchanged", addr);
        return;
    }
    if (size != psize_bytes(f->cr)) {
        set_error(m, SR_PGPERR);
        twin_mcu_log(m, "flash: %u-byte write at PSIZE x%u (PGPERR)", size, 8u * psize_bytes(f->cr));
        return;
    }
    if (addr & (size - 1u)) {
        set_error(m, SR_PGAERR);
        return;
    }
    if (otp) {
        if (addr < TWIN_OTP_LOCK) {
            unsigned block = (addr - TWIN_OTP_PAGE) / 32u;
            if (m->otp[0x200 + block] == 0x00) {
                set_error(m, SR_WRPERR);
                twin_mcu_log(m, "flash: OTP block %u is locked (WRPERR)", block);
                return;
            }
        }
    } else {
        uint32_t start, ssz;
        int s = twin_flash_sector_of(addr - TWIN_FLASH_BASE, &start, &ssz);
        if (s < 0 || wrp(m, (unsigned)s)) {
            set_error(m, SR_WRPERR);
            return;
        }
    }
    bool stuck = !otp && m->faults.program_error_addr && (addr & ~3u) == (m->faults.program_error_addr & ~3u);
    for (unsigned i = 0; i < size; i++) {
        uint8_t b = (uint8_t)(value >> (8 * i));
        if (!stuck) {
            out[i] = (uint8_t)(cell[i] & b);
        }
    }
    memcpy(cell, out, size);
    if (!otp) {
        dirty(f, addr - TWIN_FLASH_BASE, size);
    }
    if (stuck) {
        twin_mcu_log(m, "flash: word 0x%08X did not take 0x%08X (injected stuck cells)", addr, value);
    }
    f->words_programmed++;
    f->op = 3;
    f->op_addr = addr;
    f->busy_until = m->now + program_tu(m);
    f->sr |= SR_BSY;
    twin_mcu_schedule(m, f->busy_until);
}

void twin_flash_load(twin_mcu *m, uint32_t addr, const uint8_t *data, uint32_t len)
{
    for (uint32_t i = 0; i < len; i++) {
        uint32_t a = addr + i;
        if (a >= TWIN_FLASH_BASE && a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE) {
            m->flash[a - TWIN_FLASH_BASE] &= data[i];
            dirty(&m->fl, a - TWIN_FLASH_BASE, 1);
        } else if (a >= TWIN_OTP_PAGE && a < TWIN_OTP_LOCK + 16u) {
            m->otp[a - TWIN_OTP_PAGE] &= data[i];
        }
    }
}

void twin_flash_erase_now(twin_mcu *m, unsigned sector)
{
    uint32_t start, size;
    if (sector >= TWIN_FLASH_SECTORS) {
        return;
    }
    sector_span(sector, &start, &size);
    memset(m->flash + start, 0xFF, size);
    dirty(&m->fl, start, size);
}
