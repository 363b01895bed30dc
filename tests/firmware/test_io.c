/* test_io.c - the digital I/O (hal/hal_io.h on host-sim's board) and the
 * firmware's debouncing of it (firmware/app/io.h), on host-sim:
 *
 *  - a clean edge counts once the input has held for io_debounce_ms, with
 *    the edge's own time (not the poll's);
 *  - chatter (five raw edges within 3 ms) is one edge, timed at its first
 *    raw edge, its bounces counted; a pulse shorter than the debounce time
 *    is a glitch: counted, no edge, the level unchanged;
 *  - io_debounce_ms 0 and 20 take effect; out of range is refused;
 *  - a full edge queue (the main loop stuck for 100 ms while the input
 *    toggles): the HAL counts the lost edges, the firmware repairs the
 *    level from the HAL's and flags the next edge; a level that changed
 *    with no edge at all is repaired after two polls, flagged;
 *  - the consumer sees every edge in order, leading and trailing, and a
 *    passage's duration exactly;
 *  - the ready output: off before the firmware runs, on while it runs with
 *    no fault, off at a fault (the break) and on again after a clear;
 *    the hopper output stays off; a reset turns both off, keeps the
 *    inputs (the machine) and takes their levels without an edge;
 *  - hal_board_uid: 12 bytes, one per instance, the same after a reset. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/io.h"
#include "firmware/store/config.h"
#include "firmware/app/supervisor.h"
#include "hal/hal_board.h"
#include "hal/hal_time.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/plant/sim.h"

enum { TICKS_PER_MS = 40 };

static struct {
    io_edge e[256];
    unsigned n;
} got;

static void consumer(void *ctx, const io_edge *e)
{
    assert_ptr_equal(ctx, &got);
    if (got.n < 256) {
        got.e[got.n++] = *e;
    }
}

static void boot(uint32_t instance)
{
    sim_options o;
    sim_default_options(&o);
    o.plant.no_part = true; /* the I/O does not need the part */
    o.instance = instance;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fail_msg("sim_init: %s", err);
    }
    memset(&got, 0, sizeof got);
    io_set_consumer(consumer, &got);
}

static void ms(unsigned n)
{
    sim_run((uint64_t)n * TICKS_PER_MS);
}

static void test_clean_edge(void **state)
{
    (void)state;
    boot(0);
    ms(10);
    uint32_t t = hal_time_us() - 300; /* 0.3 ms ago, as a board's edge is timed before the poll */
    sim_io_input(HAL_IO_IN_GATE1, true, t);
    ms(4);
    assert_false(io_level(HAL_IO_IN_GATE1)); /* not held for 5 ms yet */
    assert_int_equal(got.n, 0);
    ms(3);
    assert_true(io_level(HAL_IO_IN_GATE1));
    assert_int_equal(got.n, 1);
    assert_int_equal(got.e[0].input, HAL_IO_IN_GATE1);
    assert_int_equal(got.e[0].level, 1);
    assert_int_equal(got.e[0].t_us, t);
    assert_int_equal(got.e[0].settled_us, t);
    assert_int_equal(got.e[0].bounces, 0);
    assert_int_equal(got.e[0].flags, 0);
    io_stats s;
    io_get_stats(&s);
    assert_int_equal(s.edges, 1);
    assert_int_equal(s.edges_in[HAL_IO_IN_GATE1], 1);
    assert_int_equal(s.levels, 1u << HAL_IO_IN_GATE1);
    assert_int_equal(s.present, HAL_IO_INPUTS_MASK);
    printf("  edge at %u us, confirmed by the poll at %u us\n", (unsigned)t, (unsigned)hal_time_us());
}

