/* coeff_store.c - see coeff_store.h. */
#include "firmware/store/coeff_store.h"

#include <stddef.h>

#include "hal/hal_cset_nvm.h"
#include "firmware/base/assert.h"
#include "firmware/base/bytes.h"
#include "firmware/base/crc32.h"
#include "firmware/base/deadline.h"

/* Slot layout, bytes (coeff_store.h) */
enum {
    S_SEQ = 0,
    S_LEN = 4,
    S_HDR = 8,  /* the blob's header, 32 bytes */
    S_IMG = 64, /* the fw_coeffs image, 8-aligned */
    IMG_BYTES = (int)((sizeof(fw_coeffs) + 3u) & ~(size_t)3u),
    /* a version 1 set's image ends where the bands begin (coeffs.h) */
    IMG_V1_BYTES = (int)offsetof(fw_coeffs, bands),
    S_END = S_IMG + IMG_BYTES + 8 + 4 * COEFF_STORE_FLAG_WORDS,
};
_Static_assert((int)COEFF_STORE_RECORD_BYTES == (int)S_END, "coeff_store.h's record size");
_Static_assert(offsetof(fw_coeffs, bands) % 4 == 0 &&
                   offsetof(fw_coeffs, bands) + sizeof(fw_bands) == sizeof(fw_coeffs),
               "the bands last, word-aligned");

/* The record's tail, after its image: the CRC, the commit word and the
 * activation words; a version 1 set's (an older firmware's record) right
 * after its shorter image. */
static uint32_t s_crc_of(uint32_t len)
{
    return (uint32_t)S_IMG + (uint32_t)(len == COEFF_SET_V1_BYTES ? IMG_V1_BYTES : IMG_BYTES);
}

/* The transfer in progress. */
typedef struct {
    bool open;
    unsigned slot;
    uint32_t len, crc; /* announced by begin */
    uint32_t next;     /* bytes received */
    uint32_t seq;
    uint8_t part[4]; /* bytes of the word not yet programmed */
} sink_state;

static sink_state T;

static uint32_t word_at(unsigned slot, uint32_t off)
{
    uint8_t b[4];
    hal_cset_read(slot, off, b, 4);
    return le_get32(b);
}

static bool fits(void)
{
    return S_END <= hal_cset_slot_size();
}

/* slot's tail (s_crc_of its length word; unknown lengths as version 2) */
static uint32_t s_crc(unsigned slot)
{
    return s_crc_of(word_at(slot, S_LEN));
}

static uint32_t record_crc(unsigned slot)
{
    uint32_t crc = 0;
    uint8_t buf[64];
    const uint32_t crc_off = s_crc(slot);
    for (uint32_t off = 0; off < crc_off; off += sizeof buf) {
        uint32_t n = crc_off - off < sizeof buf ? crc_off - off : (uint32_t)sizeof buf;
        hal_cset_read(slot, off, buf, n);
        crc = crc32_update(crc, buf, n);
    }
    return crc;
}

static bool slot_valid(unsigned slot, uint32_t *seq)
{
    uint32_t len = word_at(slot, S_LEN);
    if (!fits() || (len != COEFF_SET_BYTES && len != COEFF_SET_V1_BYTES) ||
        word_at(slot, s_crc_of(len) + 4u) != COEFF_STORE_COMMIT) {
        return false;
    }
    if (record_crc(slot) != word_at(slot, s_crc_of(len))) {
        return false;
    }
    *seq = word_at(slot, S_SEQ);
    return true;
}

/* Programmed activation words (not erased). */
static uint32_t toggles(unsigned slot)
{
    uint32_t n = 0;
    const uint32_t flags_off = s_crc(slot) + 8u;
    for (uint32_t k = 0; k < COEFF_STORE_FLAG_WORDS; k++) {
        n += word_at(slot, flags_off + 4 * k) != 0xFFFFFFFFu;
    }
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
        if (!slot_valid(s, &seq) || (active_only && !slot_active(s))) {
            continue;
        }
        if (best < 0 || seq_newer(seq, best_seq)) {
            best = (int)s;
            best_seq = seq;
        }
    }
    if (seq_out) {
        *seq_out = best_seq;
    }
    return best;
}

/* The blob in slot as a source; false if the board maps no such slot. */
static bool source_of(unsigned slot, coeff_src *src)
{
    const uint8_t *base = hal_cset_map(slot);
    if (!base) {
        return false;
    }
    coeff_src_stored(src, base + S_HDR, base + S_IMG);
    return true;
}

