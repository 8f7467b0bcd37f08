/*
 * bench.c — the bench: boards in one simulated clock, run in conservative lockstep.
 *
 * Lockstep rule: the board that is furthest behind runs next, and no board may run more than one
 * quantum beyond the earliest time another board can next act (its own time while awake; its next
 * timer or pending event while asleep). Every cross-board link has a latency of at least one
 * quantum, so an event always reaches its receiver at or after the receiver's present: delivered at
 * the sender's timestamp plus the latency, never early, never reordered. A sleeping board is skipped
 * to its next timer at no cost, which is what makes idle free.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <fcntl.h>
#include <string.h>
#include <unistd.h>

#include "bench_internal.h"

int lle_api_version(void)
{
	return LLE_API_VERSION;
}

lle_bench_t *lle_bench_new(uint64_t seed)
{
	lle_bench_t *bench = calloc(1, sizeof(*bench));
	if (!bench)
		return NULL;
	bench->seed = seed;
	bench->quantum_ns = LLE_DEFAULT_QUANTUM_NS;
	bench->batch_cycles = LLE_DEFAULT_BATCH_CYCLES;
	bench->strict = true;
	lle_air_seed(bench);
	lle_log_install();
	return bench;
}

void lle_bench_free(lle_bench_t *bench)
{
	if (!bench)
		return;
	lle_parts_free(bench);
	lle_air_free(bench);
	for (int i = 0; i < bench->board_count; i++)
		lle_board_unload(&bench->boards[i]);
	for (int i = 0; i < bench->watch_count; i++) {
		free(bench->watches[i].t_ns);
		free(bench->watches[i].value);
	}
	free(bench->link_trace);
	free(bench->log);
	free(bench);
}

const char *lle_bench_error(const lle_bench_t *bench)
{
	return bench->error;
}

int lle_fail(lle_bench_t *bench, int status, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(bench->error, sizeof(bench->error), fmt, ap);
	va_end(ap);
	return status;
}

lle_board_t *lle_board_get(const lle_bench_t *bench, int index)
{
	if (index < 0 || index >= bench->board_count)
		return NULL;
	return (lle_board_t *)&bench->boards[index];
}

/* The most a board can pass the end of its slice: the longest instruction (or interrupt entry,
 * ATmega328P datasheet §7.7: 4 cycles) started just before it, simavr's extra cycle at the end of a
 * sleep step, and the slice-end timer's own re-arm. */
#define LLE_OVERSHOOT_CYCLES 8u

static uint64_t overshoot_ns(const lle_board_t *board)
{
	return (LLE_OVERSHOOT_CYCLES * LLE_NS_PER_S + board->avr->frequency - 1) / board->avr->frequency;
}

static uint64_t min_link_latency(const lle_bench_t *bench)
{
	uint64_t latency = bench->air.radio_count ? lle_air_min_latency_ns() : UINT64_MAX;
	for (int i = 0; i < bench->link_count; i++)
		if (bench->links[i].latency_ns < latency)
			latency = bench->links[i].latency_ns;
	return latency;
}

int lle_bench_set_quantum_ns(lle_bench_t *bench, uint64_t quantum_ns)
{
	uint64_t latency = min_link_latency(bench);
	for (int i = 0; i < bench->board_count; i++)
		if (quantum_ns < 2 * overshoot_ns(&bench->boards[i]))
			return lle_fail(bench, LLE_ERR_ARG,
			                "quantum %llu ns is below twice what board '%s' can overshoot a slice (%llu ns)",
			                (unsigned long long)quantum_ns, bench->boards[i].name,
			                (unsigned long long)overshoot_ns(&bench->boards[i]));
	if (quantum_ns == 0)
		return lle_fail(bench, LLE_ERR_ARG, "quantum must be at least 1 ns");
	if (quantum_ns > latency)
		return lle_fail(bench, LLE_ERR_ARG,
		                "quantum %llu ns exceeds the smallest cross-board latency (%llu ns): an event "
		                "could reach a board in its past",
		                (unsigned long long)quantum_ns, (unsigned long long)latency);
	bench->quantum_ns = quantum_ns;
	return LLE_OK;
}

void lle_bench_set_strict(lle_bench_t *bench, int strict)
{
	bench->strict = strict != 0;
}

uint64_t lle_bench_quantum_ns(const lle_bench_t *bench)
{
	return bench->quantum_ns;
}

