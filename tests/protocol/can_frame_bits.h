/* can_frame_bits.h - a classic CAN standard data frame's bits on the wire
 * (the benchmarks' bus time: bench_protocol.c, bench_transfer.c). Header
 * only, host only. */
#ifndef TESTS_CAN_FRAME_BITS_H
#define TESTS_CAN_FRAME_BITS_H

#include <stdint.h>

#include "../../hal/hal_can.h"


/* The bits from SOF to the end of the CRC (the stuffed part), for a
 * standard data frame; returns their number. */
static inline int frame_bits(const hal_can_frame *f, uint8_t *bits)
{
    int n = 0;
    bits[n++] = 0; /* SOF */
    for (int i = 10; i >= 0; i--)
        bits[n++] = (uint8_t)(f->id >> i & 1);
    bits[n++] = 0; /* RTR: data frame */
    bits[n++] = 0; /* IDE: standard */
    bits[n++] = 0; /* r0 */
    for (int i = 3; i >= 0; i--)
        bits[n++] = (uint8_t)(f->len >> i & 1);
    for (int b = 0; b < f->len; b++)
        for (int i = 7; i >= 0; i--)
            bits[n++] = (uint8_t)(f->data[b] >> i & 1);
    uint16_t crc = 0; /* CRC-15/CAN, x^15 + x^14 + x^10 + x^8 + x^7 + x^4 + x^3 + 1 */
    for (int i = 0; i < n; i++) {
        int next = bits[i] ^ (crc >> 14 & 1);
        crc = (uint16_t)(crc << 1 & 0x7FFF);
        if (next)
            crc ^= 0x4599;
    }
    for (int i = 14; i >= 0; i--)
        bits[n++] = (uint8_t)(crc >> i & 1);
    return n;
}

static inline int stuff_bits(const uint8_t *bits, int n)
{
    int stuffed = 0, run = 0;
    uint8_t last = 2;
    for (int i = 0; i < n; i++) {
        if (bits[i] == last) {
            run++;
        } else {
            last = bits[i];
            run = 1;
        }
        if (run == 5) { /* a complement bit goes in; it starts the next run */
            stuffed++;
            last = (uint8_t)!last;
            run = 1;
        }
    }
    return stuffed;
}

/* Unstuffed: SOF .. CRC (34 + 8n), then CRC delimiter, ACK slot and
 * delimiter, EOF (7) and the intermission (3): 47 + 8n bits. */
static inline int nominal_bits(int dlc)
{
    return 47 + 8 * dlc;
}

/* Worst case: one stuff bit per 4 bits after the first of the 34 + 8n. */
static inline int worst_bits(int dlc)
{
    return nominal_bits(dlc) + (34 + 8 * dlc - 1) / 4;
}

/* The frame's bits on the wire with its real stuff bits, intermission
 * included. */
static inline int wire_bits(const hal_can_frame *f)
{
    uint8_t bits[160];
    int n = frame_bits(f, bits);
    return nominal_bits(f->len) + stuff_bits(bits, n);
}

#endif
