/*
 * Host command LOC: one fix. The search (search.h) drives the floor frame by frame, each frame held
 * FRAME_HOLD_US (frame_hold.h) and then sampled by the robot over the radio (radio.h); the check
 * frames (check.h) follow; the estimator (estimate.h) turns the LDRs' LEDs into the robot's pose;
 * with VERIFY the LEDs around it are tested (verify.h).
 *
 *   LOC [strategy] [estimator] [TRACE] [VERIFY]
 *     strategy   paper | gray | raster                        (default gray)
 *     estimator  circle3 | two-points | rigid-fit             (default: paper circle3, else rigid-fit)
 *     TRACE      also one line per frame, sent while the next frame is held:
 *                  FRM n=<frame> bits=<HH> leds=<SHOW BITS hex of the pattern>   (search frames)
 *     VERIFY     after the fix, test the LEDs within reach of each LDR (verify.h)
 *
 *   -> SNS i=<k> st=none
 *      SNS i=<k> st=<found|multiple|ambiguous> led=<r>,<c> n=<LEDs> x=<px> y=<py>   (one per LDR)
 *      FLT i=<k> kind=<blind|stray-light> [x=<px> y=<py>]   (check.h findings; the fitted place)
 *      FLT i=<k> kind=dark-led led=<r>,<c>                          (VERIFY: an LED LDR k did not see)
 *      OK LOC x=<x> y=<y> th=<heading|-> est=<estimator> res=<residual> frames=<n>
 *             checks=<HH>,<HH>[,<HH>,<HH>] faults=<HH> retries=<n> t_us=<scan> strat=<strategy>
 *             pt=<led|centroid> used=<HH> hold_us=<hold> show_us=<sum> radio_us=<sum>
 *             [verify=<tested>,<dark>,<untested> verify_us=<us>] recal=<n>
 *   or  ERR NOFIX <reason>       (estimate.h reasons, or search-error / search-capped)
 *       ERR RADIO no-reply|dead  (the floor is blanked; the fix is abandoned)
 *       ERR ROBOT resets|no-reply|reset  (recovery failed, below; reset: during VERIFY)
 *       ERR AMBIENT changed-since-calibration  (the room's light rose and stayed after RECAL_MAX)
 *       ERR FAULT stray-light    (an LED that stays on: no decode near it can be trusted)
 *       ERR AMBIENT unsettled    (light on the dark floor neither the room's nor provably an LED's,
 *                                 check.h, after RECAL_MAX calibrations)
 *
 * checks: the LDRs that saw light in each check frame (floor lit, dark, and sinks off and dark again
 * when shown); faults: the LDRs the checks found untrustworthy, left out of the fix. Light on the dark
 * floor at every LDR that sees, staying with the sinks off, is the room's; light that went away with
 * the sinks off without the valley of an LED (check.h) is unsure. Either way the robot is
 * re-calibrated and the scan starts over, as after a robot reset (counted in recal).
 *
 * A robot new to the scanner (no calibration has succeeded since it started) is calibrated before the
 * scan, as a recovery does it (the floor dark for RECAL_SETTLE_MS); not counted in recal, not in t_us.
 *
 * Robot resets (scanner/recalibrate.h): once a calibration has succeeded, a sample reply that shows
 * the robot uncalibrated means it has reset since. The scan so far is dropped, the robot is
 * re-calibrated (floor dark, RECAL_SETTLE_MS, the last step) and the scan starts over; recal counts
 * these recoveries (at most RECAL_MAX, then ERR ROBOT resets; ERR ROBOT no-reply if the robot does
 * not answer the calibration). With recal > 0: frames counts the last scan's frames, show_us,
 * radio_us and retries sum over every scan, and t_us includes the recoveries.
 *
 * x, y, px, py, res in LED pitches with three decimals (x along columns from LED (0, 0), y along
 * rows); th in degrees [0, 360) with two decimals, "-" for estimators without a heading. (px, py) is
 * the point the estimator used for that LDR: its LED (pt=led: the paper's pipeline uses LED
 * positions) or the centroid of the LEDs it saw (pt=centroid: a Gray boundary's midpoint). used: bit k
 * = LDR k's point entered the estimate.
 *
 * Timing, on the device (Timer1 stopwatch, radio_time.h): t_us from the first frame's display to the
 * end of the estimate; show_us the sum over frames of display_sync + hold (a new frame waits for the
 * next refresh boundary, at most one refresh period); radio_us the sum of the sample exchanges. So
 * t_us = show_us + radio_us + the search and estimate arithmetic (and any host output that did not fit
 * the hold). The floor is blanked at the end.
 */
#ifndef LEDLOC_SCANNER_LOCATE_H
#define LEDLOC_SCANNER_LOCATE_H

#include "hostproto.h"

#include <stdbool.h>

void locate_cmd(hostproto_args_t *args);

/* One fix as LOC with its defaults makes it (GOTO's, scanner/goto.h): its SNS and FLT lines, then the
 * OK LOC line's fields as an information line, "FIX x=... recal=<n>", and true (the robot holds the
 * estimate, robot/pose.h); or the terminal ERR line LOC would send, and false. */
bool locate_fix(void);

#endif
