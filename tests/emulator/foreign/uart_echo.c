/* A bare avr-gcc program as a user brings it: USART0 set up in avr-libc's documented <util/setbaud.h>
 * order (UBRR0H, UBRR0L, then U2X0), "hello\n" sent, then every byte received echoed. */
#include <avr/io.h>
#include <util/setbaud.h>

static void put(uint8_t c)
{
	loop_until_bit_is_set(UCSR0A, UDRE0);
	UDR0 = c;
}

int main(void)
{
	UBRR0H = UBRRH_VALUE;
	UBRR0L = UBRRL_VALUE;
#if USE_2X
	UCSR0A |= _BV(U2X0);
#else
	UCSR0A &= (uint8_t)~_BV(U2X0);
#endif
	UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
	UCSR0B = _BV(RXEN0) | _BV(TXEN0);
	for (const char *p = "hello\n"; *p; p++)
		put((uint8_t)*p);
	for (;;) {
		loop_until_bit_is_set(UCSR0A, RXC0);
		put(UDR0);
	}
}
