/* The radio stopwatch on Timer1; see radio_time.h. Sections: ATmega328P datasheet (Atmel-8271). */
#include "radio_time.h"

#include "board.h"
#include "watchdog.h"

#include <stdbool.h>

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <util/atomic.h>

_Static_assert((unsigned long)(F_CPU) % 1000000UL == 0, "radio_time: F_CPU must be a whole number of MHz");
_Static_assert((RADIO_TIME_PRESCALER * 1000000UL) % (unsigned long)(F_CPU) == 0,
               "radio_time: a timer count must be a whole number of microseconds");
#define RADIO_TIME_US_PER_COUNT ((RADIO_TIME_PRESCALER * 1000000UL) / (unsigned long)(F_CPU))
#define RADIO_TIME_CS ((uint8_t)(_BV(CS11) | _BV(CS10))) /* §16.11.2 Table 16-5: clk/64 */
_Static_assert(RADIO_TIME_PRESCALER == 64UL, "RADIO_TIME_CS selects clk/64");

static volatile uint16_t periods; /* Timer1 overflows since radio_time_init */

ISR(TIMER1_OVF_vect)
{
    periods++;
}

void radio_time_init(void)
{
    TCCR1A = 0;             /* §16.11.1: normal port operation, WGM11:10 = 00 */
    TCCR1C = 0;
    TIFR1 = _BV(TOV1);      /* §16.11.9: cleared by writing one */
    TIMSK1 = _BV(TOIE1);    /* §16.11.8: the overflow interrupt only */
    TCCR1B = RADIO_TIME_CS; /* WGM13:12 = 00 -> mode 0 normal (Table 16-4): counts 0..0xFFFF, wraps */
}

/* periods << 16 | TCNT1. §16.3: reading TCNT1L latches TCNT1H into TEMP (avr-gcc reads the low byte
 * first); interrupts are off meanwhile, so no ISR uses TEMP in between, and an overflow that has
 * happened but not been counted yet (TOV1 set) is counted here when the count read is after it. */
static uint32_t counts(void)
{
    uint16_t high, low;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        low = TCNT1;
        high = periods;
        if ((TIFR1 & _BV(TOV1)) && low < 0x8000u)
            high++;
    }
    return ((uint32_t)high << 16) | low;
}

void radio_stopwatch_start(radio_stopwatch_t *sw)
{
    sw->start = counts();
}

uint32_t radio_stopwatch_us(radio_stopwatch_t *sw)
{
    return (counts() - sw->start) * RADIO_TIME_US_PER_COUNT;
}

void radio_time_doze(void)
{
    /* Sleep only with a periodic wake source: the display tick (Timer2 compare A, §18.11.6), which
     * comes at least every phase period, far more often than the stopwatch's period. */
    if (!(SREG & _BV(SREG_I)) || !(TIMSK2 & _BV(OCIE2A)))
        return;
    /* SEI then SLEEP: an interrupt pending at SEI still wakes the sleep (§7.7). */
    cli();
    set_sleep_mode(SLEEP_MODE_IDLE);
    sleep_enable();
    sei();
    sleep_cpu();
    sleep_disable();
}

void radio_stopwatch_wait_until(radio_stopwatch_t *sw, uint32_t until_us)
{
    while (radio_stopwatch_us(sw) < until_us) {
        watchdog_kick(); /* a long wait is progress (scanner/main.c: the watchdog) */
        radio_time_doze();
    }
}

void radio_time_wait_us(uint32_t us)
{
    radio_stopwatch_t sw;
    radio_stopwatch_start(&sw);
    radio_stopwatch_wait_until(&sw, us);
}
