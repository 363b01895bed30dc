/* test_track_control.c - the track control (firmware/app/track_control.h)
 * on host-sim, in feeder time:
 *
 *  - the machine: the nominal feeder at 150 V / 250 Hz, a 60 mm track, the
 *    end sensor over the part at the pick position, a consumer taking
 *    20 parts/min for 5 s of every 10: with track_mode 1 no part is lost,
 *    the track is reported full at least 3 times (the firmware's TrackFull
 *    and host-sim's full events), the consumer never starves; the same
 *    run with track_mode 0 loses parts (so the first can fail);
 *  - the timers on the debounced level: full only after track_on_ms
 *    blocked, a gap shorter than the timer (but longer than the debounce)
 *    restarts it, chatter shorter than the debounce does not, free only
 *    after track_off_ms; the drive at zero amplitude while full (state
 *    RUNNING, set point kept), back at the set point when free, at
 *    track_low_permille of it with a low level;
 *  - commands while full: SetDrive sets the point it runs to once free;
 *    Enable(stop) stops it and the release does not restart it; Enable
 *    while full starts it held; SetSpeed keeps its loop through a hold;
 *    track_mode 0 while full releases it; a fault stays a fault;
 *  - a tick arriving in the middle of the gate's commit (the HAL's irq
 *    hook), one that latches a fault there: never overwritten; the holds'
 *    ramps down do not move the tracked resonance;
 *  - a stuck sensor: track-sensor-stuck after track_stuck_ms with the drive
 *    on, held, hopper and ready off; cleared when the sensor frees;
 *  - the hopper on GATE1's timers;
 *  - a power cut while full: the configuration as saved, nothing full at
 *    the restart until the still-blocked sensor has been blocked for
 *    track_on_ms, the drive idle until Enabled.
 *
 * CPU cost: about 5 s (two 25 s machine runs with the track's physics,
 * about 30 s of feeder time in the other cases) on one core. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app.h"
#include "firmware/app/drive_limits.h"
#include "firmware/app/io.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/track_control.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/plant/sim.h"
#include "host-sim/plant/track.h"

enum { TICK_HZ = 40000 };

static void ms(unsigned n)
{
    sim_run((uint64_t)n * TICK_HZ / 1000u);
}

/* the drive's amplitude and its target now, 0.1 V */
static uint32_t applied_dV(void)
{
    sup_status s;
    sup_get_status(&s);
    return s.voltage_dV;
}

static bool full(void)
{
    track_control_status t;
    track_control_get(&t);
    return t.full;
}

static track_control_status tstat(void)
{
    track_control_status t;
    track_control_get(&t);
    return t;
}

static void boot(const track_params *tp)
{
    sim_options o;
    sim_default_options(&o);
    o.track = tp;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fail_msg("sim_init: %s", err);
    }
    ms(20); /* the bus reciprocal settles */
}

static void set(uint32_t index, int32_t v)
{
    assert_int_equal(cfg_set(index, v), FW_OK);
}

static void gate1(bool blocked)
{
    sim_set_input(HAL_IO_IN_GATE1, blocked);
}

/* ---- the machine ---- */

static track_params machine_track(void)
{
    /* the end sensor at 59 mm sees only the part at the pick position
     * (54..60 mm): on one track a held feeder moves no part, so a sensor
     * further back would stay covered by the standing queue behind the
     * taken part (docs/io.md) */
    return (track_params){.length_mm = 60,
                          .pitch_mm = 12,
                          .part_length_mm = 6,
                          .gate_mm = 59,
                          .gate2_mm = -1,
                          .rate_per_min = 20,
                          .on_s = 5,
                          .off_s = 5};
}

/* 25 s of the machine: the consumer's on phases at 0, 10, 20 s */
static void run_machine(int mode, track_figures *f, uint32_t *fw_full)
{
    static track_params tp;
    tp = machine_track();
    boot(&tp);
    set(CFG_TRACK_MODE, mode);
    /* 1 mm from the gate to the end takes 0.15 s at 6.9 mm/s: the part
     * reaches the end within on_ms and the ramp down */
    set(CFG_TRACK_ON_MS, 200);
    set(CFG_TRACK_OFF_MS, 200);
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    uint32_t reports = 0;
    bool was = false;
    for (unsigned t = 0; t < 25000; t += 10) {
        ms(10);
        /* the Heartbeat's TrackFull is this flag (reports.c) */
        bool now = full();
        reports += now && !was;
        was = now;
        if (getenv("TRACK_DEBUG") && t % 250 == 0) {
            printf("t %.2f gate %d lvl %d full %d V %u state %d\n", sim_time(), track_gate_blocked(sim_track(), 0),
                   io_level(HAL_IO_IN_GATE1), now, applied_dV(), tick_state());
        }
    }
    track_get_figures(sim_track(), f);
    *fw_full = reports;
    printf("  track_mode %d, 25 s: delivered %llu, lost %llu, starved %llu (%.2f s), queue max %u, host-sim full "
           "events %llu, firmware full %u times\n",
           mode, (unsigned long long)f->delivered, (unsigned long long)f->lost, (unsigned long long)f->starved,
           f->starved_s, f->queue_max, (unsigned long long)f->full_events, reports);
}

