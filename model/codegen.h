/* codegen.h - the firmware's fixed-point coefficients, computed from a
 * parameter set: the observer's exact modal discretization at the tick
 * rate, its output and steady-state Kalman gains, the sine table and the
 * part-transport (Phi) table. Formats: firmware/tick/coeffs.h, whose fw_coeffs
 * this struct mirrors field for field (the model does not include firmware
 * headers; the generated header is the interface, and host-sim converts
 * this struct for its run-time coefficients).
 *
 * Host-only code. */
#ifndef FEEDER_CODEGEN_H
#define FEEDER_CODEGEN_H

#include <stdint.h>
#include <stdio.h>

#include "model/bands.h"
#include "model/params.h"

enum {
    CG_MAX_MODES = 4,
    CG_SINE_SIZE = 256,
    CG_PHI_SIZE = 1024,
    CG_RESP_SIZE = 512,
    CG_LOCKIN_AVG = 4, /* the lock-in demodulates the mean of this many ticks' samples */
    /* fixed shifts (firmware/tick/coeffs.h FW_*_SHIFT) */
    CG_W_SHIFT = 15,
    CG_K_SHIFT = 22,
    CG_U_SHIFT = 2,
    CG_KD_SHIFT = 33,
    CG_L_SHIFT = 32,
};

typedef struct {
    double tick_hz;           /* 20000..50000 */
    double sensor_noise_m_s2; /* accelerometer noise, 1 sigma, incl. quantization */
    double process_noise_V;   /* input-equivalent model uncertainty, 1 sigma */
    double gamma_max;         /* extent of the speed table */
    double f_ref_hz;          /* reference frequency of the scalings (above any drive) */
} codegen_options;

void codegen_default_options(codegen_options *o);

typedef struct {
    int32_t a11, a12, a21, a22, b1, b2, w, kp, kq, lp, lq;
} codegen_mode;

typedef struct {
    uint32_t tick_hz, n_modes;
    codegen_mode mode[CG_MAX_MODES];
    int32_t kd;
    int32_t cl_q30;
    int32_t resp[CG_RESP_SIZE][2];
    int32_t resp_step_cHz;
    int32_t sin_alpha_q30, g_lsb_a, restitution_q15, resonance_cHz;
    int32_t kw_ref_q24, f_ref_cHz;
    int32_t gamma2_max_q16, phi_index_scale, v_ref_um_s_q16;
    uint32_t phi[CG_PHI_SIZE];
    codegen_bands bands; /* none (n_steps 0) unless codegen_add_bands */
    int16_t sine[CG_SINE_SIZE + 1];
    double phi_g2max, phi_e; /* what phi[] is a function of (codegen_phi_known) */
} codegen_coeffs;

/* The speed table for g2max and e, known already: the build's own
 * (codegen_write_header writes FEEDER_GEN_PHI_G2MAX and _E beside it, the
 * table in FEEDER_COEFFS_INIT), so a program linked with that header need
 * not compute it again (~0.3 s) when a set of its part is generated.
 * codegen_compute hands out the last table it computed or was given for
 * the same two numbers (bit for bit). Host tools are single-threaded. */
void codegen_phi_known(double g2max, double e, const uint32_t *phi);

/* After codegen_compute: the multi-motion bands of p's part (bands.h)
 * into c, within the firmware's bounds. 0, or -1 with the reason. */
int codegen_add_bands(const feeder_params *p, const bands_options *o, codegen_coeffs *c, char *err, size_t errlen);

/* Double-precision values behind the integers, for tests and reports. */
typedef struct {
    double omega[CG_MAX_MODES], zeta[CG_MAX_MODES], c[CG_MAX_MODES];
    double kalman_gain[2 * CG_MAX_MODES]; /* m per (m/s^2), (p, q) pairs */
    double resonance_hz;
    int dropped_modes; /* modes above the w format's 10.4 kHz, left out (codegen_compute) */
} codegen_report;

/* Computes the coefficients for the first min(n_modes, CG_MAX_MODES) modes
 * (less those whose omega does not fit the w format, >= 10.4 kHz:
 * report->dropped_modes).
 * Returns 0, or -1 with the reason in err (a value that does not fit its
 * format, a bad option). report may be NULL. */
int codegen_compute(const feeder_params *p, const codegen_options *o, codegen_coeffs *c, codegen_report *report,
                    char *err, size_t errlen);

/* Writes the header firmware/tick/coeffs.c includes: FEEDER_COEFFS_INIT. */
int codegen_write_header(FILE *out, const codegen_coeffs *c, const char *source_note);

/* ---- the coefficient set as a blob (the upload's payload) ----
 * The layout is firmware/store/coeff_blob.h's (version 2), written here field by
 * field, little-endian: a 32-byte header (magic "FCS1", version, tick_hz,
 * payload length, payload CRC-32 (zlib's), set id, resonance in cHz,
 * header CRC-32) and the payload (n_modes, 4 modes x 11 words, kd, cl,
 * resp_step, resp table, 9 scalars, phi table, the bands); no sine table. */
enum {
    CG_BLOB_VERSION = 2,
    CG_BLOB_HEADER_BYTES = 32,
    CG_BLOB_BAND_WORDS = 4 + 3 * CG_BAND_STEPS * CG_BAND_SLOTS,
    CG_BLOB_PAYLOAD_WORDS = 1 + 11 * CG_MAX_MODES + 3 + 2 * CG_RESP_SIZE + 9 + CG_PHI_SIZE + CG_BLOB_BAND_WORDS,
    CG_BLOB_BYTES = CG_BLOB_HEADER_BYTES + 4 * CG_BLOB_PAYLOAD_WORDS,
};
#define CG_BLOB_MAGIC 0x31534346u

/* CRC-32 (IEEE 802.3 reflected, zlib's crc32), continued from crc. */
uint32_t codegen_crc32(uint32_t crc, const void *data, size_t len);

/* Fills out (CG_BLOB_BYTES) with c's blob; set_id = the payload CRC unless
 * have_id. Returns the set id. */
uint32_t codegen_blob(const codegen_coeffs *c, int have_id, uint32_t set_id, uint8_t out[CG_BLOB_BYTES]);

#endif
