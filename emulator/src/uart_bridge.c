/*
 * uart_bridge.c — a board's USART0 bridged to the host, in simulated time.
 *
 * Host to board: bytes are sent as a serial line would, one per character time (start + 8 data +
 * stop bits at the line's baud rate), and only while simavr's receive FIFO has room (its XOFF/XON
 * IRQs), so nothing is ever overrun or dropped. Board to host: every byte the firmware transmits
 * is kept with its timestamp until read. simavr's own console echo and poll-sleep are switched off.
 *
 * simavr 1.6 times every received and sent character as 11 bits (it always counts a parity bit), so
 * an emulated UNO at 115200 baud would take 93.5 µs per character instead of 85 µs and fall behind a
 * host sending back to back; and it computes the rate only when UBRR0L is written, so firmware that
 * sets U2X0 afterwards (avr-libc's <util/setbaud.h> order) would send at half its rate. The bench
 * recomputes the character time from the whole register state (UBRR0, U2X0, UCSZ0, UPM0, USBS0) after
 * a write to any of them, as the datasheet gives it.
 *
 * Both ends of the line have a rate and a frame format: a character that crosses it while they
 * disagree beyond what the receiver tolerates stops the bench (line_mismatch).
 */
#include <string.h>

#include "avr_uart.h"
#include "sim_io.h"
#include "bench_internal.h"

#define UART_NAME '0'
#define UART_DEFAULT_BAUD 115200u
#define UART_DEFAULT_DATA_BITS 8u

/* ATmega328P datasheet §20.3.1, Table 20-1: one bit lasts 16 (U2X0 = 0) or 8 (U2X0 = 1) times
 * (UBRR0 + 1) clock cycles; §20.4 frame: start bit, 5..9 data bits, optional parity, 1 or 2 stop. */
#define UART_CLOCKS_PER_BIT_NORMAL 16u
#define UART_CLOCKS_PER_BIT_U2X 8u
#define UART_UCSRC_UPM_SHIFT 4  /* UPM01:0 in UCSR0C bits 5:4 (§20.11.4): 00 = no parity */
#define UART_UCSRC_UPM_MASK 0x3u
static const uint8_t UART_DATA_BITS[8] = {5, 6, 7, 8, 8, 8, 8, 9}; /* UCSZ02:0, Table 20-11 */

/* The firmware's line from its whole register state (§20.3.1, Table 20-1; §20.4; §20.11): one bit
 * lasts 16 (U2X0 = 0) or 8 (U2X0 = 1) times (UBRR0 + 1) clocks; a frame is start + data + parity +
 * stop bits. */
static lle_uart_line_t firmware_line(const avr_t *avr, const avr_uart_t *p)
{
	uint32_t ubrr = avr_regbit_get((avr_t *)avr, p->ubrrl) | (uint32_t)avr_regbit_get((avr_t *)avr, p->ubrrh) << 8;
	bool u2x = avr_regbit_get((avr_t *)avr, p->u2x);
	uint8_t size = (uint8_t)(avr_regbit_get((avr_t *)avr, p->ucsz) | avr_regbit_get((avr_t *)avr, p->ucsz2) << 2);
	lle_uart_line_t line = {
		.clocks_per_bit = (u2x ? UART_CLOCKS_PER_BIT_U2X : UART_CLOCKS_PER_BIT_NORMAL) * (ubrr + 1),
		.data_bits = UART_DATA_BITS[size & 7],
		.parity = (uint8_t)(avr->data[p->r_ucsrc] >> UART_UCSRC_UPM_SHIFT & UART_UCSRC_UPM_MASK),
		.stop_bits = (uint8_t)(1 + avr_regbit_get((avr_t *)avr, p->usbs)),
		.u2x = u2x,
	};
	return line;
}

static uint32_t frame_bits(const lle_uart_line_t *line)
{
	return 1u + line->data_bits + (line->parity != 0) + line->stop_bits;
}

/* Recompute simavr's character time from every register it depends on, whatever the write order:
 * avr-libc's <util/setbaud.h> writes UBRR0H, UBRR0L and then U2X0, Arduino's HardwareSerial U2X0
 * first, and UCSR0C (frame format) may come last of all. */
