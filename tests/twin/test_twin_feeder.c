/* test_twin_feeder: the shipped stm32f405-feeder image (flash-all.hex:
 * the bootloader and slot A, the bytes OpenOCD writes) in the twin, every
 * exchange through the board's own bxCAN driver on the modelled bus, in
 * virtual time:
 *   - boot through the bootloader into slot A: the bootloader's Heartbeat
 *     (State 5) first, then the application's; the clock tree at 168 MHz
 *     from the PLL, VTOR at slot A's vectors, the node's bit rate from
 *     BTR equal to the bus's, Heartbeats every 100 ms from node 1;
 *   - info; 150 V / 250 Hz and start: TIM1's (and TIM8's) compare
 *     registers carry the sine, period after period (amplitude from the
 *     registers within 1 %, no sample off the fitted sine by more than 3
 *     counts: no phase jump, no missed tick); the Status against host-sim
 *     at the same point (amplitude 1 %, speed 2 %); stop; a refused
 *     SetDrive with the state unchanged;
 *   - the current at the ADC's rail for one PWM period: the supervisor
 *     trips (over-current) from that one sample and the comparator's break
 *     latches: the outputs stay off after the current is back, Enable is
 *     refused until ClearFaults;
 *   - node id 5 and vmax saved through the flash driver, kept over a
 *     BootCommand reset and a power cycle, the bootloader's and the
 *     application's Heartbeats from node 5;
 *   - a coefficient set uploaded (block transfer, target 1) and activated;
 *   - a firmware update (1.0.1) into slot B: the 128 KiB erase under the
 *     stretched watchdog, no frame resent, B on trial then confirmed;
 *     rollback to A;
 *   - the watchdog: the tick stopped (TIM1's trigger no longer reaching
 *     the ADC) and the watchdog starved both reset the board
 *     (IWDGRSTF), which reports it;
 *   - bus-off (every frame the node sends destroyed) recovered by itself
 *     (ABOM) and counted;
 *   - a crystal that never starts, a PLL that never locks; a flash erase
 *     error and stuck cells during a save and an update.
 * At the end the executed flash of every run is written for the coverage
 * report (TWIN_COVERAGE, default build/host/tests/twin/coverage.txt).
 *
 * Inputs: build/stm32f405-feeder/flash-all.hex and build/twin-v101/
 * (make test builds both). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <unicorn/unicorn.h>

#include "firmware/store/config.h"
#include "firmware/base/status.h"
#include "hal/hal_board.h"
#include "hal/hal_image.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "model/codegen.h"
#include "model/params.h"
#include "tests/twin/twin_host.h"

#define HEX            "build/stm32f405-feeder/flash-all.hex"
#define V101_B         "build/twin-v101/feeder-b.bin"
#define SLOT_A_VECTORS 0x08020200u

static uint8_t coverage[TWIN_FLASH_SIZE / 16];

static void keep_coverage(th *h)
{
    for (uint32_t a = TWIN_FLASH_BASE; a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE; a += 2) {
        if (twin_executed(h->t, a)) {
            uint32_t i = (a - TWIN_FLASH_BASE) / 2;
            coverage[i >> 3] |= (uint8_t)(1u << (i & 7u));
        }
    }
}

/* The booted board the scenarios that start from one share: powered on
 * and booted once (the bootloader's 300 ms window, the JUMP reset, the
 * slot's CRC at 16 MHz, the application's start: its first Heartbeat),
 * then for each scenario restored from the snapshot taken there (the
 * CPU's context, the memories, every model, the plant; th_save), so each
 * starts from the same booted board, whatever the one before it did
 * (test_snapshot_replays shows a run from the snapshot is the same run
 * twice). test_boot_drive and the clock tests power on boards of their
 * own: they check the boot itself. */
static th *booted;
static th_snapshot *booted_at;

static void done(th *h)
{
    keep_coverage(h);
    if (h != booted) {
        th_free(h);
    }
}

static th *boot(void)
{
    if (booted_at) {
        assert_int_equal(th_restore(booted, booted_at), 0);
        return booted;
    }
    th *h = th_new(HEX, NULL);
    assert_non_null(h);
    proto_msg hb;
    bool app = false;
    for (int i = 0; i < 20 && !app; i++) {
        app = th_wait(h, PROTO_HEARTBEAT, 0.1, &hb) && hb.u.heartbeat.state != PROTO_HB_STATE_BOOTLOADER;
    }
    assert_true(app);
    booted = h;
    booted_at = th_save(h);
    assert_non_null(booted_at);
    return h;
}

static int32_t heartbeat_faults(th *h)
{
    proto_msg m;
    th_drain(h);
    if (!th_wait(h, PROTO_HEARTBEAT, 0.5, &m)) {
        return -1;
    }
    return m.u.heartbeat.faults;
}

