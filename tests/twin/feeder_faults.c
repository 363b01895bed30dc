/* feeder_faults.c - the faults only a twin can give: the tick stopped and
 * the watchdog starved (IWDG resets), bus-off and its recovery, a crystal
 * that never starts and a PLL that never locks, the crystal failing while
 * the drive runs; the CPU's faults (a broken instruction, a bus error, a
 * fetch from an execute-never region) through each fault entry of the
 * application and of the bootloader. */
#include "tests/twin/twin_feeder.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <unicorn/unicorn.h>

/* ---- the watchdog ---- */

static void test_watchdog(void **state)
{
    (void)state;
    th *h = boot();
    twin_mcu *m = h->m;
    twin_rcc_set_lsi(m, 47000); /* the fastest LSI: the firmware's 1.5 s exactly */
    /* the tick stops: TIM1's trigger no longer reaches the ADC */
    uint32_t timeout_us = twin_iwdg_timeout_us(m);
    m->faults.adc_trigger_stuck = true;
    twin_time t0 = twin_now(h->t);
    while (m->resets[TWIN_RESET_IWDG] == 0 && twin_now(h->t) - t0 < 5u * 1000u * TWIN_TU_PER_MS) {
        assert_true(th_run(h, 0.05));
    }
    double after = (double)(twin_now(h->t) - t0) / (double)TWIN_TU_HZ;
    printf("  tick stopped: IWDG reset after %.2f s (the application's timeout %.3f s at the LSI's %u Hz)\n", after,
           timeout_us * 1e-6, m->clk.lsi);
    assert_int_equal(m->resets[TWIN_RESET_IWDG], 1u);
    m->faults.adc_trigger_stuck = false;
    assert_true(app_started(h, 1.0));
    proto_diag d;
    assert_true(th_diag(h, PROTO_DIAG_RESET, &d));
    assert_int_equal(d.p.reset.cause, HAL_RESET_WATCHDOG);
    assert_true(heartbeat_faults(h) & SUP_FLAG_RESET_FAULT);
    /* starved: the kicks never arrive */
    m->faults.iwdg_starved = true;
    t0 = twin_now(h->t);
    while (m->resets[TWIN_RESET_IWDG] == 1 && twin_now(h->t) - t0 < 5u * 1000u * TWIN_TU_PER_MS) {
        assert_true(th_run(h, 0.05));
    }
    assert_int_equal(m->resets[TWIN_RESET_IWDG], 2u);
    m->faults.iwdg_starved = false;
    done(h);
}

/* ---- bus-off ---- */

static void test_bus_off(void **state)
{
    (void)state;
    th *h = boot();
    twin_mcu *m = h->m;
    m->faults.can_tx_errors = true;
    assert_true(th_run(h, 0.2)); /* two Heartbeats' worth of attempts */
    assert_true(m->can.bus_off_events >= 1);
    m->faults.can_tx_errors = false;
    th_drain(h);
    proto_msg hb;
    assert_true(th_wait(h, PROTO_HEARTBEAT, 0.5, &hb));
    assert_true(hb.u.heartbeat.faults & SUP_FLAG_CAN_BUS_OFF);
    proto_diag d;
    assert_true(th_diag(h, PROTO_DIAG_CAN, &d));
    printf("  bus-off: %u events, recovered %u times; Diag: state %u, TEC %u, bus-off %u\n", m->can.bus_off_events,
           m->can.recoveries, d.p.can.state, d.p.can.tec, d.p.can.bus_off);
    assert_true(d.p.can.bus_off >= 1);
    assert_int_equal(d.p.can.state, HAL_CAN_ERROR_ACTIVE);
    assert_true(m->can.recoveries >= 1);
    done(h);
}

/* ---- the clock ---- */

