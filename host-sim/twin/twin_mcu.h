/* twin_mcu.h - the STM32F405 of the register-level twin: its memories and
 * the models of every peripheral the board image touches, written from
 * RM0090 (Rev 21), the STM32F405 datasheet (DS8626) and, for the core's
 * own peripherals, the ARMv7-M Architecture Reference Manual and the
 * Cortex-M4 Technical Reference Manual. No register layout is taken from
 * the firmware's headers: the twin checks them, so it must not share them.
 *
 * Time is virtual: twin_time counts units of 1/1008 MHz (TWIN_TU_HZ), in
 * which every clock of the chip as the feeder sets it has an integer
 * period: 168 MHz HCLK 6, 84 MHz 12, 42 MHz 24, 21 MHz ADCCLK 48, the
 * 16 MHz HSI 63, 1 MHz 1008 (2^64 units: 580 years).
 *
 * The CPU is not here (twin.c runs it under Unicorn): the chip is driven
 * by bus accesses (twin_mcu_read/twin_mcu_write: what a load or store of
 * the CPU does), by time (twin_mcu_advance: what happens between
 * accesses) and by its pins (twin_board_ops: the board around it). So
 * each model is tested on its own (tests/twin/test_twin_models.c) by the
 * reference manual's sequences, as a CPU would run them.
 *
 * Anything the image does that no model knows (a register no model has, a
 * mode no model implements, a rule of the manual broken) stops the run
 * with the address and a reason (twin_mcu_stop): nothing unmodelled passes
 * silently. */
#ifndef TWIN_MCU_H
#define TWIN_MCU_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

typedef uint64_t twin_time;
#define TWIN_TU_HZ     1008000000ull
#define TWIN_TU_PER_US 1008ull
#define TWIN_TU_PER_MS 1008000ull
#define TWIN_NEVER     UINT64_MAX

/* ---- the memory map ---- */
#define TWIN_FLASH_BASE    0x08000000u
#define TWIN_FLASH_SIZE    0x100000u
#define TWIN_OTP_PAGE      0x1FFF7800u /* OTP 512 B, lock bytes 16 B, unique id, flash size */
#define TWIN_OTP_PAGE_SIZE 1024u
#define TWIN_OTP_BYTES     512u
#define TWIN_OTP_LOCK      0x1FFF7A00u
#define TWIN_SRAM_BASE     0x20000000u
#define TWIN_SRAM_SIZE     0x20000u /* SRAM1 112 KiB + SRAM2 16 KiB, contiguous */
#define TWIN_CCM_BASE      0x10000000u
#define TWIN_CCM_SIZE      0x10000u
#define TWIN_PERIPH_BASE   0x40000000u
#define TWIN_PERIPH_SIZE   0x00080000u /* APB1, APB2, AHB1 (AHB2 is not modelled) */
#define TWIN_PPB_BASE      0xE0000000u
#define TWIN_PPB_SIZE      0x00100000u

enum { TWIN_FLASH_SECTORS = 12 };

/* ---- interrupts (RM0090 Table 61) and exceptions (ARMv7-M B1.5.2) ---- */
enum {
    TWIN_IRQ_FLASH = 4,
    TWIN_IRQ_RCC = 5,
    TWIN_IRQ_ADC = 18,
    TWIN_IRQ_CAN1_TX = 19,
    TWIN_IRQ_CAN1_RX0 = 20,
    TWIN_IRQ_CAN1_RX1 = 21,
    TWIN_IRQ_CAN1_SCE = 22,
    TWIN_IRQ_TIM1_BRK = 24,
    TWIN_IRQ_TIM1_UP = 25,
    TWIN_IRQ_TIM1_TRG = 26,
    TWIN_IRQ_TIM1_CC = 27,
    TWIN_IRQ_TIM2 = 28,
    TWIN_IRQ_TIM8_BRK = 43,
    TWIN_IRQ_TIM8_UP = 44,
    TWIN_IRQ_TIM8_TRG = 45,
    TWIN_IRQ_TIM8_CC = 46,
    TWIN_IRQS = 82,
    TWIN_EXC_NMI = 2,
    TWIN_EXC_HARDFAULT = 3,
    TWIN_EXC_MEMMANAGE = 4,
    TWIN_EXC_BUSFAULT = 5,
    TWIN_EXC_USAGEFAULT = 6,
    TWIN_EXC_SVCALL = 11,
    TWIN_EXC_DEBUGMON = 12,
    TWIN_EXC_PENDSV = 14,
    TWIN_EXC_SYSTICK = 15,
    TWIN_EXC_IRQ0 = 16,
    TWIN_EXCEPTIONS = 16 + TWIN_IRQS,
};

