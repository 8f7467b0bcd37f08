/*
 * Fast frame decisions; see decide.h.
 *
 * ATmega328P (Atmel-8271) §15 "8-bit Timer/Counter0 with PWM": Table 15-8 mode 0 (Normal, TOP = 0xFF,
 * TOV0 set at each overflow), Table 15-9 CS02:0 = 011: clkI/O / 64; TIMSK0.TOIE0 enables
 * TIMER0_OVF_vect. Timer0 runs only while a frame is decided (the robot sleeps otherwise).
 */
#include "decide.h"

#include "board.h"
#include "frame_hold.h"
#include "ldr_model.h"
#include "watchdog.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdbool.h>
#include <util/atomic.h>

#if !defined(BOARD_LDR_NOISE_MAX_MV) || !defined(BOARD_AVCC_MV)
#error "robot: the board must give [robot.ldr] noise_max_mv and the AVCC voltage"
#endif

/* ---------------------------------------------------------------- time */

#define DECIDE_PRESCALER 64UL
#define DECIDE_TICK_US (DECIDE_PRESCALER * 1000000UL / (unsigned long)(F_CPU))
_Static_assert(DECIDE_TICK_US * (unsigned long)(F_CPU) == DECIDE_PRESCALER * 1000000UL,
               "decide: F_CPU / 64 must be a whole number of ticks per µs");
/* The refresh period in Timer0 ticks, to 1/256 of a tick: samples a whole number of periods apart
 * fall on the same instants of the multiplex to within a tick (exactly when the period is whole ticks:
 * rev-a 500, rev-b 625). */
#define DECIDE_PERIOD_TICKS_Q8 ((uint32_t)((256.0 * 1000000.0 / BOARD_MATRIX_REFRESH_HZ) / DECIDE_TICK_US + 0.5))
#define DECIDE_HOLD_PERIODS ((uint16_t)((FRAME_HOLD_US + LDR_REFRESH_US - 1UL) / LDR_REFRESH_US))

static volatile uint16_t overflows;

ISR(TIMER0_OVF_vect)
{
    overflows++;
}

/* Ticks since the frame's start (24 bits: 67 s, far above any hold). */
static uint32_t ticks(void)
{
    uint16_t high;
    uint8_t low;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        high = overflows;
        low = TCNT0;
        if ((TIFR0 & _BV(TOV0)) && low != 0xFFu) /* an overflow not yet counted: low is after it */
            high++;
    }
    return ((uint32_t)high << 8) | low;
}

EMPTY_INTERRUPT(TIMER0_COMPA_vect); /* ends the sleep at a sample's first tick */

/* Idle (§10.1: Timer0 and the ADC run) until `period` refresh periods after the start: woken by each
 * overflow, and in the last 256 ticks by compare A at the tick itself (§15.7.1: OCF0A is set when
 * TCNT0 matches OCR0A). The watchdog is kicked: decide_frame's waits end at the hold. */
static void wait_for_period(uint16_t period)
{
    uint32_t until = ((uint32_t)period * DECIDE_PERIOD_TICKS_Q8 + 128u) >> 8;
    set_sleep_mode(SLEEP_MODE_IDLE);
    for (;;) {
        watchdog_kick();
        cli();
        uint32_t now = ticks();
        if (now >= until)
            break;
        if (until - now <= 0xFFu) {
            OCR0A = (uint8_t)until;
            TIFR0 = _BV(OCF0A);
            TIMSK0 |= _BV(OCIE0A);
            if (ticks() >= until) /* passed while it was set */
                break;
        }
        sleep_enable();
        sei(); /* SEI then SLEEP: an interrupt pending at SEI still wakes the sleep (§7.7) */
        sleep_cpu();
        sleep_disable();
    }
    TIMSK0 &= (uint8_t)~_BV(OCIE0A);
    sei();
}

void decide_init(void)
{
    TCCR0B = 0; /* stopped until a frame is decided */
    TIMSK0 = 0;
}

