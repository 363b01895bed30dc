/* twin_core.c - the Cortex-M4's own peripherals in the private peripheral
 * bus (ARMv7-M Architecture Reference Manual, B3.2-B3.5, C1.8; Cortex-M4
 * TRM r0p1; the STM32F4 programming manual PM0214 for the implemented
 * priority bits and SysTick's calibration) and the STM32's DBGMCU
 * (RM0090 38.16).
 *
 *   NVIC     ISER/ICER, ISPR/ICPR, IABR, IPR (4 priority bits, 7:4), STIR
 *            for the 82 interrupts; a level-sensitive line pends while it
 *            is asserted and the interrupt is not active, and again when
 *            its handler returns with the line still high (B3.4.1)
 *   SCB      CPUID, ICSR (VECTACTIVE, VECTPENDING, ISRPENDING, RETTOBASE,
 *            PENDSV/PENDST/NMIPEND set and clear), VTOR (bits 29:9),
 *            AIRCR (VECTKEY, PRIGROUP, SYSRESETREQ), SCR, CCR (STKALIGN at
 *            reset), SHPR1-3, SHCSR (active and pended bits, the fault
 *            enables), CFSR/HFSR (rc_w1), DFSR, MMFAR, BFAR, AFSR, CPACR,
 *            the ID registers, FPCCR/FPCAR/FPDSCR, MVFR0/1
 *   SysTick  CSR (ENABLE, TICKINT, CLKSOURCE: HCLK or HCLK/8, COUNTFLAG
 *            cleared by reading), RVR, CVR (a write clears it and
 *            COUNTFLAG), CALIB (21000: 1 ms at HCLK/8 = 21 MHz, PM0214)
 *   MPU      TYPE (8 regions), CTRL, RNR, RBAR/RASR and their aliases:
 *            stored; accesses are not checked against them (the twin's
 *            limits: a stack overflow into the guard is not caught)
 *   DWT      CTRL (NUMCOMP 4), CYCCNT: the engine's cycle count while
 *            DEMCR.TRCENA and CYCCNTENA
 *   DEMCR, DHCSR (no debugger: reads 0)
 *   DBGMCU   IDCODE (DEV_ID 0x413, REV_ID 0x1007: revision 1), CR,
 *            APB1_FZ, APB2_FZ (stored: nothing halts the core)
 * The exception mechanics (stacking, EXC_RETURN, tail-chaining) are the
 * engine's (twin_exc.c); the priorities, the active and pending state are
 * here. */
#include <string.h>

#include "host-sim/twin/twin_mcu.h"

#define CPUID      0x410FC241u /* ARM, Cortex-M4, r0p1 */
#define DBG_IDCODE 0x10076413u

void twin_core_reset(twin_mcu *m)
{
    twin_core *c = &m->core;
    uint64_t from = m->cycles;
    memset(c, 0, sizeof *c);
    c->ccr = 0x00000200u;      /* STKALIGN */
    c->fpccr = 0xC0000000u;    /* ASPEN, LSPEN */
    c->dwt_ctrl = 0x40000000u; /* NUMCOMP = 4 */
    c->syst_next = TWIN_NEVER;
    c->cyccnt_from = from;
    for (int e = 0; e < TWIN_EXCEPTIONS; e++) {
        c->enabled[e] = e < TWIN_EXC_IRQ0 && e != TWIN_EXC_MEMMANAGE && e != TWIN_EXC_BUSFAULT &&
                        e != TWIN_EXC_USAGEFAULT;
    }
}

/* ---- priorities (B1.5.4) ---- */

int twin_core_exc_prio(const twin_mcu *m, int exc)
{
    const twin_core *c = &m->core;
    if (exc == 1) {
        return -3;
    }
    if (exc == TWIN_EXC_NMI) {
        return -2;
    }
    if (exc == TWIN_EXC_HARDFAULT) {
        return -1;
    }
    return c->prio[exc];
}

static int group_prio(const twin_mcu *m, int prio)
{
    if (prio < 0) {
        return prio;
    }
    unsigned g = m->core.aircr_prigroup;
    uint32_t mask = ~((2u << g) - 1u) & 0xFFu;
    return (int)((uint32_t)prio & mask);
}

