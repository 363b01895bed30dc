/* twin.c - the engine: a Cortex-M4 under Unicorn on the chip of
 * twin_mcu.h (see twin.h for what is modelled and how time is counted):
 * Unicorn and Capstone opened, the memory map, the CPU's part of a reset,
 * the run loop, the statistics. The hooks are twin_hooks.c, the
 * exceptions twin_exc.c, the code's decoding twin_decode.c.
 *
 * Memory: the flash (1 MiB at 0x08000000 and its boot alias at 0), the OTP
 * page, SRAM, CCM RAM are host arrays mapped into Unicorn; the flash and
 * OTP read-only to the CPU (their stores reach the flash interface through
 * a hook). Peripherals (0x40000000..0x4007FFFF) and the PPB
 * (0xE0000000..0xE00FFFFF) are MMIO regions dispatched to the models;
 * anything else is unmapped: an access stops the run. */
#include "host-sim/twin/twin.h"

#include <stdlib.h>
#include <string.h>

#include "host-sim/twin/twin_engine.h"

twin_mcu *twin_chip(twin *t)
{
    return &t->m;
}
twin_time twin_now(const twin *t)
{
    return t->m.now;
}
bool twin_stopped(const twin *t)
{
    return t->m.stopped;
}
const char *twin_stop_message(const twin *t)
{
    return t->m.stop_msg;
}
uint32_t twin_stop_pc(const twin *t)
{
    return t->stop_pc;
}
const twin_stats *twin_get_stats(const twin *t)
{
    return &t->st;
}

uint32_t twin_reg(twin *t, int uc_reg)
{
    uint32_t v = 0;
    uc_reg_read(t->uc, uc_reg, &v);
    return v;
}

void twin_wreg(twin *t, int r, uint32_t v)
{
    uc_reg_write(t->uc, r, &v);
}

/* QEMU caches the M profile's mode in its TB flags; writing NZCV rebuilds
 * them after IPSR or the EPSR changed. */
void twin_rebuild_flags(twin *t)
{
    uint32_t v = twin_reg(t, UC_ARM_REG_APSR_NZCV);
    twin_wreg(t, UC_ARM_REG_APSR_NZCV, v);
}

bool twin_in_flash(uint32_t a)
{
    return (a >= TWIN_FLASH_BASE && a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE) || a < TWIN_FLASH_SIZE;
}

uint8_t *twin_host_ptr(twin *t, uint32_t a, uint32_t len)
{
    twin_mcu *m = &t->m;
    if (a >= TWIN_FLASH_BASE && a + len <= TWIN_FLASH_BASE + TWIN_FLASH_SIZE) {
        return m->flash + (a - TWIN_FLASH_BASE);
    }
    if (a + len <= TWIN_FLASH_SIZE) {
        return m->flash + a;
    }
    if (a >= TWIN_SRAM_BASE && a + len <= TWIN_SRAM_BASE + TWIN_SRAM_SIZE) {
        return m->sram + (a - TWIN_SRAM_BASE);
    }
    if (a >= TWIN_CCM_BASE && a + len <= TWIN_CCM_BASE + TWIN_CCM_SIZE) {
        return m->ccm + (a - TWIN_CCM_BASE);
    }
    if (a >= TWIN_OTP_PAGE && a + len <= TWIN_OTP_PAGE + TWIN_OTP_PAGE_SIZE) {
        return m->otp + (a - TWIN_OTP_PAGE);
    }
    return NULL;
}

void twin_spend(twin *t, uint32_t cycles)
{
    t->m.cycles += cycles;
    t->m.now += (twin_time)cycles * t->m.clk.tu_hclk;
}

void twin_drop_code(twin *t, uint32_t lo, uint32_t hi)
{
    /* only the range: a whole flush would clear Unicorn's 1 GiB code buffer */
    uc_ctl_remove_cache(t->uc, TWIN_FLASH_BASE + lo, TWIN_FLASH_BASE + hi);
    uc_ctl_remove_cache(t->uc, lo, hi);
    memset(t->cache, 0, (1u << TWIN_BLOCK_CACHE_BITS) * sizeof *t->cache);
}

