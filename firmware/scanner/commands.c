/*
 * The scanner's command table. A command is one row: its upper-case name and a handler that
 * parses its arguments (hostproto_arg_*) and sends exactly one terminal line (hostproto_begin_ok +
 * hostproto_end, or hostproto_error).
 *
 *   ID      -> OK ID fw=<FW_VERSION> board=<revision> grid=<rows>x<cols>[ mutant=<name>]
 *   STAT    -> OK STAT lines=<n> errors=<n> resets=0 retries=<n> mcusr=<HH>
 *   SHOW ALL | SHOW NONE | SHOW ROW r | SHOW COL c | SHOW RECT r0 c0 r1 c1 | SHOW BITS <hex>
 *           -> OK SHOW leds=<LEDs lit>
 *   RADIO, SAMPLE [frame], CAL [settle_ms [step]], PAIR <key>   the radio (scanner/radio_commands.h)
 *   DRIVE left right ms, STOP                        the robot's wheels (scanner/radio_commands.h)
 *   LOC [strategy] [estimator] [TRACE]               one fix (scanner/locate.h)
 *   GOTO x y [tolerance]                             the robot to a point, closed loop (scanner/goto.h)
 *   TRACK n                                          n frames of tracking, a pose line each (scanner/track.h)
 *   REFRESH -> OK REFRESH hz=<refresh rate> phases=<n> phase_us=<phase period> cycles=<CPU cycles
 *              per phase> timer=2 prescaler=<N> top=<OCR2A> refreshes=<refreshes since reset>
 *
 * lines: non-ignored lines received since reset, this one included; errors: ERR lines sent;
 * retries: radio retries since reset (chip retransmissions + re-requests, scanner/radio.h).
 * mcusr: the scanner's last reset cause, MCUSR as it was at start-up (ATmega328P §10.9.1: bit 0
 * PORF power-on, 1 EXTRF external, 2 BORF brown-out, 3 WDRF watchdog; common/watchdog.h).
 * mutant=<name>: only in a test-only mutation build (firmware/Makefile MUTATION=...).
 *
 * SHOW (rows r and columns c count from 0; LED (r, c) is index r * cols + c):
 *   ALL / NONE      every LED on / off
 *   ROW r, COL c    one whole row / column
 *   RECT r0 c0 r1 c1  the rectangle with corners (r0, c0) and (r1, c1), both inclusive; the corners
 *                   may come in any order (RECT 5 5 2 2 = RECT 2 2 5 5)
 *   BITS <hex>      every LED: exactly ceil(rows*cols / 4) hex digits (64 for 16x16), either case.
 *                   Hex digit i covers LEDs 4i .. 4i+3, its most significant bit is LED 4i: the
 *                   string read left to right, each digit MSB first, is LED 0, 1, 2, ... (row-major;
 *                   one 16-LED row = 4 digits). "8" + 63 x "0" lights LED 0 = (0, 0); 63 x "0" +
 *                   "1" lights LED 255 = (15, 15). Bits past the last LED must be 0.
 * The reply comes once the new frame is on the display (from its phase 0; display_sync), at most
 * one refresh period after the command. Errors (the display keeps showing the previous frame):
 *   ERR ARG missing-argument    no pattern, or too few numbers
 *   ERR ARG unknown-pattern     not one of the six patterns above
 *   ERR ARG bad-number          not only decimal digits; BITS: wrong length or a non-hex digit
 *   ERR ARG out-of-range        a row >= rows or column >= cols (or above 2^32 - 1); BITS: a
 *                               padding bit set
 *   ERR ARG too-many-arguments  anything after the last argument
 */
#include "board.h"
#include "commands.h"
#include "display.h"
#include "frame.h"
#include "goto.h"
#include "track.h"
#include "hostproto.h"
#include "locate.h"
#include "radio.h"
#include "radio_commands.h"
#include "version.h"
#include "watchdog.h"

#include <string.h>

