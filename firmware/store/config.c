/* config.c - see config.h. */
#include "firmware/store/config.h"

#include "firmware/base/assert.h"
#include "hal/hal_adc.h"
#include "hal/hal_can.h"
#include "firmware/store/config_params.h"
#include "firmware/store/config_store.h"
#include "firmware/tick/tick.h"

/* Version of the stored layout: a stored block of another version is not
 * loaded (the defaults are used and flagged). */
#define CFG_LAYOUT_VERSION 1u

#if FW_CFG_NAMES
#define CFG_INFO_ROW(index, name, unit, min, max, dflt) [index] = {name, min, max, dflt},
#else
#define CFG_INFO_ROW(index, name, unit, min, max, dflt) [index] = {min, max, dflt},
#endif
static const cfg_info INFO[CFG_COUNT] = {CFG_PARAMS(CFG_INFO_ROW)};
#undef CFG_INFO_ROW

static int32_t values[CFG_COUNT];
static const cfg_hooks *hooks;

void cfg_set_hooks(const cfg_hooks *h)
{
    hooks = h;
}

void cfg_apply(void)
{
    if (hooks && hooks->applied) {
        hooks->applied();
    }
}

const cfg_info *cfg_describe(uint32_t index)
{
    return index < CFG_COUNT ? &INFO[index] : 0;
}

int32_t cfg_get(cfg_index i)
{
    FW_ASSERT((unsigned)i < CFG_COUNT);
    return values[i];
}

/* The trip limits' defaults belong to the board (its ADC's range). */
static void board_limit_defaults(int32_t *v)
{
    const hal_adc_scale *sc = hal_adc_scales();
    v[CFG_IMAX_MA] = sc->imax_default_mA;
    v[CFG_VBUS_MIN_DV] = sc->vbus_min_default_dV;
    v[CFG_VBUS_MAX_DV] = sc->vbus_max_default_dV;
}

int32_t cfg_default(cfg_index i)
{
    FW_ASSERT((unsigned)i < CFG_COUNT);
    int32_t v[CFG_COUNT];
    for (int k = 0; k < CFG_COUNT; k++) {
        v[k] = INFO[k].dflt;
    }
    board_limit_defaults(v);
    return v[i];
}

void cfg_reset_defaults(void)
{
    for (int i = 0; i < CFG_COUNT; i++) {
        values[i] = INFO[i].dflt;
    }
    board_limit_defaults(values);
}

/* Range, then the rules across parameters, for a candidate set. */
static fw_status check(const int32_t *v)
{
    for (int i = 0; i < CFG_COUNT; i++) {
        if (v[i] < INFO[i].min || v[i] > INFO[i].max) {
            return FW_OUT_OF_RANGE;
        }
    }
    if (!hal_can_bitrate_valid((uint32_t)v[CFG_BITRATE])) {
        return FW_OUT_OF_RANGE;
    }
    if (v[CFG_STATUS_MS] != 0 && v[CFG_STATUS_MS] < 10) {
        return FW_OUT_OF_RANGE;
    }
    if (v[CFG_CMD_TIMEOUT_MS] != 0 && v[CFG_CMD_TIMEOUT_MS] < 50) {
        return FW_OUT_OF_RANGE;
    }
    if (v[CFG_FMIN_CHZ] >= v[CFG_FMAX_CHZ] || v[CFG_VBUS_MIN_DV] >= v[CFG_VBUS_MAX_DV]) {
        return FW_OUT_OF_RANGE;
    }
    /* the application's rules (a limit the ADC can not measure would
     * never trip at the rail: limits.h) */
    if (hooks && hooks->valid && hooks->valid(v) != FW_OK) {
        return FW_OUT_OF_RANGE;
    }
    /* the bridge can not put out more than the bus */
    if (v[CFG_VMAX_DV] > v[CFG_VBUS_MIN_DV]) {
        return FW_OUT_OF_RANGE;
    }
    return FW_OK;
}

