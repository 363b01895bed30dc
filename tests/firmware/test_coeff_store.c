/* test_coeff_store.c - coefficient sets on the board: the transfer sink
 * (firmware/store/coeff_store.c) writing a blob into host-sim's flash model
 * (erased = 0xFF, programming only clears bits, an erase or program cut
 * short after any word: g_hw.nvm_budget), the set surviving power cuts and
 * bit flips, activation (ConfigCommand 3/4, IDLE only) across resets, the
 * resonance guard following the running set, and DeviceInfo. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app.h"
#include "firmware/app/coeff_set.h"
#include "firmware/base/bytes.h"
#include "firmware/store/coeff_store.h"
#include "firmware/store/config.h"
#include "firmware/store/config_store.h"
#include "firmware/tick/control.h"
#include "firmware/proto/protocol.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/coeffs_runtime.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "model/codegen.h"
#include "model/params.h"

static uint8_t set_a[COEFF_SET_BYTES], set_b[COEFF_SET_BYTES], set_c[COEFF_SET_BYTES], set_20k[COEFF_SET_BYTES];
static uint32_t res_a, res_b, res_c, builtin_res;

static uint32_t rd(const uint8_t *b, uint32_t off)
{
    return (uint32_t)b[off] | (uint32_t)b[off + 1] << 8 | (uint32_t)b[off + 2] << 16 | (uint32_t)b[off + 3] << 24;
}

static void make_tilted(double platform_factor, double tilt_factor, uint32_t tick, uint32_t id, uint8_t *blob,
                        uint32_t *res)
{
    feeder_params p;
    char err[256];
    assert_int_equal(feeder_params_load("model/params/chao2007.ini", &p, err, sizeof err), 0);
    p.platform_kg *= platform_factor;
    p.alpha_rad *= tilt_factor;
    /* the last parameter set's coefficients, kept (codegen takes ~1 s) */
    static codegen_coeffs c;
    static feeder_params last_p;
    static uint32_t last_tick;
    if (last_tick != tick || memcmp(&last_p, &p, sizeof p) != 0) {
        codegen_options o;
        codegen_default_options(&o);
        o.tick_hz = tick;
        assert_int_equal(codegen_compute(&p, &o, &c, NULL, err, sizeof err), 0);
        last_p = p;
        last_tick = tick;
    }
    assert_int_equal(codegen_blob(&c, 1, id, blob), id);
    if (res) {
        *res = (uint32_t)c.resonance_cHz;
    }
}

static void make(double platform_factor, uint32_t tick, uint32_t id, uint8_t *blob, uint32_t *res)
{
    make_tilted(platform_factor, 1.0, tick, id, blob, res);
}

static int setup(void **unused)
{
    (void)unused;
    /* B and C: A's feeder under other ids (one codegen for the three);
     * the activation tests tell them apart by id */
    make(1.4, 40000, 0xA, set_a, &res_a);
    make(1.4, 40000, 0xB, set_b, &res_b);
    make(1.4, 40000, 0xC, set_c, &res_c);
    make(1.4, 20000, 0x20, set_20k, NULL);
    return 0;
}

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
    if (!builtin_res) {
        builtin_res = (uint32_t)control()->c->resonance_cHz;
    }
}

/* begin, the bytes in chunks, commit: the commit's answer (or the first
 * refusal). */
static fw_status upload(const uint8_t *blob, uint32_t len, uint32_t chunk)
{
    const transfer_sink *s = &coeff_store_sink;
    fw_status r = s->begin(len, cfg_store_crc32(0, blob, len));
    if (r != FW_OK) {
        return r;
    }
    for (uint32_t off = 0; off < len; off += chunk) {
        uint32_t n = len - off < chunk ? len - off : chunk;
        if ((r = s->write(off, blob + off, n)) != FW_OK) {
            return r;
        }
    }
    return s->commit();
}

static uint32_t running_res(void)
{
    return (uint32_t)control()->c->resonance_cHz;
}

static void assert_runs(bool stored, uint32_t id, uint32_t res)
{
    coeff_active_info a;
    coeff_set_active(&a);
    assert_int_equal(a.stored, stored);
    if (stored) {
        assert_int_equal(a.set_id, id);
    }
    assert_int_equal(a.resonance_cHz, res);
    assert_int_equal(running_res(), res);
}