static void test_chatter_and_glitch(void **state)
{
    (void)state;
    boot(0);
    ms(10);
    uint32_t t0 = hal_time_us();
    /* five raw edges over 3 ms, ending blocked */
    for (int k = 0; k < 5; k++) {
        sim_io_input(HAL_IO_IN_GATE2, (k & 1) == 0, hal_time_us());
        sim_run(TICKS_PER_MS * 3 / 4);
    }
    uint32_t t_last = hal_time_us() - 750;
    ms(10);
    assert_int_equal(got.n, 1);
    assert_int_equal(got.e[0].t_us, t0);
    assert_true(got.e[0].settled_us >= t_last - 1 && got.e[0].settled_us <= t_last + 25);
    assert_int_equal(got.e[0].bounces, 4);
    assert_true(io_level(HAL_IO_IN_GATE2));
    /* a 2 ms dropout of the beam is no edge */
    sim_io_input(HAL_IO_IN_GATE2, false, hal_time_us());
    ms(2);
    sim_io_input(HAL_IO_IN_GATE2, true, hal_time_us());
    ms(10);
    assert_int_equal(got.n, 1);
    assert_true(io_level(HAL_IO_IN_GATE2));
    io_stats s;
    io_get_stats(&s);
    assert_int_equal(s.glitches, 1);
    assert_int_equal(s.raw_edges, 7);
    printf("  chatter: one edge (4 bounces), a 2 ms dropout a glitch\n");
}

static void test_debounce_param(void **state)
{
    (void)state;
    boot(0);
    assert_int_equal(cfg_get(CFG_IO_DEBOUNCE_MS), 5);
    assert_int_equal(cfg_set(CFG_IO_DEBOUNCE_MS, 101), FW_OUT_OF_RANGE);
    assert_int_equal(cfg_set(CFG_IO_DEBOUNCE_MS, -1), FW_OUT_OF_RANGE);
    assert_int_equal(cfg_set(CFG_IO_DEBOUNCE_MS, 0), FW_OK);
    ms(5);
    sim_io_input(HAL_IO_IN_ENABLE, true, hal_time_us());
    ms(1);
    assert_true(io_level(HAL_IO_IN_ENABLE)); /* at the next 1 ms poll */
    assert_int_equal(cfg_set(CFG_IO_DEBOUNCE_MS, 20), FW_OK);
    sim_io_input(HAL_IO_IN_ENABLE, false, hal_time_us());
    ms(19);
    assert_true(io_level(HAL_IO_IN_ENABLE));
    ms(2);
    assert_false(io_level(HAL_IO_IN_ENABLE));
    assert_int_equal(got.n, 2);
}

static void test_lost_and_repaired(void **state)
{
    (void)state;
    boot(0);
    ms(10);
    /* the main loop stuck while the input chatters: 101 raw edges for a
     * queue of SIM_IO_QUEUE */
    g_hw.main_stuck = true;
    for (int k = 0; k < 101; k++) {
        sim_io_input(HAL_IO_IN_RECIPE0, (k & 1) == 0, hal_time_us());
        sim_run(TICKS_PER_MS);
    }
    g_hw.main_stuck = false;
    assert_int_equal(hal_io_edges_lost(), 101 - SIM_IO_QUEUE);
    ms(20);
    io_stats s;
    io_get_stats(&s);
    /* it ended at 1: the level is right, the loss counted and flagged */
    assert_true(io_level(HAL_IO_IN_RECIPE0));
    assert_true(s.lost >= 101 - SIM_IO_QUEUE);
    assert_true(got.n >= 1);
    assert_true(got.e[got.n - 1].flags & IO_EDGE_LOST);
    printf("  %u edges lost, level repaired (%u edges reported)\n", (unsigned)hal_io_edges_lost(), got.n);
    /* a level that changed with no edge queued at all */
    unsigned n0 = got.n;
    g_hw.io_in |= 1u << HAL_IO_IN_RECIPE1;
    ms(1);
    assert_false(io_level(HAL_IO_IN_RECIPE1));
    ms(10);
    assert_true(io_level(HAL_IO_IN_RECIPE1));
    assert_int_equal(got.n, n0 + 1);
    assert_true(got.e[n0].flags & IO_EDGE_LOST);
    io_get_stats(&s);
    assert_int_equal(s.levels & (1u << HAL_IO_IN_RECIPE1), 1u << HAL_IO_IN_RECIPE1);
}

