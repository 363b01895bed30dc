/* scratch_sink.c - see scratch_sink.h. */
#include "host-sim/scratch_sink.h"

#include <string.h>

#include "firmware/store/config_store.h"

static uint8_t staged[TRANSFER_MAX_BYTES], content[TRANSFER_MAX_BYTES];
static uint32_t staged_len, staged_at, staged_crc, content_len, commits, aborts;

static fw_status s_begin(uint32_t total_len, uint32_t total_crc32)
{
    if (total_len == 0 || total_len > sizeof staged) {
        return FW_OUT_OF_RANGE;
    }
    staged_len = total_len;
    staged_at = 0;
    staged_crc = total_crc32;
    return FW_OK;
}

static fw_status s_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    if (offset != staged_at || len > staged_len - offset) {
        return FW_OUT_OF_RANGE;
    }
    memcpy(staged + offset, data, len);
    staged_at += len;
    return FW_OK;
}

static fw_status s_commit(void)
{
    if (staged_at != staged_len || cfg_store_crc32(0, staged, staged_len) != staged_crc) {
        return FW_BAD_VALUE;
    }
    memcpy(content, staged, staged_len);
    content_len = staged_len;
    commits++;
    return FW_OK;
}

static void s_abort(void)
{
    staged_at = 0;
    aborts++;
}

static const transfer_sink sink = {s_begin, s_write, s_commit, s_abort};

const transfer_sink *scratch_sink(void)
{
    return &sink;
}

const uint8_t *scratch_content(uint32_t *len)
{
    *len = content_len;
    return content_len ? content : NULL;
}

uint32_t scratch_commits(void)
{
    return commits;
}

uint32_t scratch_aborts(void)
{
    return aborts;
}
