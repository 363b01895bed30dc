/* test_safety.c - the safety core (limits, faults, the motion limit) on host-sim, which has the
 * reference board's ADC scales (boards/stm32f405-feeder/board_analog.h):
 *
 *  - trip windows inside the ADC's range: a bus or current reading at the
 *    rail trips in the tick that samples it; limits beyond the range are
 *    refused (out-of-range); the defaults are the board's;
 *  - the bus reciprocal: from every start in 0..400 V to every bus in
 *    200..400 V never negative, within 1 % in at most 8 updates, never
 *    "settled" while more than 1 % off; no Enable accepted before;
 *  - 10 000 random interleavings of a tick into each command's path (the
 *    tick run inside the critical-section primitives) never leave the
 *    outputs on with a fault latched;
 *  - the SetDrive keep-alive does not stretch a ramp;
 *  - the sensor's learnt state resets with sensor_mode and clear-faults;
 *  - the motion limit on a plant 30 % heavier than the model.
 *
 * Each test prints the figures it asserts on. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "boards/stm32f405-feeder/board_analog.h"
#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/store/config_store.h"
#include "firmware/tick/control.h"
#include "firmware/tick/drive.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

#define NOMINAL "model/params/chao2007.ini"
#define HEAVIER "tests/params/plant-heavier-30pct.ini"

static void boot_opts(const char *plant_params, int sensor, double sensor_gain)
{
    sim_options o;
    sim_default_options(&o);
    o.params = NOMINAL;
    o.plant_params = plant_params;
    o.sensor = sensor;
    o.plant.noise_lsb = 1;
    if (sensor_gain > 0) {
        o.plant.sensor_gain = sensor_gain;
    }
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void boot(void)
{
    boot_opts(NULL, 0, 0);
}

static uint64_t ticks_of(double seconds)
{
    return (uint64_t)llround(seconds * control()->c->tick_hz);
}

static void start(double volts, double hz, double ramp_ms)
{
    assert_int_equal(sup_set_drive((uint32_t)lround(volts * 10), (uint32_t)lround(hz * 100), (uint32_t)lround(ramp_ms)),
                     FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
}

static sup_status status(void)
{
    sup_status st;
    sup_get_status(&st);
    return st;
}

/* ---- 1. trip windows from the board's ADC ---------------------------------- */

static void test_board_scales_and_defaults(void **unused)
{
    (void)unused;
    boot();
    const hal_adc_scale *sc = &g_hw.scales;
    assert_int_equal(sc->vbus_uV_per_count, FEEDER_VBUS_uV_PER_COUNT);
    assert_int_equal(sc->current_uA_per_count, FEEDER_CURRENT_uA_PER_COUNT);
    assert_int_equal(sc->current_zero_count, FEEDER_CURRENT_ZERO_COUNT);
    assert_int_equal(sc->vbus_uV_per_count, 81372);
    assert_int_equal(sc->current_uA_per_count, 806);
    assert_int_equal(cfg_get(CFG_IMAX_MA), FEEDER_IMAX_DEFAULT_mA);
    assert_int_equal(cfg_get(CFG_VBUS_MIN_DV), FEEDER_VBUS_MIN_DEFAULT_dV);
    assert_int_equal(cfg_get(CFG_VBUS_MAX_DV), FEEDER_VBUS_MAX_DEFAULT_dV);
    /* the defaults lie strictly inside the ADC's range */
    assert_true((uint64_t)cfg_get(CFG_VBUS_MAX_DV) * 100000u / sc->vbus_uV_per_count < 4095u);
    assert_true((uint64_t)cfg_get(CFG_IMAX_MA) * 1000u / sc->current_uA_per_count < 2047u);
    printf("  host-sim has the board's scales: %u uV/count bus (%.1f V full scale), %u uA/count current "
           "(+-%.3f A); defaults imax %d mA, bus %d..%d dV\n",
           sc->vbus_uV_per_count, sc->vbus_uV_per_count * 4095e-6, sc->current_uA_per_count,
           sc->current_uA_per_count * 2047e-6, cfg_get(CFG_IMAX_MA), cfg_get(CFG_VBUS_MIN_DV),
           cfg_get(CFG_VBUS_MAX_DV));
}

