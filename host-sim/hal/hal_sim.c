/* hal_sim.c - host-sim's implementation of hal/ on the simulated board.
 *
 * The same contracts as a real board: duties latch at the next tick, the
 * break cuts the outputs and latches, flash only clears bits, CAN frames
 * pass the acceptance filters into a bounded queue. */
#include <string.h>

#include "boards/stm32f405-feeder/board_analog.h"
#include "host-sim/hal/sim_hw.h"

sim_hw g_hw;

_Static_assert((int)SIM_IO_QUEUE >= (int)HAL_IO_EDGE_QUEUE_MIN, "hal_io.h: every board's edge queue holds 32");

void sim_hw_reset(bool keep_nvm)
{
    static uint8_t nvm[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
    static uint8_t cset[HAL_CSET_SLOTS][SIM_CSET_SLOT_BYTES];
    static uint8_t image[HAL_IMAGE_SLOTS][SIM_IMAGE_SLOT_BYTES];
    static uint8_t counter[SIM_SEC_COUNTER_BYTES];
    static uint8_t key[HAL_IMAGE_PUBLIC_KEY_BYTES];
    bool key_none = g_hw.boot_key_none;
    int running = g_hw.image_running;
    unsigned resets = g_hw.image_resets;
    uint32_t io_in = g_hw.io_in;
    uint8_t uid[HAL_UID_BYTES];
    memcpy(uid, g_hw.uid, sizeof uid);
    if (keep_nvm) {
        memcpy(nvm, g_hw.nvm, sizeof nvm);
        memcpy(cset, g_hw.cset, sizeof cset);
        memcpy(image, g_hw.image, sizeof image);
        memcpy(counter, g_hw.sec_counter, sizeof counter);
        memcpy(key, g_hw.boot_key, sizeof key);
    }
    memset(&g_hw, 0, sizeof g_hw);
    if (keep_nvm) {
        memcpy(g_hw.nvm, nvm, sizeof nvm);
        memcpy(g_hw.cset, cset, sizeof cset);
        memcpy(g_hw.image, image, sizeof image);
        memcpy(g_hw.sec_counter, counter, sizeof counter);
        memcpy(g_hw.boot_key, key, sizeof key); /* the board's: a test's key stays */
        g_hw.boot_key_none = key_none;
        g_hw.image_running = running; /* a reset keeps the boot's choice (sim_image_boot) */
        g_hw.image_resets = resets;
        g_hw.io_in = io_in; /* the world outside stays as it is */
        memcpy(g_hw.uid, uid, sizeof uid);
    } else {
        memset(g_hw.nvm, 0xFF, sizeof g_hw.nvm);
        memset(g_hw.cset, 0xFF, sizeof g_hw.cset);
        memset(g_hw.image, 0xFF, sizeof g_hw.image);
        memset(g_hw.sec_counter, 0xFF, sizeof g_hw.sec_counter);
        sim_image_default_key();
        g_hw.image_running = -1;
    }
    g_hw.nvm_budget = -1;
    g_hw.can.state = HAL_CAN_STOPPED;
    /* the reference board's front end, from its own header: 81.37 mV per
     * count on the bus (333.2 V full scale), 806 uA per count on a bipolar
     * shunt amplifier (+-1.65 A), and its default limits */
    g_hw.scales = (hal_adc_scale){
        .vbus_uV_per_count = FEEDER_VBUS_uV_PER_COUNT,
        .current_uA_per_count = FEEDER_CURRENT_uA_PER_COUNT,
        .current_zero_count = FEEDER_CURRENT_ZERO_COUNT,
        .vbus_full_scale_mV = FEEDER_VBUS_FULL_SCALE_mV,
        .current_full_scale_mA = FEEDER_CURRENT_FULL_SCALE_mA,
        .vbus_min_default_dV = FEEDER_VBUS_MIN_DEFAULT_dV,
        .vbus_max_default_dV = FEEDER_VBUS_MAX_DEFAULT_dV,
        .imax_default_mA = FEEDER_IMAX_DEFAULT_mA,
    };
    g_hw.clock_source = HAL_CLOCK_FIXED;
    g_hw.fault_exception = HAL_FAULT_NONE;
    for (int b = 0; b < HAL_BEAMS; b++) {
        g_hw.pending.leg_a[b] = g_hw.pending.leg_b[b] = g_hw.applied.leg_a[b] = g_hw.applied.leg_b[b] = 32768;
    }
}

/* ---- board ---- */
void hal_board_init(void)
{
}
const char *hal_board_name(void)
{
    return "host-sim";
}

void hal_board_uid(uint8_t uid[HAL_UID_BYTES])
{
    memcpy(uid, g_hw.uid, HAL_UID_BYTES);
}

uint32_t hal_irq_save(void)
{
    if (g_hw.irq_depth == 0 && g_hw.irq_hook) {
        g_hw.irq_hook(); /* the tick may run just before the mask is taken */
    }
    return g_hw.irq_depth++;
}

void hal_irq_restore(uint32_t saved)
{
    g_hw.irq_depth = saved;
    if (saved == 0 && g_hw.irq_hook) {
        g_hw.irq_hook(); /* ... and just after it is released */
    }
}

uint32_t hal_reset_cause(uint32_t *fault_address)
{
    uint32_t c = g_hw.reset_cause;
    if (fault_address) {
        *fault_address = c == HAL_RESET_HARD_FAULT ? g_hw.fault_pc : 0;
    }
    g_hw.reset_cause = HAL_RESET_POWER_ON;
    return c;
}

uint32_t hal_fault_exception(void)
{
    return g_hw.fault_exception;
}
uint32_t hal_clock_source(void)
{
    return g_hw.clock_source;
}

void hal_system_reset(void)
{
    g_hw.reset_requests++;
}

/* ---- tick ---- */
int hal_tick_start(uint32_t tick_hz, hal_tick_fn fn)
{
    if (g_hw.tick_fail || fn == NULL || tick_hz < HAL_TICK_HZ_MIN || tick_hz > HAL_TICK_HZ_MAX) {
        return -1;
    }
    g_hw.tick_hz = tick_hz;
    g_hw.tick_fn = fn;
    return 0;
}

uint32_t hal_tick_hz(void)
{
    return g_hw.tick_hz;
}
uint32_t hal_tick_overruns(void)
{
    return g_hw.tick_overruns;
}
/* Virtual time: a tick takes no simulated time. */
uint32_t hal_tick_worst_ns(void)
{
    return 0;
}

uint32_t hal_time_us(void)
{
    if (!g_hw.tick_hz) {
        return 0;
    }
    return (uint32_t)(g_hw.ticks * 1000000u / g_hw.tick_hz);
}

/* ---- PWM ---- */
void hal_pwm_write(const hal_pwm_duty *d)
{
    g_hw.pending = *d;
}

bool hal_pwm_enable(bool on)
{
    if (on && g_hw.break_latched) {
        return false;
    }
    g_hw.enabled = on;
    return true;
}

bool hal_pwm_enabled(void)
{
    return g_hw.enabled;
}
bool hal_pwm_break_latched(void)
{
    return g_hw.break_latched;
}

bool hal_pwm_break_clear(void)
{
    if (g_hw.break_input) {
        return false;
    }
    g_hw.break_latched = false;
    return true;
}

/* ---- ADC ---- */
void hal_adc_read(hal_adc_sample *s)
{
    *s = g_hw.adc;
}
const hal_adc_scale *hal_adc_scales(void)
{
    return &g_hw.scales;
}

/* ---- NVM: flash semantics, with writes that can be cut short ---- */
uint32_t hal_nvm_slot_size(void)
{
    return SIM_NVM_SLOT_BYTES;
}

/* One more word may be written; false once the budget is spent (power lost). */
bool sim_hw_spend(void)
{
    if (g_hw.nvm_budget == 0) {
        return false;
    }
    if (g_hw.nvm_budget > 0) {
        g_hw.nvm_budget--;
    }
    return true;
}

int hal_nvm_erase(unsigned slot)
{
    if (slot >= HAL_NVM_SLOTS) {
        return -1;
    }
    g_hw.nvm_erases++;
    /* an erase cut short leaves a prefix erased and the rest as it was */
    for (uint32_t w = 0; w < SIM_NVM_SLOT_BYTES / 4; w++) {
        if (!sim_hw_spend()) {
            return -1;
        }
        memset(&g_hw.nvm[slot][4 * w], 0xFF, 4);
    }
    return 0;
}

int hal_nvm_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (slot >= HAL_NVM_SLOTS || offset % 4 || len % 4 || offset + len > SIM_NVM_SLOT_BYTES) {
        return -1;
    }
    const uint8_t *src = data;
    for (uint32_t i = 0; i < len; i += 4) {
        if (!sim_hw_spend()) {
            return -1;
        }
        g_hw.nvm_writes++;
        for (int k = 0; k < 4; k++) {
            g_hw.nvm[slot][offset + i + (uint32_t)k] &= src[i + (uint32_t)k]; /* only clears bits */
        }
    }
    return 0;
}

