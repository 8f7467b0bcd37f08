/*
 * How long a frame is held before the robot's LDRs are sampled (the scanner's check frames; the robot's
 * fallback when its samples do not prove a frame sooner, robot/decide.h): just long enough
 * for every LDR to reach the right decision, derived at compile time from the board's LDR, optics and
 * display constants (common/ldr_model.h); never a fixed guess.
 *
 * An LDR must decide right whenever its light lies outside the band [T / b, T * b] around the detect
 * threshold T (b = [optics] decision_band), whatever it saw in the frame before. Two worst cases:
 *
 *   darkening: it was as bright as it can be (an LED right under it: on-axis illuminance I / h^2,
 *              G_max = LDR_G_AVG(I / h^2)) and must fall below the threshold conductance when its
 *              light is T / b: t = tau_decay ln((G_max - G_lo) / (G_thr - G_lo)), G_lo = G_AVG(T / b)
 *              (tau_decay bounds the approach from above: it is at least LDR_TAU_AVG_MS);
 *   brightening: it was dark and must rise past the threshold when its light is T * b:
 *              t = tau_avg ln((G_hi - G_off) / (G_hi - G_thr)), G_hi = G_AVG(T * b).
 *
 * The hold is the larger, rounded up to whole milliseconds. rev-a: the darkening case dominates
 * (a saturated LDR, ~650x its threshold conductance, needs ~6.5 tau_decay): ~195 ms. The robot then
 * averages its readings over one refresh period, which only settles them further.
 */
#ifndef LEDLOC_SCANNER_FRAME_HOLD_H
#define LEDLOC_SCANNER_FRAME_HOLD_H

#include "board.h"
#include "ldr_model.h"

/* The LDRs' height above the LEDs: the scanner's header names it after the robot, the robot's own. */
#if defined(BOARD_ROBOT_SENSOR_HEIGHT_MM)
#define FRAME_HOLD_SENSOR_HEIGHT_MM BOARD_ROBOT_SENSOR_HEIGHT_MM
#elif defined(BOARD_SENSOR_HEIGHT_MM)
#define FRAME_HOLD_SENSOR_HEIGHT_MM BOARD_SENSOR_HEIGHT_MM
#endif
#if !defined(BOARD_OPTICS_LED_INTENSITY_CD) || !defined(FRAME_HOLD_SENSOR_HEIGHT_MM) \
    || !defined(BOARD_OPTICS_DECISION_BAND)
#error "the board must give optics led_intensity_cd, decision_band and robot sensor_height_mm"
#endif

#define FRAME_HOLD_MM_PER_M 1000.0
/* Inverse-square law on the beam axis: E = I / d^2 (lx = cd / m^2). */
#define FRAME_HOLD_MAX_ON_LUX                                                                     \
    (BOARD_OPTICS_LED_INTENSITY_CD * FRAME_HOLD_MM_PER_M * FRAME_HOLD_MM_PER_M                     \
     / (FRAME_HOLD_SENSOR_HEIGHT_MM * FRAME_HOLD_SENSOR_HEIGHT_MM))
#define FRAME_HOLD_G_MAX LDR_G_AVG(FRAME_HOLD_MAX_ON_LUX)
#define FRAME_HOLD_G_LO LDR_G_AVG(LDR_THRESHOLD_ON_LUX / BOARD_OPTICS_DECISION_BAND)
#define FRAME_HOLD_G_HI LDR_G_AVG(LDR_THRESHOLD_ON_LUX * BOARD_OPTICS_DECISION_BAND)
#define FRAME_HOLD_TAU_DOWN_MS \
    (BOARD_LDR_TAU_DECAY_MS > LDR_TAU_AVG_MS ? BOARD_LDR_TAU_DECAY_MS : LDR_TAU_AVG_MS)
#define FRAME_HOLD_DARKEN_MS \
    (FRAME_HOLD_TAU_DOWN_MS * __builtin_log((FRAME_HOLD_G_MAX - FRAME_HOLD_G_LO) / (LDR_G_THRESHOLD - FRAME_HOLD_G_LO)))
#define FRAME_HOLD_BRIGHTEN_MS \
    (LDR_TAU_AVG_MS * __builtin_log((FRAME_HOLD_G_HI - LDR_G_OFF) / (FRAME_HOLD_G_HI - LDR_G_THRESHOLD)))
#define FRAME_HOLD_RAW_MS \
    (FRAME_HOLD_DARKEN_MS > FRAME_HOLD_BRIGHTEN_MS ? FRAME_HOLD_DARKEN_MS : FRAME_HOLD_BRIGHTEN_MS)

enum { FRAME_HOLD_MS = (int)FRAME_HOLD_RAW_MS + 1 }; /* rounded up */
_Static_assert(FRAME_HOLD_MAX_ON_LUX > LDR_THRESHOLD_ON_LUX * BOARD_OPTICS_DECISION_BAND,
               "even an LED right under an LDR stays within the decision band: nothing is detectable");
_Static_assert(FRAME_HOLD_MS >= 1 && FRAME_HOLD_MS <= 1000, "frame hold outside 1..1000 ms");

#define FRAME_HOLD_US ((unsigned long)FRAME_HOLD_MS * 1000UL)

#endif
