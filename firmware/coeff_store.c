/* coeff_store.c - see coeff_store.h. */
#include "coeff_store.h"

#include <stddef.h>

#include "../hal/hal_cset_nvm.h"
#include "config_store.h"
#include "control.h"

enum {
    W_SEQ = 0,
    W_LEN = 1,
    W_BLOB = 2,
    BLOB_WORDS = COEFF_SET_BYTES / 4,
    W_CRC = W_BLOB + BLOB_WORDS,
    W_COMMIT = W_CRC + 1,
    W_FLAGS = W_COMMIT + 1,
    RECORD_WORDS = W_FLAGS + COEFF_STORE_FLAG_WORDS,
};
_Static_assert(COEFF_SET_BYTES % 4 == 0, "the blob is whole words");

/* The transfer in progress. */
typedef struct {
    bool open;
    unsigned slot;
    uint32_t len, crc;           /* announced by begin */
    uint32_t next;               /* bytes received */
    uint32_t seq;
    uint8_t part[4];             /* bytes of the word not yet programmed */
} sink_state;

static sink_state T;

static uint32_t word_at(unsigned slot, uint32_t w)
{
    uint8_t b[4];
    hal_cset_read(slot, 4 * w, b, 4);
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static bool fits(void)
{
    return 4u * RECORD_WORDS <= hal_cset_slot_size();
}

static uint32_t record_crc(unsigned slot)
{
    uint32_t crc = 0;
    uint8_t buf[64];
    for (uint32_t off = 0; off < 4u * W_CRC; off += sizeof buf) {
        uint32_t n = 4u * W_CRC - off < sizeof buf ? 4u * W_CRC - off : (uint32_t)sizeof buf;
        hal_cset_read(slot, off, buf, n);
        crc = cfg_store_crc32(crc, buf, n);
    }
    return crc;
}

static bool slot_valid(unsigned slot, uint32_t *seq)
{
    if (!fits() || word_at(slot, W_LEN) != COEFF_SET_BYTES || word_at(slot, W_COMMIT) != COEFF_STORE_COMMIT)
        return false;
    if (record_crc(slot) != word_at(slot, W_CRC))
        return false;
    *seq = word_at(slot, W_SEQ);
    return true;
}

/* Programmed activation words (not erased). */
static uint32_t toggles(unsigned slot)
{
    uint32_t n = 0;
    for (uint32_t k = 0; k < COEFF_STORE_FLAG_WORDS; k++)
        n += word_at(slot, W_FLAGS + k) != 0xFFFFFFFFu;
    return n;
}

static bool slot_active(unsigned slot)
{
    return (toggles(slot) & 1u) != 0;
}

/* The newest valid slot (active_only: among the active ones), or -1. */
static int newest(bool active_only, uint32_t *seq_out)
{
    int best = -1;
    uint32_t best_seq = 0;
    for (unsigned s = 0; s < HAL_CSET_SLOTS; s++) {
        uint32_t seq;
        if (!slot_valid(s, &seq) || (active_only && !slot_active(s)))
            continue;
        if (best < 0 || (int32_t)(seq - best_seq) > 0) {
            best = (int)s;
            best_seq = seq;
        }
    }
    if (seq_out)
        *seq_out = best_seq;
    return best;
}

static void slot_read(const void *ctx, uint32_t offset, void *dst, uint32_t len)
{
    unsigned slot = (unsigned)*(const uint8_t *)ctx;
    hal_cset_read(slot, 4u * W_BLOB + offset, dst, len);
}

static const uint8_t SLOT_IDS[HAL_CSET_SLOTS] = {0, 1};

static void source_of(unsigned slot, coeff_src *src)
{
    src->read = slot_read;
    src->ctx = &SLOT_IDS[slot];
    src->len = COEFF_SET_BYTES;
}

void coeff_store_init(void)
{
    T = (sink_state){0};
}

int coeff_store_find(coeff_src *src, bool active_only)
{
    int s = newest(active_only, NULL);
    if (s >= 0)
        source_of((unsigned)s, src);
    return s;
}

bool coeff_store_active_invalid(void)
{
    for (unsigned s = 0; s < HAL_CSET_SLOTS; s++) {
        uint32_t seq;
        if (fits() && word_at(s, W_COMMIT) == COEFF_STORE_COMMIT && slot_active(s) && !slot_valid(s, &seq))
            return true;
    }
    return false;
}

static int toggle(unsigned slot)
{
    uint32_t n = toggles(slot);
    if (n >= COEFF_STORE_FLAG_WORDS)
        return -1;
    uint32_t zero = 0;
    if (hal_cset_program(slot, 4u * (W_FLAGS + n), &zero, 4) != 0)
        return -1;
    return toggles(slot) == n + 1u ? 0 : -1;
}

int coeff_store_set_active(bool on)
{
    if (on) {
        int s = newest(false, NULL);
        if (s < 0)
            return -1;
        return slot_active((unsigned)s) ? 0 : toggle((unsigned)s);
    }
    for (unsigned s = 0; s < HAL_CSET_SLOTS; s++)
        if (slot_active(s) && toggle(s) != 0)
            return -1;
    return 0;
}

coeff_stored_state coeff_store_state(void)
{
    if (T.open)
        return COEFF_STORED_WRITING;
    int s = newest(false, NULL);
    if (s < 0)
        return COEFF_STORED_NONE;
    return slot_active((unsigned)s) ? COEFF_STORED_ACTIVE : COEFF_STORED_VALID;
}

/* ---- the transfer sink ---- */

static sup_reject sink_begin(uint32_t total_len, uint32_t total_crc32)
{
    T.open = false;
    if (!sup_outputs_off())
        return SUP_REJ_WRONG_STATE;
    if (total_len != COEFF_SET_BYTES || !fits())
        return SUP_REJ_OUT_OF_RANGE;
    uint32_t seq = 0;
    int cur = newest(false, &seq);
    unsigned target = cur == 0 ? 1u : 0u;
    uint32_t head[2] = {cur < 0 ? 1u : seq + 1u, total_len};
    if (hal_cset_erase(target) != 0 || hal_cset_program(target, 0, head, sizeof head) != 0)
        return SUP_REJ_STORAGE;
    T = (sink_state){.open = true, .slot = target, .len = total_len, .crc = total_crc32, .seq = head[0]};
    return SUP_OK;
}

static sup_reject sink_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    if (!T.open)
        return SUP_REJ_WRONG_STATE;
    if (offset != T.next || len > T.len - T.next)
        return SUP_REJ_OUT_OF_RANGE;
    for (uint32_t i = 0; i < len; i++) {
        T.part[T.next % 4u] = data[i];
        T.next++;
        if (T.next % 4u == 0) {
            if (hal_cset_program(T.slot, 4u * W_BLOB + T.next - 4u, T.part, 4) != 0) {
                T.open = false;
                return SUP_REJ_STORAGE;
            }
        }
    }
    return SUP_OK;
}