/* ---- the sink ---- */

static void test_upload_activate_persist(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(coeff_store_state(), COEFF_STORED_NONE);
    assert_runs(false, 0, builtin_res);
    /* 280 Hz lies below the built-in set's guard (0.95 x 330 Hz) */
    assert_int_equal(sup_set_drive(1000, 28000, 0), FW_OK);
    assert_int_equal(upload(set_a, sizeof set_a, 6), FW_OK); /* 6 bytes a frame, odd offsets */
    assert_int_equal(coeff_store_state(), COEFF_STORED_VALID);
    assert_runs(false, 0, builtin_res); /* stored is not running */
    assert_int_equal(coeff_set_activate(), FW_OK);
    assert_runs(true, 0xA, res_a);
    assert_int_equal(coeff_store_state(), COEFF_STORED_ACTIVE);
    /* the resonance guard now follows the running set: 280 Hz is too near 283.9 Hz */
    assert_int_equal(sup_set_drive(1000, 28000, 0), FW_NEAR_RESONANCE);
    assert_int_equal(sup_set_drive(1000, 25000, 0), FW_OK);
    /* the estimator was rebuilt for the set (transport_init at f_ref) */
    assert_int_equal(control()->est.kw_q24, control()->c->kw_ref_q24);
    /* across a reset it stays */
    boot(true);
    assert_runs(true, 0xA, res_a);
    /* back to the built-in, across a reset too */
    assert_int_equal(coeff_set_use_builtin(), FW_OK);
    assert_runs(false, 0, builtin_res);
    assert_int_equal(coeff_store_state(), COEFF_STORED_VALID);
    boot(true);
    assert_runs(false, 0, builtin_res);
    /* and once more stored (the activation words toggle) */
    assert_int_equal(coeff_set_activate(), FW_OK);
    boot(true);
    assert_runs(true, 0xA, res_a);
    /* activating again while a stored set runs: reloaded, same set */
    assert_int_equal(coeff_set_activate(), FW_OK);
    assert_runs(true, 0xA, res_a);
    printf("  set 0xA (%.2f Hz) uploaded in 6-byte pieces, activated, kept across resets; built-in %.2f Hz\n",
           res_a / 100.0, builtin_res / 100.0);
}

/* A version 1 blob (no bands) stored, activated and run: its record laid
 * out as an older firmware's (the tail right after the shorter image: a
 * set stored before the bands survives the update), no bands, read back
 * as sent (its own length); then a version 2 one over it. CPU: well
 * under 1 s (no codegen). */
static void test_version1_blob(void **unused)
{
    (void)unused;
    boot(false);
    static uint8_t v1[COEFF_SET_V1_BYTES];
    memcpy(v1, set_b, sizeof v1);
    uint8_t w[4];
    le_put32(w, COEFF_SET_VERSION_NO_BANDS);
    memcpy(v1 + 4, w, 4);
    le_put32(w, COEFF_SET_V1_PAYLOAD_BYTES);
    memcpy(v1 + 12, w, 4);
    le_put32(w, cfg_store_crc32(0, v1 + COEFF_SET_HEADER_BYTES, COEFF_SET_V1_PAYLOAD_BYTES));
    memcpy(v1 + 16, w, 4);
    le_put32(w, cfg_store_crc32(0, v1, 28));
    memcpy(v1 + 28, w, 4);
    assert_int_equal(upload(v1, sizeof v1, 64), FW_OK);
    assert_int_equal(coeff_set_activate(), FW_OK);
    assert_runs(true, 0xB, res_b);
    assert_null(coeff_set_bands()); /* its record's tail lies where the bands would */
    coeff_src src;
    assert_true(coeff_store_find(&src, true) >= 0);
    assert_int_equal(src.len, COEFF_SET_V1_BYTES);
    static uint8_t back[COEFF_SET_V1_BYTES];
    coeff_blob_read(&src, 0, back, sizeof back);
    assert_memory_equal(back, v1, sizeof v1);
    boot(true);
    assert_runs(true, 0xB, res_b);
    /* a version 2 one over it (outputs off: the store writes the other slot) */
    assert_int_equal(upload(set_c, sizeof set_c, 64), FW_OK);
    assert_int_equal(coeff_set_activate(), FW_OK);
    assert_runs(true, 0xC, res_c);
    printf("  a version 1 blob (%u bytes): stored, activated, run with no bands, read back as sent\n",
           (unsigned)sizeof v1);
}

