/* fw_assert_host.c - the host's fw_assert_failed (firmware/base/assert.h):
 * the file and line on stderr, then abort(), so a test, a fuzzer or
 * host-sim stops at the broken precondition. Its own archive, linked last
 * by every host program that links firmware code (host-sim.mk). */
#include <stdio.h>
#include <stdlib.h>

#include "firmware/base/assert.h"

void fw_assert_failed(const char *file, unsigned line)
{
    fprintf(stderr, "%s:%u: firmware assertion failed\n", file ? file : "?", line);
    abort();
}
