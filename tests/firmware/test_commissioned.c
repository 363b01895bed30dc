/* test_commissioned.c - what the closed loop and the resonance tracking
 * must show, on every test plant (tests/params/plants/),
 * AFTER commissioning the stock image (built-in coefficients of
 * model/params/chao2007.ini) in process: commission_sim.h's sweep, fit,
 * blob, upload and activation, all by CAN frames through the firmware's
 * handler on host-sim, in simulated time (accelerometer noise 1 count rms).
 * Commands below go as frames too (SetDrive, SetSpeed, SetAmplitude,
 * Enable, SetParam), with feederctl's HeartbeatRequest every 200 ms; the
 * TRUE part and platform are host-sim's plant.
 *
 * On each plant:
 *  - before commissioning (stock image): a SetDrive ramp towards the
 *    plant's real resonance, accepted before the tracking was valid, stops
 *    below the guard of the TRACKED resonance (GuardLimited), never at the
 *    resonance. On the 360 and 400 Hz plants the stock set's guard (313.5
 *    Hz) is below the real resonance: the ramp is refused at the command
 *    (near-resonance) and, once tracked, so is the real resonance;
 *  - commissioning: measured and fitted resonance within 0.5 % of the
 *    plant's FRF peak, the DeviceInfo set the one uploaded;
 *  - after it, a SetDrive at the plant's real resonance: near-resonance;
 *  - open loop at two operating points that move the part, with and
 *    without the accelerometer (sensor_mode): observer amplitude within
 *    1 %, estimated speed within 5 % (or 0.3 mm/s) of the true part;
 *  - SetSpeed 10 mm/s: reached within 1 s, every 0.2 s window of the next
 *    second within 5 %; through the plant 5 % stiffer (a drift over 2 s)
 *    and a 10 % bus sag within 5 %; the tracked resonance within 1 % of
 *    the plant's FRF peak at every window through the stiffness change;
 *  - SetAmplitude 15 um: every 0.2 s window of the true amplitude within 1 %.
 *
 * Where 250 Hz can not hold (documented in docs/commissioning.md, "Closed loop after
 * commissioning"), the firmware must say so, and the test runs the nearest
 * honest point instead:
 *  - 260 Hz plant: 250 Hz is above its guard (0.95 x 260 = 247 Hz):
 *    SetSpeed at 250 Hz is refused near-resonance; the loop runs at 245 Hz;
 *  - 400 Hz plant: at 250 Hz, 250 V (Vmax) move the part 2.4 mm/s (the
 *    model): SetSpeed 10 mm/s at 250 Hz runs at Vmax flagged `saturated`;
 *    the loop runs at 300 Hz (10 mm/s at ~145 V): at 280 Hz (0.70 x its
 *    resonance, lightly damped) the phase is too small for the tracking's
 *    1 % (-1.8 %); at 300 Hz it holds (0.9 %).
 * The stiff plants' sets hold 2 modes (codegen leaves out the third,
 * beyond the set's w format; commission_sim prints the count).
 * f_max is configured to 480 Hz (SetParam) so that a feeder up to 400 Hz
 * can be driven near its guard: the guard, not f_max, is what refuses.
 *
 * Each test prints the figures it asserts on (docs/commissioning.md's table). */
#include <complex.h>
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
#include "firmware/proto/protocol.h"
#include "firmware/app/regulator.h"
#include "firmware/app/resonance.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "model/beam.h"
#include "model/params.h"
#include "tests/firmware/commission_sim.h"

#define STOCK "model/params/chao2007.ini"
enum { NODE = 1 };

typedef enum { AT250_RUNS, AT250_REFUSED, AT250_SATURATED } at250_kind;

typedef struct {
    const char *file, *name;
    double ol_hz, ol_v[2]; /* open-loop operating points */
    double cl_hz;          /* the closed loop's frequency */
    at250_kind at250;      /* what SetSpeed 10 mm/s at 250 Hz does */
} plant_case;

