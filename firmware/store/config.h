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

typedef enum {
    CFG_NODE_ID = 0,        /* 1..63; after save + reset */
    CFG_BITRATE = 1,        /* bit/s: 125000, 250000, 500000, 1000000; after save + reset */
    CFG_HEARTBEAT_MS = 2,   /* Heartbeat period, 10..10000 ms */
    CFG_STATUS_MS = 3,      /* Status period, 0 (off) or 10..10000 ms */
    CFG_CMD_TIMEOUT_MS = 4, /* command timeout, 0 (off) or 50..60000 ms */
    CFG_VMAX_DV = 5,        /* highest amplitude allowed, 0.1 V */
    CFG_FMIN_CHZ = 6,       /* lowest drive frequency, 0.01 Hz */
    CFG_FMAX_CHZ = 7,       /* highest drive frequency, 0.01 Hz */
    CFG_SENSOR_MODE = 8,    /* 0: none (open-loop observer), 1: accelerometer */
    CFG_SENSOR_GAIN = 9,    /* accelerometer gain, 0.001 count per (m/s^2), 500..1000000 */
    CFG_SENSOR_OFFSET = 10, /* accelerometer zero, 0.01 count */
    CFG_SLEW_V_PER_S = 11,  /* amplitude slew limit, V/s */
    CFG_SLEW_HZ_PER_S = 12, /* frequency slew limit, Hz/s */
    CFG_IMAX_MA = 13,       /* bridge current limit (software trip), mA */
    CFG_VBUS_MIN_DV = 14,   /* bus voltage window, 0.1 V */
    CFG_VBUS_MAX_DV = 15,
    CFG_RES_GUARD_PERMILLE = 16, /* frequency must stay below this fraction of the resonance */
    CFG_AMP_MAX_CUM = 17,        /* motion limit: platform amplitude, 0.01 um (sup_motion_check) */
    CFG_ACCEL_MAX = 18,          /* motion limit: platform acceleration amplitude, m/s^2 */
    CFG_SENSOR_NOISE = 19,       /* the accelerometer's noise, 0.01 count rms (sensor_check.h:
                                   a residual far above it is a sensor fault) */
    CFG_SWEEP_VMAX_DV = 20,      /* the identification sweep's highest voltage, 0.1 V (sweep.h) */
    CFG_COUNT
} cfg_index;

typedef struct {
    const char *name; /* for tools: "node_id", "vmax_dV", ... */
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

/* Any. The default of parameter i: the table's (config_params.h), except
 * imax_mA, vbus_min_dV and vbus_max_dV, which the board supplies
 * (hal_adc_scales()). */
int32_t cfg_default(cfg_index i);

/* BACKGROUND: back to the defaults in RAM (not saved; cfg_apply then). */
void cfg_reset_defaults(void);

#endif
