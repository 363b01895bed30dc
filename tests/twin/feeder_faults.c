/* feeder_faults.c - the faults only a twin can give: the tick stopped and the watchdog starved (IWDG resets), bus-off and its recovery, a crystal that never starts and a PLL that never locks, the crystal failing while the drive runs. */
#include "tests/twin/twin_feeder.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

const struct CMUnitTest twin_feeder_faults[] = {
    cmocka_unit_test(test_watchdog),
    cmocka_unit_test(test_bus_off),
    cmocka_unit_test(test_clock_fallbacks),
    cmocka_unit_test(test_crystal_failure),
};
const size_t twin_feeder_faults_count = sizeof twin_feeder_faults / sizeof twin_feeder_faults[0];
