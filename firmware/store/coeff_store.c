/* coeff_store.c - see coeff_store.h. */
#include "firmware/store/coeff_store.h"

#include <stddef.h>

#include "hal/hal_cset_nvm.h"
#include "firmware/base/bytes.h"
#include "firmware/base/deadline.h"
#include "firmware/store/config_store.h"
#include "firmware/tick/control.h"

/* Slot layout, bytes (coeff_store.h) */
enum {
    S_SEQ = 0,
    S_LEN = 4,
    S_HDR = 8,  /* the blob's header, 32 bytes */
    S_IMG = 64, /* the fw_coeffs image, 8-aligned */
    IMG_BYTES = (int)((sizeof(fw_coeffs) + 3u) & ~(size_t)3u),
    S_CRC = S_IMG + IMG_BYTES,
    S_COMMIT = S_CRC + 4,
    S_FLAGS = S_COMMIT + 4,
    S_END = S_FLAGS + 4 * COEFF_STORE_FLAG_WORDS,
};
_Static_assert((int)COEFF_STORE_RECORD_BYTES == (int)S_END, "coeff_store.h's record size");
_Static_assert(COEFF_SET_BYTES % 4 == 0, "the blob is whole words");
_Static_assert(sizeof(fw_mode_coeffs) == (size_t)4 * COEFF_SET_MODE_WORDS, "a mode's words as in the blob");
_Static_assert(offsetof(fw_coeffs, sine) % 4 == 0 && offsetof(fw_coeffs, resp) % 4 == 0, "word-aligned tables");

