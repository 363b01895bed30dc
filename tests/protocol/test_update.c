/* test_update: the application's firmware update (firmware/app/update.c) on
 * host-sim's image slots (host-sim/hal/hal_image_sim.c), through the block
 * transfer's API (transfer.h) as protocol.c calls it:
 *   - an image into the inactive slot: PENDING, the boot then runs it on
 *     trial, it confirms itself only after 0.5 s of tick and a command
 *     heard; without a command it stays on trial and the next boot rejects
 *     it and runs the previous image again;
 *   - gaps and duplicates (resent from where the feeder says) still give
 *     the exact image;
 *   - lying images: another board, another slot, a length other than
 *     Begin's, a damaged header CRC: refused at the first block with the
 *     target slot's bytes untouched (not erased); a state word carried in
 *     the file, a wrong body CRC, a wrong total CRC: refused, the target
 *     INVALID, never PENDING; the running slot's bytes never change;
 *   - a power cut after each word written (every word of the programming
 *     and the commit, sampled words of the erase): afterwards the running
 *     image is byte for byte intact and the boot runs it, or (cut after
 *     the last word) the new one on trial;
 *   - the drive running: Begin refused (WrongState), Enable refused while
 *     receiving;
 *   - signed images (image_build.h: OpenSSL, test key A as the board's
 *     key): another key's refused at the first block, a CRC-only one at the
 *     commit, never pending; a security counter below the board's minimum
 *     refused at the first block; the minimum rises when an image confirms,
 *     and the image below it can not be rolled back to;
 *   - an update while the running image is on trial refused (NotConfirmed):
 *     the other slot holds the only confirmed image;
 *   - a power cut at every word of the whole A -> B -> A cycle (the
 *     programming, the commit, the trial, the confirm and the counter's
 *     record; sampled words of each erase): the boot finds a signed image
 *     to run every time. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app.h"
#include "firmware/base/crc32.h"
#include "firmware/app/protocol.h"
#include "firmware/proto/protocol.h"
#include "firmware/proto/transfer.h"
#include "firmware/app/update.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" /* the header's other helpers */
#include "tests/boot/image_build.h"
#pragma GCC diagnostic pop

enum { TICK_HZ = 40000, IMG_BYTES = 4096 };

static uint8_t old_a[SIM_IMAGE_SLOT_BYTES], old_b[SIM_IMAGE_SLOT_BYTES];
static uint8_t img[IMG_BYTES];

static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) {
        p[i] = (uint8_t)(v >> (8 * i));
    }
}

/* host-sim as a board whose key is test key A that booted slot A (1.0.0,
 * security counter 1, confirmed, commit 5); slot B holds an older image
 * the bootloader rejected (so an erase of B is visible); the minimum
 * counter's record is empty. */