int twin_patch_code(twin *t, uint32_t addr, const void *bytes, uint32_t len)
{
    if (addr < TWIN_FLASH_BASE || len > TWIN_FLASH_SIZE || addr - TWIN_FLASH_BASE > TWIN_FLASH_SIZE - len) {
        return -1;
    }
    twin_apply_fixups(t);
    uint32_t off = addr - TWIN_FLASH_BASE;
    memcpy(t->m.flash + off, bytes, len);
    twin_drop_code(t, off & ~1u, off + len + 1u);
    return 0;
}

/* ---- set-up, reset, run ---- */

twin *twin_new(const twin_board_ops *board, void *board_ctx, char *err, size_t errlen)
{
    twin *t = calloc(1, sizeof *t);
    if (!t) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    t->cache = calloc(1u << TWIN_BLOCK_CACHE_BITS, sizeof *t->cache);
    t->cover = calloc(TWIN_FLASH_SIZE / 16, 1);
    if (!t->cache || !t->cover || twin_mcu_init(&t->m, board, board_ctx) != 0) {
        snprintf(err, errlen, "out of memory");
        twin_free(t);
        return NULL;
    }
    uc_err e = uc_open(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS, &t->uc);
    if (e == UC_ERR_OK) {
        e = uc_ctl_set_cpu_model(t->uc, UC_CPU_ARM_CORTEX_M4);
    }
    if (e != UC_ERR_OK) {
        snprintf(err, errlen, "unicorn: %s", uc_strerror(e));
        twin_free(t);
        return NULL;
    }
    if (cs_open(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS, &t->cs) != CS_ERR_OK) {
        snprintf(err, errlen, "capstone: cs_open failed");
        twin_free(t);
        return NULL;
    }
    cs_option(t->cs, CS_OPT_DETAIL, CS_OPT_ON);
    twin_mcu *m = &t->m;
    struct {
        uint32_t addr, size;
        uint8_t *p;
        uint32_t perms;
    } maps[] = {
        {0, TWIN_FLASH_SIZE, m->flash, UC_PROT_READ | UC_PROT_EXEC},
        {TWIN_FLASH_BASE, TWIN_FLASH_SIZE, m->flash, UC_PROT_READ | UC_PROT_EXEC},
        {TWIN_OTP_PAGE, TWIN_OTP_PAGE_SIZE, m->otp, UC_PROT_READ},
        {TWIN_CCM_BASE, TWIN_CCM_SIZE, m->ccm, UC_PROT_READ | UC_PROT_WRITE},
        {TWIN_SRAM_BASE, TWIN_SRAM_SIZE, m->sram, UC_PROT_ALL},
    };
    for (size_t i = 0; i < sizeof maps / sizeof maps[0] && e == UC_ERR_OK; i++) {
        e = uc_mem_map_ptr(t->uc, maps[i].addr, maps[i].size, maps[i].perms, maps[i].p);
    }
    if (e == UC_ERR_OK) {
        e = twin_hooks_install(t);
    }
    if (e != UC_ERR_OK) {
        snprintf(err, errlen, "unicorn: %s", uc_strerror(e));
        twin_free(t);
        return NULL;
    }
    t->service_period = TWIN_TU_PER_MS;
    t->next_service = TWIN_NEVER;
    t->run_end = 0;
    return t;
}

void twin_free(twin *t)
{
    if (!t) {
        return;
    }
    if (t->uc) {
        uc_close(t->uc);
    }
    if (t->cs) {
        cs_close(&t->cs);
    }
    twin_mcu_free(&t->m);
    free(t->cache);
    free(t->cover);
    free(t);
}

void twin_set_service(twin *t, twin_service_fn fn, void *ctx, twin_time period)
{
    t->service = fn;
    t->service_ctx = ctx;
    t->service_period = period ? period : TWIN_TU_PER_MS;
    t->next_service = t->m.now + t->service_period;
}

void twin_set_pacing(twin *t, double factor)
{
    t->pacing = factor;
    clock_gettime(CLOCK_MONOTONIC, &t->wall0);
    t->virt0 = t->m.now;
    if (t->next_service == TWIN_NEVER) {
        t->next_service = t->m.now + t->service_period;
    }
}

void twin_reset_tick_stats(twin *t)
{
    t->st.tick_count = 0;
    t->st.tick_cycles_sum = 0;
    t->st.tick_cycles_min = t->st.tick_cycles_max = 0;
}

