/* twin_exc.c - the exceptions Unicorn leaves out of the M profile
 * (ARMv7-M B1.5): entry (the 8-word frame on the stack in use, 8-byte
 * alignment per CCR.STKALIGN, EXC_RETURN in LR, IPSR, the vector from
 * VTOR), return (EXC_RETURN 0xFFFFFFF1, F9, FD, unstacking, the INVPC
 * checks), tail-chaining, preemption by group priority under PRIMASK,
 * BASEPRI and FAULTMASK, synchronous faults escalated to HardFault or a
 * lockup; and the control tick's cycles from the ADC interrupt's entry to
 * its return. */
#include <string.h>

#include "host-sim/twin/twin_engine.h"

static uint32_t vector_of(twin *t, int exc, bool *ok)
{
    uint32_t a = t->m.core.vtor + 4u * (uint32_t)exc, v = 0;
    const uint8_t *p = twin_host_ptr(t, a, 4);
    *ok = p != NULL;
    if (p) {
        memcpy(&v, p, 4);
    }
    return v;
}

/* Exception entry (ARMv7-M B1.5.6, PushStack and ExceptionTaken):
 * return_addr is the instruction to resume at. false if it can not be
 * taken (the run stops). */
bool twin_exc_take(twin *t, int exc, uint32_t return_addr)
{
    twin_mcu *m = &t->m;
    uc_engine *uc = t->uc;
    uint32_t ipsr = twin_reg(t, UC_ARM_REG_IPSR) & 0x1FFu;
    uint32_t control = twin_reg(t, UC_ARM_REG_CONTROL);
    bool thread = ipsr == 0, psp = thread && (control & 2u);
    uint32_t sp = twin_reg(t, psp ? UC_ARM_REG_PSP : UC_ARM_REG_MSP);
    bool align = (sp & 4u) && (m->core.ccr & (1u << 9));
    uint32_t frame = (sp - 32u) & ~(align ? 4u : 0u);
    uint32_t xpsr = twin_reg(t, UC_ARM_REG_XPSR);
    uint32_t words[8] = {
        twin_reg(t, UC_ARM_REG_R0),  twin_reg(t, UC_ARM_REG_R1),
        twin_reg(t, UC_ARM_REG_R2),  twin_reg(t, UC_ARM_REG_R3),
        twin_reg(t, UC_ARM_REG_R12), twin_reg(t, UC_ARM_REG_LR),
        return_addr & ~1u,           (xpsr & ~(1u << 9)) | (align ? 1u << 9 : 0u),
    };
    bool in_ram = (frame >= TWIN_SRAM_BASE && frame + 32u <= TWIN_SRAM_BASE + TWIN_SRAM_SIZE) ||
                  (frame >= TWIN_CCM_BASE && frame + 32u <= TWIN_CCM_BASE + TWIN_CCM_SIZE);
    if (!in_ram) {
        twin_mcu_stop(m, frame, "exception %d: stacking at 0x%08X, outside RAM", exc, frame);
        return false;
    }
    if (uc_mem_write(uc, frame, words, sizeof words) != UC_ERR_OK) {
        twin_mcu_stop(m, frame, "exception %d: stacking at 0x%08X failed", exc, frame);
        return false;
    }
    bool ok;
    uint32_t vec = vector_of(t, exc, &ok);
    if (!ok || !(vec & 1u)) {
        twin_mcu_stop(m, m->core.vtor + 4u * (uint32_t)exc,
                      "exception %d: vector 0x%08X at 0x%08X is not a Thumb address in memory (INVSTATE)", exc, vec,
                      m->core.vtor + 4u * (uint32_t)exc);
        return false;
    }
    if (psp) {
        twin_wreg(t, UC_ARM_REG_PSP, frame);
        twin_wreg(t, UC_ARM_REG_CONTROL, control & ~2u);
    } else {
        twin_wreg(t, UC_ARM_REG_MSP, frame);
    }
    twin_wreg(t, UC_ARM_REG_LR, thread ? (psp ? 0xFFFFFFFDu : 0xFFFFFFF9u) : 0xFFFFFFF1u);
    twin_wreg(t, UC_ARM_REG_IPSR, (uint32_t)exc);
    twin_wreg(t, UC_ARM_REG_EPSR, 1u << 24); /* T, no IT state */
    twin_rebuild_flags(t);
    twin_core_activate(m, exc);
    t->st.exceptions++;
    if (exc == TWIN_EXC_IRQ0 + TWIN_IRQ_ADC) {
        t->tick_entry = m->cycles;
        t->tick_in = true;
    }
    twin_spend(t, 12);
    twin_wreg(t, UC_ARM_REG_PC, vec);
    return true;
}

