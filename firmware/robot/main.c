/*
 * Robot (Arduino Nano): the radio's PRX. Pins to a safe state, the LDRs' ADC, the servo pins low, the
 * nRF24L01+ in RX on the robot's address (link.c), then sleep in power-down until the radio's IRQ line
 * (INT0) goes low; then read the request, sample the LDRs or drive the wheels (servo.c) and answer
 * (link.c), and sleep again — in idle mode while the wheels are driven (Timer1 makes their pulses).
 *
 * INT0 is level-triggered, not edge-triggered: in power-down the I/O clock is stopped, and only a
 * LOW LEVEL on INT0/INT1 (or a pin change) can wake the MCU — edge detection needs the I/O clock
 * (§13 External Interrupts; §10.1 Table 10-1, note: "For INT1 and INT0, only level interrupt").
 * The nRF24L01's IRQ is active low and stays low until its STATUS flags are cleared, which suits a
 * level interrupt: the ISR masks INT0 (otherwise it would re-enter while the line is low), and the
 * main loop unmasks it after servicing the radio. The main loop also looks at the pin itself before
 * sleeping, so nothing depends on whether the interrupt re-fires while the line is still low
 * (simavr re-fires it only with its "strict level triggering", on by default in 1.6).
 *
 * The watchdog runs in interrupt-and-reset mode (§11.8, §11.9.2 Table 11-1: WDE = 1, WDIE = 1): its
 * first timeout is an interrupt (the hardware clears WDIE), which wakes the robot from power-down;
 * the main loop then kicks it and sets WDIE again before it sleeps. A robot whose main loop hangs
 * never does, and the second timeout resets it. So an idle robot is never reset needlessly: it is
 * woken once per period (WATCHDOG_ROBOT_IDLE_MS, 256 ms) for a few µs, a negligible cost next to
 * its sleep. The longest legitimate stretch between two kicks is one service of the radio (an
 * exchange: ~5 ms of ADC conversions plus one bounded transmission, NRF24_TX_TIMEOUT ~10 ms) or
 * one bring-up (~2 ms), far below even the shortest period used (16 ms: the interrupt comes at the
 * first timeout, the reset only at the second).
 *
 * The same watchdog interrupt paces what needs waiting in power-down: a radio that does not answer
 * (not fitted, still in its 100 ms power-on reset, or dead) is retried every ROBOT_RETRY_FAST_WDP
 * period for the first ROBOT_RETRY_FAST_TRIES tries (covering the chip's power-on reset), then every
 * ROBOT_RETRY_SLOW_WDP period. Each try costs a few SPI bytes, so the robot still sleeps nearly all
 * the time.
 *
 * The nRF24L01+ leaves its power-on reset 100 ms after it is powered (PS §6.1.1); SPI access before
 * that is undefined. The robot does not wait that long at boot (the MCU itself starts tens of ms
 * after power-up, and the link should be up as soon as the chip is): it configures the chip at once,
 * verifies every register by read-back, and once, ROBOT_POR_RECHECK_WDP after that, checks again
 * (nrf24_alive) and starts over if the chip has lost its configuration at the end of its reset.
 */
#include "board.h"
#include "decide.h"
#include "host.h"
#include "ldr.h"
#include "link.h"
#include "nrf24.h"
#include "pose.h"
#include "servo.h"
#include "uart.h"
#include "watchdog.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdbool.h>
#include <stdint.h>

#if !defined(BOARD_ROLE_ROBOT)
#error "robot/main.c must be compiled against the robot's board header"
#endif
#if !defined(BOARD_PIN_RADIO_IRQ) || !defined(BOARD_PIN_RADIO_CSN) || !defined(BOARD_PIN_RADIO_CE)
#error "robot: the board must name radio_irq, radio_csn and radio_ce"
#endif

_Static_assert(BOARD_PIN_RADIO_IRQ == GPIO_INT0_PIN,
               "robot radio_irq must be the INT0 pin (PD2 on the ATmega328P): it wakes the robot "
               "from power-down");
_Static_assert(GPIO_PIN_BIT64(BOARD_PIN_RADIO_IRQ) + GPIO_PIN_BIT64(BOARD_PIN_RADIO_CSN)
                       + GPIO_PIN_BIT64(BOARD_PIN_RADIO_CE)
                   == (GPIO_PIN_BIT64(BOARD_PIN_RADIO_IRQ) | GPIO_PIN_BIT64(BOARD_PIN_RADIO_CSN)
                       | GPIO_PIN_BIT64(BOARD_PIN_RADIO_CE)),
               "robot: radio_irq, radio_csn and radio_ce must be three different pins");
