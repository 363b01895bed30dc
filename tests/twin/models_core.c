/* models_core.c - the core's peripherals (ARMv7-M B3): reset values,
 * AIRCR, the NVIC's priorities, SysTick, the DWT cycle counter. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void test_core_reset_values(void **state)
{
    (void)state;
    assert_int_equal(rd(0xE000ED00u), 0x410FC241u); /* CPUID: Cortex-M4 r0p1 */
    assert_int_equal(rd(0xE000ED14u), 0x00000200u); /* CCR: STKALIGN */
    assert_int_equal(rd(0xE000ED08u), 0);           /* VTOR */
    assert_int_equal(rd(0xE000ED0Cu), 0xFA050000u); /* AIRCR */
    assert_int_equal(rd(0xE000ED24u), 0);           /* SHCSR */
    assert_int_equal(rd(0xE000E010u), 0);           /* SysTick */
    assert_int_equal(rd(0xE000E01Cu), 0x00005208u); /* CALIB: 21000 */
    assert_int_equal(rd(0xE0001000u), 0x40000000u); /* DWT_CTRL: NUMCOMP 4 */
    assert_int_equal(rd(0xE000ED90u), 0x00000800u); /* MPU_TYPE: 8 regions */
    assert_int_equal(rd(0xE0042000u), 0x10076413u); /* DBGMCU_IDCODE: STM32F405, revision 1 */
    assert_int_equal(rd(0xE000E004u), 2u);          /* ICTR: 96 interrupts implemented */
}

static void test_core_aircr(void **state)
{
    (void)state;
    wr(0xE000ED0Cu, 4u); /* no key: ignored */
    run_us(1);
    assert_false(M.reset_pending);
    wr(0xE000ED0Cu, 0x05FA0000u | (3u << 8));
    assert_int_equal(rd(0xE000ED0Cu), 0xFA050300u); /* PRIGROUP */
    wr(0xE000ED0Cu, 0x05FA0004u);
    run_us(1);
    assert_true(M.reset_pending);
    assert_int_equal(M.reset_kind, TWIN_RESET_SOFTWARE);
}

static void test_core_nvic_priorities(void **state)
{
    (void)state;
    wr(0xE000E100u, 1u << 18);                     /* ISER0: ADC */
    twin_mcu_write(&M, 0xE000E400u + 18, 1, 0x10); /* IPR: priority 1 */
    twin_mcu_write(&M, 0xE000E400u + 19, 1, 0x4F); /* low bits not implemented */
    assert_int_equal(twin_mcu_read(&M, 0xE000E400u + 19, 1), 0x40u);
    wr(0xE000E100u, 1u << 19);
    twin_mcu_irq(&M, 19, true);
    twin_mcu_irq(&M, 18, true);
    int prio;
    assert_int_equal(twin_core_best_pending(&M, &prio), 16 + 18);
    assert_int_equal(prio, 0x10);
    assert_int_equal(twin_core_exec_prio(&M, 0, 0, 0), 256);
    assert_int_equal(twin_core_exec_prio(&M, 0, 0x10, 0), 0x10); /* BASEPRI masks priority 1 and below */
    assert_int_equal(twin_core_exec_prio(&M, 1, 0, 0), 0);       /* PRIMASK */
    assert_int_equal(rd(0xE000E200u) & (3u << 18), 3u << 18);    /* ISPR */
    assert_true(rd(0xE000ED04u) & (1u << 22));                   /* ISRPENDING */
    assert_int_equal((rd(0xE000ED04u) >> 12) & 0x3Fu, 34u);      /* VECTPENDING */
    /* taken, then the line stays high: it pends again at the return */
    twin_core_activate(&M, 34);
    assert_int_equal(twin_core_exec_prio(&M, 0, 0, 0), 0x10);
    assert_int_equal(rd(0xE000ED04u) & 0x1FFu, 34u); /* VECTACTIVE */
    assert_true(twin_core_deactivate(&M, 34));
    assert_true(M.core.pending[34]);
    twin_mcu_irq(&M, 18, false);
    wr(0xE000E280u, 1u << 18); /* ICPR */
    assert_false(M.core.pending[34]);
    /* PRIGROUP 5: bits 7:6 preempt, 5:4 are subpriority */
    wr(0xE000ED0Cu, 0x05FA0000u | (5u << 8));
    twin_mcu_write(&M, 0xE000E400u + 19, 1, 0x50);
    twin_core_activate(&M, 16 + 19);
    assert_int_equal(twin_core_exec_prio(&M, 0, 0, 0), 0x40); /* group priority */
}

static void test_core_systick(void **state)
{
    (void)state;
    clocks_168();
    wr(0xE000E014u, 999);
    wr(0xE000E018u, 0);
    wr(0xE000E010u, 7u); /* HCLK, TICKINT, ENABLE */
    run_us(999.0 / 168.0);
    assert_false(rd(0xE000E010u) & (1u << 16));
    run_us(2.0 / 168.0 + 0.01);
    assert_true(M.core.pending[TWIN_EXC_SYSTICK]);
    assert_true(rd(0xE000E010u) & (1u << 16)); /* COUNTFLAG, cleared by the read */
    assert_false(rd(0xE000E010u) & (1u << 16));
    uint32_t v = rd(0xE000E018u);
    assert_true(v <= 999);
}

static void test_core_dwt(void **state)
{
    (void)state;
    M.cycles = 1000;
    wr(0xE0001000u, 1u); /* CYCCNTENA without TRCENA: no count */
    M.cycles += 500;
    assert_int_equal(rd(0xE0001004u), 0);
    wr(0xE000EDFCu, 1u << 24);
    M.cycles += 500;
    assert_int_equal(rd(0xE0001004u), 500u);
    wr(0xE0001004u, 100);
    M.cycles += 7;
    assert_int_equal(rd(0xE0001004u), 107u);
}

const struct CMUnitTest twin_models_core[] = {
    T(test_core_reset_values), T(test_core_aircr), T(test_core_nvic_priorities), T(test_core_systick), T(test_core_dwt),
};
const size_t twin_models_core_count = sizeof twin_models_core / sizeof twin_models_core[0];
