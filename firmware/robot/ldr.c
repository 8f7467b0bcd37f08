/*
 * LDR sampling, dark calibration and the lit decision; see ldr.h.
 *
 * ATmega328P (Atmel-8271): §24 ADC through common/adc.h. On discarding conversions: a mux change
 * needs no dummy conversion here. §24.5 applies a new MUX at the start of the next conversion, and
 * §24.6.1 says the sample-and-hold settles within the sampling time for sources of about 10 kΩ or
 * less; the divider's source impedance is R_fixed || R_LDR <= R_fixed, checked below against that.
 * (The one conversion that is discarded is the first after selecting the reference, §24.5.2, in
 * adc_init.)
 */
#include "ldr.h"

#include "adc.h"
#include "board.h"
#include "ldr_model.h"
#include "radio_proto.h"

#include <stdbool.h>

/* The lit step in Q12 (common/ldr_model.h LDR_STEP_REL): R_fixed times the conductance an LED adds at
 * the detect threshold, in the board's model. */
#if !defined(BOARD_MATRIX_REFRESH_HZ)
#error "robot: the board must give matrix refresh_hz"
#endif
#define LDR_STEP_Q12_ONE 4096.0
enum { LDR_MODEL_DARK_COUNTS = (int)(LDR_MODEL_COUNTS(LDR_G_OFF) + 0.5) };
#define LDR_DEFAULT_STEP ((long)(LDR_STEP_REL * LDR_STEP_Q12_ONE + 0.5)) /* long: may exceed int16 */
_Static_assert(LDR_MODEL_DARK_COUNTS >= 0 && LDR_MODEL_DARK_COUNTS <= (int)ADC_MAX, "LDR model: dark level");
_Static_assert(LDR_DEFAULT_STEP >= 1L && LDR_DEFAULT_STEP <= (long)UINT16_MAX,
               "LDR model: the detect threshold's conductance step does not fit Q12 in 16 bits");

/* The largest shade that is lit: the shade of (dark's s) + step. From shade = 1024 / (1 + s):
 * shade_thr = 1024 d / (1024 + step_rel d) = (d << 22) / (2^22 + step_q12 d), d = dark's shade; the
 * numerator stays below 2^32 for d <= 1023. */
static uint16_t lit_shade(uint16_t dark_level, uint16_t step_q12)
{
    uint32_t d = ldr_shade(dark_level);
    return (uint16_t)((d << 22) / ((1ul << 22) + (uint32_t)step_q12 * d));
}

/* §24.6.1: the ADC is optimised for source impedances of about 10 kΩ or less. */
#define LDR_ADC_SOURCE_MAX_OHM 10000.0
enum { LDR_DIVIDER_IMPEDANCE_OK = BOARD_LDR_R_FIXED_OHM <= LDR_ADC_SOURCE_MAX_OHM };
_Static_assert(LDR_DIVIDER_IMPEDANCE_OK,
               "robot: r_fixed_ohm above 10 kOhm: the ADC needs a settling conversion after each mux change");

/* ---------------------------------------------------------------- sampling plan */

static const uint8_t ldr_channel[LDR_COUNT] = BOARD_ADC_LDR_CHANNELS;

/* Enough rounds (ldr.h) to span one refresh period of the floor. */
#define LDR_SAMPLE_ROUNDS ((LDR_REFRESH_US + LDR_ROUND_US - 1UL) / LDR_ROUND_US)
/* The dark reference averages twice as long (the floor is off: only noise to average). */
#define LDR_CAL_ROUNDS (2UL * LDR_SAMPLE_ROUNDS)
#define LDR_ROUNDS_MAX 16UL
_Static_assert(LDR_SAMPLE_ROUNDS >= 1 && LDR_CAL_ROUNDS <= LDR_ROUNDS_MAX, "robot: LDR sampling rounds");
_Static_assert(LDR_ROUNDS_MAX * ADC_MAX <= UINT16_MAX, "robot: LDR sums must fit 16 bits");
#if defined(BOARD_RADIO_REPLY_TIMEOUT_MS)
/* The scanner waits BOARD_RADIO_REPLY_TIMEOUT_MS per request: sampling must take well under half. */
_Static_assert(ADC_FIRST_CONVERSION_US + LDR_CAL_ROUNDS * LDR_ROUND_US < BOARD_RADIO_REPLY_TIMEOUT_MS * 1000UL / 2UL,
               "robot: LDR sampling too slow for the scanner's reply timeout");
#endif

static uint16_t dark[LDR_COUNT];
static uint16_t lit_at[LDR_COUNT]; /* lit when the shade is at most this (from dark and step) */
static uint16_t step;
static uint8_t cal_state;

static void set_thresholds(void)
{
    for (uint8_t k = 0; k < LDR_COUNT; k++)
        lit_at[k] = dark[k] == RADIO_RAW_INVALID ? 0 : lit_shade(dark[k], step);
}

void ldr_init(void)
{
    uint8_t mask = 0;
    for (uint8_t k = 0; k < LDR_COUNT; k++) {
        mask |= (uint8_t)(1u << ldr_channel[k]);
        dark[k] = LDR_MODEL_DARK_COUNTS;
    }
    step = LDR_DEFAULT_STEP;
    set_thresholds();
    cal_state = 0;
    adc_init(mask);
    adc_disable(); /* on only while sampling */
}

void ldr_sample_rounds(uint16_t out[LDR_COUNT], uint8_t rounds)
{
    uint16_t sum[LDR_COUNT] = { 0 };
    bool bad[LDR_COUNT] = { false };

    adc_enable();
    for (uint8_t r = 0; r < rounds; r++) {
        for (uint8_t k = 0; k < LDR_COUNT; k++) {
            uint16_t v = adc_read(ldr_channel[k]);
            if (v == ADC_INVALID)
                bad[k] = true;
            else
                sum[k] = (uint16_t)(sum[k] + v);
        }
    }
    adc_disable();
    for (uint8_t k = 0; k < LDR_COUNT; k++)
        out[k] = bad[k] ? RADIO_RAW_INVALID : (uint16_t)((sum[k] + rounds / 2u) / rounds);
}

void ldr_sample(uint16_t raw[LDR_COUNT])
{
    ldr_sample_rounds(raw, (uint8_t)LDR_SAMPLE_ROUNDS);
}

uint8_t ldr_lit_bits(const uint16_t raw[LDR_COUNT])
{
    uint8_t bits = 0;
    for (uint8_t k = 0; k < LDR_COUNT; k++) {
        if (raw[k] == RADIO_RAW_INVALID || dark[k] == RADIO_RAW_INVALID)
            continue;
        if (ldr_shade(raw[k]) <= lit_at[k])
            bits |= (uint8_t)(1u << k);
    }
    return bits;
}

void ldr_calibrate(uint16_t new_step)
{
    ldr_sample_rounds(dark, (uint8_t)LDR_CAL_ROUNDS);
    step = new_step != 0 ? new_step : (uint16_t)LDR_DEFAULT_STEP;
    cal_state = (uint8_t)(RADIO_CAL_CALIBRATED | (new_step != 0 ? RADIO_CAL_STEP_SET : 0u));
    set_thresholds();
}

uint8_t ldr_cal_state(void)
{
    return cal_state;
}

uint16_t ldr_step(void)
{
    return step;
}

uint16_t ldr_dark(uint8_t k)
{
    return k < LDR_COUNT ? dark[k] : 0;
}

uint16_t ldr_lit_at(uint8_t k)
{
    return k < LDR_COUNT ? lit_at[k] : 0;
}