static void set_drive(th *h, unsigned dv, unsigned chz)
{
    proto_msg m = {.cmd = PROTO_SET_DRIVE, .u.set_drive = {.voltage_dV = (uint16_t)dv, .freq_cHz = (uint16_t)chz}};
    assert_int_equal(th_command(h, &m, 0.5), 0);
}

static int enable(th *h, unsigned run, bool clear)
{
    proto_msg m = {.cmd = PROTO_ENABLE, .u.enable = {.run = (uint8_t)run, .clear_faults = clear}};
    return th_command(h, &m, 0.5);
}

static int set_param(th *h, uint8_t index, int32_t value)
{
    return th_set_param(h, index, value);
}

/* ---- boot, drive, host-sim, stop, reject ---- */

/* host-sim at the same point: the same commands through its CAN queue,
 * the Status after the same time running. */
static void host_sim_status(double run_s, proto_status *out)
{
    sim_options o;
    sim_default_options(&o);
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);
    proto_msg m[3] = {
        {.cmd = PROTO_SET_PARAM, .node = 1, .u.param = {.index = CFG_CMD_TIMEOUT_MS, .value = 0}},
        {.cmd = PROTO_SET_DRIVE, .node = 1, .u.set_drive = {.voltage_dV = 1500, .freq_cHz = 25000}},
        {.cmd = PROTO_ENABLE, .node = 1, .u.enable = {.run = 1}},
    };
    for (int i = 0; i < 3; i++) {
        hal_can_frame f;
        assert_int_equal(proto_encode(&m[i], &f), 0);
        assert_true(sim_can_inject(&f));
        sim_run(400); /* 10 ms */
    }
    sim_run((uint64_t)(run_s * 40000));
    hal_can_frame f;
    while (sim_can_collect(&f)) {
    }
    proto_msg q = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = 1, .u.hb_request = {.status = 1}};
    assert_int_equal(proto_encode(&q, &f), 0);
    assert_true(sim_can_inject(&f));
    bool got = false;
    for (int k = 0; k < 100 && !got; k++) {
        sim_run(40);
        while (sim_can_collect(&f)) {
            proto_msg r;
            if (proto_decode(&f, &r) == FW_OK && r.cmd == PROTO_STATUS) {
                *out = r.u.status;
                got = true;
            }
        }
    }
    assert_true(got);
}