int twin_core_best_pending(const twin_mcu *m, int *prio)
{
    const twin_core *c = &m->core;
    int best = -1, bp = 256;
    for (int e = 2; e < TWIN_EXCEPTIONS; e++) {
        if (!c->pending[e] || !c->enabled[e] || c->active[e]) {
            continue;
        }
        int p = twin_core_exc_prio(m, e);
        if (p < bp) {
            bp = p;
            best = e;
        }
    }
    *prio = best < 0 ? 256 : group_prio(m, bp);
    return best;
}

int twin_core_exec_prio(const twin_mcu *m, uint32_t primask, uint32_t basepri, uint32_t faultmask)
{
    const twin_core *c = &m->core;
    int p = 256;
    for (int i = 0; i < c->nactive; i++) {
        int g = group_prio(m, twin_core_exc_prio(m, c->active_stack[i]));
        if (g < p) {
            p = g;
        }
    }
    if (basepri & 0xF0u) {
        int b = group_prio(m, (int)(basepri & 0xF0u));
        if (b < p) {
            p = b;
        }
    }
    if ((primask & 1u) && p > 0) {
        p = 0;
    }
    if ((faultmask & 1u) && p > -1) {
        p = -1;
    }
    return p;
}

void twin_core_activate(twin_mcu *m, int exc)
{
    twin_core *c = &m->core;
    c->pending[exc] = false;
    c->active[exc] = true;
    if (c->nactive < TWIN_EXCEPTIONS) {
        c->active_stack[c->nactive++] = exc;
    }
    m->irq_dirty = true;
}

bool twin_core_deactivate(twin_mcu *m, int exc)
{
    twin_core *c = &m->core;
    if (exc <= 0 || exc >= TWIN_EXCEPTIONS || c->nactive == 0 || c->active_stack[c->nactive - 1] != exc ||
        !c->active[exc]) {
        return false;
    }
    c->nactive--;
    c->active[exc] = false;
    /* a level-sensitive interrupt still asserted pends again */
    if (exc >= TWIN_EXC_IRQ0 && c->level[exc - TWIN_EXC_IRQ0]) {
        c->pending[exc] = true;
    }
    m->irq_dirty = true;
    return true;
}

void twin_core_pend(twin_mcu *m, int exc)
{
    if (exc > 0 && exc < TWIN_EXCEPTIONS) {
        m->core.pending[exc] = true;
        m->irq_dirty = true;
    }
}

uint32_t twin_core_cyccnt(const twin_mcu *m)
{
    const twin_core *c = &m->core;
    if (!c->cyccnt_on) {
        return (uint32_t)c->cyccnt_base;
    }
    return (uint32_t)(c->cyccnt_base + (m->cycles - c->cyccnt_from));
}

static void cyccnt_update(twin_mcu *m)
{
    twin_core *c = &m->core;
    bool on = (c->demcr & (1u << 24)) && (c->dwt_ctrl & 1u);
    if (on == c->cyccnt_on) {
        return;
    }
    c->cyccnt_base = twin_core_cyccnt(m);
    c->cyccnt_from = m->cycles;
    c->cyccnt_on = on;
}

/* ---- SysTick (B3.3) ---- */

static twin_time syst_tu(const twin_mcu *m)
{
    return m->clk.tu_hclk * ((m->core.syst_csr & 4u) ? 1u : 8u);
}

static uint32_t syst_value(const twin_mcu *m)
{
    const twin_core *c = &m->core;
    if (!(c->syst_csr & 1u)) {
        return c->syst_base_val;
    }
    uint64_t ticks = (m->now - c->syst_base_t) / syst_tu(m);
    uint64_t v = c->syst_base_val;
    if (ticks <= v) {
        return (uint32_t)(v - ticks);
    }
    uint64_t period = (uint64_t)c->syst_rvr + 1u;
    ticks -= v + 1u; /* the tick that reloads */
    return (uint32_t)(c->syst_rvr - (ticks % period));
}

