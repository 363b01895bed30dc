/* test_config_store.c - the configuration survives anything a power cut
 * can do to the flash: the store (firmware/store/config_store.c) on host-sim's
 * flash model (erased = 0xFF, programming only clears bits, erase and
 * program cut short after any word), and the configuration (config.c) on
 * top of it across resets. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/store/config_store.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

enum { N = 18 }; /* a record's size here (any will do for the store) */

static void fill(uint32_t *w, uint32_t seed)
{
    for (uint32_t i = 0; i < N; i++) {
        w[i] = seed * 0x9E3779B9u + i * 0x85EBCA6Bu;
    }
}

static void erased_flash(void)
{
    sim_hw_reset(false);
}

static void test_crc32_vector(void **unused)
{
    (void)unused;
    assert_int_equal(cfg_store_crc32(0, "123456789", 9), 0xCBF43926u); /* the IEEE CRC-32 check value */
    assert_int_equal(cfg_store_crc32(0, "", 0), 0);
    /* incremental == whole */
    assert_int_equal(cfg_store_crc32(cfg_store_crc32(0, "1234", 4), "56789", 5), 0xCBF43926u);
}

static void test_empty_and_roundtrip(void **unused)
{
    (void)unused;
    erased_flash();
    uint32_t w[N], r[N];
    memset(r, 0x5A, sizeof r);
    assert_int_equal(cfg_store_load(r, N), -1);
    for (uint32_t i = 0; i < N; i++) {
        assert_int_equal(r[i], 0x5A5A5A5Au); /* untouched */
    }
    for (uint32_t k = 1; k <= 5; k++) {
        fill(w, k);
        assert_int_equal(cfg_store_save(w, N), 0);
        assert_int_equal(cfg_store_load(r, N), N);
        assert_memory_equal(r, w, sizeof w);
    }
    /* a record of another length still loads: its length is returned,
     * and no more than asked for is copied */
    memset(r, 0x5A, sizeof r);
    assert_int_equal(cfg_store_load(r, N - 1), N);
    assert_memory_equal(r, w, 4 * (N - 1));
    assert_int_equal(r[N - 1], 0x5A5A5A5Au);
    /* too big for the store */
    assert_int_equal(cfg_store_save(w, CFG_STORE_MAX_WORDS + 1), -1);
}

/* Saves alternate between the slots; both hold a valid record after two. */
static void test_alternates_slots(void **unused)
{
    (void)unused;
    erased_flash();
    uint32_t w[N], r[N];
    fill(w, 1);
    assert_int_equal(cfg_store_save(w, N), 0);
    uint8_t slot0[64];
    memcpy(slot0, g_hw.nvm[0], sizeof slot0);
    fill(w, 2);
    assert_int_equal(cfg_store_save(w, N), 0);
    assert_memory_equal(g_hw.nvm[0], slot0, sizeof slot0); /* the first record still stands */
    /* destroy the newest: the older one loads */
    g_hw.nvm[1][12] ^= 0x10;
    assert_int_equal(cfg_store_load(r, N), N);
    fill(w, 1);
    assert_memory_equal(r, w, sizeof w);
}

/* The heart: a save cut short after every possible word (of the erase and
 * of the program), in both slot orders, leaves either the previous record
 * or (only if the save completed) the new one; the next save works. */
