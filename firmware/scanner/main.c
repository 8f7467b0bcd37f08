/*
 * Scanner (Arduino UNO): pins to a safe state (display blanked), the LED refresh (Timer2, all off),
 * host UART, the radio (scanner/radio.h: one bring-up try, retried on use), then sleep until input
 * arrives or the next refresh tick, and answer input. Search and localization come in later issues.
 */
#include "board.h"
#include "commands.h"
#include "display.h"
#include "pins.h"
#include "radio.h"
#include "uart.h"
#include "watchdog.h"

#include <avr/interrupt.h>
#include <avr/sleep.h>

#if !defined(BOARD_ROLE_SCANNER)
#error "scanner/main.c must be compiled against the scanner's board header"
#endif
#if !defined(BOARD_UART_BAUD)
#error "scanner: the board must give uart_baud (the host protocol needs the UART)"
#endif

/*
 * Watchdog: system reset mode (§11.9.2 Table 11-1: WDE = 1, WDIE = 0), timeout 16 ms << 5 = 512 ms
 * (Table 11-2). It is kicked by this loop (woken at least every refresh phase) and inside every long
 * wait (radio_stopwatch_wait_until: a frame's hold, ~195 ms on rev-a, and CAL's settling, up to 5 s;
 * the radio's reply polling). What is left between two kicks is bounded work: one radio transmission
 * (NRF24_TX_TIMEOUT_US ~10 ms), a display sync (one refresh, 2 ms), a LOC's search and estimate
 * arithmetic and the lines of one reply queued at 115200 baud (a full 96-byte line: 8.3 ms). Even a
 * whole frame without any kick inside (hold ~195 ms + the exchange's 80 ms radio budget) stays well
 * within 512 ms, which leaves room for the watchdog oscillator's tolerance (§28, 128 kHz typical).
 */
#define SCANNER_WATCHDOG_N 5u

int main(void)
{
    scanner_pins_init();
    display_init(); /* first tick (and first lit E3) one phase period after sei() */
    uart_init();
    scanner_commands_init();
    /* Idle keeps the USART and the refresh timer running: §10.1 Sleep Modes, Table 10-1. The
     * refresh tick wakes the loop every phase; it finds no input and sleeps again. */
    set_sleep_mode(SLEEP_MODE_IDLE);
    sei();
    /* After sei(): the display refreshes during the radio's ~2 ms power-up wait; host input waits in
     * the UART ring meanwhile. */
    radio_init();
    /* MCUSR was read and cleared, and the watchdog stopped, before main (common/watchdog.c). */
    watchdog_set((uint8_t)(_BV(WDE) | WATCHDOG_WDP(SCANNER_WATCHDOG_N)));

    for (;;) {
        watchdog_kick();
        scanner_commands_service();

        /* Sleep only if no byte is waiting. Interrupts are off between the check and the sleep;
         * the instruction after SEI (here SLEEP) always runs before a pending interrupt (§7 AVR CPU
         * Core, "Reset and Interrupt Handling"), so a byte arriving in between wakes the sleep
         * instead of being missed. */
        cli();
        if (!uart_rx_available()) {
            sleep_enable();
            sei();
            sleep_cpu();
            sleep_disable();
        } else {
            sei();
        }
    }
}