static void tick_done(twin *t)
{
    if (!t->tick_in) {
        return;
    }
    t->tick_in = false;
    uint64_t c = t->m.cycles - t->tick_entry;
    uint32_t c32 = c > UINT32_MAX ? UINT32_MAX : (uint32_t)c;
    twin_stats *s = &t->st;
    if (s->tick_count == 0 || c32 < s->tick_cycles_min) {
        s->tick_cycles_min = c32;
    }
    if (c32 > s->tick_cycles_max) {
        s->tick_cycles_max = c32;
    }
    s->tick_count++;
    s->tick_cycles_sum += c;
}

static int exec_prio_now(twin *t)
{
    return twin_core_exec_prio(&t->m, twin_reg(t, UC_ARM_REG_PRIMASK), twin_reg(t, UC_ARM_REG_BASEPRI),
                               twin_reg(t, UC_ARM_REG_FAULTMASK));
}

/* The pending exception that can preempt now, or -1. */
int twin_exc_preempting(twin *t)
{
    twin_mcu *m = &t->m;
    if (m->irq_dirty) {
        m->irq_dirty = false;
        t->best_exc = twin_core_best_pending(m, &t->best_prio);
        t->deliverable = t->best_exc > 0 && t->best_prio < twin_core_exec_prio(m, 0, 0, 0);
    }
    if (!t->deliverable) {
        return -1;
    }
    return t->best_prio < exec_prio_now(t) ? t->best_exc : -1;
}

/* A synchronous fault at pc (B1.5.6): its handler if enabled and of
 * higher priority than the present execution priority, else HardFault
 * (FORCED); a fault HardFault can not preempt is a lockup. */
void twin_exc_fault(twin *t, int exc, uint32_t cfsr_bits, uint32_t pc, const char *what)
{
    twin_mcu *m = &t->m;
    t->st.faults++;
    m->core.cfsr |= cfsr_bits;
    int prio = exec_prio_now(t);
    int target = exc;
    if (!m->core.enabled[exc] || twin_core_exc_prio(m, exc) >= prio || m->core.active[exc]) {
        target = TWIN_EXC_HARDFAULT;
        m->core.hfsr |= 1u << 30;
    }
    if (target == TWIN_EXC_HARDFAULT && prio <= -1) {
        twin_mcu_stop(m, pc, "lockup: %s at 0x%08X with the execution priority at %d", what, pc, prio);
        return;
    }
    twin_mcu_log(m, "%s at 0x%08X: exception %d", what, pc, target);
    (void)twin_exc_take(t, target, pc);
}

