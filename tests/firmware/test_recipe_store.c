/* test_recipe_store.c - the recipes (firmware/store/recipe.c) in the
 * configuration's record (config_store.c) on host-sim's flash model
 * (erased = 0xFF, programming only clears bits, erase and program cut
 * short after any word): a power cut at every write step of a recipe save
 * leaves the old recipe or the new one, never neither, and the
 * configuration and the other recipes as they were; a configuration save
 * cut anywhere never loses a recipe; a record of a firmware without
 * recipes still loads; bad recipes are refused and change nothing. */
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
#include "firmware/store/recipe.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"

enum { N = 12 }; /* a configuration record's words here (any will do) */

static void boot(bool keep_flash)
{
    static bool first = true;
    if (first) {
        sim_options o;
        sim_default_options(&o);
        char err[256];
        assert_int_equal(sim_init(&o, err, sizeof err), 0);
        first = false;
    }
    sim_hw_reset(keep_flash);
    g_hw.adc.vbus = (uint16_t)(300000000u / g_hw.scales.vbus_uV_per_count);
    app_init();
}

static recipe make(uint32_t seed)
{
    recipe r = {.mode = (uint8_t)(seed % 3)};
    snprintf(r.name, sizeof r.name, "R%03u-%.6s", (unsigned)(seed % 1000u), "abcdefghij");
    r.value = (uint16_t)(100 + seed * 7);
    r.freq_cHz = (uint16_t)(20000 + seed * 13);
    r.ramp_ms = (uint16_t)(seed * 100 % 60001);
    r.track_mode = (uint8_t)(seed % 3);
    r.track_on_ms = (uint16_t)(10 + seed);
    r.track_off_ms = (uint16_t)(2000 + seed);
    r.coeffs = (uint8_t)(seed & 1u);
    return r;
}

static void fill(uint32_t *w, uint32_t seed)
{
    for (uint32_t i = 0; i < N; i++) {
        w[i] = seed * 0x9E3779B9u + i * 0x85EBCA6Bu;
    }
}

static void assert_recipe(uint32_t slot, const recipe *want)
{
    recipe got;
    bool used = recipe_get(slot, &got);
    if (!want) {
        assert_false(used);
        return;
    }
    assert_true(used);
    assert_string_equal(got.name, want->name);
    assert_int_equal(got.mode, want->mode);
    assert_int_equal(got.value, want->value);
    assert_int_equal(got.freq_cHz, want->freq_cHz);
    assert_int_equal(got.ramp_ms, want->ramp_ms);
    assert_int_equal(got.track_mode, want->track_mode);
    assert_int_equal(got.track_on_ms, want->track_on_ms);
    assert_int_equal(got.track_off_ms, want->track_off_ms);
    assert_int_equal(got.coeffs, want->coeffs);
}