/* The CPU's part of a reset (B1.5.5 TakeReset): the registers, the main
 * stack and the reset vector from address 0 (the flash, BOOT0 = 0). */
static void cpu_reset(twin *t)
{
    twin_mcu *m = &t->m;
    twin_apply_fixups(t);
    /* Code translated from flash that has been erased or programmed since
     * is dropped */
    if (m->fl.dirty_hi > m->fl.dirty_lo) {
        twin_drop_code(t, m->fl.dirty_lo, m->fl.dirty_hi);
        m->fl.dirty_lo = m->fl.dirty_hi = 0;
    }
    uint32_t sp, pc;
    memcpy(&sp, m->flash, 4);
    memcpy(&pc, m->flash + 4, 4);
    for (int r = UC_ARM_REG_R0; r <= UC_ARM_REG_R12; r++) {
        twin_wreg(t, r, 0);
    }
    twin_wreg(t, UC_ARM_REG_PRIMASK, 0);
    twin_wreg(t, UC_ARM_REG_BASEPRI, 0);
    twin_wreg(t, UC_ARM_REG_FAULTMASK, 0);
    twin_wreg(t, UC_ARM_REG_CONTROL, 0);
    twin_wreg(t, UC_ARM_REG_PSP, 0);
    twin_wreg(t, UC_ARM_REG_MSP, sp & ~3u);
    twin_wreg(t, UC_ARM_REG_IPSR, 0);
    twin_wreg(t, UC_ARM_REG_EPSR, 1u << 24);
    twin_wreg(t, UC_ARM_REG_LR, 0xFFFFFFFFu);
    twin_rebuild_flags(t);
    twin_wreg(t, UC_ARM_REG_PC, pc);
    if (!(pc & 1u)) {
        twin_mcu_stop(m, 4, "reset vector 0x%08X is not a Thumb address (a blank or wrong flash?)", pc);
    }
    t->tick_in = false;
    t->deliverable = false;
    m->irq_dirty = true;
    t->st.resets++;
}

void twin_power_on(twin *t)
{
    twin_mcu_reset(&t->m, TWIN_RESET_POWER_ON);
    cpu_reset(t);
}

void twin_pin_reset(twin *t)
{
    twin_mcu_reset(&t->m, TWIN_RESET_PIN);
    cpu_reset(t);
}

int twin_run_until(twin *t, twin_time t_end)
{
    twin_mcu *m = &t->m;
    t->run_end = t_end;
    if (t->next_service == TWIN_NEVER && t->service) {
        t->next_service = m->now + t->service_period;
    }
    while (!m->stopped && m->now < t_end) {
        if (m->reset_pending) {
            twin_reset_kind k = m->reset_kind;
            twin_mcu_log(m, "reset (%s)",
                         k == TWIN_RESET_IWDG       ? "IWDG"
                         : k == TWIN_RESET_SOFTWARE ? "software"
                                                    : "other");
            twin_mcu_reset(m, k);
            cpu_reset(t);
            continue;
        }
        uint32_t pc = twin_reg(t, UC_ARM_REG_PC);
        uc_err e = uc_emu_start(t->uc, pc | 1u, TWIN_STOP_ADDR, 0, 0);
        twin_apply_fixups(t);
        if (t->sync_pending) {
            twin_take_pending_fault(t);
            continue;
        }
        if (e != UC_ERR_OK && !m->stopped) {
            twin_mcu_stop(m, pc, "unicorn: %s", uc_strerror(e));
            twin_note_stop(t, pc);
        }
        if (!m->stopped && !m->reset_pending && m->now < t_end &&
            twin_reg(t, UC_ARM_REG_PC) == (TWIN_STOP_ADDR & ~1u)) {
            twin_mcu_stop(m, 0, "the CPU reached address 0x%08X", TWIN_STOP_ADDR);
        }
    }
    if (m->reset_pending && !m->stopped) {
        twin_reset_kind k = m->reset_kind;
        twin_mcu_reset(m, k);
        cpu_reset(t);
    }
    return m->stopped ? 1 : 0;
}

int twin_run_for(twin *t, twin_time d)
{
    return twin_run_until(t, t->m.now + d);
}
