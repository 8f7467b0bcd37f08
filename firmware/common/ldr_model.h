/*
 * The board's LDR and display-duty model as compile-time constants (nothing of it is computed on a
 * board: GCC folds the __builtin_pow/__builtin_log of constants). The robot derives its lit step
 * from it (robot/ldr.c), the scanner the time a frame must be held for the LDRs to decide
 * (common/frame_hold.h). The same model as the emulator's LDR part and docs/parts.md:
 *
 *   R(E) = R10 (E / 10 lx)^-gamma,  G(E) = 1/R(E) + 1/R_dark   (G(0) = 1/R_dark)
 *   counts(G) = 1024 V / AVCC (ATmega328P datasheet §24.7) with the board's divider.
 *
 * The floor multiplexes: an LED is on for duty = 1/decoder_phases of the time (docs/architecture.md). The
 * conductance lags toward G(E) with tau_rise while brightening and tau_decay while darkening; with
 * the refresh period << tau, in the periodic steady state the on and off stretches pull equally:
 *     duty (G_on - G) / tau_rise = (1 - duty) (G - G_off) / tau_decay
 * so the average G is the mean of G_on and G_off weighted by w_on = duty / tau_rise and
 * w_off = (1 - duty) / tau_decay (LDR_G_AVG), and it approaches that mean with the time constant
 * 1 / (w_on + w_off) (LDR_TAU_AVG_MS) while G stays between G_off and G_on.
 */
#ifndef LEDLOC_LDR_MODEL_H
#define LEDLOC_LDR_MODEL_H

#include "board.h"

#include <stdint.h>

#if !defined(BOARD_LDR_R_FIXED_OHM) || !defined(BOARD_LDR_R10_OHM) || !defined(BOARD_LDR_GAMMA) \
    || !defined(BOARD_LDR_R_DARK_OHM) || !defined(BOARD_LDR_TAU_RISE_MS) || !defined(BOARD_LDR_TAU_DECAY_MS)
#error "the board's [robot.ldr] section must give r_fixed_ohm, r10_ohm, gamma, r_dark_ohm, tau_rise_ms, tau_decay_ms"
#endif
#if !defined(BOARD_OPTICS_DETECT_THRESHOLD_LUX) || !defined(BOARD_OPTICS_AMBIENT_LUX) \
    || !defined(BOARD_MATRIX_DECODER_PHASES)
#error "the board must give optics detect_threshold_lux, ambient_lux and matrix decoder_phases"
#endif

/* ---------------------------------------------------------------- divider direction */
#if defined(BOARD_LDR_DIVIDER_LDR_TO_GND) && !defined(BOARD_LDR_DIVIDER_LDR_TO_AVCC)
#define LDR_MORE_LIGHT_IS_HIGHER 0 /* LDR to GND: V = AVCC * R_LDR / (R_LDR + R_fixed) */
#elif defined(BOARD_LDR_DIVIDER_LDR_TO_AVCC) && !defined(BOARD_LDR_DIVIDER_LDR_TO_GND)
#define LDR_MORE_LIGHT_IS_HIGHER 1 /* LDR to AVCC: V = AVCC * R_fixed / (R_LDR + R_fixed) */
#else
#error "the board header must define exactly one BOARD_LDR_DIVIDER_LDR_TO_GND / _LDR_TO_AVCC"
#endif

/* "Shade" of a level: its distance in counts from the rail that no light reads (GND for ldr-to-gnd,
 * 1024 for ldr-to-avcc). With s = R_fixed * G_LDR: shade = 1024 / (1 + s) for both dividers
 * (ldr-to-gnd: V / AVCC = R / (R + R_fixed); ldr-to-avcc: 1 - V / AVCC = R / (R + R_fixed)). */
#define LDR_FULL_SCALE 1024u
static inline uint16_t ldr_shade(uint16_t level)
{
    return LDR_MORE_LIGHT_IS_HIGHER ? (uint16_t)(LDR_FULL_SCALE - level) : level;
}

/* ---------------------------------------------------------------- steady state */
#define LDR_LUX_OF_R10 10.0
#define LDR_ADC_FULL_SCALE 1024.0 /* §24.7: ADC = Vin * 1024 / Vref */
#define LDR_MODEL_G(lux)                                                                         \
    (((lux) > 0.0 ? 1.0 / (BOARD_LDR_R10_OHM * __builtin_pow((lux) / LDR_LUX_OF_R10, -(BOARD_LDR_GAMMA))) \
                  : 0.0)                                                                         \
     + 1.0 / BOARD_LDR_R_DARK_OHM)
#define LDR_MODEL_COUNTS(g)                                                                      \
    (LDR_ADC_FULL_SCALE * (LDR_MORE_LIGHT_IS_HIGHER ? BOARD_LDR_R_FIXED_OHM : 1.0 / (g))         \
     / (1.0 / (g) + BOARD_LDR_R_FIXED_OHM))

/* ---------------------------------------------------------------- under the multiplexed floor */
#define LDR_DUTY (1.0 / BOARD_MATRIX_DECODER_PHASES)
#define LDR_W_ON (LDR_DUTY / BOARD_LDR_TAU_RISE_MS)
#define LDR_W_OFF ((1.0 - LDR_DUTY) / BOARD_LDR_TAU_DECAY_MS)
#define LDR_TAU_AVG_MS (1.0 / (LDR_W_ON + LDR_W_OFF))
#define LDR_G_OFF LDR_MODEL_G(BOARD_OPTICS_AMBIENT_LUX)
/* The average conductance under an LED whose light at the LDR is on_lux while it is on. */
#define LDR_G_AVG(on_lux) \
    ((LDR_W_ON * LDR_MODEL_G(BOARD_OPTICS_AMBIENT_LUX + (on_lux)) + LDR_W_OFF * LDR_G_OFF) / (LDR_W_ON + LDR_W_OFF))
/* The detect threshold is defined on the refresh-average illuminance (board file, [optics]): an LED
 * averaging it is on at threshold / duty. */
#define LDR_THRESHOLD_ON_LUX (BOARD_OPTICS_DETECT_THRESHOLD_LUX / LDR_DUTY)
#define LDR_G_THRESHOLD LDR_G_AVG(LDR_THRESHOLD_ON_LUX)
/* The conductance an LED at the threshold adds, relative to 1 / R_fixed (dimensionless). */
#define LDR_STEP_REL ((LDR_G_THRESHOLD - LDR_G_OFF) * BOARD_LDR_R_FIXED_OHM)

#endif