static void test_clock_fallbacks(void **state)
{
    (void)state;
    th *h = th_new(HEX, NULL);
    assert_non_null(h);
    h->m->faults.hse_dead = true;
    /* each of the bootloader and the application spends its 50 ms poll
     * budget (about 0.7 s of 14-cycle iterations at 16 MHz) before the
     * fallback: the application answers about 2 s after power-on (the
     * board's README); its first Heartbeat waited for, not run past */
    assert_true(app_started(h, 2.5));
    printf("  crystal dead: the application's first Heartbeat %.3f s after power-on\n", th_seconds(h));
    assert_int_equal(h->m->clk.hclk, 168000000u);
    assert_int_equal(h->m->rcc.pllcfgr & (1u << 22), 0u); /* the PLL on the HSI */
    assert_true(heartbeat_faults(h) & SUP_FLAG_DEGRADED);
    proto_diag d;
    assert_true(th_diag(h, PROTO_DIAG_TIMING, &d));
    assert_int_equal(d.p.timing.clock, HAL_CLOCK_INTERNAL_PLL);
    done(h);

    /* the PLL never locks: 16 MHz on the HSI, a 40 kHz period of 400
     * cycles, too few for the tick (about 800): no tick, degraded, no drive;
     * the board still answers and the watchdog is still fed */
    h = th_new(HEX, NULL);
    assert_non_null(h);
    h->m->faults.pll_dead = true;
    assert_true(th_run(h, 4.0));
    printf("  PLL dead: HCLK %u Hz, %u IWDG resets in 4 s\n", h->m->clk.hclk, h->m->resets[TWIN_RESET_IWDG]);
    assert_int_equal(h->m->clk.hclk, 16000000u);
    assert_int_equal(h->m->resets[TWIN_RESET_IWDG], 0u);
    int32_t f = heartbeat_faults(h);
    assert_true(f >= 0 && (f & SUP_FLAG_DEGRADED));
    assert_true(th_diag(h, PROTO_DIAG_TIMING, &d));
    assert_int_equal(d.p.timing.clock, HAL_CLOCK_INTERNAL);
    assert_true(th_diag(h, PROTO_DIAG_RUN, &d));
    assert_false(d.p.run.health & PROTO_HEALTH_TICK_RUNNING);
    assert_true(d.p.run.health & PROTO_HEALTH_WATCHDOG_OK);
    set_drive(h, 1500, 25000);
    assert_int_equal(enable(h, 1, false), FW_FAULT_ACTIVE);
    assert_int_equal(h->m->tim1.bdtr & (1u << 15), 0u);
    done(h);
}

/* ---- the crystal fails while the drive runs ---- */

static void test_crystal_failure(void **state)
{
    (void)state;
    th *h = boot();
    twin_mcu *m = h->m;
    assert_int_equal(set_param(h, CFG_CMD_TIMEOUT_MS, 0), 0);
    set_drive(h, 1500, 25000);
    assert_int_equal(enable(h, 1, false), 0);
    assert_true(th_run(h, 0.3));
    assert_true(m->rcc.cr & (1u << 19)); /* CSSON: the application set it */
    twin_rcc_hse_fail(m);
    /* the clock security system breaks the bridges at once, in hardware */
    assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
    assert_int_equal(m->tim8.bdtr & (1u << 15), 0u);
    unsigned sw = m->resets[TWIN_RESET_SOFTWARE];
    assert_true(th_run(h, 0.01));
    /* the NMI handler recorded it and reset the chip */
    assert_int_equal(m->resets[TWIN_RESET_SOFTWARE], sw + 1);
    /* the crystal stays dead: the bootloader's and the application's
     * polls again, then the application on the HSI's PLL */
    twin_time t_reset = twin_now(h->t);
    assert_true(app_started(h, 2.5));
    printf("  the application's first Heartbeat %.3f s after the reset\n",
           (double)(twin_now(h->t) - t_reset) / (double)TWIN_TU_HZ);
    proto_diag d;
    assert_true(th_diag(h, PROTO_DIAG_RESET, &d));
    printf("  crystal failure: reset cause %u, exception %u, PC 0x%08X\n", d.p.reset.cause, d.p.reset.exception,
           d.p.reset.pc);
    assert_int_equal(d.p.reset.cause, HAL_RESET_HARD_FAULT);
    assert_int_equal(d.p.reset.exception, 2); /* NMI */
    assert_true(th_diag(h, PROTO_DIAG_TIMING, &d));
    assert_int_equal(d.p.timing.clock, HAL_CLOCK_INTERNAL_PLL);
    int32_t f = heartbeat_faults(h);
    assert_true(f >= 0 && (f & SUP_FLAG_DEGRADED) && (f & SUP_FLAG_RESET_FAULT));
    done(h);
}