static void test_passage(void **state)
{
    (void)state;
    boot(0);
    ms(10);
    uint32_t lead = hal_time_us();
    sim_io_input(HAL_IO_IN_GATE1, true, lead);
    ms(137);
    uint32_t trail = hal_time_us() - 11;
    sim_io_input(HAL_IO_IN_GATE1, false, trail);
    ms(10);
    assert_int_equal(got.n, 2);
    assert_int_equal(got.e[0].level, 1);
    assert_int_equal(got.e[1].level, 0);
    assert_int_equal(got.e[1].t_us - got.e[0].t_us, trail - lead);
    printf("  a passage of %u us measured %u us\n", (unsigned)(trail - lead),
           (unsigned)(got.e[1].t_us - got.e[0].t_us));
}

static void test_outputs(void **state)
{
    (void)state;
    boot(0);
    /* before the first 1 ms of the main loop: off */
    assert_int_equal(hal_io_outputs(), 0);
    ms(2);
    assert_int_equal(hal_io_outputs(), 1u << HAL_IO_OUT_READY);
    assert_int_equal(sup_set_drive(500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    ms(20);
    assert_int_equal(hal_io_outputs(), 1u << HAL_IO_OUT_READY);
    sim_set_break(true);
    ms(2);
    sup_status st;
    sup_get_status(&st);
    assert_int_equal(st.state, SUP_FAULT);
    assert_int_equal(hal_io_outputs(), 0);
    sim_set_break(false);
    ms(1);
    assert_int_equal(sup_clear_faults(), FW_OK);
    ms(2);
    assert_int_equal(hal_io_outputs(), 1u << HAL_IO_OUT_READY);
    io_set_outputs(1u << HAL_IO_OUT_HOPPER, 1u << HAL_IO_OUT_HOPPER);
    assert_int_equal(hal_io_outputs(), (1u << HAL_IO_OUT_READY) | (1u << HAL_IO_OUT_HOPPER));
    /* a reset: every output off, the inputs as the machine holds them */
    sim_io_input(HAL_IO_IN_ENABLE, true, hal_time_us());
    ms(10);
    sim_hw_reset(true);
    assert_int_equal(hal_io_outputs(), 0);
    assert_int_equal(hal_io_inputs(), 1u << HAL_IO_IN_ENABLE);
}

static void test_reset_takes_levels(void **state)
{
    (void)state;
    boot(0);
    sim_io_input(HAL_IO_IN_ENABLE, true, hal_time_us());
    sim_io_input(HAL_IO_IN_GATE1, true, hal_time_us());
    /* a reset before the firmware drained them: the new run takes the
     * levels as they are and reports no edge for them */
    sim_hw_reset(true);
    g_hw.tick_hz = 40000;
    io_init();
    io_set_consumer(consumer, &got);
    io_poll();
    assert_true(io_level(HAL_IO_IN_ENABLE));
    assert_true(io_level(HAL_IO_IN_GATE1));
    assert_int_equal(got.n, 0);
}

static void test_uid(void **state)
{
    (void)state;
    uint8_t a[HAL_UID_BYTES], b[HAL_UID_BYTES], c[HAL_UID_BYTES];
    boot(0);
    hal_board_uid(a);
    sim_hw_reset(true);
    hal_board_uid(c);
    assert_memory_equal(a, c, HAL_UID_BYTES);
    boot(1);
    hal_board_uid(b);
    assert_memory_not_equal(a, b, HAL_UID_BYTES);
    assert_memory_equal(a, "HSIM\0\0\0\0\0\0\0\1", HAL_UID_BYTES);
    assert_memory_equal(b, "HSIM\0\0\0\0\0\0\0\2", HAL_UID_BYTES);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clean_edge),
        cmocka_unit_test(test_chatter_and_glitch),
        cmocka_unit_test(test_debounce_param),
        cmocka_unit_test(test_lost_and_repaired),
        cmocka_unit_test(test_passage),
        cmocka_unit_test(test_outputs),
        cmocka_unit_test(test_reset_takes_levels),
        cmocka_unit_test(test_uid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
