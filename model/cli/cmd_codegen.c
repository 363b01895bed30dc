/* cmd_codegen.c - the firmware's coefficients: codegen (a header for the
 * build, or a coefficient set for upload). */
#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model/cli/cli.h"
#include "model/cli/json.h"
#include "model/codegen.h"

/* ---- codegen: the firmware's coefficients ---- */
int cmd_codegen(int argc, char **argv)
{
    OPTS({"tick-hz", 1, NULL, 0}, {"sensor-noise", 1, NULL, 0}, {"process-noise", 1, NULL, 0},
         {"gamma-max", 1, NULL, 0}, {"out", 1, NULL, 0}, {"blob", 1, NULL, 0}, {"set-id", 1, NULL, 0},
         {"bands", 1, NULL, 0});
    char err[512];
    if (args_parse(argc, argv, 2, opts, NOPTS, err, sizeof err)) {
        return cli_fail(err);
    }
    codegen_options o;
    codegen_default_options(&o);
    int rc;
    if ((rc = cli_num(opts, NOPTS, "tick-hz", 0, o.tick_hz, &o.tick_hz, cli_positive, "must be > 0")) ||
        (rc = cli_num(opts, NOPTS, "sensor-noise", 0, o.sensor_noise_m_s2, &o.sensor_noise_m_s2, cli_positive,
                      "must be > 0")) ||
        (rc = cli_num(opts, NOPTS, "process-noise", 0, o.process_noise_V, &o.process_noise_V, cli_positive,
                      "must be > 0")) ||
        (rc = cli_num(opts, NOPTS, "gamma-max", 0, o.gamma_max, &o.gamma_max, cli_positive, "must be > 0"))) {
        return rc;
    }
    const char *out_path = cli_opt_str(opts, NOPTS, "out"), *blob_path = cli_opt_str(opts, NOPTS, "blob");
    if (!out_path && !blob_path) {
        return cli_fail("missing --out FILE or --blob FILE");
    }
    /* --set-id: a u32, decimal or 0x hex, the whole argument */
    int have_id = 0;
    uint32_t set_id = 0;
    const char *id_s = cli_opt_str(opts, NOPTS, "set-id");
    if (id_s) {
        char *end = NULL;
        errno = 0;
        unsigned long long v = strtoull(id_s, &end, 0);
        if (!blob_path) {
            return cli_fail("--set-id: only with --blob");
        }
        if (errno || end == id_s || *end != '\0' || id_s[0] == '-' || v > 0xFFFFFFFFull) {
            snprintf(err, sizeof err, "--set-id: '%s' is not an unsigned 32-bit number", id_s);
            return cli_fail(err);
        }
        have_id = 1;
        set_id = (uint32_t)v;
    }
    feeder_params p;
    if ((rc = cli_load(opts, NOPTS, &p))) {
        return rc;
    }
    static codegen_coeffs c;
    codegen_report rep;
    if (codegen_compute(&p, &o, &c, &rep, err, sizeof err)) {
        return cli_fail(err);
    }
    /* --bands F_LO,F_HI,N: the multi-motion bands at N frequency steps of
     * the working range (model/bands.h) */
    const char *bands_s = cli_opt_str(opts, NOPTS, "bands");
    if (bands_s) {
        bands_options bo;
        bands_default_options(&bo);
        char *a = NULL, *b = NULL, *e = NULL;
        bo.f_lo_hz = strtod(bands_s, &a);
        bo.f_hi_hz = a != bands_s && *a == ',' ? strtod(a + 1, &b) : 0.0;
        long n = a != bands_s && *a == ',' && b != a + 1 && *b == ',' ? strtol(b + 1, &e, 10) : 0;
        if (n < 1 || n > 4 || e == b + 1 || *e != '\0') {
            return cli_fail("--bands: F_LO,F_HI,N (Hz, Hz, 1..4 steps)");
        }
        bo.n_steps = (int)n;
        if (codegen_add_bands(&p, &bo, &c, err, sizeof err)) {
            return cli_fail(err);
        }
    }
    char note[600];
    snprintf(note, sizeof note,
             "from %s at %.0f Hz tick (sensor noise %.3g m/s^2, process noise %.3g V, Gamma max %.3g)",
             cli_opt_str(opts, NOPTS, "params") ? cli_opt_str(opts, NOPTS, "params") : cli_default_params(), o.tick_hz,
             o.sensor_noise_m_s2, o.process_noise_V, o.gamma_max);
    /* write to a temporary name, then rename: make never sees half a header */
    char tmp[PATH_MAX];
    if (out_path) {
        snprintf(tmp, sizeof tmp, "%s.tmp", out_path);
        FILE *f = fopen(tmp, "w");
        if (!f) {
            snprintf(err, sizeof err, "--out: cannot write '%s'", out_path);
            return cli_fail(err);
        }
        codegen_write_header(f, &c, note);
        if (fclose(f) != 0 || rename(tmp, out_path) != 0) {
            return cli_fail("--out: write failed");
        }
    }
    uint32_t blob_id = 0, blob_crc = 0;
    if (blob_path) {
        static uint8_t blob[CG_BLOB_BYTES];
        blob_id = codegen_blob(&c, have_id, set_id, blob);
        blob_crc = (uint32_t)blob[16] | (uint32_t)blob[17] << 8 | (uint32_t)blob[18] << 16 | (uint32_t)blob[19] << 24;
        snprintf(tmp, sizeof tmp, "%s.tmp", blob_path);
        FILE *f = fopen(tmp, "wb");
        if (!f) {
            snprintf(err, sizeof err, "--blob: cannot write '%s'", blob_path);
            return cli_fail(err);
        }
        size_t wr = fwrite(blob, 1, sizeof blob, f);
        if (fclose(f) != 0 || wr != sizeof blob || rename(tmp, blob_path) != 0) {
            return cli_fail("--blob: write failed");
        }
    }
    if (cli_has(opts, NOPTS, "json")) {
        json_writer j;
        json_begin(&j, stdout);
        json_int(&j, "tick_hz", (long)c.tick_hz);
        json_int(&j, "modes", (long)c.n_modes);
        json_num(&j, "resonance_hz", rep.resonance_hz);
        json_array_begin(&j, "kalman_gain");
        for (unsigned i = 0; i < 2 * c.n_modes; i++) {
            json_array_num(&j, rep.kalman_gain[i]);
        }
        json_array_end(&j);
        if (out_path) {
            json_str(&j, "out", out_path);
        }
        if (blob_path) {
            json_str(&j, "blob", blob_path);
            json_int(&j, "set_id", (long)blob_id);
            json_int(&j, "set_crc", (long)blob_crc);
        }
        json_end(&j);
    } else {
        if (out_path) {
            printf("%s: %u modes at %u Hz, resonance %.2f Hz\n", out_path, c.n_modes, c.tick_hz, rep.resonance_hz);
        }
        if (blob_path) {
            printf("%s: coefficient set 0x%08x (CRC 0x%08x), %u bytes, %u modes at %u Hz, resonance %.2f Hz\n",
                   blob_path, blob_id, blob_crc, (unsigned)CG_BLOB_BYTES, c.n_modes, c.tick_hz, rep.resonance_hz);
        }
    }
    return 0;
}