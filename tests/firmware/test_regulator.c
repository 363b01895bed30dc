/* test_regulator.c - the closed loop (firmware/app/regulator.h)
 * on host-sim with the stock image's coefficients (model/params/chao2007.ini),
 * the accelerometer on (1 LSB of noise):
 *
 *  - SetSpeed 10 mm/s at 250 Hz, on the nominal feeder and on one whose
 *    resonance is 280 Hz (tests/params/plant-res280-p5.ini) once
 *    commissioned (its own coefficients; with the stock ones its response
 *    is ~2.9x the model's: sensor-fault, open loop): the TRUE part
 *    speed within 5 % in every 0.2 s window of the second after it is first
 *    reached, reached within 1 s; held within 5 % through a 5 % stiffness
 *    change of the plant and a 10 % bus sag;
 *  - SetAmplitude 20 um: the TRUE amplitude within 1 %;
 *  - a speed needing more than Vmax: saturated flagged, never above Vmax;
 *    the setpoint then lowered: the amplitude's overshoot bounded (anti-windup);
 *  - refused with a reason and nothing changed: speed 0 (below lift-off),
 *    a speed beyond the table, an amplitude beyond the motion limit, no
 *    accelerometer, a frequency at the guard;
 *  - the sensor switched off mid-run: open loop, voltage held, flagged;
 *    SetDrive: open loop;
 *  - a dead sensor (1 % of its gain): open loop, flagged, never near Vmax;
 *  - at rest: no measured amplitude (not available), the estimate 0;
 *  - the sensor's gain stepped to 0.72 and to 1.28: the voltage within the
 *    model envelope, then model-disagrees, open loop at the model's voltage;
 *  - a tick at every interrupt-enable point (probability 1/2) inside
 *    SetSpeed, SetAmplitude and the loop's per-ms work, with a fault input
 *    appearing: never the outputs on with a fault latched, never a target
 *    above Vmax.
 *
 * Each test prints the figures it asserts on. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/regulator.h"
#include "firmware/app/resonance.h"
#include "firmware/app/supervisor.h"
#include "firmware/tick/drive.h"
#include "hal/hal_pwm.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

#define NOMINAL "model/params/chao2007.ini"
#define RES280  "tests/params/plant-res280-p5.ini"

/* fw_params: the firmware's coefficients (NULL: the stock image's). A
 * commissioned feeder runs on a set made from its own parameters (what
 * feeder-model fit and an upload give it: within 0.5 % of the plant's
 * resonance and 2 % of its gain, test_fit). */
static void boot_fw(const char *plant_params, int sensor, const char *fw_params)
{
    sim_options o;
    sim_default_options(&o);
    o.params = fw_params ? fw_params : NOMINAL;
    o.plant_params = plant_params;
    o.sensor = sensor;
    o.plant.noise_lsb = 1;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
}

static void boot(const char *plant_params, int sensor)
{
    boot_fw(plant_params, sensor, NULL);
}

static void run_s(double s)
{
    sim_run((uint64_t)llround(s * control()->c->tick_hz));
}

static sup_status status(void)
{
    sup_status st;
    sup_get_status(&st);
    return st;
}

static reg_status reg(void)
{
    reg_status r;
    regulator_get(&r);
    return r;
}

/* true speed (mm/s) over the last window_s */
static double true_speed(double window_s)
{
    sim_figures f;
    sim_figures_over(window_s, &f);
    return f.true_speed * 1e3;
}

/* Runs until the true speed over 0.2 s windows is within tol of target;
 * returns the time it took (s), or a large number. */
static double reach(double target, double tol, double limit_s)
{
    double t0 = sim_time();
    while (sim_time() - t0 < limit_s) {
        run_s(0.05);
        if (sim_time() - t0 >= 0.2 && fabs(true_speed(0.2) - target) <= tol * target) {
            return sim_time() - t0;
        }
    }
    return 1e9;
}

/* The worst relative error of the true speed in 0.2 s windows over s. */
static double hold_worst(double target, double s, double *mean)
{
    double worst = 0, sum = 0;
    int n = (int)lround(s / 0.2);
    for (int i = 0; i < n; i++) {
        run_s(0.2);
        double v = true_speed(0.2);
        sum += v;
        double e = fabs(v - target) / target;
        if (e > worst) {
            worst = e;
        }
    }
    *mean = sum / n;
    return worst;
}