int lle_bench_set_batch_cycles(lle_bench_t *bench, uint64_t cycles)
{
	if (cycles == 0)
		return lle_fail(bench, LLE_ERR_ARG, "batch must be at least 1 cycle");
	bench->batch_cycles = cycles;
	for (int i = 0; i < bench->board_count; i++)
		bench->boards[i].avr->run_cycle_limit = cycles;
	return LLE_OK;
}

int lle_bench_add_board(lle_bench_t *bench, const char *name, const char *elf_path, const char *expect_mcu,
                        uint32_t expect_f_cpu, const char *expect_revision, const char *expect_role,
                        uint32_t vcc_mv, uint32_t avcc_mv, uint32_t aref_mv)
{
	if (bench->board_count == LLE_MAX_BOARDS)
		return lle_fail(bench, LLE_ERR_ARG, "a bench holds at most %d boards", LLE_MAX_BOARDS);
	if (!name || !*name || strlen(name) >= LLE_NAME_LEN)
		return lle_fail(bench, LLE_ERR_ARG, "board name must be 1..%d characters", LLE_NAME_LEN - 1);
	if (lle_bench_board_index(bench, name) >= 0)
		return lle_fail(bench, LLE_ERR_ARG, "board '%s' is already on the bench", name);
	if (lle_bench_now_ns(bench) != 0)
		return lle_fail(bench, LLE_ERR_ARG, "boards must be added before the bench runs");
	lle_board_t *board = &bench->boards[bench->board_count];
	int rc = lle_board_load(bench, board, name, elf_path, expect_mcu, expect_f_cpu, expect_revision,
	                        expect_role, vcc_mv, avcc_mv, aref_mv);
	if (rc < 0)
		return rc;
	board->index = bench->board_count;
	board->avr->run_cycle_limit = bench->batch_cycles;
	return bench->board_count++;
}

int lle_bench_board_count(const lle_bench_t *bench)
{
	return bench->board_count;
}

int lle_bench_board_index(const lle_bench_t *bench, const char *name)
{
	for (int i = 0; i < bench->board_count; i++)
		if (strcmp(bench->boards[i].name, name) == 0)
			return i;
	return -1;
}

uint64_t lle_bench_now_ns(const lle_bench_t *bench)
{
	uint64_t now = UINT64_MAX;
	for (int i = 0; i < bench->board_count; i++) {
		uint64_t t = lle_board_time(&bench->boards[i]);
		if (t < now)
			now = t;
	}
	return bench->board_count ? now : 0;
}

/* The latest time board k may run to without overtaking what another board could still send it:
 * a quantum past the earliest next activity of any other board, less what a slice can overshoot. */
static uint64_t slice_end(const lle_bench_t *bench, int k, uint64_t t_end)
{
	const lle_board_t *me = &bench->boards[k];
	uint64_t end = t_end;
	if (bench->board_count == 1) {
		uint64_t chunk = lle_board_time(me) + LLE_SOLO_CHUNK_NS;
		return chunk < end ? chunk : end;
	}
	uint64_t lead = bench->quantum_ns - overshoot_ns(me);
	for (int i = 0; i < bench->board_count; i++) {
		if (i == k)
			continue;
		uint64_t next = lle_board_next_activity_ns(&bench->boards[i]);
		if (next != UINT64_MAX && next + lead < end)
			end = next + lead;
	}
	return end;
}

static bool wait_satisfied(const lle_bench_t *bench)
{
	if (!bench->wait_board)
		return false;
	const lle_bytes_t *out = &bench->wait_board->uart.to_host;
	return out->len >= bench->wait_bytes
	       || (bench->wait_byte >= 0 && out->len && memchr(out->data + out->head, bench->wait_byte, out->len));
}

static bool any_pty(const lle_bench_t *bench)
{
	for (int i = 0; i < bench->board_count; i++)
		if (bench->boards[i].uart.pty_master >= 0)
			return true;
	return false;
}