static void clock_start(void)
{
    TCCR0B = 0;
    TCCR0A = 0; /* Table 15-8: normal mode */
    TCNT0 = 0;
    overflows = 0;
    TIFR0 = _BV(TOV0); /* cleared by writing one (§15.9.7) */
    TIMSK0 = _BV(TOIE0);
    TCCR0B = (uint8_t)(_BV(CS01) | _BV(CS00)); /* Table 15-9: clk / 64 */
}

static void clock_stop(void)
{
    TCCR0B = 0;
    TIMSK0 = 0;
}

/* ---------------------------------------------------------------- the board's constants */

/* Rounds per sample: as many as fit in one refresh period on the chip, at least one. */
#define DECIDE_ROUNDS (LDR_REFRESH_US / LDR_ROUND_US >= 1UL ? LDR_REFRESH_US / LDR_ROUND_US : 1UL)
/* Tests a frame can take: one per refresh period of the hold, the first sample's none. */
#define DECIDE_TESTS ((double)DECIDE_HOLD_PERIODS)
#define DECIDE_Z ((float)__builtin_sqrt(2.0 * __builtin_log(DECIDE_TESTS / DECIDE_FALSE_RATE)))

/* One sample's sigma in counts: per conversion the noise and the ADC's floor (1/12 count^2), averaged
 * over the rounds, and the mean's rounding. */
#define DECIDE_NOISE_COUNTS (BOARD_LDR_NOISE_MAX_MV * LDR_ADC_FULL_SCALE / BOARD_AVCC_MV)
#define DECIDE_QUANT_VAR (1.0 / 12.0)
#define DECIDE_COUNT_SIGMA \
    __builtin_sqrt((DECIDE_NOISE_COUNTS * DECIDE_NOISE_COUNTS + DECIDE_QUANT_VAR) / DECIDE_ROUNDS + DECIDE_QUANT_VAR)
/* s = R_fixed G = 1024 / shade - 1, so ds / dshade = 1024 / shade^2 = (s + 1)^2 / 1024. */
#define DECIDE_SIGMA_PER_S1SQ ((float)(DECIDE_COUNT_SIGMA / LDR_ADC_FULL_SCALE))

/* The band's edges as multiples of the threshold's increment over dark (all in conductance, the lit
 * step's currency), narrowed by the multiplex ripple of a sample at fixed phases (decide.h). */
#define DECIDE_INC(on_lux) (LDR_G_AVG(on_lux) - LDR_G_OFF)
#define DECIDE_RIPPLE (1.0 - __builtin_exp(-(double)LDR_REFRESH_US / 1000.0 / BOARD_LDR_TAU_DECAY_MS))
#define DECIDE_LO_REL \
    (DECIDE_INC(LDR_THRESHOLD_ON_LUX / BOARD_OPTICS_DECISION_BAND) / DECIDE_INC(LDR_THRESHOLD_ON_LUX) * (1.0 + DECIDE_RIPPLE))
#define DECIDE_HI_REL \
    (DECIDE_INC(LDR_THRESHOLD_ON_LUX * BOARD_OPTICS_DECISION_BAND) / DECIDE_INC(LDR_THRESHOLD_ON_LUX) * (1.0 - DECIDE_RIPPLE))
_Static_assert(DECIDE_LO_REL < 1.0 && DECIDE_HI_REL > 1.0,
               "decide: the multiplex ripple is wider than the decision band (refresh too slow for the LDR)");