/* Reset causes (what RCC_CSR records). */
typedef enum {
    TWIN_RESET_POWER_ON = 0, /* PORRSTF, BORRSTF, PINRSTF */
    TWIN_RESET_PIN,          /* the NRST pin: PINRSTF */
    TWIN_RESET_SOFTWARE,     /* AIRCR.SYSRESETREQ: SFTRSTF (and PINRSTF: RM0090 7.1.2) */
    TWIN_RESET_IWDG,         /* IWDGRSTF (and PINRSTF) */
} twin_reset_kind;

/* ---- clocks (RM0090 7.2) ---- */
typedef struct {
    uint32_t sysclk, hclk, pclk1, pclk2, tim_apb1, tim_apb2, lsi;
    twin_time tu_hclk, tu_pclk1, tu_pclk2, tu_tim_apb1, tu_tim_apb2, tu_lsi;
} twin_clocks;

/* ---- fault injection: what only a twin can give ---- */
typedef struct {
    bool hse_dead;                /* the crystal never starts: HSERDY never sets */
    bool pll_dead;                /* the PLL never locks: PLLRDY never sets */
    uint32_t erase_error_sectors; /* bit n: erasing sector n is refused (WRPERR, nothing erased) */
    uint32_t program_error_addr;  /* != 0: programming this word ends in OPERR (unchanged) */
    bool adc_trigger_stuck;       /* TIM1 TRGO no longer reaches the ADC: no conversion, no JEOC */
    bool iwdg_starved;            /* the reload key no longer reaches the IWDG (0xAAAA ignored) */
    bool can_tx_errors;           /* every frame the node sends is destroyed (bit error): TEC +8 each */
} twin_faults;

/* ---- RCC and PWR (RM0090 7.3, 5.4) ---- */
typedef struct {
    uint32_t cr, pllcfgr, cfgr, cir;
    uint32_t ahb1rstr, ahb2rstr, ahb3rstr, apb1rstr, apb2rstr;
    uint32_t ahb1enr, ahb2enr, ahb3enr, apb1enr, apb2enr;
    uint32_t ahb1lpenr, ahb2lpenr, ahb3lpenr, apb1lpenr, apb2lpenr;
    uint32_t bdcr, csr, sscgr, plli2scfgr;
    twin_time hse_ready_at, pll_ready_at, lsi_ready_at; /* TWIN_NEVER: not coming */
    uint32_t pwr_cr, pwr_csr;
    unsigned pllcfgr_writes_while_on; /* RM0090 7.3.2: PLLCFGR only with the PLL off */
} twin_rcc;

/* ---- FLASH interface and memory (RM0090 section 3) ---- */
typedef struct {
    uint32_t acr, sr, cr, optcr;
    int key_state;        /* 0 locked, 1 KEY1 seen, 2 unlocked */
    bool locked_for_good; /* a wrong key sequence: locked until reset */
    int optkey_state;
    twin_time busy_until; /* BSY */
    int op;               /* 0 none, 1 sector erase, 2 mass erase, 3 program */
    unsigned op_sector;
    uint32_t op_addr, op_size;
    uint8_t op_data[4];
    bool op_fails; /* injected: the operation ends in OPERR */
    /* statistics */
    unsigned erases[TWIN_FLASH_SECTORS];
    unsigned words_programmed;
    twin_time erase_time_total;
    twin_time last_erase_start, last_erase_end;
    unsigned last_erase_sector;
    bool datasheet_max;          /* erase/program at the datasheet's maximum times, not typical */
    uint32_t dirty_lo, dirty_hi; /* flash offsets changed since the engine last dropped its code cache */
} twin_flashif;

