/* coeff_set.c - see coeff_set.h. */
#include "firmware/app/coeff_set.h"

#include <stddef.h>

#include "firmware/app/approach.h"
#include "firmware/app/regulator.h"
#include "firmware/app/resonance.h"
#include "firmware/base/assert.h"
#include "firmware/store/coeff_store.h"

/* ---- the active set ---- */

typedef struct {
    const fw_coeffs *builtin;
    uint32_t builtin_crc;
    const fw_coeffs *stored; /* the stored image running, or NULL */
    bool boot_fallback;
    coeff_blob_info info; /* of the stored set running */
} active_state;

static active_state S;

/* Switches the control loop to c (IDLE: nothing driven). What depends on
 * the coefficients is rebuilt: the estimator (transport_init divides: on
 * a copy, outside the mask), the observer's state and its sensor gain;
 * the resonance guard and the slew reckoning read tick_coeffs(). */
static void install(const fw_coeffs *c)
{
    transport_state est;
    transport_init(&est, c, (uint32_t)c->f_ref_cHz);
    tick_install(c, &est);
    /* what was learnt with the other set: the tracked resonance, a closed
     * loop's state (resonance.h, regulator.h) */
    resonance_reset();
    regulator_stop();
}

/* the running set's bands (coeff_set_bands) to the way (approach.h) */
static void tell_bands(void)
{
    approach_use_bands(coeff_set_bands());
}

/* The stored set that may run: the newest (active_only: activated) valid
 * record whose blob passes coeff_blob_check and whose image
 * coeff_blob_check_image; NULL if none. */
static const fw_coeffs *stored_candidate(bool active_only, uint32_t tick, coeff_blob_info *info, bool *refused)
{
    coeff_src src;
    int slot = coeff_store_find(&src, active_only);
    *refused = false;
    if (slot < 0) {
        return NULL;
    }
    const fw_coeffs *img = coeff_store_image(slot);
    if (coeff_blob_check(&src, tick, info) != COEFF_OK || coeff_blob_check_image(img, tick) != COEFF_OK) {
        *refused = true;
        return NULL;
    }
    return img;
}

const fw_coeffs *coeff_set_boot(const fw_coeffs *builtin, bool *boot_fallback)
{
    FW_ASSERT(builtin != 0 && builtin->tick_hz > 0);
    S = (active_state){0};
    S.builtin = builtin;
    S.builtin_crc = coeff_blob_payload_crc(builtin);
    coeff_store_init();
    bool refused;
    S.stored = stored_candidate(true, builtin->tick_hz, &S.info, &refused);
    /* an activated set that can not run: refused here, or its record broken */
    S.boot_fallback = refused || (!S.stored && coeff_store_active_invalid());
    if (boot_fallback) {
        *boot_fallback = S.boot_fallback;
    }
    tell_bands();
    return S.stored ? S.stored : builtin;
}

static bool idle(void)
{
    sup_status st;
    sup_get_status(&st);
    return st.state == SUP_IDLE;
}

fw_status coeff_set_activate(void)
{
    if (!idle()) {
        return FW_WRONG_STATE;
    }
    bool refused;
    coeff_blob_info info;
    const fw_coeffs *img = stored_candidate(false, S.builtin->tick_hz, &info, &refused);
    if (!img) {
        return FW_BAD_DATA;
    }
    if (coeff_store_set_active(true) != 0) {
        return FW_STORAGE;
    }
    /* the activated record (a rewrite moves it to the other slot) */
    img = stored_candidate(true, S.builtin->tick_hz, &info, &refused);
    if (!img) {
        return FW_STORAGE;
    }
    install(img);
    S.stored = img;
    S.info = info;
    S.boot_fallback = false;
    tell_bands();
    return FW_OK;
}

fw_status coeff_set_use_builtin(void)
{
    if (!idle()) {
        return FW_WRONG_STATE;
    }
    if (coeff_store_set_active(false) != 0) {
        return FW_STORAGE;
    }
    if (S.stored) {
        install(S.builtin);
    }
    S.stored = NULL;
    S.boot_fallback = false;
    tell_bands();
    return FW_OK;
}

const fw_bands *coeff_set_bands(void)
{
    const fw_coeffs *c = S.stored ? S.stored : S.builtin;
    if (!c || (S.stored && !S.info.bands) || c->bands.n_steps == 0) {
        return NULL; /* a version 1 set's image ends before them */
    }
    return &c->bands;
}

void coeff_set_active(coeff_active_info *a)
{
    if (S.stored) {
        *a = (coeff_active_info){true, S.boot_fallback, S.info.set_id, S.info.crc, S.info.resonance_cHz};
    } else {
        *a = (coeff_active_info){false, S.boot_fallback, S.builtin_crc, S.builtin_crc,
                                 S.builtin ? (uint32_t)S.builtin->resonance_cHz : 0u};
    }
}
