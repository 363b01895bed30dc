/* backup_file.h - a node's backup as a JSON file (feederctl backup /
 * restore): what it holds, writing it, and reading it back with every
 * field checked before anything is sent.
 *
 *   {"format": "feeder-backup", "format_version": 1,
 *    "board": "host-sim", "firmware": "0.0.0-dev", "node": 1, "tick_hz": 40000,
 *    "params": {"node_id": 1, ...},                every parameter by name
 *    "recipes": [{"slot": 0, "name": ..., "mode": "drive", "value": 1500,
 *                 "freq_cHz": 25000, "ramp_ms": 400, "track_mode": 1,
 *                 "track_on_ms": 1500, "track_off_ms": 1000,
 *                 "coeffs": "built-in"}, ...],     the slots in use
 *    "coeffs": null | {"active": true, "set_id": N, "crc": N,
 *                      "blob_base64": "..."}}     the stored set, as sent
 * Values are the wire's integers (0.1 V, 0.01 Hz, ...), so a restore puts
 * back exactly what was read. Host only. */
#ifndef FEEDERCTL_BACKUP_FILE_H
#define FEEDERCTL_BACKUP_FILE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "firmware/proto/protocol.h"
#include "firmware/store/coeff_blob.h"
#include "host-sim/feederctl/recipe_client.h"

enum { BACKUP_FORMAT_VERSION = 1, BACKUP_MAX_PARAMS = 64, BACKUP_TEXT = 32 };

typedef struct {
    char board[BACKUP_TEXT], firmware[BACKUP_TEXT];
    unsigned node;
    unsigned long tick_hz;
    unsigned nparams;
    struct {
        int index; /* this feederctl's (the firmware's) parameter index */
        int32_t value;
    } params[BACKUP_MAX_PARAMS];
    fc_recipe recipes[PROTO_RECIPE_SLOTS]; /* used: the slot's recipe */
    bool have_coeffs, coeffs_active;
    unsigned long set_id, set_crc;
    uint8_t blob[COEFF_SET_BYTES];
} backup_data;

/* b as the file's JSON (one object, one line) to f. */
void backup_write(FILE *f, const backup_data *b);

/* The file at path into *b, every field checked: JSON, the format and its
 * version, the board and firmware strings, every parameter known to this
 * feederctl (a name it does not know: a newer firmware's) and within its
 * limits, each recipe as the firmware would take it, the blob's base64,
 * size and CRCs. 0, or -1 with the reason in err. */
int backup_load(const char *path, backup_data *b, char *err, size_t errn);

/* The major version of a firmware version string ("1.2.3-dev" -> 1), or
 * -1 if it does not start with a number. */
long backup_major(const char *version);

#endif
