/* twin_hooks.c - the hooks through which Unicorn hands the twin what it
 * does not model itself: every access to the peripheral space
 * (0x40000000..0x4007FFFF) and the PPB (0xE0000000..0xE00FFFFF)
 * dispatched to the chip's models (twin_mcu_read/write), stores into the
 * read-only flash and OTP (the flash interface decides what the cells
 * hold), unmapped accesses and fetches from execute-never regions (the
 * run stops, or with twin_set_chip_faults the chip's BusFault or
 * MemManage fault), the CPU's exceptions (an exception return, SVC,
 * undefined instructions, BKPT), and before each block:
 * its time, the flash's stall, the models' events, the service and the
 * pacing, and the interrupt that preempts.
 *
 * Unicorn 2.0 (Debian's libunicorn2) runs Thumb-2 with the M profile's
 * registers (PRIMASK, BASEPRI, FAULTMASK, CONTROL, MSP, PSP, IPSR) but
 * stubs out its NVIC: it takes no interrupt and reports an exception
 * return (a BX to 0xFFFFFFxx in Handler mode) as EXCP_EXCEPTION_EXIT to an
 * interrupt hook. So interrupts are taken at block boundaries (the block
 * hook runs before a block executes: writing the PC there abandons the
 * block and continues at the vector), returns in the interrupt hook. The
 * flash and OTP are read-only to the CPU: a store reaches the
 * write-protection hook, and since the hook can not veto it, the cells are
 * corrected to what the flash makes of it before anything can read them
 * (the next block, the next peripheral access). */
#include <string.h>

#include "host-sim/twin/twin_engine.h"

#include "host-sim/twin/twin_hex.h"

/* QEMU's exception numbers as Unicorn's interrupt hook reports them
 * (target/arm/cpu.h). */
enum {
    EXCP_UDEF = 1,
    EXCP_SWI = 2,
    EXCP_PREFETCH_ABORT = 3,
    EXCP_DATA_ABORT = 4,
    EXCP_BKPT = 7,
    EXCP_EXCEPTION_EXIT = 8,
    EXCP_HLT_ = 0x10001,
    EXCP_NOCP = 17,
    EXCP_INVSTATE = 18,
    EXCP_STKOF = 19,
    EXCP_LAZYFP = 20,
    EXCP_LSERR = 21,
    EXCP_UNALIGNED = 22,
    EXCP_DIVBYZERO = 23,
};

void twin_apply_fixups(twin *t)
{
    for (unsigned i = 0; i < t->nfix; i++) {
        memcpy(t->fix[i].cell, t->fix[i].bytes, t->fix[i].size);
    }
    t->nfix = 0;
}

/* Fault status bits (ARMv7-M B3.2.15) and where execute-never begins. */
#define CFSR_IACCVIOL    (1u << 0)
#define CFSR_IBUSERR     (1u << 8)
#define CFSR_PRECISERR   (1u << 9)
#define CFSR_IMPRECISERR (1u << 10)
#define CFSR_BFARVALID   (1u << 15)
#define XN_START         0x40000000u

void twin_set_chip_faults(twin *t, bool on)
{
    t->chip_faults = on;
}

void twin_take_pending_fault(twin *t)
{
    if (!t->sync_pending) {
        return;
    }
    t->sync_pending = false;
    if (t->sync_cfsr & CFSR_BFARVALID) {
        t->m.core.bfar = t->sync_addr;
    }
    twin_exc_fault(t, t->sync_exc, t->sync_cfsr, t->sync_pc, "bus error");
}

/* An instruction fetch from an execute-never region of the default memory
 * map (the peripherals, devices, the system space: ARMv7-M B3.1): a
 * MemManage fault (IACCVIOL) with twin_set_chip_faults, else the run stops. */
