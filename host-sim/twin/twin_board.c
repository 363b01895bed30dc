/* twin_board.c - the stm32f405-feeder board around the twin's chip (see
 * twin_board.h). The wiring is the README's pin-out table; the analog
 * scales and limits are the board's own header's (board_analog.h). */
#include "host-sim/twin/twin_board.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "boards/stm32f405-feeder/board_analog.h"
#include "boards/stm32f405-feeder/board_config.h"
#include "hal/hal_io.h"
#include "model/params.h"
#include "host-sim/can/can_port.h"

enum { PA = 0, PB = 1, PC = 2 };

struct twin_board {
    twin *t;
    twin_board_options o;
    feeder_params params;
    plant pl;
    bool plant_ok;
    double h; /* the plant's period, s */
    bool first_period_seen;
    /* the front end's values for the period that runs */
    uint16_t motion, vbus, current;
    double current_A;
    double extra_A;
    bool break_injected;
    bool fault_net_low;
    uint32_t inputs; /* the machine's inputs' terminals, bit n: hal_io.h input n */
    /* CAN */
    can_port *port;
    /* records */
    twin_period log[TWIN_PERIOD_LOG];
    uint64_t periods, read;
    double max_beam_diff;
    double dead_ns;
};

void twin_board_default_options(twin_board_options *o)
{
    memset(o, 0, sizeof *o);
    o->plant_params = "model/params/chao2007.ini";
    plant_default_options(&o->plant);
    o->bus_bitrate = 500000;
}

/* ---- the pins ---- */

/* The machine's inputs' pins (board_config.h), in hal_io.h's order. */
static const struct {
    unsigned port, pin;
} IN_PINS[HAL_IO_INPUTS] = {
    {FEEDER_IN_GATE1_PORT, FEEDER_IN_GATE1_PIN},     {FEEDER_IN_GATE2_PORT, FEEDER_IN_GATE2_PIN},
    {FEEDER_IN_ENABLE_PORT, FEEDER_IN_ENABLE_PIN},   {FEEDER_IN_RECIPE0_PORT, FEEDER_IN_RECIPE0_PIN},
    {FEEDER_IN_RECIPE1_PORT, FEEDER_IN_RECIPE1_PIN},
};

static int pin_drive(void *ctx, unsigned port, unsigned pin)
{
    twin_board *b = ctx;
    for (unsigned i = 0; i < HAL_IO_INPUTS; i++) {
        if (IN_PINS[i].port == port && IN_PINS[i].pin == pin) {
            return (int)((b->inputs >> i) & 1u); /* the input stage's output: high while energized */
        }
    }
    if (port == FEEDER_OUT_PORT && (pin == FEEDER_OUT_READY_PIN || pin == FEEDER_OUT_HOPPER_PIN)) {
        return -1; /* the switches' inputs: the pin's own output, else their pull-downs (below) */
    }
    if ((port == PB && pin == 12) || (port == PA && pin == 6)) {
        return b->fault_net_low ? 0 : 1; /* nFAULT: 4.7 kohm to 3.3 V, open-drain pull-downs */
    }
    if (port == PB && pin == 8) {
        return 1; /* the transceiver's RXD: recessive between frames */
    }
    /* the gate drivers' inputs: 10 kohm pull-downs */
    if ((port == PA && (pin == 8 || pin == 9 || pin == 7)) || (port == PB && (pin == 13 || pin == 14 || pin == 0)) ||
        (port == PC && (pin == 6 || pin == 7))) {
        return 0;
    }
    return -1;
}

static int analog(void *ctx, unsigned channel, twin_time t)
{
    (void)t;
    twin_board *b = ctx;
    /* ADC123_IN10..12 are PC0..PC2 (datasheet Table 7): the accelerometer,
     * the bus divider, the current amplifier (README, "ADC front end") */
    switch (channel) {
    case 10:
        return b->motion;
    case 11:
        return b->vbus;
    case 12:
        return b->current;
    default:
        return -1;
    }
}

/* A gate driver input: the fraction of the period it was high, and
 * whether the timer's channel drove it. */
typedef struct {
    double on;
    bool from_timer;
    bool static_level;
} gate_in;