static void update_char_time(lle_board_t *board)
{
	avr_uart_t *p = board->uart.simavr;
	lle_uart_line_t line = firmware_line(board->avr, p);
	p->cycles_per_byte = (avr_cycle_count_t)line.clocks_per_bit * frame_bits(&line);
}

/* I/O write hook on UBRR0L, UBRR0H, UCSR0A, UCSR0B and UCSR0C, in place of simavr's (or of the plain
 * store when simavr has none): let simavr do its part, then correct the timing. */
static void on_line_register_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	lle_board_t *board = param;
	lle_uart_bridge_t *u = &board->uart;
	for (int i = 0; i < u->hook_count; i++) {
		if (u->hooks[i].addr != addr)
			continue;
		if (u->hooks[i].write)
			u->hooks[i].write(avr, addr, v, u->hooks[i].param);
		else
			avr_core_watch_write(avr, addr, v);
	}
	update_char_time(board);
}

static avr_uart_t *find_uart(avr_t *avr)
{
	for (avr_io_t *io = avr->io_port; io; io = io->next)
		if (io->kind && strcmp(io->kind, "uart") == 0 && ((avr_uart_t *)io)->name == UART_NAME)
			return (avr_uart_t *)io;
	return NULL;
}

static int fix_char_time(lle_board_t *board)
{
	avr_t *avr = board->avr;
	avr_uart_t *p = find_uart(avr);
	if (!p)
		return lle_fail(board->bench, LLE_ERR_ARG, "board '%s' has no UART%c", board->name, UART_NAME);
	board->uart.simavr = p;
	const uint16_t regs[] = {p->ubrrl.reg, p->ubrrh.reg, p->r_ucsra, p->r_ucsrb, p->r_ucsrc};
	lle_uart_bridge_t *u = &board->uart;
	for (size_t i = 0; i < sizeof(regs) / sizeof(regs[0]); i++) {
		avr_io_addr_t io = AVR_DATA_TO_IO(regs[i]);
		bool seen = false;
		for (int k = 0; k < u->hook_count; k++)
			seen |= u->hooks[k].addr == regs[i];
		if (seen || !regs[i])
			continue;
		u->hooks[u->hook_count++] = (lle_uart_hook_t){.addr = regs[i], .write = avr->io[io].w.c,
		                                              .param = avr->io[io].w.param};
		avr->io[io].w.c = on_line_register_write;
		avr->io[io].w.param = board;
	}
	return LLE_OK;
}

/* ATmega328P datasheet §20.8.3 (asynchronous operational range): a receiver sampling S times per bit
 * takes a frame of D data + parity bits whose bit rate is R times its own when
 *   Rslow = (D + 1) S / (S - 1 + D S + SF)  <=  R  <=  Rfast = (D + 2) S / ((D + 1) S + SM),
 * SF and SM the first and middle samples of the majority vote: S = 16, SF = 8, SM = 9 at normal speed,
 * S = 8, SF = 4, SM = 5 with U2X0 (8N1: 95.36 .. 104.58 % and 96.00 .. 103.90 %, Tables 20-2, 20-3).
 * The host's UART is taken to sample 16 times per bit, as the UNO's ATmega16U2 and the common USB
 * bridges do. */
static bool receiver_accepts(double ratio, unsigned d, bool u2x)
{
	double s = u2x ? 8.0 : 16.0, sf = u2x ? 4.0 : 8.0, sm = u2x ? 5.0 : 9.0;
	double slow = (d + 1) * s / (s - 1 + d * s + sf), fast = (d + 2) * s / ((d + 1) * s + sm);
	return ratio >= slow && ratio <= fast;
}

static const char PARITY_LETTER[4] = {'N', '?', 'E', 'O'}; /* UPM01:0 (§20.11.4) */

/* A character crosses the line: stop the bench if the receiver at the other end could not read it.
 * The host end is the host line (lle_uart_set_baud / _format); the stop bits need not agree (a receiver
 * checks only the first, §20.7.1). Modelling the garbage a real port would read instead is not worth
 * it: a mismatch is always a set-up mistake, and the message says which figures disagree. */