/* rho = exp(-T / tau) over one refresh period, at the two ends of the time-constant range. */
#define DECIDE_TAU_FAST_MS (BOARD_LDR_TAU_RISE_MS < BOARD_LDR_TAU_DECAY_MS ? BOARD_LDR_TAU_RISE_MS : BOARD_LDR_TAU_DECAY_MS)
#define DECIDE_TAU_SLOW_MS (BOARD_LDR_TAU_RISE_MS < BOARD_LDR_TAU_DECAY_MS ? BOARD_LDR_TAU_DECAY_MS : BOARD_LDR_TAU_RISE_MS)
#define DECIDE_RISE_IS_FAST (BOARD_LDR_TAU_RISE_MS < BOARD_LDR_TAU_DECAY_MS)
#define DECIDE_RHO(tau_ms) ((float)__builtin_exp(-(double)LDR_REFRESH_US / 1000.0 / (tau_ms)))
#define DECIDE_Z2 (DECIDE_Z * DECIDE_Z)

/* ---------------------------------------------------------------- one LDR */

typedef struct {
    float lo, thr, hi; /* the edges and the threshold, s = R_fixed G */
    float first, first_var; /* the frame's first sample and its variance */
} decide_ldr_t;

/* s + 1 = 1024 / shade (ldr_model.h), s = R_fixed G. */
static __attribute__((noinline)) float s_plus_one(float shade)
{
    return LDR_ADC_FULL_SCALE / (shade >= 1.0f ? shade : 1.0f);
}

/* s of a level, and its variance: (DECIDE_SIGMA_PER_S1SQ (s + 1)^2)^2. */
static __attribute__((noinline)) float s_of(uint16_t level, float *var)
{
    float x = s_plus_one((float)ldr_shade(level));
    float sigma = DECIDE_SIGMA_PER_S1SQ * x * x;
    *var = sigma * sigma;
    return x - 1.0f;
}

/* x - z sigma > edge (sigma^2 = var), without a square root. */
static __attribute__((noinline)) bool clear_above(float x, float edge, float var)
{
    float d = x - edge;
    return d > 0.0f && d * d > DECIDE_Z2 * var;
}

/* The rules' verdict on one LDR from its first and latest samples: -1 undecided, 0 dark, 1 lit.
 * r[]: rho^n / (1 - rho^n) at the two time constants, n periods between the samples.
 *
 * The answer is the threshold's side whenever the target is proven on one side of it (what the hold
 * would answer: its settled level is the target); where it is not, the band allows either answer once
 * the target is proven inside it and the two predictions agree within a sample's sigma (then the side
 * of the prediction with the time constant of the way G moves: the target is within the noise of the
 * threshold, where the hold's answer is the noise's). Proving only "above the lower edge" would be enough for the guarantee, and
 * faster, but it answers "lit" for an LDR rising towards a target between the lower edge and the
 * threshold, where the hold answers "dark": after a step of the room's light the check frames, which
 * keep the hold, then disagree with the search about the same light (tests/faults/test_fault_runs.py,
 * the ambient step: ERR NOFIX instead of a fix or ERR AMBIENT). */
static __attribute__((noinline)) int8_t verdict(const decide_ldr_t *d, float s, float var, const float r[2])
{
    float diff = s - d->first;
    bool above = true, below = true;
    float p[2], v[2];
    for (uint8_t i = 0; i < 2u; i++) { /* the target lies between the two predictions, +- z sigma */
        p[i] = s + diff * r[i];
        float a = 1.0f + r[i];
        v[i] = var * a * a + d->first_var * r[i] * r[i];
        above = above && clear_above(p[i], d->thr, v[i]);
        below = below && clear_above(d->thr, p[i], v[i]);
    }
    if (above || below)
        return above;
    /* tau-free: G moves monotonically towards the target, so it lies beyond the latest sample */
    float slope_var = var + d->first_var;
    if (clear_above(d->first, s, slope_var) && clear_above(d->thr, s, var)) /* falling, below */
        return 0;
    if (clear_above(s, d->first, slope_var) && clear_above(s, d->thr, var)) /* rising, above */
        return 1;
    /* inside the band, the two predictions within one sample's sigma of each other (the time constant
     * no longer matters): as near the threshold as the noise lets the hold's answer be: its side (one
     * sigma, not z: with z the noise-free bench's answers differed from the hold's in 39 of 100 fixes,
     * with one in 7, at 3 % more time) */
    float spread = p[1] - p[0];
    if (spread * spread > var)
        return -1;
    for (uint8_t i = 0; i < 2u; i++)
        if (!clear_above(p[i], d->lo, v[i]) || !clear_above(d->hi, p[i], v[i]))
            return -1; /* not proven inside the band */
    /* the side of the prediction with the lag's own time constant for the way G moves (exact under
     * light that stays the same in every phase, as the hold's settled level would be reached) */
    return p[(diff > 0.0f) == DECIDE_RISE_IS_FAST ? 0 : 1] >= d->thr;
}