static void test_roundtrip_and_rejects(void **unused)
{
    (void)unused;
    boot(false);
    recipe r;
    for (uint32_t s = 0; s < RECIPE_SLOTS; s++) {
        assert_false(recipe_get(s, &r)); /* nothing stored: every slot empty */
    }
    uint32_t cfg[N], got[N];
    fill(cfg, 5);
    assert_int_equal(cfg_store_save(cfg, N), 0);
    for (uint32_t s = 0; s < RECIPE_SLOTS; s++) {
        recipe w = make(s);
        assert_int_equal(recipe_put(s, &w), FW_OK);
    }
    for (uint32_t s = 0; s < RECIPE_SLOTS; s++) {
        recipe w = make(s);
        assert_recipe(s, &w);
    }
    /* the configuration went along unchanged */
    assert_int_equal(cfg_store_load(got, N), N);
    assert_memory_equal(got, cfg, sizeof cfg);
    /* and a configuration save keeps the recipes */
    fill(cfg, 6);
    assert_int_equal(cfg_store_save(cfg, N), 0);
    recipe w3 = make(3);
    assert_recipe(3, &w3);
    /* bad input: refused, nothing written */
    unsigned writes = g_hw.nvm_writes;
    recipe bad = make(1);
    assert_int_equal(recipe_put(RECIPE_SLOTS, &bad), FW_OUT_OF_RANGE);
    memcpy(bad.name, "\tTAB", 5);
    assert_int_equal(recipe_put(1, &bad), FW_BAD_VALUE);
    memcpy(bad.name, " lead", 6);
    assert_int_equal(recipe_put(1, &bad), FW_BAD_VALUE);
    bad.name[0] = '\0';
    assert_int_equal(recipe_put(1, &bad), FW_BAD_VALUE);
    bad = make(1);
    bad.mode = RECIPE_MODES;
    assert_int_equal(recipe_put(1, &bad), FW_OUT_OF_RANGE);
    bad = make(1);
    bad.track_on_ms = 5; /* below the parameter's row */
    assert_int_equal(recipe_put(1, &bad), FW_OUT_OF_RANGE);
    bad = make(1);
    bad.ramp_ms = 60001;
    assert_int_equal(recipe_put(1, &bad), FW_OUT_OF_RANGE);
    bad = make(1);
    bad.coeffs = 2;
    assert_int_equal(recipe_put(1, &bad), FW_OUT_OF_RANGE);
    assert_int_equal(g_hw.nvm_writes, writes);
    recipe w1 = make(1);
    assert_recipe(1, &w1);
    /* the name's rule: 1..12 printable, padding only after the end */
    char m3[13] = "M3 screws", full[13] = "ABCDEFGHIJKL", utf8[13] = "caf\xc3\xa9";
    assert_true(recipe_name_valid(m3, 13));
    assert_true(recipe_name_valid(full, 12));
    assert_false(recipe_name_valid("ABCDEFGHIJKLM", 13));
    assert_false(recipe_name_valid(utf8, 13));
    char gap[13] = {'A', 0, 'B'};
    assert_false(recipe_name_valid(gap, 13));
    /* delete */
    assert_int_equal(recipe_put(1, NULL), FW_OK);
    assert_recipe(1, NULL);
    recipe w2 = make(2);
    assert_recipe(2, &w2); /* the others stay */
}

/* The heart: a recipe save (and a delete) cut short after every word of
 * the erase and the program leaves the previous recipe or the new one;
 * the configuration and the other recipes never change. */
