/* twin_board.h - the stm32f405-feeder board around the twin's chip, as
 * its README describes it (pin-out, bridges, front end, CAN), with
 * host-sim's plant (host-sim/plant/plant.h: the same feeder code host-sim runs)
 * on the bridges' outputs.
 *
 * Each TIM1 update event (the start of a PWM period) the board takes the
 * period that ended: the gate-driver inputs (PA8/PB13, PA9/PB14 for beam
 * 0 on TIM1; PC6/PA7, PC7/PB0 for beam 1 on TIM8) as the pins carry them
 * (the timer's outputs only where the pin is in that alternate function;
 * a GPIO output's level; else the drivers' pull-downs: off), each leg's
 * mean (its high side's on-time of the period: dead time not subtracted,
 * the body diodes carry the load then) times the bus; the piezo voltage
 * is leg A less leg B when both legs were driven (else 0, the piezo
 * floating: as host-sim). The plant advances one period on beam 0's
 * voltage (host-sim's rule; the beams' difference is recorded). Then the
 * front end: the accelerometer, the bus divider and the current amplifier
 * read the plant (plant_adc_*, with the board's scales from
 * board_analog.h) for the ADC channels on PC0, PC1, PC2 (ADC123_IN10,
 * 11, 12: the chip's, datasheet Table 7). The over-current comparator
 * (FEEDER_BREAK_TRIP_mA on the bridge supply current) and the injected
 * break pull the fault net nFAULT low: PB12 and PA6 read low and the
 * timers whose BKIN function those pins carry break.
 *
 * A gate driver with both inputs high (a shoot-through) stops the run.
 *
 * CAN: the transceiver on PB9 (TX) / PB8 (RX, recessive when idle); the
 * bus's other party is an SLCAN adapter served on TCP (can_port.h,
 * "slcan-tcp:HOST:PORT") and/or the caller in process
 * (twin_can_host_send/recv). The adapter acknowledges frames (it is a
 * node on the bus) whether or not a host reads them. */
#ifndef TWIN_BOARD_H
#define TWIN_BOARD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "host-sim/plant/plant.h"
#include "host-sim/twin/twin.h"

/* One PWM period as the registers and the pins had it. */
typedef struct {
    twin_time t; /* its start (the update event) */
    uint32_t arr;
    uint32_t ccr[2][2]; /* [beam][leg A, B]: the compare values in effect */
    bool driven[2];     /* both legs of the beam under the timer */
    double v_beam[2];   /* the piezo voltage, V */
    double moe_frac[2];
    uint16_t adc_motion, adc_vbus, adc_current; /* the front end's counts at its start */
    double current_A;                           /* the bridge supply current */
} twin_period;

enum { TWIN_PERIOD_LOG = 65536 };

typedef struct {
    const char *plant_params; /* default model/params/chao2007.ini */
    plant_options plant;
    const char *can_spec; /* NULL: in process only */
    uint32_t bus_bitrate; /* 500000 */
    FILE *log;            /* the chip's log (NULL: quiet) */
} twin_board_options;

typedef struct twin_board twin_board;

void twin_board_default_options(twin_board_options *o);
twin_board *twin_board_new(const twin_board_options *o, char *err, size_t errlen);
void twin_board_free(twin_board *b);
twin *twin_board_twin(twin_board *b);
/* The plant (NULL until the first PWM period). */
plant *twin_board_plant(twin_board *b);
const char *twin_board_can_name(const twin_board *b);

/* Fault injection on the board. */
void twin_board_set_overcurrent(twin_board *b, double amps);
void twin_board_set_break(twin_board *b, bool pulled_low);

/* The board's state with its twin's (twin_snapshot_save): the plant, the
 * front end, the fault net, the injected faults and the period log. The
 * SLCAN port (the host's connection) is not part of it. Restored into the
 * board it was taken from: 0, or -1. */
typedef struct twin_board_snapshot twin_board_snapshot;
twin_board_snapshot *twin_board_save(twin_board *b);
int twin_board_restore(twin_board *b, const twin_board_snapshot *s);
void twin_board_snapshot_free(twin_board_snapshot *s);

/* The machine's I/O (hal_io.h; README "Machine I/O"): an input's terminal
 * energized or not (its pin, through the input stage, PA0/PA1/PC3/PC4/PC5;
 * the EXTI lines see the change at once), and the outputs as the switches
 * see them (PC10 ready, PC11 hopper: on while the pin drives high). */
void twin_board_set_input(twin_board *b, unsigned input, bool energized);
uint32_t twin_board_outputs(twin_board *b);

/* The PWM periods since the last call (oldest first), up to the log's
 * size; returns how many were copied. */
unsigned twin_board_periods(twin_board *b, twin_period *out, unsigned max);
/* Forgets the periods logged so far (the next twin_board_periods starts
 * from now). */
void twin_board_periods_forget(twin_board *b);
uint64_t twin_board_period_count(const twin_board *b);
double twin_board_max_beam_diff(const twin_board *b);
double twin_board_dead_ns(const twin_board *b);

#endif