static void cut_everywhere(int saves_before)
{
    erased_flash();
    uint32_t old[N], neu[N], r[N];
    for (int k = 0; k < saves_before; k++) {
        fill(old, 100u + (uint32_t)k);
        assert_int_equal(cfg_store_save(old, N), 0);
    }
    fill(neu, 7);
    static uint8_t before[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
    memcpy(before, g_hw.nvm, sizeof before);
    /* the words a full save spends: the erase, then the record */
    g_hw.nvm_budget = -1;
    unsigned w0 = g_hw.nvm_writes;
    assert_int_equal(cfg_store_save(neu, N), 0);
    long total = SIM_NVM_SLOT_BYTES / 4 + (long)(g_hw.nvm_writes - w0);
    int kept = 0, took = 0;
    for (long b = 0; b <= total; b++) {
        memcpy(g_hw.nvm, before, sizeof before);
        g_hw.nvm_budget = b;
        int rc = cfg_store_save(neu, N);
        g_hw.nvm_budget = -1; /* power back */
        int lr = cfg_store_load(r, N);
        if (b < total) {
            assert_int_equal(rc, -1);
            if (saves_before == 0) {
                assert_int_equal(lr, -1);
            } else {
                assert_int_equal(lr, N);
                assert_memory_equal(r, old, sizeof r);
            }
            kept++;
        } else {
            assert_int_equal(rc, 0);
            assert_int_equal(lr, N);
            assert_memory_equal(r, neu, sizeof r);
            took++;
        }
        /* and the store goes on working after the cut */
        if (b % 509 == 0 || b >= total - 24) {
            uint32_t again[N];
            fill(again, 9000u + (uint32_t)b);
            assert_int_equal(cfg_store_save(again, N), 0);
            assert_int_equal(cfg_store_load(r, N), N);
            assert_memory_equal(r, again, sizeof r);
        }
    }
    printf("  %d record(s) before: a save cut after each of its %ld words: %d kept the previous, %d took the new\n",
           saves_before, total, kept, took);
}

static void test_cut_everywhere(void **unused)
{
    (void)unused;
    cut_everywhere(0); /* nothing valid before: still nothing, never garbage */
    cut_everywhere(1); /* target slot erased before */
    cut_everywhere(2); /* target slot holds the older record */
    cut_everywhere(3);
}

/* Every single-bit error in the newest record falls back to the older. */
static void test_bit_flips(void **unused)
{
    (void)unused;
    erased_flash();
    uint32_t a[N], b[N], r[N];
    fill(a, 1);
    fill(b, 2);
    assert_int_equal(cfg_store_save(a, N), 0);
    assert_int_equal(cfg_store_save(b, N), 0); /* slot 1 */
    static uint8_t before[SIM_NVM_SLOT_BYTES];
    memcpy(before, g_hw.nvm[1], sizeof before);
    int flips = 0;
    for (uint32_t byte = 0; byte < 4 * (N + 4); byte++) {
        for (int bit = 0; bit < 8; bit++) {
            memcpy(g_hw.nvm[1], before, sizeof before);
            g_hw.nvm[1][byte] ^= (uint8_t)(1u << bit);
            assert_int_equal(cfg_store_load(r, N), N);
            /* a flip in the sequence number leaves a valid record only if
             * the CRC covers it: it does, so always the older one */
            assert_memory_equal(r, a, sizeof r);
            flips++;
        }
    }
    printf("  %d single-bit errors in the newest record: each one rejected, the older record loaded\n", flips);
}

/* Sequence numbers compare by serial arithmetic: 0 is newer than 2^32-1. */
static void put_record(unsigned slot, uint32_t seq, uint32_t seed)
{
    uint32_t rec[N + 4];
    rec[0] = seq;
    rec[1] = N;
    fill(&rec[2], seed);
    rec[N + 2] = cfg_store_crc32(0, rec, 4 * (N + 2));
    rec[N + 3] = 0x46454544u;
    memset(g_hw.nvm[slot], 0xFF, SIM_NVM_SLOT_BYTES);
    memcpy(g_hw.nvm[slot], rec, sizeof rec);
}

static void test_sequence_wraps(void **unused)
{
    (void)unused;
    erased_flash();
    uint32_t r[N], w[N];
    put_record(0, 0xFFFFFFFFu, 1);
    put_record(1, 0x00000000u, 2);
    assert_int_equal(cfg_store_load(r, N), N);
    fill(w, 2);
    assert_memory_equal(r, w, sizeof r);
    /* the next save goes to slot 0 with sequence 1 */
    fill(w, 3);
    assert_int_equal(cfg_store_save(w, N), 0);
    uint32_t seq;
    memcpy(&seq, g_hw.nvm[0], 4);
    assert_int_equal(seq, 1);
    assert_int_equal(cfg_store_load(r, N), N);
    assert_memory_equal(r, w, sizeof r);
}

/* ---- the configuration across resets ------------------------------------- */

static void boot(bool keep_flash)
{
    static bool first = true;
    if (first) { /* the coefficients, once */
        sim_options o;
        sim_default_options(&o);
        char err[256];
        assert_int_equal(sim_init(&o, err, sizeof err), 0);
        first = false;
    }
    sim_hw_reset(keep_flash);
    /* the bus is there at power-on (300 V), as sim_init has it: else the
     * bus reciprocal waits for it and Enable is refused */
    g_hw.adc.vbus = (uint16_t)(300000000u / g_hw.scales.vbus_uV_per_count);
    app_init();
}

static void test_config_persists(void **unused)
{
    (void)unused;
    boot(false);
    sup_status st;
    sup_get_status(&st);
    assert_true(st.faults & SUP_FLAG_CONFIG_RESET); /* nothing stored: defaults, flagged */
    assert_int_equal(cfg_get(CFG_VMAX_DV), cfg_describe(CFG_VMAX_DV)->dflt);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 2000), FW_OK);
    assert_int_equal(cfg_set(CFG_SLEW_V_PER_S, 250), FW_OK);
    assert_int_equal(cfg_set(CFG_SENSOR_MODE, 0), FW_OK);
    assert_int_equal(cfg_save(), FW_OK);
    boot(true);
    sup_get_status(&st);
    assert_false(st.faults & SUP_FLAG_CONFIG_RESET);
    assert_int_equal(cfg_get(CFG_VMAX_DV), 2000);
    assert_int_equal(cfg_get(CFG_SLEW_V_PER_S), 250);
    assert_int_equal(cfg_get(CFG_SENSOR_MODE), 0);
}