static void syst_plan(twin_mcu *m)
{
    twin_core *c = &m->core;
    if (!(c->syst_csr & 1u) || c->syst_rvr == 0) {
        c->syst_next = TWIN_NEVER;
        return;
    }
    uint32_t v = syst_value(m);
    c->syst_base_val = v;
    c->syst_base_t = m->now - ((m->now - c->syst_base_t) % syst_tu(m));
    /* it reaches 0 after v ticks (a 0 value reloads at the next tick) */
    uint64_t to = v ? v : (uint64_t)c->syst_rvr + 1u;
    c->syst_next = c->syst_base_t + to * syst_tu(m);
    twin_mcu_schedule(m, c->syst_next);
}

void twin_core_advance(twin_mcu *m)
{
    twin_core *c = &m->core;
    if (c->reset_requested && !m->reset_pending) {
        c->reset_requested = false;
        m->reset_pending = true;
        m->reset_kind = TWIN_RESET_SOFTWARE;
    }
    for (int guard = 0; guard < 4 && c->syst_next <= m->now; guard++) {
        twin_time at = c->syst_next;
        c->syst_csr |= 1u << 16; /* COUNTFLAG */
        if (c->syst_csr & 2u) {
            twin_core_pend(m, TWIN_EXC_SYSTICK);
        }
        /* value at the event is 0; the next tick reloads */
        c->syst_base_t = at;
        c->syst_base_val = 0;
        twin_time save = m->now;
        m->now = at;
        uint64_t period = (uint64_t)c->syst_rvr + 1u;
        c->syst_next = at + period * syst_tu(m);
        m->now = save;
        twin_mcu_schedule(m, c->syst_next);
    }
}

twin_time twin_core_next(const twin_mcu *m)
{
    return m->core.reset_requested ? m->now : m->core.syst_next;
}

/* ---- registers ---- */

static uint32_t shcsr_read(const twin_core *c)
{
    uint32_t v = c->shcsr & (7u << 16);
    if (c->active[TWIN_EXC_MEMMANAGE]) {
        v |= 1u << 0;
    }
    if (c->active[TWIN_EXC_BUSFAULT]) {
        v |= 1u << 1;
    }
    if (c->active[TWIN_EXC_USAGEFAULT]) {
        v |= 1u << 3;
    }
    if (c->active[TWIN_EXC_SVCALL]) {
        v |= 1u << 7;
    }
    if (c->active[TWIN_EXC_DEBUGMON]) {
        v |= 1u << 8;
    }
    if (c->active[TWIN_EXC_PENDSV]) {
        v |= 1u << 10;
    }
    if (c->active[TWIN_EXC_SYSTICK]) {
        v |= 1u << 11;
    }
    if (c->pending[TWIN_EXC_USAGEFAULT]) {
        v |= 1u << 12;
    }
    if (c->pending[TWIN_EXC_MEMMANAGE]) {
        v |= 1u << 13;
    }
    if (c->pending[TWIN_EXC_BUSFAULT]) {
        v |= 1u << 14;
    }
    if (c->pending[TWIN_EXC_SVCALL]) {
        v |= 1u << 15;
    }
    return v;
}

static uint32_t icsr_read(const twin_mcu *m)
{
    const twin_core *c = &m->core;
    uint32_t active = c->nactive ? (uint32_t)c->active_stack[c->nactive - 1] : 0u;
    int p;
    int pend = twin_core_best_pending(m, &p);
    uint32_t v = active & 0x1FFu;
    if (c->nactive <= 1) {
        v |= 1u << 11; /* RETTOBASE */
    }
    if (pend > 0) {
        v |= ((uint32_t)pend & 0x3Fu) << 12;
    }
    for (int i = 0; i < TWIN_IRQS; i++) {
        if (c->pending[TWIN_EXC_IRQ0 + i]) {
            v |= 1u << 22; /* ISRPENDING */
            break;
        }
    }
    if (c->pending[TWIN_EXC_SYSTICK]) {
        v |= 1u << 26;
    }
    if (c->pending[TWIN_EXC_PENDSV]) {
        v |= 1u << 28;
    }
    if (c->pending[TWIN_EXC_NMI]) {
        v |= 1u << 31;
    }
    return v;
}

