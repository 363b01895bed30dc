/* coeff_blob.h - a coefficient set's format: the model-dependent part of
 * fw_coeffs (coeffs.h) as a binary blob that `feeder-model codegen --blob`
 * writes, the firmware stores (coeff_store.h) and validates before it can
 * ever run (coeff_blob_check), and the host tools send. A format header:
 * what a host tool needs of it needs nothing else of the firmware.
 *
 * The blob layout (version 2; version 1 is the same without the bands,
 * and still loads: a set without bands) is defined here and only here; the model
 * (model/codegen.c, codegen_write_blob) writes it by this description, and
 * tests/firmware/test_coeff_set.c checks that what the firmware reads back is
 * exactly the fw_coeffs host-sim builds at run time from the same params.
 * Every field is a 32-bit little-endian word (int32 two's complement unless
 * marked u32); no padding, no struct images.
 *
 *   header (COEFF_SET_HEADER_BYTES = 32):
 *     0  u32 magic          COEFF_SET_MAGIC ("FCS1" in memory order)
 *     4  u32 version        COEFF_SET_VERSION
 *     8  u32 tick_hz        the tick rate the set was computed for
 *    12  u32 payload_len    bytes of payload (COEFF_SET_PAYLOAD_BYTES; v1
 *                           COEFF_SET_V1_PAYLOAD_BYTES)
 *    16  u32 payload_crc    CRC-32 of the payload (crc32_update, zlib's)
 *    20  u32 set_id         given to codegen (--set-id), else payload_crc
 *    24  u32 resonance_cHz  first resonance, 0.01 Hz (= the payload's)
 *    28  u32 header_crc     CRC-32 of bytes 0..27
 *   payload (word index from the payload start):
 *     0            n_modes (u32, 1..COEFF_SET_MODES)
 *     1 + 11 r     mode r (r = 0..COEFF_SET_MODES-1; modes >= n_modes all 0):
 *                  a11 a12 a21 a22 b1 b2 w kp kq lp lq
 *     45           kd
 *     46           cl_q30
 *     47           resp_step_cHz
 *     48 + 2 i     resp[i][0], resp[i][1]   (i = 0..COEFF_SET_RESP-1)
 *     1072..1080   sin_alpha_q30 g_lsb_a restitution_q15 resonance_cHz
 *                  kw_ref_q24 f_ref_cHz gamma2_max_q16 phi_index_scale
 *                  v_ref_um_s_q16
 *     1081 + i     phi[i] (u32, i = 0..COEFF_SET_PHI-1)
 *     2105..2108   bands: n_steps (u32) f_first_cHz f_step_cHz
 *                  restitution_q15 (version 2 only)
 *     2109 + 3 (4 k + j)  step k's band j (k < COEFF_SET_BAND_STEPS, j <
 *                  COEFF_SET_BAND_SLOTS): kind lo_g2_q16 hi_g2_q16
 *                  (coeffs.h fw_bands)
 *   The sine table is not in the blob: it is the firmware's own.
 *
 * Validation (coeff_blob_check), all integer; every field the tick reads
 * within its range of coeff_bounds.h (the one place the generator, this
 * check and the analysis read), and:
 *   header: magic, version, header CRC, payload_len, payload CRC, tick_hz
 *           equal to the running tick, header resonance = payload's;
 *   n_modes 1..FW_MAX_MODES, unused modes zero;
 *   each mode: A stable, i.e. both eigenvalues inside the unit circle
 *           (Jury: |det A| < 1 and |trace A| < 1 + det A, det in Q2.62,
 *           compared at Q1.31, each with a margin of 2^-20, so an
 *           undamped mode is refused), no entry -2^31; w increasing with
 *           r; kp the mode's own -w^2 / 2^34, kq in 0..-2 zeta_max |kp|;
 *           |b|, |lp|, |lq| bounded, the first mode's b not 0; its states
 *           within 2^28 for any drive (coeff_loop.h coeff_mode_state_bound),
 *           and over all modes C x within 2^26 and ydot within 2^23;
 *   the corrected loop A (I - L C), which the observer iterates with the
 *           sensor on, stable (coeff_loop.h coeff_loop_stable);
 *   0 <= cl_q30 < 2^30 (C L = CPC'/(CPC' + R) lies in [0, 1));
 *   resp_step_cHz > 0 and the table reaches f_ref (|511 step - f_ref| <=
 *           256 cHz, the generator's rounding); |resp| < 2^30 each part;
 *   f_ref_cHz <= 50 tick_hz (Nyquist);
 *   resonance: 10 Hz..f_ref, and within 0.5..2 x the first mode's w;
 *   the speed table's index: at gamma2_max - 1 (the largest Gamma^2 the
 *           tick indexes with) at most FW_PHI_SIZE - 2, and the scale
 *           within 1/1024 of (FW_PHI_SIZE - 1) / (gamma2_max - 1);
 *   phi[i] < 2^31 (Phi < 128: transport.c's int32), phi[0] = 0 (no
 *           transport at lift-off);
 *   the bands (COEFF_BAD_BANDS): as coeff_bounds.h says, every word.
 *
 * The blob's payload words have their places in a fw_coeffs image
 * (coeff_blob_image_off): the store programs each at its field's offset,
 * so that a stored set runs in place, and reads the blob back from there
 * (a coeff_src of a header and an image).
 *
 * The sizes are the format's (version 2): the firmware's own (coeffs.h
 * FW_MAX_MODES, FW_RESP_SIZE, FW_PHI_SIZE) must equal them
 * (coeff_blob.c asserts it at compile time).
 *
 * Who calls: the check and the parse BACKGROUND (they read a whole blob);
 * the rest any context. */