#if defined(BOARD_PIN_SPI_SCK)
_Static_assert(BOARD_PIN_SPI_SCK == GPIO_SPI_SCK, "robot spi_sck is not the MCU's SCK pin");
#endif
#if defined(BOARD_PIN_SPI_MOSI)
_Static_assert(BOARD_PIN_SPI_MOSI == GPIO_SPI_MOSI, "robot spi_mosi is not the MCU's MOSI pin");
#endif
#if defined(BOARD_PIN_SPI_MISO)
_Static_assert(BOARD_PIN_SPI_MISO == GPIO_SPI_MISO, "robot spi_miso is not the MCU's MISO pin");
#endif

/* One LDR per ADC input listed in the board file, each on a different ADC channel that exists. */
#if !defined(BOARD_ADC_LDR_COUNT) || !defined(BOARD_SENSOR_COUNT)
#error "robot: the board must list the ldr ADC inputs and sensor_count"
#endif
#if BOARD_ADC_LDR_COUNT != BOARD_SENSOR_COUNT
#error "robot: sensor_count differs from the number of ldr inputs"
#endif
#if BOARD_ADC_LDR_COUNT < 1 || BOARD_ADC_LDR_COUNT > GPIO_ADC_CHANNEL_MAX + 1
#error "robot: the MCU has ADC channels 0..GPIO_ADC_CHANNEL_MAX only"
#endif
#define ROBOT_LDR_CHANNELS ((const unsigned char[])BOARD_ADC_LDR_CHANNELS)
_Static_assert(sizeof ROBOT_LDR_CHANNELS == BOARD_ADC_LDR_COUNT,
               "robot: BOARD_ADC_LDR_CHANNELS and BOARD_ADC_LDR_COUNT disagree");
/* Channel k's bit if LDR k exists (0 otherwise); all in range and distinct <=> sum == OR. */
#define ROBOT_LDR_BIT(k) (BOARD_ADC_LDR_COUNT > (k) ? 1ul << ROBOT_LDR_CH_##k : 0ul)
#if defined(BOARD_ADC_LDR_0)
#define ROBOT_LDR_CH_0 BOARD_ADC_LDR_0
#else
#define ROBOT_LDR_CH_0 0
#endif
#if defined(BOARD_ADC_LDR_1)
#define ROBOT_LDR_CH_1 BOARD_ADC_LDR_1
#else
#define ROBOT_LDR_CH_1 0
#endif
#if defined(BOARD_ADC_LDR_2)
#define ROBOT_LDR_CH_2 BOARD_ADC_LDR_2
#else
#define ROBOT_LDR_CH_2 0
#endif
#if defined(BOARD_ADC_LDR_3)
#define ROBOT_LDR_CH_3 BOARD_ADC_LDR_3
#else
#define ROBOT_LDR_CH_3 0
#endif
#if defined(BOARD_ADC_LDR_4)
#define ROBOT_LDR_CH_4 BOARD_ADC_LDR_4
#else
#define ROBOT_LDR_CH_4 0
#endif
#if defined(BOARD_ADC_LDR_5)
#define ROBOT_LDR_CH_5 BOARD_ADC_LDR_5
#else
#define ROBOT_LDR_CH_5 0
#endif
#if defined(BOARD_ADC_LDR_6)
#define ROBOT_LDR_CH_6 BOARD_ADC_LDR_6
#else
#define ROBOT_LDR_CH_6 0
#endif
#if defined(BOARD_ADC_LDR_7)
#define ROBOT_LDR_CH_7 BOARD_ADC_LDR_7
#else
#define ROBOT_LDR_CH_7 0
#endif
#if ROBOT_LDR_CH_0 > GPIO_ADC_CHANNEL_MAX || ROBOT_LDR_CH_1 > GPIO_ADC_CHANNEL_MAX \
    || ROBOT_LDR_CH_2 > GPIO_ADC_CHANNEL_MAX || ROBOT_LDR_CH_3 > GPIO_ADC_CHANNEL_MAX \
    || ROBOT_LDR_CH_4 > GPIO_ADC_CHANNEL_MAX || ROBOT_LDR_CH_5 > GPIO_ADC_CHANNEL_MAX \
    || ROBOT_LDR_CH_6 > GPIO_ADC_CHANNEL_MAX || ROBOT_LDR_CH_7 > GPIO_ADC_CHANNEL_MAX