static gate_in gate(twin_mcu *m, unsigned port, unsigned pin, unsigned af, const twin_leg *leg, bool low_side)
{
    gate_in g = {0, false, false};
    int a = twin_mcu_pin_af(m, port, pin);
    unsigned mode = (m->gpio[port].moder >> (2 * pin)) & 3u;
    if (a == (int)af) {
        g.from_timer = true;
        g.on = low_side ? leg->low_frac : leg->high_frac;
    } else if (mode == 1u) {
        g.static_level = ((m->gpio[port].odr >> pin) & 1u) != 0;
        g.on = g.static_level ? 1.0 : 0.0;
    } else if (a >= 0) {
        twin_mcu_stop(m, 0x40020000u + 0x400u * port,
                      "gate driver input P%c%u in alternate function %d: not "
                      "the bridge timer's",
                      'A' + port, pin, a);
    }
    return g;
}

/* A leg's mean voltage over the period as a fraction of the bus (its
 * high side's on-time), or -1 if neither switch was on (floating). */
static double leg_mean(twin_mcu *m, const twin_tim *tim, unsigned ch, unsigned hp, unsigned hpin, unsigned lp,
                       unsigned lpin, unsigned af, twin_board *b, const char *name)
{
    twin_leg leg;
    twin_tim_leg(m, tim, ch, &leg);
    b->dead_ns = leg.dead_ns;
    gate_in hi = gate(m, hp, hpin, af, &leg, false), lo = gate(m, lp, lpin, af, &leg, true);
    bool both_timer = hi.from_timer && lo.from_timer;
    if ((both_timer && leg.shoot_through && (hi.on > 0 || lo.on > 0)) ||
        (!both_timer && hi.on > 0 && lo.on > 0 && (hi.static_level || lo.static_level))) {
        twin_mcu_stop(m, 0x40010000u, "shoot-through on %s: its high and low side driven on together", name);
        return -1;
    }
    if (hi.on <= 0 && lo.on <= 0) {
        return -1;
    }
    return hi.on;
}

static void pwm_period(void *ctx, twin_mcu *m, twin_time t)
{
    twin_board *b = ctx;
    twin_tim *t1 = &m->tim1, *t8 = &m->tim8;
    if (!b->plant_ok) {
        /* the plant steps at the PWM period the firmware set */
        double hz = (double)m->clk.tim_apb2 / (2.0 * (double)(t1->arr ? t1->arr : 1));
        if (((t1->cr1 >> 5) & 3u) == 0) {
            hz = (double)m->clk.tim_apb2 / ((double)t1->arr + 1.0);
        }
        hz /= (double)t1->psc + 1.0;
        if (plant_init(&b->pl, &b->params, hz, &b->o.plant) != 0) {
            twin_mcu_stop(m, 0x40010000u, "the plant has no solution at %.1f Hz", hz);
            return;
        }
        b->h = 1.0 / hz;
        b->plant_ok = true;
        b->motion = plant_adc_motion(&b->pl);
        b->vbus = plant_adc_vbus(&b->pl, FEEDER_VBUS_uV_PER_COUNT);
        b->current = FEEDER_CURRENT_ZERO_COUNT;
    }
    twin_period *p = &b->log[b->periods % TWIN_PERIOD_LOG];
    memset(p, 0, sizeof *p);
    p->t = t;
    p->arr = t1->arr_sh;
    double bus = plant_bus_V(&b->pl);
    double va0 = leg_mean(m, t1, 0, PA, 8, PB, 13, 1, b, "beam 0 leg A");
    double vb0 = leg_mean(m, t1, 1, PA, 9, PB, 14, 1, b, "beam 0 leg B");
    double va1 = leg_mean(m, t8, 0, PC, 6, PA, 7, 3, b, "beam 1 leg A");
    double vb1 = leg_mean(m, t8, 1, PC, 7, PB, 0, 3, b, "beam 1 leg B");
    p->ccr[0][0] = t1->ccr_sh[0];
    p->ccr[0][1] = t1->ccr_sh[1];
    p->ccr[1][0] = t8->ccr_sh[0];
    p->ccr[1][1] = t8->ccr_sh[1];
    p->driven[0] = va0 >= 0 && vb0 >= 0;
    p->driven[1] = va1 >= 0 && vb1 >= 0;
    p->v_beam[0] = p->driven[0] ? (va0 - vb0) * bus : 0;
    p->v_beam[1] = p->driven[1] ? (va1 - vb1) * bus : 0;
    double dt = (double)(t - t1->period_start);
    p->moe_frac[0] = dt > 0 ? (double)t1->moe_on_tu / dt : 0;
    p->moe_frac[1] = dt > 0 ? (double)t8->moe_on_tu / dt : 0;
    if (fabs(p->v_beam[0] - p->v_beam[1]) > b->max_beam_diff) {
        b->max_beam_diff = fabs(p->v_beam[0] - p->v_beam[1]);
    }
    /* the period that ended moves the feeder (host-sim: on beam 0's voltage) */
    if (b->first_period_seen) {
        plant_advance(&b->pl, p->v_beam[0]);
    }
    b->first_period_seen = true;
    /* the front end at the new period's start, host-sim's order */
    b->pl.extra_current_A = b->extra_A;
    b->motion = plant_adc_motion(&b->pl);
    b->vbus = plant_adc_vbus(&b->pl, FEEDER_VBUS_uV_PER_COUNT);
    b->current = plant_adc_current(&b->pl, FEEDER_CURRENT_uA_PER_COUNT, FEEDER_CURRENT_ZERO_COUNT);
    b->current_A = 2 * b->pl.opt.piezo_nF * 1e-9 * (b->pl.u - b->pl.u_prev) / b->pl.h + b->pl.extra_current_A;
    p->adc_motion = b->motion;
    p->adc_vbus = b->vbus;
    p->adc_current = b->current;
    p->current_A = b->current_A;
    b->periods++;
    /* the over-current comparator (and the emergency stop) on nFAULT */
    bool low = b->break_injected || fabs(b->current_A) * 1000.0 > FEEDER_BREAK_TRIP_mA;
    b->fault_net_low = low;
    int lv = low ? 0 : 1;
    if (twin_mcu_pin_af(m, PB, 12) == 1 || twin_mcu_pin_af(m, PA, 6) == 1) {
        twin_tim_break_input(m, t1, lv != 0);
    }
    if (twin_mcu_pin_af(m, PA, 6) == 3) {
        twin_tim_break_input(m, t8, lv != 0);
    }
}

