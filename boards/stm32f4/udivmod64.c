/* udivmod64.c - see udivmod64.h. Outside link-time optimisation (family.mk's
 * STM32F4_NOLTO_SRC): libgcc's division entry points call __udivmoddi4 after
 * LTO has run, so LTO must neither drop nor rename it. */
#include "boards/stm32f4/udivmod64.h"

#include <stddef.h>

uint64_t stm32f4_udivmod64(uint64_t n, uint64_t d, uint64_t *rem)
{
    uint64_t q = 0;
    if (d != 0 && n >= d) {
        /* d aligned under n's top bit; one quotient bit per step */
        unsigned shift = (unsigned)(__builtin_clzll(d) - __builtin_clzll(n));
        d <<= shift;
        for (unsigned i = 0; i <= shift; i++) {
            q <<= 1;
            if (n >= d) {
                n -= d;
                q |= 1u;
            }
            d >>= 1;
        }
    }
    if (rem != NULL) {
        *rem = n; /* what is left: n % d (n itself when n < d) */
    }
    return q;
}

#ifndef STM32F4_HOST_TEST
/* libgcc's name for it (the __aeabi_*divmod entry points call it) */
uint64_t __udivmoddi4(uint64_t n, uint64_t d, uint64_t *rem);
uint64_t __udivmoddi4(uint64_t n, uint64_t d, uint64_t *rem)
{
    return stm32f4_udivmod64(n, d, rem);
}
#endif