#error "robot: an ldr input is not an ADC channel of this MCU"
#endif
#define ROBOT_LDR_SUM (ROBOT_LDR_BIT(0) + ROBOT_LDR_BIT(1) + ROBOT_LDR_BIT(2) + ROBOT_LDR_BIT(3) \
                       + ROBOT_LDR_BIT(4) + ROBOT_LDR_BIT(5) + ROBOT_LDR_BIT(6) + ROBOT_LDR_BIT(7))
#define ROBOT_LDR_OR  (ROBOT_LDR_BIT(0) | ROBOT_LDR_BIT(1) | ROBOT_LDR_BIT(2) | ROBOT_LDR_BIT(3) \
                       | ROBOT_LDR_BIT(4) | ROBOT_LDR_BIT(5) | ROBOT_LDR_BIT(6) | ROBOT_LDR_BIT(7))
_Static_assert(ROBOT_LDR_SUM == ROBOT_LDR_OR, "robot: two LDRs on the same ADC channel");


/* §13.2.1 EICRA: ISC01:ISC00 = 00 -> "the low level of INT0 generates an interrupt request". */
#define INT0_SENSE_MASK      (_BV(ISC01) | _BV(ISC00))
#define INT0_SENSE_LOW_LEVEL 0

/* §11.9.2 Table 11-2, watchdog prescaler WDP3:0 on the 128 kHz watchdog oscillator: 0000 = 2K
 * cycles = 16 ms, 0101 = 64K cycles = 0.5 s. */
#define ROBOT_RETRY_FAST_WDP 0u
#define ROBOT_RETRY_FAST_MS  16u
#define ROBOT_RETRY_SLOW_WDP ((uint8_t)(_BV(WDP2) | _BV(WDP0)))
/* §11.9.2 Table 11-2: 0011 = 16K cycles = 128 ms, past the radio's 100 ms power-on reset. */
#define ROBOT_POR_RECHECK_WDP ((uint8_t)(_BV(WDP1) | _BV(WDP0)))
#define ROBOT_POR_RECHECK_MS 128u
_Static_assert(ROBOT_POR_RECHECK_MS > NRF24_T_POR_MS, "ROBOT_POR_RECHECK_WDP must outlast the radio's power-on reset");
/* Fast tries for twice the radio's power-on reset (PS §6.1.1: 100 ms), then slow ones. */
#define ROBOT_RETRY_FAST_TRIES ((2u * NRF24_T_POR_MS + ROBOT_RETRY_FAST_MS - 1u) / ROBOT_RETRY_FAST_MS)
/* Services in a row that find nothing to do while the IRQ line stays low: the radio is in a state
 * this firmware does not expect (its flags cannot hold the line low after a service), so restart it
 * rather than spin awake. */
#define ROBOT_STUCK_IRQ_LIMIT 3u

static volatile bool radio_irq_seen;
static volatile bool wdt_woke;

ISR(INT0_vect)
{
    EIMSK &= (uint8_t)~_BV(INT0); /* level interrupt: mask until the radio has been serviced */
    radio_irq_seen = true;
}

/* Watchdog interrupt (interrupt-and-reset mode: the hardware has cleared WDIE, §11.9.2 Table 11-1;
 * the main loop sets it again, or the next timeout resets the robot). */
ISR(WDT_vect)
{
    wdt_woke = true;
}

/* Unmask INT0 after the radio has been serviced. EIFR flags clear by writing 1 (§13.2.3); in level
 * mode INTF0 "is always cleared", so this only makes sure no stale flag from another mode is left. The
 * emulator implements EIFR's write-one-to-clear as the chip does (emulator/src/extint_fix.c), so the
 * datasheet's way is also the emulator's. If the line is still low, the interrupt fires at once. */
static void int0_rearm(void)
{
    EIFR = _BV(INTF0);
    EIMSK |= _BV(INT0);
}

static void int0_mask(void)
{
    EIMSK &= (uint8_t)~_BV(INT0);
}

/* Kick the watchdog and arm its next interrupt `wdp` from now (interrupt-and-reset mode). */
static void wdt_arm(uint8_t wdp)
{
    wdt_woke = false;
    watchdog_set((uint8_t)(_BV(WDE) | _BV(WDIE) | wdp));
}

