/* twin_mcu.c - the chip: memories, reset, the bus (which address is which
 * model, clock gating), time and events, interrupt lines, pins. See
 * twin_mcu.h. */
#include "host-sim/twin/twin_mcu.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* ---- memories ---- */

static uint8_t *alloc_mem(size_t n, uint8_t fill)
{
    uint8_t *p = aligned_alloc(4096, n);
    if (p) {
        memset(p, fill, n);
    }
    return p;
}

int twin_mcu_init(twin_mcu *m, const twin_board_ops *board, void *board_ctx)
{
    memset(m, 0, sizeof *m);
    m->flash = alloc_mem(TWIN_FLASH_SIZE, 0xFF);
    m->otp = alloc_mem(TWIN_OTP_PAGE_SIZE, 0xFF);
    m->sram = alloc_mem(TWIN_SRAM_SIZE, 0);
    m->ccm = alloc_mem(TWIN_CCM_SIZE, 0);
    if (!m->flash || !m->otp || !m->sram || !m->ccm) {
        return -1;
    }
    /* The factory data behind the OTP area (RM0090 39.1, 39.2): the 96-bit
     * unique id at 0x1FFF7A10 and the flash size in KiB at 0x1FFF7A22. */
    static const uint8_t uid[12] = {0x32, 0x00, 0x2B, 0x00, 0x0F, 0x51, 0x34, 0x33, 0x38, 0x36, 0x35, 0x31};
    memcpy(m->otp + 0x210, uid, sizeof uid);
    memset(m->otp + 0x21C, 0xFF, 6);
    m->otp[0x222] = 0x00;
    m->otp[0x223] = 0x04;
    m->board = board;
    m->lsi_hz = 32000u;
    m->board_ctx = board_ctx;
    m->fl.datasheet_max = false;
    m->can.bus_bitrate = 500000;
    m->can.host_acks = true;
    m->log = NULL;
    twin_mcu_reset(m, TWIN_RESET_POWER_ON);
    return 0;
}

void twin_mcu_free(twin_mcu *m)
{
    free(m->flash);
    free(m->otp);
    free(m->sram);
    free(m->ccm);
    m->flash = m->otp = m->sram = m->ccm = NULL;
}

/* What SRAM holds at power-up: not zero (the images must not rely on it),
 * but reproducible. */
static void noise(uint8_t *p, size_t n, uint64_t seed)
{
    uint64_t x = seed;
    for (size_t i = 0; i < n; i++) {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        p[i] = (uint8_t)(x >> 24);
    }
}

void twin_mcu_reset(twin_mcu *m, twin_reset_kind kind)
{
    if (kind == TWIN_RESET_POWER_ON) {
        noise(m->sram, TWIN_SRAM_SIZE, 0x9E3779B97F4A7C15ull + m->resets[0]);
        noise(m->ccm, TWIN_CCM_SIZE, 0xD1B54A32D192ED03ull + m->resets[0]);
    }
    m->resets[kind]++;
    m->reset_pending = false;
    twin_rcc_reset(m, kind);
    twin_mcu_clocks_changed(m);
    twin_flash_reset(m);
    twin_iwdg_reset(m);
    twin_gpio_reset(m);
    twin_exti_reset(m);
    twin_tim_reset(m, &m->tim1, 1);
    twin_tim_reset(m, &m->tim8, 8);
    twin_tim_reset(m, &m->tim2, 2);
    twin_adc_reset(m);
    twin_can_reset(m);
    twin_core_reset(m);
    m->irq_dirty = true;
    m->deadline = 0;
    /* The option bytes' WDG_SW = 0 starts the IWDG at every reset
     * (RM0090 3.7.1, 21.3.2): a hardware watchdog. */
    if (!(m->fl.optcr & (1u << 5))) {
        m->iwdg.running = true;
        m->iwdg.reload_at = m->now;
        m->iwdg.reload_value = m->iwdg.rlr_eff;
        twin_rcc_lsi_force(m);
    }
}

/* ---- messages ---- */

void twin_mcu_log(twin_mcu *m, const char *fmt, ...)
{
    if (!m->log) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    fprintf(m->log, "twin %10.6f s: ", (double)m->now / (double)TWIN_TU_HZ);
    vfprintf(m->log, fmt, ap);
    fputc('\n', m->log);
    va_end(ap);
}