/* Power lost during a save: after the reset the previous configuration. */
static void test_config_power_cut(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(cfg_set(CFG_VMAX_DV, 1800), FW_OK);
    assert_int_equal(cfg_save(), FW_OK);
    assert_int_equal(cfg_save(), FW_OK); /* both slots valid */
    int cuts = 0;
    for (long b = 0; b < SIM_NVM_SLOT_BYTES / 4 + 2 * N; b += 97) {
        boot(true);
        assert_int_equal(cfg_get(CFG_VMAX_DV), 1800);
        assert_int_equal(cfg_set(CFG_VMAX_DV, 1200), FW_OK);
        g_hw.nvm_budget = b;
        assert_int_equal(cfg_save(), FW_STORAGE);
        /* in RAM the new value stays in effect until the reset */
        assert_int_equal(cfg_get(CFG_VMAX_DV), 1200);
        cuts++;
    }
    boot(true);
    assert_int_equal(cfg_get(CFG_VMAX_DV), 1800);
    printf("  %d power cuts during a save: the previous configuration after every reset\n", cuts);
}

/* A stored set that fails validation (values written by an older or broken
 * firmware) is not used: defaults, flagged. */
static void test_config_invalid_stored(void **unused)
{
    (void)unused;
    boot(false);
    uint32_t words[N];
    words[0] = 1; /* the layout version */
    for (uint32_t i = 0; i < N - 1; i++) {
        words[1 + i] = (uint32_t)cfg_get((cfg_index)i);
    }
    words[1 + CFG_FMIN_CHZ] = words[1 + CFG_FMAX_CHZ]; /* f_min == f_max */
    assert_int_equal(cfg_store_save(words, N), 0);
    boot(true);
    sup_status st;
    sup_get_status(&st);
    assert_true(st.faults & SUP_FLAG_CONFIG_RESET);
    assert_int_equal(cfg_get(CFG_FMIN_CHZ), cfg_describe(CFG_FMIN_CHZ)->dflt);
    /* another layout version: the same */
    words[1 + CFG_FMIN_CHZ] = 6000;
    words[0] = 99;
    assert_int_equal(cfg_store_save(words, N), 0);
    boot(true);
    sup_get_status(&st);
    assert_true(st.faults & SUP_FLAG_CONFIG_RESET);
}

/* A firmware update that adds parameters: the record the older firmware
 * wrote (fewer parameters) loads, its values kept and the new parameters
 * at their defaults, not flagged as a reset; the first save writes the
 * new length, and a power cut during that save leaves the old record
 * loading. A newer firmware's longer record loads too (a downgrade). */
enum { OLD_PARAMS = 17 }; /* an older record: node_id .. vbus_max_dV, before the motion limits */

static void store_old_record(uint32_t n_params)
{
    uint32_t words[1 + CFG_STORE_MAX_WORDS];
    words[0] = 1; /* the layout version */
    for (uint32_t i = 0; i < n_params; i++) {
        words[1 + i] = i < CFG_COUNT ? (uint32_t)cfg_get((cfg_index)i) : 0xC0FFEEu;
    }
    words[1 + CFG_NODE_ID] = 5;
    words[1 + CFG_VMAX_DV] = 2000;
    words[1 + CFG_SENSOR_GAIN] = 4321;
    assert_int_equal(cfg_store_save(words, 1 + n_params), 0);
}

