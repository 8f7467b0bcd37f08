/*
 * Host command TRACK n (docs/host-protocol.md, docs/tracking.md): n frames of the tracking patterns
 * (common/track_pattern.h), the robot telling after each which comes next (robot/track.h), one line
 * each:
 *   TRK st=<fix|check|warm|lost> x=<pitches> y=<pitches> th=<degrees> used=<hex> plane=<p> age_us=<µs>
 * then OK TRACK n=<lines>. age_us: from the TRACK_STEP request's send (the robot samples its LDRs as it
 * arrives) to the line's first byte, so the line says when its pose was true.
 *
 * The robot must hold a track: one starts from any fix with a heading (LOC, GOTO: the ESTIMATE that ends
 * it), and a lost one is dropped. Without one TRACK answers ERR TRACK no-track before any frame; a
 * lost line ends the command with ERR TRACK lost. The host then fixes again (LOC) and goes on: the cold
 * fix is not nested in TRACK, whose frame would sit on top of LOC's, the scanner's deepest stack
 * (docs/flash-budget.md).
 *
 * The floor is blank at the end. Each frame is held FRAME_HOLD_US (the search's hold: every LDR whose
 * light is outside the decision band decides right from any previous state) and takes one exchange, so
 * the robot hears the scanner every frame and a DRIVE started before TRACK runs on through it.
 */
#ifndef LEDLOC_SCANNER_TRACK_H
#define LEDLOC_SCANNER_TRACK_H

#include "hostproto.h"

#define TRACK_LINES_MAX 1000u /* a TRACK of n lines answers within n frames' time: ~3.3 min on rev-a */

void track_cmd(hostproto_args_t *args);

#endif