static void test_sink_refusals(void **unused)
{
    (void)unused;
    boot(false);
    const transfer_sink *s = &coeff_store_sink;
    uint32_t crc = cfg_store_crc32(0, set_a, sizeof set_a);
    assert_int_equal(s->write(0, set_a, 4), FW_WRONG_STATE); /* no begin */
    assert_int_equal(s->commit(), FW_WRONG_STATE);
    assert_int_equal(s->begin(sizeof set_a - 4, crc), FW_OUT_OF_RANGE);
    assert_int_equal(s->begin(0, crc), FW_OUT_OF_RANGE);
    assert_int_equal(s->begin(sizeof set_a + 4, crc), FW_OUT_OF_RANGE);
    /* a good one first: it must survive everything below */
    assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK);
    assert_int_equal(coeff_set_activate(), FW_OK);
    /* out of order, beyond the end, missing bytes */
    assert_int_equal(s->begin(sizeof set_b, cfg_store_crc32(0, set_b, sizeof set_b)), FW_OK);
    assert_int_equal(coeff_store_state(), COEFF_STORED_WRITING);
    assert_int_equal(s->write(0, set_b, 8), FW_OK);
    assert_int_equal(s->write(16, set_b + 16, 8), FW_OUT_OF_RANGE); /* a gap */
    assert_int_equal(s->write(0, set_b, 8), FW_OUT_OF_RANGE);       /* a repeat */
    assert_int_equal(s->commit(), FW_BAD_LENGTH);
    s->abort();
    assert_int_equal(s->commit(), FW_WRONG_STATE);
    assert_int_equal(coeff_store_state(), COEFF_STORED_ACTIVE); /* A, still */
    /* the whole length, but the wrong total CRC (not set_a's: a header
     * followed by its own CRC leaves CRC-32 in a fixed state, so blobs
     * with one payload and other ids have one total CRC) */
    assert_int_equal(s->begin(sizeof set_b, cfg_store_crc32(0, set_b, sizeof set_b) ^ 1u), FW_OK);
    assert_int_equal(s->write(0, set_b, sizeof set_b), FW_OK);
    assert_int_equal(s->write(sizeof set_b, set_b, 1), FW_OUT_OF_RANGE); /* beyond the end */
    assert_int_equal(s->commit(), FW_BAD_DATA);
    /* another tick rate: a consistent blob the firmware can not run */
    assert_int_equal(upload(set_20k, sizeof set_20k, 64), FW_BAD_DATA);
    /* a blob broken inside, its CRCs right: an unstable update matrix */
    static uint8_t bad[COEFF_SET_BYTES];
    memcpy(bad, set_b, sizeof bad);
    uint32_t a11 = 0x7FFFFFF0u;
    memcpy(bad + COEFF_SET_HEADER_BYTES + 4, &a11, 4); /* a11 and a22 of mode 0 ~ 1: det > 1 */
    memcpy(bad + COEFF_SET_HEADER_BYTES + 16, &a11, 4);
    uint32_t pc = cfg_store_crc32(0, bad + COEFF_SET_HEADER_BYTES, COEFF_SET_PAYLOAD_BYTES);
    memcpy(bad + 16, &pc, 4);
    uint32_t hc = cfg_store_crc32(0, bad, 28);
    memcpy(bad + 28, &hc, 4);
    assert_int_equal(upload(bad, sizeof bad, 64), FW_BAD_DATA);
    /* none of it changed what runs or what is stored */
    assert_runs(true, 0xA, res_a);
    assert_int_equal(coeff_store_state(), COEFF_STORED_ACTIVE);
    boot(true);
    assert_runs(true, 0xA, res_a);
    /* with the outputs on: refused before anything is erased */
    assert_int_equal(sup_set_drive(1000, 20000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(10);
    unsigned erases = g_hw.nvm_erases;
    assert_int_equal(s->begin(sizeof set_b, cfg_store_crc32(0, set_b, sizeof set_b)), FW_WRONG_STATE);
    assert_int_equal(g_hw.nvm_erases, erases);
    assert_int_equal(sup_enable(false), FW_OK);
}

/* The stored set runs in place: the image the control loop reads is, field
 * for field, the fw_coeffs host-sim computes at run time for the same
 * parameters; and an upload while it runs never erases its slot. */
static void test_runs_in_place(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(upload(set_a, sizeof set_a, 6), FW_OK); /* slot 0 */
    assert_int_equal(coeff_set_activate(), FW_OK);
    const fw_coeffs *run = control()->c;
    assert_ptr_equal(run, coeff_store_image(0));
    feeder_params p;
    char err[256];
    assert_int_equal(feeder_params_load("model/params/chao2007.ini", &p, err, sizeof err), 0);
    p.platform_kg *= 1.4;
    static fw_coeffs rt;
    assert_int_equal(coeffs_for(&p, 40000, &rt, err, sizeof err), 0);
    assert_memory_equal(run, &rt, offsetof(fw_coeffs, sine) + sizeof rt.sine);
    static fw_coeffs copy;
    memcpy(&copy, run, sizeof copy);
    /* B into slot 1 (newest, not activated), then C: slot 0 runs, so C
     * replaces B, not A */
    assert_int_equal(upload(set_b, sizeof set_b, 8), FW_OK);
    assert_int_equal(upload(set_c, sizeof set_c, 8), FW_OK);
    assert_ptr_equal(control()->c, run);
    assert_memory_equal(control()->c, &copy, sizeof copy);
    assert_runs(true, 0xA, res_a);
    /* a stored set runs closed-loop as the built-in one does: a short drive */
    assert_int_equal(sup_set_drive(1000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(40000);
    sup_status st;
    sup_get_status(&st);
    assert_int_equal(st.state, SUP_RUNNING);
    assert_true(st.amplitude_cum > 0);
    assert_int_equal(sup_enable(false), FW_OK);
}

/* A tick arriving anywhere in the switch (at every hal_irq_save and
 * hal_irq_restore of it): it sees the old set with the old estimator or
 * the new set with the new one, never a mix. */
static unsigned hook_ticks, hook_mixed;
static void tick_in_the_middle(void)
{
    const control_ctx *ctl = control();
    hook_mixed += ctl->est.kw_q24 != ctl->c->kw_ref_q24; /* transport_init at f_ref, for the set it runs */
    hook_ticks++;
    sim_run_tick_interrupt();
}

static void test_switch_tick_mid_command(void **unused)
{
    (void)unused;
    boot(false);
    static uint8_t tilted[COEFF_SET_BYTES];
    uint32_t res_t;
    make_tilted(1.4, 1.2, 40000, 0xD, tilted, &res_t); /* another tilt: another kw */
    assert_int_equal(upload(tilted, sizeof tilted, 8), FW_OK);
    assert_int_not_equal(control()->c->kw_ref_q24, coeff_store_image(0)->kw_ref_q24); /* the two differ */
    hook_ticks = hook_mixed = 0;
    g_hw.irq_hook = tick_in_the_middle;
    assert_int_equal(coeff_set_activate(), FW_OK);
    assert_int_equal(coeff_set_use_builtin(), FW_OK);
    assert_int_equal(coeff_set_activate(), FW_OK);
    g_hw.irq_hook = NULL;
    assert_true(hook_ticks >= 6);
    assert_int_equal(hook_mixed, 0);
    assert_runs(true, 0xD, res_t);
}

/* Activation only in IDLE; nothing changes otherwise. */
static void test_activation_only_idle(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(coeff_set_activate(), FW_BAD_DATA); /* nothing stored */
    assert_runs(false, 0, builtin_res);
    assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK);
    assert_int_equal(sup_set_drive(1000, 20000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(100);
    const fw_coeffs *before = control()->c;
    assert_int_equal(coeff_set_activate(), FW_WRONG_STATE);
    assert_int_equal(coeff_set_use_builtin(), FW_WRONG_STATE);
    assert_ptr_equal(control()->c, before);
    assert_int_equal(coeff_store_state(), COEFF_STORED_VALID); /* the flag not written either */
    assert_int_equal(sup_enable(false), FW_OK);
    sim_run(40000); /* ramps down to IDLE */
    sup_status st;
    sup_get_status(&st);
    assert_int_equal(st.state, SUP_IDLE);
    assert_int_equal(coeff_set_activate(), FW_OK);
    assert_runs(true, 0xA, res_a);
}

/* ---- power cuts ---- */

/* The budgets tried for a write of total words: every one of the first 48
 * and the last 48 (the erase's start, the blob's end, the CRC and commit
 * words), every one around the erase's end, and a stride of 61 elsewhere. */
static bool tried(long b, long total, long erase)
{
    return b < 48 || b > total - 48 || (b > erase - 8 && b < erase + 48) || b % 61 == 0;
}

/* With before sets stored (the last one activated), an upload of C cut
 * short after b words: at the next boot the previously active set (or the
 * built-in, none before) runs and is the stored one; the store works on. */
static void cut_upload(int before)
{
    boot(false);
    uint32_t prev_id = 0, prev_res = builtin_res;
    if (before >= 1) {
        assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK);
        prev_id = 0xA, prev_res = res_a;
    }
    if (before >= 2) {
        assert_int_equal(upload(set_b, sizeof set_b, 8), FW_OK);
        prev_id = 0xB, prev_res = res_b;
    }
    if (before) {
        assert_int_equal(coeff_set_activate(), FW_OK);
    }
    static uint8_t flash[HAL_CSET_SLOTS][SIM_CSET_SLOT_BYTES];
    memcpy(flash, g_hw.cset, sizeof flash);
    /* the words a whole upload spends */
    unsigned w0 = g_hw.nvm_writes;
    assert_int_equal(upload(set_c, sizeof set_c, 8), FW_OK);
    long erase = SIM_CSET_SLOT_BYTES / 4, total = erase + (long)(g_hw.nvm_writes - w0);
    int cuts = 0;
    for (long b = 0; b < total; b++) {
        if (!tried(b, total, erase)) {
            continue;
        }
        memcpy(g_hw.cset, flash, sizeof flash);
        boot(true);
        g_hw.nvm_budget = b;
        fw_status r = upload(set_c, sizeof set_c, 8);
        g_hw.nvm_budget = -1;
        assert_int_not_equal(r, FW_OK);
        boot(true); /* power back */
        assert_runs(before > 0, prev_id, prev_res);
        coeff_src src;
        int slot = coeff_store_find(&src, false);
        if (before == 0) {
            assert_int_equal(slot, -1);
        } else {
            coeff_blob_info info;
            assert_true(slot >= 0);
            assert_int_equal(coeff_blob_check(&src, 40000, &info), COEFF_OK);
            assert_int_equal(info.set_id, prev_id);
        }
        if (b % 997 == 0) { /* and a whole upload then works */
            assert_int_equal(upload(set_c, sizeof set_c, 8), FW_OK);
            assert_int_equal(coeff_store_state(), COEFF_STORED_VALID);
            boot(true);
            assert_runs(before > 0, prev_id, prev_res); /* uploaded, not activated */
        }
        cuts++;
    }
    /* the whole write: C stored, the previous set still runs until activated */
    memcpy(g_hw.cset, flash, sizeof flash);
    boot(true);
    assert_int_equal(upload(set_c, sizeof set_c, 8), FW_OK);
    boot(true);
    assert_runs(before > 0, prev_id, prev_res);
    assert_int_equal(coeff_set_activate(), FW_OK);
    boot(true);
    assert_runs(true, 0xC, res_c);
    printf(
        "  %d set(s) before: an upload of %ld words (erase %ld + record) cut at %d points: previous set ran each time\n",
        before, total, erase, cuts);
}

static void test_power_cut(void **unused)
{
    (void)unused;
    cut_upload(0);
    cut_upload(1);
    cut_upload(2);
}

/* A power cut while the activation word is written: either state, never a
 * third. (The activation word is the only word programmed.) */
static void test_power_cut_activation(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK);
    g_hw.nvm_budget = 0;
    assert_int_equal(coeff_set_activate(), FW_STORAGE);
    g_hw.nvm_budget = -1;
    assert_runs(false, 0, builtin_res); /* refused: nothing switched */
    boot(true);
    assert_runs(false, 0, builtin_res);
}

/* Any number of switches between the stored and the built-in set: once a
 * record's activation words are used up (16 switches), activating it
 * rewrites it into the other slot. Before, the 17th activation failed
 * with Storage until the set was uploaded again. */
static void test_many_switches(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK);
    for (int k = 0; k < 100; k++) {
        assert_int_equal(coeff_set_activate(), FW_OK);
        assert_runs(true, 0xA, res_a);
        if (k % 10 == 3) { /* and across a reset */
            boot(true);
            assert_runs(true, 0xA, res_a);
        }
        assert_int_equal(coeff_set_use_builtin(), FW_OK);
        assert_runs(false, 0, builtin_res);
        if (k % 10 == 7) {
            boot(true);
            assert_runs(false, 0, builtin_res);
        }
    }
    printf("  100 switches stored <-> built-in (10 resets between): each activation ran the stored set\n");
}

/* A power cut at every word of that rewrite: after it the stored set
 * runs activated, or the built-in one runs and the set is still stored
 * (a second activation runs it); never a lost set. */
static void test_power_cut_rewrite(void **unused)
{
    (void)unused;
    boot(false);
    assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK);
    for (int k = 0; k < COEFF_STORE_FLAG_WORDS / 2; k++) {
        assert_int_equal(coeff_set_activate(), FW_OK);
        assert_int_equal(coeff_set_use_builtin(), FW_OK);
    }
    static uint8_t clean[HAL_CSET_SLOTS][SIM_CSET_SLOT_BYTES];
    memcpy(clean, g_hw.cset, sizeof clean);
    int cuts = 0, done_before = 0;
    /* the erase (the slot's words first) sampled every 61st word, the
     * record's every word */
    const long erase_words = SIM_CSET_SLOT_BYTES / 4;
    for (long budget = 0;; budget += budget < erase_words ? 61 : 1) {
        memcpy(g_hw.cset, clean, sizeof clean);
        boot(true);
        assert_runs(false, 0, builtin_res);
        g_hw.nvm_budget = budget;
        fw_status st = coeff_set_activate();
        g_hw.nvm_budget = -1;
        if (st == FW_OK) {
            assert_runs(true, 0xA, res_a);
            boot(true);
            assert_runs(true, 0xA, res_a);
            break;
        }
        cuts++;
        assert_int_equal(st, FW_STORAGE);
        boot(true);
        coeff_active_info a;
        coeff_set_active(&a);
        if (a.stored) {
            assert_runs(true, 0xA, res_a); /* the commit word landed */
            done_before++;
        } else {
            assert_runs(false, 0, builtin_res);
            assert_int_equal(coeff_store_state(), COEFF_STORED_VALID);
            assert_int_equal(coeff_set_activate(), FW_OK); /* the set is still there */
            assert_runs(true, 0xA, res_a);
        }
    }
    printf("  the rewrite cut at %d points (every word of the record, every 61st of the erase): the set survived"
           " each time (%d already active)\n",
           cuts, done_before);
    assert_true(cuts > (int)(COEFF_STORE_RECORD_BYTES / 4) - COEFF_STORE_FLAG_WORDS); /* all but the unused flags */
}

