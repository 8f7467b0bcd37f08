/* The host line protocol; see hostproto.h. */
#include "board.h"

#if defined(BOARD_UART_BAUD) /* the protocol runs on the role's host UART */

#include "hostproto.h"
#include "uart.h"

#include <math.h>
#include <string.h>

_Static_assert(HOSTPROTO_LINE_MAX < UINT8_MAX, "line length must fit hostproto_rx_t.len");

/* hostproto_rx_t.flags */
#define RX_LOST     0x01u /* input lost inside this line */
#define RX_OVERLONG 0x02u /* more than HOSTPROTO_LINE_MAX bytes */
#define RX_BINARY   0x04u /* a non-printable byte */
#define RX_CR       0x08u /* a "\r" is held back: dropped if "\n" follows, else part of the line */

#define HEX_DIGIT_BITS 4
#define DECIMAL_BASE   10u

hostproto_stats_t hostproto_stats;

/* ---------------------------------------------------------------- receiving lines */

void hostproto_rx_init(hostproto_rx_t *rx)
{
    rx->len = 0;
    rx->flags = 0;
}

static void rx_append(hostproto_rx_t *rx, uint8_t byte)
{
    if (rx->len >= HOSTPROTO_LINE_MAX) {
        rx->flags |= RX_OVERLONG; /* keep discarding up to the "\n" */
        return;
    }
    if (byte < HOSTPROTO_PRINTABLE_MIN || byte > HOSTPROTO_PRINTABLE_MAX)
        rx->flags |= RX_BINARY;
    rx->line[rx->len++] = (char)byte;
}

static int8_t hex_value(char c)
{
    if (c >= '0' && c <= '9')
        return (int8_t)(c - '0');
    if (c >= 'A' && c <= 'F')
        return (int8_t)(c - 'A' + 10);
    if (c >= 'a' && c <= 'f')
        return (int8_t)(c - 'a' + 10);
    return -1;
}

int8_t hostproto_hex_value(char c)
{
    return hex_value(c);
}

static bool is_blank(const char *s)
{
    while (*s == HOSTPROTO_SEPARATOR)
        s++;
    return *s == '\0';
}

/* A complete line is in rx->line[0..len): classify it. */
static hostproto_rx_event_t rx_finish(hostproto_rx_t *rx)
{
    if (rx->flags & RX_LOST)
        return HOSTPROTO_RX_ERR_OVF;
    if (rx->flags & RX_OVERLONG)
        return HOSTPROTO_RX_ERR_LEN;
    if (rx->flags & RX_BINARY)
        return HOSTPROTO_RX_ERR_BIN;

    char *line = rx->line;
    line[rx->len] = '\0';
    char *mark = memchr(line, HOSTPROTO_CHECKSUM_MARK, rx->len);
    if (mark == NULL)
        return is_blank(line) ? HOSTPROTO_RX_NONE : HOSTPROTO_RX_LINE;

    uint8_t at = (uint8_t)(mark - line);
    if (rx->len - at != 1 + HOSTPROTO_CHECKSUM_DIGITS)
        return HOSTPROTO_RX_ERR_CHK_FORMAT;
    int8_t hi = hex_value(mark[1]);
    int8_t lo = hex_value(mark[2]);
    if (hi < 0 || lo < 0)
        return HOSTPROTO_RX_ERR_CHK_FORMAT;
    uint8_t sum = 0;
    for (uint8_t i = 0; i < at; i++)
        sum ^= (uint8_t)line[i];
    if (sum != (uint8_t)(((uint8_t)hi << HEX_DIGIT_BITS) | (uint8_t)lo))
        return HOSTPROTO_RX_ERR_CHK;
    *mark = '\0';
    return HOSTPROTO_RX_LINE; /* even if blank: a checksummed line was meant as a command */
}

hostproto_rx_event_t hostproto_rx_feed(hostproto_rx_t *rx, uint8_t byte, bool lost_before)
{
    if (lost_before)
        rx->flags |= RX_LOST;
    if (byte == '\n') {
        hostproto_rx_event_t event = rx_finish(rx); /* a held-back "\r" is dropped */
        hostproto_rx_init(rx);
        return event;
    }
    if (rx->flags & RX_CR) { /* the "\r" was not the line end after all */
        rx->flags &= (uint8_t)~RX_CR;
        rx_append(rx, '\r');
    }
    if (byte == '\r')
        rx->flags |= RX_CR;
    else
        rx_append(rx, byte);
    return HOSTPROTO_RX_NONE;
}

/* ---------------------------------------------------------------- replies */

