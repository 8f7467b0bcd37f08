/*
 * The ADC, single conversions on demand (ATmega328P datasheet, Atmel-8271, §24 "Analog-to-Digital
 * Converter"): reference AVCC (REFS1:0 = 01, §24.9.1 Table 24-3; the boards tie AREF to a capacitor
 * only), prescaler 128 (§24.4: the ADC clock must be 50..200 kHz for 10-bit resolution; 16 MHz / 128 =
 * 125 kHz), right-adjusted 10-bit results (§24.7: ADC = Vin * 1024 / Vref).
 *
 * Every wait is bounded: a conversion that never ends (impossible on the chip) gives ADC_INVALID.
 */
#ifndef LEDLOC_ADC_H
#define LEDLOC_ADC_H

#include "board.h"

#include <stdint.h>

#define ADC_PRESCALER 128UL
#define ADC_CLOCK_HZ ((unsigned long)(F_CPU) / ADC_PRESCALER)
#define ADC_CLOCK_MIN_HZ 50000UL   /* §24.4 */
#define ADC_CLOCK_MAX_HZ 200000UL  /* §24.4 */
#define ADC_CONVERSION_CLOCKS 13UL /* §24.4 Table 24-1: normal conversion */
#define ADC_FIRST_CONVERSION_CLOCKS 25UL /* §24.4 Table 24-1: first after ADEN (analog init) */
#define ADC_CONVERSION_US ((ADC_CONVERSION_CLOCKS * 1000000UL + ADC_CLOCK_HZ - 1UL) / ADC_CLOCK_HZ)
#define ADC_FIRST_CONVERSION_US ((ADC_FIRST_CONVERSION_CLOCKS * 1000000UL + ADC_CLOCK_HZ - 1UL) / ADC_CLOCK_HZ)
/* A conversion is abandoned after this: ten times the datasheet's first conversion (200 µs at
 * 125 kHz) and above the 168 ADC clocks (1.3 ms) simavr 1.6 takes for one (docs/parts.md). */
#define ADC_CONVERSION_TIMEOUT_US 2000UL
#define ADC_MAX 1023u
#define ADC_INVALID 0xFFFFu
#define ADC_CHANNELS (GPIO_ADC_CHANNEL_MAX + 1u) /* ADC0..ADC7 (ADC6/7: TQFP/QFN packages, §24.1) */

/* Select AVCC and the prescaler, disable the digital input buffers of the given channels
 * (channel_mask bit c = ADCc; §24.9.5 DIDR0, ADC0..5 only — ADC6/7 have none), enable the ADC and
 * discard one conversion: "The first conversion after switching reference voltage source may be
 * inaccurate, and the user is advised to discard this result" (§24.5.2). */
void adc_init(uint8_t channel_mask);

/* §10.10.1: "the ADC should be disabled before entering any sleep mode"; adc_enable() turns it on
 * again (the reference stays selected: the next conversion is a first one, 25 ADC clocks, valid). */
void adc_enable(void);
void adc_disable(void);

/* One conversion of ADC channel 0..7: 0..1023, or ADC_INVALID (timeout, ADC off, bad channel). */
uint16_t adc_read(uint8_t channel);

#endif
