/* Diag on the simulated board (firmware/app/protocol.c): every page's
 * layout and reserved bits, each page's contents from what the board
 * reports (reset cause and fault PC, overruns, clock source, CAN counters,
 * uptime and health), unknown pages refused; Enable refused and `degraded`
 * raised when the tick did not start. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "tests/protocol/proto_sim.h"

/* ---- Diag ---- */

static void test_diag_codec(void **state)
{
    (void)state;
    proto_msg m;
    /* DiagRequest: bits 4-7 reserved */
    for (unsigned b = 0; b < 256; b++) {
        hal_can_frame dr = {.id = 0x27, .len = 1, .data = {(uint8_t)b}};
        assert_int_equal(proto_decode(&dr, &m), b < 16 ? FW_OK : FW_BAD_VALUE);
    }
    /* byte layout: the reset page, PC little-endian */
    proto_msg d = {.cmd = PROTO_DIAG, .node = 1};
    d.u.diag.page = PROTO_DIAG_RESET;
    d.u.diag.p.reset.cause = HAL_RESET_HARD_FAULT;
    d.u.diag.p.reset.exception = 5;
    d.u.diag.p.reset.pc = 0x08001234u;
    hal_can_frame f = frame_of(&d);
    const uint8_t want[] = {0, 2, 5, 0x34, 0x12, 0x00, 0x08, 0};
    assert_int_equal(f.id, 0x35);
    assert_int_equal(f.len, 8);
    assert_memory_equal(f.data, want, 8);
    /* timing: overruns u32 at 1, worst ns u16 at 5, clock at 7 */
    d.u.diag.page = PROTO_DIAG_TIMING;
    d.u.diag.p.timing.overruns = 0x01020304u;
    d.u.diag.p.timing.worst_ns = 0x0506;
    d.u.diag.p.timing.clock = HAL_CLOCK_INTERNAL_PLL;
    f = frame_of(&d);
    const uint8_t want_t[] = {1, 4, 3, 2, 1, 6, 5, 1};
    assert_memory_equal(f.data, want_t, 8);
    /* unknown pages and reserved bytes refused */
    for (unsigned page = PROTO_DIAG_PAGES; page < 256; page++) {
        hal_can_frame g = {.id = 0x35, .len = 8, .data = {(uint8_t)page}};
        assert_int_equal(proto_decode(&g, &m), FW_BAD_VALUE);
    }
    const struct {
        uint8_t page, byte, value;
    } reserved[] = {{PROTO_DIAG_RESET, 7, 1},  {PROTO_DIAG_CAN, 6, 1}, {PROTO_DIAG_CAN, 7, 0x80},
                    {PROTO_DIAG_RUN, 5, 0x10}, {PROTO_DIAG_RUN, 6, 1}, {PROTO_DIAG_RUN, 7, 1}};
    for (size_t i = 0; i < sizeof reserved / sizeof reserved[0]; i++) {
        hal_can_frame g = {.id = 0x35, .len = 8, .data = {reserved[i].page}};
        assert_int_equal(proto_decode(&g, &m), FW_OK);
        g.data[reserved[i].byte] = reserved[i].value;
        assert_int_equal(proto_decode(&g, &m), FW_BAD_VALUE);
    }
}

static proto_msg diag_request(unsigned page)
{
    proto_msg m = {.cmd = PROTO_DIAG_REQUEST, .node = NODE};
    m.u.diag_page = (uint8_t)page;
    return m;
}

static proto_diag ask_diag(unsigned page)
{
    proto_msg rq = diag_request(page);
    proto_msg a = exchange(&rq, PROTO_DIAG);
    assert_int_equal(a.u.diag.page, page);
    return a.u.diag;
}

