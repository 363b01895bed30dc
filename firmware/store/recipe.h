/* recipe.h - the named recipes: a drive set point, its ramp, the track
 * control's timers and the coefficient set to run, in CFG_RECIPE_SLOTS
 * slots kept power-safe with the configuration (config_store.h: one
 * record holds both, so a cut at any write step leaves the old recipe or
 * the new one, never neither).
 *
 * A recipe is CFG_RECIPE_WORDS words (little-endian fields):
 *   0..2   name, 1..12 printable ASCII characters (0x20..0x7E, the first
 *          not a space), NUL-padded
 *   3      bits 0-7 mode (recipe_mode), 8-15 track_mode, 16-23 coeffs
 *          (0 the built-in set, 1 the stored one), 24-31 RECIPE_USED
 *   4      bits 0-15 value (recipe_mode's unit), 16-31 freq_cHz
 *   5      bits 0-15 ramp_ms, 16-31 zero
 *   6      bits 0-15 track_on_ms, 16-31 track_off_ms
 *   7      zero
 * All zero: the empty slot.
 *
 * What a recipe's values may be is checked here against the fixed ranges
 * (the wire's fields, the track parameters' rows); whether the set point
 * is admitted by the limits in force is the supervisor's business when it
 * is selected. BACKGROUND (the flash writes need the outputs off). */
#ifndef FW_RECIPE_H
#define FW_RECIPE_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/status.h"
#include "firmware/store/config_store.h"

enum {
    RECIPE_SLOTS = CFG_RECIPE_SLOTS,
    RECIPE_NAME_MAX = 12,
    RECIPE_RAMP_MAX_MS = 60000, /* as SetDrive's */
    RECIPE_USED = 0xA5,         /* word 3's top byte of a slot in use */
};

/* What the set point is (StatusExt's Mode: the same numbers). */
typedef enum {
    RECIPE_DRIVE = 0,     /* value 0.1 V at freq_cHz (SetDrive) */
    RECIPE_SPEED = 1,     /* value 0.01 mm/s at freq_cHz (SetSpeed) */
    RECIPE_AMPLITUDE = 2, /* value 0.01 um at freq_cHz (SetAmplitude) */
    RECIPE_MODES = 3,
} recipe_mode;

typedef struct {
    char name[RECIPE_NAME_MAX + 1]; /* NUL-terminated */
    uint8_t mode;                   /* recipe_mode */
    uint16_t value;                 /* the mode's unit; > 0 for speed and amplitude */
    uint16_t freq_cHz;              /* > 0 */
    uint16_t ramp_ms;               /* <= RECIPE_RAMP_MAX_MS */
    uint8_t track_mode;             /* as CFG_TRACK_MODE */
    uint16_t track_on_ms, track_off_ms;
    uint8_t coeffs; /* 0 built-in, 1 stored */
} recipe;

/* Any: FW_OK if r may be stored, else FW_BAD_VALUE (the name) or
 * FW_OUT_OF_RANGE (a value). */
fw_status recipe_check(const recipe *r);

/* Any: n characters of name (NUL ends it early) as a recipe's name. */
bool recipe_name_valid(const char *name, unsigned n);

/* BACKGROUND: slot's recipe into *r. true if the slot is in use (else *r
 * is zeroed). */
bool recipe_get(uint32_t slot, recipe *r);

/* BACKGROUND, outputs off: stores r in slot (recipe_check first), or
 * empties it (r NULL). FW_OUT_OF_RANGE for a slot >= RECIPE_SLOTS,
 * FW_WRONG_STATE with the outputs on, FW_STORAGE on a flash error (the
 * previous recipe stands), recipe_check's reasons. */
fw_status recipe_put(uint32_t slot, const recipe *r);

/* The words and back (the store's layout, above); recipe_from_words false
 * for a slot not in use or one whose fields are not a valid recipe. */
void recipe_to_words(const recipe *r, uint32_t w[CFG_RECIPE_WORDS]);
bool recipe_from_words(const uint32_t w[CFG_RECIPE_WORDS], recipe *r);

#endif