static const struct {
    uint32_t addr, value;
} id_regs[] = {
    {0xE000ED40u, 0x00000030u}, {0xE000ED44u, 0x00000200u}, {0xE000ED48u, 0x00100000u}, {0xE000ED4Cu, 0x00000000u},
    {0xE000ED50u, 0x00100030u}, {0xE000ED54u, 0x00000000u}, {0xE000ED58u, 0x01000000u}, {0xE000ED5Cu, 0x00000000u},
    {0xE000ED60u, 0x01101110u}, {0xE000ED64u, 0x02111000u}, {0xE000ED68u, 0x21112231u}, {0xE000ED6Cu, 0x01111110u},
    {0xE000ED70u, 0x01310132u}, {0xE000EF40u, 0x10110021u}, {0xE000EF44u, 0x11000011u},
};

static uint32_t read_word(twin_mcu *m, uint32_t a)
{
    twin_core *c = &m->core;
    if (a >= 0xE000E100u && a < 0xE000E120u) {
        unsigned w = (a - 0xE000E100u) / 4;
        uint32_t v = 0;
        for (unsigned b = 0; b < 32 && 32 * w + b < TWIN_IRQS; b++) {
            if (c->enabled[TWIN_EXC_IRQ0 + 32 * w + b]) {
                v |= 1u << b;
            }
        }
        return v;
    }
    if (a >= 0xE000E180u && a < 0xE000E1A0u) {
        return read_word(m, a - 0x80u);
    }
    if ((a >= 0xE000E200u && a < 0xE000E220u) || (a >= 0xE000E280u && a < 0xE000E2A0u) ||
        (a >= 0xE000E300u && a < 0xE000E320u)) {
        unsigned w = (a & 0x1Fu) / 4;
        const bool *arr = a >= 0xE000E300u ? c->active : c->pending;
        uint32_t v = 0;
        for (unsigned b = 0; b < 32 && 32 * w + b < TWIN_IRQS; b++) {
            if (arr[TWIN_EXC_IRQ0 + 32 * w + b]) {
                v |= 1u << b;
            }
        }
        return v;
    }
    if (a >= 0xE000E400u && a < 0xE000E400u + TWIN_IRQS) {
        unsigned i = a - 0xE000E400u;
        uint32_t v = 0;
        for (unsigned k = 0; k < 4 && i + k < TWIN_IRQS; k++) {
            v |= (uint32_t)c->prio[TWIN_EXC_IRQ0 + i + k] << (8 * k);
        }
        return v;
    }
    if (a >= 0xE000ED18u && a < 0xE000ED24u) {
        unsigned e0 = 4 + (a - 0xE000ED18u);
        uint32_t v = 0;
        for (unsigned k = 0; k < 4; k++) {
            v |= (uint32_t)c->prio[e0 + k] << (8 * k);
        }
        return v;
    }
    if (a >= 0xE000ED9Cu && a <= 0xE000EDB4u) { /* RBAR/RASR aliases */
        return read_word(m, 0xE000ED9Cu + ((a - 0xE000ED9Cu) % 8));
    }
    for (size_t i = 0; i < sizeof id_regs / sizeof id_regs[0]; i++) {
        if (id_regs[i].addr == a) {
            return id_regs[i].value;
        }
    }
    switch (a) {
    case 0xE0001000u:
        return c->dwt_ctrl;
    case 0xE0001004u:
        return twin_core_cyccnt(m);
    case 0xE000E004u:
        return (TWIN_IRQS + 31) / 32 - 1; /* ICTR */
    case 0xE000E008u:
        return c->actlr;
    case 0xE000E010u: {
        uint32_t v = c->syst_csr;
        c->syst_csr &= ~(1u << 16); /* COUNTFLAG clears on read */
        return v;
    }
    case 0xE000E014u:
        return c->syst_rvr;
    case 0xE000E018u:
        return syst_value(m);
    case 0xE000E01Cu:
        return 0x00005208u;
    case 0xE000ED00u:
        return CPUID;
    case 0xE000ED04u:
        return icsr_read(m);
    case 0xE000ED08u:
        return c->vtor;
    case 0xE000ED0Cu:
        return 0xFA050000u | (c->aircr_prigroup << 8);
    case 0xE000ED10u:
        return c->scr;
    case 0xE000ED14u:
        return c->ccr;
    case 0xE000ED24u:
        return shcsr_read(c);
    case 0xE000ED28u:
        return c->cfsr;
    case 0xE000ED2Cu:
        return c->hfsr;
    case 0xE000ED30u:
        return c->dfsr;
    case 0xE000ED34u:
        return c->mmfar;
    case 0xE000ED38u:
        return c->bfar;
    case 0xE000ED3Cu:
        return 0;
    case 0xE000ED88u:
        return c->cpacr;
    case 0xE000ED90u:
        return 0x00000800u;
    case 0xE000ED94u:
        return c->mpu_ctrl;
    case 0xE000ED98u:
        return c->mpu_rnr;
    case 0xE000ED9Cu:
        return c->mpu_rbar[c->mpu_rnr & 7u] | (c->mpu_rnr & 7u);
    case 0xE000EDA0u:
        return c->mpu_rasr[c->mpu_rnr & 7u];
    case 0xE000EDF0u:
        return 0; /* DHCSR: no debugger */
    case 0xE000EDFCu:
        return c->demcr;
    case 0xE000EF34u:
        return c->fpccr;
    case 0xE000EF38u:
        return c->fpcar;
    case 0xE000EF3Cu:
        return c->fpdscr;
    case 0xE0042000u:
        return DBG_IDCODE;
    case 0xE0042004u:
        return c->dbg_cr;
    case 0xE0042008u:
        return c->dbg_apb1_fz;
    case 0xE004200Cu:
        return c->dbg_apb2_fz;
    default:
        break;
    }
    twin_mcu_stop(m, a, "read of 0x%08X: no model of this core register", a);
    return 0;
}