static void test_boot_drive(void **state)
{
    (void)state;
    th *h = th_new(HEX, NULL);
    assert_non_null(h);
    /* the bootloader speaks first: State 5 from node 1 */
    proto_msg hb;
    assert_true(th_wait(h, PROTO_HEARTBEAT, 0.2, &hb));
    assert_int_equal(hb.u.heartbeat.state, PROTO_HB_STATE_BOOTLOADER);
    double boot_hb = (double)h->rx_t[0] / (double)TWIN_TU_HZ;
    (void)boot_hb;
    /* then the application */
    bool app = false;
    for (int i = 0; i < 20 && !app; i++) {
        app = th_wait(h, PROTO_HEARTBEAT, 0.2, &hb) && hb.u.heartbeat.state != PROTO_HB_STATE_BOOTLOADER;
    }
    assert_true(app);
    printf("  the application's first Heartbeat at %.3f s\n", th_seconds(h));
    twin_mcu *m = h->m;
    assert_int_equal(m->clk.hclk, 168000000u);
    assert_int_equal((m->rcc.cfgr >> 2) & 3u, 2u);           /* SWS: PLL */
    assert_int_equal(m->rcc.pllcfgr & (1u << 22), 1u << 22); /* from the HSE */
    assert_int_equal(m->core.vtor, SLOT_A_VECTORS);
    assert_int_equal(twin_can_node_bitrate(m), 500000u);
    assert_int_equal(m->can.bus_bitrate, 500000u);
    assert_int_equal(m->fl.acr & 7u, 5u);
    /* Heartbeats every 100 ms from node 1 */
    th_drain(h);
    assert_true(th_run(h, 1.0));
    unsigned n = th_count(h, PROTO_HEARTBEAT);
    assert_in_range(n, 9, 11);

    /* DeviceInfo: the application, its tick, the board id */
    proto_info info;
    assert_true(th_info(h, PROTO_INFO_IDENTITY, &info));
    assert_int_equal(info.p.identity.tick_hz, 40000u);
    assert_int_equal(info.p.identity.board_id, HAL_IMAGE_BOARD_STM32F405_FEEDER);
    assert_int_equal(info.p.identity.mode, PROTO_MODE_APPLICATION);
    assert_true(th_info(h, PROTO_INFO_BOARD_A, &info));
    assert_memory_equal(info.p.text, "stm32f4", 7);

    assert_int_equal(set_param(h, CFG_CMD_TIMEOUT_MS, 0), 0);
    set_drive(h, 1500, 25000);
    assert_int_equal(enable(h, 1, false), 0);
    const double run_s = 1.5;
    assert_true(th_run(h, run_s - 0.2));
    /* the registers, period after period */
    static twin_period p[8192];
    twin_board_periods_forget(h->b);
    assert_true(th_run(h, 0.02));
    unsigned np = twin_board_periods(h->b, p, 8192);
    assert_true(np >= 790);
    double w = 2 * M_PI * 250.0 / 40000.0;
    double s11 = 0, s12 = 0, s13 = 0, s22 = 0, s23 = 0, s33 = 0, y1 = 0, y2 = 0, y3 = 0;
    for (unsigned k = 0; k < np; k++) {
        double d = ((double)p[k].ccr[0][0] - (double)p[k].ccr[0][1]) / (double)p[k].arr;
        double a = sin(w * k), b = cos(w * k);
        s11 += a * a;
        s12 += a * b;
        s13 += a;
        s22 += b * b;
        s23 += b;
        s33 += 1;
        y1 += a * d;
        y2 += b * d;
        y3 += d;
        /* beam 1 on TIM8 in phase with beam 0 */
        assert_int_equal(p[k].ccr[1][0], p[k].ccr[0][0]);
        assert_int_equal(p[k].ccr[1][1], p[k].ccr[0][1]);
        assert_true(p[k].driven[0] && p[k].driven[1]);
    }
    /* least squares for d = A sin + B cos + C (3x3, Cramer) */
    double det = s11 * (s22 * s33 - s23 * s23) - s12 * (s12 * s33 - s23 * s13) + s13 * (s12 * s23 - s22 * s13);
    double A = (y1 * (s22 * s33 - s23 * s23) - s12 * (y2 * s33 - s23 * y3) + s13 * (y2 * s23 - s22 * y3)) / det;
    double B = (s11 * (y2 * s33 - s23 * y3) - y1 * (s12 * s33 - s23 * s13) + s13 * (s12 * y3 - y2 * s13)) / det;
    double C = (s11 * (s22 * y3 - y2 * s23) - s12 * (s12 * y3 - y2 * s13) + y1 * (s12 * s23 - s22 * s13)) / det;
    double amp = sqrt(A * A + B * B), worst = 0;
    for (unsigned k = 0; k < np; k++) {
        double d = ((double)p[k].ccr[0][0] - (double)p[k].ccr[0][1]) / (double)p[k].arr;
        double e = fabs(d - (A * sin(w * k) + B * cos(w * k) + C)) * (double)p[k].arr;
        if (e > worst) {
            worst = e;
        }
    }
    double bus = plant_bus_V(twin_board_plant(h->b));
    printf("  TIM1 compare registers over %u periods: duty difference %.4f (150 V on a %.1f V bus: %.4f), "
           "offset %.5f, worst sample %.2f counts off the sine\n",
           np, amp, bus, 150.0 / bus, C, worst);
    assert_true(fabs(amp - 150.0 / bus) / (150.0 / bus) < 0.01);
    assert_true(worst <= 3.0);
    assert_true(fabs(C) < 0.002);

    proto_status st = {0}, ref = {0};
    assert_true(th_status(h, &st));
    host_sim_status(run_s, &ref);
    printf("  Status: %.1f V %.2f Hz amplitude %.2f um speed %.2f mm/s; host-sim %.2f um %.2f mm/s\n",
           st.voltage_dV / 10.0, st.freq_cHz / 100.0, st.amplitude_cum / 100.0, st.speed_cmm_s / 100.0,
           ref.amplitude_cum / 100.0, ref.speed_cmm_s / 100.0);
    assert_int_equal(st.voltage_dV, 1500);
    assert_int_equal(st.freq_cHz, 25000);
    assert_true(fabs((double)st.amplitude_cum - ref.amplitude_cum) <= 0.01 * ref.amplitude_cum);
    assert_true(fabs((double)st.speed_cmm_s - ref.speed_cmm_s) <= 0.02 * ref.speed_cmm_s);

    /* a refused command changes nothing: 400 V is above vmax */
    proto_msg bad = {.cmd = PROTO_SET_DRIVE, .u.set_drive = {.voltage_dV = 4000, .freq_cHz = 25000}};
    assert_int_equal(th_command(h, &bad, 0.5), FW_OUT_OF_RANGE);
    assert_true(th_status(h, &st));
    assert_int_equal(st.voltage_dV, 1500);
    assert_int_equal(st.freq_cHz, 25000);

    /* stop: ramps down, the outputs off */
    assert_int_equal(enable(h, 0, false), 0);
    assert_true(th_run(h, 0.5));
    assert_true(th_status(h, &st));
    assert_int_equal(st.voltage_dV, 0);
    assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
    assert_int_equal(m->tim8.bdtr & (1u << 15), 0u);
    printf("  dead time at the pins %.0f ns (the board's minimum %u ns)\n", twin_board_dead_ns(h->b), 500u);
    assert_true(twin_board_dead_ns(h->b) >= 500.0);
    assert_true(twin_board_max_beam_diff(h->b) < 1e-9);
    done(h);
}

