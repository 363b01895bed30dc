/* fixed.c - the out-of-line parts of fixed.h. */
#include "firmware/base/fixed.h"

uint64_t fx_isqrt64(uint64_t x)
{
    uint64_t r = 0;
    for (uint64_t bit = (uint64_t)1 << 62; bit; bit >>= 2) {
        if (x >= r + bit) {
            x -= r + bit;
            r = (r >> 1) + bit;
        } else {
            r >>= 1;
        }
    }
    return r;
}