void twin_mcu_stop(twin_mcu *m, uint32_t addr, const char *fmt, ...)
{
    if (m->stopped) {
        return;
    }
    m->stopped = true;
    m->stop_addr = addr;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m->stop_msg, sizeof m->stop_msg, fmt, ap);
    va_end(ap);
}

/* ---- clocks ---- */

uint32_t twin_flash_ws_needed(uint32_t hclk)
{
    /* RM0090 Table 10, VDD 2.7..3.6 V: one wait state per 30 MHz. */
    return hclk == 0 ? 0 : (hclk - 1u) / 30000000u;
}

void twin_mcu_clocks_changed(twin_mcu *m)
{
    twin_clocks old = m->clk;
    twin_rcc_derive(&m->rcc, m->lsi_hz ? m->lsi_hz : 32000u, &m->clk);
    if (old.hclk != m->clk.hclk && old.hclk != 0) {
        twin_mcu_log(m, "HCLK %u -> %u Hz", old.hclk, m->clk.hclk);
    }
    m->flash_ws_required = twin_flash_ws_needed(m->clk.hclk);
    twin_tim_clocks_changed(m, &m->tim1);
    twin_tim_clocks_changed(m, &m->tim8);
    twin_tim_clocks_changed(m, &m->tim2);
}

/* ---- pins ---- */

int twin_mcu_pin_af(const twin_mcu *m, unsigned port, unsigned pin)
{
    const twin_gpio *g = &m->gpio[port];
    if (((g->moder >> (2 * pin)) & 3u) != 2u) {
        return -1;
    }
    return (int)((g->afr[pin >> 3] >> (4 * (pin & 7u))) & 0xFu);
}

/* The alternate functions of the pins the feeder board uses (datasheet
 * DS8626, Table 9 "Alternate function mapping"), as outputs: TIM1/TIM8
 * channels and complementary outputs, CAN1_TX. An AF the table does not
 * know drives nothing the twin models: the run stops. */
typedef struct {
    uint8_t port, pin, af;
    uint8_t what; /* 1 TIM1, 8 TIM8: channel below; 20 CAN1_TX; 21 input only */
    uint8_t ch;   /* 0-based channel */
    bool neg;     /* the complementary output CHxN */
} af_entry;

static const af_entry af_table[] = {
    {0, 8, 1, 1, 0, false},   /* PA8  TIM1_CH1 */
    {0, 9, 1, 1, 1, false},   /* PA9  TIM1_CH2 */
    {0, 7, 1, 1, 0, true},    /* PA7  TIM1_CH1N */
    {0, 7, 3, 8, 0, true},    /* PA7  TIM8_CH1N */
    {1, 13, 1, 1, 0, true},   /* PB13 TIM1_CH1N */
    {1, 14, 1, 1, 1, true},   /* PB14 TIM1_CH2N */
    {1, 14, 3, 8, 1, true},   /* PB14 TIM8_CH2N */
    {1, 0, 1, 1, 1, true},    /* PB0  TIM1_CH2N */
    {1, 0, 3, 8, 1, true},    /* PB0  TIM8_CH2N */
    {2, 6, 3, 8, 0, false},   /* PC6  TIM8_CH1 */
    {2, 7, 3, 8, 1, false},   /* PC7  TIM8_CH2 */
    {1, 12, 1, 21, 0, false}, /* PB12 TIM1_BKIN (input) */
    {0, 6, 1, 21, 0, false},  /* PA6  TIM1_BKIN (input) */
    {0, 6, 3, 21, 0, false},  /* PA6  TIM8_BKIN (input) */
    {1, 8, 9, 21, 0, false},  /* PB8  CAN1_RX (input) */
    {1, 9, 9, 20, 0, false},  /* PB9  CAN1_TX */
    {0, 13, 0, 21, 0, false}, /* PA13 JTMS-SWDIO (the debug port: the reset state) */
    {0, 14, 0, 21, 0, false}, /* PA14 JTCK-SWCLK */
    {0, 15, 0, 21, 0, false}, /* PA15 JTDI */
    {1, 3, 0, 21, 0, false},  /* PB3  JTDO/TRACESWO */
    {1, 4, 0, 21, 0, false},  /* PB4  NJTRST */
};