static const plant_case PLANTS[] = {
    {"tests/params/plants/plant-260hz-heavy-damped.ini", "260 Hz", 245, {120, 180}, 245, AT250_REFUSED},
    {"tests/params/plants/plant-280hz-heavy-weak.ini", "280 Hz", 250, {120, 180}, 250, AT250_RUNS},
    {"tests/params/plants/plant-300hz-lightly-damped.ini", "300 Hz", 250, {100, 120}, 250, AT250_RUNS},
    {"tests/params/plants/plant-360hz-stiff-strong.ini", "360 Hz", 250, {165, 180}, 250, AT250_RUNS},
    {"tests/params/plants/plant-400hz-light-stiff.ini", "400 Hz", 280, {220, 250}, 300, AT250_SATURATED},
};

#define SPEED_MM_S 10.0
#define AMP_UM     15.0
#define FMAX_CHZ   48000

/* ---- host-sim and frames ---- */

static void boot(const char *plant_file)
{
    sim_options o;
    sim_default_options(&o);
    o.params = STOCK;
    o.plant_params = plant_file;
    o.sensor = 1;
    o.plant.noise_lsb = 1;
    char err[256];
    if (sim_init(&o, err, sizeof err)) {
        fprintf(stderr, "sim_init: %s\n", err);
        fail();
    }
    commission_run_ms(NODE, 50);
}

static void run_s(double s)
{
    commission_run_ms(NODE, s * 1000);
}

static int cmd(const proto_msg *m)
{
    return commission_command(NODE, m);
}

static int set_param(unsigned index, int32_t value)
{
    proto_msg m = {.cmd = PROTO_SET_PARAM, .node = NODE};
    m.u.param = (proto_param){(uint8_t)index, value};
    return cmd(&m);
}

static int set_drive(double volts, double hz, unsigned ramp_ms)
{
    proto_msg m = {.cmd = PROTO_SET_DRIVE, .node = NODE};
    m.u.set_drive = (proto_set_drive){(uint16_t)lround(volts * 10), (uint16_t)lround(hz * 100), (uint16_t)ramp_ms};
    return cmd(&m);
}

static int setpoint(unsigned which, double value, double hz)
{
    proto_msg m = {.cmd = (uint8_t)which, .node = NODE};
    m.u.setpoint = (proto_setpoint){(uint16_t)lround(value * 100), (uint16_t)lround(hz * 100), 0};
    return cmd(&m);
}

static int enable(unsigned run)
{
    proto_msg m = {.cmd = PROTO_ENABLE, .node = NODE};
    m.u.enable.run = (uint8_t)run;
    return cmd(&m);
}

static sup_status status(void)
{
    sup_status s;
    sup_get_status(&s);
    return s;
}

static reg_status reg(void)
{
    reg_status r;
    regulator_get(&r);
    return r;
}

static void stop_to_idle(void)
{
    assert_int_equal(enable(PROTO_RUN_STOP), 0);
    run_s(0.5);
    assert_int_equal(status().state, SUP_IDLE);
}

/* The plant's horizontal FRF peak now (its modes, with any injected
 * stiffness), Hz: as test_resonance.c. */
static double frf_abs(double f)
{
    const plant *pl = sim_plant();
    double w = 2 * M_PI * f;
    double complex h = 0;
    for (int r = 0; r < pl->n; r++) {
        const modal_mode *m = &pl->mode[r];
        h += pl->beam.modal_tip[r] * m->gain / (m->omega * m->omega - w * w + 2 * I * m->zeta * m->omega * w);
    }
    return cabs(h);
}

static double plant_peak_hz(void)
{
    double best = 100, bestv = 0;
    for (double f = 100; f <= 600; f += 0.5) {
        if (frf_abs(f) > bestv) {
            bestv = frf_abs(f);
            best = f;
        }
    }
    double a = best - 0.5, b = best + 0.5;
    for (int it = 0; it < 60; it++) {
        double m1 = a + (b - a) * 0.382, m2 = a + (b - a) * 0.618;
        if (frf_abs(m1) > frf_abs(m2)) {
            b = m2;
        } else {
            a = m1;
        }
    }
    return (a + b) / 2;
}

