/* boot_config.c - see boot_config.h. */
#include "firmware/boot/core/boot_config.h"

#include "hal/hal_can.h"
#include "firmware/base/assert.h"
#include "firmware/store/config_params.h"
#include "firmware/store/config_store.h"

/* firmware/store/config.c's CFG_LAYOUT_VERSION: the record's word 0; the
 * parameters follow in cfg_index order. A record of another layout is not
 * read (the defaults then). */
#define BOOT_CFG_LAYOUT 1u

void boot_config_can(uint32_t *node, uint32_t *bitrate)
{
    FW_ASSERT(node != 0 && bitrate != 0);
    uint32_t w[1 + CFG_BITRATE + 1];
    *node = BOOT_DEFAULT_NODE;
    *bitrate = BOOT_DEFAULT_BITRATE;
    int n = cfg_store_load(w, 1 + CFG_BITRATE + 1);
    if (n < 1 + CFG_BITRATE + 1 || w[0] != BOOT_CFG_LAYOUT) {
        return;
    }
    uint32_t id = w[1 + CFG_NODE_ID], br = w[1 + CFG_BITRATE];
    if (id >= 1 && id <= 63) {
        *node = id;
    }
    if (hal_can_bitrate_valid(br)) {
        *bitrate = br;
    }
}