static void fetch_fault(twin *t, uint32_t a)
{
    if (t->chip_faults && a >= XN_START) {
        twin_exc_fault(t, TWIN_EXC_MEMMANAGE, CFSR_IACCVIOL, a, "instruction fetch from an execute-never region");
        return;
    }
    twin_mcu_stop(&t->m, a, "instruction fetch from 0x%08X: %s", a,
                  a >= XN_START ? "an execute-never region (a MemManage fault on the chip)"
                                : "not modelled (a fault on the chip)");
    t->stop_pc = a, t->located = true;
}

static void stop_now(twin *t)
{
    uc_emu_stop(t->uc);
}

static void pace(twin *t)
{
    if (t->pacing <= 0) {
        return;
    }
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    double wall = (double)(now.tv_sec - t->wall0.tv_sec) + (double)(now.tv_nsec - t->wall0.tv_nsec) * 1e-9;
    double virt = (double)(t->m.now - t->virt0) / (double)TWIN_TU_HZ / t->pacing;
    if (virt > wall + 0.0005) {
        double d = virt - wall;
        struct timespec ts = {.tv_sec = (time_t)d, .tv_nsec = (long)((d - (double)(time_t)d) * 1e9)};
        nanosleep(&ts, NULL);
    }
}

static void on_block(uc_engine *uc, uint64_t address, uint32_t size, void *user)
{
    (void)uc;
    twin *t = user;
    twin_mcu *m = &t->m;
    uint32_t a = (uint32_t)address;
    if (t->nfix) {
        twin_apply_fixups(t);
    }
    t->cur_block = a;
    t->cur_size = size;
    if (a >= XN_START) {
        fetch_fault(t, a);
        if (m->stopped) {
            stop_now(t);
        }
        return;
    }
    if (m->stopped || m->reset_pending || m->now >= t->run_end) {
        stop_now(t);
        return;
    }
    if (m->fl.op && m->fl.busy_until > m->now && twin_in_flash(a)) {
        /* every fetch from flash waits for the operation (RM0090 3.6) */
        twin_time d = m->fl.busy_until - m->now;
        t->st.stall_tu += d;
        m->cycles += d / m->clk.tu_hclk;
        twin_mcu_advance(m, m->fl.busy_until);
        if (m->reset_pending || m->stopped) {
            stop_now(t);
            return;
        }
    }
    if (m->now >= m->deadline) {
        twin_mcu_advance(m, m->now);
        if (m->reset_pending || m->stopped) {
            stop_now(t);
            return;
        }
    }
    if (m->now >= t->next_service) {
        t->next_service = m->now + t->service_period;
        pace(t);
        if (t->service) {
            t->service(t->service_ctx, t);
        }
        if (m->stopped || m->reset_pending) {
            stop_now(t);
            return;
        }
    }
    if (m->irq_dirty || t->deliverable) {
        int e = twin_exc_preempting(t);
        if (e > 0) {
            (void)twin_exc_take(t, e, a);
            return; /* the block is abandoned: the vector runs */
        }
    }
    twin_blk *b = twin_block_of(t, a, size);
    uint32_t c = twin_block_cycles(t, b);
    twin_spend(t, c);
    t->st.blocks++;
    t->st.instructions += b->n;
}