static sup_reject sink_commit(void)
{
    if (!T.open)
        return SUP_REJ_WRONG_STATE;
    if (T.next != T.len)
        return SUP_REJ_BAD_LENGTH;
    T.open = false;
    coeff_src src;
    source_of(T.slot, &src);
    /* what the flash holds, not what was sent */
    uint32_t crc = 0;
    uint8_t buf[64];
    for (uint32_t off = 0; off < T.len; off += sizeof buf) {
        uint32_t n = T.len - off < sizeof buf ? T.len - off : (uint32_t)sizeof buf;
        src.read(src.ctx, off, buf, n);
        crc = cfg_store_crc32(crc, buf, n);
    }
    if (crc != T.crc || coeff_set_check(&src, control()->c->tick_hz, NULL) != COEFF_OK)
        return SUP_REJ_BAD_DATA;
    uint32_t tail[2] = {record_crc(T.slot), COEFF_STORE_COMMIT};
    if (hal_cset_program(T.slot, 4u * W_CRC, &tail[0], 4) != 0 ||
        hal_cset_program(T.slot, 4u * W_COMMIT, &tail[1], 4) != 0)
        return SUP_REJ_STORAGE;
    uint32_t seq;
    if (!slot_valid(T.slot, &seq) || seq != T.seq)
        return SUP_REJ_STORAGE;
    return SUP_OK;
}

static void sink_abort(void)
{
    T.open = false;
}

const transfer_sink coeff_store_sink = {
    .begin = sink_begin,
    .write = sink_write,
    .commit = sink_commit,
    .abort = sink_abort,
};
