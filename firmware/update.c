/* update.c - see update.h. */
#include "update.h"

#include "app.h"
#include "coeff_set.h"
#include "crc32.h"
#include "control.h"

enum {
    HDR_BYTES = 48,              /* header bytes 0..47: the fields */
    HDR_CRC_SPAN = 44,           /* header_crc covers bytes 0..43 */
    READ_CHUNK = 64,             /* the commit's read-back, bytes per hal_image_read */
};

/* BACKGROUND only. */
typedef struct {
    hal_image_slot_info info[HAL_IMAGE_SLOTS];
    bool info_ok[HAL_IMAGE_SLOTS]; /* info[] is the slot's present content */
    int target;                  /* hal_image_update_target(), valid while target_ok */
    bool target_ok;
    /* the transfer into a slot */
    int slot;                    /* the target of the transfer receiving, -1 none */
    uint32_t length;             /* Begin's */
    bool erased;                 /* the header passed and the slot was erased */
    hal_image_header hdr;        /* the incoming header (checked at offset 0) */
    /* BootCommand's reset */
    bool reset_pending;
    hal_boot_request reset_req;
    uint32_t reset_at;           /* app_ticks() */
    /* self-confirmation */
    bool must_confirm;           /* running from a slot ON_TRIAL, not confirmed yet */
    bool heard;                  /* a command addressed to us was carried out */
} update_ctx;

static update_ctx U = {.slot = -1};

static uint32_t rd32(const uint8_t *d, unsigned at)
{
    return (uint32_t)d[at] | (uint32_t)d[at + 1] << 8 | (uint32_t)d[at + 2] << 16 | (uint32_t)d[at + 3] << 24;
}

const hal_image_slot_info *update_slot(unsigned slot)
{
    if (slot >= HAL_IMAGE_SLOTS)
        slot = 0;
    /* a slot's state costs a CRC over its image: once, then after writes */
    if (!U.info_ok[slot]) {
        hal_image_slot_get(slot, &U.info[slot]);
        U.info_ok[slot] = true;
    }
    return &U.info[slot];
}

static void forget(unsigned slot)
{
    if (slot < HAL_IMAGE_SLOTS)
        U.info_ok[slot] = false;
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

/* ---- the sink ---- */

static sup_reject sink_begin(uint32_t total_len, uint32_t total_crc32)
{
    (void)total_crc32; /* the transfer checks it at End; the slot's own CRCs at commit */
    if (U.reset_pending)
        return SUP_REJ_WRONG_STATE; /* a BootCommand's reset is on its way */
    int t = update_target();
    if (t < 0)
        return SUP_REJ_SLOT_READ_ONLY;
    if (total_len < UPDATE_MIN_BYTES || total_len % 4u || total_len > hal_image_slot_size((unsigned)t))
        return SUP_REJ_OUT_OF_RANGE;
    U.slot = t;
    U.length = total_len;
    U.erased = false;
    return SUP_OK;
}

/* The incoming header (bytes 0..47 of the first block), by the
 * bootloader's rules for the target slot and this board, and its length
 * Begin's; nothing is touched before it passed. */
static bool header_ok(const uint8_t *d)
{
    hal_image_header *h = &U.hdr;
    h->magic = rd32(d, 0);
    h->length = rd32(d, 28);
    h->body_crc = rd32(d, 32);
    h->header_crc = rd32(d, 44);
    return hal_image_header_ok((unsigned)U.slot, d) && h->magic == HAL_IMAGE_MAGIC && h->length == U.length;
}

/* The state words travel erased: a file that carries one (a commit, a
 * confirm) would be a state nobody decided. */
static bool state_words_erased(uint32_t offset, const uint8_t *data, uint32_t len)
{
    for (uint32_t at = HAL_IMAGE_OFF_COMMIT; at <= HAL_IMAGE_OFF_REJECT; at += 4)
        if (at >= offset && at + 4u <= offset + len && rd32(data, at - offset) != HAL_IMAGE_ERASED)
            return false;
    return true;
}

static sup_reject sink_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    if (U.slot < 0)
        return SUP_REJ_WRONG_STATE;
    unsigned s = (unsigned)U.slot;
    if (offset == 0) {
        if (len < HDR_BYTES || !header_ok(data))
            return SUP_REJ_BAD_DATA;
    } else if (!U.erased) {
        return SUP_REJ_WRONG_STATE;
    }
    if (!state_words_erased(offset, data, len))
        return SUP_REJ_BAD_DATA;
    if (offset == 0) {
        forget(s);
        if (hal_image_erase(s) != 0)
            return SUP_REJ_STORAGE;
        U.erased = true;
    }
    forget(s);
    return hal_image_program(s, offset, data, len) == 0 ? SUP_OK : SUP_REJ_STORAGE;
}

