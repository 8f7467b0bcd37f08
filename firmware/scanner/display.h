/*
 * The LED matrix refresh driver (docs/architecture.md "Reference revision rev-a"): four 74HC574 latches on a
 * shared 8-bit data bus, one clock (CP) each, and a 74HC138 whose address A0..A2 hangs on bus bits
 * and whose active-high enable E3 blanks the whole matrix.
 *
 * Timer2 (owned by this driver) interrupts once per decoder phase, DISPLAY_TICK_HZ =
 * refresh_hz * decoder_phases; one refresh is DISPLAY_PHASES ticks. Each tick shows the next phase
 * j with the ghost-free sequence: E3 low (blank) -> for each latch k: its byte for phase j on the
 * bus, CP_k high, CP_k low -> j on the decoder address bits -> E3 high (column(s) j sink).
 *
 * Frames are double-buffered: display_show() turns a frame into per-phase bus bytes in the buffer
 * the interrupt is not reading, and the interrupt swaps buffers at the next phase-0 boundary, so a
 * refresh never mixes two frames. A frame shown again before the swap replaces the queued one.
 *
 * Until display_init() the pins are as scanner_pins_init() left them: E3 low, display dark. After
 * it the all-off frame is shown. Other code must touch PORTB/C/D only with single-instruction
 * sbi/cbi (gpio_high/gpio_low of a constant pin) or with interrupts disabled: the interrupt
 * rewrites the bus bits of those ports, and a read-modify-write interrupted by it would put an
 * old bus value back while the decoder is enabled.
 */
#ifndef LEDLOC_SCANNER_DISPLAY_H
#define LEDLOC_SCANNER_DISPLAY_H

#include "board.h"
#include "frame.h"
#include "timer2.h"

#include <stdbool.h>
#include <stdint.h>

#if !defined(BOARD_MATRIX_REFRESH_HZ) || !defined(BOARD_MATRIX_DECODER_PHASES) \
    || !defined(BOARD_MATRIX_LATCH_COUNT) || !defined(BOARD_MATRIX_REFRESH_TOLERANCE)
#error "scanner: the board must give matrix refresh_hz, refresh_tolerance, decoder_phases and latches"
#endif

#define DISPLAY_PHASES     BOARD_MATRIX_DECODER_PHASES
#define DISPLAY_LATCHES    BOARD_MATRIX_LATCH_COUNT
#define DISPLAY_REFRESH_HZ BOARD_MATRIX_REFRESH_HZ
/* One interrupt per decoder phase. */
#define DISPLAY_TICK_HZ ((unsigned long)DISPLAY_REFRESH_HZ * (unsigned long)DISPLAY_PHASES)

/* The timer configuration, all compile-time constants (timer2.h). */
#define DISPLAY_TIMER           2
#define DISPLAY_TIMER_PRESCALER TIMER2_CTC_PRESCALER(DISPLAY_TICK_HZ)
#define DISPLAY_TIMER_TOP       TIMER2_CTC_OCR(DISPLAY_TICK_HZ)   /* OCR2A */
#define DISPLAY_TICK_CYCLES     TIMER2_CTC_CYCLES(DISPLAY_TICK_HZ) /* CPU cycles per phase */
#define DISPLAY_REFRESH_CYCLES  (DISPLAY_TICK_CYCLES * (unsigned long)DISPLAY_PHASES)
/* The actual rates, in tenths (rounded), for reports. */
#define DISPLAY_REFRESH_HZ_X10                                                                   \
    ((uint32_t)(((unsigned long long)(F_CPU) * 10ULL + DISPLAY_REFRESH_CYCLES / 2UL)             \
                / DISPLAY_REFRESH_CYCLES))
#define DISPLAY_PHASE_US_X10                                                                     \
    ((uint32_t)(((unsigned long long)DISPLAY_TICK_CYCLES * 10000000ULL + (F_CPU) / 2UL) / (F_CPU)))

/* Blank stays on until here: build the all-off frame, start Timer2. Call with interrupts
 * disabled, after scanner_pins_init(). */
void display_init(void);
/* Queue a frame: it is on display from the next refresh (phase 0) on. Takes ~0.5 ms of CPU
 * (the per-phase bus bytes are computed here, not in the interrupt). */
void display_show(const frame_t *frame);
/* As display_show, but the decoder stays on `phase` in every tick (DISPLAY_ALL_PHASES: multiplex as
 * usual): the frame's LEDs in that phase's columns are lit all the time, the others never. A latch
 * then carries its (at most 8) LEDs continuously: the same current per output as multiplexed. */
#define DISPLAY_ALL_PHASES 0xFFu
void display_show_held(const frame_t *frame, uint8_t phase);
/* Every LED off, on display when this returns. */
void display_blank(void);
/* The decoder phase (output Y) whose column sink serves column col. */
uint8_t display_phase_of_column(uint8_t col);
/* Sinks off: from the next tick the 74HC138 stays disabled (E3 low, every Y high), so no column
 * conducts whatever the latches hold — light that remains is not the floor's. On again with true. */
void display_sinks(bool on);
/* True while a queued frame has not reached the display yet. */
bool display_pending(void);
/* Sleep (idle) until the queued frame is on display: at most one refresh period. Returns at once
 * if nothing is queued, or if called with interrupts disabled (the swap could never happen). */
void display_sync(void);
/* Refreshes started since display_init() (counts phase-0 ticks; wraps after 2^32). */
uint32_t display_refreshes(void);

#endif
