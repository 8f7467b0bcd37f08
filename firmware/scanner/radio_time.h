/*
 * A microsecond stopwatch for the scanner's radio exchanges (reply timeouts, t_us reports), on
 * Timer/Counter1 running free at F_CPU / RADIO_TIME_PRESCALER (ATmega328P datasheet, Atmel-8271, §16
 * "16-bit Timer/Counter1": normal mode, §16.9.1; clock select §16.11.2 Table 16-5).
 *
 * The overflow interrupt (TOV1, §16.11.8 TIMSK1.TOIE1) counts the counter's periods (RADIO_TIME_WRAP_US,
 * 262 ms at 16 MHz), so a stopwatch is exact however seldom it is read (an exchange that waits for the
 * robot's decision outlasts a period on rev-b). Timer1 belongs to this module.
 */
#ifndef LEDLOC_SCANNER_RADIO_TIME_H
#define LEDLOC_SCANNER_RADIO_TIME_H

#include "board.h"

#include <stdint.h>

#define RADIO_TIME_PRESCALER 64UL /* CS12:0 = 011: 4 µs per count at 16 MHz */
#define RADIO_TIME_COUNTS 65536UL /* 16-bit counter */
#define RADIO_TIME_WRAP_US (RADIO_TIME_COUNTS * RADIO_TIME_PRESCALER / ((unsigned long)(F_CPU) / 1000000UL))

typedef struct {
    uint32_t start; /* the 32-bit count (periods << 16 | TCNT1) at start */
} radio_stopwatch_t;

/* Start Timer1 (idempotent). */
void radio_time_init(void);
void radio_stopwatch_start(radio_stopwatch_t *sw);
/* µs since radio_stopwatch_start (modulo 2^32 counts: 4.8 hours). */
uint32_t radio_stopwatch_us(radio_stopwatch_t *sw);

/* Sleep (idle) until the next interrupt when the display's tick runs (at most a phase period), else
 * return at once: the pause of a polling loop that lets the CPU rest. */
void radio_time_doze(void);

/* Wait until the stopwatch reads `until_us` (asleep as radio_time_wait_us). */
void radio_stopwatch_wait_until(radio_stopwatch_t *sw, uint32_t until_us);

/* Wait `us` microseconds, asleep in idle between interrupts (the display tick wakes it every phase,
 * §10.1 Table 10-1: idle keeps Timer1, Timer2 and the USART running). With interrupts disabled or
 * the display tick not running it busy-waits instead (nothing might wake the sleep). */
void radio_time_wait_us(uint32_t us);

#endif
