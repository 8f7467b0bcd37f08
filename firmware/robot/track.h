/*
 * Tracking (TRACK_STEP, docs/tracking.md): the robot keeps its pose from frame to frame while it drives,
 * the scanner showing one pattern per frame (common/track_pattern.h) and the robot saying which comes
 * next.
 *
 * The frames go columns, rows, columns, rows (code frames: square waves of period 4 at one of four
 * phases), then a check frame (period 8), its axis alternating: after each code frame a fix, after each
 * check frame a check (five frames, four fixes). An axis's next code frame is a quarter period on from
 * its last one as the LDRs will see it: the phase + 1, less the centre's motion until then in whole
 * lines (the odometry of the last frame, times the frames in between) — two frames of one axis a whole
 * line apart in the LDR's frame of reference would be the same stripe twice.
 *
 * A fix: the pose held moved on by the wheels' odometry (robot/servo.h) to now; for each LDR and axis,
 * where the prediction puts it now and at each of the axis's two last code frames (the odometry's motion
 * since then taken back), and the offsets from its predicted place within TRACK_SHIFT_MAX lines for which
 * what it saw in both frames is what the patterns showed there. They form one run within the window (the
 * two stripes meet in one interval per period); none, or two runs: the LDR is not decided. A decided LDR
 * goes to the rigid fit (common/estimate.h) at its predicted place, moved into the run when it is not
 * already: a prediction that agrees stays, one that does not moves as far as the frames demand, so the fix keeps what earlier frames told rather than snapping to the LEDs' grid. An
 * LDR further than TRACK_OUTLIER_PITCH from where the fit puts it is dropped and the fit made again. The
 * fix is taken when at least TRACK_MIN_POINTS LDRs remain and it lies within TRACK_JUMP_PITCH of the
 * prediction; otherwise the track is LOST.
 *
 * A check frame (period 8) tells positions 4 lines apart, which the code frames cannot: of the LDRs
 * predicted at least TRACK_CHECK_MARGIN_PITCH from its pattern's edges, more contradicting the pose than
 * agreeing with it: LOST (a track 4 lines off, which the code frames would follow as if it were right).
 *
 * A robot whose LDRs moved more than TRACK_BLUR_MAX_PITCH in the last frame is LOST, whatever the frame.
 *
 * LOST is never a pose: the track is dropped and the reply's next is RADIO_TRACK_NONE; the host fixes
 * cold (LOC), whose ESTIMATE gives the robot a pose again (track_acquire). A TRACK_STEP without a
 * pattern (the first of each TRACK) starts the frames over: what the robot did between two commands (a
 * DRIVE may have changed its speed) is not known well enough to take the frames before along.
 */
#ifndef LEDLOC_ROBOT_TRACK_H
#define LEDLOC_ROBOT_TRACK_H

#include "estimate.h"
#include "radio_proto.h"

#include <stdbool.h>
#include <stdint.h>

#define TRACK_SHIFT_MAX 2      /* an LDR's place is searched within 2 lines of its prediction ... */
#define TRACK_STEPS_PER_LINE 4 /* ... in quarters of a line */

/* An LDR that moves this far while one frame is shown and read crosses a stripe's edge during most of
 * the hold, and what it saw is a blur: the track is LOST rather than kept on blurred frames. Measured
 * (benchmarks/tracking.py, rev-a, no slip): p95 0.23 pitch on a line at 4 pitch/s (1.0 pitch of LDR
 * motion a frame), 0.60 at 5 pitch/s (1.24); on the circle 0.14 at 2.5 pitch/s (0.97), 0.47 at 4 (1.55). */
#define TRACK_BLUR_MAX_PITCH 1.2f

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