#define HEX_DIGIT_BITS 4
#define FRAME_HEX_DIGITS ((FRAME_LEDS + HEX_DIGIT_BITS - 1) / HEX_DIGIT_BITS)
/* "SHOW BITS " + the digits + "*HH" must fit one protocol line. */
_Static_assert(sizeof "SHOW BITS " - 1 + FRAME_HEX_DIGITS + 1 + HOSTPROTO_CHECKSUM_DIGITS
                   <= HOSTPROTO_LINE_MAX,
               "SHOW BITS for this grid does not fit HOSTPROTO_LINE_MAX");

static hostproto_rx_t host_rx;

static void cmd_id(hostproto_args_t *args)
{
    if (!hostproto_args_end(args))
        return;
    hostproto_begin_ok("ID");
    hostproto_put_lit(" fw=" FW_VERSION " board=" BOARD_REVISION " grid=" HOSTPROTO_STR(BOARD_MATRIX_ROWS) "x"
                      HOSTPROTO_STR(BOARD_MATRIX_COLS));
#ifdef LEDLOC_MUTANT /* a test-only image built from firmware/mutants.toml says which it is */
    hostproto_put_lit(" mutant=" LEDLOC_MUTANT);
#endif
    hostproto_end();
}

static void cmd_stat(hostproto_args_t *args)
{
    if (!hostproto_args_end(args))
        return;
    hostproto_begin_ok("STAT");
    hostproto_put_lit(" lines=");
    hostproto_put_u32(hostproto_stats.lines);
    hostproto_put_lit(" errors=");
    hostproto_put_u32(hostproto_stats.errors);
    /* No reset counter yet (it needs storage that survives a reset): always 0. */
    hostproto_put_lit(" resets=0");
    hostproto_put_lit(" retries=");
    hostproto_put_u32(radio_stats.retries);
    hostproto_put_lit(" mcusr=");
    hostproto_put_hex8(watchdog_reset_flags());
    hostproto_end();
}

/* ---------------------------------------------------------------- SHOW */

/* A row or column number argument: 0 .. limit - 1. */
static bool arg_coord(hostproto_args_t *args, uint16_t limit, led_coord_t *out)
{
    uint32_t value;
    if (!hostproto_arg_uint(args, (uint32_t)limit - 1u, &value))
        return false;
    *out = (led_coord_t)value;
    return true;
}

/* SHOW BITS: FRAME_HEX_DIGITS hex digits, digit i = LEDs 4i (its MSB) .. 4i+3 (its LSB). */
static bool arg_bits(hostproto_args_t *args, frame_t *frame)
{
    const char *hex = hostproto_next_token(args);
    if (hex == NULL) {
        hostproto_error("ARG", "missing-argument");
        return false;
    }
    if (strlen(hex) != FRAME_HEX_DIGITS) {
        hostproto_error("ARG", "bad-number");
        return false;
    }
    for (uint16_t i = 0; i < FRAME_HEX_DIGITS; i++) {
        int8_t value = hostproto_hex_value(hex[i]);
        if (value < 0) {
            hostproto_error("ARG", "bad-number");
            return false;
        }
        for (uint8_t m = 0; m < HEX_DIGIT_BITS; m++) {
            if (!((uint8_t)value & (uint8_t)(1u << (HEX_DIGIT_BITS - 1 - m))))
                continue;
            uint16_t led = (uint16_t)(i * HEX_DIGIT_BITS + m);
            if (led >= FRAME_LEDS) { /* only when rows * cols is not a multiple of 4 */
                hostproto_error("ARG", "out-of-range");
                return false;
            }
            frame_set_index(frame, led);
        }
    }
    return true;
}

static led_coord_t coord_min(led_coord_t a, led_coord_t b) { return a < b ? a : b; }
static led_coord_t coord_max(led_coord_t a, led_coord_t b) { return a < b ? b : a; }