static double tracked_hz(void)
{
    resonance_state r;
    resonance_get(&r);
    return r.valid ? r.cHz / 100.0 : 0;
}

static double guard_hz(void)
{
    return resonance_guard_cHz() / 100.0 * cfg_get(CFG_RES_GUARD_PERMILLE) / 1000.0;
}

/* ---- before commissioning: the ramp and the tracked guard ---- */

static void stock_ramp(const plant_case *pc)
{
    boot(pc->file);
    assert_int_equal(set_param(CFG_FMAX_CHZ, FMAX_CHZ), 0);
    double peak = plant_peak_hz();
    double stock_guard = guard_hz(), f0 = fmin(0.85 * peak, 0.9 * stock_guard);
    assert_int_equal(set_drive(60, f0, 0), 0);
    assert_int_equal(enable(PROTO_RUN_START), 0);
    run_s(0.02);
    assert_false(reg().flags & REG_FLAG_TRACKED_VALID);
    int rc = set_drive(60, peak, 3000);
    if (peak * 0.95 < stock_guard) {
        /* softer than the stock model: accepted (the set's guard is higher) */
        assert_int_equal(rc, 0);
        double fmax = 0;
        bool flagged = false;
        for (int i = 0; i < 400; i++) {
            run_s(0.01);
            fmax = fmax > status().freq_cHz / 100.0 ? fmax : status().freq_cHz / 100.0;
            flagged |= (reg().flags & REG_FLAG_GUARD_LIMITED) != 0;
            assert_int_not_equal(status().state, SUP_FAULT);
        }
        /* the tracked value, or the one held when the sensor check gave
         * up near the resonance (resonance.h: the 300 Hz plant) */
        double tr = resonance_guard_cHz() / 100.0, g = guard_hz(), fin = status().freq_cHz / 100.0;
        printf(
            "  %s plant, stock image: ramp %.1f -> %.2f Hz (the peak) accepted under the set's guard %.2f Hz: "
            "highest applied %.2f Hz (%.2f %% of the peak), final %.2f Hz; tracked (or held) %.2f Hz (%+.2f %%), guard "
            "%.2f Hz; guard-limited %d\n",
            pc->name, f0, peak, stock_guard, fmax, 100 * fmax / peak, fin, tr, 100 * (tr / peak - 1), g,
            (reg().flags & REG_FLAG_GUARD_LIMITED) != 0);
        assert_true(g < stock_guard - 1.0); /* the guard is the feeder's, not the set's */
        assert_true(flagged && (reg().flags & REG_FLAG_GUARD_LIMITED));
        assert_true(fin < g && fin > g - 1.0); /* held at the tracked guard */
        /* (the highest applied may pass the final guard by what the ramp
         * ran ahead of the estimate settling: 0.11 Hz on the 280 Hz plant,
         * 0.51 Hz on the 300 Hz plant, whose estimate comes down from
         * 372 Hz at the ramp's start) */
        /* never at the resonance: the stock mapping's bias (a damping
         * other than the model's, resonance.h) puts the tracked value
         * up to +2.7 % off before commissioning (300 Hz plant, damping
         * x0.5): the guard at 97.6 % of the peak, not 95 % */
        assert_true(fmax < 0.98 * peak);
    } else {
        /* stiffer than the stock model: the set's guard refuses it outright */
        assert_int_equal(rc, FW_NEAR_RESONANCE);
        run_s(0.5);
        double tr = tracked_hz();
        int rc2 = set_drive(60, peak, 3000);
        printf("  %s plant, stock image: SetDrive ramp to the peak %.2f Hz refused %d (near-resonance) under the "
               "set's guard %.2f Hz; running at %.1f Hz: tracked %.2f Hz (%+.2f %%), guard %.2f Hz, the peak still "
               "refused %d\n",
               pc->name, peak, rc, stock_guard, status().freq_cHz / 100.0, tr, 100 * (tr / peak - 1), guard_hz(), rc2);
        /* (the stock mapping may find nothing this far below a feeder
         * lighter damped than the model: the 400 Hz plant; the set's
         * guard then stands, below the real resonance) */
        assert_int_equal(rc2, FW_NEAR_RESONANCE);
        assert_true(status().freq_cHz / 100.0 < 0.95 * peak);
    }
}

