/*
 * The host line protocol (docs/host-protocol.md), device side.
 *
 * Input: ASCII lines ending in "\n"; a "\r" right before it is dropped. A line may end in "*HH", two
 * hex digits (either case) = XOR of every byte before the "*"; a wrong one is refused. Lines that
 * are empty or only spaces are ignored (no reply). Every other line gets exactly one terminal line,
 * "OK ..." or "ERR <code> <reason>", optionally preceded by information lines.
 *
 * Output: every line is "<text>*HH\r\n", HH = XOR of the bytes of <text>, upper-case hex. Lines are
 * streamed to the UART piece by piece (hostproto_begin, hostproto_put_*, hostproto_end): no line
 * buffer. A "*" or a non-printable byte put into a reply is sent as "?", so a reply always parses.
 *
 * Errors raised here (the scanner's commands add their own):
 *   ERR OVF input-overrun        input bytes were lost inside the line (receive ring full, UART
 *                                overrun or framing error); the line is not executed
 *   ERR LEN line-too-long        more than HOSTPROTO_LINE_MAX bytes before the "\n"; the whole line
 *                                is discarded, one reply
 *   ERR BIN binary-input         a byte outside 0x20..0x7E in the line
 *   ERR CHK malformed-checksum   a "*" not followed by exactly two hex digits and the end of line
 *   ERR CHK bad-checksum         the checksum does not match
 *   ERR CMD unknown-command      first token not in the command table (or a checksum-only line)
 *   ERR ARG missing-argument / bad-number / out-of-range / too-many-arguments   (argument helpers)
 *   ERR INT no-reply             a handler returned without a terminal line (a firmware bug)
 * Checked in that order: one line gets one error.
 */
#ifndef LEDLOC_HOSTPROTO_H
#define LEDLOC_HOSTPROTO_H

#include "progmem.h"

#include <stdbool.h>
#include <stdint.h>

#define HOSTPROTO_LINE_MAX     96  /* bytes before "\n" ("\r" excluded), checksum included */
#define HOSTPROTO_NAME_MAX     7   /* longest command name in a table */
#define HOSTPROTO_CHECKSUM_MARK '*'
#define HOSTPROTO_CHECKSUM_DIGITS 2
#define HOSTPROTO_SEPARATOR    ' ' /* tokens are separated by one or more of these */
#define HOSTPROTO_PRINTABLE_MIN 0x20
#define HOSTPROTO_PRINTABLE_MAX 0x7E

/* ---------------------------------------------------------------- receiving lines */

typedef enum {
    HOSTPROTO_RX_NONE = 0,       /* no complete line yet, or an ignored empty/blank line */
    HOSTPROTO_RX_LINE,           /* rx->line: the command, NUL-terminated, checksum checked and cut */
    HOSTPROTO_RX_ERR_OVF,
    HOSTPROTO_RX_ERR_LEN,
    HOSTPROTO_RX_ERR_BIN,
    HOSTPROTO_RX_ERR_CHK_FORMAT,
    HOSTPROTO_RX_ERR_CHK,
} hostproto_rx_event_t;

typedef struct {
    char line[HOSTPROTO_LINE_MAX + 1];
    uint8_t len;
    uint8_t flags;
} hostproto_rx_t;

void hostproto_rx_init(hostproto_rx_t *rx);
/* Feed one received byte; lost_before: input was lost just before this byte (UART_RX_LOST).
 * After HOSTPROTO_RX_LINE, rx->line is valid until the next call. */
hostproto_rx_event_t hostproto_rx_feed(hostproto_rx_t *rx, uint8_t byte, bool lost_before);

/* ---------------------------------------------------------------- commands */

typedef struct {
    char *next; /* rest of the line; tokens are cut out in place */
} hostproto_args_t;

typedef void (*hostproto_handler_t)(hostproto_args_t *args);

/* A dispatch table row. Tables live in flash: `static const hostproto_command_t t[] PROGMEM`. */
typedef struct {
    char name[HOSTPROTO_NAME_MAX + 1];
    hostproto_handler_t handler;
} hostproto_command_t;

