/* transfer.h - the block transfer's sink interface (issue 9; the transfer
 * engineer owns this file: this copy is exactly the agreed interface, so
 * the merge takes theirs). */
#ifndef FW_TRANSFER_H
#define FW_TRANSFER_H

#include <stdint.h>

#include "supervisor.h"

typedef struct {
    sup_reject (*begin)(uint32_t total_len, uint32_t total_crc32); /* BACKGROUND; may erase (outputs off) */
    sup_reject (*write)(uint32_t offset, const uint8_t *data, uint32_t len); /* in increasing offset order */
    sup_reject (*commit)(void);   /* all bytes in: verify (CRC, content) and make it the stored one */
    void (*abort)(void);          /* forget a partial transfer; the previous content stays */
} transfer_sink;
enum { TRANSFER_TARGET_COEFFS = 1, TRANSFER_TARGET_IMAGE = 2 };
void transfer_register(uint8_t target, const transfer_sink *sink); /* INIT */

#endif
