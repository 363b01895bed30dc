/* feeder_drive.c - the shipped image booted and driven: the boot through
 * the bootloader, the sine in the compare registers, the Status against
 * host-sim, a refused command, stop; a run from the booted board's
 * snapshot the same run twice; the over-current trip through the ADC and
 * the break latch. */
#include "tests/twin/twin_feeder.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <unicorn/unicorn.h>

#include "host-sim/hal/sim_hw.h"
#include "host-sim/plant/sim.h"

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

const struct CMUnitTest twin_feeder_drive[] = {
    cmocka_unit_test(test_boot_drive),
    cmocka_unit_test(test_snapshot_replays),
    cmocka_unit_test(test_overcurrent_break),
};
const size_t twin_feeder_drive_count = sizeof twin_feeder_drive / sizeof twin_feeder_drive[0];