/* ---- IWDG (RM0090 section 21) ---- */
typedef struct {
    bool running, access;
    uint32_t pr, rlr;         /* the registers as written */
    uint32_t pr_eff, rlr_eff; /* what the LSI domain has taken */
    twin_time pvu_until, rvu_until;
    twin_time reload_at;   /* the last reload */
    uint32_t reload_value; /* the counter then */
    twin_time expires_at;
    /* history, for the tests: (time, timeout) of every reload with new values */
    unsigned reconfigs;
    twin_time last_reconfig_at;
    uint32_t max_timeout_us, cur_timeout_us;
    unsigned kicks;
} twin_iwdg;

/* ---- GPIO (RM0090 section 8) ---- */
typedef struct {
    uint32_t moder, otyper, ospeedr, pupdr, odr, lckr, afr[2];
    bool locked;
    int lock_seq;
} twin_gpio;

/* ---- EXTI lines 0-15 and SYSCFG's port selection (RM0090 12.3, 9.2) ---- */
typedef struct {
    uint32_t imr, emr, rtsr, ftsr, swier, pr;
    uint32_t last;  /* the watched lines' levels at the last sample */
    unsigned edges; /* edges that set a pending bit (statistics) */
} twin_exti;

typedef struct {
    uint32_t memrmp, pmc, exticr[4], cmpcr;
} twin_syscfg;

/* ---- timers (RM0090 17 and 18): TIM1/TIM8 (advanced), TIM2 (general, 32-bit) ---- */
typedef struct {
    int index; /* 1, 2, 8 */
    bool advanced;
    uint32_t width_mask; /* 0xFFFF or 0xFFFFFFFF */
    uint32_t cr1, cr2, smcr, dier, sr, ccmr[2], ccer, psc, arr, rcr, ccr[4], bdtr, or_;
    /* shadows (preload registers' active copies) */
    uint32_t psc_sh, arr_sh, rcr_sh, ccr_sh[4];
    uint32_t rep;             /* the repetition counter */
    bool rcr_written_stopped; /* RCR written while the counter was stopped (RM0090 17.3.3 note) */
    bool bdtr_written;        /* LOCK is write-once */
    /* the counter: at time base_t it was at position base_pos (counts of
     * its cycle: up 0..ARR, centre 0..2*ARR-1 with CNT = ARR - |ARR - pos|) */
    bool running;
    twin_time base_t;
    uint64_t base_pos;
    twin_time next_event; /* the next over/underflow */
    bool next_is_overflow;
    /* outputs over the current PWM period (for the board) */
    twin_time period_start, moe_on_since;
    twin_time moe_on_tu; /* time MOE was set this period */
    bool break_active;   /* the BKIN input as the timer sees it */
    unsigned updates;    /* update events */
    unsigned breaks;     /* break events */
} twin_tim;

/* ---- ADC1 (RM0090 section 13) ---- */
typedef struct {
    uint32_t sr, cr1, cr2, smpr1, smpr2, jofr[4], htr, ltr, sqr1, sqr2, sqr3, jsqr, jdr[4], dr;
    uint32_t ccr;
    twin_time adon_at;
    bool converting;
    twin_time conv_done_at; /* JEOC of the running sequence */
    uint16_t conv_result[4];
    unsigned conv_count;
    unsigned sequences, triggers_ignored, early_conversions;
} twin_adc;

/* ---- bxCAN1 and the bus (RM0090 section 32) ---- */
typedef struct {
    uint32_t tir, tdtr, tdlr, tdhr;
    uint64_t order; /* request order (TXFP) */
} twin_can_txmb;
typedef struct {
    uint32_t rir, rdtr, rdlr, rdhr;
} twin_can_rxmb;
typedef struct {
    uint32_t id; /* 11 or 29 bits */
    bool ext, rtr;
    uint8_t len;
    uint8_t data[8];
} twin_can_frame;