/* ---- the supervisor through the ADC, the break latch ---- */

static void test_overcurrent_break(void **state)
{
    (void)state;
    th *h = boot();
    twin_mcu *m = h->m;
    assert_int_equal(set_param(h, CFG_CMD_TIMEOUT_MS, 0), 0);
    set_drive(h, 1500, 25000);
    assert_int_equal(enable(h, 1, false), 0);
    assert_true(th_run(h, 0.3));
    assert_int_equal(heartbeat_faults(h) & (SUP_FAULT_OVERCURRENT | SUP_FAULT_BREAK), 0);
    /* 2 A for one PWM period: the ADC's rail (1.65 A) and past the
     * comparator's 1.5 A */
    static twin_period p[64];
    twin_board_periods_forget(h->b);
    twin_board_set_overcurrent(h->b, 2.0);
    uint64_t start = twin_board_period_count(h->b);
    while (twin_board_period_count(h->b) == start) {
        assert_true(th_run(h, 0.00001));
    }
    twin_board_set_overcurrent(h->b, 0.0);
    assert_true(th_run(h, 0.002));
    unsigned n = twin_board_periods(h->b, p, 64);
    unsigned rail = n;
    for (unsigned k = 0; k < n; k++) {
        if (p[k].adc_current == 4095) {
            rail = k;
            break;
        }
    }
    assert_true(rail < n);
    assert_true(rail + 1 < n);
    assert_int_equal(p[rail + 1].adc_current != 4095, 1); /* one sample at the rail only */
    /* the break latched in hardware: MOE off from that period on */
    assert_true(p[rail + 1].moe_frac[0] == 0 && p[rail + 1].moe_frac[1] == 0);
    assert_true(m->tim1.sr & (1u << 7));
    assert_true(m->tim8.sr & (1u << 7));
    assert_true(th_run(h, 0.2));
    assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
    int32_t f = heartbeat_faults(h);
    printf("  Heartbeat faults after one period at the rail: 0x%04X\n", (unsigned)f);
    assert_true(f & SUP_FAULT_OVERCURRENT); /* the supervisor, from the one sample */
    assert_true(f & SUP_FAULT_BREAK);       /* the comparator's latch */
    /* latched: the outputs stay off, Enable refused until ClearFaults */
    assert_int_equal(enable(h, 1, false), FW_FAULT_ACTIVE);
    assert_int_equal(m->tim1.bdtr & (1u << 15), 0u);
    assert_int_equal(enable(h, 0, true), 0);
    assert_true(th_run(h, 0.1));
    assert_int_equal(heartbeat_faults(h) & (SUP_FAULT_OVERCURRENT | SUP_FAULT_BREAK), 0);
    assert_int_equal(m->tim1.sr & (1u << 7), 0u);
    set_drive(h, 1500, 25000);
    assert_int_equal(enable(h, 1, false), 0);
    assert_true(th_run(h, 0.2));
    assert_true(m->tim1.bdtr & (1u << 15));
    done(h);
}

/* ---- the configuration through the flash driver ---- */

static bool heartbeat_from(th *h, unsigned node, unsigned state_is_boot, double within)
{
    unsigned old = h->node;
    h->node = node;
    proto_msg hb;
    bool ok = false;
    twin_time end = twin_now(h->t) + (twin_time)(within * (double)TWIN_TU_HZ);
    while (!ok && twin_now(h->t) < end && th_wait(h, PROTO_HEARTBEAT, within, &hb)) {
        ok = (hb.u.heartbeat.state == PROTO_HB_STATE_BOOTLOADER) == (state_is_boot != 0);
    }
    h->node = old;
    return ok;
}

/* After a reset (or a command that resets): the bootloader's Heartbeat
 * from h->node, then the application's, within the time given (the
 * frames before forgotten): a scenario waits for the board to be up,
 * never runs past it. */
static bool app_started(th *h, double within)
{
    th_drain(h);
    twin_time end = twin_now(h->t) + (twin_time)(within * (double)TWIN_TU_HZ);
    if (!heartbeat_from(h, h->node, 1, within) || twin_now(h->t) >= end) {
        return false;
    }
    return heartbeat_from(h, h->node, 0, (double)(end - twin_now(h->t)) / (double)TWIN_TU_HZ);
}