static void check_speed(const char *plant_params, const char *name)
{
    boot_fw(plant_params, 1, plant_params);
    assert_int_equal(regulator_set_speed(1000, 25000, 0), FW_OK);
    assert_int_equal(reg().mode, REG_SPEED);
    assert_int_equal(sup_enable(true), FW_OK);
    double t = reach(10.0, 0.05, 1.0);
    double mean;
    double worst = hold_worst(10.0, 1.0, &mean);
    sup_status st = status();
    reg_status rg = reg();
    printf("  %s: SetSpeed 10 mm/s at 250 Hz reached (0.2 s window within 5 %%) after %.2f s; next second: "
           "mean %.3f mm/s, worst window %.2f %%; %.1f V, amplitude held %.2f um (measured %.2f), flags 0x%x\n",
           name, t, mean, worst * 100, st.voltage_dV / 10.0, rg.target_cum / 100.0, rg.measured_cum / 100.0, rg.flags);
    assert_true(t <= 1.0);
    assert_true(worst < 0.05);
    assert_false(rg.flags & REG_FLAG_SATURATED);

    /* the plant 5 % stiffer during the run, over 2 s (a drift: 100 steps
     * of 0.05 %), held from its start; then a 10 % bus sag */
    double worst_ramp = 0, sum = 0;
    for (int w = 0; w < 12; w++) {
        for (int k = 0; k < 10; k++) {
            int step = w * 10 + k + 1;
            if (step <= 100) {
                assert_int_equal(sim_set_stiffness(1 + 0.05 * step / 100), 0);
            }
            run_s(0.02);
        }
        double v = true_speed(0.2);
        sum += v;
        worst_ramp = fmax(worst_ramp, fabs(v - 10.0) / 10.0);
    }
    printf("  %s: stiffness x1.05 over 2 s: mean %.3f mm/s over 2.4 s from its start, worst 0.2 s window %.2f %%, "
           "%.1f V\n",
           name, sum / 12, worst_ramp * 100, status().voltage_dV / 10.0);
    assert_true(worst_ramp < 0.05);
    sim_set_bus_sag(0.10);
    worst = hold_worst(10.0, 1.0, &mean);
    printf("  %s: + 10 %% bus sag: mean %.3f mm/s, worst 0.2 s window %.2f %% (from the sag on), %.1f V\n", name, mean,
           worst * 100, status().voltage_dV / 10.0);
    assert_true(worst < 0.05);
    /* the harshest case, a 5 % step back at once: the first 0.2 s show the
     * loop's recovery (printed); held within 5 % from 0.2 s after */
    assert_int_equal(sim_set_stiffness(1.0), 0);
    run_s(0.2);
    double first = fabs(true_speed(0.2) - 10.0) / 10.0;
    worst = hold_worst(10.0, 0.8, &mean);
    printf("  %s: stiffness stepped back to x1.00 at once: first 0.2 s window %.2f %% off, then worst %.2f %% "
           "(mean %.3f mm/s)\n",
           name, first * 100, worst * 100, mean);
    assert_true(worst < 0.05);
    assert_int_equal(status().state == SUP_FAULT, 0);
}

static void test_speed_nominal(void **state)
{
    (void)state;
    check_speed(NULL, "nominal plant");
}

