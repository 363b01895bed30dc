/* recipe_client.h - a node's recipes over a session: read one (RecipeCommand
 * READ, its four RecipeInfo pages), write one whole (the four staging pages,
 * then WRITE), the name's rule as the firmware's (store/recipe.h), and the
 * text and JSON forms feederctl prints. Host only. */
#ifndef FEEDERCTL_RECIPE_CLIENT_H
#define FEEDERCTL_RECIPE_CLIENT_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "host-sim/feederctl/output.h"
#include "host-sim/feederctl/session.h"

enum { RC_NAME_MAX = 12, RC_MODES = 3 };

typedef struct {
    bool used, selected;
    char name[RC_NAME_MAX + 1];
    unsigned mode; /* 0 drive (value 0.1 V), 1 speed (0.01 mm/s), 2 amplitude (0.01 um) */
    unsigned value, freq_cHz, ramp_ms;
    unsigned track_mode, track_on_ms, track_off_ms;
    unsigned coeffs; /* 0 built-in, 1 stored */
} fc_recipe;

/* NULL if name may be a recipe's (1..12 printable ASCII characters, the
 * first not a space), else why not. */
const char *rc_name_problem(const char *name);

/* "drive", "speed", "amplitude" (the mode's word in text and JSON); -1 unknown word */
const char *rc_mode_name(unsigned mode);
int rc_mode_lookup(const char *word);

/* READ of slot: *r filled. 0, or the exit status (printed). */
int rc_read(session *s, unsigned slot, fc_recipe *r);

/* The staging pages of r and WRITE to slot, each acked. 0, or the exit
 * status; a refusal's reason into *reason (EXIT_REJECTED) and the op it
 * refused into *op (may be NULL). */
int rc_write(session *s, unsigned slot, const fc_recipe *r, unsigned *reason, unsigned *op);

/* The stage of the name (NAME_A, NAME_B), acked. As rc_write. */
int rc_stage_name(session *s, const char *name, unsigned *reason);

/* One line: "slot 3: M3 screws: drive 150.0 V at 250.00 Hz, ramp 500 ms; track off (1000/1000 ms); built-in set" */
void rc_print(FILE *f, unsigned node, unsigned slot, const fc_recipe *r);
/* Its members in the open object (slot, used, name, mode, ...). */
void rc_json(json_out *j, unsigned slot, const fc_recipe *r);

#endif
