/* fault.c - fault handlers, the .noinit fault record, hal_reset_cause()
 * (see fault.h). */
#include "boards/stm32f4/fault.h"

#include <stdbool.h>
#include <stddef.h>

#include "boards/stm32f4/core.h"
#include "boards/stm32f4/early.h"
#include "hal/hal_board.h"
#include "boards/stm32f4/irqn.h"
#include "boards/stm32f4/regs_core.h"
#include "boards/stm32f4/regs_rcc.h"
#include "boards/stm32f4/reset_cause.h"
#include "firmware/base/assert.h"

/* RAM bounds and the top of the stack, from the linker script. */
extern uint32_t __ram_start[];
extern uint32_t __ram_end[];
extern uint32_t __stack_top[];

/* Not touched by the start-up code: survives a reset (not a power cycle). */
__attribute__((section(".noinit"))) static volatile stm32f4_fault_record fault_record;

/* The entry of each handler, in assembly because it must look at the
 * stack before the compiler uses it: the exception frame is on the MSP or
 * the PSP as bit 2 of EXC_RETURN (LR) says; r0 = frame, r1 = exception
 * number; then the MSP is reset to the top of the stack region (the old
 * stack may have overflowed, and there is no return) and the C half runs.
 * Naked functions hold basic asm only, hence the number spelled in the
 * text. */
#define FAULT_ENTRY(name, load_r1)                           \
    STM32F4_EARLY __attribute__((naked)) void name(void)     \
    {                                                        \
        __asm volatile("tst   lr, #4\n\t"                    \
                       "ite   eq\n\t"                        \
                       "mrseq r0, msp\n\t"                   \
                       "mrsne r0, psp\n\t" load_r1 "\n\t"    \
                       "movw  r3, #:lower16:__stack_top\n\t" \
                       "movt  r3, #:upper16:__stack_top\n\t" \
                       "msr   msp, r3\n\t"                   \
                       "b     stm32f4_fault_handler\n\t");   \
    }

FAULT_ENTRY(NMI_Handler, "movs  r1, #2")
FAULT_ENTRY(HardFault_Handler, "movs  r1, #3")
FAULT_ENTRY(MemManage_Handler, "movs  r1, #4")
FAULT_ENTRY(BusFault_Handler, "movs  r1, #5")
FAULT_ENTRY(UsageFault_Handler, "movs  r1, #6")
/* Any exception without a handler of its own (startup.c's Default_Handler
 * branches here): the number is in IPSR. */
FAULT_ENTRY(stm32f4_unexpected_entry, "mrs   r1, ipsr")

/* A frame of 8 words (r0-r3, r12, lr, pc, xpsr) that lies in RAM. */
STM32F4_EARLY
static bool frame_readable(const uint32_t *frame)
{
    uintptr_t f = (uintptr_t)frame;
    return (f & 3u) == 0 && f >= (uintptr_t)__ram_start && f + 8u * sizeof(uint32_t) <= (uintptr_t)__ram_end;
}

/* used: only the assembly above refers to it (link-time optimisation
 * would drop it otherwise). */
STM32F4_EARLY __attribute__((used)) void stm32f4_fault_handler(const uint32_t *frame, uint32_t exception)
{
    /* The bridge first: nothing below may be trusted to finish. */
    stm32f4_board_safe_outputs();
    /* The stack guard off, so the frame of a stack overflow (in the guard)
     * can be read. */
    reg_wr(&STM32F4_MPU->CTRL, 0);
    __asm volatile("dsb\n\tisb" ::: "memory");

    stm32f4_scb_regs *scb = STM32F4_SCB;
    stm32f4_fault_record r;
    r.magic = STM32F4_FAULT_MAGIC;
    r.exception = exception;
    if (frame_readable(frame)) {
        r.lr = frame[5];
        r.pc = frame[6];
        r.xpsr = frame[7];
    } else {
        r.lr = r.pc = r.xpsr = 0;
    }
    r.cfsr = reg_rd(&scb->CFSR);
    r.hfsr = reg_rd(&scb->HFSR);
    if (r.cfsr & SCB_CFSR_BFARVALID) {
        r.fault_address = reg_rd(&scb->BFAR);
    } else if (r.cfsr & SCB_CFSR_MMARVALID) {
        r.fault_address = reg_rd(&scb->MMFAR);
    } else {
        r.fault_address = 0;
    }
    r.check = stm32f4_fault_check(&r);

    fault_record.magic = r.magic;
    fault_record.exception = r.exception;
    fault_record.pc = r.pc;
    fault_record.lr = r.lr;
    fault_record.xpsr = r.xpsr;
    fault_record.cfsr = r.cfsr;
    fault_record.hfsr = r.hfsr;
    fault_record.fault_address = r.fault_address;
    fault_record.check = r.check;

    /* The clock security system's NMI repeats until CSSF is cleared
     * (RM0090 7.2.7); the reset below clears it anyway. */
    stm32f4_reset_now();
}