void hal_nvm_read(unsigned slot, uint32_t offset, void *data, uint32_t len)
{
    if (slot < HAL_NVM_SLOTS && offset + len <= SIM_NVM_SLOT_BYTES) {
        memcpy(data, &g_hw.nvm[slot][offset], len);
    } else {
        memset(data, 0xFF, len);
    }
}

/* ---- coefficient-set slots: as the NVM above, on g_hw.cset ---- */
uint32_t hal_cset_slot_size(void)
{
    return SIM_CSET_SLOT_BYTES;
}

int hal_cset_erase(unsigned slot)
{
    if (slot >= HAL_CSET_SLOTS || g_hw.enabled) {
        return -1;
    }
    g_hw.nvm_erases++;
    for (uint32_t w = 0; w < SIM_CSET_SLOT_BYTES / 4; w++) {
        if (!sim_hw_spend()) {
            return -1;
        }
        memset(&g_hw.cset[slot][4 * w], 0xFF, 4);
    }
    return 0;
}

int hal_cset_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (slot >= HAL_CSET_SLOTS || offset % 4 || len % 4 || offset > SIM_CSET_SLOT_BYTES ||
        len > SIM_CSET_SLOT_BYTES - offset || g_hw.enabled) {
        return -1;
    }
    const uint8_t *src = data;
    for (uint32_t i = 0; i < len; i += 4) {
        if (!sim_hw_spend()) {
            return -1;
        }
        g_hw.nvm_writes++;
        for (int k = 0; k < 4; k++) {
            g_hw.cset[slot][offset + i + (uint32_t)k] &= src[i + (uint32_t)k];
        }
    }
    return 0;
}