static void test_limits_beyond_adc_refused(void **unused)
{
    (void)unused;
    boot();
    static const struct {
        cfg_index i;
        int32_t v;
        fw_status want;
        const char *why;
    } cases[] = {
        {CFG_IMAX_MA, 2000, FW_OUT_OF_RANGE, "2 A: beyond the +-1.65 A the ADC measures"},
        {CFG_IMAX_MA, 1650, FW_OUT_OF_RANGE, "1.65 A: the rail itself"},
        {CFG_IMAX_MA, 1649, FW_OK, "1.649 A: one count inside"},
        {CFG_VBUS_MAX_DV, 3400, FW_OUT_OF_RANGE, "340 V: beyond the 333 V full scale"},
        {CFG_VBUS_MAX_DV, 3333, FW_OUT_OF_RANGE, "333.3 V: the rail"},
        {CFG_VBUS_MAX_DV, 3332, FW_OK, "333.2 V: one count inside"},
        {CFG_VBUS_MIN_DV, 0, FW_OUT_OF_RANGE, "0 V: a reading of 0 would not be under-voltage"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        int32_t before = cfg_get(cases[k].i);
        fw_status r = cfg_set(cases[k].i, cases[k].v);
        printf("  %-16s %5d: %-13s (%s)\n", cfg_describe(cases[k].i)->name, cases[k].v,
               r == FW_OK ? "accepted" : "out-of-range", cases[k].why);
        assert_int_equal(r, cases[k].want);
        if (r != FW_OK) {
            assert_int_equal(cfg_get(cases[k].i), before);
        } else {
            assert_int_equal(cfg_set(cases[k].i, before), FW_OK);
        }
    }
}

/* A stored configuration written for other scales (imax 2 A, bus up to
 * 340 V): loaded with the board's limits for those, the rest kept, and
 * flagged config-reset. */
static void test_stored_limits_beyond_adc(void **unused)
{
    (void)unused;
    boot();
    uint32_t words[1 + CFG_COUNT];
    words[0] = 1; /* the layout version (config.c) */
    for (int i = 0; i < CFG_COUNT; i++) {
        words[1 + i] = (uint32_t)cfg_get((cfg_index)i);
    }
    words[1 + CFG_NODE_ID] = 5;
    words[1 + CFG_IMAX_MA] = 2000;
    words[1 + CFG_VBUS_MAX_DV] = 3400;
    assert_int_equal(cfg_store_save(words, 1 + CFG_COUNT), 0);
    uint16_t vbus = g_hw.adc.vbus;
    sim_hw_reset(true); /* power cycle, flash kept */
    g_hw.adc.vbus = vbus;
    app_init();
    sup_status st = status();
    printf("  stored imax 2000 mA, vbus_max 3400 dV: loaded as %d mA, %d dV (node id %d kept), config-reset %s\n",
           cfg_get(CFG_IMAX_MA), cfg_get(CFG_VBUS_MAX_DV), cfg_get(CFG_NODE_ID),
           st.faults & SUP_FLAG_CONFIG_RESET ? "flagged" : "not flagged");
    assert_int_equal(cfg_get(CFG_IMAX_MA), FEEDER_IMAX_DEFAULT_mA);
    assert_int_equal(cfg_get(CFG_VBUS_MAX_DV), FEEDER_VBUS_MAX_DEFAULT_dV);
    assert_int_equal(cfg_get(CFG_NODE_ID), 5);
    assert_true(st.faults & SUP_FLAG_CONFIG_RESET);
}

typedef struct {
    const char *name;
    double sag, amps;
    uint16_t want_adc; /* the rail the channel must sit at */
    int channel;       /* 0 bus, 1 current */
    uint16_t bit;
} rail_case;

/* A reading at the rail trips in the tick that samples it, and holds the
 * fault for 8000 ticks: 360 V (bus rail 4095), no bus (0), +-3 A (current
 * rails 4095 and 0). */
static void test_rail_trips_within_the_tick(void **unused)
{
    (void)unused;
    static const rail_case cases[] = {
        {"bus 360 V (rail 4095)", -0.2, 0, 4095, 0, SUP_FAULT_BUS_HIGH},
        {"bus 0 V (rail 0)", 1.0, 0, 0, 0, SUP_FAULT_BUS_LOW},
        {"current +3 A (rail 4095)", 0, 3.0, 4095, 1, SUP_FAULT_OVERCURRENT},
        {"current -3 A (rail 0)", 0, -3.0, 0, 1, SUP_FAULT_OVERCURRENT},
        {"bus 324 V (in range)", -0.08, 0, 0, 0, SUP_FAULT_BUS_HIGH},
        {"current 1.6 A (in range)", 0, 1.6, 0, 1, SUP_FAULT_OVERCURRENT},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const rail_case *c = &cases[k];
        boot();
        start(150, 250, 0);
        sim_run(ticks_of(0.2));
        assert_int_equal(status().state, SUP_RUNNING);
        sim_set_bus_sag(c->sag);
        sim_set_overcurrent(c->amps);
        sim_run(1);
        uint16_t adc = c->channel ? g_hw.adc.current : g_hw.adc.vbus;
        if (c->want_adc || c->sag == 1.0 || c->amps < 0) {
            assert_int_equal(adc, c->want_adc);
        }
        sup_status st = status();
        assert_int_equal(st.state, SUP_FAULT);
        assert_true(st.faults & c->bit);
        assert_false(g_hw.enabled);
        sim_run(8000);
        assert_int_equal(status().state, SUP_FAULT);
        assert_false(g_hw.enabled);
        printf("  %-26s reads %4u counts: FAULT in the tick that sampled it, held over 8000 ticks\n", c->name, adc);
    }
}

/* ---- 3. the bus reciprocal ------------------------------------------------- */

static double recip_error(const drive_state *d, uint16_t counts)
{
    double mv = (double)((counts * d->vbus_k) >> 10);
    if (mv < 1000) {
        mv = 1000;
    }
    return d->vbus_recip * mv / 34359738368.0 - 1; /* 2^35 */
}

/* Every start 0..400 V (1 V steps, as far as the ADC reads) to every bus
 * 200..400 V: the reciprocal never negative, within 1 % after at most 8
 * updates; "settled" (which admits Enable and the duties) never while it
 * is more than 1 % off. On the board's scale (333 V full scale) and on a
 * 100 mV/count one (409.5 V) for the whole 0..400 V. */
static void test_reciprocal_from_any_start(void **unused)
{
    (void)unused;
    static const uint32_t scales[] = {FEEDER_VBUS_uV_PER_COUNT, 100000};
    for (size_t si = 0; si < 2; si++) {
        uint32_t sc = scales[si];
        int worst_n = 0, cases = 0;
        double worst_settled_err = 0;
        int32_t min_r = INT32_MAX;
        for (int v0 = 0; v0 <= 400; v0++) {
            uint32_t c0 = (uint32_t)lround(v0 * 1e6 / sc);
            if (c0 > 4095) {
                continue;
            }
            for (int v1 = 200; v1 <= 400; v1++) {
                uint32_t c1 = (uint32_t)lround(v1 * 1e6 / sc);
                if (c1 > 4095) {
                    continue;
                }
                drive_state d;
                drive_init(&d, sc, (uint16_t)lround(300 * 1e6 / sc));
                for (int n = 0; n < 40; n++) { /* settle at the start */
                    drive_bus_tick(&d, (uint16_t)c0);
                }
                int n_in = -1;
                for (int n = 1; n <= 40; n++) {
                    drive_bus_tick(&d, (uint16_t)c1);
                    double e = recip_error(&d, (uint16_t)c1);
                    min_r = d.vbus_recip < min_r ? d.vbus_recip : min_r;
                    if (d.vbus_recip <= 0 || d.vbus_recip_out < 0) {
                        fail_msg("%d V -> %d V: reciprocal %d after %d updates", v0, v1, d.vbus_recip, n);
                    }
                    if (d.bus_settled) {
                        worst_settled_err = fmax(worst_settled_err, fabs(e));
                        if (fabs(e) >= 0.01) {
                            fail_msg("%d V -> %d V: settled at %.3f %% off", v0, v1, 100 * e);
                        }
                    }
                    if (n_in < 0 && fabs(e) < 0.01) {
                        n_in = n;
                    }
                }
                if (n_in < 0 || n_in > 8) {
                    fail_msg("%d V -> %d V: not within 1 %% in 8 updates (%d)", v0, v1, n_in);
                }
                assert_true(d.bus_settled);
                worst_n = n_in > worst_n ? n_in : worst_n;
                cases++;
            }
        }
        printf("  %u uV/count: %d start/bus pairs; within 1 %% after at most %d updates; smallest reciprocal %d "
               "(never <= 0); worst error while settled %.3f %%\n",
               sc, cases, worst_n, min_r, 100 * worst_settled_err);
    }
}

/* The bus returns from 0 to 300 V: no Enable is accepted while the
 * reciprocal is more than 1 % off, and the first accepted one puts the
 * right voltage on the piezo. */
static void test_no_enable_before_settled(void **unused)
{
    (void)unused;
    boot();
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    sim_set_bus_sag(1.0); /* the bus gone */
    sim_run(400);
    sim_set_bus_sag(0);
    int refused = 0, ticks = 0;
    for (; ticks < 400; ticks++) {
        sim_run(1);
        sup_clear_faults();
        uint16_t c = g_hw.adc.vbus;
        double e = recip_error(&control()->drive, c);
        if (sup_enable(true) == FW_OK) {
            printf("  bus 0 -> 300 V: Enable refused %d times, accepted after %d ticks with the reciprocal "
                   "%.4f %% off\n",
                   refused, ticks + 1, 100 * e);
            assert_true(fabs(e) < 0.01);
            break;
        }
        assert_true(status().faults & (SUP_FLAG_BUS_SETTLING | SUP_FAULT_BUS_LOW));
        refused++;
    }
    assert_true(ticks < 400);
    sim_run(ticks_of(0.2));
    sim_sample s;
    double mx = 0;
    for (int k = 0; k < 400; k++) {
        sim_run(1);
        sim_sample_now(&s);
        mx = fmax(mx, fabs(s.v_beam[0]));
    }
    printf("  then the piezo sees %.2f V peak for 150 V commanded\n", mx);
    assert_true(fabs(mx - 150) < 0.5);
}

/* ---- 2. tick interleavings into the commands ------------------------------- */

static unsigned long rng_state = 12345;
static unsigned rnd(unsigned n)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (unsigned)((rng_state >> 33) % n);
}