enum { TWIN_CAN_HOST_QUEUE = 256, TWIN_CAN_RX_LOG = 4096 };

typedef struct {
    uint32_t mcr, msr, tsr, rfr[2], ier, esr, btr;
    uint32_t fmr, fm1r, fs1r, ffa1r, fa1r, fr[28][2];
    twin_can_txmb tx[3];
    twin_can_rxmb fifo[2][3];
    unsigned fmp[2];
    uint64_t tx_order;
    int mode;                 /* 0 sleep, 1 init, 2 normal */
    twin_time mode_change_at; /* the pending acknowledgement of a requested mode (TWIN_NEVER none) */
    int mode_target;
    unsigned tec, rec;
    bool bus_off;
    twin_time recover_at; /* bus-off recovery done (TWIN_NEVER none) */
    bool recovery_armed;  /* ABOM = 0: INRQ set and cleared since bus-off */
    /* the bus */
    uint32_t bus_bitrate; /* the other nodes' bit rate */
    twin_time bus_busy_until;
    int on_bus;     /* 0 idle, 1 the node's frame, 2 the host's frame */
    int tx_mailbox; /* the node's mailbox on the bus */
    bool tx_will_fail;
    uint8_t tx_fail_lec; /* the error the failing attempt ends with */
    twin_can_frame host_q[TWIN_CAN_HOST_QUEUE];
    unsigned host_head, host_count;
    twin_can_frame on_wire;
    bool host_acks; /* another node on the bus acknowledges (the host listens) */
    /* what the node sent, for the in-process host */
    twin_can_frame node_log[TWIN_CAN_RX_LOG];
    twin_time node_log_t[TWIN_CAN_RX_LOG];
    unsigned node_log_head, node_log_count;
    /* statistics */
    unsigned frames_tx, frames_rx, tx_errors, rx_errors, bus_off_events, recoveries, fifo_overruns;
    unsigned rate_mismatch; /* frames lost to a bit-rate mismatch */
    uint32_t node_bitrate;  /* from BTR and PCLK1, 0 if none */
} twin_can;

/* ---- the board around the chip ---- */
struct twin_mcu;
typedef struct {
    /* The level an external circuit drives onto a pin: 0, 1, or -1 (none:
     * the pin's pull decides, else it reads 0). */
    int (*pin_drive)(void *ctx, unsigned port, unsigned pin);
    /* The count an analog input converts to at time t (0..4095, the
     * front end's VREF): ADC123_IN<channel> on its pin. -1: nothing there. */
    int (*analog)(void *ctx, unsigned channel, twin_time t);
    /* TIM1's update event at time t (the start of a PWM period): the board
     * takes the period that ended (the plant advances on it) and sets its
     * inputs for the one that starts. */
    void (*pwm_period)(void *ctx, struct twin_mcu *m, twin_time t);
    /* A frame the CAN node put on the bus (acknowledged) at time t. */
    void (*can_tx)(void *ctx, const twin_can_frame *f, twin_time t);
} twin_board_ops;

/* ---- the core's peripherals (ARMv7-M B3): NVIC, SCB, SysTick, MPU, DWT, DBGMCU ---- */
typedef struct {
    bool enabled[TWIN_EXCEPTIONS];
    bool pending[TWIN_EXCEPTIONS];
    bool active[TWIN_EXCEPTIONS];
    bool level[TWIN_IRQS];         /* the interrupt lines as the peripherals drive them */
    uint8_t prio[TWIN_EXCEPTIONS]; /* as written (top 4 bits kept) */
    int active_stack[TWIN_EXCEPTIONS];
    int nactive;
    uint32_t vtor, aircr_prigroup, scr, ccr, shcsr, cfsr, hfsr, dfsr, mmfar, bfar, cpacr;
    uint32_t fpccr, fpcar, fpdscr, actlr;
    uint32_t syst_csr, syst_rvr;
    twin_time syst_base_t; /* SysTick: counting from syst_base_val at syst_base_t */
    uint32_t syst_base_val;
    twin_time syst_next;
    uint32_t mpu_ctrl, mpu_rnr, mpu_rbar[8], mpu_rasr[8];
    uint32_t dwt_ctrl, demcr;
    uint64_t cyccnt_base; /* CYCCNT = cyccnt_base + cycles since cyccnt_from */
    uint64_t cyccnt_from;
    bool cyccnt_on;
    uint32_t dbg_cr, dbg_apb1_fz, dbg_apb2_fz;
    bool reset_requested;
} twin_core;