static bool line_mismatch(lle_board_t *board, bool to_board)
{
	lle_uart_bridge_t *u = &board->uart;
	lle_uart_line_t fw = firmware_line(board->avr, u->simavr);
	double fw_baud = (double)board->avr->frequency / fw.clocks_per_bit;
	double ratio = to_board ? u->baud / fw_baud : fw_baud / u->baud;
	unsigned d = fw.data_bits + (fw.parity != 0);
	bool ok = fw.data_bits == u->host_data_bits && fw.parity == u->host_parity &&
	          receiver_accepts(ratio, d, to_board && fw.u2x);
	if (ok)
		return false;
	lle_bench_t *bench = board->bench;
	lle_fail(bench, LLE_ERR_UART,
	         "board '%s': UART line mismatch %s: the firmware's USART0 is at %.0f baud %u%c%u (UBRR0 %u, U2X0 "
	         "%d), the host line at %u baud %u%c1; a real port would %s garbage and framing errors "
	         "(ATmega328P §20.8.3): open the port at the firmware's rate and format",
	         board->name, to_board ? "host -> board" : "board -> host", fw_baud, fw.data_bits,
	         PARITY_LETTER[fw.parity & 3], fw.stop_bits, fw.clocks_per_bit / (fw.u2x ? 8 : 16) - 1, fw.u2x,
	         u->baud, u->host_data_bits, PARITY_LETTER[u->host_parity & 3], to_board ? "deliver" : "read");
	bench->status = LLE_ERR_UART;
	return true;
}

static void send_next(lle_board_t *board, uint32_t value, void *ctx);

/* The host line's character: start + data + parity + one stop bit. */
static uint64_t char_time_ns(const lle_uart_bridge_t *u)
{
	uint64_t bits = 1u + u->host_data_bits + (u->host_parity != 0) + 1u;
	return (LLE_NS_PER_S * bits + u->baud / 2) / u->baud;
}

/* Start the line if it is idle, there is something to send and the receiver has room. */
static void kick(lle_board_t *board)
{
	lle_uart_bridge_t *u = &board->uart;
	if (u->sending || !u->rx_ready || !u->to_board.len)
		return;
	u->sending = true;
	lle_event_post(board, lle_board_time(board) + char_time_ns(u), send_next, NULL, 0);
}

/* Event: one character has crossed the line; hand it to the receiver and start the next. */
static void send_next(lle_board_t *board, uint32_t value, void *ctx)
{
	(void)value;
	(void)ctx;
	lle_uart_bridge_t *u = &board->uart;
	u->sending = false;
	if (!u->rx_ready || !u->to_board.len)
		return;
	if (avr_regbit_get(board->avr, u->simavr->rxen) && line_mismatch(board, true))
		return;
	uint8_t byte;
	lle_bytes_pop(&u->to_board, &byte, 1);
	avr_raise_irq(u->irq + UART_IRQ_INPUT, byte);
	kick(board);
}

/* Hook UART_IRQ_OUTPUT: the firmware wrote UDR0. */
static void on_tx(struct avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	lle_board_t *board = param;
	lle_bench_t *bench = board->bench;
	if (line_mismatch(board, false))
		return;
	if (!lle_bytes_push(&board->uart.to_host, (uint8_t)value, lle_board_time(board)))
		lle_fail(bench, LLE_ERR_SYS, "out of memory buffering UART output of board '%s'", board->name);
	if (bench->wait_board == board && bench->running
	    && (board->uart.to_host.len >= bench->wait_bytes || (int)(uint8_t)value == bench->wait_byte))
		lle_board_limit_slice(bench->running, lle_board_time(board));
}

/* Hook UART_IRQ_OUT_XOFF: the receive FIFO is full, hold the line. */
static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	lle_board_t *board = param;
	if (value)
		board->uart.rx_ready = false;
}

/* Hook UART_IRQ_OUT_XON: the receive FIFO has room again. */
static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	lle_board_t *board = param;
	if (value) {
		board->uart.rx_ready = true;
		kick(board);
	}
}

