/*
 * board.c — one AVR board under simavr: load and check its ELF, skip sleep instantly, run it in
 * bounded slices, and report crashes with the board's name and PC.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_ioport.h"
#include "sim_elf.h"
#include "bench_internal.h"

/* simavr's elf_firmware_t grows at its end when built with ELF_SYMBOLS; leave room for either. */
typedef union {
	elf_firmware_t fw;
	uint8_t room[sizeof(elf_firmware_t) + 256];
} firmware_buf_t;

/* avr->sleep: simavr's default sleeps in wall time; here sleeping only skips cycles. */
static void sleep_skip(avr_t *avr, avr_cycle_count_t how_long)
{
	lle_board_t *board = lle_board_of(avr);
	if (board)
		board->sleep_cycles += how_long + 1;
}

static int check_expected(lle_bench_t *bench, const char *name, const char *elf_path, const char *what,
                          const char *found, const char *expected)
{
	if (expected && strcmp(found, expected) != 0)
		return lle_fail(bench, LLE_ERR_ELF, "board '%s': %s was built for %s '%s', the board file says '%s'",
		                name, elf_path, what, *found ? found : "(none)", expected);
	return LLE_OK;
}

static int check_mmcu(lle_bench_t *bench, const char *name, const char *elf_path, const char *expect_mcu,
                      uint32_t expect_f_cpu, const char *expect_revision, const char *expect_role)
{
	lle_mmcu_info_t info;
	char err[256];
	if (lle_mmcu_read(elf_path, &info, err, sizeof(err)) < 0)
		return lle_fail(bench, LLE_ERR_ELF, "board '%s': %s", name, err);
	int rc = check_expected(bench, name, elf_path, "MCU", info.mcu, expect_mcu);
	if (rc == LLE_OK)
		rc = check_expected(bench, name, elf_path, "board revision", info.revision, expect_revision);
	if (rc == LLE_OK)
		rc = check_expected(bench, name, elf_path, "role", info.role, expect_role);
	if (rc == LLE_OK && expect_f_cpu && info.f_cpu != expect_f_cpu)
		rc = lle_fail(bench, LLE_ERR_ELF, "board '%s': %s was built for F_CPU %u Hz, the board file says %u Hz",
		              name, elf_path, info.f_cpu, expect_f_cpu);
	return rc;
}

/* The SRAM painted at power-up: the C runtime then writes .data and .bss, and the stack overwrites
 * the paint as it grows down from RAMEND, so the lowest address still painted above the static data
 * is how deep the stack has ever reached (lle_board_stack_peak). simavr's avr_reset clears only the
 * I/O registers, so the paint, like the stack's mark, outlives the board's later resets. Real SRAM
 * powers up with arbitrary contents (ATmega328P §8.3), so the firmware may not tell the difference. */
#define LLE_STACK_PAINT 0xAAu

static void paint_sram(avr_t *avr)
{
	memset(avr->data + avr->ioend + 1, LLE_STACK_PAINT, avr->ramend - avr->ioend);
}

int64_t lle_board_stack_peak(const lle_bench_t *bench, int index, uint32_t static_end)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board)
		return lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "no board %d", index);
	avr_t *avr = board->avr;
	if (static_end <= avr->ioend || static_end > avr->ramend + 1u)
		return lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "board '%s': static data end 0x%x outside SRAM",
		                board->name, static_end);
	uint32_t a = static_end;
	while (a <= avr->ramend && avr->data[a] == LLE_STACK_PAINT)
		a++;
	return (int64_t)(avr->ramend + 1u - a);
}

int lle_board_load(lle_bench_t *bench, lle_board_t *board, const char *name, const char *elf_path,
                   const char *expect_mcu, uint32_t expect_f_cpu, const char *expect_revision,
                   const char *expect_role, uint32_t vcc_mv, uint32_t avcc_mv, uint32_t aref_mv)
{
	int rc = check_mmcu(bench, name, elf_path, expect_mcu, expect_f_cpu, expect_revision, expect_role);
	if (rc < 0)
		return rc;

	firmware_buf_t *buf = calloc(1, sizeof(*buf));
	if (!buf)
		return lle_fail(bench, LLE_ERR_SYS, "out of memory loading %s", elf_path);
	int saved = lle_stdout_mute();
	avr_t *avr = NULL;
	if (elf_read_firmware(elf_path, &buf->fw) == 0)
		avr = avr_make_mcu_by_name(buf->fw.mmcu);
	if (avr && avr_init(avr) != 0) {
		free(avr);
		avr = NULL;
	}
	if (avr) {
		memset(board, 0, sizeof(*board));
		board->bench = bench;
		board->avr = avr;
		lle_board_register(avr, board);
		avr_load_firmware(avr, &buf->fw);
		paint_sram(avr);
	}
	lle_stdout_unmute(saved);
	free(buf);
	if (!avr)
		return lle_fail(bench, LLE_ERR_ELF, "board '%s': simavr could not load %s", name, elf_path);

	snprintf(board->name, sizeof(board->name), "%s", name);
	board->uart.pty_master = -1;
	avr->sleep = sleep_skip;
	avr->vcc = vcc_mv;
	avr->avcc = avcc_mv;
	avr->aref = aref_mv;
	avr->log = LOG_WARNING;
	rc = lle_extint_fix_install(board);
	if (rc >= 0)
		rc = lle_spi_fix_install(board);
	if (rc >= 0)
		rc = lle_reset_install(board);
	return rc < 0 ? rc : lle_uart_attach(board);
}