/* Drain the UART receive ring: assemble lines, answer protocol errors, run commands from table_P
 * (in flash, `count` rows). Returns when no received byte is left. */
void hostproto_service(hostproto_rx_t *rx, const hostproto_command_t *table_P, uint8_t count);
/* Act on one event of hostproto_rx_feed (what hostproto_service does per byte). */
void hostproto_handle(hostproto_rx_t *rx, hostproto_rx_event_t event,
                      const hostproto_command_t *table_P, uint8_t count);
/* Run one command line (modified in place). */
void hostproto_dispatch(char *line, const hostproto_command_t *table_P, uint8_t count);

typedef struct {
    uint32_t lines;  /* lines answered (every non-ignored line) */
    uint32_t errors; /* ERR lines sent */
} hostproto_stats_t;
extern hostproto_stats_t hostproto_stats;

/* ---------------------------------------------------------------- arguments */

/* The next token (NUL-terminated in place), or NULL when none is left. */
const char *hostproto_next_token(hostproto_args_t *args);

typedef enum {
    HOSTPROTO_NUM_OK = 0,
    HOSTPROTO_NUM_BAD,   /* empty, or not only decimal / hex digits */
    HOSTPROTO_NUM_RANGE, /* a number, but above max (or above 2^32 - 1) */
} hostproto_num_t;

/* Unsigned decimal, digits only (no sign, no spaces), 0..max. */
hostproto_num_t hostproto_parse_uint(const char *token, uint32_t max, uint32_t *out);
/* The value 0..15 of one hex digit (either case), or -1 if c is not one. */
int8_t hostproto_hex_value(char c);
/* Exactly 2*n hex digits (either case) -> n bytes, first byte first. */
hostproto_num_t hostproto_parse_hex_bytes(const char *token, uint8_t *out, uint8_t n);

/* Handler helpers: on failure they send the terminal ERR ARG line and return false. */
bool hostproto_arg_uint(hostproto_args_t *args, uint32_t max, uint32_t *out);
/* An optional one: *present false (and *out unchanged) when no token is left. */
bool hostproto_arg_optional_uint(hostproto_args_t *args, uint32_t max, uint32_t *out, bool *present);
bool hostproto_arg_hex_bytes(hostproto_args_t *args, uint8_t *out, uint8_t n);
bool hostproto_args_end(hostproto_args_t *args); /* false (and ERR) if a token is left */

/* ---------------------------------------------------------------- replies */

void hostproto_begin(void);                     /* start an information (non-terminal) line */
void hostproto_begin_ok_P(const char *verb_P);  /* start the terminal line "OK <verb>" */
void hostproto_put_char(char c);
void hostproto_put_str(const char *s);
void hostproto_put_str_P(const char *s_P);
void hostproto_put_u32(uint32_t value);
void hostproto_put_i32(int32_t value);
void hostproto_put_hex8(uint8_t value);         /* two upper-case hex digits */
void hostproto_put_fixed(float value, float scale); /* rounded to 1/scale (100 or 1000: 2 or 3 decimals), signed */
void hostproto_end(void);                       /* "*HH\r\n" */
/* The whole terminal line "ERR <code> <reason>". */
void hostproto_error_P(const char *code_P, const char *reason_P);
bool hostproto_terminal_sent(void);             /* since the current command started */

/* A macro's expansion as a string literal: a board constant (a decimal literal of the generated
 * header) put into a reply's literal at compile time, instead of printed at run time. */
#define HOSTPROTO_STR_(x) #x
#define HOSTPROTO_STR(x) HOSTPROTO_STR_(x)

/* Literal-string conveniences (strings stay in flash). */
#define hostproto_put_lit(s)      hostproto_put_str_P(PSTR(s))
#define hostproto_begin_ok(verb)  hostproto_begin_ok_P(PSTR(verb))
#define hostproto_error(code, reason) hostproto_error_P(PSTR(code), PSTR(reason))

#endif