static void cut_recipe_everywhere(bool delete)
{
    boot(false);
    uint32_t cfg[N], got[N];
    fill(cfg, 11);
    assert_int_equal(cfg_store_save(cfg, N), 0);
    for (uint32_t s = 0; s < RECIPE_SLOTS; s += 2) {
        recipe w = make(s);
        assert_int_equal(recipe_put(s, &w), FW_OK);
    }
    recipe old = make(4), neu = make(40);
    static uint8_t before[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
    memcpy(before, g_hw.nvm, sizeof before);
    g_hw.nvm_budget = -1;
    unsigned w0 = g_hw.nvm_writes;
    assert_int_equal(recipe_put(4, delete ? NULL : &neu), FW_OK);
    long total = SIM_NVM_SLOT_BYTES / 4 + (long)(g_hw.nvm_writes - w0);
    int kept = 0, took = 0;
    for (long b = 0; b <= total; b++) {
        memcpy(g_hw.nvm, before, sizeof before);
        g_hw.nvm_budget = b;
        fw_status rc = recipe_put(4, delete ? NULL : &neu);
        g_hw.nvm_budget = -1; /* power back */
        recipe r;
        bool used = recipe_get(4, &r);
        bool is_old = used && strcmp(r.name, old.name) == 0;
        bool is_new = delete ? !used : used && strcmp(r.name, neu.name) == 0;
        assert_true(is_old || is_new); /* never neither */
        if (b < total) {
            assert_int_equal(rc, FW_STORAGE);
            assert_true(is_old);
            kept++;
        } else {
            assert_int_equal(rc, FW_OK);
            assert_true(is_new);
            took++;
        }
        assert_recipe(4, is_old ? &old : delete ? NULL : &neu);
        for (uint32_t s = 0; s < RECIPE_SLOTS; s++) {
            if (s == 4) {
                continue;
            }
            recipe w = make(s);
            assert_recipe(s, s % 2 == 0 ? &w : NULL);
        }
        assert_int_equal(cfg_store_load(got, N), N);
        assert_memory_equal(got, cfg, sizeof cfg);
    }
    printf("  recipe %s cut after each of its %ld words: %d kept the previous, %d took the new\n",
           delete ? "delete" : "save", total, kept, took);
}

static void test_recipe_cut_everywhere(void **unused)
{
    (void)unused;
    cut_recipe_everywhere(false);
    cut_recipe_everywhere(true);
}

/* A configuration save cut anywhere never loses a recipe. */
static void test_config_cut_keeps_recipes(void **unused)
{
    (void)unused;
    boot(false);
    uint32_t a[N], b2[N], got[N];
    fill(a, 1);
    fill(b2, 2);
    assert_int_equal(cfg_store_save(a, N), 0);
    for (uint32_t s = 0; s < RECIPE_SLOTS; s++) {
        recipe w = make(s + 100);
        assert_int_equal(recipe_put(s, &w), FW_OK);
    }
    static uint8_t before[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
    memcpy(before, g_hw.nvm, sizeof before);
    unsigned w0 = g_hw.nvm_writes;
    assert_int_equal(cfg_store_save(b2, N), 0);
    long total = SIM_NVM_SLOT_BYTES / 4 + (long)(g_hw.nvm_writes - w0);
    for (long b = 0; b <= total; b += 7) {
        memcpy(g_hw.nvm, before, sizeof before);
        g_hw.nvm_budget = b;
        (void)cfg_store_save(b2, N);
        g_hw.nvm_budget = -1;
        assert_int_equal(cfg_store_load(got, N), N);
        assert_true(memcmp(got, a, sizeof a) == 0 || memcmp(got, b2, sizeof b2) == 0);
        for (uint32_t s = 0; s < RECIPE_SLOTS; s++) {
            recipe w = make(s + 100);
            assert_recipe(s, &w);
        }
    }
    printf("  configuration saves cut at every 7th of %ld words: all 16 recipes kept every time\n", total);
}

/* A record written by a firmware without recipes (nothing after its commit
 * word): its configuration loads, the recipes are empty, and the first
 * recipe save keeps that configuration. A damaged recipe section makes
 * the record invalid: the older record stands. */
static void test_old_record_and_damage(void **unused)
{
    (void)unused;
    boot(false);
    uint32_t rec[N + 4], got[N];
    rec[0] = 7;
    rec[1] = N;
    fill(&rec[2], 3);
    rec[N + 2] = cfg_store_crc32(0, rec, 4 * (N + 2));
    rec[N + 3] = 0x46454544u;
    memset(g_hw.nvm[0], 0xFF, SIM_NVM_SLOT_BYTES);
    memset(g_hw.nvm[1], 0xFF, SIM_NVM_SLOT_BYTES);
    memcpy(g_hw.nvm[0], rec, sizeof rec);
    assert_int_equal(cfg_store_load(got, N), N);
    assert_memory_equal(got, &rec[2], 4 * N);
    recipe r;
    assert_false(recipe_get(0, &r));
    recipe w = make(9);
    assert_int_equal(recipe_put(0, &w), FW_OK);
    assert_recipe(0, &w);
    assert_int_equal(cfg_store_load(got, N), N);
    assert_memory_equal(got, &rec[2], 4 * N); /* the configuration went along */
    /* one bit of the new record's recipe section: back to the old record */
    int flips = 0;
    for (uint32_t byte = 4 * (N + 4); byte < 4 * (N + 4 + 1 + RECIPE_SLOTS * CFG_RECIPE_WORDS + 1); byte += 5) {
        static uint8_t keep[SIM_NVM_SLOT_BYTES];
        memcpy(keep, g_hw.nvm[1], sizeof keep);
        g_hw.nvm[1][byte] ^= 0x04;
        assert_false(recipe_get(0, &r)); /* the old record: no recipes */
        assert_int_equal(cfg_store_load(got, N), N);
        memcpy(g_hw.nvm[1], keep, sizeof keep);
        flips++;
    }
    assert_recipe(0, &w);
    printf("  %d bit errors in a recipe section: each one rejected, the older record loaded\n", flips);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_and_rejects),
        cmocka_unit_test(test_recipe_cut_everywhere),
        cmocka_unit_test(test_config_cut_keeps_recipes),
        cmocka_unit_test(test_old_record_and_damage),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
