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
 * host sending back to back. The bench recomputes the character time from the registers after each
 * UBRR0L write, as the datasheet gives it.
 */
#include <string.h>

#include "avr_uart.h"
#include "sim_io.h"
#include "bench_internal.h"

#define UART_NAME '0'
#define UART_BITS_PER_CHAR 10u /* 8N1: start + 8 data + stop (ATmega328P datasheet §19.4, frame formats) */
#define UART_DEFAULT_BAUD 115200u

/* ATmega328P datasheet §20.3.1, Table 20-1: one bit lasts 16 (U2X0 = 0) or 8 (U2X0 = 1) times
 * (UBRR0 + 1) clock cycles; §20.4 frame: start bit, 5..9 data bits, optional parity, 1 or 2 stop. */
#define UART_CLOCKS_PER_BIT_NORMAL 16u
#define UART_CLOCKS_PER_BIT_U2X 8u
#define UART_UCSRC_UPM_SHIFT 4  /* UPM01:0 in UCSR0C bits 5:4 (§20.11.4): 00 = no parity */
#define UART_UCSRC_UPM_MASK 0x3u
static const uint8_t UART_DATA_BITS[8] = {5, 6, 7, 8, 8, 8, 8, 9}; /* UCSZ02:0, Table 20-11 */

/* I/O write hook on UBRR0L, in place of simavr's: let simavr configure, then correct its timing. */
static void on_baud_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	lle_board_t *board = param;
	avr_uart_t *p = board->uart.simavr;
	board->uart.simavr_baud_write(avr, addr, v, p);
	uint32_t ubrr = avr_regbit_get(avr, p->ubrrl) | (uint32_t)avr_regbit_get(avr, p->ubrrh) << 8;
	uint32_t clocks = avr_regbit_get(avr, p->u2x) ? UART_CLOCKS_PER_BIT_U2X : UART_CLOCKS_PER_BIT_NORMAL;
	uint8_t size = (uint8_t)(avr_regbit_get(avr, p->ucsz) | avr_regbit_get(avr, p->ucsz2) << 2);
	bool parity = (avr->data[p->r_ucsrc] >> UART_UCSRC_UPM_SHIFT & UART_UCSRC_UPM_MASK) != 0;
	uint32_t bits = 1 + UART_DATA_BITS[size & 7] + parity + 1 + avr_regbit_get(avr, p->usbs);
	p->cycles_per_byte = (avr_cycle_count_t)clocks * (ubrr + 1) * bits;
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
	avr_io_addr_t io = AVR_DATA_TO_IO(p->ubrrl.reg);
	if (avr->io[io].w.param != p) /* someone else shares the register: do not guess */
		return lle_fail(board->bench, LLE_ERR_SYS, "board '%s': UBRR0L has an unexpected write handler", board->name);
	board->uart.simavr = p;
	board->uart.simavr_baud_write = avr->io[io].w.c;
	avr->io[io].w.c = on_baud_write;
	avr->io[io].w.param = board;
	return LLE_OK;
}

static void send_next(lle_board_t *board, uint32_t value, void *ctx);

static uint64_t char_time_ns(const lle_uart_bridge_t *u)
{
	return (LLE_NS_PER_S * UART_BITS_PER_CHAR + u->baud / 2) / u->baud;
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
	if (!lle_bytes_push(&board->uart.to_host, (uint8_t)value, lle_board_time(board)))
		lle_fail(bench, LLE_ERR_SYS, "out of memory buffering UART output of board '%s'", board->name);
	if (bench->wait_board == board && board->uart.to_host.len >= bench->wait_bytes && bench->running)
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
