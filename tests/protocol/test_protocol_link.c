/* The CAN protocol's timing on the simulated board (firmware/app/protocol.c):
 *   - the command timeout (fires at the configured tick, keep-alives,
 *     disabled by 0, not armed without a CAN command, rejected commands do
 *     not keep alive, and a bus-off outlasting it);
 *   - bus-off: flagged, nothing stale queued, a Heartbeat when back;
 *   - Heartbeat and Status periods counted in ticks, and changed at run time;
 *   - at most PROTO_RX_PER_POLL frames per poll.
 * The simulation runs the firmware as host-sim does (app_poll every 8
 * ticks, tests/protocol/proto_sim.h), so frame times are known to the tick. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "tests/protocol/proto_sim.h"

/* ---- command timeout ---- */

/* Runs until the state leaves RUNNING/RAMPING; returns the tick. */
static uint64_t run_until_stopping(double max_s)
{
    uint64_t end = sim_ticks() + (uint64_t)(max_s * TICK_HZ);
    while (sim_ticks() < end) {
        sim_run(POLL_EVERY);
        sup_state s = status().state;
        if (s != SUP_RUNNING && s != SUP_RAMPING) {
            return sim_ticks();
        }
    }
    return 0;
}

static void test_command_timeout(void **state)
{
    (void)state;
    boot_running();
    /* keep-alive: HeartbeatRequest without replies, every 0.5 s, 3 s long */
    for (int i = 0; i < 6; i++) {
        proto_msg ka = hb_request(0, 0);
        inject(&ka);
        run_s(0.5);
        assert_int_equal(status().state, SUP_RUNNING);
    }
    /* rejected commands keep nothing alive */
    proto_msg last = hb_request(0, 0);
    inject(&last);
    sim_run(POLL_EVERY);
    uint64_t t_last = sim_ticks(); /* handled at this poll */
    for (int i = 0; i < 3; i++) {
        sim_run(8000);
        proto_msg bad = set_drive(NODE, 9999, 25000, 0);
        inject(&bad);
    }
    uint64_t t_stop = run_until_stopping(2);
    assert_true(t_stop > 0);
    /* at the first poll at least 1 s (40000 ticks) after the last keep-alive */
    assert_in_range(t_stop - t_last, 40000, 40000 + POLL_EVERY);
    assert_int_equal(status().state, SUP_STOPPING);
    assert_true(status().faults & SUP_FLAG_CMD_TIMEOUT);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.timeouts, 1);
    run_s(0.5);
    assert_int_equal(status().state, SUP_IDLE);
    /* reported in the Heartbeat, cleared by ClearFaults */
    proto_msg req = hb_request(1, 0);
    proto_msg hb = exchange(&req, PROTO_HEARTBEAT);
    assert_true(hb.u.heartbeat.faults & SUP_FLAG_CMD_TIMEOUT);
    proto_msg cl = enable(PROTO_RUN_KEEP, 1);
    expect_ack(&cl);
    assert_int_equal(status().faults & SUP_FLAG_CMD_TIMEOUT, 0);
    /* idle for long: nothing to time out, and a new start gets a full second */
    run_s(3);
    protocol_get_stats(&st);
    assert_int_equal(st.timeouts, 1);
    proto_msg en = enable(PROTO_RUN_START, 0);
    expect_ack(&en);
    uint64_t t_en = sim_ticks();
    t_stop = run_until_stopping(2);
    assert_in_range(t_stop - t_en, 40000 - POLL_EVERY, 40000 + POLL_EVERY);
}

static void test_command_timeout_configurable(void **state)
{
    (void)state;
    boot_running();
    /* 0 disables it */
    proto_msg off = param_msg(PROTO_SET_PARAM, CFG_CMD_TIMEOUT_MS, 0);
    exchange(&off, PROTO_PARAM_VALUE);
    run_s(3);
    assert_int_equal(status().state, SUP_RUNNING);
    /* writing it starts the interval afresh: 200 ms from the write */
    proto_msg on = param_msg(PROTO_SET_PARAM, CFG_CMD_TIMEOUT_MS, 200);
    exchange(&on, PROTO_PARAM_VALUE);
    uint64_t t_set = sim_ticks();
    uint64_t t_stop = run_until_stopping(1);
    assert_in_range(t_stop - t_set, 8000 - POLL_EVERY, 8000 + POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_CMD_TIMEOUT);
}