void twin_exc_return(twin *t)
{
    twin_mcu *m = &t->m;
    uint32_t exc_return = twin_reg(t, UC_ARM_REG_PC) | 1u;
    int exc = (int)(twin_reg(t, UC_ARM_REG_IPSR) & 0x1FFu);
    if (exc_return != 0xFFFFFFF1u && exc_return != 0xFFFFFFF9u && exc_return != 0xFFFFFFFDu) {
        twin_mcu_stop(m, exc_return, "exception %d returns with EXC_RETURN 0x%08X (INVPC)", exc, exc_return);
        return;
    }
    if (!twin_core_deactivate(m, exc)) {
        twin_mcu_stop(m, exc_return, "return from exception %d, which is not the active one", exc);
        return;
    }
    /* tail-chaining: a pending exception that preempts the level we
     * would return to is taken without unstacking (B1.5.12) */
    m->irq_dirty = true;
    int next = twin_exc_preempting(t);
    if (next > 0) {
        bool ok;
        uint32_t vec = vector_of(t, next, &ok);
        if (!ok || !(vec & 1u)) {
            twin_mcu_stop(m, 0, "exception %d: vector 0x%08X is not a Thumb address", next, vec);
            return;
        }
        if (exc == TWIN_EXC_IRQ0 + TWIN_IRQ_ADC) {
            twin_spend(t, 6);
            tick_done(t);
        } else {
            twin_spend(t, 6);
        }
        twin_core_activate(m, next);
        t->st.tail_chains++;
        t->st.exceptions++;
        if (next == TWIN_EXC_IRQ0 + TWIN_IRQ_ADC) {
            t->tick_entry = m->cycles - 6;
            t->tick_in = true;
        }
        twin_wreg(t, UC_ARM_REG_IPSR, (uint32_t)next);
        twin_rebuild_flags(t);
        twin_wreg(t, UC_ARM_REG_LR, exc_return);
        twin_wreg(t, UC_ARM_REG_PC, vec);
        return;
    }
    bool psp = exc_return == 0xFFFFFFFDu;
    uint32_t sp = twin_reg(t, psp ? UC_ARM_REG_PSP : UC_ARM_REG_MSP);
    const uint8_t *src = twin_host_ptr(t, sp, 32);
    if (!src) {
        twin_mcu_stop(m, sp, "exception return: unstacking from 0x%08X, outside RAM", sp);
        return;
    }
    uint32_t w[8];
    memcpy(w, src, sizeof w);
    uint32_t nsp = sp + 32u + ((w[7] & (1u << 9)) ? 4u : 0u);
    uint32_t stacked_ipsr = w[7] & 0x1FFu;
    bool to_thread = exc_return != 0xFFFFFFF1u;
    if (to_thread != (stacked_ipsr == 0) ||
        (!to_thread && (!m->core.nactive || m->core.active_stack[m->core.nactive - 1] != (int)stacked_ipsr))) {
        twin_mcu_stop(m, exc_return, "exception return to %s with a stacked IPSR of %u (INVPC)",
                      to_thread ? "Thread mode" : "Handler mode", stacked_ipsr);
        return;
    }
    if (to_thread && !psp && m->core.nactive) {
        twin_mcu_stop(m, exc_return, "return to Thread mode with exceptions still active (INVPC)");
        return;
    }
    static const int regs[6] = {UC_ARM_REG_R0, UC_ARM_REG_R1,  UC_ARM_REG_R2,
                                UC_ARM_REG_R3, UC_ARM_REG_R12, UC_ARM_REG_LR};
    for (int i = 0; i < 6; i++) {
        twin_wreg(t, regs[i], w[i]);
    }
    if (psp) {
        twin_wreg(t, UC_ARM_REG_CONTROL, twin_reg(t, UC_ARM_REG_CONTROL) | 2u);
        twin_wreg(t, UC_ARM_REG_PSP, nsp);
    } else {
        twin_wreg(t, UC_ARM_REG_MSP, nsp);
    }
    twin_wreg(t, UC_ARM_REG_XPSR_NZCVQG, w[7] & ~(1u << 9));
    twin_rebuild_flags(t);
    twin_spend(t, 10);
    if (exc == TWIN_EXC_IRQ0 + TWIN_IRQ_ADC) {
        tick_done(t);
    }
    twin_wreg(t, UC_ARM_REG_PC, w[6] | 1u);
}

void twin_exc_debug_event(twin *t, uint32_t pc)
{
    twin_mcu *m = &t->m;
    t->st.faults++;
    m->core.hfsr |= 1u << 31; /* DEBUGEVT */
    int prio = exec_prio_now(t);
    if (prio <= -1) {
        twin_mcu_stop(m, pc, "lockup: BKPT at 0x%08X with the execution priority at %d", pc, prio);
        return;
    }
    twin_mcu_log(m, "BKPT at 0x%08X without a debugger: HardFault (DEBUGEVT)", pc);
    (void)twin_exc_take(t, TWIN_EXC_HARDFAULT, pc);
}