/* ---- commissioning ---- */

static commission_result comm; /* the last commissioning's */

static void commission(const plant_case *pc)
{
    boot(pc->file);
    assert_int_equal(set_param(CFG_FMAX_CHZ, FMAX_CHZ), 0);
    double peak = plant_peak_hz();
    commission_options o;
    commission_default_options(&o);
    commission_result r;
    char err[512];
    int rc = commission_sim(&o, &r, err, sizeof err);
    comm = r;
    if (rc) {
        fprintf(stderr, "commission_sim: %s\n", err);
    }
    assert_int_equal(rc, 0);
    double em = 100 * (r.measured_resonance_hz / peak - 1), ef = 100 * (r.fit.resonance_hz / peak - 1);
    printf("  %s plant: commissioned in %.2f s simulated (sweep %u points %.2f s, upload %u bytes %.2f s); FRF peak "
           "%.3f Hz, measured %.2f Hz (%+.3f %%), fitted %.3f Hz (%+.3f %%), stiffness x%.4f, moment x%.4f, damping "
           "x%.3f, residual %.2f %%; set 0x%08X at %u Hz tick, %d modes%s%s\n",
           pc->name, r.total_s, r.points, r.sweep_s, r.upload_bytes, r.upload_s, peak, r.measured_resonance_hz, em,
           r.fit.resonance_hz, ef, r.fit.fitted.leaf_stiffness_factor, r.fit.moment_factor, r.fit.damping_factor,
           100 * r.fit.residual_rms, r.set_id, r.tick_hz, r.modes, r.codegen_refused[0] ? " (refused: " : "",
           r.codegen_refused[0] ? r.codegen_refused : "");
    if (r.codegen_refused[0]) {
        printf("    )\n");
    }
    assert_true(fabs(em) < 0.5);
    assert_true(fabs(ef) < 0.5);
    assert_true(r.sweep_s < 15);
    assert_int_equal(r.tick_hz, control()->c->tick_hz);
    assert_int_equal(control()->c->resonance_cHz, lround(r.set_resonance_hz * 100));
    assert_int_equal(status().state, SUP_IDLE);
    /* the plant's real resonance, and just above the new guard: refused */
    assert_int_equal(set_drive(60, peak, 0), FW_NEAR_RESONANCE);
    assert_int_equal(set_drive(60, guard_hz() + 0.2, 0), FW_NEAR_RESONANCE);
}

/* ---- open loop ---- */

static void open_loop(const plant_case *pc, int sensor)
{
    assert_int_equal(set_param(CFG_SENSOR_MODE, sensor), 0);
    for (int k = 0; k < 2; k++) {
        assert_int_equal(set_drive(pc->ol_v[k], pc->ol_hz, 0), 0);
        assert_int_equal(enable(PROTO_RUN_START), 0);
        run_s(2.0);
        sim_figures f;
        sim_figures_over(1.0, &f);
        double ea = f.obs_amplitude / f.true_amplitude - 1;
        double dv = (f.est_speed - f.true_speed) * 1e3, tol = fmax(0.05 * f.true_speed * 1e3, 0.3);
        printf("  %s plant, open loop %s, %.0f V / %.0f Hz: amplitude true %.3f um, observer %+.3f %%; speed true "
               "%.3f mm/s, estimated %.3f (%+.3f mm/s, %+.2f %%)\n",
               pc->name, sensor ? "with the accelerometer" : "without it  ", pc->ol_v[k], pc->ol_hz,
               f.true_amplitude * 1e6, 100 * ea, f.true_speed * 1e3, f.est_speed * 1e3, dv,
               100 * dv / (f.true_speed * 1e3));
        assert_true(f.true_speed * 1e3 > 1.0); /* it moves the part */
        assert_true(fabs(ea) < 0.01);
        assert_true(fabs(dv) <= tol);
        assert_int_equal(status().faults & (SUP_FLAG_SENSOR_FAULT | SUP_FAULT_LATCHING), 0);
        stop_to_idle();
    }
    assert_int_equal(set_param(CFG_SENSOR_MODE, 1), 0);
}

