/* scenario.h - timed commands and checks for host-sim (--scenario FILE).
 *
 * One command per line, at a time in seconds from the start; '#' starts a
 * comment. Lines run in file order; times must not decrease.
 *
 *   TIME set VOLTS HZ [RAMP_MS]      SetDrive (amplitude V, frequency Hz)
 *   TIME start | stop | clear        Enable run=1 / run=0 / clear faults
 *   TIME param NAME VALUE            a configuration parameter (config.h names)
 *   TIME save                        store the configuration
 *   TIME inject break on|off         the hardware break input
 *   TIME inject overcurrent AMPS     extra bridge current (0 = off)
 *   TIME inject bus-sag FRACTION     bus voltage drop (0 = off)
 *   TIME inject sensor KIND [X [R]]  accelerometer failures (sim.h sim_inject_sensor):
 *                                    flat (constant mid-scale), stuck (holds its count),
 *                                    rail (reads 4095), gain X (factor; -1: wrong sign),
 *                                    noise X (counts rms), offset X [R] (X m/s^2 of DC
 *                                    offset now, drifting at R m/s^2 per s), ok (all off)
 *   TIME set-speed MM_S HZ [RAMP_MS] SetSpeed: closed loop on the part speed (regulator.h)
 *   TIME set-amplitude UM HZ [RAMP_MS]  SetAmplitude: closed loop on the platform amplitude
 *   TIME set-rate PER_MIN HZ [RAMP_MS]  SetFeedRate: parts per minute (feed_rate.h; needs --track)
 *   TIME inject stiffness FACTOR     the plant's stiffness times FACTOR from now (1 = the file's)
 *   TIME expect WHAT ...             a check; a failed one makes host-sim exit 1
 *   TIME end                         the run ends here
 *
 * expect forms:
 *   expect reject REASON             the last command's result: ok, out-of-range,
 *                                    near-resonance, wrong-state, fault-active,
 *                                    no-setpoint, ...
 *   expect state NAME                idle, ramping, running, stopping, fault
 *   expect fault NAME                a fault/flag bit set: break, overcurrent, bus-low,
 *                                    bus-high, cmd-timeout, ...; "expect fault none"
 *   expect no-fault NAME             that fault/flag bit clear (others may be set)
 *   expect outputs on|off
 *   expect voltage V [TOL]           applied (ramped) amplitude, V (TOL absolute, default 0.05)
 *   expect freq HZ [TOL]             applied frequency (default 0.01 Hz)
 *   expect speed MM_S TOL% [WINDOW_S]        estimated speed, mean over the window (default 0.5 s)
 *   expect true-speed MM_S TOL% [WINDOW_S]   the simulated part's mean speed
 *   expect reported-speed MM_S TOL%          the speed Status reports now (the
 *                                    estimator's, or the tracked model's once
 *                                    the plant changed: regulator.h)
 *   expect amplitude UM TOL% [WINDOW_S]      observer amplitude (half peak-to-peak)
 *   expect true-amplitude UM TOL% [WINDOW_S] the simulated beam's
 *   expect distance MM TOL%          the simulated part's distance since t = 0
 *
 * The identification sweep (firmware/app/sweep.h):
 *   TIME sweep [F0 F1 STEP DWELL_MS VOLTS]   SweepStart (Hz, Hz, Hz, ms, V; omitted or 0:
 *                                    the firmware's default); its answer is the
 *                                    last command's result (expect reject)
 *   expect sweep running|done|no-peak|aborted   the sweep going on, or how the last ended
 *   expect sweep-reason none|stop|fault|host-timeout|acceleration-limit|sensor
 *   expect sweep-resonance HZ TOL%   the last sweep's resonance
 *   expect sweep-points N            the points the last sweep measured
 *   expect mode NAME                 the loop: open-loop, speed, amplitude
 *   expect flag NAME                 a loop flag set: saturated, guard-limited,
 *                                    sensor-fallback, tracked; "expect flag none"
 *   expect resonance HZ TOL%         the resonance the guard protects (tracked if valid)
 *
 * The machine around the feeder (hal/hal_io.h; host-sim/machine.c):
 *   TIME input enable 0|1            the machine's enable input
 *   TIME input recipe N              the two recipe-select inputs, N = 0..3 (bit 0, bit 1)
 *   TIME inject gate1|gate2 KIND [MS]  a gate's sensor: ok (sees the track), blocked,
 *                                    clear (stuck), chatter PERIOD_MS (toggles every
 *                                    PERIOD_MS / 2 whatever the track holds)
 *   expect ready|hopper on|off       an output as driven
 *   expect gate1|gate2|enable|recipe0|recipe1 on|off   an input's level as the
 *                                    firmware has debounced it (firmware/app/io.h)
 * With --track FILE (host-sim/plant/track.h; counts MIN MAX inclusive):
 *   expect parts-delivered MIN MAX   parts the consumer took
 *   expect parts-lost MIN MAX        parts pushed off the entry by a full track
 *   expect track-full-events MIN MAX the track-end gate blocked by the standing queue
 *   expect queue-max MIN MAX         the longest queue at the end
 *   expect starved MIN MAX           takes the consumer found no part for
 *   expect parts-per-min PPM TOL%    delivered over the last 30 s
 *   expect gate-speed MM_S TOL%      the parts' speed between the gates (truth)
 */
#ifndef SIM_SCENARIO_H
#define SIM_SCENARIO_H

#include <stddef.h>

enum { SCN_MAX_LINES = 512, SCN_MAX_ARGS = 5 };

typedef struct {
    double t;
    int line;
    char cmd[16];
    char what[24]; /* expect's subject, inject's target, param's name, input's name */
    int nargs;
    double args[SCN_MAX_ARGS];
    char word[16]; /* a word argument (on/off, a state, a reason) */
} scn_step;

typedef struct {
    const char *path;
    int n;
    scn_step s[SCN_MAX_LINES];
    double end; /* < 0: none given */
} scenario;

/* Parses a file. Returns 0, or -1 with "FILE:LINE: reason" in err. */
int scenario_load(const char *path, scenario *sc, char *err, size_t errlen);

#endif