/* x^n by squaring (n <= the hold's periods: a few multiplications). */
static float power(float x, uint16_t n)
{
    float y = 1.0f;
    for (; n; n >>= 1, x *= x)
        if (n & 1u)
            y *= x;
    return y;
}

static __attribute__((noinline)) float r_of(float rho, uint16_t n)
{
    float q = power(rho, n);
    return q / (1.0f - q);
}

/* ---------------------------------------------------------------- a frame */

uint8_t decide_frame(uint16_t raw[LDR_COUNT])
{
    decide_ldr_t ldr[LDR_COUNT];
    uint8_t pending = 0, lit = 0;
    for (uint8_t k = 0; k < LDR_COUNT; k++) {
        uint16_t dark = ldr_dark(k), lit_at = ldr_lit_at(k);
        if (dark == RADIO_RAW_INVALID || lit_at == 0)
            continue; /* never lit (ldr_lit_bits) */
        /* the threshold ldr_lit_bits decides by (between the shades lit_at and lit_at + 1), and the
         * band's edges about it: the same calibration, the same step */
        float s_dark = s_plus_one((float)ldr_shade(dark)) - 1.0f;
        float thr = s_plus_one((float)lit_at + 0.5f) - 1.0f;
        ldr[k].lo = s_dark + (thr - s_dark) * (float)DECIDE_LO_REL;
        ldr[k].thr = thr;
        ldr[k].hi = s_dark + (thr - s_dark) * (float)DECIDE_HI_REL;
        pending |= (uint8_t)(1u << k);
    }

    clock_start();
    uint16_t period = 0;
    bool first = true;
    while (pending && period < DECIDE_HOLD_PERIODS) {
        wait_for_period(period);
        ldr_sample_rounds(raw, (uint8_t)DECIDE_ROUNDS);
        float r[2] = { 0.0f, 0.0f };
        if (!first) {
            r[0] = r_of(DECIDE_RHO(DECIDE_TAU_FAST_MS), period);
            r[1] = r_of(DECIDE_RHO(DECIDE_TAU_SLOW_MS), period);
        }
        for (uint8_t k = 0; k < LDR_COUNT; k++) {
            uint8_t bit = (uint8_t)(1u << k);
            if (!(pending & bit))
                continue;
            if (raw[k] == RADIO_RAW_INVALID) { /* never lit */
                pending &= (uint8_t)~bit;
                continue;
            }
            float var;
            float s = s_of(raw[k], &var);
            if (first) {
                ldr[k].first = s;
                ldr[k].first_var = var;
                continue;
            }
            int8_t v = verdict(&ldr[k], s, var, r);
            if (v >= 0) {
                pending &= (uint8_t)~bit;
                if (v)
                    lit |= bit;
            }
        }
        first = false;
        /* the next sample at the next whole period from the first (the same multiplex phases) */
        period = (uint16_t)((ticks() << 8) / DECIDE_PERIOD_TICKS_Q8 + 1u);
    }
    if (pending) { /* the hold's fallback: today's decision */
        wait_for_period((uint16_t)DECIDE_HOLD_PERIODS);
        ldr_sample(raw);
        lit |= (uint8_t)(ldr_lit_bits(raw) & pending);
    }
    clock_stop();
    return lit;
}