/* The supervisor commanded directly (host-sim's stand-alone runs): no CAN
 * command ever came, so the timeout does not watch. */
static void test_command_timeout_not_armed_without_can(void **state)
{
    (void)state;
    boot();
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(3);
    assert_int_equal(status().state, SUP_RUNNING);
    assert_int_equal(status().faults & SUP_FLAG_CMD_TIMEOUT, 0);
}

/* On a board the tick runs on while protocol_poll works, so a keep-alive
 * handled in a poll is stamped with a later tick than the poll's start
 * (host-sim runs the poll between ticks, so it never shows by itself).
 * Modelled: the keep-alive handled at tick T + 5, the timeout checked with
 * the poll's T. */
static void test_keep_alive_stamped_after_the_poll_began(void **state)
{
    (void)state;
    boot_running();
    run_s(0.5);
    proto_msg ka = hb_request(0, 0);
    hal_can_frame f = frame_of(&ka);
    uint32_t t = control()->ticks;
    control()->ticks = t + 5;
    protocol_handle(&f);
    control()->ticks = t;
    protocol_poll();
    assert_int_equal(status().state, SUP_RUNNING);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.timeouts, 0);
    /* and the interval still counts from the keep-alive */
    uint64_t t0 = sim_ticks();
    uint64_t t_stop = run_until_stopping(2);
    assert_in_range(t_stop - t0, 40000 + 5 - POLL_EVERY, 40000 + 5 + POLL_EVERY);
}

/* ---- bus-off ---- */

static void test_bus_off_reported_and_recovered(void **state)
{
    (void)state;
    boot_running();
    assert_int_equal(status().faults & SUP_FLAG_CAN_BUS_OFF, 0);
    g_hw.can.state = HAL_CAN_BUS_OFF;
    g_hw.can.bus_off_count++;
    sim_run(POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_CAN_BUS_OFF);
    /* off the bus: no periodic frame is queued (it would go out stale) */
    drain();
    run_s(0.5);
    proto_msg got[64];
    assert_int_equal(collect(got, 64), 0);
    assert_int_equal(status().state, SUP_RUNNING); /* the drive runs on */
    /* back: a Heartbeat at the next poll, with the flag */
    g_hw.can.state = HAL_CAN_ERROR_ACTIVE;
    proto_msg ka = hb_request(0, 0); /* the host keeps the drive alive */
    inject(&ka);
    sim_run(POLL_EVERY);
    int n = collect(got, 64);
    assert_true(n >= 1);
    assert_int_equal(got[0].cmd, PROTO_HEARTBEAT);
    assert_true(got[0].u.heartbeat.faults & SUP_FLAG_CAN_BUS_OFF);
    /* periods resume */
    run_s(0.2);
    n = collect(got, 64);
    /* a StatusExt goes with every Status */
    int ext = 0, stat = 0;
    for (int i = 0; i < n && i < 64; i++) {
        ext += got[i].cmd == PROTO_STATUS_EXT;
        stat += got[i].cmd == PROTO_STATUS;
    }
    assert_int_equal(ext, stat);
    assert_in_range(n - ext, 10, 14);
    /* a bus-off that came and went between two polls still counts */
    proto_msg cl = enable(PROTO_RUN_KEEP, 1);
    expect_ack(&cl);
    assert_int_equal(status().faults & SUP_FLAG_CAN_BUS_OFF, 0);
    g_hw.can.bus_off_count++;
    sim_run(POLL_EVERY);
    assert_true(status().faults & SUP_FLAG_CAN_BUS_OFF);
    n = collect(got, 64);
    assert_true(n >= 1);
    assert_int_equal(got[0].cmd, PROTO_HEARTBEAT);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.bus_off_events, 2);
    /* a bus-off longer than the command timeout: no command can come, so
     * the drive ramps down */
    assert_int_equal(status().state, SUP_RUNNING);
    g_hw.can.state = HAL_CAN_BUS_OFF;
    g_hw.can.bus_off_count++;
    assert_true(run_until_stopping(1.5) > 0);
    assert_true(status().faults & SUP_FLAG_CMD_TIMEOUT);
}

/* ---- periods ---- */

typedef struct {
    uint64_t t[256];
    int n;
} stamps;