int twin_af_output(twin_mcu *m, unsigned port, unsigned pin, unsigned af)
{
    for (size_t i = 0; i < sizeof af_table / sizeof af_table[0]; i++) {
        const af_entry *e = &af_table[i];
        if (e->port != port || e->pin != pin || e->af != af) {
            continue;
        }
        switch (e->what) {
        case 1:
            return twin_tim_output(m, &m->tim1, e->ch, e->neg);
        case 8:
            return twin_tim_output(m, &m->tim8, e->ch, e->neg);
        case 20:
            return 1; /* recessive between frames (the bus model carries the frames) */
        default:
            return -1; /* an input */
        }
    }
    twin_mcu_stop(m, 0x40020000u + 0x400u * port, "P%c%u in alternate function %u: not in the twin's AF table",
                  'A' + port, pin, af);
    return -1;
}

int twin_mcu_pin_output(twin_mcu *m, unsigned port, unsigned pin)
{
    const twin_gpio *g = &m->gpio[port];
    unsigned mode = (g->moder >> (2 * pin)) & 3u;
    bool od = (g->otyper >> pin) & 1u;
    int v = -1;
    if (mode == 1u) {
        v = (int)((g->odr >> pin) & 1u);
    } else if (mode == 2u) {
        unsigned af = (g->afr[pin >> 3] >> (4 * (pin & 7u))) & 0xFu;
        v = twin_af_output(m, port, pin, af);
    }
    if (v == 1 && od) {
        return -1; /* open drain: releases high */
    }
    return v;
}

int twin_mcu_pin_level(twin_mcu *m, unsigned port, unsigned pin)
{
    int drive = twin_mcu_pin_output(m, port, pin);
    if (drive >= 0) {
        return drive;
    }
    int ext = m->board && m->board->pin_drive ? m->board->pin_drive(m->board_ctx, port, pin) : -1;
    if (ext >= 0) {
        return ext;
    }
    unsigned pull = (m->gpio[port].pupdr >> (2 * pin)) & 3u;
    return pull == 1u ? 1 : 0;
}

/* ---- interrupts ---- */

void twin_mcu_irq(twin_mcu *m, unsigned irq, bool level)
{
    if (irq >= TWIN_IRQS) {
        return;
    }
    twin_core *c = &m->core;
    bool was = c->level[irq];
    c->level[irq] = level;
    if (level && !c->active[TWIN_EXC_IRQ0 + irq]) {
        c->pending[TWIN_EXC_IRQ0 + irq] = true;
    }
    if (level != was || level) {
        m->irq_dirty = true;
    }
}

/* ---- time ---- */

void twin_mcu_schedule(twin_mcu *m, twin_time t)
{
    if (t < m->deadline) {
        m->deadline = t;
    }
}

static twin_time next_event(const twin_mcu *m)
{
    twin_time e = twin_rcc_next(m), x;
    if ((x = twin_flash_next(m)) < e) {
        e = x;
    }
    if ((x = twin_iwdg_next(m)) < e) {
        e = x;
    }
    if ((x = twin_tim_next(&m->tim1)) < e) {
        e = x;
    }
    if ((x = twin_tim_next(&m->tim8)) < e) {
        e = x;
    }
    if ((x = twin_tim_next(&m->tim2)) < e) {
        e = x;
    }
    if ((x = twin_adc_next(m)) < e) {
        e = x;
    }
    if ((x = twin_can_next(m)) < e) {
        e = x;
    }
    if ((x = twin_core_next(m)) < e) {
        e = x;
    }
    return e;
}

static void advance_models(twin_mcu *m)
{
    twin_rcc_advance(m);
    twin_flash_advance(m);
    twin_iwdg_advance(m);
    twin_tim_advance(m, &m->tim1);
    twin_tim_advance(m, &m->tim8);
    twin_tim_advance(m, &m->tim2);
    twin_adc_advance(m);
    twin_can_advance(m);
    twin_core_advance(m);
}

