/* test_watchdog.c - the tick-alive watchdog (firmware/app.c, control.c)
 * on host-sim:
 *   - the tick interrupt stops while the main loop runs on: the main loop
 *     stops kicking, the watchdog expires within APP_WATCHDOG_MS and the
 *     outputs go off with the reset;
 *   - the main loop sticks while the tick runs: the tick turns the outputs
 *     off within APP_MAIN_LOOP_MAX_MS, and the watchdog expires after;
 *   - a main loop that comes back after the bound still gets the reset
 *     (no kicks once the tick gave up on it), and no Enable meanwhile;
 *   - a main loop blocked for less than the bound (a flash erase) trips
 *     nothing (checked before the stall that does).
 * Each test prints the times it asserts on. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "firmware/app.h"
#include "firmware/tick/control.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

enum { TICK_HZ = 40000, TICKS_PER_MS = TICK_HZ / 1000 };

static void boot_running(void)
{
    sim_options o;
    sim_default_options(&o);
    o.tick_hz = TICK_HZ;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fail_msg("sim_init: %s", err);
    }
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(TICKS_PER_MS * 300);
    sup_status s;
    sup_get_status(&s);
    assert_int_equal(s.state, SUP_RUNNING);
    assert_true(g_hw.enabled);
    assert_false(g_hw.wd_expired);
}

/* Runs 1 ms at a time, up to cap_ms, until *flag is true; the ms it took
 * (cap_ms + 1 if never). */
static unsigned ms_until(const bool *flag, bool want, unsigned cap_ms)
{
    for (unsigned ms = 0; ms <= cap_ms; ms++) {
        if (*flag == want) {
            return ms;
        }
        sim_run(TICKS_PER_MS);
    }
    return cap_ms + 1;
}

static void test_tick_stopped_watchdog_expires(void **unused)
{
    (void)unused;
    boot_running();
    g_hw.tick_masked = true; /* the tick interrupt stops; the main loop runs on */
    unsigned t = ms_until(&g_hw.wd_expired, true, 3000);
    printf("  tick stopped: watchdog expired after %u ms (timeout %u ms), outputs %s\n", t, (unsigned)APP_WATCHDOG_MS,
           g_hw.enabled ? "on" : "off");
    assert_true(t <= APP_WATCHDOG_MS + 1);
    assert_true(t >= APP_WATCHDOG_MS - 1);
    assert_false(g_hw.enabled);
}

static void test_main_loop_stuck_tick_cuts_outputs(void **unused)
{
    (void)unused;
    boot_running();
    /* first a main loop blocked for less than the bound (a flash erase and
     * more): nothing trips */
    g_hw.main_stuck = true;
    sim_run(TICKS_PER_MS * 600);
    g_hw.main_stuck = false;
    sim_run(TICKS_PER_MS * 100);
    assert_true(g_hw.enabled);
    g_hw.main_stuck = true; /* now for good: app_poll no longer runs; the tick does */
    unsigned off = ms_until(&g_hw.enabled, false, 3000);
    sup_status s;
    sup_get_status(&s);
    printf("  main loop stuck: outputs off after %u ms (bound %u ms), watchdog expired: %s\n", off,
           (unsigned)APP_MAIN_LOOP_MAX_MS, g_hw.wd_expired ? "yes" : "no");
    /* the tick checks every fourth tick: the bound plus 0.1 ms */
    assert_true(off <= APP_MAIN_LOOP_MAX_MS + 1);
    assert_true(off >= APP_MAIN_LOOP_MAX_MS - 2);
    assert_false(g_hw.wd_expired);
    assert_false(control()->outputs_on);
    unsigned wd = off + ms_until(&g_hw.wd_expired, true, 3000);
    printf("  main loop stuck: watchdog expired after %u ms\n", wd);
    assert_true(wd <= APP_WATCHDOG_MS + 1);
    assert_false(g_hw.enabled);
}

static void test_main_loop_back_late_still_resets(void **unused)
{
    (void)unused;
    boot_running();
    g_hw.main_stuck = true;
    sim_run(TICKS_PER_MS * (APP_MAIN_LOOP_MAX_MS + 50));
    assert_false(g_hw.enabled);
    g_hw.main_stuck = false; /* the main loop comes back */
    sim_run(TICKS_PER_MS * 10);
    assert_false(app_outputs_allowed());
    /* nothing turns the outputs on again before the reset */
    assert_int_equal(sup_enable(false), FW_OK);
    sim_run(TICKS_PER_MS * 10);
    unsigned t = ms_until(&g_hw.wd_expired, true, 3000);
    printf("  main loop back after %u ms: watchdog expired %u ms later\n", (unsigned)APP_MAIN_LOOP_MAX_MS + 50, t + 20);
    assert_true(g_hw.wd_expired);
    assert_false(g_hw.enabled);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tick_stopped_watchdog_expires),
        cmocka_unit_test(test_main_loop_stuck_tick_cuts_outputs),
        cmocka_unit_test(test_main_loop_back_late_still_resets),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
