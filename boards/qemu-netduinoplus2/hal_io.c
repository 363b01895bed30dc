/* hal_io.c - hal_io.h under QEMU, whose netduinoplus2 machine models no
 * GPIO (README "Digital I/O: the stand-in"): the inputs are a word the
 * host sets over the SLCAN line (!Ixx, slcan_dev.h), each change queued
 * as an edge on the family's edge queue (boards/stm32f4/edge_in.h) with
 * TIM5's microsecond, as the reference board's EXTI interrupt queues its
 * pins' edges; the outputs are memory. And hal_board_uid. */
#include "boards/qemu-netduinoplus2/qemu_board.h"
#include "boards/stm32f4/edge_in.h"
#include "hal/hal_board.h"
#include "hal/hal_io.h"
#include "hal/hal_time.h"

static volatile uint32_t inputs; /* written by the USART interrupt only */
volatile uint32_t qemu_io_outputs;
__attribute__((section(".noinit"))) volatile qemu_uid_block qemu_uid;

void qemu_io_set_inputs(uint32_t levels)
{
    uint32_t t = hal_time_us();
    uint32_t changed = (levels ^ inputs) & HAL_IO_INPUTS_MASK;
    inputs = levels & HAL_IO_INPUTS_MASK;
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        if ((changed >> i) & 1u) {
            stm32f4_edge_push(t, i, (levels >> i) & 1u);
        }
    }
}

uint32_t hal_io_inputs(void)
{
    return inputs;
}

void hal_io_set_outputs(uint32_t mask, uint32_t levels)
{
    mask &= HAL_IO_OUTPUTS_MASK;
    qemu_io_outputs = (qemu_io_outputs & ~mask) | (levels & mask);
}

uint32_t hal_io_outputs(void)
{
    return qemu_io_outputs;
}

void hal_io_get_info(hal_io_info *info)
{
    /* timed when the USART interrupt handles the command: the stand-in's
     * edge is the command, so it is not late */
    *info = (hal_io_info){.inputs = HAL_IO_INPUTS_MASK,
                          .outputs = HAL_IO_OUTPUTS_MASK,
                          .resolution_us = 1,
                          .latency_us = 1,
                          .queue = STM32F4_EDGE_QUEUE};
}

void hal_board_uid(uint8_t uid[HAL_UID_BYTES])
{
    static const uint8_t base[8] = {'Q', 'E', 'M', 'U', 0, 0, 0, 0};
    uint32_t n = qemu_uid.magic == QEMU_UID_MAGIC ? qemu_uid.instance : 0u;
    for (unsigned i = 0; i < 8; i++) {
        uid[i] = base[i];
    }
    for (unsigned i = 0; i < 4; i++) {
        uid[8 + i] = (uint8_t)(n >> (24 - 8 * i));
    }
}