/* ---- the CPU's faults: the fault entries of the shipped image ---- */

/* The main loop's instruction (Thread mode, interrupts not masked: the
 * tick goes on), after running the board on until it is there; in slot A,
 * or in the bootloader's sector. */
static bool in_main_loop(th *h)
{
    return (twin_reg(h->t, UC_ARM_REG_IPSR) & 0x1FFu) == 0 && twin_reg(h->t, UC_ARM_REG_PRIMASK) == 0 &&
           twin_reg(h->t, UC_ARM_REG_BASEPRI) == 0;
}

static uint32_t main_loop_at(th *h, bool in_boot)
{
    for (int i = 0; i < 10000 && !in_main_loop(h); i++) {
        assert_true(th_run(h, 0.000005));
    }
    assert_true(in_main_loop(h));
    uint32_t at = twin_reg(h->t, UC_ARM_REG_PC) & ~1u;
    if (in_boot) {
        assert_true(at >= 0x08000000u && at < 0x08004000u); /* the bootloader's sector */
    } else {
        assert_true(at >= 0x08020000u && at < 0x08040000u); /* slot A */
    }
    return at;
}

/* A broken program at the main loop's present instruction (its bytes
 * patched, past the flash interface): the CPU's fault, the board's entry
 * for it (fault.c: MOE off, the record, the reset), then the bytes put
 * back, the board up again and the record decoded in Diag. */
typedef struct {
    const char *what;
    uint8_t code[8];
    uint32_t len;
    bool chip_faults; /* twin_set_chip_faults: the fault as the chip takes it */
    unsigned exception;
    int32_t pc_off; /* the recorded PC from the patch's address; INT32_MIN: pc_abs */
    uint32_t pc_abs;
} cpu_fault;

/* The board held in the bootloader (BootCommand Stay), for its own copy
 * of the fault entries. */
static void stay_in_bootloader(th *h)
{
    proto_msg stay = {.cmd = PROTO_BOOT_COMMAND, .u.action = 2};
    assert_int_equal(th_command(h, &stay, 0.5), 0);
    assert_true(th_run(h, 0.1));
    assert_true(twin_reg(h->t, UC_ARM_REG_PC) < 0x08004000u); /* sector 0 */
}

static void cpu_fault_case(const cpu_fault *c, bool in_boot)
{
    th *h = boot();
    twin_mcu *m = h->m;
    if (in_boot) {
        stay_in_bootloader(h);
    }
    twin_set_chip_faults(h->t, c->chip_faults);
    uint32_t at = main_loop_at(h, in_boot);
    uint8_t was[8];
    memcpy(was, m->flash + (at - TWIN_FLASH_BASE), c->len);
    assert_int_equal(twin_patch_code(h->t, at, c->code, c->len), 0);
    unsigned sw = m->resets[TWIN_RESET_SOFTWARE];
    uint64_t exceptions = twin_get_stats(h->t)->exceptions;
    for (int i = 0; i < 100 && m->resets[TWIN_RESET_SOFTWARE] == sw; i++) {
        assert_true(th_run(h, 0.0005));
    }
    assert_int_equal(m->resets[TWIN_RESET_SOFTWARE], sw + 1); /* the handler's SYSRESETREQ */
    assert_true(twin_get_stats(h->t)->exceptions > exceptions);
    assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
    assert_int_equal(twin_patch_code(h->t, at, was, c->len), 0);
    twin_set_chip_faults(h->t, false);
    if (in_boot) {
        /* the bootloader's record is its own (in its RAM, read by no one
         * over the bus): the board speaks again, from its bootloader */
        th_drain(h);
        assert_true(heartbeat_from(h, 1, 1, 0.1));
        printf("  in the bootloader, %s at 0x%08X: its fault entry, the reset, its Heartbeat again\n", c->what, at);
        done(h);
        return;
    }
    assert_true(app_started(h, 1.0));
    proto_diag d;
    assert_true(th_diag(h, PROTO_DIAG_RESET, &d));
    uint32_t want_pc = c->pc_off == INT32_MIN ? c->pc_abs : at + (uint32_t)c->pc_off;
    printf("  %s at 0x%08X: exception %u, PC 0x%08X recorded; the board up again\n", c->what, at, d.p.reset.exception,
           d.p.reset.pc);
    assert_int_equal(d.p.reset.cause, HAL_RESET_HARD_FAULT);
    assert_int_equal(d.p.reset.exception, c->exception);
    assert_int_equal(d.p.reset.pc, want_pc);
    assert_true(heartbeat_faults(h) & SUP_FLAG_RESET_FAULT);
    done(h);
}