static void test_diag_pages(void **state)
{
    (void)state;
    boot();
    /* a board that crashed last time, on the HSI-fed PLL, overrunning */
    g_hw.reset_cause = HAL_RESET_HARD_FAULT;
    g_hw.fault_pc = 0x0800ABCDu;
    g_hw.fault_exception = 4;
    g_hw.clock_source = HAL_CLOCK_INTERNAL_PLL;
    app_init();
    run_s(0.1);
    proto_diag d = ask_diag(PROTO_DIAG_RESET);
    printf("diag reset: cause %u exception %u pc 0x%08X\n", d.p.reset.cause, d.p.reset.exception,
           (unsigned)d.p.reset.pc);
    assert_int_equal(d.p.reset.cause, HAL_RESET_HARD_FAULT);
    assert_int_equal(d.p.reset.exception, 4);
    assert_int_equal(d.p.reset.pc, 0x0800ABCDu);
    g_hw.tick_overruns = 7;
    d = ask_diag(PROTO_DIAG_TIMING);
    assert_int_equal(d.p.timing.overruns, 7);
    assert_int_equal(d.p.timing.worst_ns, 0); /* host-sim: not measured */
    assert_int_equal(d.p.timing.clock, HAL_CLOCK_INTERNAL_PLL);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    g_hw.can.state = HAL_CAN_ERROR_PASSIVE;
    g_hw.can.tec = 130;
    g_hw.can.rec = 9;
    g_hw.can.bus_off_count = 70000; /* saturates */
    d = ask_diag(PROTO_DIAG_CAN);
    assert_int_equal(d.p.can.state, HAL_CAN_ERROR_PASSIVE);
    assert_int_equal(d.p.can.tec, 130);
    assert_int_equal(d.p.can.rec, 9);
    assert_int_equal(d.p.can.bus_off, 0xFFFF);
    g_hw.can.rx_overflow = 3;
    g_hw.can.tx_overflow = 4;
    g_hw.can.tx_failed = 5;
    g_hw.can.rx_fifo_overruns = 300; /* saturates at 255 */
    d = ask_diag(PROTO_DIAG_QUEUES);
    assert_int_equal(d.p.queues.fifo_overruns, 255);
    assert_int_equal(d.p.queues.rx_overflow, 3);
    assert_int_equal(d.p.queues.tx_overflow, 4);
    assert_int_equal(d.p.queues.tx_failed, 5);
    run_s(2.0);
    d = ask_diag(PROTO_DIAG_RUN);
    printf("diag run: uptime %u s health 0x%02X\n", (unsigned)d.p.run.uptime_s, d.p.run.health);
    assert_int_equal(d.p.run.uptime_s, 2);
    assert_int_equal(d.p.run.health, PROTO_HEALTH_TICK_RUNNING | PROTO_HEALTH_WATCHDOG_OK | PROTO_HEALTH_CAN_STARTED);
    /* pages that do not exist, reserved bits, lengths */
    proto_msg rq = diag_request(PROTO_DIAG_PAGES);
    proto_msg a = exchange(&rq, PROTO_COMMAND_REJECT);
    assert_int_equal(a.u.answer.command, PROTO_DIAG_REQUEST);
    assert_int_equal(a.u.answer.reason, FW_OUT_OF_RANGE);
    hal_can_frame f = {.id = proto_id(NODE, PROTO_DIAG_REQUEST), .len = 1, .data = {0x20}};
    drain();
    inject_frame(&f);
    sim_run(POLL_EVERY);
    proto_msg got[4];
    assert_int_equal(answers(got, 4), 1);
    assert_int_equal(got[0].cmd, PROTO_COMMAND_REJECT);
    assert_int_equal(got[0].u.answer.reason, FW_BAD_VALUE);
    f.len = 2;
    f.data[0] = 0;
    inject_frame(&f);
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 4), 1);
    assert_int_equal(got[0].u.answer.reason, FW_BAD_LENGTH);
}

static void test_degraded_flag_and_health(void **state)
{
    (void)state;
    /* a healthy board: no degraded flag */
    boot();
    run_s(0.1);
    assert_false(status().faults & SUP_FLAG_DEGRADED);
    /* a tick overrun raises it; ClearFaults clears it until the next */
    g_hw.tick_overruns = 1;
    run_s(0.01);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    proto_msg clr = enable(PROTO_RUN_KEEP, 1);
    expect_ack(&clr);
    run_s(0.01);
    assert_false(status().faults & SUP_FLAG_DEGRADED);
    /* a watchdog that did not start: degraded for good, reported in Diag */
    boot();
    g_hw.wd_fail = true;
    app_init();
    run_s(0.1);
    expect_ack(&clr);
    run_s(0.01);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    proto_diag d = ask_diag(PROTO_DIAG_RUN);
    assert_false(d.p.run.health & PROTO_HEALTH_WATCHDOG_OK);
}

static void test_enable_refused_without_tick(void **state)
{
    (void)state;
    boot();
    /* the board's tick did not start: no interrupt will come */
    g_hw.tick_fail = true;
    g_hw.tick_masked = true;
    app_init();
    sim_run(POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_DEGRADED);
    proto_msg sd = set_drive(NODE, 1500, 25000, 0), en = enable(PROTO_RUN_START, 0);
    expect_ack(&sd);
    proto_msg a = exchange(&en, PROTO_COMMAND_REJECT);
    assert_int_equal(a.u.answer.reason, FW_FAULT_ACTIVE);
    assert_false(g_hw.enabled);
    assert_int_equal(status().state, SUP_IDLE);
    proto_diag d = ask_diag(PROTO_DIAG_RUN);
    assert_false(d.p.run.health & PROTO_HEALTH_TICK_RUNNING);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_diag_codec),
        cmocka_unit_test(test_diag_pages),
        cmocka_unit_test(test_degraded_flag_and_health),
        cmocka_unit_test(test_enable_refused_without_tick),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