static uint8_t reply_sum;
static bool terminal_sent;

static char hex_digit(uint8_t nibble)
{
    return (char)(nibble < 10 ? '0' + nibble : 'A' + (nibble - 10));
}

void hostproto_begin(void)
{
    reply_sum = 0;
}

void hostproto_put_char(char c)
{
    if (c == HOSTPROTO_CHECKSUM_MARK || (uint8_t)c < HOSTPROTO_PRINTABLE_MIN
        || (uint8_t)c > HOSTPROTO_PRINTABLE_MAX)
        c = '?';
    reply_sum ^= (uint8_t)c;
    uart_putc((uint8_t)c);
}

void hostproto_put_str(const char *s)
{
    while (*s)
        hostproto_put_char(*s++);
}

void hostproto_put_str_P(const char *s_P)
{
    char c;
    while ((c = (char)pgm_read_byte(s_P++)) != '\0')
        hostproto_put_char(c);
}

void hostproto_put_u32(uint32_t value)
{
    char digits[10]; /* 4294967295 */
    uint8_t n = 0;
    do {
        digits[n++] = (char)('0' + value % DECIMAL_BASE);
        value /= DECIMAL_BASE;
    } while (value != 0);
    while (n > 0)
        hostproto_put_char(digits[--n]);
}

void hostproto_put_i32(int32_t value)
{
    if (value < 0) {
        hostproto_put_char('-');
        hostproto_put_u32((uint32_t)0 - (uint32_t)value); /* also right for INT32_MIN */
    } else {
        hostproto_put_u32((uint32_t)value);
    }
}

void hostproto_put_fixed(float value, float scale)
{
    int32_t scaled = (int32_t)lroundf(value * scale);
    uint32_t magnitude = scaled < 0 ? (uint32_t)(-scaled) : (uint32_t)scaled;
    uint32_t unit = (uint32_t)scale;
    if (scaled < 0)
        hostproto_put_char('-');
    hostproto_put_u32(magnitude / unit);
    hostproto_put_char('.');
    for (uint32_t digit = unit / 10u; digit > 0; digit /= 10u)
        hostproto_put_char((char)('0' + (magnitude % (digit * 10u)) / digit));
}

void hostproto_put_hex8(uint8_t value)
{
    hostproto_put_char(hex_digit(value >> HEX_DIGIT_BITS));
    hostproto_put_char(hex_digit(value & 0x0F));
}

void hostproto_end(void)
{
    uint8_t sum = reply_sum;
    uart_putc(HOSTPROTO_CHECKSUM_MARK);
    uart_putc((uint8_t)hex_digit(sum >> HEX_DIGIT_BITS));
    uart_putc((uint8_t)hex_digit(sum & 0x0F));
    uart_putc('\r');
    uart_putc('\n');
}

void hostproto_begin_ok_P(const char *verb_P)
{
    terminal_sent = true;
    hostproto_begin();
    hostproto_put_lit("OK ");
    hostproto_put_str_P(verb_P);
}

void hostproto_error_P(const char *code_P, const char *reason_P)
{
    terminal_sent = true;
    hostproto_stats.errors++;
    hostproto_begin();
    hostproto_put_lit("ERR ");
    hostproto_put_str_P(code_P);
    hostproto_put_char(' ');
    hostproto_put_str_P(reason_P);
    hostproto_end();
}

bool hostproto_terminal_sent(void)
{
    return terminal_sent;
}

/* ---------------------------------------------------------------- arguments */

const char *hostproto_next_token(hostproto_args_t *args)
{
    char *p = args->next;
    while (*p == HOSTPROTO_SEPARATOR)
        p++;
    if (*p == '\0') {
        args->next = p;
        return NULL;
    }
    char *token = p;
    while (*p != '\0' && *p != HOSTPROTO_SEPARATOR)
        p++;
    if (*p != '\0')
        *p++ = '\0';
    args->next = p;
    return token;
}

hostproto_num_t hostproto_parse_uint(const char *token, uint32_t max, uint32_t *out)
{
    if (*token == '\0')
        return HOSTPROTO_NUM_BAD;
    uint32_t value = 0;
    bool overflow = false;
    for (const char *p = token; *p; p++) {
        if (*p < '0' || *p > '9')
            return HOSTPROTO_NUM_BAD;
        uint8_t digit = (uint8_t)(*p - '0');
        if (value > (UINT32_MAX - digit) / DECIMAL_BASE)
            overflow = true; /* keep scanning: junk later still makes it BAD */
        else
            value = value * DECIMAL_BASE + digit;
    }
    if (overflow || value > max)
        return HOSTPROTO_NUM_RANGE;
    *out = value;
    return HOSTPROTO_NUM_OK;
}