void coeff_store_init(void)
{
    T = (sink_state){0};
}

int coeff_store_find(coeff_src *src, bool active_only)
{
    FW_ASSERT(src != 0);
    int s = newest(active_only, NULL);
    if (s < 0 || !source_of((unsigned)s, src)) {
        return -1;
    }
    return s;
}

const fw_coeffs *coeff_store_image(int slot)
{
    if (slot < 0 || slot >= HAL_CSET_SLOTS) {
        return NULL;
    }
    const uint8_t *base = hal_cset_map((unsigned)slot);
    return base ? (const fw_coeffs *)(const void *)(base + S_IMG) : NULL;
}

bool coeff_store_active_invalid(void)
{
    for (unsigned s = 0; s < HAL_CSET_SLOTS; s++) {
        uint32_t seq;
        if (fits() && word_at(s, s_crc(s) + 4u) == COEFF_STORE_COMMIT && slot_active(s) && !slot_valid(s, &seq)) {
            return true;
        }
    }
    return false;
}

static int toggle(unsigned slot)
{
    uint32_t n = toggles(slot);
    if (n >= COEFF_STORE_FLAG_WORDS) {
        return -1;
    }
    uint32_t zero = 0;
    if (hal_cset_program(slot, s_crc(slot) + 8u + 4u * n, &zero, 4) != 0) {
        return -1;
    }
    return toggles(slot) == n + 1u ? 0 : -1;
}

/* The record in slot from (valid, its activation words used up) copied
 * to the other slot with the next sequence number and its first
 * activation word programmed (active), the commit word last: a cut before
 * it leaves the copy invalid and the original the newest, inactive (the
 * state before); after it the copy is the newest, active. The other slot
 * held nothing that can run (an older set, never the running one). */
static int rewrite_active(unsigned from, uint32_t seq)
{
    unsigned to = from == 0 ? 1u : 0u;
    if (tick_coeffs() == coeff_store_image((int)to)) {
        return -1;
    }
    uint32_t head = seq + 1u;
    const uint32_t crc_off = s_crc(from), commit_off = crc_off + 4u, flags_off = crc_off + 8u;
    if (hal_cset_erase(to) != 0 || hal_cset_program(to, S_SEQ, &head, 4) != 0) {
        return -1;
    }
    uint8_t buf[64];
    for (uint32_t off = S_LEN; off < crc_off; off += sizeof buf) {
        uint32_t n = crc_off - off < sizeof buf ? crc_off - off : (uint32_t)sizeof buf;
        hal_cset_read(from, off, buf, n);
        if (hal_cset_program(to, off, buf, n) != 0) {
            return -1;
        }
    }
    uint32_t tail[2] = {record_crc(to), COEFF_STORE_COMMIT}, zero = 0;
    if (hal_cset_program(to, crc_off, &tail[0], 4) != 0 || hal_cset_program(to, flags_off, &zero, 4) != 0 ||
        hal_cset_program(to, commit_off, &tail[1], 4) != 0) {
        return -1;
    }
    uint32_t got;
    return slot_valid(to, &got) && got == head && slot_active(to) ? 0 : -1;
}

int coeff_store_set_active(bool on)
{
    if (on) {
        uint32_t seq;
        int s = newest(false, &seq);
        if (s < 0) {
            return -1;
        }
        if (slot_active((unsigned)s)) {
            return 0;
        }
        /* its activation words used up: the record rewritten afresh */
        return toggles((unsigned)s) < COEFF_STORE_FLAG_WORDS ? toggle((unsigned)s) : rewrite_active((unsigned)s, seq);
    }
    for (unsigned s = 0; s < HAL_CSET_SLOTS; s++) {
        if (slot_active(s) && toggle(s) != 0) {
            return -1;
        }
    }
    return 0;
}

coeff_stored_state coeff_store_state(void)
{
    if (T.open) {
        return COEFF_STORED_WRITING;
    }
    int s = newest(false, NULL);
    if (s < 0) {
        return COEFF_STORED_NONE;
    }
    return slot_active((unsigned)s) ? COEFF_STORED_ACTIVE : COEFF_STORED_VALID;
}

/* ---- the transfer sink ---- */