/* Runs for s seconds; records the tick of each Heartbeat and Status. */
static void record(double s, stamps *hb, stamps *st, uint8_t *first_counter)
{
    hb->n = st->n = 0;
    uint64_t end = sim_ticks() + (uint64_t)(s * TICK_HZ);
    while (sim_ticks() < end) {
        sim_run(POLL_EVERY);
        proto_msg m[8];
        int n = collect(m, 8);
        for (int i = 0; i < n; i++) {
            stamps *p = m[i].cmd == PROTO_HEARTBEAT ? hb : m[i].cmd == PROTO_STATUS ? st : NULL;
            if (!p) { /* an answer */
                continue;
            }
            if (p == hb && first_counter) {
                assert_int_equal(m[i].u.heartbeat.counter, (uint8_t)(*first_counter + hb->n));
            }
            if (p->n < 256) {
                p->t[p->n++] = sim_ticks();
            }
        }
    }
}

/* Intervals from the from-th stamp on are all exactly ticks. */
static void assert_period(const stamps *s, int from, uint64_t ticks, int min_count)
{
    assert_true(s->n >= min_count);
    for (int i = from + 1; i < s->n; i++) {
        assert_int_equal(s->t[i] - s->t[i - 1], ticks);
    }
}

static void test_periods_in_ticks(void **state)
{
    (void)state;
    boot();
    stamps hb, st;
    uint8_t c0 = 0;
    record(1.0, &hb, &st, &c0);
    /* the first of each at the first poll, then every 100 ms and 20 ms
     * counted from start-up (tick 0), so the second comes 8 ticks sooner */
    assert_int_equal(hb.t[0], POLL_EVERY);
    assert_int_equal(st.t[0], POLL_EVERY);
    assert_int_equal(hb.t[1], 4000);
    assert_int_equal(st.t[1], 800);
    assert_period(&hb, 1, 4000, 10);
    assert_period(&st, 1, 800, 50);
    assert_int_equal(hb.n, 11); /* ticks 8, 4000, ..., 40000 */
    assert_int_equal(st.n, 51);
    /* new periods: from the last send */
    proto_msg p = param_msg(PROTO_SET_PARAM, CFG_STATUS_MS, 50);
    exchange(&p, PROTO_PARAM_VALUE);
    p = param_msg(PROTO_SET_PARAM, CFG_HEARTBEAT_MS, 250);
    exchange(&p, PROTO_PARAM_VALUE);
    sim_run(12000); /* past the next sends */
    drain();
    record(2.0, &hb, &st, NULL);
    assert_period(&hb, 0, 10000, 8);
    assert_period(&st, 0, 2000, 40);
    /* Status off, then on again: at once */
    p = param_msg(PROTO_SET_PARAM, CFG_STATUS_MS, 0);
    exchange(&p, PROTO_PARAM_VALUE);
    record(1.0, &hb, &st, NULL);
    assert_int_equal(st.n, 0);
    assert_int_equal(hb.n, 4);
    p = param_msg(PROTO_SET_PARAM, CFG_STATUS_MS, 10);
    drain();
    inject(&p);
    uint64_t t0 = sim_ticks();
    record(0.5, &hb, &st, NULL);
    assert_int_equal(st.t[0], t0 + POLL_EVERY);
    assert_period(&st, 0, 400, 49);
}

/* ---- bounded work per poll ---- */

static void test_at_most_eight_frames_per_poll(void **state)
{
    (void)state;
    boot();
    sim_run(POLL_EVERY); /* past the first periodic sends */
    drain();
    for (int i = 0; i < 20; i++) {
        proto_msg g = param_msg(PROTO_GET_PARAM, (unsigned)(i % CFG_COUNT), 0);
        inject(&g);
    }
    proto_msg got[32];
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 32), PROTO_RX_PER_POLL);
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 32), PROTO_RX_PER_POLL);
    sim_run(POLL_EVERY);
    assert_int_equal(answers(got, 32), 4);
    protocol_stats st;
    protocol_get_stats(&st);
    assert_int_equal(st.rx_frames, 20);
    assert_int_equal(st.accepted, 20);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_command_timeout),
        cmocka_unit_test(test_command_timeout_configurable),
        cmocka_unit_test(test_command_timeout_not_armed_without_can),
        cmocka_unit_test(test_keep_alive_stamped_after_the_poll_began),
        cmocka_unit_test(test_bus_off_reported_and_recovered),
        cmocka_unit_test(test_periods_in_ticks),
        cmocka_unit_test(test_at_most_eight_frames_per_poll),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