hostproto_num_t hostproto_parse_hex_bytes(const char *token, uint8_t *out, uint8_t n)
{
    if (strlen(token) != (size_t)n * 2u)
        return HOSTPROTO_NUM_BAD;
    for (uint8_t i = 0; i < n; i++) {
        int8_t hi = hex_value(token[2 * i]);
        int8_t lo = hex_value(token[2 * i + 1]);
        if (hi < 0 || lo < 0)
            return HOSTPROTO_NUM_BAD;
        out[i] = (uint8_t)(((uint8_t)hi << HEX_DIGIT_BITS) | (uint8_t)lo);
    }
    return HOSTPROTO_NUM_OK;
}

static bool arg_result(hostproto_num_t r)
{
    if (r == HOSTPROTO_NUM_BAD)
        hostproto_error("ARG", "bad-number");
    else if (r == HOSTPROTO_NUM_RANGE)
        hostproto_error("ARG", "out-of-range");
    return r == HOSTPROTO_NUM_OK;
}

bool hostproto_arg_optional_uint(hostproto_args_t *args, uint32_t max, uint32_t *out, bool *present)
{
    const char *token = hostproto_next_token(args);
    *present = token != NULL;
    return token == NULL || arg_result(hostproto_parse_uint(token, max, out));
}

bool hostproto_arg_uint(hostproto_args_t *args, uint32_t max, uint32_t *out)
{
    bool present;
    if (!hostproto_arg_optional_uint(args, max, out, &present))
        return false;
    if (!present)
        hostproto_error("ARG", "missing-argument");
    return present;
}

bool hostproto_arg_hex_bytes(hostproto_args_t *args, uint8_t *out, uint8_t n)
{
    const char *token = hostproto_next_token(args);
    if (token == NULL) {
        hostproto_error("ARG", "missing-argument");
        return false;
    }
    return arg_result(hostproto_parse_hex_bytes(token, out, n));
}

bool hostproto_args_end(hostproto_args_t *args)
{
    if (hostproto_next_token(args) == NULL)
        return true;
    hostproto_error("ARG", "too-many-arguments");
    return false;
}

/* ---------------------------------------------------------------- commands */

void hostproto_dispatch(char *line, const hostproto_command_t *table_P, uint8_t count)
{
    hostproto_args_t args = { line };
    terminal_sent = false;

    const char *name = hostproto_next_token(&args);
    if (name != NULL) {
        for (uint8_t i = 0; i < count; i++) {
            hostproto_command_t row;
            memcpy_P(&row, &table_P[i], sizeof row);
            if (strcmp(name, row.name) == 0) {
                row.handler(&args);
                if (!terminal_sent)
                    hostproto_error("INT", "no-reply");
                return;
            }
        }
    }
    hostproto_error("CMD", "unknown-command");
}

void hostproto_handle(hostproto_rx_t *rx, hostproto_rx_event_t event,
                      const hostproto_command_t *table_P, uint8_t count)
{
    if (event == HOSTPROTO_RX_NONE)
        return;
    hostproto_stats.lines++;
    switch (event) {
    case HOSTPROTO_RX_LINE:
        hostproto_dispatch(rx->line, table_P, count);
        break;
    case HOSTPROTO_RX_ERR_OVF:
        hostproto_error("OVF", "input-overrun");
        break;
    case HOSTPROTO_RX_ERR_LEN:
        hostproto_error("LEN", "line-too-long");
        break;
    case HOSTPROTO_RX_ERR_BIN:
        hostproto_error("BIN", "binary-input");
        break;
    case HOSTPROTO_RX_ERR_CHK_FORMAT:
        hostproto_error("CHK", "malformed-checksum");
        break;
    case HOSTPROTO_RX_ERR_CHK:
        hostproto_error("CHK", "bad-checksum");
        break;
    default:
        hostproto_error("INT", "bad-event");
        break;
    }
}

void hostproto_service(hostproto_rx_t *rx, const hostproto_command_t *table_P, uint8_t count)
{
    int16_t c;
    while ((c = uart_getc()) != UART_RX_NONE) {
        hostproto_rx_event_t event =
            hostproto_rx_feed(rx, (uint8_t)c, (c & UART_RX_LOST) != 0);
        hostproto_handle(rx, event, table_P, count);
    }
}

#endif /* BOARD_UART_BAUD */