const void *hal_cset_map(unsigned slot)
{
    return slot < HAL_CSET_SLOTS ? g_hw.cset[slot] : NULL;
}

void hal_cset_read(unsigned slot, uint32_t offset, void *data, uint32_t len)
{
    if (slot < HAL_CSET_SLOTS && offset <= SIM_CSET_SLOT_BYTES && len <= SIM_CSET_SLOT_BYTES - offset) {
        memcpy(data, &g_hw.cset[slot][offset], len);
    } else {
        memset(data, 0xFF, len);
    }
}

/* ---- watchdog ---- */
int hal_watchdog_start(uint32_t timeout_ms)
{
    if (g_hw.wd_fail || timeout_ms == 0) {
        return -1;
    }
    g_hw.wd_started = true;
    g_hw.wd_timeout_ms = timeout_ms;
    g_hw.wd_kick_tick = g_hw.ticks;
    return 0;
}

void hal_watchdog_kick(void)
{
    g_hw.wd_kick_tick = g_hw.ticks;
}

/* ---- digital I/O ---- */
void sim_io_input(unsigned input, bool level, uint32_t t_us)
{
    uint32_t bit = 1u << input;
    if (input >= HAL_IO_INPUTS || ((g_hw.io_in & bit) != 0) == level) {
        return;
    }
    g_hw.io_in ^= bit;
    if (g_hw.io_count == SIM_IO_QUEUE) {
        g_hw.io_lost++;
        g_hw.io_lost_pending = true;
        return;
    }
    g_hw.io_q[(g_hw.io_head + g_hw.io_count) % SIM_IO_QUEUE] = (hal_io_edge){
        .t_us = t_us, .input = (uint8_t)input, .level = level, .flags = g_hw.io_lost_pending ? HAL_IO_EDGE_LOST : 0u};
    g_hw.io_lost_pending = false;
    g_hw.io_count++;
}