static unsigned hook_permille, hook_ticks;
static bool in_hook;
static void tick_hook(void)
{
    if (in_hook || rnd(1000) >= hook_permille) {
        return;
    }
    in_hook = true;
    sim_run_tick_interrupt();
    hook_ticks++;
    in_hook = false;
}

static void check_invariant(const char *where, int it)
{
    sup_status st = status();
    bool on = hal_pwm_enabled();
    if (on && (st.state == SUP_FAULT || (st.faults & SUP_FAULT_LATCHING))) {
        fail_msg("%s, iteration %d: outputs on with state %d, faults 0x%04x", where, it, st.state, st.faults);
    }
    if (on != control()->outputs_on) {
        fail_msg("%s, iteration %d: the bridge (%d) and the firmware (%d) disagree", where, it, on,
                 control()->outputs_on);
    }
}

enum { CMD_ENABLE, CMD_SET_DRIVE, CMD_STOP, CMD_CLEAR, CMD_TIMEOUT, CMD_CFG, CMD_N };
static const char *const CMD_NAMES[CMD_N] = {"Enable",      "SetDrive",        "Stop",
                                             "ClearFaults", "command timeout", "SetParam"};

static void issue(int cmd)
{
    switch (cmd) {
    case CMD_ENABLE:
        sup_enable(true);
        break;
    case CMD_SET_DRIVE:
        sup_set_drive(100 + rnd(400), 20000 + rnd(5000), rnd(3) ? 0 : 5);
        break;
    case CMD_STOP:
        sup_enable(false);
        break;
    case CMD_CLEAR:
        sup_clear_faults();
        break;
    case CMD_TIMEOUT:
        sup_command_timeout();
        break;
    default:
        cfg_set(CFG_IMAX_MA, (int32_t)(1000 + rnd(500)));
        break;
    }
}