uint32_t twin_core_read(twin_mcu *m, uint32_t addr, unsigned size)
{
    if (size == 4) {
        return read_word(m, addr & ~3u);
    }
    /* bytes and half-words: the NVIC's and SCB's priority registers */
    if ((addr >= 0xE000E400u && addr < 0xE000E400u + TWIN_IRQS) || (addr >= 0xE000ED18u && addr < 0xE000ED24u)) {
        uint32_t w = read_word(m, addr & ~3u);
        return (w >> (8 * (addr & 3u))) & (size == 1 ? 0xFFu : 0xFFFFu);
    }
    twin_mcu_stop(m, addr, "%u-byte read of core register 0x%08X: not modelled", size, addr);
    return 0;
}

static void set_prio(twin_mcu *m, int exc, uint32_t v)
{
    m->core.prio[exc] = (uint8_t)(v & 0xF0u); /* 4 implemented bits (PM0214) */
    m->irq_dirty = true;
}

static void write_word(twin_mcu *m, uint32_t a, uint32_t v)
{
    twin_core *c = &m->core;
    if (a >= 0xE000E100u && a < 0xE000E120u) {
        unsigned w = (a - 0xE000E100u) / 4;
        for (unsigned b = 0; b < 32 && 32 * w + b < TWIN_IRQS; b++) {
            if (v & (1u << b)) {
                c->enabled[TWIN_EXC_IRQ0 + 32 * w + b] = true;
            }
        }
        m->irq_dirty = true;
        return;
    }
    if (a >= 0xE000E180u && a < 0xE000E1A0u) {
        unsigned w = (a - 0xE000E180u) / 4;
        for (unsigned b = 0; b < 32 && 32 * w + b < TWIN_IRQS; b++) {
            if (v & (1u << b)) {
                c->enabled[TWIN_EXC_IRQ0 + 32 * w + b] = false;
            }
        }
        m->irq_dirty = true;
        return;
    }
    if ((a >= 0xE000E200u && a < 0xE000E220u) || (a >= 0xE000E280u && a < 0xE000E2A0u)) {
        bool set = a < 0xE000E280u;
        unsigned w = (a & 0x1Fu) / 4;
        for (unsigned b = 0; b < 32 && 32 * w + b < TWIN_IRQS; b++) {
            if (!(v & (1u << b))) {
                continue;
            }
            unsigned irq = 32 * w + b;
            int e = (int)(TWIN_EXC_IRQ0 + irq);
            /* a line still asserted re-pends at once (not while active) */
            c->pending[e] = set || (c->level[irq] && !c->active[e]);
        }
        m->irq_dirty = true;
        return;
    }
    if (a >= 0xE000E300u && a < 0xE000E320u) {
        return; /* IABR: read only */
    }
    if (a >= 0xE000E400u && a < 0xE000E400u + TWIN_IRQS) {
        unsigned i = a - 0xE000E400u;
        for (unsigned k = 0; k < 4 && i + k < TWIN_IRQS; k++) {
            set_prio(m, (int)(TWIN_EXC_IRQ0 + i + k), v >> (8 * k));
        }
        return;
    }
    if (a >= 0xE000ED18u && a < 0xE000ED24u) {
        unsigned e0 = 4 + (a - 0xE000ED18u);
        for (unsigned k = 0; k < 4; k++) {
            if (e0 + k != 7 && e0 + k != 8 && e0 + k != 9 && e0 + k != 10 && e0 + k != 13) {
                set_prio(m, (int)(e0 + k), v >> (8 * k));
            }
        }
        return;
    }
    if (a >= 0xE000EDA4u && a <= 0xE000EDB4u) {
        write_word(m, 0xE000ED9Cu + ((a - 0xE000EDA4u) % 8), v);
        return;
    }
    switch (a) {
    case 0xE0001000u:
        if (v & ~1u & 0x0FFFFFFFu) {
            twin_mcu_stop(m, a, "DWT_CTRL 0x%08X: only CYCCNTENA is modelled", v);
        }
        c->dwt_ctrl = (c->dwt_ctrl & ~1u) | (v & 1u);
        cyccnt_update(m);
        return;
    case 0xE0001004u:
        c->cyccnt_base = v;
        c->cyccnt_from = m->cycles;
        return;
    case 0xE000E008u:
        c->actlr = v & 7u;
        return;
    case 0xE000E010u: {
        uint32_t old = c->syst_csr;
        uint32_t cur = syst_value(m);
        c->syst_csr = (c->syst_csr & (1u << 16)) | (v & 7u);
        /* started, or its clock source changed: counts on from here;
         * stopped: holds its value */
        if (((v & 1u) && !(old & 1u)) || (!((old ^ v) & 1u) && ((old ^ v) & 4u))) {
            c->syst_base_val = cur;
            c->syst_base_t = m->now;
        } else if (!(v & 1u) && (old & 1u)) {
            c->syst_base_val = cur;
        }
        syst_plan(m);
        return;
    }
    case 0xE000E014u:
        c->syst_rvr = v & 0x00FFFFFFu;
        syst_plan(m);
        return;
    case 0xE000E018u:
        c->syst_base_val = 0;
        c->syst_base_t = m->now;
        c->syst_csr &= ~(1u << 16);
        syst_plan(m);
        return;
    case 0xE000E01Cu:
        return;
    case 0xE000ED04u:
        if (v & (1u << 31)) {
            twin_core_pend(m, TWIN_EXC_NMI);
        }
        if (v & (1u << 28)) {
            twin_core_pend(m, TWIN_EXC_PENDSV);
        }
        if (v & (1u << 27)) {
            c->pending[TWIN_EXC_PENDSV] = false;
        }
        if (v & (1u << 26)) {
            twin_core_pend(m, TWIN_EXC_SYSTICK);
        }
        if (v & (1u << 25)) {
            c->pending[TWIN_EXC_SYSTICK] = false;
        }
        m->irq_dirty = true;
        return;
    case 0xE000ED08u:
        c->vtor = v & 0x3FFFFE00u;
        return;
    case 0xE000ED0Cu:
        if ((v >> 16) != 0x05FAu) {
            return; /* without the key the write is ignored (B3.2.6) */
        }
        c->aircr_prigroup = (v >> 8) & 7u;
        if (v & 3u) {
            twin_mcu_stop(m, a, "AIRCR VECTRESET/VECTCLRACTIVE: debug only (B3.2.6), not modelled");
        }
        if (v & 4u) {
            c->reset_requested = true;
            twin_mcu_schedule(m, m->now);
        }
        m->irq_dirty = true;
        return;
    case 0xE000ED10u:
        if (v & 0x16u) {
            twin_mcu_log(m, "SCR 0x%08X: sleep modes are not modelled (no WFI/WFE in the image)", v);
        }
        c->scr = v & 0x16u;
        return;
    case 0xE000ED14u:
        c->ccr = (v & 0x31Bu) | 0x200u;
        return;
    case 0xE000ED24u:
        c->shcsr = v & (7u << 16);
        c->enabled[TWIN_EXC_MEMMANAGE] = (v >> 16) & 1u;
        c->enabled[TWIN_EXC_BUSFAULT] = (v >> 17) & 1u;
        c->enabled[TWIN_EXC_USAGEFAULT] = (v >> 18) & 1u;
        m->irq_dirty = true;
        return;
    case 0xE000ED28u:
        c->cfsr &= ~v;
        return;
    case 0xE000ED2Cu:
        c->hfsr &= ~v;
        return;
    case 0xE000ED30u:
        c->dfsr &= ~v;
        return;
    case 0xE000ED34u:
        c->mmfar = v;
        return;
    case 0xE000ED38u:
        c->bfar = v;
        return;
    case 0xE000ED3Cu:
        return;
    case 0xE000ED88u:
        if (v & (0xFu << 20)) {
            twin_mcu_stop(m, a, "CPACR 0x%08X: the FPU enabled (the firmware is soft-float: not modelled)", v);
        }
        c->cpacr = v;
        return;
    case 0xE000ED94u:
        if ((v & 1u) && !(c->mpu_ctrl & 1u)) {
            twin_mcu_log(m, "MPU on: regions stored, accesses not checked (the twin's limits)");
        }
        c->mpu_ctrl = v & 7u;
        return;
    case 0xE000ED98u:
        c->mpu_rnr = v & 0xFFu;
        return;
    case 0xE000ED9Cu:
        if (v & (1u << 4)) {
            c->mpu_rnr = v & 7u;
        }
        c->mpu_rbar[c->mpu_rnr & 7u] = v & ~0x1Fu;
        return;
    case 0xE000EDA0u:
        c->mpu_rasr[c->mpu_rnr & 7u] = v;
        return;
    case 0xE000EDFCu:
        c->demcr = v & 0x010F07F1u;
        cyccnt_update(m);
        return;
    case 0xE000EF00u: /* STIR */
        if ((v & 0x1FFu) < TWIN_IRQS) {
            twin_core_pend(m, (int)(TWIN_EXC_IRQ0 + (v & 0x1FFu)));
        }
        return;
    case 0xE000EF34u:
        c->fpccr = v & 0xC00001FBu;
        return;
    case 0xE000EF38u:
        c->fpcar = v & ~7u;
        return;
    case 0xE000EF3Cu:
        c->fpdscr = v & 0x07C00000u;
        return;
    case 0xE0042004u:
        c->dbg_cr = v & 0xE7u;
        return;
    case 0xE0042008u:
        c->dbg_apb1_fz = v;
        return;
    case 0xE004200Cu:
        c->dbg_apb2_fz = v;
        return;
    default:
        break;
    }
    twin_mcu_stop(m, a, "write of 0x%08X to 0x%08X: no model of this core register", v, a);
}

void twin_core_write(twin_mcu *m, uint32_t addr, unsigned size, uint32_t v)
{
    if (size == 4) {
        write_word(m, addr & ~3u, v);
        return;
    }
    if (addr >= 0xE000E400u && addr < 0xE000E400u + TWIN_IRQS && size == 1) {
        set_prio(m, (int)(TWIN_EXC_IRQ0 + (addr - 0xE000E400u)), v);
        return;
    }
    if (addr >= 0xE000ED18u && addr < 0xE000ED24u && size == 1) {
        set_prio(m, (int)(4 + (addr - 0xE000ED18u)), v);
        return;
    }
    twin_mcu_stop(m, addr, "%u-byte write of core register 0x%08X: not modelled", size, addr);
}