#ifndef FW_COEFF_BLOB_H
#define FW_COEFF_BLOB_H

#include <stdbool.h>
#include <stdint.h>

/* the firmware's struct (firmware/tick/coeffs.h); only named here */
typedef struct fw_coeffs fw_coeffs;

#define COEFF_SET_MAGIC 0x31534346u /* bytes 'F' 'C' 'S' '1' */
enum {
    COEFF_SET_VERSION = 2,
    COEFF_SET_VERSION_NO_BANDS = 1, /* the same without the bands: no bands */
    COEFF_SET_MODES = 4,            /* modes in the blob (unused ones zero) */
    COEFF_SET_RESP = 512,           /* response table entries */
    COEFF_SET_PHI = 1024,           /* speed table entries */
    COEFF_SET_SCALAR_WORDS = 9,
    COEFF_SET_HEADER_BYTES = 32,
    COEFF_SET_MODE_WORDS = 11,
    COEFF_SET_W_KD = 1 + COEFF_SET_MODE_WORDS * COEFF_SET_MODES,
    COEFF_SET_W_RESP = COEFF_SET_W_KD + 3,
    COEFF_SET_W_SCALARS = COEFF_SET_W_RESP + 2 * COEFF_SET_RESP,
    COEFF_SET_W_PHI = COEFF_SET_W_SCALARS + COEFF_SET_SCALAR_WORDS,
    COEFF_SET_BAND_STEPS = 4, /* frequency steps of the bands */
    COEFF_SET_BAND_SLOTS = 4, /* bands per step */
    COEFF_SET_W_BANDS = COEFF_SET_W_PHI + COEFF_SET_PHI,
    COEFF_SET_BAND_WORDS = 4 + 3 * COEFF_SET_BAND_STEPS * COEFF_SET_BAND_SLOTS,
    COEFF_SET_V1_PAYLOAD_WORDS = COEFF_SET_W_BANDS,
    COEFF_SET_V1_PAYLOAD_BYTES = 4 * COEFF_SET_V1_PAYLOAD_WORDS,
    COEFF_SET_V1_BYTES = COEFF_SET_HEADER_BYTES + COEFF_SET_V1_PAYLOAD_BYTES,
    COEFF_SET_PAYLOAD_WORDS = COEFF_SET_W_BANDS + COEFF_SET_BAND_WORDS,
    COEFF_SET_PAYLOAD_BYTES = 4 * COEFF_SET_PAYLOAD_WORDS,
    COEFF_SET_BYTES = COEFF_SET_HEADER_BYTES + COEFF_SET_PAYLOAD_BYTES,
};

/* Why a blob was refused (DeviceInfo's stored-set detail; the command's
 * answer is FW_BAD_DATA for all of them). */