fw_status cfg_set(uint32_t index, int32_t value)
{
    if (index >= CFG_COUNT) {
        return FW_UNKNOWN_COMMAND;
    }
    int32_t cand[CFG_COUNT];
    /*@ loop unroll CFG_COUNT; */ /* Frama-C EVA: each element initialised */
    for (int i = 0; i < CFG_COUNT; i++) {
        cand[i] = values[i];
    }
    cand[index] = value;
    fw_status r = check(cand);
    if (r != FW_OK) {
        return r;
    }
    /* the drive's limits may not move under a running drive's setpoint */
    r = hooks && hooks->allowed ? hooks->allowed(index, value) : FW_OK;
    if (r != FW_OK) {
        return r;
    }
    values[index] = value;
    cfg_apply();
    return FW_OK;
}

bool cfg_init(void)
{
    uint32_t words[1 + CFG_COUNT];
    cfg_reset_defaults();
    /* A record of another length is another firmware's: parameters are
     * only ever appended (config_params.h), so an older, shorter record
     * gives the first parameters and the new ones keep their defaults; a
     * newer, longer one gives all of ours. An update never loses the node
     * id, the limits or the sensor's calibration. */
    for (int i = 0; i < 1 + CFG_COUNT; i++) {
        words[i] = i == 0 ? 0u : (uint32_t)values[i - 1]; /* what a short record leaves */
    }
    int n = cfg_store_load(words, 1 + CFG_COUNT);
    bool ok = n >= 1 && words[0] == CFG_LAYOUT_VERSION;
    if (ok) {
        int32_t cand[CFG_COUNT];
        for (int i = 0; i < CFG_COUNT; i++) {
            cand[i] = (int32_t)words[1 + i];
        }
        ok = check(cand) == FW_OK;
        if (!ok) {
            /* limits this board can not measure (a store written for other
             * scales): the board's defaults for them, the rest kept, and
             * flagged as a configuration reset */
            board_limit_defaults(cand);
            if (check(cand) == FW_OK) {
                for (int i = 0; i < CFG_COUNT; i++) {
                    values[i] = cand[i];
                }
            }
        } else {
            for (int i = 0; i < CFG_COUNT; i++) {
                values[i] = cand[i];
            }
        }
    }
    return ok;
}

fw_status cfg_save(void)
{
    if (!tick_outputs_off()) {
        return FW_WRONG_STATE;
    }
    uint32_t words[1 + CFG_COUNT];
    words[0] = CFG_LAYOUT_VERSION;
    for (int i = 0; i < CFG_COUNT; i++) {
        words[1 + i] = (uint32_t)values[i];
    }
    return cfg_store_save(words, 1 + CFG_COUNT) == 0 ? FW_OK : FW_STORAGE;
}

fw_status cfg_save_node_id(int32_t node)
{
    if (node < INFO[CFG_NODE_ID].min || node > INFO[CFG_NODE_ID].max) {
        return FW_OUT_OF_RANGE;
    }
    if (!tick_outputs_off()) {
        return FW_WRONG_STATE;
    }
    /* the stored record as it is (of whatever length), else the defaults:
     * what a reset would load, with the new id */
    uint32_t words[CFG_STORE_MAX_WORDS];
    int n = cfg_store_load(words, CFG_STORE_MAX_WORDS);
    if (n < 1 + CFG_NODE_ID + 1 || n > CFG_STORE_MAX_WORDS || words[0] != CFG_LAYOUT_VERSION) {
        n = 1 + CFG_COUNT;
        words[0] = CFG_LAYOUT_VERSION;
        for (int i = 0; i < CFG_COUNT; i++) {
            words[1 + i] = (uint32_t)cfg_default((cfg_index)i);
        }
    }
    words[1 + CFG_NODE_ID] = (uint32_t)node;
    if (cfg_store_save(words, (uint32_t)n) != 0) {
        return FW_STORAGE;
    }
    values[CFG_NODE_ID] = node;
    return FW_OK;
}
