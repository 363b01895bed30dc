/* test_udivmod64.c - the images' 64-bit division (boards/stm32f4/udivmod64.c)
 * against the host's: edges (0, 1, powers of two, all ones, n < d, n = d,
 * a divisor with its top bit set) and 2 000 000 random pairs of every
 * width; the quotient and the remainder, with and without rem. 0.1 s. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "boards/stm32f4/udivmod64.h"

static void check(uint64_t n, uint64_t d)
{
    uint64_t r = 0xDEADu;
    uint64_t q = stm32f4_udivmod64(n, d, &r);
    if (q != n / d || r != n % d) {
        fail_msg("%llu / %llu: got %llu rem %llu", (unsigned long long)n, (unsigned long long)d, (unsigned long long)q,
                 (unsigned long long)r);
    }
    assert_true(stm32f4_udivmod64(n, d, NULL) == n / d);
}

static uint64_t rng = 0x9E3779B97F4A7C15u;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

static void test_edges(void **st)
{
    (void)st;
    const uint64_t v[] = {1,
                          2,
                          3,
                          7,
                          10,
                          0xFFFFFFFFu,
                          0x100000000u,
                          0x8000000000000000u,
                          0x8000000000000001u,
                          0xFFFFFFFFFFFFFFFEu,
                          0xFFFFFFFFFFFFFFFFu,
                          1000000007u,
                          0x123456789ABCDEFu};
    size_t n = sizeof v / sizeof v[0];
    for (size_t i = 0; i < n; i++) {
        check(0, v[i]);
        for (size_t j = 0; j < n; j++) {
            check(v[i], v[j]);
        }
    }
}

static void test_random(void **st)
{
    (void)st;
    for (int i = 0; i < 2000000; i++) {
        uint64_t n = next() >> (next() & 63u), d = next() >> (next() & 63u);
        check(n, d == 0 ? 1 : d);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_edges),
        cmocka_unit_test(test_random),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
