/* hal_bench.c - the HAL as plain memory, for counting the control tick's
 * instructions on a Cortex-M4 under emulation (run_bench.py). Nothing here
 * touches a peripheral: ADC samples are read from bench_adc (written by
 * the runner before each tick), duties go to bench_pwm. */
#include <stdint.h>

#include "hal/hal.h"
#include "firmware/base/assert.h"
#include "boards/bench-cm4/bench.h"
#include "boards/stm32f405-feeder/board_analog.h"

volatile hal_adc_sample bench_adc = {2048, 3687, 2048}; /* bus 300 V */
volatile hal_pwm_duty bench_pwm;
/* the reference board's front end, as host-sim's */
static const hal_adc_scale SCALES = {
    .vbus_uV_per_count = FEEDER_VBUS_uV_PER_COUNT,
    .current_uA_per_count = FEEDER_CURRENT_uA_PER_COUNT,
    .current_zero_count = FEEDER_CURRENT_ZERO_COUNT,
    .vbus_full_scale_mV = FEEDER_VBUS_FULL_SCALE_mV,
    .current_full_scale_mA = FEEDER_CURRENT_FULL_SCALE_mA,
    .vbus_min_default_dV = FEEDER_VBUS_MIN_DEFAULT_dV,
    .vbus_max_default_dV = FEEDER_VBUS_MAX_DEFAULT_dV,
    .imax_default_mA = FEEDER_IMAX_DEFAULT_mA,
};
static hal_tick_fn tick_fn;
static uint32_t tick_hz;
static bool enabled;
static uint32_t irq;
static uint8_t nvm[HAL_NVM_SLOTS][1024];

void hal_board_init(void)
{
    for (unsigned s = 0; s < HAL_NVM_SLOTS; s++) {
        for (unsigned i = 0; i < sizeof nvm[0]; i++) {
            nvm[s][i] = 0xFF;
        }
    }
}
const char *hal_board_name(void)
{
    return "bench-cm4";
}
uint32_t hal_irq_save(void)
{
    return irq++;
}
void hal_irq_restore(uint32_t saved)
{
    irq = saved;
}
uint32_t hal_reset_cause(uint32_t *a)
{
    if (a) {
        *a = 0;
    }
    return HAL_RESET_POWER_ON;
}
void hal_system_reset(void)
{
}
/* firmware/base/assert.h: a failed precondition stops the count at once
 * (an undefined instruction: the emulator reports it and the bench
 * fails). */
void fw_assert_failed(const char *file, unsigned line)
{
    (void)file;
    (void)line;
    __builtin_trap();
}

uint32_t hal_fault_exception(void)
{
    return HAL_FAULT_NONE;
}
/* The machine's I/O: nothing wired (the bench counts the tick's
 * instructions; the I/O runs in the main loop). */
uint32_t hal_io_inputs(void)
{
    return 0;
}
bool hal_io_edge_take(hal_io_edge *e)
{
    (void)e;
    return false;
}
uint32_t hal_io_edges_lost(void)
{
    return 0;
}
void hal_io_set_outputs(uint32_t mask, uint32_t levels)
{
    (void)mask;
    (void)levels;
}
uint32_t hal_io_outputs(void)
{
    return 0;
}
void hal_io_get_info(hal_io_info *info)
{
    *info = (hal_io_info){.resolution_us = 1, .queue = HAL_IO_EDGE_QUEUE_MIN};
}
void hal_board_uid(uint8_t uid[HAL_UID_BYTES])
{
    for (unsigned i = 0; i < HAL_UID_BYTES; i++) {
        uid[i] = 0;
    }
}

uint32_t hal_clock_source(void)
{
    return HAL_CLOCK_FIXED;
}

int hal_tick_start(uint32_t hz, hal_tick_fn fn)
{
    tick_hz = hz;
    tick_fn = fn;
    return 0;
}
uint32_t hal_tick_hz(void)
{
    return tick_hz;
}
uint32_t hal_tick_overruns(void)
{
    return 0;
}
uint32_t hal_tick_worst_ns(void)
{
    return 0;
}
uint32_t hal_time_us(void)
{
    return 0;
}

void hal_pwm_write(const hal_pwm_duty *d)
{
    bench_pwm = *d;
}
bool hal_pwm_enable(bool on)
{
    enabled = on;
    return true;
}
bool hal_pwm_enabled(void)
{
    return enabled;
}
bool hal_pwm_break_latched(void)
{
    return false;
}
bool hal_pwm_break_clear(void)
{
    return true;
}

void hal_adc_read(hal_adc_sample *s)
{
    *s = bench_adc;
}
const hal_adc_scale *hal_adc_scales(void)
{
    return &SCALES;
}

uint32_t hal_nvm_slot_size(void)
{
    return sizeof nvm[0];
}
int hal_nvm_erase(unsigned slot)
{
    for (unsigned i = 0; i < sizeof nvm[0]; i++) {
        nvm[slot][i] = 0xFF;
    }
    return 0;
}
int hal_nvm_program(unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    const uint8_t *d = data;
    for (uint32_t i = 0; i < len; i++) {
        nvm[slot][off + i] &= d[i];
    }
    return 0;
}
void hal_nvm_read(unsigned slot, uint32_t off, void *data, uint32_t len)
{
    uint8_t *d = data;
    for (uint32_t i = 0; i < len; i++) {
        d[i] = nvm[slot][off + i];
    }
}

/* No coefficient-set storage on the bench (the tick never touches it):
 * an empty store that reads erased and refuses writes. */
uint32_t hal_cset_slot_size(void)
{
    return 0;
}
int hal_cset_erase(unsigned slot)
{
    (void)slot;
    return -1;
}
int hal_cset_program(unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    (void)slot;
    (void)off;
    (void)data;
    (void)len;
    return -1;
}
const void *hal_cset_map(unsigned slot)
{
    (void)slot;
    return 0;
}
void hal_cset_read(unsigned slot, uint32_t off, void *data, uint32_t len)
{
    (void)slot;
    (void)off;
    uint8_t *d = data;
    for (uint32_t i = 0; i < len; i++) {
        d[i] = 0xFF;
    }
}

int hal_watchdog_start(uint32_t ms)
{
    (void)ms;
    return 0;
}
void hal_watchdog_kick(void)
{
}

int hal_can_start(uint32_t b, const hal_can_filter *f, unsigned n)
{
    (void)b, (void)f, (void)n;
    return 0;
}
bool hal_can_receive(hal_can_frame *f)
{
    (void)f;
    return false;
}
bool hal_can_send(const hal_can_frame *f)
{
    (void)f;
    return true;
}
void hal_can_get_status(hal_can_status *s)
{
    *s = (hal_can_status){0};
}
