/*
 * The robot's own pose estimate, computed for the scanner (radio POINTS_LOW, POINTS_HIGH, ESTIMATE;
 * docs/radio-protocol.md "Points"): the scanner's search finds which LEDs each LDR stands on, sends
 * those points here, and asks for one of the estimators (common/estimate.h, robot/estimators.c). The
 * float code lives on the robot, whose flash has room (docs/flash-budget.md), and the robot learns
 * where it is.
 *
 * The points are held in RAM until the next POINTS of the same half: a reset forgets them, and an
 * ESTIMATE naming an LDR whose half is not held answers EST_NO_POINTS (the scanner sends them again).
 *
 * The last estimate is held too, as the robot's own pose for GOTO_STEP (robot/goto.h): only one with a
 * heading that the estimator gave without error, and only until the robot moves (any DRIVE, a GOTO
 * leg) or the next ESTIMATE (whatever it gives: the scanner's last ESTIMATE of a fix is its fix).
 */
#ifndef LEDLOC_ROBOT_POSE_H
#define LEDLOC_ROBOT_POSE_H

#include "estimate.h"
#include "radio_proto.h"

#include <stdint.h>

/* Boot: the board's ring in the robot frame, its sines and cosines computed once here rather than in
 * every ESTIMATE (they were most of the rigid fit's time: 15.7 -> 8.7 ms on the rev-a robot). */
void pose_init(void);

/* The board's ring with its points in the robot frame (made by pose_init). */
est_ring_t pose_ring(void);

/* POINTS_LOW (half 0) or POINTS_HIGH (half 1): hold these four LDRs' points. */
void pose_hold_points(uint8_t half, const radio_points_t *points);

/* ESTIMATE: the pose from the points held for request->valid, by request->estimator. An unknown
 * estimator or LDR is EST_BAD_INPUT, a point whose sums lie outside the floor EST_BAD_INPUT. */
void pose_estimate(const radio_estimate_t *request, est_result_t *out);

/* The pose of the last ESTIMATE, or NULL when there is none to go by (see above). */
const est_result_t *pose_last(void);

/* The robot moves: the pose held is no longer where it is. */
void pose_forget(void);

#endif