static void test_machine(void **state)
{
    (void)state;
    track_figures on, off;
    uint32_t full_on, full_off;
    run_machine(1, &on, &full_on);
    assert_int_equal(on.lost, 0);
    assert_int_equal(on.starved, 0);
    assert_true(full_on >= 3);
    assert_true(on.full_events >= 3);
    assert_true(on.delivered >= 6); /* two takes per on phase, three phases */
    run_machine(0, &off, &full_off);
    assert_true(off.lost > 0);
    assert_int_equal(full_off, 0);
}

/* ---- the timers, the gate ---- */

static void test_timers_and_gate(void **state)
{
    (void)state;
    boot(NULL);
    set(CFG_TRACK_MODE, 1);
    set(CFG_TRACK_ON_MS, 100);
    set(CFG_TRACK_OFF_MS, 300);
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    ms(300);
    assert_int_equal(applied_dV(), 1500);
    /* blocked 80 ms, a 20 ms gap (longer than the 5 ms debounce), blocked
     * 80 ms: the gap restarts the timer, never full */
    gate1(true);
    ms(80);
    gate1(false);
    ms(20);
    gate1(true);
    ms(80);
    assert_false(full());
    /* chatter: 1 ms drop-outs every 10 ms (shorter than the debounce) do
     * not restart it */
    for (int k = 0; k < 10; k++) {
        gate1(false);
        ms(1);
        gate1(true);
        ms(9);
        if (getenv("TRACK_DEBUG")) {
            io_stats st;
            io_get_stats(&st);
            printf("k %d lvl %d full %d glitches %u edges %u\n", k, io_level(0), full(), st.glitches, st.edges_in[0]);
        }
    }
    assert_true(full());
    assert_int_equal(tstat().full_events, 1);
    /* ramped down at the slew (1000 V/s: 150 ms), held at 0 V, RUNNING */
    ms(200);
    assert_int_equal(applied_dV(), 0);
    assert_int_equal(tick_state(), SUP_RUNNING);
    uint32_t v, f;
    assert_true(sup_setpoint(&v, &f));
    assert_int_equal(v, 1500);
    /* free: 1 ms blips (shorter than the debounce) do not restart the
     * off timer; 300 ms after the sensor cleared it feeds again */
    gate1(false);
    ms(200);
    for (int k = 0; k < 5; k++) {
        gate1(true);
        ms(1);
        gate1(false);
        ms(9);
    }
    assert_true(full());
    ms(60);
    assert_false(full());
    ms(300);
    assert_int_equal(applied_dV(), 1500);
    /* a low level: 400 permille of the set point while full */
    set(CFG_TRACK_LOW_PERMILLE, 400);
    gate1(true);
    ms(400);
    assert_true(full());
    assert_int_equal(applied_dV(), 600);
    /* track_mode 0 while full: released at once */
    set(CFG_TRACK_MODE, 0);
    ms(200);
    assert_false(full());
    assert_int_equal(applied_dV(), 1500);
    /* mode 2: full on GATE2 (high), free on GATE1 (low); between, it stays */
    set(CFG_TRACK_MODE, 2);
    set(CFG_TRACK_LOW_PERMILLE, 0);
    ms(300);
    assert_false(full()); /* GATE1 blocked alone is not full in mode 2 */
    sim_set_input(HAL_IO_IN_GATE2, true);
    ms(150);
    assert_true(full());
    sim_set_input(HAL_IO_IN_GATE2, false);
    ms(500);
    assert_true(full()); /* the low sensor still covered */
    gate1(false);
    ms(350);
    assert_false(full());
}

/* ---- commands while full ---- */