/* Every single-bit error in a stored set's record (sampled: each bit of
 * every 29th byte, and every bit of the header, CRC and commit words):
 * the older active set runs, or with none the built-in one. The
 * activation words are outside the CRC and not flipped here. */
static void flips(bool older_active)
{
    boot(false);
    assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK); /* slot 0 */
    if (older_active) {
        assert_int_equal(coeff_set_activate(), FW_OK);
    }
    assert_int_equal(upload(set_b, sizeof set_b, 8), FW_OK); /* slot 1 */
    assert_int_equal(coeff_set_activate(), FW_OK);
    boot(true);
    assert_runs(true, 0xB, res_b);
    static uint8_t clean[SIM_CSET_SLOT_BYTES];
    memcpy(clean, g_hw.cset[1], sizeof clean);
    uint32_t rec_bytes = COEFF_STORE_RECORD_BYTES - 4 * COEFF_STORE_FLAG_WORDS; /* up to the commit word */
    int n = 0, flagged = 0;
    for (uint32_t byte = 0; byte < rec_bytes; byte++) {
        if (!(byte < 64 || byte >= rec_bytes - 8 || byte % 29 == 0)) {
            continue;
        }
        for (int bit = 0; bit < 8; bit++) {
            memcpy(g_hw.cset[1], clean, sizeof clean);
            g_hw.cset[1][byte] ^= (uint8_t)(1u << bit);
            boot(true);
            if (older_active) {
                assert_runs(true, 0xA, res_a);
            } else {
                assert_runs(false, 0, builtin_res);
                coeff_active_info a;
                coeff_set_active(&a);
                flagged += a.boot_fallback;
            }
            n++;
        }
    }
    printf("  %d single-bit errors in the newest set: each refused, %s ran (%d flagged as a boot fallback)\n", n,
           older_active ? "the older active set" : "the built-in set", flagged);
    if (!older_active) {
        assert_true(flagged > n / 2); /* all but flips of the length and commit words */
    }
}

