/* hal_can.h - a classic CAN controller behind two queues.
 *
 * Received frames that pass the acceptance filters go into a receive queue
 * (filled by the driver in ISR context); frames to send go into a transmit
 * queue the driver drains. The firmware only pushes and pops, from
 * BACKGROUND; neither call blocks. The protocol on top is firmware/app/protocol.c.
 *
 * Bus-off: the driver reports it (hal_can_status) and recovers on its own
 * by the standard rule (128 x 11 recessive bits), then reports error-active
 * again; frames queued meanwhile stay queued (up to the queue's depth). */
#ifndef HAL_CAN_H
#define HAL_CAN_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_common.h"

enum {
    HAL_CAN_MAX_DLC = 8,
    HAL_CAN_MAX_FILTERS = 8,
};

#define HAL_CAN_FLAG_RTR 0x01u /* remote frame (no data) */
#define HAL_CAN_FLAG_EXT 0x02u /* 29-bit identifier (not used by the protocol) */

typedef struct {
    uint32_t id;   /* 11-bit (or 29-bit with HAL_CAN_FLAG_EXT) */
    uint8_t len;   /* 0..8 */
    uint8_t flags; /* HAL_CAN_FLAG_* */
    uint8_t data[HAL_CAN_MAX_DLC];
} hal_can_frame;

/* An acceptance filter: a standard frame passes if (id & mask) == (match & mask). */
typedef struct {
    uint16_t match;
    uint16_t mask;
} hal_can_filter;

typedef enum {
    HAL_CAN_ERROR_ACTIVE = 0,
    HAL_CAN_ERROR_WARNING, /* an error counter >= 96 */
    HAL_CAN_ERROR_PASSIVE, /* an error counter >= 128 */
    HAL_CAN_BUS_OFF,       /* TEC > 255: off the bus, recovering */
    HAL_CAN_STOPPED,       /* not started */
} hal_can_state;

typedef struct {
    hal_can_state state;
    uint8_t tec, rec;          /* transmit / receive error counters */
    uint32_t bus_off_count;    /* bus-off events since start */
    uint32_t rx_overflow;      /* frames lost: receive queue full (or the
                                    controller's FIFO overran, counted once
                                    per overrun) */
    uint32_t rx_fifo_overruns; /* of rx_overflow: the controller's own FIFO
                                    overran (the receive interrupt was late);
                                    0 where the driver has no such FIFO */
    uint32_t tx_overflow;      /* hal_can_send refusals: transmit queue full */
    uint32_t tx_failed;        /* frames the controller gave up on (a mailbox
                                    completed without success); 0 where the
                                    driver can not tell */
} hal_can_status;

/* The bit rates every board supports, and the configuration's set
 * (CFG_BITRATE): 125, 250, 500 and 1000 kbit/s. Any context. */
static inline bool hal_can_bitrate_valid(uint32_t bitrate)
{
    return bitrate == 125000u || bitrate == 250000u || bitrate == 500000u || bitrate == 1000000u;
}

/* INIT or BACKGROUND (with the controller stopped by it first). Sets the
 * bit rate (hal_can_bitrate_valid) and the acceptance filters
 * (n <= HAL_CAN_MAX_FILTERS; n = 0 accepts nothing) and goes on the bus.
 * Returns 0, or -1 for an unsupported rate or n (controller left stopped). */
HAL_MUST_CHECK int hal_can_start(uint32_t bitrate, const hal_can_filter *filters, unsigned n);

/* BACKGROUND. Pops the oldest received frame; false if none. */
HAL_MUST_CHECK bool hal_can_receive(hal_can_frame *f);

/* BACKGROUND. Queues a frame for sending; false (frame dropped, counted)
 * if the transmit queue is full or the controller is stopped. */
HAL_MUST_CHECK bool hal_can_send(const hal_can_frame *f);

/* Any context. */
void hal_can_get_status(hal_can_status *s);

#endif