uint32_t hal_io_inputs(void)
{
    return g_hw.io_in;
}

bool hal_io_edge_take(hal_io_edge *e)
{
    if (g_hw.io_count == 0) {
        return false;
    }
    *e = g_hw.io_q[g_hw.io_head];
    g_hw.io_head = (g_hw.io_head + 1) % SIM_IO_QUEUE;
    g_hw.io_count--;
    return true;
}

uint32_t hal_io_edges_lost(void)
{
    return g_hw.io_lost;
}

void hal_io_set_outputs(uint32_t mask, uint32_t levels)
{
    mask &= HAL_IO_OUTPUTS_MASK;
    uint32_t v = (g_hw.io_out & ~mask) | (levels & mask);
    if (v != g_hw.io_out) {
        g_hw.io_out_changes++;
    }
    g_hw.io_out = v;
}

uint32_t hal_io_outputs(void)
{
    return g_hw.io_out;
}

void hal_io_get_info(hal_io_info *info)
{
    /* the track's crossing times are exact; t_us rounds them down */
    *info = (hal_io_info){.inputs = HAL_IO_INPUTS_MASK,
                          .outputs = HAL_IO_OUTPUTS_MASK,
                          .resolution_us = 1,
                          .latency_us = 1,
                          .queue = SIM_IO_QUEUE};
}

/* ---- CAN ---- */
static bool push(sim_can_queue *q, const hal_can_frame *f)
{
    if (q->count == SIM_CAN_QUEUE) {
        return false;
    }
    q->q[(q->head + q->count) % SIM_CAN_QUEUE] = *f;
    q->count++;
    return true;
}

static bool pop(sim_can_queue *q, hal_can_frame *f)
{
    if (q->count == 0) {
        return false;
    }
    *f = q->q[q->head];
    q->head = (q->head + 1) % SIM_CAN_QUEUE;
    q->count--;
    return true;
}

int hal_can_start(uint32_t bitrate, const hal_can_filter *filters, unsigned n)
{
    if (!hal_can_bitrate_valid(bitrate) || n > HAL_CAN_MAX_FILTERS) {
        g_hw.can.state = HAL_CAN_STOPPED;
        return -1;
    }
    g_hw.can_bitrate = bitrate;
    g_hw.can_nfilters = n;
    for (unsigned i = 0; i < n; i++) {
        g_hw.can_filters[i] = filters[i];
    }
    g_hw.can.state = HAL_CAN_ERROR_ACTIVE;
    return 0;
}

bool hal_can_receive(hal_can_frame *f)
{
    return pop(&g_hw.rx, f);
}

bool hal_can_send(const hal_can_frame *f)
{
    if (g_hw.can.state == HAL_CAN_STOPPED || !push(&g_hw.tx, f)) {
        g_hw.can.tx_overflow++;
        return false;
    }
    return true;
}

void hal_can_get_status(hal_can_status *s)
{
    *s = g_hw.can;
}

bool sim_can_inject(const hal_can_frame *f)
{
    if (g_hw.can.state == HAL_CAN_STOPPED || (f->flags & HAL_CAN_FLAG_EXT)) {
        return false;
    }
    bool pass = false;
    for (unsigned i = 0; i < g_hw.can_nfilters; i++) {
        pass |= ((f->id ^ g_hw.can_filters[i].match) & g_hw.can_filters[i].mask) == 0;
    }
    if (!pass) {
        return false;
    }
    if (!push(&g_hw.rx, f)) {
        g_hw.can.rx_overflow++;
        return false;
    }
    return true;
}

bool sim_can_collect(hal_can_frame *f)
{
    return pop(&g_hw.tx, f);
}