static int run_lockstep(lle_bench_t *bench, uint64_t t_ns)
{
	bool pty = any_pty(bench);
	if (pty)
		lle_pty_pump_all(bench);
	while (!wait_satisfied(bench)) {
		int k = 0;
		uint64_t behind = lle_board_time(&bench->boards[0]);
		for (int i = 1; i < bench->board_count; i++) {
			uint64_t t = lle_board_time(&bench->boards[i]);
			if (t < behind) {
				behind = t;
				k = i;
			}
		}
		if (behind >= t_ns)
			break;
		uint64_t end = slice_end(bench, k, t_ns);
		if (pty && end > behind + LLE_PTY_POLL_NS) /* look at the pty at least this often */
			end = behind + LLE_PTY_POLL_NS;
		if (end <= behind) /* cannot happen while every link latency >= quantum */
			return lle_fail(bench, LLE_ERR_CAUSALITY, "lockstep stalled: board '%s' at %llu ns may not advance",
			                bench->boards[k].name, (unsigned long long)behind);
		bench->running = &bench->boards[k];
		int rc = lle_board_run_to(&bench->boards[k], end);
		bench->running = NULL;
		if (rc == LLE_OK)
			rc = lle_parts_check(bench);
		if (rc < 0)
			return rc;
		if (pty)
			lle_pty_pump_all(bench);
	}
	return LLE_OK;
}

/* simavr prints banners and baud settings on stdout; the library's caller owns stdout. */
int lle_stdout_mute(void)
{
	fflush(stdout);
	int saved = dup(STDOUT_FILENO);
	int null = open("/dev/null", O_WRONLY);
	if (null >= 0) {
		dup2(null, STDOUT_FILENO);
		close(null);
	}
	return saved;
}

void lle_stdout_unmute(int saved)
{
	fflush(stdout);
	if (saved >= 0) {
		dup2(saved, STDOUT_FILENO);
		close(saved);
	}
}

static int run_muted(lle_bench_t *bench, uint64_t t_ns)
{
	if (bench->status != LLE_OK)
		return bench->status;
	if (bench->board_count == 0)
		return lle_fail(bench, LLE_ERR_ARG, "no boards on the bench");
	bench->target_ns = t_ns;
	int saved = lle_stdout_mute();
	int rc = run_lockstep(bench, t_ns);
	lle_stdout_unmute(saved);
	if (rc < 0)
		bench->status = rc;
	return rc;
}

int lle_bench_run_until(lle_bench_t *bench, uint64_t t_ns)
{
	bench->wait_board = NULL;
	return run_muted(bench, t_ns);
}

int lle_bench_run_until_uart_byte(lle_bench_t *bench, uint64_t t_ns, int board, size_t max_bytes, int byte)
{
	if (byte < -1 || byte > UINT8_MAX)
		return lle_fail(bench, LLE_ERR_ARG, "no such byte %d to wait for", byte);
	bench->wait_board = lle_board_get(bench, board);
	if (!bench->wait_board)
		return lle_fail(bench, LLE_ERR_ARG, "no board %d", board);
	bench->wait_bytes = max_bytes;
	bench->wait_byte = byte;
	int rc = run_muted(bench, t_ns);
	bench->wait_board = NULL;
	return rc;
}

int lle_bench_run_until_uart(lle_bench_t *bench, uint64_t t_ns, int board, size_t min_bytes)
{
	return lle_bench_run_until_uart_byte(bench, t_ns, board, min_bytes, -1);
}

uint64_t lle_board_now_ns(const lle_bench_t *bench, int board)
{
	lle_board_t *b = lle_board_get(bench, board);
	return b ? lle_board_time(b) : 0;
}

uint64_t lle_board_cycles(const lle_bench_t *bench, int board)
{
	lle_board_t *b = lle_board_get(bench, board);
	return b ? b->avr->cycle : 0;
}

uint32_t lle_board_frequency(const lle_bench_t *bench, int board)
{
	lle_board_t *b = lle_board_get(bench, board);
	return b ? b->avr->frequency : 0;
}

uint32_t lle_board_pc(const lle_bench_t *bench, int board)
{
	lle_board_t *b = lle_board_get(bench, board);
	return b ? b->avr->pc : 0;
}

uint64_t lle_board_slices(const lle_bench_t *bench, int board)
{
	lle_board_t *b = lle_board_get(bench, board);
	return b ? b->slices : 0;
}

uint64_t lle_board_steps(const lle_bench_t *bench, int board)
{
	lle_board_t *b = lle_board_get(bench, board);
	return b ? b->steps : 0;
}

uint64_t lle_board_sleep_cycles(const lle_bench_t *bench, int board)
{
	lle_board_t *b = lle_board_get(bench, board);
	return b ? b->sleep_cycles : 0;
}

size_t lle_log_read(lle_bench_t *bench, char *buf, size_t len)
{
	size_t n = bench->log_len < len ? bench->log_len : len;
	memcpy(buf, bench->log, n);
	memmove(bench->log, bench->log + n, bench->log_len - n);
	bench->log_len -= n;
	return n;
}
