/*
 * LED matrix refresh driver; see display.h for the interface and docs/architecture.md for the wiring.
 *
 * Parts behaviour relied on (docs/parts.md, "74HC574 and 74HC138"):
 *  - 74HC574 (NXP/TI datasheets, "Function table" and "Dynamic characteristics"): the eight D
 *    flip-flops load D on the LOW->HIGH edge of CP and ignore D otherwise; OE is tied low, so Q
 *    follows the loaded data; power-up contents are undefined (hence the blank until the first
 *    tick). Set-up ~12-20 ns, hold ~5 ns, minimum CP pulse width ~16-20 ns at 4.5 V, all below one
 *    AVR cycle (62.5 ns at 16 MHz). So the bus is written first (one OUT per port that carries bus
 *    bits), CP raised by a separate later instruction (sbi) and lowered by the next (cbi: CP high
 *    for 2 cycles = 125 ns); the bus changes again only after CP is low. Data and CP never change
 *    in the same port write, even when a bus bit shares a port with the clocks.
 *  - 74HC138 ("Function table"): unless E1 = E2 = L and E3 = H all outputs Y0..Y7 are HIGH (no
 *    column sink conducts); enabled, only Y[A2..A0] is LOW. E1, E2 are tied low, so E3 low blanks
 *    the matrix whatever the address lines (= bus bits) do while the latches are loaded.
 *
 * ATmega328P (Atmel-8271): Timer2 CTC (§18.7.2, see common/timer2.h) gives the tick; §14.2.1/
 * §14.4 PORTx writes; sbi/cbi on I/O addresses < 0x20 are single, uninterruptible instructions
 * (AVR Instruction Set), which is what makes the CP/E3 edges separate writes; §7.7 interrupts are
 * disabled inside an ISR, so the sequence below is never interleaved with other code; §10.1 Idle
 * keeps clkIO (Timer2, USART) running.
 */
#include "display.h"

#include "board.h"
#include "frame.h"
#include "gpio.h"
#include "timer2.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <util/atomic.h>

/* ---------------------------------------------------------------- board checks */

#define BUS_WIDTH 8 /* 74HC574: eight D inputs; the bus is D0..D7 */

#if !defined(BOARD_PIN_BUS_COUNT) || BOARD_PIN_BUS_COUNT != BUS_WIDTH
#error "display: the bus must have exactly 8 pins (D0..D7 of the 74HC574 latches)"
#endif
#if DISPLAY_LATCHES < 1 || DISPLAY_LATCHES > 4
#error "display: 1..4 latches supported (one LATCH_STEP per latch below)"
#endif
#if DISPLAY_LATCHES != BOARD_PIN_LATCH_CP_COUNT
#error "display: one latch_cp pin per [[matrix.latch]] entry"
#endif
#if !defined(BOARD_MATRIX_DECODER_ADDRESS_BUS_BITS) || !defined(BOARD_MATRIX_COLUMN_OFFSETS) \
    || !defined(BOARD_PIN_DECODER_E3)
#error "display: the board must give decoder_address_bus_bits, column_offsets and decoder_e3"
#endif
_Static_assert(DISPLAY_PHASES <= (1u << BOARD_MATRIX_DECODER_ADDRESS_BUS_BITS_COUNT),
               "display: decoder_address_bus_bits cannot select decoder_phases outputs");

/* The tick period must be achievable within the board's refresh_tolerance (relative error of
 * refresh and phase period; they share the timer, so one error). The float-to-integer conversion
 * is a constant GCC folds; an enumerator makes it an integer constant for the comparison. */
enum { DISPLAY_TOLERANCE_PPM = (long)(BOARD_MATRIX_REFRESH_TOLERANCE * 1e6) };
_Static_assert(DISPLAY_TOLERANCE_PPM > 0, "display: refresh_tolerance must be positive");
_Static_assert(TIMER2_CTC_PRESCALER(DISPLAY_TICK_HZ) != 0UL,
               "display: refresh_hz * decoder_phases is out of Timer2's range at F_CPU");
