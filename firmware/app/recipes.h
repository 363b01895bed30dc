/* recipes.h - RecipeCommand's ops on the stored recipes (store/recipe.h):
 * staging a recipe page by page (a frame holds 7 bytes) and writing it,
 * saving the present set point under a staged name, selecting a recipe
 * (its coefficient set, its set point through the supervisor or the
 * regulator, its track parameters), deleting one, and reading one back
 * (RecipeInfo).
 *
 * Selecting checks the whole recipe before it changes anything: a set
 * point the limits in force refuse, a coefficient set to switch with the
 * drive running (a set switches only in IDLE), or an empty slot is
 * refused and leaves the drive, the set and the parameters as they were.
 * While running, the selected set point is ramped to (the supervisor's
 * ramp, at the recipe's RampTime). The selection is not stored: after a
 * reset the node has none selected.
 *
 * The staging is one per node: two hosts staging at once would mix their
 * pages (WRITE needs all four pages since the last NAME_A; a host that
 * writes recipes is alone on the node's configuration, as with SetParam).
 * BACKGROUND only. */
#ifndef FW_APP_RECIPES_H
#define FW_APP_RECIPES_H

#include <stdint.h>

#include "firmware/base/status.h"
#include "firmware/proto/protocol.h"

/* INIT: nothing staged, nothing selected. */
void recipes_init(void);

/* BACKGROUND: one RecipeCommand. FW_OK (the answer sent: a CommandAck, or
 * READ's RecipeInfo pages), or why not (nothing changed, nothing sent):
 * FW_WRONG_STATE (WRITE without the four pages staged; a store with the
 * outputs on; a set switch while running), FW_NO_SETPOINT (SELECT of an
 * empty slot, SAVE without a set point), FW_BAD_VALUE (a name that is not
 * 1..12 printable characters), FW_OUT_OF_RANGE and the supervisor's and
 * regulator's reasons (a set point the limits refuse), FW_STORAGE,
 * coeff_set_activate's. */
fw_status recipes_command(const proto_recipe *c);

/* BACKGROUND: the slot selected last, or -1 (none since start). */
int recipes_selected(void);

#endif
