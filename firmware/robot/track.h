/*
 * Tracking (TRACK_STEP, docs/tracking.md): the robot keeps its pose from frame to frame while it drives,
 * with the scanner showing one of six fixed patterns per frame and the robot saying which one comes next.
 *
 * The patterns light whole LED columns (or rows) v by a code of period 4 and, for the check frames,
 * period 8 (RADIO_TRACK_PLANES; common/track_pattern.h):
 *   plane 0 / 1: columns / rows with (v + 1) & 2   (cyclic Gray code mod 4, its bit 0)
 *   plane 2 / 3: columns / rows with v & 2         (its bit 1)
 *   plane 4 / 5: columns / rows with v & 4         (check frames)
 * Planes 0 and 2 give an LDR's column modulo 4 (1 and 3 its row): known to within 4 LEDs from the
 * predicted position, it is the LED under the LDR. Adjacent columns differ in one bit only, so an LDR
 * between two LEDs, or one that crossed into the next column between the two frames, decodes to one of
 * the two, never further away.
 *
 * The cycle is 0 1 2 3 4 0 1 2 3 5: each code frame ends in a fix from the last frame of each of the
 * four code planes, each check frame tests the pose held (ten frames, eight fixes).
 *
 * A fix: the pose held moved on by the wheels' odometry (robot/servo.h) to now; each LDR's bit of each
 * code plane compared with what the pattern showed where that LDR was when the plane was sampled (the
 * odometry's motion since then taken back), for the 4 x 4 LEDs nearest its predicted position now; an
 * LDR whose bits fit exactly one LED is decided, and its predicted position moved the least that puts it
 * within TRACK_SQUARE_HALF of that LED. These go to the rigid fit (common/estimate.h): a prediction
 * that agrees with every LDR stays as it is, one that does not moves as far as the LEDs demand (the fix
 * keeps what earlier frames told, rather than snapping to the LEDs' grid); an LDR further than TRACK_OUTLIER_PITCH from where the fit puts it is dropped and the fit
 * made again. The fix is taken when at least TRACK_MIN_POINTS LDRs remain and it lies within
 * TRACK_JUMP_PITCH of the prediction; otherwise the track is LOST.
 *
 * A check frame: the period-8 pattern tells positions 4 LEDs apart, which the code frames cannot. Of the
 * LDRs predicted at least TRACK_CHECK_MARGIN_PITCH from the pattern's edges, more contradicting the pose
 * than agreeing with it: LOST (a track 4 LEDs off, which the code frames would have followed).
 *
 * LOST is never a pose: the track is dropped and the reply's next is RADIO_TRACK_NONE, so the scanner
 * fixes cold (its ESTIMATE gives the robot a pose again: track_acquire).
 */
#ifndef LEDLOC_ROBOT_TRACK_H
#define LEDLOC_ROBOT_TRACK_H

#include "estimate.h"
#include "radio_proto.h"

#include <stdbool.h>
#include <stdint.h>

/* An LDR decides for an LED from up to half a pitch away and a little beyond: between two lines, one lit
 * and one dark, its light is the lit one's halved, near the threshold (the decision band), so it may go
 * either way there. A decided LDR is put back at most this far from its LED's centre along each axis. */
#define TRACK_SQUARE_HALF 0.75f

/* The rigid fit's fewest LDRs for a tracked fix (of eight): with three, one wrong LED moves the pose by
 * a third of its error and nothing tells. */
#define TRACK_MIN_POINTS 4u
/* An LDR's LED is within half a diagonal (0.71 pitch) of the LDR; more than this from the fit: a wrong
 * LED. */
#define TRACK_OUTLIER_PITCH 1.0f
/* A fix further than this from its prediction: the odometry cannot be that wrong within the frames of one
 * cycle at the speeds the patterns can follow (docs/tracking.md). */
#define TRACK_JUMP_PITCH 1.5f
/* A check frame counts only the LDRs at least this far from an edge of its pattern (the pose's own error
 * is a fraction of a pitch, the LDR sees its nearest LED). */
#define TRACK_CHECK_MARGIN_PITCH 1.0f

/* A cold fix (ESTIMATE with a heading): the track starts from it. */
void track_acquire(const est_result_t *fix);

/* TRACK_STEP: the pattern `value & 0xFF` is shown (RADIO_TRACK_NONE: none): sample the LDRs, fix or
 * check, and say what to show next. The same value again (the scanner's frame number is in its high
 * byte) is the same request sent again (its reply was lost): the same reply, nothing sampled again. */
void track_step(uint16_t value, radio_track_reply_t *reply);

#endif
