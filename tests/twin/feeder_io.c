/* feeder_io.c - the machine's I/O on the shipped image: the unique id
 * read from the chip's UID words; the EXTI driver's edges on all five
 * input vectors, queued with TIM2's microsecond and drained by the main
 * loop; the ready output through a fault and ClearFaults. */
#include "tests/twin/twin_feeder.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hal/hal_io.h"

#define APP_ELF "build/stm32f405-feeder/feeder.elf"

/* ---- the machine's I/O: the EXTI driver and the outputs ---- */

/* A static's address in the application (its ELF's symbol table): NAME,
 * or NAME.lto_priv.N where LTO's partitioning made it one (which happens
 * as the image's other code changes). */
static uint32_t app_symbol(const char *name)
{
    char cmd[256], line[256];
    snprintf(cmd, sizeof cmd, "arm-none-eabi-nm %s", APP_ELF);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    uint32_t addr = 0;
    while (fgets(line, sizeof line, p)) {
        unsigned long a;
        char kind, sym[128];
        /* the name, or the name LTO gives a static it moves between its
         * partitions ("Q.lto_priv.0"): which, the image's layout decides */
        size_t len = strlen(name);
        if (sscanf(line, "%lx %c %127s", &a, &kind, sym) == 3 && !strncmp(sym, name, len) &&
            (sym[len] == 0 || !strncmp(sym + len, ".lto_priv.", 10))) {
            addr = (uint32_t)a;
        }
    }
    pclose(p);
    assert_true(addr != 0);
    return addr;
}

static uint32_t sram32(twin_mcu *m, uint32_t addr)
{
    uint32_t v;
    memcpy(&v, m->sram + (addr - TWIN_SRAM_BASE), 4);
    return v;
}

/* The reference board's I/O driver on the twin's EXTI and GPIO: the
 * ready output on once the application supervises, off at a fault, on
 * after ClearFaults; the hopper off; a part at the track-end gate (PA0)
 * and a pulse on the enable input (PC3) queued by the EXTI interrupt as
 * raw edges with TIM2's microsecond (the passage's length exact to the
 * stated latency), each line's pending bit cleared, the queue drained by
 * the main loop. */