/* For each command: 10 000 iterations from a random state (idle,
 * ramping, running, stopping, fault) with a fault input turned on at a
 * random moment, the command issued while the hook runs a tick at each
 * interrupt-enable point with probability 1/2. After every command: never
 * the outputs on with a fault latched. */
static void test_tick_interleavings(void **unused)
{
    (void)unused;
    boot();
    assert_int_equal(cfg_set(CFG_SLEW_V_PER_S, 100000), FW_OK); /* short ramps: states change within ticks */
    assert_int_equal(cfg_set(CFG_CMD_TIMEOUT_MS, 0), FW_OK);
    g_hw.irq_hook = tick_hook;
    for (int cmd = 0; cmd < CMD_N; cmd++) {
        unsigned seen[5] = {0};
        hook_ticks = 0;
        for (int it = 0; it < 10000; it++) {
            hook_permille = 0;
            sim_set_overcurrent(0);
            sim_set_bus_sag(0);
            sim_run(1 + rnd(3));
            sup_clear_faults();
            switch (rnd(4)) {
            case 0: /* idle */
                sup_enable(false);
                break;
            case 1: /* ramping or running */
                sup_set_drive(50 + rnd(100), 25000, 0);
                sup_enable(true);
                sim_run(rnd(16));
                break;
            default: /* stopping */
                sup_set_drive(1000 + rnd(1000), 25000, 0);
                sup_enable(true);
                sim_run(2 + rnd(6));
                sup_enable(false);
                sim_run(rnd(3));
                break;
            }
            /* a fault input appears; the next tick (wherever it runs) sees it */
            if (rnd(2)) {
                sim_set_overcurrent(1.6);
            } else {
                sim_set_bus_sag(0.25);
            }
            if (rnd(4) == 0) {
                sim_run(1); /* sometimes latched already */
            }
            seen[status().state]++;
            hook_permille = 500;
            issue(cmd);
            hook_permille = 0;
            check_invariant(CMD_NAMES[cmd], it);
            sim_run(1);
            check_invariant(CMD_NAMES[cmd], it);
        }
        printf("  %-16s 10000 interleavings (%u ticks inside its path; from idle %u, ramping %u, running %u, "
               "stopping %u, fault %u): never outputs on with a fault latched\n",
               CMD_NAMES[cmd], hook_ticks, seen[0], seen[1], seen[2], seen[3], seen[4]);
        assert_true(hook_ticks > 1000);
    }
    g_hw.irq_hook = NULL;
}