_Static_assert(TIMER2_CTC_ERROR_PPM(DISPLAY_TICK_HZ) <= (unsigned long long)DISPLAY_TOLERANCE_PPM,
               "display: Timer2 cannot make refresh_hz * decoder_phases within refresh_tolerance");

/* Latch k drives rows row_base .. row_base + 7 in columns col_base .. col_base + phases - 1 (one
 * column per phase, harness/ledloc/board/description.py Matrix.latch_columns): both ranges inside the grid. */
#define LATCH_CHECK(k)                                                                           \
    _Static_assert(BOARD_MATRIX_LATCH_##k##_ROW_BASE + BUS_WIDTH <= FRAME_ROWS,                 \
                   "display: matrix.latch[" #k "] rows leave the grid");                        \
    _Static_assert(BOARD_MATRIX_LATCH_##k##_COL_BASE + DISPLAY_PHASES <= FRAME_COLS,            \
                   "display: matrix.latch[" #k "] columns leave the grid");

/* FOR_EACH_LATCH(X): X(k) for k = 0 .. DISPLAY_LATCHES - 1, in clocking order. */
#define LATCH_X0(X) X(0)
#if DISPLAY_LATCHES > 1
#define LATCH_X1(X) X(1)
#else
#define LATCH_X1(X)
#endif
#if DISPLAY_LATCHES > 2
#define LATCH_X2(X) X(2)
#else
#define LATCH_X2(X)
#endif
#if DISPLAY_LATCHES > 3
#define LATCH_X3(X) X(3)
#else
#define LATCH_X3(X)
#endif
#define FOR_EACH_LATCH(X) LATCH_X0(X) LATCH_X1(X) LATCH_X2(X) LATCH_X3(X)

FOR_EACH_LATCH(LATCH_CHECK)

/* ---------------------------------------------------------------- bus writes, grouped per port */

/* BUS_PINS(X, a): X(pin, bus bit, a) for D0..D7. */
#define BUS_PINS(X, a)                                                                           \
    X(BOARD_PIN_BUS_0, 0, a) X(BOARD_PIN_BUS_1, 1, a) X(BOARD_PIN_BUS_2, 2, a)                   \
    X(BOARD_PIN_BUS_3, 3, a) X(BOARD_PIN_BUS_4, 4, a) X(BOARD_PIN_BUS_5, 5, a)                   \
    X(BOARD_PIN_BUS_6, 6, a) X(BOARD_PIN_BUS_7, 7, a)

/* The bus bits on the port at PINx I/O address `addr`, as a PORTx mask (compile-time). */
#define BUS_MASK_TERM(pin, bit, addr) | GPIO_MASK_ON_PORT(pin, addr)
#define BUS_MASK_ON(addr) ((uint8_t)(0u BUS_PINS(BUS_MASK_TERM, addr)))

/* A "slot" is one port that carries bus bits: a bus value is stored as one PORTx byte per slot,
 * in the order of GPIO_FOR_EACH_PORT, so the interrupt writes each port once. */
#define BUS_SLOT_COUNT_TERM(addr, unused) +(BUS_MASK_ON(addr) != 0u)
#define BUS_SLOTS (0 GPIO_FOR_EACH_PORT(BUS_SLOT_COUNT_TERM, ~))
_Static_assert(BUS_SLOTS >= 1, "display: no bus pin on any port");

/* Logical bus byte (bit b = D_b) -> the PORTx bits of the port at `addr`. */
#define BUS_SPREAD_TERM(pin, bit, addr) | ((byte & (1u << (bit))) ? GPIO_MASK_ON_PORT(pin, addr) : 0u)
#define BUS_STORE_PORT(addr, unused)                                                             \
    if (BUS_MASK_ON(addr) != 0u) {                                                               \
        *q++ = (uint8_t)(0u BUS_PINS(BUS_SPREAD_TERM, addr));                                    \
    }

/* Store one bus value (BUS_SLOTS bytes) at q; returns the next free byte. */
static inline uint8_t *bus_store(uint8_t *q, uint8_t byte)
{
    GPIO_FOR_EACH_PORT(BUS_STORE_PORT, ~)
    return q;
}

/* Put one stored bus value on the pins, reading it from p (advanced past it): one write per port,
 * other bits of the port kept (UART, SPI, radio pins). A port that is all bus is written whole. */
#define BUS_WRITE_PORT(addr, p)                                                                  \
    if (BUS_MASK_ON(addr) == 0xFFu) {                                                            \
        GPIO_PORT_REG_AT(addr) = *(p)++;                                                         \
    } else if (BUS_MASK_ON(addr) != 0u) {                                                        \
        GPIO_PORT_REG_AT(addr) =                                                                 \
            (uint8_t)((GPIO_PORT_REG_AT(addr) & (uint8_t)~BUS_MASK_ON(addr)) | *(p)++);          \
    }
#define BUS_WRITE(p) do { GPIO_FOR_EACH_PORT(BUS_WRITE_PORT, p) } while (0)

/* ---------------------------------------------------------------- frame -> per-phase bus bytes */

/* Per phase: the byte of every latch (clocking order), then the decoder address. */
#define STEPS_PER_PHASE (DISPLAY_LATCHES + 1)
typedef struct {
    uint8_t bus[DISPLAY_PHASES][STEPS_PER_PHASE][BUS_SLOTS];
} display_buf_t;

typedef struct {
    uint8_t row_base;
    uint8_t col_base;
} latch_geom_t;

#define LATCH_GEOM(k) { BOARD_MATRIX_LATCH_##k##_ROW_BASE, BOARD_MATRIX_LATCH_##k##_COL_BASE },
static const latch_geom_t latch_geom[DISPLAY_LATCHES] = { FOR_EACH_LATCH(LATCH_GEOM) };
static const uint8_t column_offsets[] = BOARD_MATRIX_COLUMN_OFFSETS;
static const uint8_t address_bits[] = BOARD_MATRIX_DECODER_ADDRESS_BUS_BITS;
_Static_assert(sizeof column_offsets == BOARD_MATRIX_COLUMN_OFFSETS_COUNT, "column_offsets count");
_Static_assert(sizeof address_bits == BOARD_MATRIX_DECODER_ADDRESS_BUS_BITS_COUNT, "address bits count");

#define NO_COLUMN 0xFFu
_Static_assert(FRAME_COLS <= NO_COLUMN, "display: column numbers must fit uint8_t below NO_COLUMN");

/* The column that latch k serves in phase j: decoder output Yj sinks columns j + offset for every
 * offset; the latch's anodes are in columns col_base .. col_base + phases - 1. The board loader
 * checks that exactly one matches; if none did, the latch stays dark in that phase. */
static uint8_t latch_column(uint8_t k, uint8_t phase)
{
    uint8_t base = latch_geom[k].col_base;
    for (uint8_t i = 0; i < sizeof column_offsets; i++) {
        uint16_t col = (uint16_t)phase + column_offsets[i];
        if (col >= base && col < (uint16_t)base + DISPLAY_PHASES)
            return (uint8_t)col;
    }
    return NO_COLUMN;
}

/* 1 << n without the AVR's bit-by-bit variable shift. */
static const uint8_t bit_of[FRAME_BITS_PER_BYTE] = { 0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80 };

/* Latch k's byte for phase j: bit b (-> Q_b, the anode of row row_base + b) = LED (row_base + b,
 * column). Rows and column are inside the grid (checked above), so no bounds checks here. */
static uint8_t latch_byte(const frame_t *frame, uint8_t k, uint8_t phase)
{
    uint8_t col = latch_column(k, phase);
    if (col == NO_COLUMN)
        return 0;
    uint16_t index = FRAME_LED_INDEX(latch_geom[k].row_base, col);
    uint8_t byte = 0;
#if FRAME_COLS % FRAME_BITS_PER_BYTE == 0
    /* Whole bytes per row: the LED one row down is the same bit, COLS / 8 bytes on. */
    const uint8_t *src = &frame->bits[index / FRAME_BITS_PER_BYTE];
    uint8_t mask = bit_of[index % FRAME_BITS_PER_BYTE];
    for (uint8_t b = 0; b < BUS_WIDTH; b++, src += FRAME_COLS / FRAME_BITS_PER_BYTE)
        if (*src & mask)
            byte |= bit_of[b];
#else
    for (uint8_t b = 0; b < BUS_WIDTH; b++, index += FRAME_COLS)
        if (frame->bits[index / FRAME_BITS_PER_BYTE] & bit_of[index % FRAME_BITS_PER_BYTE])
            byte |= bit_of[b];
#endif
    return byte;
}

/* The bus value that selects decoder output Y[phase]: address bit i (A_i) on bus bit
 * address_bits[i]; the other bus bits 0 (no latch is clocked while it is on the bus). */
static uint8_t address_byte(uint8_t phase)
{
    uint8_t byte = 0;
    for (uint8_t i = 0; i < sizeof address_bits; i++)
        if (phase & (1u << i))
            byte |= (uint8_t)(1u << address_bits[i]);
    return byte;
}

/* Every tick's bytes: each phase in turn, or (held < DISPLAY_PHASES) that one phase in every tick. */
static void buf_fill(display_buf_t *buf, const frame_t *frame, uint8_t held)
{
    uint8_t *q = &buf->bus[0][0][0];
    for (uint8_t tick = 0; tick < DISPLAY_PHASES; tick++) {
        uint8_t phase = held < DISPLAY_PHASES ? held : tick;
        for (uint8_t k = 0; k < DISPLAY_LATCHES; k++)
            q = bus_store(q, latch_byte(frame, k, phase));
        q = bus_store(q, address_byte(phase));
    }
}

uint8_t display_phase_of_column(uint8_t col)
{
    for (uint8_t i = 0; i < sizeof column_offsets; i++)
        if (col >= column_offsets[i] && col - column_offsets[i] < DISPLAY_PHASES)
            return (uint8_t)(col - column_offsets[i]);
    return DISPLAY_ALL_PHASES; /* no decoder output sinks it (the board loader refuses that) */
}

/* ---------------------------------------------------------------- double buffer and the tick */

/* Keep the compiler from moving buffer stores across the flag store that publishes them. */
#define DISPLAY_BARRIER() __asm__ __volatile__("" ::: "memory")

static display_buf_t bufs[2];
static volatile uint8_t isr_shown;     /* the buffer the interrupt reads; changed by it at phase 0 */
static volatile bool swap_pending;     /* bufs[isr_shown ^ 1] is complete and waits for phase 0 */
/* Refresh counter, little-endian bytes: the interrupt carries byte by byte (one register, a few
 * cycles) instead of a 32-bit add that would cost four more saved registers on every tick. */
#define REFRESH_COUNTER_BYTES 4 /* the carry chain in the ISR is written out for 4 */
static volatile uint8_t isr_refreshes[REFRESH_COUNTER_BYTES];
static uint8_t isr_phase;              /* interrupt only: the phase the next tick shows */
static volatile bool sinks_off;        /* E3 stays low: no column sink conducts (display_sinks) */
static const uint8_t *isr_cursor;      /* interrupt only: that phase's first byte */

/* One decoder phase per tick (Timer2 compare match A, §18.7.2: the period is the timer's, not
 * the ISR's; interrupt latency only shifts the edges by a few cycles). */
ISR(TIMER2_COMPA_vect)
{
    const uint8_t *p;
    uint8_t phase = isr_phase;

    /* Bookkeeping before the blank, so the display is dark only for the bus sequence itself. */
    if (phase == 0) {
        uint8_t shown = isr_shown;
        if (swap_pending) { /* a whole new frame is ready: switch at the refresh boundary */
            shown ^= 1u;
            isr_shown = shown;
            swap_pending = false;
        }
        p = &bufs[shown].bus[0][0][0];
        if (++isr_refreshes[0] == 0 && ++isr_refreshes[1] == 0 && ++isr_refreshes[2] == 0)
            ++isr_refreshes[3];
    } else {
        p = isr_cursor;
    }

    /* 74HC138: E3 low -> all Y high, no column conducts while the bus carries latch data. */
    gpio_low(BOARD_PIN_DECODER_E3);

    /* 74HC574: data on the bus first, then the CP rising edge in a separate write, then CP low. */
#define LATCH_STEP(k)                                                                            \
    BUS_WRITE(p);                                                                                \
    gpio_high(BOARD_PIN_LATCH_CP_##k);                                                           \
    gpio_low(BOARD_PIN_LATCH_CP_##k);
    FOR_EACH_LATCH(LATCH_STEP)

    /* Address A = phase on its bus bits, then enable: only Y[phase] goes low. */
    BUS_WRITE(p);
    if (!sinks_off)
        gpio_high(BOARD_PIN_DECODER_E3);

    isr_cursor = p; /* the next phase's bytes follow this one's */
    if (++phase >= DISPLAY_PHASES)
        phase = 0;
    isr_phase = phase;
}

void display_init(void)
{
    gpio_output_low(BOARD_PIN_DECODER_E3); /* dark until the first tick (scanner_pins_init did too) */

    frame_t off;
    frame_clear(&off);
    buf_fill(&bufs[0], &off, DISPLAY_ALL_PHASES);
    isr_shown = 0;
    swap_pending = false;
    for (uint8_t i = 0; i < REFRESH_COUNTER_BYTES; i++)
        isr_refreshes[i] = 0;
    isr_phase = 0;
    isr_cursor = &bufs[0].bus[0][0][0];

    TIMER2_CTC_START(DISPLAY_TICK_HZ);
}

void display_show(const frame_t *frame)
{
    display_show_held(frame, DISPLAY_ALL_PHASES);
}

void display_show_held(const frame_t *frame, uint8_t phase)
{
    uint8_t back;
    /* Withdraw a queued frame (if the interrupt has not taken it yet) and take the buffer it is
     * not reading; from here until swap_pending is set again the interrupt never touches it. */
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        swap_pending = false;
        back = (uint8_t)(isr_shown ^ 1u);
    }
    buf_fill(&bufs[back], frame, phase);
    DISPLAY_BARRIER();
    swap_pending = true;
}

void display_sinks(bool on)
{
    sinks_off = !on;
}

bool display_pending(void)
{
    return swap_pending;
}

void display_sync(void)
{
    if (!(SREG & _BV(SREG_I)))
        return;
    for (;;) {
        cli();
        if (!swap_pending) {
            sei();
            return;
        }
        /* Idle: Timer2 runs from clkIO, which only Idle keeps (§10.1, Table 10-1). SEI then SLEEP:
         * the tick that clears swap_pending cannot slip in between (§7.7, one instruction after
         * SEI runs before any pending interrupt). */
        set_sleep_mode(SLEEP_MODE_IDLE);
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
    }
}

uint32_t display_refreshes(void)
{
    uint32_t n = 0;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (uint8_t i = REFRESH_COUNTER_BYTES; i-- > 0;)
            n = (n << 8) | isr_refreshes[i];
    }
    return n;
}

void display_blank(void)
{
    frame_t off;
    frame_clear(&off);
    display_show(&off);
    display_sync();
}
