/*
 * The robot's two wheel servos (board file [robot.drive]: FS90R class on servo_left / servo_right).
 *
 * Timer1 (16-bit, clk/8: 0.5 µs per tick) times a frame of BOARD_DRIVE_FRAME_US: at its start the left
 * servo's pulse, then the right one's, one after the other (as the Arduino Servo library sends its
 * channels), each neutral + offset wide; the right servo is mirrored (its shaft points the other way,
 * so "forward" is a pulse below neutral). The compare-match interrupt makes every edge, so a pulse's
 * two edges share the same interrupt latency and its width is exact to the jitter (a few cycles).
 *
 * A drive may have two segments (a GOTO leg: turn in place, then straight; robot/goto.h): the second's
 * widths take over at the end of the first's last frame, so the pulses run on without a gap.
 *
 * The pulse train stops — both pins low, the timer off, the servos unpowered — at the first frame
 * start at which either
 *   - the drive's time is up (DRIVE's ms, rounded up to whole frames; both segments' frames), or
 *   - nothing has been heard from the scanner for BOARD_DRIVE_SILENCE_TIMEOUT_MS: the robot stops
 *     within (timeout - one frame, timeout] after the last message it accepted (servo_heard).
 * While it runs the MCU may sleep in idle mode only (Timer1 needs the I/O clock; servo_running).
 */
#ifndef LEDLOC_ROBOT_SERVO_H
#define LEDLOC_ROBOT_SERVO_H

#include <stdbool.h>
#include <stdint.h>

/* Timer1 at clkI/O / 8: the unit of the pulse widths and of servo_odometry. */
#define SERVO_PRESCALER 8UL
#define SERVO_TICKS_PER_US ((unsigned long)(F_CPU) / SERVO_PRESCALER / 1000000UL)

/* Both servo pins driven low (no pulses: the servos are unpowered). */
void servo_init(void);

/* Drive for ms (0: stop at the next frame start) with these pulse offsets from neutral, µs, forward
 * positive; each is clamped to the servos' full-speed offset, in place. Counts as hearing the scanner. */
void servo_drive(int16_t *left_us, int16_t *right_us, uint16_t ms);

/* One segment of a drive: pulse offsets from neutral (µs, forward positive, within the full-speed
 * offset) for a number of whole frames. */
typedef struct {
    int16_t left_us;
    int16_t right_us;
    uint16_t frames;
} servo_segment_t;

/* Drive `first`, then `then` (either may have 0 frames; both 0: stop at the next frame start), as
 * servo_drive does. */
void servo_run(const servo_segment_t *first, const servo_segment_t *then);

/* The scanner was heard (any accepted request): the silence timer starts again. */
void servo_heard(void);

/* Odometry: per wheel, the sum over the frames begun since the last call of the pulse's offset beyond
 * the dead band, in Timer1 ticks (SERVO_TICKS_PER_US a µs of offset) times frames; forward positive. Read and cleared. What it leaves out: the
 * wheels' lag (the board's tau_ms: ~tau of full speed behind at a start, as much ahead at the stop) and
 * the last pulse held until frame_max; slip and a mismatch of the two servos are not known to it. */
void servo_odometry(int32_t *left, int32_t *right);

/* Is the pulse train running? */
bool servo_running(void);

#endif