/* ---- the chip ---- */
typedef struct twin_mcu {
    twin_time now;
    uint64_t cycles; /* core clock cycles since power-on */
    twin_clocks clk;
    uint8_t *flash; /* TWIN_FLASH_SIZE */
    uint8_t *otp;   /* TWIN_OTP_PAGE_SIZE */
    uint8_t *sram;
    uint8_t *ccm;
    twin_rcc rcc;
    twin_flashif fl;
    twin_iwdg iwdg;
    twin_gpio gpio[9];
    twin_exti exti;
    twin_syscfg syscfg;
    twin_tim tim1, tim8, tim2;
    twin_adc adc;
    twin_can can;
    twin_core core;
    twin_faults faults;
    const twin_board_ops *board;
    void *board_ctx;
    /* the run's end: an unmodelled access or a broken rule */
    bool stopped;
    uint32_t stop_addr;
    char stop_msg[320];
    /* a reset the chip asked for (IWDG, SYSRESETREQ), done by the engine */
    bool reset_pending;
    twin_reset_kind reset_kind;
    unsigned resets[4];
    /* events */
    twin_time deadline; /* the earliest model event */
    bool irq_dirty;     /* pending interrupts may have changed */
    /* diagnostics */
    FILE *log;
    unsigned clock_off_accesses; /* accesses to a peripheral with its clock off (ignored, as the silicon does) */
    uint32_t pc_hint;            /* the engine's current block, for messages */
    uint32_t lsi_hz;             /* the LSI's frequency (32 kHz nominal; 17..47 kHz on a real part) */
    uint32_t flash_ws_required;  /* RM0090 Table 10 for the present HCLK */
} twin_mcu;

/* ---- the chip's API (twin_mcu.c) ---- */
int twin_mcu_init(twin_mcu *m, const twin_board_ops *board, void *board_ctx);
void twin_mcu_free(twin_mcu *m);
/* Every peripheral to its reset state; the reset flags per kind; SRAM
 * noise at power-on. The CPU's part is the engine's. */
void twin_mcu_reset(twin_mcu *m, twin_reset_kind kind);
/* A bus access by the CPU (size 1, 2, 4) to the peripheral or PPB space. */
uint32_t twin_mcu_read(twin_mcu *m, uint32_t addr, unsigned size);
void twin_mcu_write(twin_mcu *m, uint32_t addr, unsigned size, uint32_t value);
/* A store by the CPU into flash or the OTP area: what the flash interface
 * makes of it. *out gets the bytes the cells hold afterwards. */