static void boot_from_a(void)
{
    sim_options o;
    sim_default_options(&o);
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);
    memcpy(g_hw.boot_key, tb_pub(TB_KEY_A), sizeof g_hw.boot_key);
    memset(g_hw.sec_counter, 0xFF, sizeof g_hw.sec_counter);
    memset(g_hw.image, 0xFF, sizeof g_hw.image);
    tb_build_signed(g_hw.image[0], 8192, HAL_IMAGE_BOARD_HOST_SIM, 0, SIM_IMAGE_ADDR_A, "1.0.0", 1, TB_KEY_A);
    tb_commit(g_hw.image[0], 5);
    put32(g_hw.image[0] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
    put32(g_hw.image[0] + HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM);
    tb_build_file(g_hw.image[1], 2048, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_B, "0.9.0");
    tb_commit(g_hw.image[1], 4);
    put32(g_hw.image[1] + HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
    put32(g_hw.image[1] + HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT);
    assert_int_equal(sim_image_boot(false), 0);
    app_init(); /* the firmware started from slot A */
    memcpy(old_a, g_hw.image[0], sizeof old_a);
    memcpy(old_b, g_hw.image[1], sizeof old_b);
    tb_build_signed(img, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_B, "1.1.0", 1, TB_KEY_A);
}

static hal_image_state state_of(unsigned slot)
{
    hal_image_slot_info i;
    hal_image_slot_get(slot, &i);
    return i.state;
}

/* The whole image by the transfer's API, in order; the transfer's status. */
static transfer_status send(const uint8_t *data, uint32_t len, uint32_t crc)
{
    transfer_status st;
    fw_status r = transfer_begin(TRANSFER_TARGET_IMAGE, len, crc);
    if (r != FW_OK) {
        st = (transfer_status){.state = TRANSFER_IDLE, .detail = (uint8_t)r};
        return st;
    }
    uint32_t segs = (len + TRANSFER_SEGMENT_BYTES - 1) / TRANSFER_SEGMENT_BYTES;
    for (uint32_t k = 0; k < segs; k++) {
        uint8_t d[TRANSFER_SEGMENT_BYTES] = {0};
        uint32_t n = len - k * TRANSFER_SEGMENT_BYTES < TRANSFER_SEGMENT_BYTES ? len - k * TRANSFER_SEGMENT_BYTES
                                                                               : TRANSFER_SEGMENT_BYTES;
        memcpy(d, data + k * TRANSFER_SEGMENT_BYTES, n);
        transfer_answer a;
        assert_int_equal(transfer_data(k, d, &a), FW_OK);
        transfer_get(&st);
        if (st.state != TRANSFER_RECEIVING) {
            return st;
        }
    }
    assert_int_equal(transfer_end(), FW_OK);
    transfer_get(&st);
    return st;
}

static void assert_a_untouched(void)
{
    assert_memory_equal(g_hw.image[0], old_a, sizeof old_a);
    assert_int_equal(state_of(0), HAL_IMAGE_CONFIRMED);
}

static void heard(void)
{
    proto_msg m = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = 1};
    hal_can_frame f;
    assert_int_equal(proto_encode(&m, &f), 0);
    assert_true(sim_can_inject(&f));
}

/* A command to every node (a HeartbeatRequest broadcast). */
static void heard_broadcast(void)
{
    proto_msg m = {.cmd = PROTO_HEARTBEAT_REQUEST, .node = PROTO_NODE_BROADCAST};
    hal_can_frame f;
    assert_int_equal(proto_encode(&m, &f), 0);
    assert_true(sim_can_inject(&f));
}

/* The chip resets: the boot on the slots, the firmware again. */
static int reboot(void)
{
    uint64_t t = g_hw.ticks;
    sim_hw_reset(true);
    g_hw.ticks = t;
    int run = sim_image_boot(false);
    app_init();
    return run;
}

static void test_update_trial_confirm(void **state)
{
    (void)state;
    boot_from_a();
    assert_int_equal(update_target(), 1);
    transfer_status st = send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_COMPLETE);
    assert_int_equal(state_of(1), HAL_IMAGE_PENDING);
    hal_image_slot_info b;
    hal_image_slot_get(1, &b);
    assert_int_equal(b.commit, 6); /* the running slot's + 1 */
    assert_memory_equal(g_hw.image[1] + HAL_IMAGE_HEADER_BYTES, img + HAL_IMAGE_HEADER_BYTES,
                        IMG_BYTES - HAL_IMAGE_HEADER_BYTES);
    assert_a_untouched();
    /* reset: B on trial; not confirmed before 0.5 s, nor without a command */
    assert_int_equal(reboot(), 1);
    assert_int_equal(state_of(1), HAL_IMAGE_ON_TRIAL);
    sim_run(TICK_HZ); /* 1 s, nothing heard */
    assert_int_equal(state_of(1), HAL_IMAGE_ON_TRIAL);
    assert_false(update_confirmed());
    heard();
    sim_run(TICK_HZ / 100);
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
    assert_true(update_confirmed());
    /* a command at once after the boot: the confirm waits for 0.5 s of tick */
    boot_from_a();
    (void)send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
    assert_int_equal(reboot(), 1);
    heard();
    sim_run(TICK_HZ / 4);
    assert_int_equal(state_of(1), HAL_IMAGE_ON_TRIAL);
    sim_run(TICK_HZ / 4 + TICK_HZ / 100);
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
}

/* A host that only broadcasts confirms a trial image too (before, only a
 * command addressed to the node counted: B stayed on trial and the next
 * power cycle rolled it back; this failed) */