void twin_mcu_advance(twin_mcu *m, twin_time t)
{
    for (int guard = 0; guard < 1000000 && !m->reset_pending; guard++) {
        twin_time e = next_event(m);
        if (e > t) {
            break;
        }
        if (e > m->now) {
            m->now = e;
        }
        advance_models(m);
    }
    if (t > m->now) {
        m->now = t;
    }
    if (!m->reset_pending) {
        advance_models(m);
    }
    m->deadline = next_event(m);
}

/* ---- the bus ---- */

enum {
    P_NONE = 0,
    P_TIM2,
    P_IWDG,
    P_CAN1,
    P_PWR,
    P_TIM1,
    P_TIM8,
    P_ADC,
    P_GPIO,
    P_RCC,
    P_FLASH,
    P_SYSCFG,
    P_EXTI,
};

typedef struct {
    uint8_t kind;
    uint8_t arg;
} periph_slot;

/* 0x40000000 + 1 KiB * i (RM0090 Table 1). */
static periph_slot map_of(uint32_t addr)
{
    uint32_t off = addr - TWIN_PERIPH_BASE;
    switch (off >> 10) {
    case 0x00:
        return (periph_slot){P_TIM2, 0};
    case 0x0C:
        return (periph_slot){P_IWDG, 0};
    case 0x19:
        return (periph_slot){P_CAN1, 0};
    case 0x1C:
        return (periph_slot){P_PWR, 0};
    case 0x40:
        return (periph_slot){P_TIM1, 0};
    case 0x41:
        return (periph_slot){P_TIM8, 0};
    case 0x48:
        return (periph_slot){P_ADC, 0};
    case 0x4E:
        return (periph_slot){P_SYSCFG, 0};
    case 0x4F:
        return (periph_slot){P_EXTI, 0};
    case 0x8E:
        return (periph_slot){P_RCC, 0};
    case 0x8F:
        return (periph_slot){P_FLASH, 0};
    default:
        break;
    }
    if (off >= 0x20000 && off < 0x22400) {
        return (periph_slot){P_GPIO, (uint8_t)((off - 0x20000) >> 10)};
    }
    return (periph_slot){P_NONE, 0};
}

static const char *periph_name(uint8_t kind)
{
    static const char *const names[] = {"?",   "TIM2", "IWDG", "CAN1",  "PWR",    "TIM1", "TIM8",
                                        "ADC", "GPIO", "RCC",  "FLASH", "SYSCFG", "EXTI"};
    return kind < sizeof names / sizeof names[0] ? names[kind] : "?";
}

bool twin_mcu_clock_on(const twin_mcu *m, uint32_t addr)
{
    periph_slot s = map_of(addr);
    const twin_rcc *r = &m->rcc;
    switch (s.kind) {
    case P_TIM2:
        return (r->apb1enr & 1u) && !(r->apb1rstr & 1u);
    case P_CAN1:
        return (r->apb1enr & (1u << 25)) && !(r->apb1rstr & (1u << 25));
    case P_PWR:
        return (r->apb1enr & (1u << 28)) && !(r->apb1rstr & (1u << 28));
    case P_TIM1:
        return (r->apb2enr & 1u) && !(r->apb2rstr & 1u);
    case P_TIM8:
        return (r->apb2enr & 2u) && !(r->apb2rstr & 2u);
    case P_ADC:
        return (r->apb2enr & (1u << 8)) && !(r->apb2rstr & (1u << 8));
    case P_SYSCFG:
        return (r->apb2enr & (1u << 14)) && !(r->apb2rstr & (1u << 14));
    case P_GPIO:
        return ((r->ahb1enr >> s.arg) & 1u) && !((r->ahb1rstr >> s.arg) & 1u);
    default:
        return true; /* RCC, FLASH, IWDG, EXTI: always clocked */
    }
}

static bool sub_word_ok(uint8_t kind)
{
    return kind == P_GPIO; /* byte and half-word accesses (RM0090 8.4) */
}