/* ---- closed loop ---- */

static double true_speed(double window_s)
{
    sim_figures f;
    sim_figures_over(window_s, &f);
    return f.true_speed * 1e3;
}

static double worst_window(double target, double s, double *mean)
{
    double worst = 0, sum = 0;
    int n = (int)lround(s / 0.2);
    for (int i = 0; i < n; i++) {
        run_s(0.2);
        double v = true_speed(0.2);
        sum += v;
        worst = fmax(worst, fabs(v - target) / target);
    }
    *mean = sum / n;
    return worst;
}

static void at_250(const plant_case *pc)
{
    if (pc->at250 == AT250_REFUSED) {
        int rc = setpoint(PROTO_SET_SPEED, SPEED_MM_S, 250);
        printf("  %s plant: SetSpeed %.0f mm/s at 250 Hz refused %d (near-resonance: the guard is %.2f Hz)\n", pc->name,
               SPEED_MM_S, rc, guard_hz());
        assert_int_equal(rc, FW_NEAR_RESONANCE);
        assert_int_equal(reg().mode, REG_OPEN_LOOP);
    } else if (pc->at250 == AT250_SATURATED) {
        assert_int_equal(setpoint(PROTO_SET_SPEED, SPEED_MM_S, 250), 0);
        assert_int_equal(enable(PROTO_RUN_START), 0);
        run_s(1.5);
        double v = true_speed(0.5);
        printf("  %s plant: SetSpeed %.0f mm/s at 250 Hz: %.1f V (Vmax %.0f V), true speed %.2f mm/s, saturated %d\n",
               pc->name, SPEED_MM_S, status().voltage_dV / 10.0, cfg_get(CFG_VMAX_DV) / 10.0, v,
               (reg().flags & REG_FLAG_SATURATED) != 0);
        assert_true(reg().flags & REG_FLAG_SATURATED);
        assert_true(status().voltage_dV <= (uint32_t)cfg_get(CFG_VMAX_DV));
        assert_true(v < 0.95 * SPEED_MM_S);
        stop_to_idle();
    }
}