/* ---- a failed FW_ASSERT (firmware/base/assert.h) ---- */

/* The spin that waits for the watchdog: about 2.4 s of the core clock at
 * 168 MHz (4 cycles an iteration), beyond APP_WATCHDOG_MS (1.5 s). Should
 * no watchdog reset the chip by then (its start failed, or a board that
 * emulates it in an interrupt, which is masked here), a software reset
 * does; the record says the same either way. */
#define ASSERT_WAIT_LOOPS 100000000u

__attribute__((noreturn)) void fw_assert_failed(const char *file, unsigned line)
{
    (void)file; /* 0 in the board images: the call site's address names it */
    uint32_t site = (uint32_t)(uintptr_t)__builtin_return_address(0);
    __asm volatile("cpsid i" ::: "memory");
    stm32f4_board_safe_outputs();
    stm32f4_fault_record r = {0};
    r.magic = STM32F4_FAULT_MAGIC;
    r.exception = STM32F4_EXC_ASSERT;
    r.pc = site;
    r.lr = line;
    r.check = stm32f4_fault_check(&r);
    fault_record.magic = r.magic;
    fault_record.exception = r.exception;
    fault_record.pc = r.pc;
    fault_record.lr = r.lr;
    fault_record.xpsr = r.xpsr;
    fault_record.cfsr = r.cfsr;
    fault_record.hfsr = r.hfsr;
    fault_record.fault_address = r.fault_address;
    fault_record.check = r.check;
    /* nothing kicks the watchdog now (interrupts off, the main loop here) */
    for (volatile uint32_t n = 0; n < ASSERT_WAIT_LOOPS; n++) {
    }
    stm32f4_reset_now();
}

/* ---- the next boot ---- */

static bool captured;
static uint32_t cause = HAL_RESET_POWER_ON;
static uint32_t cause_address;
static bool have_last;
static stm32f4_fault_record last;

void stm32f4_reset_capture(void)
{
    if (captured) {
        return;
    }
    captured = true;
    stm32f4_rcc_regs *rcc = STM32F4_RCC;
    uint32_t csr = reg_rd(&rcc->CSR);
    last.magic = fault_record.magic;
    last.exception = fault_record.exception;
    last.pc = fault_record.pc;
    last.lr = fault_record.lr;
    last.xpsr = fault_record.xpsr;
    last.cfsr = fault_record.cfsr;
    last.hfsr = fault_record.hfsr;
    last.fault_address = fault_record.fault_address;
    last.check = fault_record.check;
    cause = stm32f4_reset_decode(csr, &last, &cause_address);
    have_last = cause == HAL_RESET_HARD_FAULT;

    /* Consume both, so that the next reset reports only itself. */
    fault_record.magic = 0;
    fault_record.check = 0;
    reg_set(&rcc->CSR, RCC_CSR_RMVF);
}

const stm32f4_fault_record *stm32f4_last_fault(void)
{
    stm32f4_reset_capture();
    return have_last ? &last : NULL;
}

uint32_t hal_fault_exception(void)
{
    const stm32f4_fault_record *r = stm32f4_last_fault();
    return r ? r->exception : HAL_FAULT_NONE;
}

uint32_t hal_reset_cause(uint32_t *fault_address)
{
    stm32f4_reset_capture();
    uint32_t c = cause;
    if (fault_address) {
        *fault_address = cause_address;
    }
    /* "Cleared by reading": a second call reports nothing recorded. */
    cause = HAL_RESET_POWER_ON;
    cause_address = 0;
    return c;
}
