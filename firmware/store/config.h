/* config.h - the firmware's configuration: a fixed set of integer
 * parameters, each with a unit, limits and a default, read and written by
 * index (CAN GetParam/SetParam) and kept in flash by config_store.c.
 *
 * A write is validated first and a rejected write changes nothing. A
 * written value is in effect at once in RAM (except where noted: node id
 * and bit rate act after a save and reset); cfg_save() makes the whole set
 * persistent. The firmware never loses its configuration: it runs from the
 * RAM copy, and the store keeps the previous copy until a new one is
 * complete.
 *
 * The rules that need the rest of the firmware (the board's ADC must
 * measure the trip limits, a running drive's setpoint must stay admitted)
 * and what follows a change (the tick's limits) come from above, as hooks
 * the composition root registers (cfg_set_hooks): the configuration calls
 * nothing above it. */
#ifndef FW_CONFIG_H
#define FW_CONFIG_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/status.h"
#include "firmware/store/config_params.h"

/* FW_CFG_NAMES=0 (the boards' builds): the names are not in the image (the
 * tools have them: host-sim/feederctl/param_names.c), nor their field. */
#ifndef FW_CFG_NAMES
#define FW_CFG_NAMES 1
#endif

typedef struct {
#if FW_CFG_NAMES
    const char *name; /* for tools: "node_id", "vmax_dV", ... */
#endif
    int32_t min, max, dflt;
} cfg_info;

/* What the configuration asks of the application (firmware/app.c
 * registers them; a NULL function: no such rule). */
typedef struct {
    /* Any: FW_OK if a whole candidate set v (CFG_COUNT values, each within
     * its row) is valid beyond the rules here (the trip limits measurable:
     * limits.h), else the reason */
    fw_status (*valid)(const int32_t *v);
    /* BACKGROUND: may parameter index take value now (a running drive's
     * setpoint: supervisor.h), FW_OK or the reason */
    fw_status (*allowed)(uint32_t index, int32_t value);
    /* BACKGROUND: the configuration changed: recompute what depends on it */
    void (*applied)(void);
} cfg_hooks;

/* INIT, before cfg_init: h (kept; NULL: none) */
void cfg_set_hooks(const cfg_hooks *h);

/* BACKGROUND: runs the applied hook (cfg_set does, after each change; a
 * caller of cfg_reset_defaults calls it). */
void cfg_apply(void);

/* INIT. Loads the stored configuration, or the defaults if there is none
 * valid (then SUP_FLAG_CONFIG_RESET is raised). Returns true if loaded.
 * A stored set whose trip limits (imax_mA, vbus_min_dV, vbus_max_dV) this
 * board's ADC can not measure is loaded with the board's defaults for
 * those three, and false is returned (flagged). */
bool cfg_init(void);

/* Any context. The value in effect. */
int32_t cfg_get(cfg_index i);

/* BACKGROUND. Validates (range, and consistency: f_min < f_max,
 * vbus_min < vbus_max, Vmax within the bus, the hooks' valid and
 * allowed), sets, and runs the applied hook. */
fw_status cfg_set(uint32_t index, int32_t value);

/* Any. NULL for an unknown index. */
const cfg_info *cfg_describe(uint32_t index);

/* BACKGROUND, outputs off (IDLE or FAULT): writes the configuration to
 * flash. FW_WRONG_STATE while running, FW_STORAGE on a flash error. */
fw_status cfg_save(void);

/* BACKGROUND, outputs off: stores node (CFG_NODE_ID's range) as the node
 * id in the stored record, every other stored word unchanged (none
 * stored: the defaults'), and sets it in RAM; the RAM's other parameters
 * are not saved. Power-safe as cfg_save (the old record or the new one).
 * FW_OUT_OF_RANGE, FW_WRONG_STATE while running, FW_STORAGE on a flash
 * error: nothing changed. */
fw_status cfg_save_node_id(int32_t node);

/* Any. The default of parameter i: the table's (config_params.h), except
 * imax_mA, vbus_min_dV and vbus_max_dV, which the board supplies
 * (hal_adc_scales()). */
int32_t cfg_default(cfg_index i);

/* BACKGROUND: back to the defaults in RAM (not saved; cfg_apply then). */
void cfg_reset_defaults(void);

#endif
