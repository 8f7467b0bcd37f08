/*
 * Host command GOTO: the robot driven to a point of the floor in closed loop on the fixes, stop and go
 * (docs/host-protocol.md "GOTO"):
 *
 *   GOTO x y [tolerance]
 *     x, y       the target, thousandths of a pitch (LOC's x= y= without the point; x along the columns,
 *                y along the rows, from LED (0, 0)): 0 .. 1000 (cols - 1), 0 .. 1000 (rows - 1)
 *     tolerance  how near is there, thousandths of a pitch (default GOTO_TOLERANCE_MILLI), at most
 *                GOTO_TOLERANCE_MAX_MILLI
 *
 *   -> per leg: the fix's SNS and FLT lines and "FIX <the OK LOC line's fields>" (scanner/locate.h)
 *      OK GOTO legs=<n>
 *   or the fix's ERR (ERR NOFIX ..., ERR RADIO ..., ERR ROBOT ..., ERR AMBIENT ..., ERR FAULT ...),
 *      ERR RADIO no-reply|dead (a leg's exchanges: the robot stops by itself, robot/servo.h),
 *      ERR GOTO no-pose (the robot held no estimate to go by: nothing was driven blind),
 *      ERR GOTO legs-exhausted (GOTO_LEGS_MAX legs driven, the last fix still not there),
 *      ERR ARG missing-argument|bad-number|out-of-range|too-many-arguments, ERR RADIO unpaired.
 *
 * Each round: a fix (LOC's defaults, the same code path), then GOTO_STEP with the target (robot/goto.h:
 * the robot plans one leg from that fix, at most 2 pitches, and starts it), then the leg's time waited
 * out with a SAMPLE every GOTO_KEEPALIVE_MS so that the robot keeps hearing the scanner (it stops after
 * BOARD_DRIVE_SILENCE_TIMEOUT_MS without), and round again, until the robot answers that the fix is
 * within the tolerance. The last FIX line is the fix within the tolerance; legs: the legs driven. (No
 * device time of the whole: a stopwatch must be read every 262 ms, radio_time.h, and nothing reads this
 * one while a fix runs; each FIX has its own t_us.) Every wait is bounded: a fix by LOC's bounds, a leg
 * by the 16-bit ms the robot answers, each exchange by the radio's budget.
 */
#ifndef LEDLOC_SCANNER_GOTO_H
#define LEDLOC_SCANNER_GOTO_H

#include "hostproto.h"

/* A floor's diagonal (16 x 16: 21 pitches) is 11 legs of 2 pitches; the rest for corrections. */
#define GOTO_LEGS_MAX 16u
/* Above the rigid fit's p95 position error on rev-a (0.20 pitch): a robot there is not sent on by a
 * fix's noise alone. */
#define GOTO_TOLERANCE_MILLI 250u
#define GOTO_TOLERANCE_MAX_MILLI 5000u

void goto_cmd(hostproto_args_t *args);

#endif
