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
/* "break,bus-low" for the fault bits set (into buf), "none" if none; the
 * notices (SUP_NOTICE_MASK: config-reset) are not faults and not listed. */
const char *name_faults(uint16_t bits, char *buf, unsigned len);
/* The notice bits set ("config-reset"), "none" if none. */
const char *name_notices(uint16_t bits, char *buf, unsigned len);
/* Every bit set, faults and notices alike (the monitor's CSV column). */
const char *name_all_flags(uint16_t bits, char *buf, unsigned len);

#endif