static void closed_loop(const plant_case *pc)
{
    at_250(pc);
    assert_int_equal(setpoint(PROTO_SET_SPEED, SPEED_MM_S, pc->cl_hz), 0);
    assert_int_equal(enable(PROTO_RUN_START), 0);
    double t = 1e9;
    for (double s = 0.05; s <= 1.0 + 1e-9; s += 0.05) {
        run_s(0.05);
        if (s >= 0.2 - 1e-9 && fabs(true_speed(0.2) - SPEED_MM_S) <= 0.05 * SPEED_MM_S) {
            t = s;
            break;
        }
    }
    double mean;
    double worst = worst_window(SPEED_MM_S, 1.0, &mean);
    printf("  %s plant: SetSpeed %.0f mm/s at %.0f Hz: reached in %.2f s, next second mean %.3f mm/s, worst 0.2 s "
           "window %.2f %%, %.1f V, flags 0x%x\n",
           pc->name, SPEED_MM_S, pc->cl_hz, t, mean, 100 * worst, status().voltage_dV / 10.0, reg().flags);
    assert_true(t <= 1.0);
    assert_true(worst < 0.05);
    assert_int_equal(reg().mode, REG_SPEED);
    assert_false(reg().flags & REG_FLAG_SATURATED);

    /* the plant 5 % stiffer over 2 s (100 steps of 0.05 %); the speed and
     * the tracked resonance followed at every 0.2 s window from its start */
    double worst_ramp = 0, worst_tr = 0, sum = 0;
    double p0 = plant_peak_hz();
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
        worst_ramp = fmax(worst_ramp, fabs(v - SPEED_MM_S) / SPEED_MM_S);
        double tr = tracked_hz(), pk = plant_peak_hz();
        worst_tr = fmax(worst_tr, fabs(tr / pk - 1));
    }
    double p1 = plant_peak_hz();
    printf("  %s plant: stiffness x1.05 over 2 s (peak %.2f -> %.2f Hz): speed mean %.3f mm/s, worst window %.2f %%; "
           "tracked %.2f Hz at the end, worst %.3f %% off the plant's peak; %.1f V\n",
           pc->name, p0, p1, sum / 12, 100 * worst_ramp, tracked_hz(), 100 * worst_tr, status().voltage_dV / 10.0);
    assert_true(worst_ramp < 0.05);
    /* 1 % on every plant. The stiff plants' sets hold 2 modes (codegen
     * leaves out the third, beyond the set's w format); far below a lightly
     * damped resonance the phase is small and the mapping ill-conditioned
     * (the 400 Hz plant at 280 Hz, 0.70 x its resonance: -1.8 %), so that
     * plant's loop runs at 300 Hz (0.75 x: 0.9 %). */
    double tr_tol = 0.01;
    if (comm.modes < sim_plant()->n) {
        printf("  %s plant: a %d-mode set on a %d-mode plant\n", pc->name, comm.modes, sim_plant()->n);
    }
    assert_true(worst_tr < tr_tol);
    sim_set_bus_sag(0.10);
    worst = worst_window(SPEED_MM_S, 1.0, &mean);
    printf("  %s plant: + 10 %% bus sag: mean %.3f mm/s, worst window %.2f %%, %.1f V, flags 0x%x\n", pc->name, mean,
           100 * worst, status().voltage_dV / 10.0, reg().flags);
    assert_true(worst < 0.05);
    assert_false(reg().flags & REG_FLAG_SATURATED);
    assert_int_equal(status().faults & SUP_FAULT_LATCHING, 0);
    stop_to_idle();
    sim_set_bus_sag(0);
    assert_int_equal(sim_set_stiffness(1.0), 0);

    assert_int_equal(setpoint(PROTO_SET_AMPLITUDE, AMP_UM, pc->cl_hz), 0);
    assert_int_equal(enable(PROTO_RUN_START), 0);
    run_s(1.0);
    double worst_a = 0;
    for (int i = 0; i < 5; i++) {
        run_s(0.2);
        sim_figures f;
        sim_figures_over(0.2, &f);
        worst_a = fmax(worst_a, fabs(f.true_amplitude * 1e6 - AMP_UM) / AMP_UM);
    }
    sim_figures f;
    sim_figures_over(1.0, &f);
    printf("  %s plant: SetAmplitude %.0f um at %.0f Hz: true %.4f um, worst 0.2 s window %.3f %%, %.1f V\n", pc->name,
           AMP_UM, pc->cl_hz, f.true_amplitude * 1e6, 100 * worst_a, status().voltage_dV / 10.0);
    assert_true(worst_a < 0.01);
    assert_int_equal(reg().mode, REG_AMPLITUDE);
    stop_to_idle();
}

static void check_plant(const plant_case *pc)
{
    stock_ramp(pc);
    commission(pc);
    open_loop(pc, 1);
    open_loop(pc, 0);
    closed_loop(pc);
}

static void test_260(void **state)
{
    (void)state;
    check_plant(&PLANTS[0]);
}
static void test_280(void **state)
{
    (void)state;
    check_plant(&PLANTS[1]);
}
static void test_300(void **state)
{
    (void)state;
    check_plant(&PLANTS[2]);
}
static void test_360(void **state)
{
    (void)state;
    check_plant(&PLANTS[3]);
}
static void test_400(void **state)
{
    (void)state;
    check_plant(&PLANTS[4]);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    /* COMMISSIONED_ONLY=test_300: one plant (while working on it) */
    if (getenv("COMMISSIONED_ONLY")) {
        cmocka_set_test_filter(getenv("COMMISSIONED_ONLY"));
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_260), cmocka_unit_test(test_280), cmocka_unit_test(test_300),
        cmocka_unit_test(test_360), cmocka_unit_test(test_400),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