static void test_config_survives_reset(void **state)
{
    (void)state;
    th *h = boot();
    assert_int_equal(set_param(h, CFG_VMAX_DV, 2000), 0);
    assert_int_equal(set_param(h, CFG_NODE_ID, 5), 0);
    proto_msg save = {.cmd = PROTO_CONFIG_COMMAND, .u.action = PROTO_ACTION_SAVE};
    unsigned erases = h->m->fl.erases[1] + h->m->fl.erases[2];
    /* the node id applies after a reset; the save answers from node 1 */
    assert_int_equal(th_command(h, &save, 1.0), 0);
    assert_int_equal(h->m->fl.erases[1] + h->m->fl.erases[2], erases + 1); /* one of the two slots */
    /* BootCommand Reset: the bootloader, then the application, from node 5 */
    proto_msg rst = {.cmd = PROTO_BOOT_COMMAND, .u.action = 1};
    assert_int_equal(th_command(h, &rst, 0.5), 0);
    th_drain(h);
    assert_true(heartbeat_from(h, 5, 1, 0.3));
    assert_true(heartbeat_from(h, 5, 0, 1.0));
    h->node = 5;
    int32_t v = 0;
    assert_true(th_get_param(h, CFG_VMAX_DV, &v));
    assert_int_equal(v, 2000);
    assert_true((heartbeat_faults(h) & SUP_FLAG_CONFIG_RESET) == 0);
    /* a power cycle: the flash keeps it */
    twin_power_on(h->t);
    th_drain(h);
    assert_true(heartbeat_from(h, 5, 1, 0.3));
    assert_true(heartbeat_from(h, 5, 0, 1.0));
    assert_true(th_get_param(h, CFG_VMAX_DV, &v));
    assert_int_equal(v, 2000);
    proto_diag d;
    assert_true(th_diag(h, PROTO_DIAG_RESET, &d));
    assert_int_equal(d.p.reset.cause, HAL_RESET_POWER_ON);
    /* an erase error on both configuration sectors: the save is refused,
     * the stored configuration stays */
    assert_int_equal(set_param(h, CFG_VMAX_DV, 1800), 0);
    h->m->faults.erase_error_sectors = (1u << 1) | (1u << 2);
    int r1 = th_command(h, &save, 1.0);
    h->m->faults.erase_error_sectors = 0;
    printf("  a save with both configuration sectors failing to erase: reason %d (9 = Storage)\n", r1);
    assert_int_equal(r1, FW_STORAGE);
    twin_power_on(h->t);
    th_drain(h);
    assert_true(heartbeat_from(h, 5, 0, 1.5));
    assert_true(th_get_param(h, CFG_VMAX_DV, &v));
    printf("  vmax after the failed save and a power cycle: %d (0.1 V)\n", (int)v);
    assert_int_equal(v, 2000);
    done(h);
}

/* ---- a coefficient set ---- */

static void test_coeff_set(void **state)
{
    (void)state;
    feeder_params fp;
    char err[256];
    assert_int_equal(feeder_params_load("tests/params/plant-stiffer-5pct.ini", &fp, err, sizeof err), 0);
    codegen_options o;
    codegen_default_options(&o);
    static codegen_coeffs c;
    assert_int_equal(codegen_compute(&fp, &o, &c, NULL, err, sizeof err), 0);
    static uint8_t blob[CG_BLOB_BYTES];
    uint32_t id = codegen_blob(&c, 1, 0x00C0FFEEu, blob);
    th *h = boot();
    xfer_result r;
    assert_int_equal(th_upload(h, 1, blob, sizeof blob, &r), XFER_OK);
    printf("  coefficient set: %s\n", r.msg);
    proto_msg use = {.cmd = PROTO_CONFIG_COMMAND, .u.action = PROTO_ACTION_USE_STORED_COEFFS};
    assert_int_equal(th_command(h, &use, 2.0), 0);
    proto_info info;
    assert_true(th_info(h, PROTO_INFO_SET, &info));
    assert_true(info.p.set.flags & PROTO_SET_STORED);
    assert_int_equal(info.p.set.set_id, id);
    assert_true(th_info(h, PROTO_INFO_SET_CRC, &info));
    assert_int_equal(info.p.set_crc.resonance_cHz, (uint32_t)c.resonance_cHz);
    /* it runs from flash after a reset too */
    twin_power_on(h->t);
    assert_true(app_started(h, 1.0));
    assert_true(th_info(h, PROTO_INFO_SET, &info));
    assert_true(info.p.set.flags & PROTO_SET_STORED);
    assert_int_equal(info.p.set.set_id, id);
    done(h);
}

/* ---- a firmware update into slot B, confirmed, rolled back ---- */

