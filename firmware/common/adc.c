/* ADC, single conversions; see adc.h. Sections are the ATmega328P datasheet's (Atmel-8271). */
#include "adc.h"

#include "board.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

_Static_assert(ADC_CLOCK_HZ >= ADC_CLOCK_MIN_HZ && ADC_CLOCK_HZ <= ADC_CLOCK_MAX_HZ,
               "ADC clock out of 50..200 kHz at this F_CPU with prescaler 128");

#define ADC_ADPS_128 (_BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0)) /* §24.9.2 Table 24-5 */
#define ADC_REF_AVCC _BV(REFS0)                             /* §24.9.1 Table 24-3: AVCC, AREF cap */
#define ADC_MUX_MASK 0x0Fu                                  /* §24.9.1 Table 24-4: MUX3:0 */
#define ADC_DIDR0_CHANNELS 6u                               /* §24.9.5: ADC5D..ADC0D */
#define ADC_DIDR0_MASK ((uint8_t)((1u << ADC_DIDR0_CHANNELS) - 1u))

/* The poll loop (LDS ADCSRA, SBRS, 16-bit decrement, branch) takes at least this many cycles. */
#define ADC_POLL_CYCLES_MIN 4UL
#define ADC_POLL_ROUNDS (ADC_CONVERSION_TIMEOUT_US * ((unsigned long)(F_CPU) / 1000000UL) / ADC_POLL_CYCLES_MIN)
_Static_assert(ADC_POLL_ROUNDS >= 1 && ADC_POLL_ROUNDS <= UINT16_MAX, "ADC poll bound must fit 16 bits");

/* The conversion's interrupt only ends the sleep in adc_read (its flag is cleared by running it). */
EMPTY_INTERRUPT(ADC_vect);

void adc_init(uint8_t channel_mask)
{
    ADMUX = ADC_REF_AVCC;                               /* ADLAR = 0: right-adjusted (§24.9.3) */
    DIDR0 = (uint8_t)(DIDR0 | (channel_mask & ADC_DIDR0_MASK));
    adc_enable();
    (void)adc_read(0); /* §24.5.2: discard the first conversion after selecting the reference */
}

void adc_enable(void)
{
    ADCSRA = (uint8_t)(_BV(ADEN) | ADC_ADPS_128); /* no auto trigger, no interrupt */
}

void adc_disable(void)
{
    ADCSRA = (uint8_t)ADC_ADPS_128;
}

uint16_t adc_read(uint8_t channel)
{
    if (channel >= ADC_CHANNELS || !(ADCSRA & _BV(ADEN)))
        return ADC_INVALID;
    /* §24.5: MUX changes take effect at the start of the next conversion; none is running here, so
     * the conversion started below samples the new channel. */
    ADMUX = (uint8_t)(ADC_REF_AVCC | (channel & ADC_MUX_MASK));
    if (SREG & _BV(SREG_I)) {
        /* Idle while it converts (§10.1 Table 10-1: the ADC runs in Idle), woken by its interrupt
         * (§24.9.2 ADIE; or by any other, the poll below takes the rest; a conversion that never
         * ended, impossible on the chip, by the watchdog's at the latest). SEI then SLEEP (§7.7). */
        cli();
        ADCSRA |= (uint8_t)(_BV(ADSC) | _BV(ADIE));
        set_sleep_mode(SLEEP_MODE_IDLE);
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
        ADCSRA &= (uint8_t)~_BV(ADIE);
    } else {
        ADCSRA |= _BV(ADSC); /* §24.9.2: start; ADSC reads 1 until the conversion is complete */
    }
    for (uint16_t rounds = (uint16_t)ADC_POLL_ROUNDS; ADCSRA & _BV(ADSC);) {
        if (--rounds == 0)
            return ADC_INVALID;
    }
    return ADC; /* §24.9.3: ADCL then ADCH (avr-gcc reads the 16-bit ADC register low byte first) */
}