static void test_trial_confirms_on_broadcast(void **state)
{
    (void)state;
    boot_from_a();
    (void)send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
    assert_int_equal(reboot(), 1);
    sim_run(TICK_HZ); /* 1 s, nothing heard */
    assert_int_equal(state_of(1), HAL_IMAGE_ON_TRIAL);
    heard_broadcast();
    sim_run(TICK_HZ / 100);
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
    assert_int_equal(reboot(), 1); /* and it stays */
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
}

static void test_trial_without_confirm_rolls_back(void **state)
{
    (void)state;
    boot_from_a();
    (void)send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
    assert_int_equal(reboot(), 1);
    sim_run(TICK_HZ * 2); /* the bus stays silent */
    assert_int_equal(state_of(1), HAL_IMAGE_ON_TRIAL);
    /* the next reset (the watchdog's on a board): B rejected, A again */
    assert_int_equal(reboot(), 0);
    assert_int_equal(state_of(1), HAL_IMAGE_REJECTED);
    assert_a_untouched();
}

static void test_gaps_and_duplicates(void **state)
{
    (void)state;
    boot_from_a();
    uint32_t len = IMG_BYTES, segs = (len + 5) / 6;
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, len, crc32_update(0, img, len)), FW_OK);
    uint32_t k = 0, done_upto = 0; /* a fault once per segment, the resend goes through */
    unsigned gaps = 0, dups = 0;
    while (k < segs) {
        bool fresh = k >= done_upto;
        if (fresh) {
            done_upto = k + 1;
        }
        uint8_t d[6] = {0};
        transfer_answer a;
        uint32_t send_k = k;
        if (fresh && k % 50 == 7 && k + 1 < segs) { /* a lost frame: the next one arrives first */
            send_k = k + 1;
            gaps++;
        } else if (fresh && k % 50 == 20 && k > 0) { /* a duplicate of the previous one */
            send_k = k - 1;
            dups++;
        }
        uint32_t n = len - send_k * 6 < 6 ? len - send_k * 6 : 6;
        memcpy(d, img + send_k * 6, n);
        assert_int_equal(transfer_data(send_k, d, &a), FW_OK);
        transfer_status st;
        transfer_get(&st);
        k = st.next_segment; /* the host resends from where the feeder is */
    }
    assert_true(gaps > 5 && dups > 5);
    assert_int_equal(transfer_end(), FW_OK);
    assert_int_equal(state_of(1), HAL_IMAGE_PENDING);
    assert_memory_equal(g_hw.image[1], img, HAL_IMAGE_OFF_COMMIT);
    assert_memory_equal(g_hw.image[1] + HAL_IMAGE_HEADER_BYTES, img + HAL_IMAGE_HEADER_BYTES,
                        len - HAL_IMAGE_HEADER_BYTES);
    assert_a_untouched();
}

/* A refused first block: B's bytes as they were (nothing erased). */
static void expect_refused_for(const uint8_t *data, uint32_t len, fw_status why)
{
    transfer_status st = send(data, len, crc32_update(0, data, len));
    assert_int_equal(st.state, TRANSFER_ERROR);
    assert_int_equal(st.error, TRANSFER_ERR_WRITE);
    assert_int_equal(st.detail, why);
    assert_memory_equal(g_hw.image[1], old_b, sizeof old_b);
    assert_a_untouched();
}

static void expect_refused_untouched(const uint8_t *data, uint32_t len)
{
    expect_refused_for(data, len, FW_BAD_DATA);
}