/* ---- 6. the SetDrive keep-alive -------------------------------------------- */

static void test_keepalive_does_not_stretch_ramp(void **unused)
{
    (void)unused;
    boot();
    assert_int_equal(cfg_set(CFG_CMD_TIMEOUT_MS, 0), FW_OK);
    start(100, 250, 1000);
    double t0 = sim_time(), t_run = -1;
    uint64_t every = ticks_of(0.3);
    for (uint64_t k = 1; k <= ticks_of(2.0); k++) {
        sim_run(1);
        if (k % every == 0) {
            assert_int_equal(sup_set_drive(1000, 25000, 1000), FW_OK); /* the keep-alive */
        }
        if (t_run < 0 && status().state == SUP_RUNNING) {
            t_run = sim_time() - t0;
        }
    }
    sup_status st = status();
    printf("  1 s ramp to 100 V, re-sent every 0.3 s: RUNNING after %.5f s, at %.1f V\n", t_run, st.voltage_dV / 10.0);
    assert_int_equal(st.state, SUP_RUNNING);
    assert_true(fabs(t_run - 1.0) < 2.0 / control()->c->tick_hz);
    /* a new target ramps from the present value over the time given */
    assert_int_equal(sup_set_drive(2000, 25000, 500), FW_OK);
    t0 = sim_time();
    t_run = -1;
    for (uint64_t k = 1; k <= ticks_of(1.0) && t_run < 0; k++) {
        sim_run(1);
        if (status().state == SUP_RUNNING) {
            t_run = sim_time() - t0;
        }
    }
    printf("  then 100 -> 200 V over 0.5 s: RUNNING after %.5f s\n", t_run);
    assert_true(fabs(t_run - 0.5) < 2.0 / control()->c->tick_hz);
}