/* Parse the pattern into frame; false after sending the ERR line. */
static bool parse_pattern(hostproto_args_t *args, frame_t *frame)
{
    const char *what = hostproto_next_token(args);
    led_coord_t r0, c0, r1, c1;

    frame_clear(frame);
    if (what == NULL) {
        hostproto_error("ARG", "missing-argument");
        return false;
    }
    if (strcmp_P(what, PSTR("ALL")) == 0) {
        frame_fill(frame);
    } else if (strcmp_P(what, PSTR("NONE")) == 0) {
        /* cleared above */
    } else if (strcmp_P(what, PSTR("ROW")) == 0) {
        if (!arg_coord(args, FRAME_ROWS, &r0))
            return false;
        frame_set_rect(frame, r0, 0, r0, FRAME_COLS - 1);
    } else if (strcmp_P(what, PSTR("COL")) == 0) {
        if (!arg_coord(args, FRAME_COLS, &c0))
            return false;
        frame_set_rect(frame, 0, c0, FRAME_ROWS - 1, c0);
    } else if (strcmp_P(what, PSTR("RECT")) == 0) {
        if (!arg_coord(args, FRAME_ROWS, &r0) || !arg_coord(args, FRAME_COLS, &c0)
            || !arg_coord(args, FRAME_ROWS, &r1) || !arg_coord(args, FRAME_COLS, &c1))
            return false;
        frame_set_rect(frame, coord_min(r0, r1), coord_min(c0, c1), coord_max(r0, r1),
                       coord_max(c0, c1));
    } else if (strcmp_P(what, PSTR("BITS")) == 0) {
        if (!arg_bits(args, frame))
            return false;
    } else {
        hostproto_error("ARG", "unknown-pattern");
        return false;
    }
    return hostproto_args_end(args);
}

static void cmd_show(hostproto_args_t *args)
{
    frame_t frame;
    if (!parse_pattern(args, &frame))
        return; /* the display keeps its frame */
    display_show(&frame);
    display_sync();
    radio_cmd_frame_shown();
    hostproto_begin_ok("SHOW");
    hostproto_put_lit(" leds=");
    hostproto_put_u32(frame_count(&frame));
    hostproto_end();
}

/* ---------------------------------------------------------------- REFRESH */

/* A value given in tenths: "250" when whole, else "250.3". */
static void put_tenths(uint32_t tenths)
{
    hostproto_put_u32(tenths / 10u);
    if (tenths % 10u != 0) {
        hostproto_put_char('.');
        hostproto_put_char((char)('0' + tenths % 10u));
    }
}

static void cmd_refresh(hostproto_args_t *args)
{
    if (!hostproto_args_end(args))
        return;
    hostproto_begin_ok("REFRESH");
    hostproto_put_lit(" hz=");
    put_tenths(DISPLAY_REFRESH_HZ_X10);
    hostproto_put_lit(" phases=" HOSTPROTO_STR(BOARD_MATRIX_DECODER_PHASES));
    hostproto_put_lit(" phase_us=");
    put_tenths(DISPLAY_PHASE_US_X10);
    hostproto_put_lit(" cycles=");
    hostproto_put_u32(DISPLAY_TICK_CYCLES);
    hostproto_put_lit(" timer=" HOSTPROTO_STR(DISPLAY_TIMER));
    hostproto_put_lit(" prescaler=");
    hostproto_put_u32(DISPLAY_TIMER_PRESCALER);
    hostproto_put_lit(" top=");
    hostproto_put_u32(DISPLAY_TIMER_TOP);
    hostproto_put_lit(" refreshes=");
    hostproto_put_u32(display_refreshes());
    hostproto_end();
}

static const hostproto_command_t commands[] PROGMEM = {
    { "ID", cmd_id },
    { "STAT", cmd_stat },
    { "SHOW", cmd_show },
    { "REFRESH", cmd_refresh },
    { "RADIO", radio_cmd_radio },
    { "SAMPLE", radio_cmd_sample },
    { "CAL", radio_cmd_cal },
    { "LOC", radio_cmd_loc },
    { "PAIR", radio_cmd_pair },
    { "DRIVE", radio_cmd_drive },
    { "STOP", radio_cmd_stop },
    { "GOTO", goto_cmd },
    { "TRACK", track_cmd },
};
#define COMMAND_COUNT (sizeof commands / sizeof commands[0])
_Static_assert(COMMAND_COUNT <= UINT8_MAX, "too many commands for the dispatcher");

void scanner_commands_init(void)
{
    hostproto_rx_init(&host_rx);
}

void scanner_commands_service(void)
{
    hostproto_service(&host_rx, commands, (uint8_t)COMMAND_COUNT);
}
