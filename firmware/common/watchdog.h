/*
 * The MCU's reset cause and its watchdog, on both boards. Sections: ATmega328P datasheet (Atmel-8271).
 *
 * Reset cause: MCUSR (§10.9.1) says which reset sources have fired: PORF power-on, EXTRF the RESET
 * pin, BORF brown-out, WDRF watchdog. Its flags stay set until written to zero (only a power-on
 * reset clears the others), and a set WDRF forces WDE on (§10.9.2, §11.9.2 "WDE is overridden by
 * WDRF"): after a watchdog reset the watchdog would run at its shortest timeout (16 ms) and reset
 * the board again before a slow start-up is done. So, first thing at start-up (.init3, before the C
 * runtime clears .bss; avr-libc's get_mcusr idiom, <avr/wdt.h> documentation), watchdog.c copies
 * MCUSR to watchdog_reset_flags(), clears it, and switches the watchdog off; each board then turns
 * it on in the mode it needs.
 *
 * Timeouts (§11.9.2 Table 11-2): the watchdog oscillator runs at 128 kHz; WDP3:0 = n gives
 * 2K << n cycles = 16 ms << n (16 ms .. 8 s).
 */
#ifndef LEDLOC_WATCHDOG_H
#define LEDLOC_WATCHDOG_H

#include <avr/io.h>
#include <avr/wdt.h>
#include <stdint.h>

/* MCUSR as it was at start-up: the reset source(s) of this boot (PORF, EXTRF, BORF, WDRF bits). */
uint8_t watchdog_reset_flags(void);
#define WATCHDOG_RESET_FLAGS ((uint8_t)(_BV(PORF) | _BV(EXTRF) | _BV(BORF) | _BV(WDRF)))

/* Write WDTCSR with the timed sequence (§11.9.2): WDCE and WDE together, then the value within four
 * cycles (two back-to-back STS, interrupts off). value: WDE, WDIE and WDP3:0 bits. Also a kick. */
void watchdog_set(uint8_t value);

/* Restart the watchdog's count (WDR). */
static inline void watchdog_kick(void)
{
    wdt_reset();
}

/* WDP3:0 of a timeout of 16 ms << n (n = 0..9), as WDTCSR bits (WDP3 is bit 5, not bit 3). */
#define WATCHDOG_WDP(n) ((uint8_t)(((n) & 7u) | (((n) & 8u) ? _BV(WDP3) : 0u)))
#define WATCHDOG_MS(n) (16u << (n))

/* The robot's watchdog while its radio is up and idle (robot/main.c): 16 ms << 4 = 256 ms. It is in
 * interrupt-and-reset mode: a hung robot is reset at the second timeout after its last kick, so the
 * scanner knows a hung robot is back (reset) within 2 x this plus its start-up. */
#define WATCHDOG_ROBOT_IDLE_N 4u
#define WATCHDOG_ROBOT_IDLE_MS WATCHDOG_MS(WATCHDOG_ROBOT_IDLE_N)

#endif
