/* track_control.h - the track control: the part-presence sensors at the track
 * (firmware/app/io.h's debounced levels) gate the drive's amplitude so
 * parts back up to a sensor and no further, the hopper output follows the
 * track's demand, and a sensor that stays blocked too long is reported
 * stuck. docs/io.md (track control) has the reasoning and the figures.
 *
 * track_mode (configuration row 22):
 *   0  off: the drive runs at its set point, the hopper stays off.
 *   1  one sensor at the track's end (GATE1): blocked continuously for
 *      track_on_ms -> the track is full; free continuously for
 *      track_off_ms -> it feeds again. A gap or a part shorter than the
 *      timer restarts it (the timers run on the debounced level, so a
 *      bounce shorter than io_debounce_ms never restarts one).
 *   2  level control between two sensors: the high one (GATE2, upstream)
 *      blocked for track_on_ms -> full; the low one (GATE1, downstream)
 *      free for track_off_ms -> it feeds again; between the two, the
 *      state stays (hysteresis).
 * Full: the drive is gated (supervisor.h sup_track_gate) to
 * track_low_permille of its set point (0: ramped to zero amplitude at the
 * amplitude slew, the bridge on); free: back up to the set point at the
 * slew. The set point is never changed: SetDrive, SetSpeed, SetAmplitude
 * and a recipe's selection while full set it, and it runs once the track
 * is free. Enable while full starts the drive gated (0 V: the state
 * RUNNING, TrackFull set); Enable(stop), a fault and the command timeout
 * stop the drive as always, and the track never starts it again: only an
 * Enable does. The sensors' timers go on whatever the drive does (the
 * track's state is the parts', not the drive's). A change of track_mode
 * to 0 releases the hold at once; between 1 and 2 the hold stays until
 * the new mode's release condition holds.
 *
 * The hopper (HAL_IO_OUT_HOPPER) follows GATE1, the end sensor in mode 1
 * and the low-level sensor in mode 2 (the board has no third part
 * sensor: GATE2 is the level's or the speed gate's): on once GATE1 has been
 * free for hopper_on_ms, off once it has been blocked for hopper_off_ms;
 * off whenever the drive is not on (RAMPING/RUNNING), a sensor is stuck or
 * track_mode is 0 (a hopper feeding a stopped track spills parts).
 *
 * Stuck (track-sensor-stuck, StatusExt bit 7): a track sensor in use
 * (GATE1; GATE2 too in mode 2) blocked continuously for track_stuck_ms
 * counted while the drive is on (0: never judged). A full track stands
 * still, so a blocked sensor is normal for as long as the machine does not
 * take parts: only the machine's longest pause bounds it, hence a
 * parameter (default 60 s) rather than a figure from the speed and the
 * part length, which bound only a moving part's passage (5 mm at 7 mm/s:
 * 0.7 s, far below any pause). While stuck the drive stays held as full,
 * the hopper stops and the ready output goes off (the machine sees a feeder
 * that needs attention); it all clears once the sensor is seen free.
 *
 * Contexts: track_control_init INIT (after io_init and sup_init); the rest
 * BACKGROUND, track_control_poll every 1 ms right after io_poll. */
#ifndef FW_TRACK_CONTROL_H
#define FW_TRACK_CONTROL_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    uint8_t mode;         /* the mode in effect (track_mode) */
    bool full;            /* the track is full: the drive is held */
    bool stuck;           /* a sensor is judged stuck */
    bool hopper;          /* the hopper output */
    uint32_t full_events; /* times the track became full since track_control_init (wraps) */
    uint32_t stuck_events;
} track_control_status;

/* INIT: nothing full, the timers from the sensors' levels now (a sensor
 * blocked at power-on has been blocked since then). */
void track_control_init(void);

/* BACKGROUND, every 1 ms after io_poll: the timers, the hold, the hopper,
 * the stuck judgement. */
void track_control_poll(void);

/* BACKGROUND. */
void track_control_get(track_control_status *s);

#endif
