/* coeffs_runtime.h - the firmware's coefficients computed at run time by
 * the model's code generator, for another parameter file or tick rate than
 * the build's (the same numbers the generated header would hold). */
#ifndef SIM_COEFFS_RUNTIME_H
#define SIM_COEFFS_RUNTIME_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/tick/coeffs.h"
#include "model/codegen.h"
#include "model/params.h"

/* codegen_coeffs -> fw_coeffs, field by field. */
void coeffs_convert(const codegen_coeffs *in, fw_coeffs *out);

/* Coefficients for p at tick_hz (the default codegen options). */
int coeffs_for(const feeder_params *p, uint32_t tick_hz, fw_coeffs *out, char *err, size_t errlen);

/* The same with the multi-motion bands of bo (model/bands.h; NULL: none,
 * as coeffs_for). The last bands kept, as the last set. */
int coeffs_for_bands(const feeder_params *p, uint32_t tick_hz, const bands_options *bo, fw_coeffs *out, char *err,
                     size_t errlen);

#endif