/* CRC-32 of the slot's bytes [from, to), read back from the board. */
static bool slot_crc(unsigned s, uint32_t from, uint32_t to, uint32_t *crc)
{
    uint8_t buf[READ_CHUNK];
    uint32_t c = 0;
    for (uint32_t at = from; at < to; at += READ_CHUNK) { /* bounded: to <= the slot's size */
        uint32_t n = to - at < READ_CHUNK ? to - at : READ_CHUNK;
        if (hal_image_read(s, at, buf, n) != 0)
            return false;
        c = crc32_update(c, buf, n);
    }
    *crc = c;
    return true;
}

static sup_reject sink_commit(void)
{
    if (U.slot < 0 || !U.erased)
        return SUP_REJ_WRONG_STATE;
    unsigned s = (unsigned)U.slot;
    int other = 1 - U.slot;
    U.slot = -1;
    uint32_t hcrc, bcrc;
    if (!slot_crc(s, 0, HDR_CRC_SPAN, &hcrc) || !slot_crc(s, HAL_IMAGE_HEADER_BYTES, U.length, &bcrc))
        return SUP_REJ_STORAGE;
    if (hcrc != U.hdr.header_crc || bcrc != U.hdr.body_crc)
        return SUP_REJ_BAD_DATA;
    /* newer than the other slot's: the bootloader runs the higher commit */
    uint32_t prev = update_slot((unsigned)other)->commit; /* 0 (none) .. 0xFFFFFFFE */
    if (prev >= HAL_IMAGE_ERASED - 1u)
        return SUP_REJ_STORAGE; /* 2^32 - 2 updates: the sequence is spent */
    uint32_t commit = prev + 1u;
    forget(s);
    if (hal_image_set_word(s, HAL_IMAGE_OFF_COMMIT, commit) != 0 ||
        hal_image_set_word(s, HAL_IMAGE_OFF_COMMIT_CHECK, ~commit) != 0)
        return SUP_REJ_STORAGE;
    /* the board's verdict, as its bootloader will decide it */
    return update_slot(s)->state == HAL_IMAGE_PENDING ? SUP_OK : SUP_REJ_BAD_DATA;
}

static void sink_abort(void)
{
    /* a slot written in part has no commit: INVALID, never run */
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

sup_reject update_boot_command(uint8_t action)
{
    if (action < UPDATE_BOOT_RESET || action > UPDATE_BOOT_BOOT)
        return SUP_REJ_BAD_VALUE;
    if (action == UPDATE_BOOT_BOOT || !drive_idle() || transfer_receiving() || U.reset_pending)
        return SUP_REJ_WRONG_STATE;
    hal_boot_request req = action == UPDATE_BOOT_STAY ? HAL_BOOT_STAY : HAL_BOOT_RUN;
    if (action == UPDATE_BOOT_ROLLBACK) {
        int run = hal_image_running_slot();
        if ((run != 0 && run != 1) || update_slot((unsigned)(1 - run))->state != HAL_IMAGE_CONFIRMED)
            return SUP_REJ_NO_IMAGE;
        forget((unsigned)run);
        if (hal_image_set_word((unsigned)run, HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT) != 0)
            return SUP_REJ_STORAGE;
        U.must_confirm = false; /* rejected: never confirm it now */
    }
    U.reset_pending = true;
    U.reset_req = req;
    U.reset_at = app_ticks() + control()->c->tick_hz / 1000u * UPDATE_RESET_DELAY_MS;
    return SUP_OK;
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
    uint32_t hz = control()->c->tick_hz;
    if (!U.must_confirm || !U.heard || app_ticks() < hz / 1000u * UPDATE_CONFIRM_MS || !checks_pass() ||
        !drive_idle())
        return;
#ifdef FW_TEST_STALL_BEFORE_CONFIRM
    /* the test build of an image that never confirms: the main loop stops
     * here, the tick then sees it stall and the watchdog resets the board */
    for (;;) {
    }
#else
    unsigned run = (unsigned)hal_image_running_slot();
    /* a refusal (the outputs came on meanwhile) is tried again next pass */
    if (hal_image_set_word(run, HAL_IMAGE_OFF_CONFIRM, HAL_IMAGE_CONFIRM) == 0) {
        U.must_confirm = false;
        forget(run);
    }
#endif
}

void update_poll(void)
{
    if (U.reset_pending && (int32_t)(app_ticks() - U.reset_at) >= 0) {
        U.reset_pending = false;
        hal_image_reset(U.reset_req); /* returns on host-sim only */
        return;
    }
    confirm_poll();
}
