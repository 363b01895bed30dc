/* deadline.h - the wrap-safe compares of free-running 32-bit counts (tick
 * counts, microseconds, sequence numbers): the difference taken modulo
 * 2^32 and read as signed, so a count that wrapped compares right as long
 * as the two lie less than 2^31 apart (15 h of ticks at 40 kHz, 35 min of
 * microseconds). The conversion of a difference of 2^31 or more to int32_t
 * is implementation-defined in C11; GCC and Clang define it as modulo 2^32,
 * the wrap these compares rely on. Header only; any context (the tick's
 * too: one subtraction and one compare). */
#ifndef FW_DEADLINE_H
#define FW_DEADLINE_H

#include <stdbool.h>
#include <stdint.h>

/* now has reached deadline (deadline up to 2^31 - 1 counts in the past). */
static inline bool deadline_reached(uint32_t now, uint32_t deadline)
{
    return (int32_t)(now - deadline) >= 0;
}

/* Serial-number arithmetic: a is newer than b (a sequence that wrapped
 * still counts as newer). */
static inline bool seq_newer(uint32_t a, uint32_t b)
{
    return (int32_t)(a - b) > 0;
}

#endif