int lle_uart_attach(lle_board_t *board)
{
	lle_uart_bridge_t *u = &board->uart;
	avr_t *avr = board->avr;
	u->baud = UART_DEFAULT_BAUD;
	u->host_data_bits = UART_DEFAULT_DATA_BITS;
	u->host_parity = 0;
	u->rx_ready = true;
	u->irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ(UART_NAME), UART_IRQ_INPUT);
	if (!u->irq)
		return lle_fail(board->bench, LLE_ERR_ARG, "board '%s' has no UART%c", board->name, UART_NAME);
	uint32_t flags = 0;
	avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS(UART_NAME), &flags);
	flags &= ~(uint32_t)(AVR_UART_FLAG_POLL_SLEEP | AVR_UART_FLAG_STDIO);
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS(UART_NAME), &flags);
	avr_irq_register_notify(u->irq + UART_IRQ_OUTPUT, on_tx, board);
	avr_irq_register_notify(u->irq + UART_IRQ_OUT_XOFF, on_xoff, board);
	avr_irq_register_notify(u->irq + UART_IRQ_OUT_XON, on_xon, board);
	return fix_char_time(board);
}

void lle_uart_reset(lle_board_t *board)
{
	board->uart.rx_ready = true;
	kick(board);
}

void lle_uart_detach(lle_board_t *board)
{
	lle_uart_close_pty(board->bench, board->index);
	lle_bytes_free(&board->uart.to_board);
	lle_bytes_free(&board->uart.to_host);
}

int lle_uart_set_baud(lle_bench_t *bench, int index, uint32_t baud)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board || baud == 0)
		return lle_fail(bench, LLE_ERR_ARG, "no board %d or zero baud rate", index);
	board->uart.baud = baud;
	return LLE_OK;
}

int lle_uart_set_format(lle_bench_t *bench, int index, int data_bits, char parity)
{
	lle_board_t *board = lle_board_get(bench, index);
	const char *letters = "NEO";
	const char *at = parity ? strchr(letters, parity) : NULL;
	if (!board || data_bits < 5 || data_bits > 8 || !at)
		return lle_fail(bench, LLE_ERR_ARG, "no board %d, or not a host line format: %d data bits (5..8), "
		                "parity '%c' (N, E or O)", index, data_bits, parity ? parity : '?');
	board->uart.host_data_bits = (uint8_t)data_bits;
	board->uart.host_parity = (uint8_t)(at == letters ? 0 : at == letters + 1 ? 2 : 3);
	return LLE_OK;
}

int lle_uart_write(lle_bench_t *bench, int index, const uint8_t *data, size_t len)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board)
		return lle_fail(bench, LLE_ERR_ARG, "no board %d", index);
	uint64_t now = lle_board_time(board);
	for (size_t i = 0; i < len; i++)
		if (!lle_bytes_push(&board->uart.to_board, data[i], now))
			return lle_fail(bench, LLE_ERR_SYS, "out of memory queueing UART input");
	kick(board);
	return LLE_OK;
}

size_t lle_uart_read(lle_bench_t *bench, int index, uint8_t *buf, size_t len)
{
	lle_board_t *board = lle_board_get(bench, index);
	return board ? lle_bytes_pop(&board->uart.to_host, buf, len) : 0;
}

long lle_uart_find(const lle_bench_t *bench, int index, uint8_t byte, uint64_t *t_ns)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board || !board->uart.to_host.len)
		return -1;
	const lle_bytes_t *out = &board->uart.to_host;
	const uint8_t *at = memchr(out->data + out->head, byte, out->len);
	if (!at)
		return -1;
	size_t offset = (size_t)(at - out->data);
	if (t_ns)
		*t_ns = out->t_ns[offset];
	return (long)(offset - out->head);
}

size_t lle_uart_available(const lle_bench_t *bench, int index)
{
	lle_board_t *board = lle_board_get(bench, index);
	return board ? board->uart.to_host.len : 0;
}

size_t lle_uart_host_pending(const lle_bench_t *bench, int index)
{
	lle_board_t *board = lle_board_get(bench, index);
	return board ? board->uart.to_board.len : 0;
}

void lle_uart_discard_host_pending(lle_bench_t *bench, int index)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (board)
		lle_bytes_pop(&board->uart.to_board, NULL, board->uart.to_board.len);
}

uint64_t lle_uart_oldest_ns(const lle_bench_t *bench, int index)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board || !board->uart.to_host.len)
		return UINT64_MAX;
	return board->uart.to_host.t_ns[board->uart.to_host.head];
}
