/* update.c - see update.h. */
#include "firmware/app/update.h"

#include "firmware/app/coeff_set.h"
#include "firmware/app/supervisor.h"
#include "firmware/base/deadline.h"
#include "firmware/boot/common/update_writer.h"
#include "firmware/tick/tick.h"

/* BACKGROUND only. */
typedef struct {
    hal_image_slot_info info[HAL_IMAGE_SLOTS];
    bool info_ok[HAL_IMAGE_SLOTS]; /* info[] is the slot's present content */
    int target;                    /* hal_image_update_target(), valid while target_ok */
    bool target_ok;
    /* the transfer into a slot */
    int slot; /* the target of the transfer receiving, -1 none */
    upd_writer writer;
    /* BootCommand's reset */
    bool reset_pending;
    hal_boot_request reset_req;
    uint32_t reset_at; /* tick_count() */
    /* self-confirmation */
    bool must_confirm; /* running from a slot ON_TRIAL, not confirmed yet */
    bool heard;        /* a command addressed to us was carried out */
} update_ctx;

static update_ctx U = {.slot = -1};

const hal_image_slot_info *update_slot(unsigned slot)
{
    if (slot >= HAL_IMAGE_SLOTS) {
        slot = 0;
    }
    /* a slot's state costs a CRC over its image: once, then after writes */
    if (!U.info_ok[slot]) {
        hal_image_slot_get(slot, &U.info[slot]);
        U.info_ok[slot] = true;
    }
    return &U.info[slot];
}

static void forget(unsigned slot)
{
    if (slot < HAL_IMAGE_SLOTS) {
        U.info_ok[slot] = false;
    }
    U.target_ok = false;
}

int update_target(void)
{
    /* the board reads both slots for it (two CRCs): once, then after writes */
    if (!U.target_ok) {
        U.target = hal_image_update_target();
        U.target_ok = true;
    }
    return U.target;
}

uint8_t update_slot_flags(unsigned slot)
{
    const hal_image_slot_info *i = update_slot(slot);
    int run = hal_image_running_slot();
    return (uint8_t)(((unsigned)i->state & UPDATE_SLOT_STATE_MASK) | (run == (int)slot ? UPDATE_SLOT_RUNNING : 0u) |
                     (hal_image_slot_writable(slot) ? UPDATE_SLOT_WRITABLE : 0u) |
                     (update_target() == (int)slot ? UPDATE_SLOT_TARGET : 0u));
}

bool update_confirmed(void)
{
    return !U.must_confirm;
}

bool update_reset_pending(void)
{
    return U.reset_pending;
}

void update_heard_bus(void)
{
    U.heard = true;
}

/* ---- the sink: update_writer.c over hal_image.h ---- */

static int w_erase(void *ctx, unsigned slot)
{
    (void)ctx;
    forget(slot);
    return hal_image_erase(slot);
}

static int w_program(void *ctx, unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    (void)ctx;
    forget(slot);
    return hal_image_program(slot, offset, data, len);
}

static int w_read(void *ctx, unsigned slot, uint32_t offset, void *data, uint32_t len)
{
    (void)ctx;
    return hal_image_read(slot, offset, data, len);
}

static int w_header_ok(void *ctx, unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    (void)ctx;
    return hal_image_header_ok(slot, bytes);
}

static const upd_flash slot_flash = {0, w_erase, w_program, w_read, w_header_ok};

static fw_status sink_begin(uint32_t total_len, uint32_t total_crc32)
{
    (void)total_crc32; /* the transfer checks it at End; the slot's own CRCs at commit */
    if (U.reset_pending) {
        return FW_WRONG_STATE; /* a BootCommand's reset is on its way */
    }
    if (U.must_confirm) {
        /* on trial: the other slot holds the only image known to run */
        return FW_NOT_CONFIRMED;
    }
    const upd_trust trust = {.pub = hal_image_boot_key(), .min_counter = hal_image_min_counter()};
    int t = update_target();
    if (t < 0) {
        return upd_begin(&U.writer, &slot_flash, -1, 0, 0, total_len, &trust);
    }
    /* newer than the other slot's: the bootloader runs the higher commit
     * (0, refused: the 2^32 - 2 updates of the sequence are spent) */
    uint32_t prev = update_slot((unsigned)(1 - t))->commit; /* 0 (none) .. 0xFFFFFFFE */
    uint32_t commit = prev < HAL_IMAGE_ERASED - 1u ? prev + 1u : 0u;
    fw_status r = upd_begin(&U.writer, &slot_flash, t, hal_image_slot_size((unsigned)t), commit, total_len, &trust);
    U.slot = r == FW_OK ? t : -1;
    return r;
}