static void test_lying_images(void **state)
{
    (void)state;
    static uint8_t bad[IMG_BYTES];
    boot_from_a();
    /* another board */
    tb_build_file(bad, IMG_BYTES, HAL_IMAGE_BOARD_STM32F405_FEEDER, 1, SIM_IMAGE_ADDR_B, "1.1.0");
    expect_refused_untouched(bad, IMG_BYTES);
    /* linked for slot A (the running one) */
    tb_build_file(bad, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 0, SIM_IMAGE_ADDR_A, "1.1.0");
    expect_refused_untouched(bad, IMG_BYTES);
    /* slot B's number with A's address */
    tb_build_file(bad, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_A, "1.1.0");
    expect_refused_untouched(bad, IMG_BYTES);
    /* a length other than Begin's (sent shorter, header says IMG_BYTES) */
    memcpy(bad, img, IMG_BYTES);
    expect_refused_untouched(bad, IMG_BYTES - 64);
    /* a damaged header CRC */
    bad[20] ^= 1;
    expect_refused_untouched(bad, IMG_BYTES);
    /* a commit word in the file: B erased by then, refused, INVALID */
    memcpy(bad, img, IMG_BYTES);
    tb_commit(bad, 99);
    transfer_status st = send(bad, IMG_BYTES, crc32_update(0, bad, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_ERROR);
    assert_int_equal(st.detail, FW_BAD_DATA);
    assert_int_equal(state_of(1), HAL_IMAGE_INVALID);
    assert_a_untouched();
    /* a body that does not match its header's CRC (the header resealed) */
    memcpy(bad, img, IMG_BYTES);
    bad[IMG_BYTES - 1] ^= 0x80;
    st = send(bad, IMG_BYTES, crc32_update(0, bad, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_ERROR);
    assert_int_equal(st.error, TRANSFER_ERR_COMMIT);
    assert_int_equal(st.detail, FW_BAD_DATA);
    assert_int_equal(state_of(1), HAL_IMAGE_INVALID);
    /* the total CRC wrong (a frame corrupted on the way) */
    st = send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES) ^ 1);
    assert_int_equal(st.state, TRANSFER_ERROR);
    assert_int_equal(st.error, TRANSFER_ERR_CRC);
    assert_int_equal(state_of(1), HAL_IMAGE_INVALID);
    assert_a_untouched();
    /* lengths: too short for a header, not a multiple of 4, beyond the slot */
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, 519, 0), FW_OUT_OF_RANGE);
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, 1002, 0), FW_OUT_OF_RANGE);
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, SIM_IMAGE_SLOT_BYTES + 4, 0), FW_OUT_OF_RANGE);
    /* and the good image still goes in after all that */
    st = send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_COMPLETE);
    assert_int_equal(state_of(1), HAL_IMAGE_PENDING);
}

static void test_power_cut_after_every_word(void **state)
{
    (void)state;
    /* the words the update writes: the erase (SIM_IMAGE_SLOT_BYTES / 4),
     * the image, the two commit words */
    const long erase_words = SIM_IMAGE_SLOT_BYTES / 4, total = erase_words + IMG_BYTES / 4 + 2;
    unsigned cuts = 0, pending = 0;
    static sim_hw booted; /* the board after boot_from_a, restored for each cut */
    boot_from_a();
    booted = g_hw;
    for (long k = 0; k <= total; k = k + 997 < erase_words ? k + 997 : k < erase_words ? erase_words : k + 1) {
        g_hw = booted;
        app_init(); /* the firmware from slot A, as after boot_from_a */
        g_hw.nvm_budget = k;
        (void)send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
        transfer_abort();
        g_hw.nvm_budget = -1; /* power back */
        hal_image_state b = state_of(1);
        int run = reboot();
        assert_memory_equal(g_hw.image[0], old_a, sizeof old_a);
        if (k == total) {
            assert_int_equal(b, HAL_IMAGE_PENDING);
            assert_int_equal(run, 1);
            pending++;
        } else {
            /* never runnable half-written: the old (rejected) B, or invalid */
            assert_true(b == HAL_IMAGE_INVALID || b == HAL_IMAGE_REJECTED || b == HAL_IMAGE_EMPTY);
            assert_int_equal(run, 0);
            assert_int_equal(state_of(0), HAL_IMAGE_CONFIRMED);
        }
        cuts++;
    }
    printf("  %u power cuts (every word of the programming and the commit, every 997th of the erase): "
           "A intact every time, B pending only after the last word (%u)\n",
           cuts, pending);
    assert_int_equal(pending, 1);
}

