/* The scanner's pins: compile-time checks of the board description and the power-up state. */
#include "board.h"
#include "pins.h"

/* The data bus feeds the eight D inputs of every 74HC574 (and A0..A2 of the 74HC138). */
#if !defined(BOARD_PIN_BUS_COUNT) || BOARD_PIN_BUS_COUNT != 8
#error "scanner: the board's bus must list exactly 8 pins (D0..D7 of the 74HC574 latches)"
#endif
/* Four latches, one clock each: rows 0-7 / 8-15 x columns 0-7 / 8-15 (docs/architecture.md, rev-a wiring). */
#if !defined(BOARD_PIN_LATCH_CP_COUNT) || BOARD_PIN_LATCH_CP_COUNT != 4
#error "scanner: the board must list exactly 4 latch clocks (latch_cp)"
#endif
#if defined(BOARD_MATRIX_LATCH_COUNT) && BOARD_MATRIX_LATCH_COUNT != BOARD_PIN_LATCH_CP_COUNT
#error "scanner: matrix.latch entries and latch_cp clocks differ in number"
#endif
#if !defined(BOARD_PIN_DECODER_E3) || !defined(BOARD_PIN_RADIO_CSN) || !defined(BOARD_PIN_RADIO_CE)
#error "scanner: the board must name decoder_e3, radio_csn and radio_ce"
#endif

/* SPI is the hardware SPI peripheral: its pins are fixed in silicon (§14.3.1). */
#if defined(BOARD_PIN_SPI_SCK)
_Static_assert(BOARD_PIN_SPI_SCK == GPIO_SPI_SCK, "scanner spi_sck is not the MCU's SCK pin");
#endif
#if defined(BOARD_PIN_SPI_MOSI)
_Static_assert(BOARD_PIN_SPI_MOSI == GPIO_SPI_MOSI, "scanner spi_mosi is not the MCU's MOSI pin");
#endif
#if defined(BOARD_PIN_SPI_MISO)
_Static_assert(BOARD_PIN_SPI_MISO == GPIO_SPI_MISO, "scanner spi_miso is not the MCU's MISO pin");
#endif

/* No pin does two jobs. */
#define SCANNER_PINS_SUM(f)                                                                          \
    (f(BOARD_PIN_BUS_0) + f(BOARD_PIN_BUS_1) + f(BOARD_PIN_BUS_2) + f(BOARD_PIN_BUS_3)             \
     + f(BOARD_PIN_BUS_4) + f(BOARD_PIN_BUS_5) + f(BOARD_PIN_BUS_6) + f(BOARD_PIN_BUS_7)           \
     + f(BOARD_PIN_LATCH_CP_0) + f(BOARD_PIN_LATCH_CP_1) + f(BOARD_PIN_LATCH_CP_2)                 \
     + f(BOARD_PIN_LATCH_CP_3) + f(BOARD_PIN_DECODER_E3) + f(BOARD_PIN_RADIO_CSN)                  \
     + f(BOARD_PIN_RADIO_CE))
#define SCANNER_PINS_OR(f)                                                                         \
    (f(BOARD_PIN_BUS_0) | f(BOARD_PIN_BUS_1) | f(BOARD_PIN_BUS_2) | f(BOARD_PIN_BUS_3)             \
     | f(BOARD_PIN_BUS_4) | f(BOARD_PIN_BUS_5) | f(BOARD_PIN_BUS_6) | f(BOARD_PIN_BUS_7)           \
     | f(BOARD_PIN_LATCH_CP_0) | f(BOARD_PIN_LATCH_CP_1) | f(BOARD_PIN_LATCH_CP_2)                 \
     | f(BOARD_PIN_LATCH_CP_3) | f(BOARD_PIN_DECODER_E3) | f(BOARD_PIN_RADIO_CSN)                  \
     | f(BOARD_PIN_RADIO_CE))
#if defined(BOARD_UART_BAUD)
#define SCANNER_UART_PINS (GPIO_PIN_BIT64(GPIO_USART0_RXD) | GPIO_PIN_BIT64(GPIO_USART0_TXD))
#else
#define SCANNER_UART_PINS 0ULL
#endif
#define SCANNER_SPI_PINS \
    (GPIO_PIN_BIT64(GPIO_SPI_SCK) | GPIO_PIN_BIT64(GPIO_SPI_MOSI) | GPIO_PIN_BIT64(GPIO_SPI_MISO))
_Static_assert(SCANNER_PINS_SUM(GPIO_PIN_BIT64) == SCANNER_PINS_OR(GPIO_PIN_BIT64),
               "scanner: a pin is used twice among bus, latch_cp, decoder_e3, radio_csn, radio_ce");
_Static_assert((SCANNER_PINS_OR(GPIO_PIN_BIT64) & (SCANNER_UART_PINS | SCANNER_SPI_PINS)) == 0,
               "scanner: a bus/latch/decoder/radio pin collides with the UART or SPI pins");

void scanner_pins_init(void)
{
    /* Reset leaves every pin a floating input (§14.2): the latches hold random data with OE tied
     * low, so the decoder enable E3 goes low first — all column sinks off, nothing lit. */
    gpio_output_low(BOARD_PIN_DECODER_E3);

    gpio_output_low(BOARD_PIN_BUS_0);
    gpio_output_low(BOARD_PIN_BUS_1);
    gpio_output_low(BOARD_PIN_BUS_2);
    gpio_output_low(BOARD_PIN_BUS_3);
    gpio_output_low(BOARD_PIN_BUS_4);
    gpio_output_low(BOARD_PIN_BUS_5);
    gpio_output_low(BOARD_PIN_BUS_6);
    gpio_output_low(BOARD_PIN_BUS_7);

    /* A 74HC574 loads on the rising edge of CP: park the clocks low. */
    gpio_output_low(BOARD_PIN_LATCH_CP_0);
    gpio_output_low(BOARD_PIN_LATCH_CP_1);
    gpio_output_low(BOARD_PIN_LATCH_CP_2);
    gpio_output_low(BOARD_PIN_LATCH_CP_3);

    /* nRF24L01: CSN high = no SPI transaction, CE low = standby (no RX/TX). */
    gpio_output_high(BOARD_PIN_RADIO_CSN);
    gpio_output_low(BOARD_PIN_RADIO_CE);
}