static void can_tx(void *ctx, const twin_can_frame *f, twin_time t)
{
    (void)t;
    twin_board *b = ctx;
    if (!b->port) {
        return;
    }
    hal_can_frame h = {.id = f->id, .len = f->len, .flags = 0};
    if (f->ext) {
        h.flags |= HAL_CAN_FLAG_EXT;
    }
    if (f->rtr) {
        h.flags |= HAL_CAN_FLAG_RTR;
    }
    memcpy(h.data, f->data, 8);
    (void)can_port_send(b->port, &h); /* a host that does not read loses it, as on an adapter */
}

static const twin_board_ops ops = {
    .pin_drive = pin_drive,
    .analog = analog,
    .pwm_period = pwm_period,
    .can_tx = can_tx,
};

/* Every millisecond of virtual time: the SLCAN adapter's frames. */
static void service(void *ctx, twin *t)
{
    twin_board *b = ctx;
    if (!b->port) {
        return;
    }
    hal_can_frame f;
    int guard = 0;
    while (guard++ < 64 && can_port_recv(b->port, &f, 0) == 1) {
        twin_can_frame x = {.id = f.id,
                            .ext = (f.flags & HAL_CAN_FLAG_EXT) != 0,
                            .rtr = (f.flags & HAL_CAN_FLAG_RTR) != 0,
                            .len = f.len};
        memcpy(x.data, f.data, 8);
        (void)twin_can_host_send(twin_chip(t), &x);
    }
}

