/*
 * pty_bridge.c — a board's UART on a pseudo-terminal of our own (simavr's uart_pty is not installed
 * by Debian and its stop function hangs). The master side is non-blocking and pumped from the run
 * loop; the bench keeps a slave descriptor open itself so the master never reads EIO while no
 * client is attached, and sets the line raw so bytes pass unchanged. Both descriptors are
 * close-on-exec: a program the host process starts must not hold the master, or closing the pty
 * (or the emulator dying) would not hang its client up (the client would wait, not fail).
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "bench_internal.h"

#define PTY_CHUNK 256
/* Paced runs advance in steps this long, so a byte from the pty waits at most this much. */
#define LLE_PACE_STEP_NS 200000ull

int lle_uart_open_pty(lle_bench_t *bench, int index, char *path_out, size_t path_len)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board)
		return lle_fail(bench, LLE_ERR_ARG, "no board %d", index);
	lle_uart_bridge_t *u = &board->uart;
	if (u->pty_master >= 0)
		return lle_fail(bench, LLE_ERR_ARG, "board '%s' already has a pty at %s", board->name, u->pty_path);
	int master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
	if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
		int err = errno;
		if (master >= 0)
			close(master);
		return lle_fail(bench, LLE_ERR_SYS, "cannot create a pseudo-terminal: %s", strerror(err));
	}
	snprintf(u->pty_path, sizeof(u->pty_path), "%s", ptsname(master));
	int slave = open(u->pty_path, O_RDWR | O_NOCTTY | O_CLOEXEC);
	struct termios tio;
	if (slave < 0 || tcgetattr(slave, &tio) != 0) {
		int err = errno;
		close(master);
		if (slave >= 0)
			close(slave);
		return lle_fail(bench, LLE_ERR_SYS, "cannot open %s: %s", u->pty_path, strerror(err));
	}
	cfmakeraw(&tio);
	tcsetattr(slave, TCSANOW, &tio);
	u->pty_master = master;
	u->pty_slave = slave;
	snprintf(path_out, path_len, "%s", u->pty_path);
	return LLE_OK;
}

void lle_uart_close_pty(lle_bench_t *bench, int index)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board || board->uart.pty_master < 0)
		return;
	close(board->uart.pty_master);
	close(board->uart.pty_slave);
	board->uart.pty_master = board->uart.pty_slave = -1;
	board->uart.pty_path[0] = 0;
}

int lle_uart_pump_pty(lle_bench_t *bench, int index)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board || board->uart.pty_master < 0)
		return 0;
	lle_uart_bridge_t *u = &board->uart;
	int moved = 0;
	uint8_t buf[PTY_CHUNK];
	ssize_t n;
	while ((n = read(u->pty_master, buf, sizeof(buf))) > 0) {
		lle_uart_write(bench, index, buf, (size_t)n);
		moved += (int)n;
	}
	while (u->to_host.len) {
		size_t chunk = u->to_host.len < sizeof(buf) ? u->to_host.len : sizeof(buf);
		n = write(u->pty_master, u->to_host.data + u->to_host.head, chunk);
		if (n <= 0)
			break; /* the client is not reading: keep the bytes, try again on the next pump */
		lle_bytes_pop(&u->to_host, NULL, (size_t)n);
		moved += (int)n;
	}
	return moved;
}

void lle_pty_pump_all(lle_bench_t *bench)
{
	for (int i = 0; i < bench->board_count; i++)
		if (bench->boards[i].uart.pty_master >= 0)
			lle_uart_pump_pty(bench, i);
}

static uint64_t wall_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * LLE_NS_PER_S + (uint64_t)ts.tv_nsec;
}

/* Wait (in wall time, at most max_ns) for input on any open pty. */
static void wait_pty_input(lle_bench_t *bench, uint64_t max_ns)
{
	struct pollfd fds[LLE_MAX_BOARDS];
	nfds_t n = 0;
	for (int i = 0; i < bench->board_count; i++)
		if (bench->boards[i].uart.pty_master >= 0)
			fds[n++] = (struct pollfd){.fd = bench->boards[i].uart.pty_master, .events = POLLIN};
	struct timespec ts = {.tv_sec = (time_t)(max_ns / LLE_NS_PER_S), .tv_nsec = (long)(max_ns % LLE_NS_PER_S)};
	ppoll(fds, n, &ts, NULL);
}

int lle_bench_run_paced(lle_bench_t *bench, uint64_t duration_ns, uint64_t *wall_origin_ns, uint64_t sim_origin_ns)
{
	uint64_t end = lle_bench_now_ns(bench) + duration_ns;
	if (!*wall_origin_ns)
		*wall_origin_ns = wall_ns();
	while (lle_bench_now_ns(bench) < end) {
		uint64_t sim = lle_bench_now_ns(bench) - sim_origin_ns;
		uint64_t wall = wall_ns() - *wall_origin_ns;
		if (sim > wall) { /* ahead of the wall clock: wait, but wake at once for pty input */
			wait_pty_input(bench, sim - wall);
			lle_pty_pump_all(bench);
			continue;
		}
		uint64_t step = lle_bench_now_ns(bench) + LLE_PACE_STEP_NS;
		int rc = lle_bench_run_until(bench, step < end ? step : end);
		if (rc < 0)
			return rc;
	}
	return LLE_OK;
}
