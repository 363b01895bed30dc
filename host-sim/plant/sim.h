/* sim.h - host-sim's core: the firmware's control loop, unchanged, on the
 * simulated board (sim_hw.h) and feeder (plant.h), in virtual time.
 *
 * Each tick: the duties written in the previous tick latch; the ADC
 * samples the plant at t_k; the hardware break acts; control_tick() runs;
 * the plant advances one period with the bridge's output. Every few ticks
 * the firmware's background (app_poll) runs, as its main loop would.
 *
 * One simulation per process (the firmware is a singleton). */
#ifndef SIM_SIM_H
#define SIM_SIM_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "firmware/app/supervisor.h"
#include "firmware/tick/coeffs.h"
#include "host-sim/plant/plant.h"
#include "host-sim/plant/track.h"
#include "model/bands.h"

typedef struct {
    const char *params;       /* the firmware's model (coefficients) */
    const char *plant_params; /* the simulated feeder (default: = params) */
    uint32_t tick_hz;
    int sensor; /* -1: the firmware's configuration; 0: none; 1: accelerometer */
    plant_options plant;
    uint32_t pwm_counts;        /* 0: exact Q0.16 duties; else the timer's counts per period */
    unsigned background_every;  /* ticks between app_poll() calls */
    const track_params *track;  /* the track with its gates (track.h); NULL: none (the gates read clear) */
    uint32_t instance;          /* which simulated node (hal_board_uid: one id per instance) */
    const bands_options *bands; /* the set with its multi-motion bands (model/bands.h); NULL: none */
} sim_options;

void sim_default_options(sim_options *o);

/* Creates the board, plant and firmware (app_init). Returns 0, or -1 with
 * the reason in err. */
int sim_init(const sim_options *o, char *err, size_t errlen);

/* Runs n ticks. */
void sim_run(uint64_t n);

/* A test's coefficient set (any the check accepts): the chip reset as by
 * hal_image_reset, the firmware started again with c as its built-in
 * set (copied; c->tick_hz must be the simulation's), the plant as it was.
 * Returns 0, or -1 for another tick rate. */
int sim_use_coeffs(const fw_coeffs *c);

/* One tick as its interrupt would run it, in the middle of BACKGROUND
 * code (no app_poll): for g_hw.irq_hook (sim_hw.h), to interleave ticks
 * into a command's path. */
void sim_run_tick_interrupt(void);

/* Virtual time (s) and ticks so far. */
double sim_time(void);
uint64_t sim_ticks(void);

/* Fault injection. */
void sim_set_break(bool on);
void sim_set_overcurrent(double amps);
void sim_set_bus_sag(double fraction);
/* The plant's stiffness times factor from now on (plant_set_stiffness);
 * returns 0, or -1 if refused. */
int sim_set_stiffness(double factor);

/* Accelerometer faults (scenario.h's `inject sensor`): kind "ok" (no
 * error at all), "flat", "stuck", "rail", "gain" X (factor; -1 is the
 * wrong sign), "noise" X (counts rms), "offset" X [RATE] (m/s^2 now, then
 * RATE m/s^2 per s). flat/stuck/rail replace the reading; gain, noise and
 * offset combine. Returns 0, or -1 (unknown kind or wrong arguments:
 * nothing changed). */
int sim_inject_sensor(const char *kind, int nargs, const double *args);

/* The track (NULL without one). */
const track *sim_track(void);

/* A gate's sensor (gate 0: the track-end gate, the HAL's GATE1; 1:
 * GATE2): kind "ok" (it sees the track), "blocked" or "clear" (stuck),
 * "chatter" PERIOD_MS (a dirty lens: toggles every PERIOD_MS / 2 whatever
 * the track holds, PERIOD_MS in [0.1, 10000]). Returns 0, or -1 (unknown
 * kind, wrong arguments, no such gate: nothing changed). */
int sim_inject_gate(unsigned gate, const char *kind, int nargs, const double *args);

/* A digital input's level from now on (hal_io.h: the machine's enable,
 * the recipe select; a gate's too, until the track or an injection
 * drives it again). */
void sim_set_input(unsigned input, bool level);

/* Live values. */
typedef struct {
    double t;
    double v_cmd;     /* the firmware's commanded voltage (V) */
    double v_beam[2]; /* applied across each beam this period (V) */
    double bus_V;
    double tip_true, tip_obs;      /* m */
    double accel_true, accel_meas; /* m/s^2 */
    double x_true;                 /* part's horizontal displacement (m) */
    double speed_est;              /* firmware's estimate, m/s */
    double gamma_est;
    int stage_true; /* PART_STICK / PART_FLIGHT */
    int stage_est;  /* TRANSPORT_* */
    bool outputs_on;
} sim_sample;

void sim_sample_now(sim_sample *s);

/* Windowed figures (the last window_s seconds, or what has run of it). */
typedef struct {
    double window_s;
    double true_amplitude, obs_amplitude; /* m, half peak-to-peak */
    double true_speed, est_speed;         /* m/s: mean over the window */
    double true_distance;                 /* m since t = 0 */
    double max_beam_diff;                 /* max |v_beam0 - v_beam1| so far (V) */
} sim_figures;

void sim_figures_over(double window_s, sim_figures *f);

/* The plant (read-only use). */
const plant *sim_plant(void);

#endif