/* The image offset of payload word i (coeff_set.h's order). */
static uint32_t image_off(uint32_t i)
{
    static const uint16_t SCALARS[9] = {
        offsetof(fw_coeffs, sin_alpha_q30),  offsetof(fw_coeffs, g_lsb_a),         offsetof(fw_coeffs, restitution_q15),
        offsetof(fw_coeffs, resonance_cHz),  offsetof(fw_coeffs, kw_ref_q24),      offsetof(fw_coeffs, f_ref_cHz),
        offsetof(fw_coeffs, gamma2_max_q16), offsetof(fw_coeffs, phi_index_scale), offsetof(fw_coeffs, v_ref_um_s_q16),
    };
    if (i == 0) {
        return offsetof(fw_coeffs, n_modes);
    }
    if (i < COEFF_SET_W_KD) {
        return (uint32_t)offsetof(fw_coeffs, mode) + 4u * (i - 1u);
    }
    if (i == COEFF_SET_W_KD) {
        return offsetof(fw_coeffs, kd);
    }
    if (i == COEFF_SET_W_KD + 1) {
        return offsetof(fw_coeffs, cl_q30);
    }
    if (i == COEFF_SET_W_KD + 2) {
        return offsetof(fw_coeffs, resp_step_cHz);
    }
    if (i < COEFF_SET_W_SCALARS) {
        return (uint32_t)offsetof(fw_coeffs, resp) + 4u * (i - COEFF_SET_W_RESP);
    }
    if (i < COEFF_SET_W_PHI) {
        return SCALARS[i - COEFF_SET_W_SCALARS];
    }
    return (uint32_t)offsetof(fw_coeffs, phi) + 4u * (i - COEFF_SET_W_PHI);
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

static uint32_t record_crc(unsigned slot)
{
    uint32_t crc = 0;
    uint8_t buf[64];
    for (uint32_t off = 0; off < S_CRC; off += sizeof buf) {
        uint32_t n = S_CRC - off < sizeof buf ? S_CRC - off : (uint32_t)sizeof buf;
        hal_cset_read(slot, off, buf, n);
        crc = cfg_store_crc32(crc, buf, n);
    }
    return crc;
}

static bool slot_valid(unsigned slot, uint32_t *seq)
{
    if (!fits() || word_at(slot, S_LEN) != COEFF_SET_BYTES || word_at(slot, S_COMMIT) != COEFF_STORE_COMMIT) {
        return false;
    }
    if (record_crc(slot) != word_at(slot, S_CRC)) {
        return false;
    }
    *seq = word_at(slot, S_SEQ);
    return true;
}

/* Programmed activation words (not erased). */
static uint32_t toggles(unsigned slot)
{
    uint32_t n = 0;
    for (uint32_t k = 0; k < COEFF_STORE_FLAG_WORDS; k++) {
        n += word_at(slot, S_FLAGS + 4 * k) != 0xFFFFFFFFu;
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

/* The blob as it was sent, from what the slot holds: the header as
 * stored, each payload word from its place in the image. */
void coeff_store_read_blob(unsigned slot, uint32_t offset, void *dst, uint32_t len)
{
    uint8_t *d = dst;
    uint32_t cached = 0xFFFFFFFFu, w = 0;
    for (uint32_t k = 0; k < len; k++) {
        uint32_t p = offset + k;
        if (p >= COEFF_SET_BYTES) {
            d[k] = 0xFF;
            continue;
        }
        if (p < COEFF_SET_HEADER_BYTES) {
            w = word_at(slot, S_HDR + (p & ~3u));
        } else if (p / 4u != cached) {
            cached = p / 4u;
            w = word_at(slot, S_IMG + image_off((p - COEFF_SET_HEADER_BYTES) / 4u));
        }
        d[k] = (uint8_t)(w >> (8u * (p & 3u)));
    }
}

static void source_of(unsigned slot, coeff_src *src)
{
    *src = (coeff_src){.mem = NULL, .slot = slot, .len = COEFF_SET_BYTES};
}

void coeff_store_init(void)
{
    T = (sink_state){0};
}

int coeff_store_find(coeff_src *src, bool active_only)
{
    int s = newest(active_only, NULL);
    if (s >= 0) {
        source_of((unsigned)s, src);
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
        if (fits() && word_at(s, S_COMMIT) == COEFF_STORE_COMMIT && slot_active(s) && !slot_valid(s, &seq)) {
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
    if (hal_cset_program(slot, S_FLAGS + 4u * n, &zero, 4) != 0) {
        return -1;
    }
    return toggles(slot) == n + 1u ? 0 : -1;
}

int coeff_store_set_active(bool on)
{
    if (on) {
        int s = newest(false, NULL);
        if (s < 0) {
            return -1;
        }
        return slot_active((unsigned)s) ? 0 : toggle((unsigned)s);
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
    if (!sup_outputs_off()) {
        return FW_WRONG_STATE;
    }
    if (total_len != COEFF_SET_BYTES || !fits()) {
        return FW_OUT_OF_RANGE;
    }
    uint32_t seq = 0;
    int cur = newest(false, &seq);
    /* never the slot whose image the control loop runs; else not the
     * newest valid one */
    const fw_coeffs *run = control()->c;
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
            uint32_t at = o < COEFF_SET_HEADER_BYTES ? S_HDR + o : S_IMG + image_off((o - COEFF_SET_HEADER_BYTES) / 4u);
            if (hal_cset_program(T.slot, at, T.part, 4) != 0) {
                T.open = false;
                return FW_STORAGE;
            }
        }
    }
    return FW_OK;
}

/* The image's words that are not in the blob: the tick rate (from the
 * header) and the firmware's own sine table. */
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
    source_of(T.slot, &src);
    /* what the flash holds, not what was sent */
    uint32_t crc = 0;
    uint8_t buf[64];
    for (uint32_t off = 0; off < T.len; off += sizeof buf) {
        uint32_t n = T.len - off < sizeof buf ? T.len - off : (uint32_t)sizeof buf;
        coeff_store_read_blob(T.slot, off, buf, n);
        crc = cfg_store_crc32(crc, buf, n);
    }
    uint32_t tick = control()->c->tick_hz;
    if (crc != T.crc || coeff_set_check(&src, tick, NULL) != COEFF_OK) {
        return FW_BAD_DATA;
    }
    if (program_rest(T.slot) != 0) {
        return FW_STORAGE;
    }
    if (coeff_set_check_image(coeff_store_image((int)T.slot), tick) != COEFF_OK) {
        return FW_STORAGE; /* read back wrong */
    }
    uint32_t tail[2] = {record_crc(T.slot), COEFF_STORE_COMMIT};
    if (hal_cset_program(T.slot, S_CRC, &tail[0], 4) != 0 || hal_cset_program(T.slot, S_COMMIT, &tail[1], 4) != 0) {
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