void lle_board_unload(lle_board_t *board)
{
	if (!board->avr)
		return;
	lle_gdb_free(board);
	lle_uart_detach(board);
	lle_event_queue_free(&board->events);
	lle_board_register(board->avr, NULL);
	avr_terminate(board->avr);
	free(board->avr);
	board->avr = NULL;
}

/*
 * Cycle timer that marks the end of a slice: simavr batches instructions and skips sleep only up to
 * the next timer. It re-arms itself one cycle on, because simavr processes due timers and then, if
 * the board is asleep, skips to the *next* timer in the same step: a board that fell asleep right at
 * the end of its slice would otherwise jump to its next wake-up (or 1000 cycles with none) and
 * overtake the other boards. lle_board_run_to cancels it when the slice is done.
 */
static avr_cycle_count_t slice_end_timer(avr_t *avr, avr_cycle_count_t when, void *param)
{
	(void)when;
	(void)param;
	return avr->cycle + 1;
}

static void arm_slice_end(lle_board_t *board)
{
	avr_t *avr = board->avr;
	uint64_t left = board->stop_cycle > avr->cycle ? board->stop_cycle - avr->cycle : 0;
	avr_cycle_timer_register(avr, left, slice_end_timer, board);
}

void lle_board_limit_slice(lle_board_t *board, uint64_t t_ns)
{
	uint64_t stop = lle_ns_to_cycles_ceil(board->avr, t_ns);
	if (stop < board->stop_cycle) {
		board->stop_cycle = stop;
		arm_slice_end(board);
	}
}

static int board_failure(lle_board_t *board, int state)
{
	lle_bench_t *bench = board->bench;
	board->failed = true;
	unsigned long long t = (unsigned long long)lle_board_time(board);
	if (state == cpu_Done)
		return lle_fail(bench, LLE_ERR_HALT,
		                "board '%s' halted at PC 0x%04x, t=%llu ns: it slept with interrupts disabled and "
		                "can never wake",
		                board->name, board->avr->pc, t);
	return lle_fail(bench, LLE_ERR_CRASH, "board '%s' crashed at PC 0x%04x, t=%llu ns%s%s", board->name,
	                board->avr->pc, t, board->last_error[0] ? ": " : "", board->last_error);
}

int lle_board_run_to(lle_board_t *board, uint64_t t_ns)
{
	avr_t *avr = board->avr;
	board->stop_cycle = lle_ns_to_cycles_ceil(avr, t_ns);
	if (avr->cycle >= board->stop_cycle)
		return LLE_OK;
	arm_slice_end(board);
	board->slices++;
	int rc = LLE_OK;
	while (avr->cycle < board->stop_cycle && rc == LLE_OK) {
		if (lle_reset_step(board)) { /* held in reset: time passes, nothing executes */
			lle_reset_hold_run(board);
			continue;
		}
		if (board->gdb && (rc = lle_gdb_before_step(board)) != LLE_OK)
			break;
		board->steps++;
		int state = avr_run(avr);
		if (state == cpu_Crashed || state == cpu_Done)
			rc = board_failure(board, state);
		else if (board->bench->status != LLE_OK)
			rc = board->bench->status;
		else if (board->last_error[0] && board->bench->strict)
			rc = board_failure(board, cpu_Crashed);
	}
	avr_cycle_timer_cancel(avr, slice_end_timer, board);
	return rc;
}

uint64_t lle_board_next_activity_ns(const lle_board_t *board)
{
	const avr_t *avr = board->avr;
	if (board->held_until_ns)
		return lle_reset_held_next_ns(board);
	if (avr->state != cpu_Sleeping || avr->interrupt_state != 0)
		return lle_board_time(board);
	const avr_cycle_timer_slot_t *slot = avr->cycle_timers.timer;
	if (!slot)
		return UINT64_MAX;
	uint64_t next = slot->when;
	for (; slot; slot = slot->next)
		if (slot->when < next)
			next = slot->when;
	return lle_cycles_to_ns(avr, next);
}

avr_irq_t *lle_board_pin_irq(lle_board_t *board, char port, int bit)
{
	if (bit < 0 || bit > 7)
		return NULL;
	return avr_io_getirq(board->avr, AVR_IOCTL_IOPORT_GETIRQ(port), IOPORT_IRQ_PIN0 + bit);
}

int lle_board_pin(const lle_bench_t *bench, int index, char port, int bit)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board)
		return lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "no board %d", index);
	avr_ioport_state_t state;
	if (bit < 0 || bit > 7 || avr_ioctl(board->avr, AVR_IOCTL_IOPORT_GETSTATE(port), &state) != 0)
		return lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "board '%s' has no pin P%c%d", board->name, port, bit);
	return (state.port >> bit) & 1;
}