void twin_mcu_flash_store(twin_mcu *m, uint32_t addr, unsigned size, uint32_t value, uint8_t out[4]);
/* Time moves to t: every model event up to t happens (in order). */
void twin_mcu_advance(twin_mcu *m, twin_time t);
/* The run stops with a message (first one wins). */
void twin_mcu_stop(twin_mcu *m, uint32_t addr, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
void twin_mcu_log(twin_mcu *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* An interrupt line changed (peripheral models). */
void twin_mcu_irq(twin_mcu *m, unsigned irq, bool level);
/* The clocks changed (RCC): re-derive and tell the models. */
void twin_mcu_clocks_changed(twin_mcu *m);
void twin_mcu_schedule(twin_mcu *m, twin_time t);
/* The level the chip sees on a pin (the GPIO input path), and what the
 * chip drives on it (-1: nothing; then the board decides). */
int twin_mcu_pin_level(twin_mcu *m, unsigned port, unsigned pin);
int twin_mcu_pin_output(twin_mcu *m, unsigned port, unsigned pin);
/* The alternate function a pin is in (-1: not in AF mode). */
int twin_mcu_pin_af(const twin_mcu *m, unsigned port, unsigned pin);
/* The level a pin's alternate function af drives (-1: none, an input). */
int twin_af_output(twin_mcu *m, unsigned port, unsigned pin, unsigned af);
/* Peripheral clocks: is the bus clock of this peripheral on? */
bool twin_mcu_clock_on(const twin_mcu *m, uint32_t addr);
/* The flash wait states the present HCLK needs (RM0090 Table 10, 2.7..3.6 V). */
uint32_t twin_flash_ws_needed(uint32_t hclk);

/* ---- per model (twin_<model>.c) ---- */
void twin_rcc_reset(twin_mcu *m, twin_reset_kind kind);
uint32_t twin_rcc_read(twin_mcu *m, uint32_t off);
void twin_rcc_write(twin_mcu *m, uint32_t off, uint32_t v);
uint32_t twin_pwr_read(twin_mcu *m, uint32_t off);
void twin_pwr_write(twin_mcu *m, uint32_t off, uint32_t v);
void twin_rcc_advance(twin_mcu *m);
twin_time twin_rcc_next(const twin_mcu *m);
void twin_rcc_derive(const twin_rcc *r, uint32_t lsi_hz, twin_clocks *c);
void twin_rcc_lsi_force(twin_mcu *m);
/* The LSI's frequency (17..47 kHz on a real part; 32 kHz nominal). */
void twin_rcc_set_lsi(twin_mcu *m, uint32_t hz);
/* The crystal stops now (the clock security system's case, RM0090 7.2.7). */
void twin_rcc_hse_fail(twin_mcu *m);

void twin_flash_reset(twin_mcu *m);
uint32_t twin_flash_read(twin_mcu *m, uint32_t off);
void twin_flash_write(twin_mcu *m, uint32_t off, uint32_t v);
void twin_flash_advance(twin_mcu *m);
twin_time twin_flash_next(const twin_mcu *m);
/* Sector of a flash offset, its start and size (RM0090 Table 5); -1 past the end. */
int twin_flash_sector_of(uint32_t off, uint32_t *start, uint32_t *size);
/* The erase time of a sector and the program time of one access (datasheet). */
twin_time twin_flash_erase_tu(const twin_mcu *m, unsigned sector);
/* Programs bytes as a debugger would (OpenOCD's flash write, after its erase). */
void twin_flash_load(twin_mcu *m, uint32_t addr, const uint8_t *data, uint32_t len);
void twin_flash_erase_now(twin_mcu *m, unsigned sector);

void twin_iwdg_reset(twin_mcu *m);
uint32_t twin_iwdg_read(twin_mcu *m, uint32_t off);
void twin_iwdg_write(twin_mcu *m, uint32_t off, uint32_t v);
void twin_iwdg_advance(twin_mcu *m);
twin_time twin_iwdg_next(const twin_mcu *m);
uint32_t twin_iwdg_timeout_us(const twin_mcu *m);

void twin_gpio_reset(twin_mcu *m);
uint32_t twin_gpio_read(twin_mcu *m, unsigned port, uint32_t off);
void twin_gpio_write(twin_mcu *m, unsigned port, uint32_t off, uint32_t v, unsigned size);

void twin_exti_reset(twin_mcu *m);
uint32_t twin_exti_read(twin_mcu *m, uint32_t off);
void twin_exti_write(twin_mcu *m, uint32_t off, uint32_t v);
uint32_t twin_syscfg_read(twin_mcu *m, uint32_t off);
void twin_syscfg_write(twin_mcu *m, uint32_t off, uint32_t v);
/* The pins may have changed (a GPIO write; the board changed what it
 * drives): the EXTI lines' edges. */
void twin_exti_sample(twin_mcu *m);

void twin_tim_reset(twin_mcu *m, twin_tim *t, int index);
uint32_t twin_tim_read(twin_mcu *m, twin_tim *t, uint32_t off);
void twin_tim_write(twin_mcu *m, twin_tim *t, uint32_t off, uint32_t v);
void twin_tim_advance(twin_mcu *m, twin_tim *t);
twin_time twin_tim_next(const twin_tim *t);
uint32_t twin_tim_cnt(const twin_mcu *m, const twin_tim *t);
/* The level of output channel ch (0-based; neg: CHxN) now: 0, 1, or -1
 * (disabled: not driven). */
int twin_tim_output(const twin_mcu *m, const twin_tim *t, unsigned ch, bool neg);
/* The break input changed (the board's fault net through the pin). */
void twin_tim_break_input(twin_mcu *m, twin_tim *t, bool active);
/* The clock security system's break (with BKE). */
void twin_tim_clock_failure(twin_mcu *m, twin_tim *t);
void twin_tim_clocks_changed(twin_mcu *m, twin_tim *t);
/* The board's view of a channel over the period that ended: the fraction
 * (0..1) of it the leg's high side (OCx) and low side (OCxN) were on at
 * the pins, from the compare value, the output enables, MOE and the dead
 * time; false if the channel's outputs are not driven (idle: all off). */
typedef struct {
    double high_frac, low_frac;
    bool driven;        /* both outputs under the timer's control this period */
    bool shoot_through; /* high and low side on at once (a broken configuration) */
    uint32_t ccr, arr;
    double dead_ns;
} twin_leg;
void twin_tim_leg(const twin_mcu *m, const twin_tim *t, unsigned ch, twin_leg *out);

void twin_adc_reset(twin_mcu *m);
uint32_t twin_adc_read(twin_mcu *m, uint32_t off);
void twin_adc_write(twin_mcu *m, uint32_t off, uint32_t v);
void twin_adc_advance(twin_mcu *m);
twin_time twin_adc_next(const twin_mcu *m);
/* TIM1's TRGO rose (JEXTSEL 0001). */
void twin_adc_trigger(twin_mcu *m, unsigned jextsel);

void twin_can_reset(twin_mcu *m);
uint32_t twin_can_read(twin_mcu *m, uint32_t off);
void twin_can_write(twin_mcu *m, uint32_t off, uint32_t v);
void twin_can_advance(twin_mcu *m);
twin_time twin_can_next(const twin_mcu *m);
/* The host's side of the bus: a frame to send (false: its queue is full). */
bool twin_can_host_send(twin_mcu *m, const twin_can_frame *f);
/* The oldest frame the node sent since the last call (false: none). */
bool twin_can_host_recv(twin_mcu *m, twin_can_frame *f, twin_time *t);
/* The node's bit rate from BTR and PCLK1 (0: none). */
uint32_t twin_can_node_bitrate(const twin_mcu *m);
/* Bit times of a frame on the wire, stuffing included (can_bits.h). */
unsigned twin_can_frame_bits(const twin_can_frame *f);

void twin_core_reset(twin_mcu *m);
uint32_t twin_core_read(twin_mcu *m, uint32_t addr, unsigned size);
void twin_core_write(twin_mcu *m, uint32_t addr, unsigned size, uint32_t v);
void twin_core_advance(twin_mcu *m);
twin_time twin_core_next(const twin_mcu *m);
/* The exception priority (group priority, -3..255) ARMv7-M B1.5.4 uses. */
int twin_core_exc_prio(const twin_mcu *m, int exc);
/* The highest-priority pending, enabled exception and its group priority
 * (-1, 256 if none). */
int twin_core_best_pending(const twin_mcu *m, int *prio);
/* The execution priority from the active exceptions and the masks. */
int twin_core_exec_prio(const twin_mcu *m, uint32_t primask, uint32_t basepri, uint32_t faultmask);
void twin_core_activate(twin_mcu *m, int exc);
/* Ends the active exception exc; false if it was not the active one
 * (an illegal return). */
bool twin_core_deactivate(twin_mcu *m, int exc);
void twin_core_pend(twin_mcu *m, int exc);
uint32_t twin_core_cyccnt(const twin_mcu *m);

#endif