static void test_machine_io(void **state)
{
    (void)state;
    th *h = boot();
    twin_mcu *m = h->m;
    assert_true(th_run(h, 0.05));
    assert_int_equal(twin_board_outputs(h->b), 1u << HAL_IO_OUT_READY);
    /* hal_board_uid: the chip's 96-bit id (0x1FFF7A10), as app_init kept it */
    const uint32_t uid = app_symbol("app_uid_bytes");
    assert_memory_equal(m->sram + (uid - TWIN_SRAM_BASE), m->otp + 0x210, HAL_UID_BYTES);
    /* the edge queue: hal_io_edge q[64] (8 bytes each), then head, tail */
    const uint32_t q = app_symbol("Q");
    const uint32_t head0 = sram32(m, q + 64 * 8);
    const unsigned edges0 = m->exti.edges;

    twin_board_set_input(h->b, HAL_IO_IN_GATE1, true);
    const twin_time t_lead = twin_now(h->t);
    assert_int_equal(m->exti.edges, edges0 + 1);
    assert_true(th_run(h, 0.0305));
    twin_board_set_input(h->b, HAL_IO_IN_GATE1, false);
    const twin_time t_trail = twin_now(h->t);
    assert_true(th_run(h, 0.001));
    twin_board_set_input(h->b, HAL_IO_IN_ENABLE, true);
    assert_true(th_run(h, 0.0002));
    twin_board_set_input(h->b, HAL_IO_IN_ENABLE, false);
    assert_true(th_run(h, 0.01));
    assert_int_equal(m->exti.edges, edges0 + 4);
    assert_int_equal(m->exti.pr & 0x3Bu, 0u); /* every line acknowledged by the interrupt */
    const uint32_t head = sram32(m, q + 64 * 8), tail = sram32(m, q + 64 * 8 + 4);
    assert_int_equal(head - head0, 4);
    assert_int_equal(tail, head); /* the main loop took them */
    uint32_t t[4];
    uint8_t in[4], lv[4];
    for (unsigned k = 0; k < 4; k++) {
        uint32_t e = q + ((head0 + k) & 63u) * 8;
        t[k] = sram32(m, e);
        in[k] = m->sram[e + 4 - TWIN_SRAM_BASE];
        lv[k] = m->sram[e + 5 - TWIN_SRAM_BASE];
    }
    assert_int_equal(in[0], HAL_IO_IN_GATE1);
    assert_int_equal(lv[0], 1);
    assert_int_equal(in[1], HAL_IO_IN_GATE1);
    assert_int_equal(lv[1], 0);
    assert_int_equal(in[2], HAL_IO_IN_ENABLE);
    assert_int_equal(lv[2], 1);
    assert_int_equal(in[3], HAL_IO_IN_ENABLE);
    assert_int_equal(lv[3], 0);
    const double passage_us = (double)(t_trail - t_lead) * 1e6 / (double)TWIN_TU_HZ;
    printf("  gate1 passage %.1f us, edges %u us apart; enable pulse %u us\n", passage_us, (unsigned)(t[1] - t[0]),
           (unsigned)(t[3] - t[2]));
    assert_true(fabs((double)(t[1] - t[0]) - passage_us) <= 10.0 + 1.0); /* FEEDER_IO_LATENCY_US, one count */
    assert_true(t[3] - t[2] >= 190 && t[3] - t[2] <= 211);
    /* the other three inputs, each on its own EXTI vector (EXTI1, EXTI4,
     * EXTI9_5): two edges each, all taken */
    static const unsigned OTHERS[] = {HAL_IO_IN_GATE2, HAL_IO_IN_RECIPE0, HAL_IO_IN_RECIPE1};
    for (unsigned k = 0; k < 3; k++) {
        twin_board_set_input(h->b, OTHERS[k], true);
        assert_true(th_run(h, 0.002));
        twin_board_set_input(h->b, OTHERS[k], false);
        assert_true(th_run(h, 0.002));
        const uint32_t e = q + ((head0 + 4 + 2 * k) & 63u) * 8;
        assert_int_equal(m->sram[e + 4 - TWIN_SRAM_BASE], OTHERS[k]);
        assert_int_equal(m->sram[e + 8 + 5 - TWIN_SRAM_BASE], 0);
    }
    assert_int_equal(sram32(m, q + 64 * 8) - head0, 10);
    assert_int_equal(sram32(m, q + 64 * 8 + 4), head0 + 10);

    /* a fault takes the ready output off; ClearFaults brings it back (the
     * hopper is the track control's, off all along) */
    assert_int_equal(set_param(h, CFG_CMD_TIMEOUT_MS, 0), 0);
    set_drive(h, 1000, 25000);
    assert_int_equal(enable(h, 1, false), 0);
    assert_true(th_run(h, 0.1));
    assert_int_equal(twin_board_outputs(h->b), 1u << HAL_IO_OUT_READY);
    twin_board_set_break(h->b, true);
    assert_true(th_run(h, 0.01));
    twin_board_set_break(h->b, false);
    assert_true(th_run(h, 0.05));
    assert_int_equal(twin_board_outputs(h->b), 0u);
    assert_int_equal(enable(h, 0, true), 0);
    assert_true(th_run(h, 0.05));
    assert_int_equal(twin_board_outputs(h->b), 1u << HAL_IO_OUT_READY);
    done(h);
}

const struct CMUnitTest twin_feeder_io[] = {
    cmocka_unit_test(test_machine_io),
};
const size_t twin_feeder_io_count = sizeof twin_feeder_io / sizeof twin_feeder_io[0];