static void test_cpu_faults(void **state)
{
    (void)state;
    static const cpu_fault cases[] = {
        /* UDF #0: UsageFault (UNDEFINSTR), enabled by startup.c */
        {"an undefined instruction", {0x00, 0xDE}, 2, false, 6, 0, 0},
        /* BKPT #0 with no debugger: HardFault (DEBUGEVT) */
        {"a BKPT without a debugger", {0x00, 0xBE}, 2, true, 3, 0, 0},
        /* SVC #0: no handler of the firmware's, Default_Handler and
         * stm32f4_unexpected_entry; the PC stacked is the next one */
        {"an SVC", {0x00, 0xDF}, 2, false, 11, 2, 0},
        /* movs r0, #0xC0; lsls r0, r0, #24; ldr r0, [r0]: a load from
         * 0xC0000000, reserved (RM0090 Table 1): a precise BusFault */
        {"a load from a reserved address", {0xC0, 0x20, 0x00, 0x06, 0x00, 0x68}, 6, true, 5, 4, 0},
        /* movs r0, #0x40; lsls r0, r0, #24; adds r0, #1; bx r0: a fetch
         * from the peripherals, execute-never: MemManage (IACCVIOL) */
        {"a branch into the peripheral space",
         {0x40, 0x20, 0x00, 0x06, 0x01, 0x30, 0x00, 0x47},
         8,
         true,
         4,
         INT32_MIN,
         0x40000000u},
    };
    for (int boot_copy = 0; boot_copy < 2; boot_copy++) {
        for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
            cpu_fault_case(&cases[i], boot_copy != 0);
        }
    }
    /* the crystal failing while the bootloader stays: its NMI entry and
     * fault handler (the outputs off, the record, the reset); the crystal
     * back after it */
    th *h = boot();
    twin_mcu *m = h->m;
    stay_in_bootloader(h);
    assert_true(m->rcc.cr & (1u << 19)); /* CSSON: the bootloader's clock set-up too */
    unsigned sw = m->resets[TWIN_RESET_SOFTWARE];
    twin_rcc_hse_fail(m);
    /* a transient: the crystal runs again once the NMI is taken */
    for (int i = 0; i < 1000 && (twin_reg(h->t, UC_ARM_REG_IPSR) & 0x1FFu) != TWIN_EXC_NMI; i++) {
        assert_true(th_run(h, 0.000001));
    }
    assert_int_equal(twin_reg(h->t, UC_ARM_REG_IPSR) & 0x1FFu, TWIN_EXC_NMI);
    m->faults.hse_dead = false;
    for (int i = 0; i < 100 && m->resets[TWIN_RESET_SOFTWARE] == sw; i++) {
        assert_true(th_run(h, 0.0005));
    }
    assert_int_equal(m->resets[TWIN_RESET_SOFTWARE], sw + 1);
    assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
    th_drain(h);
    assert_true(heartbeat_from(h, 1, 1, 0.1));
    printf("  in the bootloader, the crystal's failure: its NMI entry, the reset, its Heartbeat again\n");
    done(h);
}