static void test_bit_flips(void **unused)
{
    (void)unused;
    flips(true);
    flips(false);
}

/* ---- DeviceInfo ---- */

static void request(uint8_t page)
{
    hal_can_frame f = {.id = proto_id(cfg_get(CFG_NODE_ID), PROTO_INFO_REQUEST), .len = 1, .data = {page}};
    assert_true(sim_can_inject(&f));
    app_poll();
}

static bool collect(unsigned cmd, proto_msg *m)
{
    hal_can_frame f;
    while (sim_can_collect(&f)) {
        if (proto_id_cmd(f.id) == cmd) {
            assert_int_equal(proto_decode(&f, m), FW_OK);
            return true;
        }
    }
    return false;
}

static void read_info(proto_info pages[PROTO_INFO_PAGES])
{
    for (uint8_t p = 0; p < PROTO_INFO_PAGES; p++) {
        proto_msg m;
        request(p);
        assert_true(collect(PROTO_DEVICE_INFO, &m));
        assert_int_equal(m.u.info.page, p);
        pages[p] = m.u.info;
    }
}

static void test_device_info(void **unused)
{
    (void)unused;
    boot(false);
    proto_info pg[PROTO_INFO_PAGES];
    read_info(pg);
    assert_int_equal(pg[PROTO_INFO_IDENTITY].p.identity.tick_hz, 40000);
    assert_int_equal(pg[PROTO_INFO_IDENTITY].p.identity.pages, PROTO_INFO_PAGES);
    char ver[15] = {0}, board[15] = {0};
    memcpy(ver, pg[1].p.text, 7);
    memcpy(ver + 7, pg[2].p.text, 7);
    memcpy(board, pg[3].p.text, 7);
    memcpy(board + 7, pg[4].p.text, 7);
    assert_string_equal(ver, "0.0.0-dev");
    assert_string_equal(board, "host-sim");
    assert_int_equal(pg[PROTO_INFO_SET].p.set.flags, 0);
    assert_int_equal(pg[PROTO_INFO_SET].p.set.stored_state, COEFF_STORED_NONE);
    assert_int_equal(pg[PROTO_INFO_SET].p.set.set_id, coeff_blob_payload_crc(control()->c));
    assert_int_equal(pg[PROTO_INFO_SET_CRC].p.set_crc.crc, coeff_blob_payload_crc(control()->c));
    assert_int_equal(pg[PROTO_INFO_SET_CRC].p.set_crc.resonance_cHz, builtin_res);
    /* upload, activate over CAN (ConfigCommand 3), read back */
    assert_int_equal(upload(set_a, sizeof set_a, 8), FW_OK);
    hal_can_frame f = {
        .id = proto_id(cfg_get(CFG_NODE_ID), PROTO_CONFIG_COMMAND), .len = 1, .data = {PROTO_ACTION_USE_STORED_COEFFS}};
    assert_true(sim_can_inject(&f));
    app_poll();
    proto_msg m;
    assert_true(collect(PROTO_COMMAND_ACK, &m));
    read_info(pg);
    assert_int_equal(pg[PROTO_INFO_SET].p.set.flags, PROTO_SET_STORED);
    assert_int_equal(pg[PROTO_INFO_SET].p.set.stored_state, COEFF_STORED_ACTIVE);
    assert_int_equal(pg[PROTO_INFO_SET].p.set.set_id, 0xA);
    assert_int_equal(pg[PROTO_INFO_SET_CRC].p.set_crc.crc, rd(set_a, 16));
    assert_int_equal(pg[PROTO_INFO_SET_CRC].p.set_crc.resonance_cHz, res_a);
    /* a broken stored set at boot: the built-in runs, flagged */
    g_hw.cset[0][4000] ^= 0x01;
    boot(true);
    read_info(pg);
    assert_int_equal(pg[PROTO_INFO_SET].p.set.flags, PROTO_SET_BOOT_FALLBACK);
    assert_int_equal(pg[PROTO_INFO_SET].p.set.stored_state, COEFF_STORED_NONE);
    assert_int_equal(pg[PROTO_INFO_SET_CRC].p.set_crc.resonance_cHz, builtin_res);
    /* action 3 with nothing valid stored: BadData; action 4 in IDLE: fine */
    assert_true(sim_can_inject(&f));
    app_poll();
    assert_true(collect(PROTO_COMMAND_REJECT, &m));
    assert_int_equal(m.u.answer.command, PROTO_CONFIG_COMMAND);
    assert_int_equal(m.u.answer.reason, FW_BAD_DATA);
    /* a page that does not exist; reserved bits */
    request(PROTO_INFO_PAGES);
    assert_true(collect(PROTO_COMMAND_REJECT, &m));
    assert_int_equal(m.u.answer.command, PROTO_INFO_REQUEST);
    assert_int_equal(m.u.answer.reason, FW_OUT_OF_RANGE);
    request(0x10);
    assert_true(collect(PROTO_COMMAND_REJECT, &m));
    assert_int_equal(m.u.answer.reason, FW_BAD_VALUE);
}