/* ---- 5. sensor state reset -------------------------------------------------- */

/* A dead accelerometer (0.01 of its gain: reads almost nothing) drives
 * kappa to its clamp; sensor_mode 0 and a restart, or clearing the faults,
 * give kappa 1 again. */
static void test_sensor_state_reset(void **unused)
{
    (void)unused;
    for (int how = 0; how < 2; how++) {
        boot_opts(NULL, 1, 0.04);
        start(150, 250, 0);
        sim_run(ticks_of(0.5));
        double k_dead = control()->obs.kappa_r / 1073741824.0;
        /* it did learn the dead sensor, or (sensor_check.h) flagged it and
         * runs on the model */
        assert_true(k_dead < 0.9 || (status().faults & SUP_FLAG_SENSOR_FAULT));
        assert_int_equal(sup_enable(false), FW_OK);
        sim_run(ticks_of(0.2));
        if (how == 0) {
            assert_int_equal(cfg_set(CFG_SENSOR_MODE, 0), FW_OK);
        } else {
            assert_int_equal(sup_clear_faults(), FW_OK);
        }
        double k_after = control()->obs.kappa_r / 1073741824.0;
        assert_int_equal(control()->obs.kappa_r, 1 << 30);
        assert_int_equal(control()->obs.kappa_i, 0);
        assert_false(control()->fe.at_rail);
        assert_int_equal(status().faults & SUP_FLAG_SENSOR_RANGE, 0);
        printf("  dead sensor: kappa %.3f; after %s: %.3f, sensor flags clear\n", k_dead,
               how == 0 ? "sensor_mode 0" : "clear-faults", k_after);
    }
}

/* ---- 4. the motion limit ---------------------------------------------------- */

/* Amplitude (true, um) over the last window_s. */
static double true_amp(double window_s)
{
    sim_figures f;
    sim_figures_over(window_s, &f);
    return f.true_amplitude * 1e6;
}