/* Sleep until an interrupt, unless `work` or the watchdog's flag (read with interrupts off; a
 * watchdog interrupt not yet handled must not be slept through, see main) is already true, or host
 * input waits. The instruction after SEI (here SLEEP) runs before any pending interrupt, so an
 * interrupt arriving after the check still wakes the sleep (§7.7). Power-down, or idle while the host
 * port is awake or the servos' pulse train runs: the USART and Timer1 need the I/O clock, which runs
 * only in idle (§10.1 Table 10-1; robot/host.h, robot/servo.h). */
static void sleep_unless(volatile bool *work, bool also_irq_pin)
{
    bool host_awake = host_service();
    cli();
    if (!*work && !wdt_woke && !uart_rx_available() && (!also_irq_pin || gpio_read(BOARD_PIN_RADIO_IRQ))) {
        set_sleep_mode(host_awake || servo_running() ? SLEEP_MODE_IDLE : SLEEP_MODE_PWR_DOWN);
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
    } else {
        sei();
    }
}

int main(void)
{
    /* MCUSR was read and cleared, and the watchdog stopped, before main (common/watchdog.c). */
    wdt_arm(WATCHDOG_WDP(WATCHDOG_ROBOT_IDLE_N));

    /* nRF24L01: CSN high = no SPI transaction, CE low = standby. */
    gpio_output_high(BOARD_PIN_RADIO_CSN);
    gpio_output_low(BOARD_PIN_RADIO_CE);
    /* IRQ: input with pull-up, so the line reads high (idle) even without a module. */
    gpio_input_pullup(BOARD_PIN_RADIO_IRQ);
    EICRA = (uint8_t)((EICRA & ~INT0_SENSE_MASK) | INT0_SENSE_LOW_LEVEL);

    ldr_init();
    decide_init();
    link_init();
    pose_init();
    host_init();
    servo_init();

    sei();

    bool radio_up = false;
    bool recheck_pending = true; /* the one check after the radio's power-on reset */
    uint8_t tries = 0;
    uint8_t stuck = 0;

    for (;;) {
        if (!radio_up) {
            int0_mask();
            if (link_start() == NRF24_OK) {
                radio_up = true;
                tries = 0;
                stuck = 0;
                wdt_arm(recheck_pending ? ROBOT_POR_RECHECK_WDP : WATCHDOG_WDP(WATCHDOG_ROBOT_IDLE_N));
                int0_rearm();
                continue;
            }
            wdt_arm(tries < ROBOT_RETRY_FAST_TRIES ? ROBOT_RETRY_FAST_WDP : ROBOT_RETRY_SLOW_WDP);
            if (tries < UINT8_MAX)
                tries++;
            sleep_unless(&wdt_woke, false);
            if (wdt_woke)
                host_tick();
            continue;
        }

        /* Before sleeping: a watchdog interrupt (maybe during the last service) has cleared WDIE,
         * and sleeping without setting it again would let the next timeout reset the robot. Any
         * interrupt ends the sleep, so one that comes after this check is handled next time round. */
        if (wdt_woke) { /* the watchdog's period: kick it; the first one after bring-up rechecks */
            bool recheck = recheck_pending;
            recheck_pending = false;
            wdt_arm(WATCHDOG_WDP(WATCHDOG_ROBOT_IDLE_N));
            host_tick();
            if (recheck && !nrf24_alive()) {
                radio_up = false;
                continue;
            }
        }

        sleep_unless(&radio_irq_seen, true);

        if (radio_irq_seen || !gpio_read(BOARD_PIN_RADIO_IRQ)) {
            radio_irq_seen = false;
            link_result_t r = link_service();
            if (r == LINK_DEAD) {
                radio_up = false;
                continue;
            }
            if (r == LINK_MORE)
                radio_irq_seen = true; /* payloads left: service again before sleeping */
            if (r == LINK_IDLE && !gpio_read(BOARD_PIN_RADIO_IRQ)) {
                if (++stuck >= ROBOT_STUCK_IRQ_LIMIT) {
                    stuck = 0;
                    radio_up = false;
                    continue;
                }
            } else {
                stuck = 0;
            }
            int0_rearm();
        }
        watchdog_kick(); /* a serviced request is progress too: the count restarts */
    }
}