typedef enum {
    COEFF_OK = 0,
    COEFF_BAD_MAGIC = 1,
    COEFF_BAD_VERSION = 2,
    COEFF_BAD_HEADER_CRC = 3,
    COEFF_BAD_LENGTH = 4,  /* payload_len or the blob's size */
    COEFF_BAD_CRC = 5,     /* payload CRC */
    COEFF_BAD_TICK = 6,    /* computed for another tick rate */
    COEFF_BAD_MODES = 7,   /* n_modes, or an unused mode not zero */
    COEFF_BAD_MATRIX = 8,  /* an update matrix that is no contraction */
    COEFF_BAD_GAIN = 9,    /* w, kp, kq, cl out of bounds */
    COEFF_BAD_TABLE = 10,  /* resp or phi table out of range */
    COEFF_BAD_SCALAR = 11, /* geometry, scalings, resonance */
    COEFF_BAD_BANDS = 12,  /* the multi-motion bands */
} coeff_status;

/* Where a blob's bytes are: in RAM (mem), or as the store keeps it (mem
 * NULL): its header as sent, its payload words at their fields' places in
 * a fw_coeffs image (both in memory: the store's slots are mapped). No
 * function pointer, so the stack-depth analysis follows every call. */
typedef struct {
    const uint8_t *mem;    /* the blob in RAM, or NULL */
    const uint8_t *header; /* mem NULL: the blob's COEFF_SET_HEADER_BYTES */
    const uint8_t *image;  /* mem NULL: the fw_coeffs image holding its payload */
    uint32_t len;          /* bytes available (a stored one: COEFF_SET_BYTES, or
                              COEFF_SET_V1_BYTES if its header says so) */
} coeff_src;

/* What a valid blob's header says. */
typedef struct {
    uint32_t tick_hz, set_id, crc, resonance_cHz;
    bool bands; /* version 2: the set carries its bands (maybe none) */
} coeff_blob_info;

/* Any: a blob held in RAM (len bytes) as a source. */
void coeff_src_mem(coeff_src *src, const uint8_t *blob, uint32_t len);

/* Any: a stored blob (header and image non-NULL) as a source; a version 1
 * header's payload length makes it a version 1 blob (the image's bands,
 * programmed 0 by the store, are not part of it). */
void coeff_src_stored(coeff_src *src, const uint8_t *header, const uint8_t *image);

/* Any: len bytes at offset of the blob in src, as it was sent; beyond
 * the source's length: 0xFF. */
void coeff_blob_read(const coeff_src *src, uint32_t offset, void *dst, uint32_t len);

/* Any: the byte offset in a fw_coeffs image of payload word i
 * (i < COEFF_SET_PAYLOAD_WORDS; a version 1 blob's are the first
 * COEFF_SET_V1_PAYLOAD_WORDS). */
uint32_t coeff_blob_image_off(uint32_t i);

/* BACKGROUND. Checks the blob in src for a tick of tick_hz; COEFF_OK with
 * its header in info (may be NULL), else the first failed check. */
coeff_status coeff_blob_check(const coeff_src *src, uint32_t tick_hz, coeff_blob_info *info);

/* BACKGROUND. Checks and, only if valid, fills out (the sine table copied
 * from fw_coeffs_default); on a refusal out is untouched. (The firmware
 * runs stored sets in place, coeff_store.h; this is the reference reader
 * the tests compare with.) */
coeff_status coeff_blob_parse(const coeff_src *src, uint32_t tick_hz, fw_coeffs *out, coeff_blob_info *info);

/* BACKGROUND. The parts of a stored set's image (coeff_store.h) that are
 * not in its blob: its tick_hz equal to tick_hz, its sine table the
 * firmware's own. COEFF_OK or the failed check (img NULL: COEFF_BAD_TICK). */
coeff_status coeff_blob_check_image(const fw_coeffs *img, uint32_t tick_hz);

/* Any: payload word i (the layout above) of c, and the CRC of c's whole
 * payload (the built-in set's id and CRC, as codegen would derive them). */
uint32_t coeff_blob_payload_word(const fw_coeffs *c, uint32_t i);
uint32_t coeff_blob_payload_crc(const fw_coeffs *c);

#endif
