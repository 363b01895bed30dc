/* coeff_set.h - the active coefficient set: the built-in one (the
 * build's, or host-sim's run-time set) or a stored one (coeff_store.h,
 * validated by coeff_blob_check and coeff_blob_check_image before it runs),
 * chosen at boot and switched by ConfigCommand actions 3 and 4.
 *
 * Who calls: coeff_set_boot INIT; the rest BACKGROUND. */
#ifndef FW_COEFF_SET_H
#define FW_COEFF_SET_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/status.h"
#include "firmware/store/coeff_blob.h"
#include "firmware/tick/tick.h"

/* ---- the active set ---- */

/* The set the control loop runs: the built-in one until coeff_set_activate. */
typedef struct {
    bool stored;                         /* false: the built-in set */
    bool boot_fallback;                  /* an activated stored set was refused at boot */
    uint32_t set_id, crc, resonance_cHz; /* the built-in set's id is its payload CRC */
} coeff_active_info;

/* INIT (before tick_init): the set to boot with: the newest valid
 * stored set whose activation flag is set (coeff_store.h), if it passes
 * coeff_blob_check and coeff_blob_check_image at builtin's tick rate, else builtin (the build's, or
 * host-sim's run-time set). Returns the coefficients to run;
 * boot_fallback (may be NULL) tells whether an activated stored set was
 * refused. Also resets the store's transfer state. */
const fw_coeffs *coeff_set_boot(const fw_coeffs *builtin, bool *boot_fallback);

/* BACKGROUND, IDLE only (ConfigCommand action 3): re-validates the newest
 * stored set (coeff_blob_check on the blob read back from the slot,
 * coeff_blob_check_image), marks it active across resets, and switches the
 * control loop to its image in place (tick_install: the estimator and
 * observer rebuilt for it; the resonance guard reads it). FW_OK or the
 * reason: WRONG_STATE outside IDLE, BAD_DATA for no or an invalid stored
 * set (then the built-in set runs), STORAGE if the flag can not be kept. */
fw_status coeff_set_activate(void);

/* BACKGROUND, IDLE only (action 4): back to the built-in set (also across
 * resets). */
fw_status coeff_set_use_builtin(void);

/* BACKGROUND: what runs. */
void coeff_set_active(coeff_active_info *a);

/* Any (BACKGROUND readers): the running set's multi-motion bands
 * (coeffs.h fw_bands), or NULL: none (n_steps 0, or a stored set of blob
 * version 1, whose image ends before them). */
const fw_bands *coeff_set_bands(void);

#endif