twin_board *twin_board_new(const twin_board_options *o, char *err, size_t errlen)
{
    twin_board *b = calloc(1, sizeof *b);
    if (!b) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    b->o = *o;
    if (feeder_params_load(o->plant_params, &b->params, err, errlen) != 0) {
        free(b);
        return NULL;
    }
    b->t = twin_new(&ops, b, err, errlen);
    if (!b->t) {
        free(b);
        return NULL;
    }
    twin_mcu *m = twin_chip(b->t);
    m->log = o->log;
    m->can.bus_bitrate = o->bus_bitrate ? o->bus_bitrate : 500000;
    b->motion = (uint16_t)o->plant.sensor_offset;
    b->vbus = 0;
    b->current = FEEDER_CURRENT_ZERO_COUNT;
    if (o->can_spec) {
        hal_can_filter all = {.match = 0, .mask = 0};
        b->port = can_port_open(o->can_spec, CAN_PORT_SERVER, m->can.bus_bitrate, &all, 1, err, errlen);
        if (!b->port) {
            twin_free(b->t);
            free(b);
            return NULL;
        }
    }
    twin_set_service(b->t, service, b, 250u * TWIN_TU_PER_US);
    return b;
}

void twin_board_free(twin_board *b)
{
    if (!b) {
        return;
    }
    can_port_close(b->port);
    twin_free(b->t);
    free(b);
}

twin *twin_board_twin(twin_board *b)
{
    return b->t;
}
plant *twin_board_plant(twin_board *b)
{
    return b->plant_ok ? &b->pl : NULL;
}
const char *twin_board_can_name(const twin_board *b)
{
    return b->port ? can_port_name(b->port) : "";
}
void twin_board_set_overcurrent(twin_board *b, double amps)
{
    b->extra_A = amps;
}
void twin_board_set_break(twin_board *b, bool low)
{
    b->break_injected = low;
}
void twin_board_set_input(twin_board *b, unsigned input, bool energized)
{
    if (input < HAL_IO_INPUTS) {
        b->inputs = (b->inputs & ~(1u << input)) | ((uint32_t)energized << input);
        twin_exti_sample(twin_chip(b->t)); /* the pin changed: its EXTI line sees it now */
    }
}
uint32_t twin_board_outputs(twin_board *b)
{
    twin_mcu *m = twin_chip(b->t);
    /* a switch is on while its input is high: the pin driving high (an
     * output at 1); a pin not driving leaves it to its pull-down (off) */
    int r = twin_mcu_pin_level(m, FEEDER_OUT_PORT, FEEDER_OUT_READY_PIN);
    int h = twin_mcu_pin_level(m, FEEDER_OUT_PORT, FEEDER_OUT_HOPPER_PIN);
    return (r > 0 ? 1u << HAL_IO_OUT_READY : 0u) | (h > 0 ? 1u << HAL_IO_OUT_HOPPER : 0u);
}
uint64_t twin_board_period_count(const twin_board *b)
{
    return b->periods;
}
double twin_board_max_beam_diff(const twin_board *b)
{
    return b->max_beam_diff;
}
double twin_board_dead_ns(const twin_board *b)
{
    return b->dead_ns;
}

void twin_board_periods_forget(twin_board *b)
{
    b->read = b->periods;
}

unsigned twin_board_periods(twin_board *b, twin_period *out, unsigned max)
{
    if (b->periods - b->read > TWIN_PERIOD_LOG) {
        b->read = b->periods - TWIN_PERIOD_LOG;
    }
    unsigned n = 0;
    while (b->read < b->periods && n < max) {
        out[n++] = b->log[b->read++ % TWIN_PERIOD_LOG];
    }
    return n;
}

/* ---- snapshots ---- */

struct twin_board_snapshot {
    const twin_board *owner;
    twin_snapshot *chip;
    twin_board board; /* by value: the plant's own pointers are into it */
};

twin_board_snapshot *twin_board_save(twin_board *b)
{
    twin_board_snapshot *s = malloc(sizeof *s);
    if (!s) {
        return NULL;
    }
    s->owner = b;
    s->chip = twin_snapshot_save(b->t);
    if (!s->chip) {
        free(s);
        return NULL;
    }
    memcpy(&s->board, b, sizeof *b);
    return s;
}

int twin_board_restore(twin_board *b, const twin_board_snapshot *s)
{
    if (!s || s->owner != b || twin_snapshot_restore(b->t, s->chip) != 0) {
        return -1;
    }
    twin *t = b->t;
    can_port *port = b->port;
    twin_board_options o = b->o;
    memcpy(b, &s->board, sizeof *b);
    b->t = t;
    b->port = port;
    b->o = o;
    return 0;
}

void twin_board_snapshot_free(twin_board_snapshot *s)
{
    if (s) {
        twin_snapshot_free(s->chip);
        free(s);
    }
}
