/*
 * The robot's light sensors: LDR k on ADC channel BOARD_ADC_LDR_k, each in a divider with
 * BOARD_LDR_R_FIXED_OHM; sampling, the dark calibration and the lit decision.
 *
 * Direction. With BOARD_LDR_DIVIDER_LDR_TO_GND (rev-a: LDR to GND, fixed resistor to AVCC) more light
 * means a lower resistance and so *lower* counts; with BOARD_LDR_DIVIDER_LDR_TO_AVCC it means *higher*
 * counts. Both are handled by one formula on the level's "shade", its distance from the rail that no
 * light reads (ldr.c).
 *
 * Lit decision: in conductance, where light adds. LDR k is lit when its conductance lies at least
 * step / 4096 / R_fixed above its dark reference's (computed from counts and R_fixed exactly, as a
 * per-LDR count threshold set at calibration; no floating point on the robot):
 *   dark_k  measured by ldr_calibrate() (the mean of LDR_CAL_ROUNDS readings with the floor off);
 *           before any calibration, LDR_MODEL_DARK_COUNTS: the board model's level at the board's
 *           ambient light.
 *   step    from CALIBRATE if non-zero, else LDR_DEFAULT_STEP: R_fixed times the conductance an LED
 *           adds whose light averages the board's detect threshold (BOARD_OPTICS_DETECT_THRESHOLD_LUX)
 *           while the floor multiplexes (common/ldr_model.h LDR_STEP_REL), in Q12.
 * A step in conductance, unlike a fixed distance in counts, asks the same of the LEDs under ambient
 * light as in the dark (docs/radio-protocol.md "Calibration" has the numbers).
 */
#ifndef LEDLOC_ROBOT_LDR_H
#define LEDLOC_ROBOT_LDR_H

#include "adc.h"
#include "board.h"
#include "radio_proto.h"

#include <stdint.h>

#if !defined(BOARD_ADC_LDR_COUNT) || !defined(BOARD_ADC_LDR_CHANNELS)
#error "robot: the board must list the ldr ADC inputs"
#endif
#define LDR_COUNT BOARD_ADC_LDR_COUNT
_Static_assert(LDR_COUNT >= 1 && LDR_COUNT <= RADIO_MAX_SENSORS, "robot: 1..8 LDRs (one lit bit each)");

/* One round converts every LDR once (round robin, ADC_CONVERSION_US each on the chip); the floor's
 * refresh period, the time in which every LED of a frame has been lit once. */
#define LDR_ROUND_US ((unsigned long)LDR_COUNT * ADC_CONVERSION_US)
#define LDR_REFRESH_US (1000000UL / BOARD_MATRIX_REFRESH_HZ)

/* Pins, ADC (AVCC reference, prescaler 128) and the uncalibrated defaults. */
void ldr_init(void);

/* Sample every LDR: the mean of LDR_SAMPLE_ROUNDS round-robin conversions each, which spans at least
 * one refresh period of the floor (the LED multiplexing ripple averages out). raw[k] is 0..1023 or
 * RADIO_RAW_INVALID. Turns the ADC on and off again (§10.10.1: an enabled ADC draws current in every
 * sleep mode; the robot's power-down finds it off, and adc_read idles only while it converts). */
void ldr_sample(uint16_t raw[LDR_COUNT]);

/* The mean of `rounds` (1..16) round-robin conversions per LDR, as ldr_sample. */
void ldr_sample_rounds(uint16_t raw[LDR_COUNT], uint8_t rounds);

/* Bit k set: LDR k is lit (invalid levels are never lit). */
uint8_t ldr_lit_bits(const uint16_t raw[LDR_COUNT]);

/* Take the dark reference now (the floor must be off) and set the lit step (0 = LDR_DEFAULT_STEP). */
void ldr_calibrate(uint16_t step);

uint8_t ldr_cal_state(void);          /* RADIO_CAL_* */
uint16_t ldr_step(void);              /* the lit step, Q12 of 1 / R_fixed */
uint16_t ldr_dark(uint8_t k);         /* dark reference of LDR k */
uint16_t ldr_lit_at(uint8_t k);       /* the largest shade LDR k is lit at (ldr_lit_bits; 0: never) */

#endif