static void test_speed_280(void **state)
{
    (void)state;
    check_speed(RES280, "280 Hz plant, commissioned");
    /* not commissioned: its response is ~2.9x the stock model's. At the
     * start that is a sensor gain error to the check (sensor_check.h):
     * sensor-fault within ms, the loop drops to open loop holding what it
     * had (it never reached its setpoint: not the model's voltage); the
     * tracked resonance then shows 280 Hz, 15 % from the set's: the plant,
     * not the sensor (plant-changed), the fault withdrawn: commission it. */
    boot(RES280, 1);
    assert_int_equal(regulator_set_speed(1000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(1.0);
    sup_status st = status();
    printf("  280 Hz plant, stock coefficients: faults 0x%04x, loop mode %d, flags 0x%x, %.1f V\n", st.faults,
           (int)reg().mode, reg().flags, st.voltage_dV / 10.0);
    assert_false(st.faults & SUP_FLAG_SENSOR_FAULT);
    assert_true(reg().flags & REG_FLAG_SENSOR_FALLBACK);
    assert_true(reg().flags & REG_FLAG_PLANT_CHANGED);
    assert_true(st.voltage_dV <= 600);
}

static void check_amplitude(const char *plant_params, const char *name)
{
    boot_fw(plant_params, 1, plant_params);
    assert_int_equal(regulator_set_amplitude(2000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(1.0);
    double worst = 0;
    for (int i = 0; i < 5; i++) {
        run_s(0.2);
        sim_figures f;
        sim_figures_over(0.2, &f);
        double e = fabs(f.true_amplitude * 1e6 - 20.0) / 20.0;
        if (e > worst) {
            worst = e;
        }
    }
    sim_figures f;
    sim_figures_over(1.0, &f);
    printf("  %s: SetAmplitude 20 um at 250 Hz: true %.4f um over the second after 1 s, worst 0.2 s window %.3f %%; "
           "%.1f V\n",
           name, f.true_amplitude * 1e6, worst * 100, status().voltage_dV / 10.0);
    assert_true(worst < 0.01);
    assert_int_equal(reg().mode, REG_AMPLITUDE);
}

static void test_amplitude(void **state)
{
    (void)state;
    check_amplitude(NULL, "nominal plant");
    check_amplitude(RES280, "280 Hz plant, commissioned");
}

static void test_saturated_and_windup(void **state)
{
    (void)state;
    boot(NULL, 1);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 1400), FW_OK); /* 140 V: 10 mm/s needs 157 V */
    assert_int_equal(regulator_set_speed(1000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    uint32_t vmax_seen = 0;
    for (int i = 0; i < 100; i++) {
        run_s(0.01);
        if (status().voltage_dV > vmax_seen) {
            vmax_seen = status().voltage_dV;
        }
    }
    reg_status rg = reg();
    printf("  Vmax 140 V, SetSpeed 10 mm/s: highest applied %.1f V, flags 0x%x (saturated %d), true speed %.2f mm/s\n",
           vmax_seen / 10.0, rg.flags, (rg.flags & REG_FLAG_SATURATED) != 0, true_speed(0.5));
    assert_true(vmax_seen <= 1400);
    assert_true(rg.flags & REG_FLAG_SATURATED);
    /* lowered to 1 mm/s (140 V gives 1.83 mm/s): the integrator was not wound up */
    assert_int_equal(regulator_set_speed(100, 25000, 0), FW_OK);
    uint32_t target = reg().target_cum, peak = 0;
    for (int i = 0; i < 1000; i++) {
        run_s(0.001);
        sim_figures f;
        sim_figures_over(0.004, &f); /* one cycle */
        uint32_t a = (uint32_t)lround(f.true_amplitude * 1e8);
        if (i > 4 && a > peak) {
            peak = a;
        }
    }
    double over = (double)peak / target - 1;
    rg = reg();
    printf("  then SetSpeed 1 mm/s: amplitude %.2f um held, true peak %.2f um (overshoot %+.2f %%), saturated %d, "
           "true speed %.3f mm/s\n",
           target / 100.0, peak / 100.0, over * 100, (rg.flags & REG_FLAG_SATURATED) != 0, true_speed(0.5));
    assert_true(over < 0.02);
    assert_false(rg.flags & REG_FLAG_SATURATED);
}

static void test_refusals(void **state)
{
    (void)state;
    boot(NULL, 1);
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(0.3);
    sup_status before = status();
    const fw_coeffs *c = control()->c;
    uint32_t a;
    assert_false(regulator_amp_for_speed(c, 0, 25000, &a));
    /* the table's top at 250 Hz: just under it works, 2x not */
    assert_true(regulator_amp_for_speed(c, 1000, 25000, &a));
    printf("  10 mm/s at 250 Hz needs %.3f um (feeder-model: 150 V gives 16.87 um / 6.85 mm/s)\n", a / 100.0);
    assert_true(a > 1687 && a < 2000);
    assert_int_equal(regulator_set_speed(0, 25000, 0), FW_OUT_OF_RANGE);
    assert_int_equal(regulator_set_speed(60000, 25000, 0), FW_OUT_OF_RANGE);
    assert_int_equal(regulator_set_amplitude(0, 25000, 0), FW_OUT_OF_RANGE);
    assert_int_equal(regulator_set_amplitude(10001, 25000, 0), FW_OUT_OF_RANGE); /* amp_max_cum 100 um */
    assert_int_equal(regulator_set_speed(1000, 32000, 0), FW_OUT_OF_RANGE);      /* above f_max */
    assert_int_equal(regulator_set_speed(1000, 5000, 0), FW_OUT_OF_RANGE);       /* below f_min */
    assert_int_equal(cfg_set(CFG_FMAX_CHZ, 35000), FW_OK);
    assert_int_equal(regulator_set_speed(1000, 31500, 0), FW_NEAR_RESONANCE);
    run_s(0.01);
    sup_status after = status();
    assert_int_equal(after.target_voltage_dV, before.target_voltage_dV);
    assert_int_equal(after.target_freq_cHz, before.target_freq_cHz);
    assert_int_equal(reg().mode, REG_OPEN_LOOP);
    /* no accelerometer: refused */
    boot(NULL, 0);
    assert_int_equal(regulator_set_speed(1000, 25000, 0), FW_WRONG_STATE);
    assert_int_equal(regulator_set_amplitude(2000, 25000, 0), FW_WRONG_STATE);
    assert_int_equal(reg().mode, REG_OPEN_LOOP);
    assert_int_equal(sup_enable(true), FW_NO_SETPOINT); /* nothing was set */
    printf("  refused: speed 0, 600 mm/s, amplitude 0 and 100.01 um, f over f_max / under f_min, at the guard, "
           "no sensor; nothing changed\n");
}

static void test_fallback_and_setdrive(void **state)
{
    (void)state;
    boot(NULL, 1);
    assert_int_equal(regulator_set_amplitude(2000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(0.8);
    uint32_t v = status().voltage_dV;
    /* the sensor switched off mid-run: open loop, the voltage held */
    assert_int_equal(cfg_set(CFG_SENSOR_MODE, 0), FW_OK);
    run_s(0.3);
    reg_status rg = reg();
    printf("  sensor off mid-run: mode %d, flags 0x%x, %.1f V before, %.1f V after\n", rg.mode, rg.flags, v / 10.0,
           status().voltage_dV / 10.0);
    assert_int_equal(rg.mode, REG_OPEN_LOOP);
    assert_true(rg.flags & REG_FLAG_SENSOR_FALLBACK);
    assert_true(abs((int)status().voltage_dV - (int)v) <= 5);
    assert_int_equal(status().state, SUP_RUNNING);
    /* back on: a new SetAmplitude, then SetDrive returns to open loop */
    assert_int_equal(cfg_set(CFG_SENSOR_MODE, 1), FW_OK);
    assert_int_equal(regulator_set_amplitude(1500, 25000, 0), FW_OK);
    run_s(0.5);
    assert_int_equal(reg().mode, REG_AMPLITUDE);
    regulator_stop(); /* what the SetDrive handler does */
    assert_int_equal(sup_set_drive(1000, 25000, 0), FW_OK);
    run_s(0.5);
    printf("  SetDrive 100 V: mode %d, %.1f V\n", reg().mode, status().voltage_dV / 10.0);
    assert_int_equal(reg().mode, REG_OPEN_LOOP);
    assert_int_equal(status().voltage_dV, 1000);
    /* a caller of sup_set_drive that is not the protocol (a sweep) at
     * another frequency: the loop lets go */
    assert_int_equal(regulator_set_amplitude(1500, 25000, 0), FW_OK);
    run_s(0.2);
    assert_int_equal(reg().mode, REG_AMPLITUDE);
    assert_int_equal(sup_set_drive(800, 24000, 0), FW_OK);
    run_s(0.3);
    assert_int_equal(reg().mode, REG_OPEN_LOOP);
    assert_int_equal(status().voltage_dV, 800);
    /* a stop ends the loop too */
    assert_int_equal(regulator_set_amplitude(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(false), FW_OK);
    run_s(0.5);
    assert_int_equal(status().state, SUP_IDLE);
    assert_int_equal(reg().mode, REG_OPEN_LOOP);
}

/* A dead accelerometer (it reads 1 % of the motion, the configuration
 * says full): the loop does not climb to Vmax on it. */
static void test_dead_sensor(void **state)
{
    (void)state;
    sim_options o;
    sim_default_options(&o);
    o.params = NOMINAL;
    o.sensor = 1;
    o.plant.noise_lsb = 1;
    o.plant.sensor_gain = 0.04; /* 1 % of the configured 4 counts per m/s^2 */
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
    assert_int_equal(regulator_set_speed(1000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    uint32_t vmax_seen = 0;
    for (int i = 0; i < 100; i++) {
        run_s(0.01);
        if (status().voltage_dV > vmax_seen) {
            vmax_seen = status().voltage_dV;
        }
    }
    reg_status rg = reg();
    printf("  dead sensor (1 %% of its gain): mode %d, flags 0x%x, highest applied %.1f V (Vmax 250 V), held %.1f V\n",
           rg.mode, rg.flags, vmax_seen / 10.0, status().voltage_dV / 10.0);
    assert_int_equal(rg.mode, REG_OPEN_LOOP);
    assert_true(rg.flags & REG_FLAG_SENSOR_FALLBACK);
    assert_true(vmax_seen < 800); /* caught on the way up: held there, never the model's (it never reached) */
}

/* The model envelope: the model's voltage for a setpoint is the one the
 * nominal feeder needs (feeder-model: 150 V gives 16.87 um at 250 Hz); a
 * sensor whose gain drops to 0.72 (inside the check's window) can not drive
 * the loop beyond the envelope's edge; at the edge, the resonance unmoved,
 * the loop falls back to the model's voltage, flagged; the gain at 1.28
 * likewise from below. */
static void envelope_case(double gain)
{
    boot(NULL, 1);
    const fw_coeffs *c = control()->c;
    uint32_t a;
    assert_true(regulator_amp_for_speed(c, 685, 25000, &a));
    double vm = regulator_model_amp(c, a, 25000) / 1024.0 / 1000.0;
    double env = cfg_get(CFG_MODEL_ENVELOPE_PERMILLE) / 1000.0;
    assert_int_equal(regulator_set_speed(685, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(2.0);
    double v0 = status().voltage_dV / 10.0;
    double g = gain;
    assert_int_equal(sim_inject_sensor("gain", 1, &g), 0);
    double vhi = 0, vlo = 1e9;
    double t_flag = -1;
    for (int i = 0; i < 300; i++) {
        run_s(0.01);
        double v = status().voltage_dV / 10.0;
        vhi = v > vhi ? v : vhi;
        vlo = v < vlo ? v : vlo;
        if (t_flag < 0 && (reg().flags & REG_FLAG_MODEL_DISAGREES)) {
            t_flag = (i + 1) * 0.01;
        }
    }
    reg_status rg = reg();
    double ts = true_speed(1.0);
    printf("  gain %.2f from 2 s: model %.1f V (loop had %.1f V), envelope +-%.0f %%: applied %.1f..%.1f V, "
           "model-disagrees after %.2f s, flags 0x%x, then %.1f V, true speed %.2f mm/s (set 6.85)\n",
           gain, vm, v0, env * 100, vlo, vhi, t_flag, rg.flags, status().voltage_dV / 10.0, ts);
    assert_true(fabs(v0 - vm) < 0.02 * vm); /* the model is the nominal feeder's */
    assert_true(vhi <= vm * (1 + env) + 0.5);
    assert_true(vlo >= vm * (1 - env) - 0.5);
    assert_true(t_flag > 0 && t_flag < 0.5);
    assert_true(rg.flags & REG_FLAG_SENSOR_FALLBACK);
    assert_true(status().faults & SUP_FLAG_SENSOR_FAULT);
    assert_true(fabs(status().voltage_dV / 10.0 - vm) <= 0.2);
    assert_true(fabs(ts - 6.85) < 0.05 * 6.85);
}

static void test_model_envelope(void **state)
{
    (void)state;
    envelope_case(0.72);
    envelope_case(1.28);
}

/* At rest (0 V, 0 Hz, outputs off) with 1 LSB of sensor noise: no
 * measured amplitude (not available, never the lock-in's noise at 0 Hz
 * over f^2, clipped: 655.35 um), the estimate 0; so again after a run and
 * a stop. */
static void test_idle_honest(void **state)
{
    (void)state;
    boot(NULL, 1);
    uint32_t worst_amp = 0;
    int32_t worst_speed = 0;
    bool meas_none = true;
    for (int i = 0; i < 200; i++) {
        run_s(0.01);
        sup_status st = status();
        worst_amp = (uint32_t)st.amplitude_cum > worst_amp ? (uint32_t)st.amplitude_cum : worst_amp;
        worst_speed = abs(st.speed_cmm_s) > worst_speed ? abs(st.speed_cmm_s) : worst_speed;
        meas_none = meas_none && reg().measured_cum == REG_MEAS_NONE;
    }
    printf("  idle 2 s, 1 LSB noise: estimated amplitude at most %.2f um, speed %.2f mm/s, measured %s\n",
           worst_amp / 100.0, worst_speed / 100.0, meas_none ? "not available" : "REPORTED");
    assert_int_equal(worst_amp, 0);
    assert_int_equal(worst_speed, 0);
    assert_true(meas_none);
    /* running: measured; stopped: not available again, the estimate 0 */
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    run_s(0.5);
    assert_true(reg().measured_cum > 1500 && reg().measured_cum < 1900);
    assert_true(status().amplitude_cum > 1500);
    assert_int_equal(sup_enable(false), FW_OK);
    run_s(0.5);
    assert_int_equal(status().state, SUP_IDLE);
    assert_int_equal(reg().measured_cum, REG_MEAS_NONE);
    assert_int_equal(status().amplitude_cum, 0);
    assert_int_equal(status().speed_cmm_s, 0);
}

/* ---- a tick arriving mid-command ---- */

static uint32_t rng = 99;
static unsigned rnd(unsigned n)
{
    rng = rng * 1664525u + 1013904223u;
    return (rng >> 8) % n;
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

static void test_tick_interleavings(void **state)
{
    (void)state;
    boot(NULL, 1);
    assert_int_equal(cfg_set(CFG_CMD_TIMEOUT_MS, 0), FW_OK);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 2000), FW_OK);
    int32_t vmax_amp = (int32_t)(2000 * 100) << DRIVE_AMP_SHIFT;
    g_hw.irq_hook = tick_hook;
    static const char *const names[4] = {"SetSpeed", "SetAmplitude", "regulator_poll", "resonance_poll"};
    for (int cmd = 0; cmd < 4; cmd++) {
        hook_ticks = 0;
        for (int it = 0; it < 3000; it++) {
            hook_permille = 0;
            sim_set_overcurrent(0);
            sup_clear_faults();
            if (rnd(3)) {
                (void)regulator_set_speed(500 + rnd(1000), 25000, 0);
                (void)sup_enable(true);
                sim_run(rnd(200));
            }
            if (rnd(3) == 0) {
                sim_set_overcurrent(1.6); /* the next tick, wherever it runs, latches */
                if (rnd(2)) {
                    sim_run(1);
                }
            }
            hook_permille = 500;
            switch (cmd) {
            case 0:
                (void)regulator_set_speed(300 + rnd(2000), 24000 + rnd(2000), rnd(2) ? 0 : 100);
                break;
            case 1:
                (void)regulator_set_amplitude(500 + rnd(2500), 24000 + rnd(2000), 0);
                break;
            case 2:
                regulator_poll();
                break;
            default:
                resonance_poll();
                break;
            }
            hook_permille = 0;
            for (int k = 0; k < 2; k++) {
                sup_status st = status();
                bool on = hal_pwm_enabled();
                if (on && (st.state == SUP_FAULT || (st.faults & SUP_FAULT_LATCHING))) {
                    fail_msg("%s, iteration %d: outputs on with state %d, faults 0x%04x", names[cmd], it, st.state,
                             st.faults);
                }
                if (control()->drive.amp_target > vmax_amp || control()->drive.amp > vmax_amp) {
                    fail_msg("%s, iteration %d: amplitude target beyond Vmax", names[cmd], it);
                }
                sim_run(1);
            }
        }
        printf("  %-15s 3000 interleavings (%u ticks inside its path): never outputs on with a fault latched, "
               "never beyond Vmax\n",
               names[cmd], hook_ticks);
        assert_true(hook_ticks > 300);
    }
    g_hw.irq_hook = NULL;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_speed_nominal), cmocka_unit_test(test_speed_280),
        cmocka_unit_test(test_amplitude),     cmocka_unit_test(test_saturated_and_windup),
        cmocka_unit_test(test_refusals),      cmocka_unit_test(test_fallback_and_setdrive),
        cmocka_unit_test(test_dead_sensor),   cmocka_unit_test(test_model_envelope),
        cmocka_unit_test(test_idle_honest),   cmocka_unit_test(test_tick_interleavings),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