uint32_t twin_mcu_read(twin_mcu *m, uint32_t addr, unsigned size)
{
    if (addr >= TWIN_PPB_BASE) {
        return twin_core_read(m, addr, size);
    }
    periph_slot s = map_of(addr);
    if (s.kind == P_NONE) {
        twin_mcu_stop(m, addr, "read of 0x%08X: no model of this peripheral", addr);
        return 0;
    }
    if (size != 4 && !sub_word_ok(s.kind)) {
        twin_mcu_stop(m, addr, "%u-byte read of %s at 0x%08X: only word accesses are modelled", size,
                      periph_name(s.kind), addr);
        return 0;
    }
    if (!twin_mcu_clock_on(m, addr)) {
        /* A peripheral without its clock reads 0 and ignores writes. */
        m->clock_off_accesses++;
        twin_mcu_log(m, "read of %s 0x%08X with its clock off: 0", periph_name(s.kind), addr);
        return 0;
    }
    uint32_t off = addr & 0x3FFu, woff = off & ~3u, v = 0;
    switch (s.kind) {
    case P_TIM2:
        v = twin_tim_read(m, &m->tim2, woff);
        break;
    case P_IWDG:
        v = twin_iwdg_read(m, woff);
        break;
    case P_CAN1:
        v = twin_can_read(m, woff);
        break;
    case P_PWR:
        v = twin_pwr_read(m, woff);
        break;
    case P_TIM1:
        v = twin_tim_read(m, &m->tim1, woff);
        break;
    case P_TIM8:
        v = twin_tim_read(m, &m->tim8, woff);
        break;
    case P_ADC:
        v = twin_adc_read(m, woff);
        break;
    case P_GPIO:
        v = twin_gpio_read(m, s.arg, woff);
        break;
    case P_SYSCFG:
        v = twin_syscfg_read(m, woff);
        break;
    case P_EXTI:
        v = twin_exti_read(m, woff);
        break;
    case P_RCC:
        v = twin_rcc_read(m, woff);
        break;
    case P_FLASH:
        v = twin_flash_read(m, woff);
        break;
    default:
        break;
    }
    if (size < 4) {
        unsigned sh = 8u * (off & 3u);
        v = (v >> sh) & (size == 1 ? 0xFFu : 0xFFFFu);
    }
    return v;
}

void twin_mcu_write(twin_mcu *m, uint32_t addr, unsigned size, uint32_t v)
{
    if (addr >= TWIN_PPB_BASE) {
        twin_core_write(m, addr, size, v);
        return;
    }
    periph_slot s = map_of(addr);
    if (s.kind == P_NONE) {
        twin_mcu_stop(m, addr, "write of 0x%08X to 0x%08X: no model of this peripheral", v, addr);
        return;
    }
    if (size != 4 && !sub_word_ok(s.kind)) {
        twin_mcu_stop(m, addr, "%u-byte write of %s at 0x%08X: only word accesses are modelled", size,
                      periph_name(s.kind), addr);
        return;
    }
    if (!twin_mcu_clock_on(m, addr)) {
        m->clock_off_accesses++;
        twin_mcu_log(m, "write of 0x%08X to %s 0x%08X with its clock off: ignored", v, periph_name(s.kind), addr);
        return;
    }
    uint32_t off = addr & 0x3FFu, woff = off & ~3u;
    switch (s.kind) {
    case P_TIM2:
        twin_tim_write(m, &m->tim2, woff, v);
        break;
    case P_IWDG:
        twin_iwdg_write(m, woff, v);
        break;
    case P_CAN1:
        twin_can_write(m, woff, v);
        break;
    case P_PWR:
        twin_pwr_write(m, woff, v);
        break;
    case P_TIM1:
        twin_tim_write(m, &m->tim1, woff, v);
        break;
    case P_TIM8:
        twin_tim_write(m, &m->tim8, woff, v);
        break;
    case P_ADC:
        twin_adc_write(m, woff, v);
        break;
    case P_GPIO:
        twin_gpio_write(m, s.arg, off, v, size);
        twin_exti_sample(m); /* an output or a mode changed a pin */
        break;
    case P_SYSCFG:
        twin_syscfg_write(m, woff, v);
        break;
    case P_EXTI:
        twin_exti_write(m, woff, v);
        break;
    case P_RCC:
        twin_rcc_write(m, woff, v);
        break;
    case P_FLASH:
        twin_flash_write(m, woff, v);
        break;
    default:
        break;
    }
    m->deadline = 0; /* a write may have started something: re-evaluate */
}