static void on_intr(uc_engine *uc, uint32_t intno, void *user)
{
    (void)uc;
    twin *t = user;
    twin_mcu *m = &t->m;
    if (t->nfix) {
        twin_apply_fixups(t);
    }
    uint32_t pc = twin_reg(t, UC_ARM_REG_PC);
    switch (intno) {
    case EXCP_EXCEPTION_EXIT:
        twin_exc_return(t);
        break;
    case EXCP_UDEF:
        twin_exc_fault(t, TWIN_EXC_USAGEFAULT, 1u << 16, pc, "undefined instruction");
        break;
    case EXCP_NOCP:
        twin_exc_fault(t, TWIN_EXC_USAGEFAULT, 1u << 19, pc, "coprocessor instruction with the FPU off");
        break;
    case EXCP_INVSTATE:
        twin_exc_fault(t, TWIN_EXC_USAGEFAULT, 1u << 17, pc, "invalid state (ARM instruction set)");
        break;
    case EXCP_UNALIGNED:
        twin_exc_fault(t, TWIN_EXC_USAGEFAULT, 1u << 24, pc, "unaligned access");
        break;
    case EXCP_DIVBYZERO:
        twin_exc_fault(t, TWIN_EXC_USAGEFAULT, 1u << 25, pc, "division by zero");
        break;
    case EXCP_SWI: {
        /* SVC: taken as SVCall with the next instruction to return to */
        if (!twin_exc_take(t, TWIN_EXC_SVCALL, pc)) {
            break;
        }
        break;
    }
    case EXCP_BKPT:
        if (t->chip_faults) {
            twin_exc_debug_event(t, pc);
        } else {
            twin_mcu_stop(m, pc, "BKPT at 0x%08X: no debugger (HardFault with DEBUGEVT on the chip)", pc);
        }
        break;
    case EXCP_PREFETCH_ABORT:
        /* a fetch from the peripherals or the PPB (Unicorn's MMIO) */
        fetch_fault(t, pc);
        break;
    default:
        twin_mcu_stop(m, pc, "CPU exception %u at 0x%08X: not modelled", intno, pc);
        break;
    }
    if (m->stopped) {
        stop_now(t);
    }
}

/* Unicorn reports an undefined instruction here (not to the interrupt
 * hook) and ends uc_emu_start; the run loop goes on from the vector. */
static bool on_invalid(uc_engine *uc, void *user)
{
    (void)uc;
    twin *t = user;
    if (t->nfix) {
        twin_apply_fixups(t);
    }
    uint32_t pc = twin_reg(t, UC_ARM_REG_PC);
    twin_exc_fault(t, TWIN_EXC_USAGEFAULT, 1u << 16, pc, "undefined instruction");
    return true;
}

static uint64_t mmio_read(twin *t, uint32_t addr, unsigned size)
{
    twin_mcu *m = &t->m;
    if (t->nfix) {
        twin_apply_fixups(t);
    }
    if (m->now >= m->deadline) {
        twin_mcu_advance(m, m->now);
    }
    uint32_t v = twin_mcu_read(m, addr, size);
    if (m->stopped) {
        twin_note_stop(t, addr);
    }
    if (m->stopped || m->reset_pending) {
        stop_now(t);
    }
    return v;
}

static void mmio_write(twin *t, uint32_t addr, unsigned size, uint64_t value)
{
    twin_mcu *m = &t->m;
    if (t->nfix) {
        twin_apply_fixups(t);
    }
    if (m->now >= m->deadline) {
        twin_mcu_advance(m, m->now);
    }
    twin_mcu_write(m, addr, size, (uint32_t)value);
    if (m->stopped) {
        twin_note_stop(t, addr);
    }
    if (m->stopped || m->reset_pending) {
        stop_now(t);
    }
}

static uint64_t periph_read(uc_engine *uc, uint64_t off, unsigned size, void *user)
{
    (void)uc;
    return mmio_read(user, TWIN_PERIPH_BASE + (uint32_t)off, size);
}

static void periph_write(uc_engine *uc, uint64_t off, unsigned size, uint64_t value, void *user)
{
    (void)uc;
    mmio_write(user, TWIN_PERIPH_BASE + (uint32_t)off, size, value);
}

static uint64_t ppb_read(uc_engine *uc, uint64_t off, unsigned size, void *user)
{
    (void)uc;
    return mmio_read(user, TWIN_PPB_BASE + (uint32_t)off, size);
}

static void ppb_write(uc_engine *uc, uint64_t off, unsigned size, uint64_t value, void *user)
{
    (void)uc;
    mmio_write(user, TWIN_PPB_BASE + (uint32_t)off, size, value);
}