/* Runs until the IWDG has reset the board (within s). */
static void until_iwdg_reset(th *h, double s)
{
    unsigned n = h->m->resets[TWIN_RESET_IWDG];
    twin_time end = twin_now(h->t) + (twin_time)(s * (double)TWIN_TU_HZ);
    while (h->m->resets[TWIN_RESET_IWDG] == n && twin_now(h->t) < end) {
        assert_true(th_run(h, 0.0005));
    }
    assert_int_equal(h->m->resets[TWIN_RESET_IWDG], n + 1);
}

/* ---- the main loop hangs while the drive runs ---- */

static void test_main_loop_hang(void **state)
{
    (void)state;
    th *h = boot();
    twin_mcu *m = h->m;
    twin_rcc_set_lsi(m, 47000); /* the fastest LSI: the watchdog's 1.5 s exactly */
    assert_int_equal(set_param(h, CFG_CMD_TIMEOUT_MS, 0), 0);
    set_drive(h, 1500, 25000);
    assert_int_equal(enable(h, 1, false), 0);
    assert_true(th_run(h, 0.2));
    assert_true(m->tim1.bdtr & (1u << 15));
    /* b . at the main loop's instruction: it spins there for good, the
     * tick goes on */
    uint32_t at = main_loop_at(h, false);
    static const uint8_t spin[2] = {0xFE, 0xE7};
    uint8_t was[2];
    memcpy(was, m->flash + (at - TWIN_FLASH_BASE), 2);
    assert_int_equal(twin_patch_code(h->t, at, spin, 2), 0);
    twin_time t0 = twin_now(h->t);
    while ((m->tim1.bdtr & (1u << 15)) && twin_now(h->t) - t0 < 2u * 1000u * TWIN_TU_PER_MS) {
        assert_true(th_run(h, 0.002));
    }
    double off_s = (double)(twin_now(h->t) - t0) / (double)TWIN_TU_HZ;
    /* the tick's bound (APP_MAIN_LOOP_MAX_MS, 750 ms) cuts the outputs,
     * both bridges at once, before the watchdog (1.5 s) resets */
    assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
    assert_int_equal(m->tim8.bdtr & (1u << 15), 0u);
    assert_int_equal(m->resets[TWIN_RESET_IWDG], 0u);
    until_iwdg_reset(h, 1.5);
    double reset_s = (double)(twin_now(h->t) - t0) / (double)TWIN_TU_HZ;
    assert_int_equal(twin_patch_code(h->t, at, was, 2), 0);
    printf("  the main loop stuck at 0x%08X: the outputs off after %.3f s (the tick's 0.750 s bound), the IWDG reset "
           "after %.3f s\n",
           at, off_s, reset_s);
    assert_true(off_s >= 0.75 && off_s < 0.80);
    assert_true(app_started(h, 1.0));
    proto_diag d;
    assert_true(th_diag(h, PROTO_DIAG_RESET, &d));
    assert_int_equal(d.p.reset.cause, HAL_RESET_WATCHDOG);
    done(h);
}

/* ---- a failed FW_ASSERT on the board ---- */

/* A call of the board's fw_assert_failed at the main loop's instruction
 * (a broken precondition: no input reaches it): the outputs off, the
 * record, the wait for the watchdog's reset; the record in Diag after. */
/* BL target at `at` (T1, ARMv7-M A7.7.18), into out[4]. */
static void encode_bl(uint32_t at, uint32_t target, uint8_t out[4])
{
    int32_t off = (int32_t)(target - (at + 4u));
    uint32_t imm = (uint32_t)off >> 1;
    uint32_t sgn = off < 0 ? 1u : 0u, i1 = (imm >> 22) & 1u, i2 = (imm >> 21) & 1u;
    uint32_t j1 = (~(i1 ^ sgn)) & 1u, j2 = (~(i2 ^ sgn)) & 1u;
    uint16_t hw1 = (uint16_t)(0xF000u | (sgn << 10) | ((imm >> 11) & 0x3FFu));
    uint16_t hw2 = (uint16_t)(0xD000u | (j1 << 13) | (j2 << 11) | (imm & 0x7FFu));
    out[0] = (uint8_t)hw1;
    out[1] = (uint8_t)(hw1 >> 8);
    out[2] = (uint8_t)hw2;
    out[3] = (uint8_t)(hw2 >> 8);
}