static fw_status sink_begin(uint32_t total_len, uint32_t total_crc32)
{
    T.open = false;
    if (!tick_outputs_off()) {
        return FW_WRONG_STATE;
    }
    if ((total_len != COEFF_SET_BYTES && total_len != COEFF_SET_V1_BYTES) || !fits()) {
        return FW_OUT_OF_RANGE;
    }
    uint32_t seq = 0;
    int cur = newest(false, &seq);
    /* never the slot whose image the control loop runs; else not the
     * newest valid one */
    const fw_coeffs *run = tick_coeffs();
    unsigned target = cur == 0 ? 1u : 0u;
    if (run == coeff_store_image(0)) {
        target = 1;
    } else if (run == coeff_store_image(1)) {
        target = 0;
    }
    uint32_t head[2] = {cur < 0 ? 1u : seq + 1u, total_len};
    if (hal_cset_erase(target) != 0 || hal_cset_program(target, S_SEQ, head, sizeof head) != 0) {
        return FW_STORAGE;
    }
    T = (sink_state){.open = true, .slot = target, .len = total_len, .crc = total_crc32, .seq = head[0]};
    return FW_OK;
}

static fw_status sink_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    if (!T.open) {
        return FW_WRONG_STATE;
    }
    if (offset != T.next || len > T.len - T.next) {
        return FW_OUT_OF_RANGE;
    }
    for (uint32_t i = 0; i < len; i++) {
        T.part[T.next % 4u] = data[i];
        T.next++;
        if (T.next % 4u == 0) {
            uint32_t o = T.next - 4u;
            uint32_t at = o < COEFF_SET_HEADER_BYTES ? S_HDR + o
                                                     : S_IMG + coeff_blob_image_off((o - COEFF_SET_HEADER_BYTES) / 4u);
            if (hal_cset_program(T.slot, at, T.part, 4) != 0) {
                T.open = false;
                return FW_STORAGE;
            }
        }
    }
    return FW_OK;
}

/* The image's words that are not in the blob: the tick rate (from the
 * header) and the firmware's own sine table. (A version 1 blob's record
 * ends where the bands would begin: it has none, coeff_set_bands.) */
static int program_rest(unsigned slot)
{
    uint32_t tick = word_at(slot, S_HDR + 8);
    if (hal_cset_program(slot, (uint32_t)S_IMG + (uint32_t)offsetof(fw_coeffs, tick_hz), &tick, 4) != 0) {
        return -1;
    }

    const int16_t *sine = fw_coeffs_default.sine;
    for (uint32_t i = 0; i < FW_SINE_SIZE + 1; i += 2) {
        uint32_t lo = (uint16_t)sine[i], hi = i + 1 < FW_SINE_SIZE + 1 ? (uint16_t)sine[i + 1] : 0xFFFFu;
        uint32_t w = lo | hi << 16;
        uint32_t at = (uint32_t)S_IMG + (uint32_t)offsetof(fw_coeffs, sine) + 2u * i;
        if (hal_cset_program(slot, at, &w, 4) != 0) {
            return -1;
        }
    }
    return 0;
}

static fw_status sink_commit(void)
{
    if (!T.open) {
        return FW_WRONG_STATE;
    }
    if (T.next != T.len) {
        return FW_BAD_LENGTH;
    }
    T.open = false;
    coeff_src src;
    if (!source_of(T.slot, &src)) {
        return FW_STORAGE;
    }
    /* what the flash holds, not what was sent */
    uint32_t crc = 0;
    uint8_t buf[64];
    for (uint32_t off = 0; off < T.len; off += sizeof buf) {
        uint32_t n = T.len - off < sizeof buf ? T.len - off : (uint32_t)sizeof buf;
        coeff_blob_read(&src, off, buf, n);
        crc = crc32_update(crc, buf, n);
    }
    uint32_t tick = tick_coeffs()->tick_hz;
    if (crc != T.crc || coeff_blob_check(&src, tick, NULL) != COEFF_OK) {
        return FW_BAD_DATA;
    }
    if (program_rest(T.slot) != 0) {
        return FW_STORAGE;
    }
    if (coeff_blob_check_image(coeff_store_image((int)T.slot), tick) != COEFF_OK) {
        return FW_STORAGE; /* read back wrong */
    }
    uint32_t tail[2] = {record_crc(T.slot), COEFF_STORE_COMMIT};
    const uint32_t crc_off = s_crc_of(T.len);
    if (hal_cset_program(T.slot, crc_off, &tail[0], 4) != 0 ||
        hal_cset_program(T.slot, crc_off + 4u, &tail[1], 4) != 0) {
        return FW_STORAGE;
    }
    uint32_t seq;
    if (!slot_valid(T.slot, &seq) || seq != T.seq) {
        return FW_STORAGE;
    }
    return FW_OK;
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