static uint8_t *read_file(const char *path, uint32_t *len)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static uint8_t buf[TWIN_FLASH_SIZE];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    *len = (uint32_t)n;
    return buf;
}

static bool slot(th *h, unsigned page, proto_info *info)
{
    return th_info(h, (uint8_t)page, info);
}

static void test_update_rollback(void **state)
{
    (void)state;
    uint32_t len;
    uint8_t *img = read_file(V101_B, &len);
    th *h = boot();
    twin_mcu *m = h->m;
    unsigned reconfigs = m->iwdg.reconfigs;
    uint32_t normal_us = twin_iwdg_timeout_us(m);
    xfer_result r;
    assert_int_equal(th_upload(h, 2, img, len, &r), XFER_OK);
    printf("  update: %s; 128 KiB erase %.3f s\n", r.msg,
           (double)(m->fl.last_erase_end - m->fl.last_erase_start) / (double)TWIN_TU_HZ);
    assert_int_equal(r.resends, 0u);
    assert_int_equal(m->fl.last_erase_sector, 6u);
    /* the watchdog stretched around the erase (stm32f4_watchdog_stretch):
     * at least the erase's time, and back to its own timeout after it */
    double erase_s = (double)(m->fl.last_erase_end - m->fl.last_erase_start) / (double)TWIN_TU_HZ;
    printf("  IWDG: %.3f s normally, %.3f s at most during the update (%u reconfigurations)\n", normal_us * 1e-6,
           m->iwdg.max_timeout_us * 1e-6, m->iwdg.reconfigs - reconfigs);
    assert_true(m->iwdg.max_timeout_us * 1e-6 > erase_s);
    assert_true(m->iwdg.reconfigs - reconfigs >= 2);
    assert_int_equal(twin_iwdg_timeout_us(m), normal_us);
    assert_int_equal(m->resets[TWIN_RESET_IWDG], 0u);
    proto_info info;
    assert_true(slot(h, PROTO_INFO_SLOT_B, &info));
    assert_int_equal(info.p.slot.flags & PROTO_SLOT_STATE_MASK, HAL_IMAGE_PENDING);
    /* reset: the bootloader starts B on trial, B confirms itself once it
     * has run 0.5 s and heard a command */
    proto_msg rst = {.cmd = PROTO_BOOT_COMMAND, .u.action = 1};
    assert_int_equal(th_command(h, &rst, 0.5), 0);
    assert_true(app_started(h, 1.2));
    assert_int_equal(m->core.vtor, 0x08040200u);
    assert_true(th_info(h, PROTO_INFO_VERSION_A, &info)); /* a command heard */
    assert_memory_equal(info.p.text, "1.0.1", 5);
    assert_true(th_run(h, 0.8));
    assert_true(slot(h, PROTO_INFO_SLOT_B, &info));
    assert_int_equal(info.p.slot.flags & PROTO_SLOT_STATE_MASK, HAL_IMAGE_CONFIRMED);
    assert_true(info.p.slot.flags & PROTO_SLOT_RUNNING);
    /* rollback: A again */
    proto_msg rb = {.cmd = PROTO_BOOT_COMMAND, .u.action = 3};
    assert_int_equal(th_command(h, &rb, 0.5), 0);
    assert_true(app_started(h, 1.2));
    assert_int_equal(m->core.vtor, SLOT_A_VECTORS);
    assert_true(th_info(h, PROTO_INFO_VERSION_A, &info));
    assert_memory_equal(info.p.text, "0.0.0-d", 7);
    assert_true(slot(h, PROTO_INFO_SLOT_A, &info));
    assert_true(info.p.slot.flags & PROTO_SLOT_RUNNING);
    assert_int_equal(m->resets[TWIN_RESET_IWDG], 0u);
    done(h);
}

static void test_update_flash_errors(void **state)
{
    (void)state;
    uint32_t len;
    uint8_t *img = read_file(V101_B, &len);
    th *h = boot();
    twin_mcu *m = h->m;
    xfer_result r;
    /* the slot's erase refused (WRPERR) */
    m->faults.erase_error_sectors = 1u << 6;
    xfer_status s = th_upload(h, 2, img, len, &r);
    printf("  erase error: %s\n", r.msg);
    assert_int_equal(s, XFER_FAILED);
    m->faults.erase_error_sectors = 0;
    /* a word that does not take its value: the writer's read-back */
    m->faults.program_error_addr = 0x08040000u + 0x2000u;
    s = th_upload(h, 2, img, len, &r);
    printf("  stuck cells: %s\n", r.msg);
    assert_int_equal(s, XFER_FAILED);
    m->faults.program_error_addr = 0;
    proto_info info;
    assert_true(slot(h, PROTO_INFO_SLOT_B, &info));
    assert_true((info.p.slot.flags & PROTO_SLOT_STATE_MASK) != HAL_IMAGE_PENDING);
    /* A still runs and still boots */
    twin_power_on(h->t);
    assert_true(app_started(h, 1.0));
    assert_int_equal(m->core.vtor, SLOT_A_VECTORS);
    assert_true(slot(h, PROTO_INFO_SLOT_A, &info));
    assert_true(info.p.slot.flags & PROTO_SLOT_RUNNING);
    done(h);
}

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

