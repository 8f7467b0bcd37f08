/*
 * The tracking patterns (robot/track.h, docs/tracking.md), on both boards: the scanner shows them, the
 * robot decodes what its LDRs saw in them. Plane p lights LED columns (p even) or rows (p odd) v by
 *   p < RADIO_TRACK_CODE_PLANES:  (v + p / 2) & 2   a square wave of period 4, at phase p / 2 (0..3)
 *   else (the check planes):      v & 4             period 8
 * Two code frames of an axis a quarter period apart in the LDR's own frame of reference (phases that
 * differ by one, less the LDR's motion between them) tell its line modulo 4, and adjacent lines differ in
 * one of the two bits only (a cyclic Gray code).
 */
#ifndef LEDLOC_COMMON_TRACK_PATTERN_H
#define LEDLOC_COMMON_TRACK_PATTERN_H

#include "board.h"
#include "radio_proto.h"

#include <stdbool.h>
#include <stdint.h>

#define TRACK_PHASES 4u

/* Does plane (< RADIO_TRACK_PLANES) light line v of its axis? No line outside the floor is lit. */
static inline bool track_pattern_lit(uint8_t plane, int16_t v)
{
    if (v < 0 || v >= ((plane & 1u) ? BOARD_MATRIX_ROWS : BOARD_MATRIX_COLS))
        return false;
    return plane < RADIO_TRACK_CODE_PLANES ? ((v + (plane >> 1)) & 2) != 0 : (v & 4) != 0;
}

#endif
