/*
 * check.h — the check frames after every scan, and what they reveal about the hardware.
 *
 * A search decodes which LEDs each LDR sits on from the frames it shows; broken hardware (a dead or
 * stuck LDR, an LED that stays on because a 74HC574 output is stuck HIGH) or light that changed
 * since the robot calibrated would turn into a wrong position without a word. So every LOC shows two
 * more frames after its search, each held like a search frame (frame_hold.h):
 *
 *   CHECK_FULL  every LED lit. An LDR over the floor sees light for sure: inside the LEDs' hull an
 *               LDR is within sqrt(2)/2 pitch of two LEDs of one column (one decoder phase, lit
 *               together), and within 0.3 pitch outside it (the fit's error, below) of an edge LED
 *               closer than the sensing range. One that does not is dead or stuck dark.
 *   CHECK_DARK  nothing lit. An LDR that sees light now either sees an LED that stays on (a latch
 *               output stuck HIGH lights its row in every phase), or is stuck lit, or — when every
 *               LDR sees it — the ambient light rose since calibration. Then one more frame:
 *   CHECK_SINKS_OFF  nothing lit and the decoder disabled (display_sinks): no LED can conduct, so
 *               light that goes away came from an LED that stays on; light that stays is the room's
 *               (on every LDR) or a stuck LDR's.
 *
 * "Over the floor" is judged from the fix: the LDR's place on the ring the estimate fitted, inside
 * the hull of the LEDs. The rigid fit's LDR places are within ~0.2 pitch (p95 0.13 pitch of the
 * centre plus 2.5 degrees of heading on the ring); the checks need no better.
 */
#ifndef LEDLOC_SCANNER_CHECK_H
#define LEDLOC_SCANNER_CHECK_H

#include "estimate.h"
#include "frame.h"
#include "search.h"

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    CHECK_FULL = 0,
    CHECK_DARK,
    CHECK_FRAMES,                  /* shown after every search */
    CHECK_SINKS_OFF = CHECK_FRAMES, /* only when an LDR saw the dark floor lit */
    CHECK_MAX_FRAMES
} check_frame_t;

/* What the robot reported for each check frame. */
typedef struct {
    uint8_t shown;                /* CHECK_FRAMES, or CHECK_MAX_FRAMES with CHECK_SINKS_OFF */
    uint8_t lit[CHECK_MAX_FRAMES]; /* bit k: LDR k saw light */
} check_readings_t;

typedef struct {
    uint8_t blind;    /* bit k: LDR k, over the floor, did not see the whole floor lit (a dead LDR, or
                       * dark LEDs all around it: LOC VERIFY tells which, verify.h) */
    uint8_t stuck;    /* bit k: LDR k saw light with the floor dark and the column sinks off: not the
                       * floor's light, and not the room's (the others do not see it): a stuck LDR */
    uint8_t stray;    /* bit k: LDR k saw light with the floor dark, gone with the sinks off: an LED
                       * that stays on (a 74HC574 output stuck HIGH) */
    bool ambient;     /* every LDR that is not blind saw light with the floor dark and the sinks off:
                       * the ambient light rose since calibration */
} check_findings_t;

/* The pattern of a check frame. */
void check_pattern(check_frame_t which, frame_t *pattern);
/* Judge the readings; fix may be NULL (no fix, or none with a heading): then only the floor-wide
 * findings (ambient, stuck, stray) are made, not blind, which needs to know where each LDR is. */
void check_judge(const check_readings_t *r, const est_result_t *fix, const est_ring_t *ring,
                 check_findings_t *out);
/* Any finding that makes the LDR's decode untrustworthy (so it must not be used for a fix). */
uint8_t check_suspect_sensors(const check_findings_t *f);

#endif
