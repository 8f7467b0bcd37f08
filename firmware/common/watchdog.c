/* The reset cause and the watchdog; see watchdog.h. */
#include "watchdog.h"

#include <avr/interrupt.h>

/* In .noinit: the C runtime's .bss clearing (.init4) runs after .init3 and must not erase it. */
static uint8_t reset_flags __attribute__((section(".noinit")));

/* .init3: after the stack and the zero register are set up (.init2), before any C code. Naked and in
 * an init section: it falls through into the next one, as avr-libc's get_mcusr example does. */
void watchdog_boot(void) __attribute__((naked, used, section(".init3")));
void watchdog_boot(void)
{
    reset_flags = MCUSR;
    MCUSR = 0; /* WDRF first: while it is set, WDE cannot be cleared (§11.9.2) */
    wdt_disable();
}

uint8_t watchdog_reset_flags(void)
{
    return (uint8_t)(reset_flags & WATCHDOG_RESET_FLAGS);
}

void watchdog_set(uint8_t value)
{
    uint8_t sreg = SREG;
    cli();
    wdt_reset();
    __asm__ __volatile__("sts %0, %1" "\n\t"
                         "sts %0, %2" "\n\t"
                         :
                         : "n"(_SFR_MEM_ADDR(WDTCSR)), "r"((uint8_t)(_BV(WDCE) | _BV(WDE))), "r"(value)
                         : "memory");
    SREG = sreg;
}