static bool on_wprot(uc_engine *uc, uc_mem_type type, uint64_t address, int size, int64_t value, void *user)
{
    (void)uc;
    (void)type;
    twin *t = user;
    twin_mcu *m = &t->m;
    uint32_t a = (uint32_t)address;
    bool flash = a >= TWIN_FLASH_BASE && a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE;
    bool otp = a >= TWIN_OTP_PAGE && a < TWIN_OTP_PAGE + TWIN_OTP_PAGE_SIZE;
    if ((!flash && !otp) || size < 1 || size > 4 || t->nfix == 16) {
        twin_mcu_stop(m, a, "store of %d bytes to 0x%08X: read-only memory", size, a);
        twin_note_stop(t, a);
        stop_now(t);
        return false;
    }
    if (m->now >= m->deadline) {
        twin_mcu_advance(m, m->now);
    }
    twin_fixup *f = &t->fix[t->nfix];
    f->cell = twin_host_ptr(t, a, (uint32_t)size);
    f->size = (unsigned)size;
    twin_mcu_flash_store(m, a, (unsigned)size, (uint32_t)value, f->bytes);
    t->nfix++;
    if (m->stopped) {
        twin_note_stop(t, a);
        stop_now(t);
    }
    return true;
}

static bool on_unmapped(uc_engine *uc, uc_mem_type type, uint64_t address, int size, int64_t value, void *user)
{
    (void)uc;
    (void)value;
    twin *t = user;
    uint32_t a = (uint32_t)address;
    const char *what = type == UC_MEM_FETCH_UNMAPPED   ? "fetch from"
                       : type == UC_MEM_WRITE_UNMAPPED ? "write to"
                                                       : "read of";
    if (t->chip_faults && !t->sync_pending) {
        /* the chip's bus error: a BusFault, precise with BFAR for a load,
         * imprecise for a store (the write buffer), IBUSERR for a fetch;
         * taken once Unicorn has ended the emulation on it */
        t->sync_pending = true;
        t->sync_exc = TWIN_EXC_BUSFAULT;
        t->sync_addr = a;
        if (type == UC_MEM_FETCH_UNMAPPED) {
            t->sync_cfsr = CFSR_IBUSERR;
            t->sync_pc = a;
        } else {
            t->sync_cfsr = type == UC_MEM_WRITE_UNMAPPED ? CFSR_IMPRECISERR : CFSR_PRECISERR | CFSR_BFARVALID;
            t->sync_pc = twin_locate(t, a);
        }
        return false;
    }
    twin_mcu_stop(&t->m, a, "%s 0x%08X (%d bytes): nothing mapped there (a bus fault on the chip)", what, a, size);
    if (type != UC_MEM_FETCH_UNMAPPED) {
        twin_note_stop(t, a);
    } else {
        t->stop_pc = a, t->located = true;
    }
    return false;
}

uc_err twin_hooks_install(twin *t)
{
    uc_err e = uc_mmio_map(t->uc, TWIN_PERIPH_BASE, TWIN_PERIPH_SIZE, periph_read, t, periph_write, t);
    if (e == UC_ERR_OK) {
        e = uc_mmio_map(t->uc, TWIN_PPB_BASE, TWIN_PPB_SIZE, ppb_read, t, ppb_write, t);
    }
    uc_hook h;
    if (e == UC_ERR_OK) {
        e = uc_hook_add(t->uc, &h, UC_HOOK_BLOCK, (void *)on_block, t, 1, 0);
    }
    if (e == UC_ERR_OK) {
        e = uc_hook_add(t->uc, &h, UC_HOOK_INTR, (void *)on_intr, t, 1, 0);
    }
    if (e == UC_ERR_OK) {
        e = uc_hook_add(t->uc, &h, UC_HOOK_INSN_INVALID, (void *)on_invalid, t, 1, 0);
    }
    if (e == UC_ERR_OK) {
        e = uc_hook_add(t->uc, &h, UC_HOOK_MEM_WRITE_PROT, (void *)on_wprot, t, 1, 0);
    }
    if (e == UC_ERR_OK) {
        e = uc_hook_add(t->uc, &h, UC_HOOK_MEM_UNMAPPED, (void *)on_unmapped, t, 1, 0);
    }
    return e;
}
