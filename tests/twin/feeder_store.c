/* feeder_store.c - what the board keeps in its flash, through its flash
 * driver: the configuration over a reset and a power cycle (and a refused
 * save), a coefficient set, a firmware update into slot B under the
 * stretched watchdog, confirmed and rolled back, updates that meet flash
 * errors, an update through the bootloader. */
#include "tests/twin/twin_feeder.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/codegen.h"
#include "model/params.h"

/* the same image signed again with security counter 1 (twin-tests.mk) */
#define V101_B_C1    "build/twin-v101/feeder-b-counter1.bin"
#define COUNTER_ADDR 0x08060000u /* sector 7: the minimum security counter's record (slots.ld) */

/* ---- the configuration through the flash driver ---- */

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

static uint32_t flash_word(const twin_mcu *m, uint32_t addr)
{
    const uint8_t *p = m->flash + (addr - TWIN_FLASH_BASE);
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* The security counter on the board's own code: 1.0.1 with counter 1
 * into B, confirmed; its raise of the minimum fails (the record's first
 * word made to fail: a power cut between the confirm and the raise has the
 * same end), so at the next reset the bootloader raises it from the
 * confirmed image itself: the record {1, ~1} in sector 7. Then A's image
 * (counter 0) reads rejected and a rollback to it is refused (NoImage). */
static void test_update_security_counter(void **state)
{
    (void)state;
    uint32_t len;
    uint8_t *img = read_file(V101_B_C1, &len);
    th *h = boot();
    twin_mcu *m = h->m;
    assert_int_equal(flash_word(m, COUNTER_ADDR), 0xFFFFFFFFu); /* never raised */
    xfer_result r;
    assert_int_equal(th_upload(h, 2, img, len, &r), XFER_OK);
    m->faults.program_error_addr = COUNTER_ADDR; /* the application's raise will not take */
    proto_msg rst = {.cmd = PROTO_BOOT_COMMAND, .u.action = 1};
    assert_int_equal(th_command(h, &rst, 0.5), 0);
    assert_true(th_run(h, 1.2));
    proto_info info;
    assert_true(th_info(h, PROTO_INFO_VERSION_A, &info)); /* a command heard */
    assert_true(th_run(h, 0.8));
    assert_true(slot(h, PROTO_INFO_SLOT_B, &info));
    assert_int_equal(info.p.slot.flags & PROTO_SLOT_STATE_MASK, HAL_IMAGE_CONFIRMED);
    assert_int_equal(flash_word(m, COUNTER_ADDR + 4), 0xFFFFFFFFu); /* no whole record */
    printf("  the application's raise failed: record words 0x%08x 0x%08x\n", flash_word(m, COUNTER_ADDR),
           flash_word(m, COUNTER_ADDR + 4));
    /* the next reset: the bootloader raises it (the first whole record) */
    m->faults.program_error_addr = 0;
    assert_int_equal(th_command(h, &rst, 0.5), 0);
    assert_true(th_run(h, 1.5));
    /* the record: the first whole one ({1, ~1}; the failed word was left erased, so at the start) */
    uint32_t at = COUNTER_ADDR;
    while (at < COUNTER_ADDR + 64u && flash_word(m, at) == 0xFFFFFFFFu) {
        at += 8u;
    }
    printf("  after the reset: the bootloader's record at 0x%08x: 0x%08x 0x%08x\n", at, flash_word(m, at),
           flash_word(m, at + 4));
    assert_int_equal(flash_word(m, at), 1u);
    assert_int_equal(flash_word(m, at + 4), ~1u);
    assert_true(slot(h, PROTO_INFO_SLOT_A, &info));
    assert_int_equal(info.p.slot.flags & PROTO_SLOT_STATE_MASK, HAL_IMAGE_REJECTED);
    proto_msg rb = {.cmd = PROTO_BOOT_COMMAND, .u.action = 3};
    assert_int_equal(th_command(h, &rb, 0.5), FW_NO_IMAGE);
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
    /* the bootloader's JUMP reset starts the slot at once: the next
     * Heartbeat is the new application's */
    th_drain(h);
    assert_true(heartbeat_from(h, 1, 0, 1.0));
    assert_int_equal(m->core.vtor, 0x08040200u);
    assert_true(th_info(h, PROTO_INFO_VERSION_A, &info));
    assert_memory_equal(info.p.text, "1.0.1", 5);
    assert_true(th_run(h, 0.8));
    assert_true(slot(h, PROTO_INFO_SLOT_B, &info));
    assert_int_equal(info.p.slot.flags & PROTO_SLOT_STATE_MASK, HAL_IMAGE_CONFIRMED);
    done(h);
}

const struct CMUnitTest twin_feeder_store[] = {
    cmocka_unit_test(test_config_survives_reset), cmocka_unit_test(test_coeff_set),
    cmocka_unit_test(test_update_rollback),       cmocka_unit_test(test_update_flash_errors),
    cmocka_unit_test(test_bootloader_update),     cmocka_unit_test(test_update_security_counter),
};
const size_t twin_feeder_store_count = sizeof twin_feeder_store / sizeof twin_feeder_store[0];
