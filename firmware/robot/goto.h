/*
 * GOTO_STEP (docs/radio-protocol.md "GOTO_STEP"): one leg of the scanner's GOTO, planned here from the
 * robot's last estimate (robot/pose.h) and the board's drive figures ([robot.drive]: wheel diameter and
 * base, no-load speed, full-speed offset, dead band, frame, lag), and started at once.
 *
 * A leg turns in place toward the target, then drives straight toward it, at most GOTO_LEG_MAX_PITCH:
 *   d = |target - pose|: within the tolerance -> ARRIVED, no leg;
 *   turn = bearing(target) - heading, wrapped to [-180, 180) degrees, counter-clockwise positive: the
 *          right wheel forward and the left back for a positive turn (the body turns at
 *          (v_r - v_l) / base), each wheel's arc |turn| * base / 2;
 *   straight = min(d, GOTO_LEG_MAX_PITCH), both wheels forward.
 * Each segment at the wheels' ground speed the pulse offset GOTO_OFFSET_US gives by the servo's curve
 * (0 in the dead band, linear up to no-load speed at the full-speed offset), rounded to whole servo
 * frames (an error of at most half a frame's travel: 0.55 mm straight, 0.8 degrees turning on rev-a).
 * Both wheels follow their command with the same first-order lag, so each wheel's travel is its
 * speed x its time whatever the lag (the lag's area is the step's), and a turn in place stays one.
 *
 * The reply's ms is the time from now until the wheels are at rest: the segments' frames, the last
 * pulse's hold (the servo keeps its last command until frame_max after that pulse began) and
 * GOTO_SETTLE_TAUS lag time constants (what is left to roll then: e^-5 of the speed's lag travel,
 * 0.01 mm). Then the pose held is forgotten (robot/pose.h): the next leg needs a new fix. Without a
 * pose the reply is NO_POSE, and nothing moves — but for the same request again while its leg is still
 * driven: the scanner did not get the reply (lost on the air) and asked again with a new sequence
 * number, so it gets the same answer (its ms is at least what is left of the leg). A DRIVE ends that
 * (goto_forget).
 */
#ifndef LEDLOC_ROBOT_GOTO_H
#define LEDLOC_ROBOT_GOTO_H

#include "radio_proto.h"

/* Open-loop errors grow with the leg (a heading error of e degrees puts the end of a leg of L pitches
 * L * e * pi / 180 to the side: 0.1 pitch for 3 degrees over 2 pitches, the rigid fit's heading error
 * on rev-a): the leg is capped, and the next fix corrects it. */
#define GOTO_LEG_MAX_PITCH 2.0f
/* Both segments' wheel speed: a quarter of the way from the dead band to full speed (rev-a: 159 µs
 * offset, 2.8 pitch/s). Slow enough that a frame's rounding is small, fast enough that a leg is short
 * beside the fix that follows it (0.7 s for 2 pitches against a 3.8 s fix). */
#define GOTO_SPEED_FRACTION 0.25f
#define GOTO_SETTLE_TAUS 5.0f

void goto_step(const radio_goto_t *request, radio_goto_reply_t *reply);

/* A DRIVE replaces the leg being driven: a GOTO_STEP for it is no longer answered as a repeat. */
void goto_forget(void);

#endif