static void test_commands_while_full(void **state)
{
    (void)state;
    boot(NULL);
    set(CFG_TRACK_MODE, 1);
    set(CFG_TRACK_ON_MS, 100);
    set(CFG_TRACK_OFF_MS, 100);
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    /* Enable while full: the drive starts held at 0 V */
    gate1(true);
    ms(150);
    assert_true(full());
    assert_int_equal(sup_enable(true), FW_OK);
    ms(100);
    assert_int_equal(tick_state(), SUP_RUNNING);
    assert_int_equal(applied_dV(), 0);
    /* SetDrive while full: the point it runs to once free */
    assert_int_equal(sup_set_drive(1200, 24000, 0), FW_OK);
    ms(2000);
    assert_int_equal(applied_dV(), 0);
    /* 2 s held at 0 V from the start: no resonance measured meanwhile
     * (tests/scenarios/track-control.scn is the case that read 411 Hz
     * for the 330 Hz plant before the tracking paused while gated) */
    reg_status r0;
    regulator_get(&r0);
    printf("  the resonance the guard protects after 2 s held from Enable: %.2f Hz\n", r0.resonance_cHz / 100.0);
    assert_true(r0.resonance_cHz > 32500 && r0.resonance_cHz < 33500);
    gate1(false);
    ms(400);
    assert_int_equal(applied_dV(), 1200);
    sup_status s;
    sup_get_status(&s);
    assert_int_equal(s.freq_cHz, 24000);
    /* Enable(stop) while full: the release does not restart it */
    gate1(true);
    ms(300);
    assert_true(full());
    assert_int_equal(sup_enable(false), FW_OK);
    ms(100);
    assert_int_equal(tick_state(), SUP_IDLE);
    gate1(false);
    ms(300);
    assert_false(full());
    assert_int_equal(tick_state(), SUP_IDLE);
    /* SetSpeed through a hold: its mode and setpoint kept, its speed back */
    assert_int_equal(regulator_set_speed(500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    ms(2500);
    sim_figures sf;
    sim_figures_over(0.5, &sf);
    double before = sf.est_speed;
    gate1(true);
    ms(1000);
    reg_status r;
    regulator_get(&r);
    assert_int_equal(r.mode, REG_SPEED);
    assert_int_equal(r.setpoint, 500);
    assert_true(applied_dV() < 20); /* at most the last ms of its ramp */
    gate1(false);
    ms(3000);
    sim_figures_over(0.5, &sf);
    regulator_get(&r);
    printf("  SetSpeed 5 mm/s: %.3f mm/s before the hold, %.3f after it (estimated)\n", before * 1e3,
           sf.est_speed * 1e3);
    assert_int_equal(r.mode, REG_SPEED);
    assert_true(fabs(sf.est_speed * 1e3 - 5.0) < 0.25);
    /* a fault while full stays a fault; the release does not clear it */
    gate1(true);
    ms(300);
    sim_set_break(true);
    ms(5);
    sim_set_break(false);
    assert_int_equal(tick_state(), SUP_FAULT);
    gate1(false);
    ms(300);
    assert_int_equal(tick_state(), SUP_FAULT);
}

/* ---- a tick in the middle ---- */

static int hook_calls;
static bool hook_break;

static void tick_hook(void)
{
    hook_calls++;
    sim_run_tick_interrupt();
    if (hook_break) {
        sim_set_break(true); /* the next tick in the hook latches the break */
    }
}

static void test_tick_mid_update(void **state)
{
    (void)state;
    boot(NULL);
    set(CFG_TRACK_MODE, 1);
    set(CFG_TRACK_ON_MS, 50);
    set(CFG_TRACK_OFF_MS, 50);
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    ms(300);
    /* ticks at every masked section's edge of the background, through
     * holds and releases: each ends where the gate says */
    g_hw.irq_hook = tick_hook;
    for (int k = 0; k < 3; k++) {
        gate1(true);
        ms(300);
        assert_true(full());
        assert_int_equal(applied_dV(), 0);
        gate1(false);
        ms(300);
        assert_int_equal(applied_dV(), 1500);
    }
    assert_true(hook_calls > 100);
    /* the holds' ramps down are no resonance measurement (a stop's are
     * not either): the tracked resonance stays the plant's 330 Hz */
    gate1(true);
    ms(3000);
    gate1(false);
    ms(300);
    reg_status r;
    regulator_get(&r);
    printf("  the resonance the guard protects after 4 holds (the last 3 s): %.2f Hz\n", r.resonance_cHz / 100.0);
    assert_true(r.resonance_cHz > 32500 && r.resonance_cHz < 33500);
    /* a tick that latches a fault just before the gate's commit: the
     * commit sees FAULT (tick_regulate refuses) and changes nothing */
    gate1(true);
    ms(49);
    hook_break = true;
    ms(3);
    hook_break = false;
    g_hw.irq_hook = NULL;
    sim_set_break(false);
    assert_true(full());
    assert_int_equal(tick_state(), SUP_FAULT);
    assert_true(tick_outputs_off());
    ms(100);
    assert_int_equal(tick_state(), SUP_FAULT);
}

/* ---- a stuck sensor, the hopper ---- */

static bool out(unsigned bit)
{
    return (hal_io_outputs() >> bit) & 1u;
}

static void test_stuck_and_hopper(void **state)
{
    (void)state;
    boot(NULL);
    set(CFG_TRACK_MODE, 1);
    set(CFG_TRACK_ON_MS, 100);
    set(CFG_TRACK_OFF_MS, 100);
    set(CFG_HOPPER_ON_MS, 200);
    set(CFG_HOPPER_OFF_MS, 300);
    set(CFG_TRACK_STUCK_MS, 1000);
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    /* the hopper only while the drive is on */
    ms(300);
    assert_false(out(HAL_IO_OUT_HOPPER));
    assert_int_equal(sup_enable(true), FW_OK);
    ms(5); /* GATE1 free since the start, far beyond hopper_on_ms */
    assert_true(out(HAL_IO_OUT_HOPPER));
    assert_true(out(HAL_IO_OUT_READY));
    /* blocked: the hopper off after 300 ms, full after 100 */
    gate1(true);
    ms(250);
    assert_true(full());
    assert_true(out(HAL_IO_OUT_HOPPER));
    ms(100);
    assert_false(out(HAL_IO_OUT_HOPPER));
    /* stuck after 1 s blocked with the drive on */
    ms(600);
    assert_false(tstat().stuck);
    ms(100);
    assert_true(tstat().stuck);
    assert_true(full());
    assert_false(out(HAL_IO_OUT_READY));
    assert_false(out(HAL_IO_OUT_HOPPER));
    assert_int_equal(tstat().stuck_events, 1);
    /* a stuck sensor with the drive off is not judged further; freed, it
     * all clears */
    gate1(false);
    ms(20);
    assert_false(tstat().stuck);
    assert_true(out(HAL_IO_OUT_READY));
    ms(100);
    assert_false(full());
    assert_false(out(HAL_IO_OUT_HOPPER)); /* 120 ms free: not yet hopper_on_ms */
    ms(100);
    assert_true(out(HAL_IO_OUT_HOPPER));
    /* with the drive off the blocked time does not count */
    assert_int_equal(sup_enable(false), FW_OK);
    ms(200);
    gate1(true);
    ms(1500);
    assert_false(tstat().stuck);
    assert_false(out(HAL_IO_OUT_HOPPER));
    /* 0: never judged */
    set(CFG_TRACK_STUCK_MS, 0);
    assert_int_equal(sup_enable(true), FW_OK);
    ms(1500);
    assert_false(tstat().stuck);
    assert_true(out(HAL_IO_OUT_READY));
    /* out of range refused, nothing changed */
    assert_int_not_equal(cfg_set(CFG_TRACK_LOW_PERMILLE, 901), FW_OK);
    assert_int_not_equal(cfg_set(CFG_TRACK_STUCK_MS, -1), FW_OK);
    assert_int_equal(cfg_get(CFG_TRACK_LOW_PERMILLE), 0);
}

/* ---- a power cut ---- */

static void test_power_cut(void **state)
{
    (void)state;
    boot(NULL);
    set(CFG_TRACK_MODE, 1);
    set(CFG_TRACK_ON_MS, 400);
    set(CFG_TRACK_OFF_MS, 100);
    set(CFG_TRACK_LOW_PERMILLE, 250);
    set(CFG_TRACK_STUCK_MS, 5000);
    set(CFG_HOPPER_ON_MS, 700);
    assert_int_equal(cfg_save(), FW_OK);
    int32_t saved[CFG_COUNT];
    for (int i = 0; i < CFG_COUNT; i++) {
        saved[i] = cfg_get((uint32_t)i);
    }
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    gate1(true);
    ms(600);
    assert_true(full());
    /* the power goes; the machine's sensor stays blocked */
    sim_hw_reset(true);
    g_hw.tick_hz = TICK_HZ;
    g_hw.adc.vbus = (uint16_t)(300000000u / g_hw.scales.vbus_uV_per_count);
    app_init();
    for (int i = 0; i < CFG_COUNT; i++) {
        assert_int_equal(cfg_get((uint32_t)i), saved[i]);
    }
    assert_false(full());
    assert_true(io_level(HAL_IO_IN_GATE1));
    ms(300);
    assert_false(full());
    ms(150);
    assert_true(full());
    assert_int_equal(tick_state(), SUP_IDLE);
    uint32_t v, f;
    assert_false(sup_setpoint(&v, &f)); /* no set point after a reset */
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    ms(200);
    assert_int_equal(applied_dV(), 375); /* 250 permille of 150 V */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_machine),
        cmocka_unit_test(test_timers_and_gate),
        cmocka_unit_test(test_commands_while_full),
        cmocka_unit_test(test_tick_mid_update),
        cmocka_unit_test(test_stuck_and_hopper),
        cmocka_unit_test(test_power_cut),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