/* The codec both ways, and what it refuses to encode or decode. */
static void test_info_codec(void **unused)
{
    (void)unused;
    proto_msg m = {.cmd = PROTO_DEVICE_INFO, .node = 5}, back;
    hal_can_frame f;
    m.u.info.page = PROTO_INFO_SET_CRC;
    m.u.info.p.set_crc.resonance_cHz = 0xABCDEF;
    m.u.info.p.set_crc.crc = 0x12345678u;
    assert_int_equal(proto_encode(&m, &f), 0);
    assert_int_equal(f.id, (5u << 5) | 0x19u);
    assert_int_equal(f.len, 8);
    assert_int_equal(proto_decode(&f, &back), FW_OK);
    assert_int_equal(back.u.info.p.set_crc.resonance_cHz, 0xABCDEF);
    assert_int_equal(back.u.info.p.set_crc.crc, 0x12345678u);
    m.u.info.p.set_crc.resonance_cHz = 0x1000000; /* 24 bits */
    assert_int_equal(proto_encode(&m, &f), -1);
    m.u.info.page = PROTO_INFO_SET;
    m.u.info.p.set.flags = 0x04;
    assert_int_equal(proto_encode(&m, &f), -1);
    m.u.info.page = PROTO_INFO_PAGES;
    assert_int_equal(proto_encode(&m, &f), -1);
    f.data[0] = PROTO_INFO_PAGES;
    assert_int_equal(proto_decode(&f, &back), FW_BAD_VALUE);
    m = (proto_msg){.cmd = PROTO_INFO_REQUEST, .node = 5};
    m.u.info_page = 3;
    assert_int_equal(proto_encode(&m, &f), 0);
    assert_int_equal(f.len, 1);
    assert_int_equal(f.id, (5u << 5) | 0x0Bu);
    f.len = 2;
    assert_int_equal(proto_decode(&f, &back), FW_BAD_LENGTH);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_upload_activate_persist),
        cmocka_unit_test(test_version1_blob),
        cmocka_unit_test(test_sink_refusals),
        cmocka_unit_test(test_activation_only_idle),
        cmocka_unit_test(test_runs_in_place),
        cmocka_unit_test(test_switch_tick_mid_command),
        cmocka_unit_test(test_power_cut),
        cmocka_unit_test(test_power_cut_activation),
        cmocka_unit_test(test_many_switches),
        cmocka_unit_test(test_power_cut_rewrite),
        cmocka_unit_test(test_bit_flips),
        cmocka_unit_test(test_device_info),
        cmocka_unit_test(test_info_codec),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