static void test_assert_failed(void **state)
{
    (void)state;
    static const char *const elf[2] = {"build/stm32f405-feeder/feeder.elf", "build/stm32f405-feeder/boot.elf"};
    /* The bootloader's FW_ASSERT is a UDF trap (FW_ASSERT_TRAP: no call per
     * site in its sector), so it has no fw_assert_failed: its path is the
     * undefined instruction's, which test_cpu_faults runs in the bootloader. */
    assert_int_equal(elf_function(elf[1], "fw_assert_failed"), 0u);
    for (int in_boot = 0; in_boot < 1; in_boot++) {
        uint32_t fn = elf_function(elf[in_boot], "fw_assert_failed");
        assert_true(fn != 0);
        th *h = boot();
        twin_mcu *m = h->m;
        twin_rcc_set_lsi(m, 47000);
        if (in_boot) {
            stay_in_bootloader(h);
        }
        assert_true(th_run(h, 0.1)); /* a kick on the fastest LSI's count */
        uint32_t at = main_loop_at(h, in_boot != 0);
        uint8_t bl[4], was[4];
        encode_bl(at, fn, bl);
        memcpy(was, m->flash + (at - TWIN_FLASH_BASE), 4);
        assert_int_equal(twin_patch_code(h->t, at, bl, 4), 0);
        assert_true(th_run(h, 0.001));
        assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
        unsigned resets = m->resets[TWIN_RESET_IWDG] + m->resets[TWIN_RESET_SOFTWARE];
        twin_time t0 = twin_now(h->t);
        /* the application's watchdog (1.5 s) or the bootloader's (5 s), or
         * the record's own wait's end, a software reset */
        while (m->resets[TWIN_RESET_IWDG] + m->resets[TWIN_RESET_SOFTWARE] == resets &&
               twin_now(h->t) - t0 < 6u * 1000u * TWIN_TU_PER_MS) {
            assert_true(th_run(h, 0.0005));
        }
        double after = (double)(twin_now(h->t) - t0) / (double)TWIN_TU_HZ;
        assert_int_equal(m->resets[TWIN_RESET_IWDG] + m->resets[TWIN_RESET_SOFTWARE], resets + 1);
        assert_int_equal(twin_patch_code(h->t, at, was, 4), 0);
        if (in_boot) {
            th_drain(h);
            assert_true(heartbeat_from(h, 1, 1, 0.1));
            printf("  in the bootloader, fw_assert_failed (0x%08X) called at 0x%08X: the outputs off, the record, "
                   "the %s reset after %.3f s, its Heartbeat again\n",
                   fn, at, m->resets[TWIN_RESET_IWDG] ? "watchdog's" : "software", after);
            done(h);
            continue;
        }
        assert_int_equal(m->resets[TWIN_RESET_IWDG], 1u);
        assert_true(app_started(h, 1.0));
        proto_diag d;
        assert_true(th_diag(h, PROTO_DIAG_RESET, &d));
        printf("  fw_assert_failed (0x%08X) called at 0x%08X: the watchdog's reset after %.3f s; reset cause %u, "
               "exception %u, site 0x%08X\n",
               fn, at, after, d.p.reset.cause, d.p.reset.exception, d.p.reset.pc);
        assert_int_equal(d.p.reset.cause, HAL_RESET_HARD_FAULT);
        assert_int_equal(d.p.reset.exception, 1); /* STM32F4_EXC_ASSERT */
        assert_int_equal(d.p.reset.pc & ~1u, at + 4u);
        done(h);
    }
}

const struct CMUnitTest twin_feeder_faults[] = {
    cmocka_unit_test(test_watchdog),        cmocka_unit_test(test_bus_off),    cmocka_unit_test(test_clock_fallbacks),
    cmocka_unit_test(test_crystal_failure), cmocka_unit_test(test_cpu_faults), cmocka_unit_test(test_main_loop_hang),
    cmocka_unit_test(test_assert_failed),
};
const size_t twin_feeder_faults_count = sizeof twin_feeder_faults / sizeof twin_feeder_faults[0];