/* ---- an update through the bootloader ---- */

static void test_bootloader_update(void **state)
{
    (void)state;
    uint32_t len;
    uint8_t *img = read_file(V101_B, &len);
    th *h = boot();
    twin_mcu *m = h->m;
    proto_msg stay = {.cmd = PROTO_BOOT_COMMAND, .u.action = 2};
    assert_int_equal(th_command(h, &stay, 0.5), 0);
    assert_true(th_run(h, 0.8));
    /* it stays: Heartbeats of the bootloader well past its 300 ms window */
    th_drain(h);
    proto_msg hb;
    assert_true(th_wait(h, PROTO_HEARTBEAT, 0.3, &hb));
    assert_int_equal(hb.u.heartbeat.state, PROTO_HB_STATE_BOOTLOADER);
    proto_info info;
    assert_true(th_info(h, PROTO_INFO_IDENTITY, &info));
    assert_int_equal(info.p.identity.mode, PROTO_MODE_BOOTLOADER);
    assert_true(th_info(h, PROTO_INFO_BOARD_A, &info));
    assert_memory_equal(info.p.text, "stm32f4", 7);
    /* the application's commands are not the bootloader's */
    proto_msg sd = {.cmd = PROTO_SET_DRIVE, .u.set_drive = {.voltage_dV = 1500, .freq_cHz = 25000}};
    assert_int_equal(th_command(h, &sd, 0.5), FW_WRONG_STATE);
    xfer_result r;
    /* a refused erase first: the bootloader's writer gives up and aborts */
    m->faults.erase_error_sectors = 1u << 6;
    assert_int_equal(th_upload(h, 2, img, len, &r), XFER_FAILED);
    m->faults.erase_error_sectors = 0;
    /* a bus-off in the bootloader: it recovers and stays */
    m->faults.can_tx_errors = true;
    assert_true(th_run(h, 0.12));
    m->faults.can_tx_errors = false;
    assert_true(m->can.bus_off_events >= 1);
    assert_true(th_wait(h, PROTO_HEARTBEAT, 0.3, &hb));
    assert_int_equal(hb.u.heartbeat.state, PROTO_HB_STATE_BOOTLOADER);
    assert_int_equal(th_upload(h, 2, img, len, &r), XFER_OK);
    printf("  through the bootloader: %s\n", r.msg);
    assert_true(slot(h, PROTO_INFO_SLOT_B, &info));
    assert_int_equal(info.p.slot.flags & PROTO_SLOT_STATE_MASK, HAL_IMAGE_PENDING);
    proto_msg boot_cmd = {.cmd = PROTO_BOOT_COMMAND, .u.action = 4};
    assert_int_equal(th_command(h, &boot_cmd, 0.5), 0);
    assert_true(app_started(h, 1.0));
    assert_int_equal(m->core.vtor, 0x08040200u);
    assert_true(th_info(h, PROTO_INFO_VERSION_A, &info));
    assert_memory_equal(info.p.text, "1.0.1", 5);
    assert_true(th_run(h, 0.8));
    assert_true(slot(h, PROTO_INFO_SLOT_B, &info));
    assert_int_equal(info.p.slot.flags & PROTO_SLOT_STATE_MASK, HAL_IMAGE_CONFIRMED);
    done(h);
}

/* ---- the snapshot: a run from it is the same run ---- */

typedef struct {
    twin_time now;
    uint64_t cycles, instructions, periods;
    uint32_t regs[17];
    uint32_t sram_crc, flash_crc;
    unsigned frames;
    double part_x;
} fingerprint;

static uint32_t crc_of(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) {
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
        }
    }
    return ~c;
}

/* From the booted board: a saved parameter (the flash erased and
 * programmed), 150 V / 250 Hz for 0.2 s, stop; the state at the end. */
