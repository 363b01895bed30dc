/* explain.h - what a refused command broke, in the user's words ("400.0 V is
 * above vmax_dV 250.0 V"): the firmware's CommandReject carries only the
 * reason, so feederctl reads the limits back (GetParam, StatusExt's
 * resonance) when a refusal comes and names the one the value broke. The
 * limits are the node's own, read at the refusal, so a node configured
 * otherwise is explained by its own values. Host only. */
#ifndef FEEDERCTL_EXPLAIN_H
#define FEEDERCTL_EXPLAIN_H

#include <stddef.h>
#include <stdint.h>

#include "host-sim/feederctl/session.h"

enum { EXPLAIN_NO_VOLTAGE = -1 };

/* A set point (voltage_dV, or EXPLAIN_NO_VOLTAGE for a closed loop's; its
 * frequency) refused with reason: ": 400.0 V is above vmax_dV 250.0 V" into
 * buf (empty if no limit explains it, or the limits could not be read). */
void explain_setpoint(session *s, long voltage_dV, unsigned freq_cHz, unsigned reason, char *buf, size_t n);

/* SetParam index = value refused with reason: the rule across parameters
 * it broke (": fmin_cHz 40000 is not below fmax_cHz 31000"), or empty. */
void explain_param(session *s, unsigned index, int32_t value, unsigned reason, char *buf, size_t n);

#endif