static void assert_old_values(void)
{
    assert_int_equal(cfg_get(CFG_NODE_ID), 5);
    assert_int_equal(cfg_get(CFG_VMAX_DV), 2000);
    assert_int_equal(cfg_get(CFG_SENSOR_GAIN), 4321);
    for (int i = OLD_PARAMS; i < CFG_COUNT; i++) {
        assert_int_equal(cfg_get((cfg_index)i), cfg_default((cfg_index)i));
    }
}

static void test_config_upgrade_keeps_values(void **unused)
{
    (void)unused;
    boot(false);
    store_old_record(OLD_PARAMS);
    boot(true);
    sup_status st;
    sup_get_status(&st);
    assert_false(st.faults & SUP_FLAG_CONFIG_RESET);
    assert_old_values();
    /* the first save after the update, cut short anywhere: the old
     * record still loads (it is never the slot being written) */
    static uint8_t before[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
    memcpy(before, g_hw.nvm, sizeof before);
    /* what a whole save costs, in words erased and written: every cut
     * below it is a cut */
    boot(true);
    const long budget = 1L << 30;
    g_hw.nvm_budget = budget;
    assert_int_equal(cfg_save(), FW_OK);
    const long cost = budget - g_hw.nvm_budget;
    g_hw.nvm_budget = -1;
    assert_true(cost > SIM_NVM_SLOT_BYTES / 4);
    int cuts = 0;
    for (long b = 0; b < cost; b += 61) {
        memcpy(g_hw.nvm, before, sizeof before);
        boot(true);
        g_hw.nvm_budget = b;
        fw_status r = cfg_save();
        g_hw.nvm_budget = -1;
        if (r == FW_OK) {
            /* the budget outlasted the save (erase and the whole record) */
            assert_true(b >= SIM_NVM_SLOT_BYTES / 4 + CFG_COUNT);
            break;
        }
        assert_int_equal(r, FW_STORAGE);
        boot(true);
        assert_old_values();
        cuts++;
    }
    /* uncut: the new length, the same values */
    memcpy(g_hw.nvm, before, sizeof before);
    boot(true);
    assert_int_equal(cfg_save(), FW_OK);
    uint32_t r[1 + CFG_STORE_MAX_WORDS];
    assert_int_equal(cfg_store_load(r, 1 + CFG_STORE_MAX_WORDS), 1 + CFG_COUNT);
    boot(true);
    assert_old_values();
    printf("  a %d-parameter record loads into %d parameters; %d cuts of the first save keep it\n", OLD_PARAMS,
           CFG_COUNT, cuts);
    /* a newer firmware's longer record: ours are taken, the rest ignored */
    boot(false);
    store_old_record(CFG_COUNT + 4);
    boot(true);
    sup_get_status(&st);
    assert_false(st.faults & SUP_FLAG_CONFIG_RESET);
    assert_int_equal(cfg_get(CFG_NODE_ID), 5);
    assert_int_equal(cfg_get(CFG_SENSOR_GAIN), 4321);
}

/* Saving only with the outputs off (flash writes stall the CPU). */
static void test_config_save_needs_outputs_off(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(sup_set_drive(1000, 20000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    unsigned erases = g_hw.nvm_erases;
    assert_int_equal(cfg_save(), FW_WRONG_STATE);
    assert_int_equal(g_hw.nvm_erases, erases);
    assert_int_equal(sup_enable(false), FW_OK);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc32_vector),
        cmocka_unit_test(test_empty_and_roundtrip),
        cmocka_unit_test(test_alternates_slots),
        cmocka_unit_test(test_cut_everywhere),
        cmocka_unit_test(test_bit_flips),
        cmocka_unit_test(test_sequence_wraps),
        cmocka_unit_test(test_config_persists),
        cmocka_unit_test(test_config_power_cut),
        cmocka_unit_test(test_config_invalid_stored),
        cmocka_unit_test(test_config_upgrade_keeps_values),
        cmocka_unit_test(test_config_save_needs_outputs_off),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