static fw_status sink_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    return upd_write(&U.writer, offset, data, len);
}

static fw_status sink_commit(void)
{
    int s = U.slot;
    U.slot = -1;
    fw_status r = upd_commit(&U.writer);
    if (r != FW_OK || s < 0) {
        return r;
    }
    forget((unsigned)s);
    /* the board's verdict, as its bootloader will decide it */
    return update_slot((unsigned)s)->state == HAL_IMAGE_PENDING ? FW_OK : FW_BAD_DATA;
}

static void sink_abort(void)
{
    /* a slot written in part has no commit: INVALID, never run */
    upd_abort(&U.writer);
    U.slot = -1;
}

const transfer_sink update_image_sink = {
    .begin = sink_begin,
    .write = sink_write,
    .commit = sink_commit,
    .abort = sink_abort,
};

/* ---- BootCommand, confirmation ---- */

static bool drive_idle(void)
{
    sup_status st;
    sup_get_status(&st);
    return st.state == SUP_IDLE;
}

void update_init(void)
{
    U = (update_ctx){.slot = -1};
    int run = hal_image_running_slot();
    U.must_confirm = (run == 0 || run == 1) && update_slot((unsigned)run)->state == HAL_IMAGE_ON_TRIAL;
}

fw_status update_boot_command(uint8_t action)
{
    if (action < UPDATE_BOOT_RESET || action > UPDATE_BOOT_BOOT) {
        return FW_BAD_VALUE;
    }
    if (action == UPDATE_BOOT_BOOT || !drive_idle() || transfer_receiving() || U.reset_pending) {
        return FW_WRONG_STATE;
    }
    hal_boot_request req = action == UPDATE_BOOT_STAY ? HAL_BOOT_STAY : HAL_BOOT_RUN;
    if (action == UPDATE_BOOT_ROLLBACK) {
        int run = hal_image_running_slot();
        if ((run != 0 && run != 1) || update_slot((unsigned)(1 - run))->state != HAL_IMAGE_CONFIRMED) {
            return FW_NO_IMAGE;
        }
        forget((unsigned)run);
        if (hal_image_set_word((unsigned)run, HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT) != 0) {
            return FW_STORAGE;
        }
        U.must_confirm = false; /* rejected: never confirm it now */
    }
    U.reset_pending = true;
    U.reset_req = req;
    U.reset_at = tick_count() + tick_coeffs()->tick_hz / 1000u * UPDATE_RESET_DELAY_MS;
    return FW_OK;
}

static bool checks_pass(void)
{
    sup_status st;
    sup_get_status(&st);
    coeff_active_info a;
    coeff_set_active(&a);
    /* the configuration is loaded or defaulted by cfg_init, always */
    return (st.faults & (SUP_FAULT_LATCHING | SUP_FLAG_DEGRADED)) == 0 && !a.boot_fallback;
}

static void confirm_poll(void)
{
    uint32_t hz = tick_coeffs()->tick_hz;
    if (!U.must_confirm || !U.heard || tick_count() < hz / 1000u * UPDATE_CONFIRM_MS || !checks_pass() ||
        !drive_idle()) {
        return;
    }
    unsigned run = (unsigned)hal_image_running_slot();
    /* a refusal (the outputs came on meanwhile) is tried again next pass */
    if (hal_image_set_word(run, HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM) == 0) {
        U.must_confirm = false;
        /* confirmed: the minimum security counter rises to this image's,
         * so nothing below it runs or installs again. A failure (or a
         * power cut now) is made good by the bootloader at the next start,
         * from the confirmed image itself (boot_counter_floor) */
        if (hal_image_raise_counter(update_slot(run)->header.security_counter) != 0) {
            /* the bootloader raises it at the next start */
        }
        forget(run);
        forget(1u - run); /* the other slot may read REJECTED now (below the minimum) */
    }
}

void update_poll(void)
{
    if (U.reset_pending && deadline_reached(tick_count(), U.reset_at)) {
        U.reset_pending = false;
        hal_image_reset(U.reset_req); /* returns on host-sim only */
        return;
    }
    confirm_poll();
}
