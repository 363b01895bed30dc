/* config.c - see config.h. */
#include "config.h"

#include "config_store.h"

/* Version of the stored layout: a stored block of another version is not
 * loaded (the defaults are used and flagged). */
#define CFG_LAYOUT_VERSION 1u

static const cfg_info INFO[CFG_COUNT] = {
    [CFG_NODE_ID] = {"node_id", 1, 63, 1},
    [CFG_BITRATE] = {"bitrate", 125000, 1000000, 500000},
    [CFG_HEARTBEAT_MS] = {"heartbeat_ms", 10, 10000, 100},
    [CFG_STATUS_MS] = {"status_ms", 0, 10000, 20},
    [CFG_CMD_TIMEOUT_MS] = {"cmd_timeout_ms", 0, 60000, 1000},
    [CFG_VMAX_DV] = {"vmax_dV", 0, 3000, 2500},
    [CFG_FMIN_CHZ] = {"fmin_cHz", 100, 50000, 6000},
    [CFG_FMAX_CHZ] = {"fmax_cHz", 100, 50000, 31000},
    [CFG_SENSOR_MODE] = {"sensor_mode", 0, 1, 1},
    /* at least 0.5 count per m/s^2 (full scale +-4096 m/s^2): the measured
     * acceleration then stays below 2^25 LSB_A, as observer.c needs */
    [CFG_SENSOR_GAIN] = {"sensor_gain_mcount_per_m_s2", 500, 1000000, 4000},
    [CFG_SENSOR_OFFSET] = {"sensor_offset_ccount", 0, 409500, 204800},
    [CFG_SLEW_V_PER_S] = {"slew_V_per_s", 1, 100000, 1000},
    [CFG_SLEW_HZ_PER_S] = {"slew_Hz_per_s", 1, 10000, 200},
    [CFG_IMAX_MA] = {"imax_mA", 10, 20000, 2000},
    [CFG_VBUS_MIN_DV] = {"vbus_min_dV", 0, 4000, 2600},
    [CFG_VBUS_MAX_DV] = {"vbus_max_dV", 0, 4000, 3400},
    [CFG_RES_GUARD_PERMILLE] = {"res_guard_permille", 500, 990, 950},
};

static int32_t values[CFG_COUNT];

const cfg_info *cfg_describe(uint32_t index)
{
    return index < CFG_COUNT ? &INFO[index] : 0;
}

int32_t cfg_get(cfg_index i)
{
    return values[i];
}

void cfg_reset_defaults(void)
{
    for (int i = 0; i < CFG_COUNT; i++)
        values[i] = INFO[i].dflt;
}

/* Range, then the rules across parameters, for a candidate set. */
static sup_reject check(const int32_t *v)
{
    for (int i = 0; i < CFG_COUNT; i++)
        if (v[i] < INFO[i].min || v[i] > INFO[i].max)
            return SUP_REJ_OUT_OF_RANGE;
    int32_t br = v[CFG_BITRATE];
    if (br != 125000 && br != 250000 && br != 500000 && br != 1000000)
        return SUP_REJ_OUT_OF_RANGE;
    if (v[CFG_STATUS_MS] != 0 && v[CFG_STATUS_MS] < 10)
        return SUP_REJ_OUT_OF_RANGE;
    if (v[CFG_CMD_TIMEOUT_MS] != 0 && v[CFG_CMD_TIMEOUT_MS] < 50)
        return SUP_REJ_OUT_OF_RANGE;
    if (v[CFG_FMIN_CHZ] >= v[CFG_FMAX_CHZ] || v[CFG_VBUS_MIN_DV] >= v[CFG_VBUS_MAX_DV])
        return SUP_REJ_OUT_OF_RANGE;
    /* the bridge can not put out more than the bus */
    if (v[CFG_VMAX_DV] > v[CFG_VBUS_MIN_DV])
        return SUP_REJ_OUT_OF_RANGE;
    return SUP_OK;
}

sup_reject cfg_set(uint32_t index, int32_t value)
{
    if (index >= CFG_COUNT)
        return SUP_REJ_UNKNOWN_COMMAND;
    int32_t cand[CFG_COUNT];
    for (int i = 0; i < CFG_COUNT; i++)
        cand[i] = values[i];
    cand[index] = value;
    sup_reject r = check(cand);
    if (r != SUP_OK)
        return r;
    /* the drive's limits may not move under a running drive's setpoint */
    r = sup_config_allowed(index, value);
    if (r != SUP_OK)
        return r;
    values[index] = value;
    sup_apply_config();
    return SUP_OK;
}

bool cfg_init(void)
{
    uint32_t words[1 + CFG_COUNT];
    cfg_reset_defaults();
    bool ok = cfg_store_load(words, 1 + CFG_COUNT) == 0 && words[0] == CFG_LAYOUT_VERSION;
    if (ok) {
        int32_t cand[CFG_COUNT];
        for (int i = 0; i < CFG_COUNT; i++)
            cand[i] = (int32_t)words[1 + i];
        ok = check(cand) == SUP_OK;
        if (ok)
            for (int i = 0; i < CFG_COUNT; i++)
                values[i] = cand[i];
    }
    return ok;
}

sup_reject cfg_save(void)
{
    if (!sup_outputs_off())
        return SUP_REJ_WRONG_STATE;
    uint32_t words[1 + CFG_COUNT];
    words[0] = CFG_LAYOUT_VERSION;
    for (int i = 0; i < CFG_COUNT; i++)
        words[1 + i] = (uint32_t)values[i];
    return cfg_store_save(words, 1 + CFG_COUNT) == 0 ? SUP_OK : SUP_REJ_STORAGE;
}