static void scenario(th *h, fingerprint *fp)
{
    assert_int_equal(set_param(h, CFG_VMAX_DV, 2500), 0);
    proto_msg save = {.cmd = PROTO_CONFIG_COMMAND, .u.action = PROTO_ACTION_SAVE};
    assert_int_equal(th_command(h, &save, 1.0), 0);
    assert_int_equal(set_param(h, CFG_CMD_TIMEOUT_MS, 0), 0);
    set_drive(h, 1500, 25000);
    assert_int_equal(enable(h, 1, false), 0);
    assert_true(th_run(h, 0.2));
    assert_int_equal(enable(h, 0, false), 0);
    assert_true(th_run(h, 0.05));
    static const int regs[17] = {
        UC_ARM_REG_R0,  UC_ARM_REG_R1,  UC_ARM_REG_R2,      UC_ARM_REG_R3,   UC_ARM_REG_R4,  UC_ARM_REG_R5,
        UC_ARM_REG_R6,  UC_ARM_REG_R7,  UC_ARM_REG_R8,      UC_ARM_REG_R9,   UC_ARM_REG_R10, UC_ARM_REG_R11,
        UC_ARM_REG_R12, UC_ARM_REG_MSP, UC_ARM_REG_PRIMASK, UC_ARM_REG_XPSR, UC_ARM_REG_PC,
    };
    memset(fp, 0, sizeof *fp);
    fp->now = twin_now(h->t);
    fp->cycles = h->m->cycles;
    fp->instructions = twin_get_stats(h->t)->instructions;
    fp->periods = twin_board_period_count(h->b);
    for (int i = 0; i < 17; i++) {
        fp->regs[i] = twin_reg(h->t, regs[i]);
    }
    fp->sram_crc = crc_of(h->m->sram, TWIN_SRAM_SIZE);
    fp->flash_crc = crc_of(h->m->flash, TWIN_FLASH_SIZE);
    fp->frames = h->m->can.frames_tx;
    fp->part_x = plant_part_x(twin_board_plant(h->b));
}

static void test_snapshot_replays(void **state)
{
    (void)state;
    th *h = boot();
    uint32_t flash0 = crc_of(h->m->flash, TWIN_FLASH_SIZE);
    fingerprint a, b;
    scenario(h, &a);
    assert_true(a.flash_crc != flash0); /* the save changed the flash */
    h = boot();
    assert_int_equal(crc_of(h->m->flash, TWIN_FLASH_SIZE), flash0);
    scenario(h, &b);
    printf("  twice from the snapshot: %.6f s, %llu cycles, %llu instructions, %llu PWM periods, %u frames, "
           "SRAM CRC 0x%08x, flash CRC 0x%08x\n",
           (double)a.now / (double)TWIN_TU_HZ, (unsigned long long)a.cycles, (unsigned long long)a.instructions,
           (unsigned long long)a.periods, a.frames, a.sram_crc, a.flash_crc);
    assert_true(a.now == b.now);
    assert_true(a.cycles == b.cycles);
    assert_true(a.instructions == b.instructions);
    assert_true(a.periods == b.periods);
    assert_memory_equal(a.regs, b.regs, sizeof a.regs);
    assert_int_equal(a.sram_crc, b.sram_crc);
    assert_int_equal(a.flash_crc, b.flash_crc);
    assert_int_equal(a.frames, b.frames);
    assert_true(a.part_x == b.part_x);
    done(h);
}

static int write_coverage(void **state)
{
    (void)state;
    th_snapshot_free(booted_at);
    th_free(booted);
    booted_at = NULL;
    booted = NULL;
    const char *path = getenv("TWIN_COVERAGE");
    if (!path) {
        path = "build/host/tests/twin/coverage.txt";
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        return 0;
    }
    bool in = false;
    uint32_t start = 0;
    for (uint32_t a = TWIN_FLASH_BASE; a <= TWIN_FLASH_BASE + TWIN_FLASH_SIZE; a += 2) {
        uint32_t i = (a - TWIN_FLASH_BASE) / 2;
        bool e = a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE && ((coverage[i >> 3] >> (i & 7u)) & 1u);
        if (e && !in) {
            start = a;
            in = true;
        } else if (!e && in) {
            fprintf(f, "0x%08X 0x%08X\n", start, a);
            in = false;
        }
    }
    fclose(f);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_boot_drive),
        cmocka_unit_test(test_snapshot_replays),
        cmocka_unit_test(test_overcurrent_break),
        cmocka_unit_test(test_config_survives_reset),
        cmocka_unit_test(test_coeff_set),
        cmocka_unit_test(test_update_rollback),
        cmocka_unit_test(test_update_flash_errors),
        cmocka_unit_test(test_watchdog),
        cmocka_unit_test(test_bus_off),
        cmocka_unit_test(test_clock_fallbacks),
        cmocka_unit_test(test_crystal_failure),
        cmocka_unit_test(test_bootloader_update),
    };
    if (getenv("TWIN_TEST")) {
        cmocka_set_test_filter(getenv("TWIN_TEST")); /* one test by name (a pattern) */
    }
    return cmocka_run_group_tests(tests, NULL, write_coverage);
}