static void test_drive_running_refused(void **state)
{
    (void)state;
    boot_from_a();
    assert_int_equal(sup_set_drive(1000, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(TICK_HZ / 5);
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, IMG_BYTES, 0), FW_WRONG_STATE);
    assert_int_equal(update_boot_command(UPDATE_BOOT_RESET), FW_WRONG_STATE);
    assert_int_equal(update_boot_command(UPDATE_BOOT_ROLLBACK), FW_WRONG_STATE);
    assert_memory_equal(g_hw.image[1], old_b, sizeof old_b);
    /* stopped: a transfer receiving refuses a start (protocol.c) */
    assert_int_equal(sup_enable(false), FW_OK);
    sim_run(TICK_HZ);
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, IMG_BYTES, 0), FW_OK);
    proto_msg en = {.cmd = PROTO_ENABLE, .node = 1, .u.enable = {.run = PROTO_RUN_START}};
    hal_can_frame f;
    assert_int_equal(proto_encode(&en, &f), 0);
    while (sim_can_collect(&f)) {
    }
    assert_int_equal(proto_encode(&en, &f), 0);
    protocol_handle(&f);
    hal_can_frame out;
    bool refused = false;
    while (sim_can_collect(&out)) {
        proto_msg m;
        if (proto_decode(&out, &m) == FW_OK && m.cmd == PROTO_COMMAND_REJECT) {
            refused = m.u.answer.reason == FW_WRONG_STATE;
        }
    }
    assert_true(refused);
    transfer_abort();
}

/* Signed by another key: refused at the first block, B untouched; the
 * review's CRC-only image (every CRC right, no signature): B written,
 * refused at the commit, never pending; a security counter below the
 * minimum: refused at the first block. Without the signature check the
 * CRC-only image became PENDING and ran: this failed. */
static void test_signed_images(void **state)
{
    (void)state;
    static uint8_t bad[IMG_BYTES];
    boot_from_a();
    tb_build_signed(bad, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_B, "1.1.0", 1, TB_KEY_B);
    expect_refused_for(bad, IMG_BYTES, FW_SIGNATURE);
    memcpy(bad, img, IMG_BYTES);
    memset(bad + HAL_IMAGE_OFF_SIGNATURE, 0, HAL_IMAGE_SIGNATURE_BYTES);
    transfer_status st = send(bad, IMG_BYTES, crc32_update(0, bad, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_ERROR);
    assert_int_equal(st.error, TRANSFER_ERR_COMMIT);
    assert_int_equal(st.detail, FW_SIGNATURE);
    assert_int_equal(state_of(1), HAL_IMAGE_INVALID);
    assert_a_untouched();
    assert_int_equal(reboot(), 0);
    /* the counter: the board at 1 (the boot raised it to the confirmed A's),
     * an image at 0 refused, at 1 taken */
    boot_from_a();
    assert_int_equal(hal_image_min_counter(), 1u);
    tb_build_signed(bad, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_B, "1.1.0", 0, TB_KEY_A);
    expect_refused_for(bad, IMG_BYTES, FW_SECURITY_COUNTER);
    tb_build_signed(bad, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_B, "0.9.0", 1, TB_KEY_A);
    st = send(bad, IMG_BYTES, crc32_update(0, bad, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_COMPLETE); /* a lower version at an equal counter: allowed */
    assert_int_equal(state_of(1), HAL_IMAGE_PENDING);
    /* no key on the board: every update refused */
    boot_from_a();
    g_hw.boot_key_none = true;
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, IMG_BYTES, 0), FW_SIGNATURE);
    g_hw.boot_key_none = false;
}

/* B on trial (not confirmed yet): an update would go into A, which holds
 * the only confirmed image: refused with NotConfirmed, A untouched; once B
 * confirmed, the update goes into A. Before the rule the trial image
 * accepted it and erased A: this failed. */
