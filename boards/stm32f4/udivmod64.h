/* udivmod64.h - the 64-bit unsigned division the images use (udivmod64.c).
 *
 * GCC lowers every 64-bit '/' and '%' on the Cortex-M4 to libgcc's
 * __aeabi_uldivmod / __aeabi_ldivmod, which end in __udivmoddi4: libgcc's
 * is a 700-byte fast version. The images define their own, a shift and
 * subtract loop of about 100 bytes: only the background divides in 64 bits
 * (the tick divides nowhere), a few times a millisecond, and at one
 * iteration per quotient bit (the bits of n above d's) it costs well under
 * 10 us at 168 MHz. A zero divisor never reaches it: libgcc's entry points
 * call __aeabi_ldiv0 first.
 *
 * Any context. */
#ifndef STM32F4_UDIVMOD64_H
#define STM32F4_UDIVMOD64_H

#include <stdint.h>

/* n / d, and n % d into *rem unless rem is NULL. d > 0. */
uint64_t stm32f4_udivmod64(uint64_t n, uint64_t d, uint64_t *rem);

#endif
