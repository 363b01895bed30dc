/* names.h - the firmware's states, faults and reject reasons as words, for
 * host-sim's output and scenarios and for feederctl. */
#ifndef SIM_NAMES_H
#define SIM_NAMES_H

#include <stdint.h>

#include "firmware/base/status.h"

const char *name_state(unsigned state);   /* "idle", ... or "unknown" */
const char *name_reject(unsigned reason); /* "ok", "out-of-range", ... */
int parse_state(const char *s);           /* -1 if unknown */
int parse_reject(const char *s);          /* -1 if unknown */
/* A fault/flag bit by name ("break", ...); "none" gives 0; -1 if unknown. */
int32_t parse_fault(const char *s);
/* "break,bus-low" for a bit set (into buf), "none" for 0. */
const char *name_faults(uint16_t bits, char *buf, unsigned len);

#endif
