/*
 * Fast frame decisions: the robot samples its LDRs while a frame is shown and decides each one as soon
 * as its samples prove the answer, instead of after a fixed hold (docs/fast-decisions.md; the rules
 * are "predict" then "monotone" of ledloc.reference.decision).
 *
 * The guarantee is the frame hold's (common/frame_hold.h): an LDR whose light lies outside the decision
 * band [T / b, T b] decides right whatever it saw before; inside the band either answer is right.
 *
 * An LDR's conductance G lags towards its target with a time constant between tau_rise and tau_decay,
 * so from the frame's first sample G_1 and its latest G_n, dt apart, the target lies between
 * P(rho) = G_n + (G_n - G_1) rho / (1 - rho), rho = exp(-dt / tau), at the two time constants, widened
 * by z sigma of P (each sample's sigma from its own count: the divider resolves G finely in the dark
 * and coarsely in bright light). Lit when that interval lies above the threshold, dark when below it.
 * And tau-free: falling and below the threshold is dark, rising and above it is lit (G moves
 * monotonically towards its target). Inside the band either answer is right: when the interval lies
 * there and its two ends agree within a sample's sigma, the side of the prediction with the lag's own
 * time constant for the way G moves. So the answer is the hold's wherever the target is clear of the
 * threshold by the noise (decide.c, verdict).
 *
 * Samples: DECIDE_ROUNDS round-robin conversions per LDR (as many as fit in one refresh period on the
 * chip), each sample starting a whole number of refresh periods after the first, so each LDR is
 * converted at the same instants of the display's multiplex in every sample: the samples of one LDR
 * are G at fixed phases of the multiplex, which move monotonically to their periodic steady state. That
 * state differs from the period's mean (on which the band is defined) by the multiplex ripple: the band's
 * edges are narrowed by the most G can fall in one period, 1 - exp(-T / tau_decay) of its excess over
 * dark (DECIDE_RIPPLE).
 *
 * z: each frame takes at most DECIDE_TESTS tests; DECIDE_FALSE_RATE per LDR and frame is shared among
 * them and two one-sided parts each (union bound), z from the Chernoff bound P(N(0,1) > z) <=
 * exp(-z^2 / 2) / 2, so z >= the exact quantile (rev-a: 6.07 for 5.73). A wrong answer has three
 * routes a test (the prediction, the monotone rule, the band), not two: the Chernoff bound's slack
 * covers them, the exact tail at z = 6.07 being 6.4e-10, 3 x 98 tests x 6.4e-10 = 1.9e-7 on rev-a.
 *
 * An LDR still undecided at the hold (FRAME_HOLD_US from the request) is decided as before: one sample
 * (ldr_sample) against the threshold (ldr_lit_bits).
 */
#ifndef LEDLOC_ROBOT_DECIDE_H
#define LEDLOC_ROBOT_DECIDE_H

#include "ldr.h"

#include <stdint.h>

/* The allowed probability of a false decision, per LDR and frame, at the board's noise_max_mv. */
#define DECIDE_FALSE_RATE 1e-6

/* Timer0 (decide.c) counts the time while a frame is decided. */
void decide_init(void);

/* A frame has just been shown: sample and decide. Returns the lit bits (as ldr_lit_bits), raw[] the
 * last sample's levels. */
uint8_t decide_frame(uint16_t raw[LDR_COUNT]);

#endif