static void test_update_during_trial_refused(void **state)
{
    (void)state;
    static uint8_t img_a[IMG_BYTES];
    boot_from_a();
    (void)send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
    assert_int_equal(reboot(), 1);
    assert_int_equal(state_of(1), HAL_IMAGE_ON_TRIAL);
    assert_int_equal(update_target(), -1);
    tb_build_signed(img_a, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 0, SIM_IMAGE_ADDR_A, "1.2.0", 1, TB_KEY_A);
    assert_int_equal(transfer_begin(TRANSFER_TARGET_IMAGE, IMG_BYTES, crc32_update(0, img_a, IMG_BYTES)),
                     FW_NOT_CONFIRMED);
    assert_a_untouched();
    heard();
    sim_run(TICK_HZ);
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
    assert_int_equal(update_target(), 0);
    transfer_status st = send(img_a, IMG_BYTES, crc32_update(0, img_a, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_COMPLETE);
    assert_int_equal(state_of(0), HAL_IMAGE_PENDING);
}

/* B with counter 3 confirms: the minimum rises to 3, A (counter 1) reads
 * REJECTED (revoked), a rollback to it is refused (NoImage), the next
 * update goes into A and must carry at least 3. */
static void test_counter_rises_on_confirm(void **state)
{
    (void)state;
    static uint8_t b3[IMG_BYTES], a2[IMG_BYTES];
    boot_from_a();
    tb_build_signed(b3, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_B, "2.0.0", 3, TB_KEY_A);
    (void)send(b3, IMG_BYTES, crc32_update(0, b3, IMG_BYTES));
    assert_int_equal(reboot(), 1);
    assert_int_equal(hal_image_min_counter(), 1u); /* the boot raised it to A's, the confirmed one */
    heard();
    sim_run(TICK_HZ);
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
    assert_int_equal(hal_image_min_counter(), 3u);
    assert_int_equal(state_of(0), HAL_IMAGE_REJECTED);
    assert_int_equal(update_boot_command(UPDATE_BOOT_ROLLBACK), FW_NO_IMAGE);
    assert_int_equal(update_target(), 0);
    tb_build_signed(a2, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 0, SIM_IMAGE_ADDR_A, "2.0.1", 2, TB_KEY_A);
    transfer_status st = send(a2, IMG_BYTES, crc32_update(0, a2, IMG_BYTES));
    assert_int_equal(st.state, TRANSFER_ERROR);
    assert_int_equal(st.detail, FW_SECURITY_COUNTER);
    /* the counter survives resets and power cycles (its record) */
    assert_int_equal(reboot(), 1);
    assert_int_equal(hal_image_min_counter(), 3u);
}

/* The whole cycle A -> B -> A, phase by phase, with the power cut at each
 * word a phase writes (sampled every 997th word of an erase): after the
 * power is back the boot runs a signed image every time, and the cycle
 * goes on from there. Phases: the update of B, the boot of B (its trial
 * word), B's confirmation (its confirm word, the counter's record), the
 * update of A from B, A's boot and confirmation. */
typedef enum { PH_UPDATE, PH_BOOT, PH_CONFIRM } phase_kind;

static sim_hw snap;
static unsigned cycle_cuts, cycle_points, cycle_unrunnable;

/* Runs one phase from the snapshot with the power cut after budget words
 * (-1: none); returns the words it wrote (uncut) or -1 (cut). After a cut,
 * the board boots: a signed image must run. */
static long run_phase(phase_kind k, const uint8_t *image, long budget)
{
    g_hw = snap;
    if (k != PH_BOOT) {
        app_init(); /* the firmware as the snapshot's boot left it */
    }
    unsigned w0 = g_hw.nvm_writes, e0 = g_hw.nvm_erases;
    g_hw.nvm_budget = budget;
    if (k == PH_UPDATE) {
        (void)send(image, IMG_BYTES, crc32_update(0, image, IMG_BYTES));
        transfer_abort();
    } else if (k == PH_BOOT) {
        (void)sim_image_boot(false);
    } else {
        heard();
        sim_run(TICK_HZ * 6 / 10);
    }
    bool cut = g_hw.nvm_budget == 0;
    long used = (long)(g_hw.nvm_writes - w0) + (long)(g_hw.nvm_erases - e0) * (SIM_IMAGE_SLOT_BYTES / 4);
    g_hw.nvm_budget = -1;
    if (budget < 0 || !cut) {
        return used;
    }
    int run = reboot();
    cycle_cuts++;
    if (run < 0) {
        cycle_unrunnable++;
        fail_msg("phase %d cut after %ld words: nothing to run", k, budget);
    }
    hal_image_slot_info i;
    hal_image_slot_get((unsigned)run, &i);
    assert_true(i.state == HAL_IMAGE_ON_TRIAL || i.state == HAL_IMAGE_CONFIRMED);
    return -1;
}

/* Every cut of a phase, then the phase uncut: the snapshot after it. */
static void cut_phase(phase_kind k, const uint8_t *image)
{
    sim_hw before = g_hw;
    snap = before;
    long words = run_phase(k, image, -1);
    const long erase_words = SIM_IMAGE_SLOT_BYTES / 4;
    for (long b = 0; b < words; b = k == PH_UPDATE && b + 997 < erase_words ? b + 997
                                    : b < erase_words && k == PH_UPDATE     ? erase_words
                                                                            : b + 1) {
        snap = before;
        (void)run_phase(k, image, b);
        cycle_points++;
    }
    snap = before;
    (void)run_phase(k, image, -1); /* the phase done, the cycle goes on from it */
    if (k == PH_BOOT) {
        app_init();
    }
}

static void test_power_cut_whole_cycle(void **state)
{
    (void)state;
    static uint8_t b[IMG_BYTES], a[IMG_BYTES];
    boot_from_a();
    tb_build_signed(b, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 1, SIM_IMAGE_ADDR_B, "1.1.0", 2, TB_KEY_A);
    tb_build_signed(a, IMG_BYTES, HAL_IMAGE_BOARD_HOST_SIM, 0, SIM_IMAGE_ADDR_A, "1.2.0", 3, TB_KEY_A);
    cycle_cuts = cycle_points = cycle_unrunnable = 0;
    cut_phase(PH_UPDATE, b);
    assert_int_equal(state_of(1), HAL_IMAGE_PENDING);
    cut_phase(PH_BOOT, NULL);
    assert_int_equal(hal_image_running_slot(), 1);
    cut_phase(PH_CONFIRM, NULL);
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
    assert_int_equal(hal_image_min_counter(), 2u);
    cut_phase(PH_UPDATE, a);
    assert_int_equal(state_of(0), HAL_IMAGE_PENDING);
    cut_phase(PH_BOOT, NULL);
    assert_int_equal(hal_image_running_slot(), 0);
    cut_phase(PH_CONFIRM, NULL);
    assert_int_equal(state_of(0), HAL_IMAGE_CONFIRMED);
    assert_int_equal(hal_image_min_counter(), 3u);
    printf("  A -> B -> A: %u power cuts (every word written, every 997th of the erases), "
           "a signed image ran after each; %u without one\n",
           cycle_cuts, cycle_unrunnable);
    assert_int_equal(cycle_cuts, cycle_points); /* every point cut the power */
    assert_true(cycle_cuts > 1500);
}

static void test_rollback(void **state)
{
    (void)state;
    boot_from_a();
    /* B only rejected: nothing to roll back to */
    assert_int_equal(update_boot_command(UPDATE_BOOT_ROLLBACK), FW_NO_IMAGE);
    (void)send(img, IMG_BYTES, crc32_update(0, img, IMG_BYTES));
    assert_int_equal(reboot(), 1);
    heard();
    sim_run(TICK_HZ);
    assert_int_equal(state_of(1), HAL_IMAGE_CONFIRMED);
    /* B confirmed runs; roll back to A */
    assert_int_equal(update_boot_command(UPDATE_BOOT_ROLLBACK), FW_OK);
    assert_int_equal(state_of(1), HAL_IMAGE_REJECTED);
    sim_run(TICK_HZ / 20);
    assert_int_equal(g_hw.image_resets, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_update_trial_confirm),
        cmocka_unit_test(test_trial_without_confirm_rolls_back),
        cmocka_unit_test(test_trial_confirms_on_broadcast),
        cmocka_unit_test(test_gaps_and_duplicates),
        cmocka_unit_test(test_lying_images),
        cmocka_unit_test(test_power_cut_after_every_word),
        cmocka_unit_test(test_drive_running_refused),
        cmocka_unit_test(test_rollback),
        cmocka_unit_test(test_signed_images),
        cmocka_unit_test(test_update_during_trial_refused),
        cmocka_unit_test(test_counter_rises_on_confirm),
        cmocka_unit_test(test_power_cut_whole_cycle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