static void test_motion_limit_heavier_plant(void **unused)
{
    (void)unused;
    double lim_um = cfg_describe(CFG_AMP_MAX_CUM)->dflt / 100.0;
    /* normal operation never reaches it: nominal plant, 250 V at the guard */
    boot_opts(NULL, 1, 0);
    assert_int_equal(cfg_set(CFG_FMAX_CHZ, 31340), FW_OK); /* up to the guard, 313.5 Hz */
    start(250, 313.4, 0);
    uint16_t flags = 0;
    for (int ms = 0; ms < 600; ms++) {
        sim_run(ticks_of(0.001));
        flags |= status().faults;
    }
    double a_nom = true_amp(0.1);
    printf("  nominal plant, 250 V / 313.4 Hz: %.1f um, state %d, no motion-limit flag: %s\n", a_nom, status().state,
           flags & SUP_FLAG_MOTION_LIMIT ? "NO" : "yes");
    assert_int_equal(status().state, SUP_RUNNING);
    assert_int_equal(flags & (SUP_FLAG_MOTION_LIMIT | SUP_FAULT_OVERTRAVEL), 0);

    /* a plant 30 % heavier at its real resonance: held at the limit or
     * tripped within 50 ms of passing it */
    boot_opts(HEAVIER, 1, 0);
    assert_int_equal(cfg_get(CFG_SENSOR_MODE), 1);
    /* the guard follows the tracked resonance, so the drive is
     * held below 0.95 x 293.6 Hz (~74 um at 250 V, under the default 100 um
     * limit): the limit is lowered to 60 um to exercise it there */
    lim_um = 60;
    assert_int_equal(cfg_set(CFG_AMP_MAX_CUM, 6000), FW_OK);
    start(250, 293.6, 0);
    double t_over = -1, peak = 0;
    flags = 0;
    for (int ms = 0; ms < 1000; ms++) {
        sim_run(ticks_of(0.001));
        sup_status st = status();
        flags |= st.faults;
        double a = true_amp(0.004);
        peak = fmax(peak, a);
        if (t_over < 0 && a > lim_um * 1.03) {
            t_over = sim_time();
        }
        if (st.state == SUP_FAULT) {
            break;
        }
    }
    sup_status st = status();
    if (st.state == SUP_FAULT) {
        double dt = sim_time() - t_over;
        printf("  heavier plant, 250 V / 293.6 Hz: overtravel %.1f ms after passing %.0f um (peak %.1f um)\n", dt * 1e3,
               lim_um, peak);
        assert_true(st.faults & SUP_FAULT_OVERTRAVEL);
        assert_false(g_hw.enabled);
        assert_true(dt < 0.05);
    } else {
        double a = true_amp(0.2);
        printf(
            "  heavier plant, SetDrive 250 V / 293.6 Hz (112 um uncapped), frequency held at %.2f Hz by the "
            "tracked guard: held at %.2f um (limit %.0f um, %+.2f %%), peak %.1f um, drive %.1f V, motion-limit flag %s\n",
            st.freq_cHz / 100.0, a, lim_um, 100 * (a / lim_um - 1), peak, st.voltage_dV / 10.0,
            st.faults & SUP_FLAG_MOTION_LIMIT ? "on" : "off");
        assert_true(st.freq_cHz < 0.955 * 29360);
        assert_true(fabs(a / lim_um - 1) < 0.04);
        assert_true(peak < lim_um * 1.15);
        assert_true(flags & SUP_FLAG_MOTION_LIMIT);
    }

    /* without the accelerometer the limit sees the model's amplitude only */
    boot_opts(HEAVIER, 0, 0);
    start(250, 293.6, 0);
    sim_run(ticks_of(0.6));
    sim_figures f;
    sim_figures_over(0.1, &f);
    st = status();
    printf("  the same without the accelerometer (sensor_mode 0): the model says %.1f um, the plant runs at "
           "%.1f um, motion-limit flag %s (the limit can only act on what the firmware observes)\n",
           f.obs_amplitude * 1e6, f.true_amplitude * 1e6, st.faults & SUP_FLAG_MOTION_LIMIT ? "on" : "off");
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_board_scales_and_defaults), cmocka_unit_test(test_limits_beyond_adc_refused),
        cmocka_unit_test(test_stored_limits_beyond_adc),  cmocka_unit_test(test_rail_trips_within_the_tick),
        cmocka_unit_test(test_reciprocal_from_any_start), cmocka_unit_test(test_no_enable_before_settled),
        cmocka_unit_test(test_tick_interleavings),        cmocka_unit_test(test_keepalive_does_not_stretch_ramp),
        cmocka_unit_test(test_sensor_state_reset),        cmocka_unit_test(test_motion_limit_heavier_plant),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
