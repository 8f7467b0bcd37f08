/*
 * reset.c — resetting a board's MCU on the bench: power-on, external (RESET pin), brown-out and
 * watchdog resets, optionally held in reset for a while (ATmega328P datasheet §10 "System Control
 * and Reset").
 *
 * What a reset does here, as on the chip:
 *   - the MCU stops at once and, while held, executes nothing; its I/O registers take their reset
 *     values (0), so every pin is a tri-stated input without pull-up (§14.2.1, Table 14-1: DDxn = 0,
 *     PORTxn = 0 is "Tri-state (Hi-Z)"; §10.2: "the I/O ports of the AVR are immediately reset to
 *     their initial state when a reset source goes active"). A pin no part drives is raised floating
 *     (with its last level, simavr's IRQ_FLAG_FLOATING) so the parts on it see it let go;
 *   - when the reset is released the MCU starts from the reset vector with MCUSR telling the cause
 *     (§10.9.1): PORF, EXTRF, BORF, WDRF. A power-on reset clears the other flags; the others leave
 *     earlier flags set ("reset by a Power-on Reset, or by writing a logic zero to the flag");
 *   - after a watchdog reset the watchdog stays enabled (WDRF overrides WDE, §10.9.2 and §11.9.2) at
 *     its shortest timeout: simavr's watchdog does that itself in its reset hook, given its reset
 *     context, which is set here for every watchdog reset.
 * The chips around the MCU and the bench keep their state: only the MCU resets.
 *
 * simavr 1.6's avr_reset (sim_avr.c) drops every cycle timer of the avr (avr_cycle_timer_reset),
 * not only the MCU's own: also the bench's slice end and event delivery, and parts' timers (the
 * nRF24's next transition). The rule here: a timer whose param is the board itself (the bench's) or
 * the state of a part on the board (part.h) belongs to the world around the MCU; it is taken before
 * avr_reset and registered again at the same cycle after it. Every other timer is the MCU's own
 * (its peripherals', the SPI byte of spi_fix.c) and goes with the reset, as on the chip.
 *
 * simavr 1.6's watchdog (avr_watchdog.c) does not reset in its timer: it swaps avr->run for a
 * callback that calls avr_reset on the next avr_run, which would drop the bench's timers. So
 * lle_board_run_to asks lle_reset_step before every step; a swapped avr->run is handled here as a
 * watchdog reset, through the same path as any other reset.
 */
#include <stdio.h>
#include <string.h>

#include "avr_ioport.h"
#include "avr_watchdog.h"
#include "sim_cycle_timers.h"
#include "bench_internal.h"

#define IOPORT_KIND "port"
#define WATCHDOG_KIND "watchdog"
#define PORT_PINS 8
#define RESET_LOG_LEN 160

static const char *const CAUSE_NAMES[] = {
	[LLE_RESET_POWER_ON] = "power-on",
	[LLE_RESET_EXTERNAL] = "external",
	[LLE_RESET_BROWN_OUT] = "brown-out",
	[LLE_RESET_WATCHDOG] = "watchdog",
};
#define CAUSE_COUNT ((int)(sizeof(CAUSE_NAMES) / sizeof(CAUSE_NAMES[0])))

typedef struct kept_timer {
	avr_cycle_timer_t timer;
	void *param;
	avr_cycle_count_t when;
} kept_timer_t;

static avr_io_t *find_io(avr_t *avr, const char *kind, avr_io_t *after)
{
	for (avr_io_t *io = after ? after->next : avr->io_port; io; io = io->next)
		if (io->kind && strcmp(io->kind, kind) == 0)
			return io;
	return NULL;
}

/* The board's MCUSR flag for a cause, as simavr's core declares it (AVR_IO_REGBIT(MCUSR, ...)). */
static avr_regbit_t cause_flag(const avr_t *avr, int cause)
{
	switch (cause) {
	case LLE_RESET_POWER_ON:
		return avr->reset_flags.porf;
	case LLE_RESET_EXTERNAL:
		return avr->reset_flags.extrf;
	case LLE_RESET_BROWN_OUT:
		return avr->reset_flags.borf;
	default:
		return avr->reset_flags.wdrf;
	}
}

/* Does a cycle timer with this param belong to the bench or a part of this board (not the MCU)? */
static bool outlives_mcu(const lle_board_t *board, const void *param)
{
	const lle_bench_t *bench = board->bench;
	if (param == board)
		return true;
	for (int i = 0; i < bench->part_count; i++)
		if (bench->parts[i].board == board && bench->parts[i].state == param)
			return true;
	return false;
}

static size_t keep_timers(lle_board_t *board, kept_timer_t *kept)
{
	size_t n = 0;
	for (avr_cycle_timer_slot_t *t = board->avr->cycle_timers.timer; t && n < MAX_CYCLE_TIMERS; t = t->next)
		if (outlives_mcu(board, t->param))
			kept[n++] = (kept_timer_t){.timer = t->timer, .param = t->param, .when = t->when};
	return n;
}

static void rearm_timers(lle_board_t *board, const kept_timer_t *kept, size_t n)
{
	avr_t *avr = board->avr;
	for (size_t i = 0; i < n; i++)
		avr_cycle_timer_register(avr, kept[i].when > avr->cycle ? kept[i].when - avr->cycle : 0, kept[i].timer,
		                         kept[i].param);
}

/* simavr's watchdog resets through its reset context: armed here for a watchdog reset, disarmed
 * (avr->run given back) for any other, so that its reset hook sets WDE and WDRF exactly then. */
static void set_watchdog_context(avr_t *avr, bool watchdog)
{
	avr_watchdog_t *wd = (avr_watchdog_t *)find_io(avr, WATCHDOG_KIND, NULL);
	if (!wd)
		return;
	if (wd->reset_context.wdrf)
		avr->run = wd->reset_context.avr_run;
	wd->reset_context.wdrf = watchdog;
	wd->reset_context.avr_run = avr->run;
}

/* Every pin that no part drives lets go (§14.2.1): raised floating with its last level. DDR and
 * PORT are raised with their reset value 0 first, so that a later write of the old value is seen.
 * PINx has no reset value, it reads the pins (§14.4 "N/A"); avr_reset zeroed simavr's copy, so it
 * is given back the pins' levels (a part holding a pin low is still read low). */
static void tristate_pins(avr_t *avr)
{
	for (avr_io_t *io = find_io(avr, IOPORT_KIND, NULL); io; io = find_io(avr, IOPORT_KIND, io)) {
		avr_ioport_t *p = (avr_ioport_t *)io;
		avr_raise_irq(io->irq + IOPORT_IRQ_DIRECTION_ALL, 0);
		avr_raise_irq(io->irq + IOPORT_IRQ_REG_PORT, 0);
		uint8_t levels = 0;
		for (int bit = 0; bit < PORT_PINS; bit++)
			levels |= (uint8_t)((io->irq[IOPORT_IRQ_PIN0 + bit].value & 1u) << bit);
		avr->data[p->r_pin] = levels;
		for (int bit = 0; bit < PORT_PINS; bit++) {
			avr_irq_t *pin = io->irq + IOPORT_IRQ_PIN0 + bit;
			if ((p->external.pull_mask >> bit & 1) || (pin->flags & IRQ_FLAG_FLOATING))
				continue;
			pin->flags |= IRQ_FLAG_INIT; /* simavr's "not used yet": the raise is not filtered */
			avr_raise_irq_float(pin, pin->value, 1);
		}
	}
}

/* Hook on a port's IOPORT_IRQ_DIRECTION_ALL and IOPORT_IRQ_REG_PORT (raised with the new DDR or PORT
 * value before simavr updates the pins): a pin that is an output, or an input with its pull-up on,
 * is driven again, so it is no longer floating; the pin update that follows then reaches the parts. */
static void on_port_write(avr_irq_t *irq, uint32_t value, void *param)
{
	avr_ioport_t *p = param;
	avr_t *avr = p->io.avr;
	uint8_t ddr = avr->data[p->r_ddr], port = avr->data[p->r_port];
	if (irq == p->io.irq + IOPORT_IRQ_DIRECTION_ALL)
		ddr = (uint8_t)value;
	else
		port = (uint8_t)value;
	uint8_t driven = ddr | port; /* §14.2.1 Table 14-1: output, or input with pull-up */
	for (int bit = 0; bit < PORT_PINS; bit++) {
		avr_irq_t *pin = p->io.irq + IOPORT_IRQ_PIN0 + bit;
		if ((driven >> bit & 1) && (pin->flags & IRQ_FLAG_FLOATING)) {
			pin->flags &= (uint8_t)~IRQ_FLAG_FLOATING;
			pin->flags |= IRQ_FLAG_INIT;
		}
	}
}

int lle_reset_install(lle_board_t *board)
{
	avr_t *avr = board->avr;
	board->run = avr->run;
	for (avr_io_t *io = find_io(avr, IOPORT_KIND, NULL); io; io = find_io(avr, IOPORT_KIND, io)) {
		avr_irq_register_notify(io->irq + IOPORT_IRQ_DIRECTION_ALL, on_port_write, io);
		avr_irq_register_notify(io->irq + IOPORT_IRQ_REG_PORT, on_port_write, io);
	}
	if (!avr->reset_flags.porf.reg)
		return lle_fail(board->bench, LLE_ERR_SYS, "board '%s': simavr declares no MCUSR reset flags for %s",
		                board->name, avr->mmcu);
	return LLE_OK;
}

/* avr_reset with the world around the MCU kept: MCUSR set to mcusr afterwards. */
static void reset_core(lle_board_t *board, bool watchdog, uint8_t mcusr)
{
	avr_t *avr = board->avr;
	kept_timer_t kept[MAX_CYCLE_TIMERS];
	size_t n = keep_timers(board, kept);
	set_watchdog_context(avr, watchdog);
	avr_reset(avr);
	rearm_timers(board, kept, n);
	avr->data[avr->reset_flags.porf.reg] = mcusr;
	lle_extint_fix_reset(board);
	lle_uart_reset(board);
	tristate_pins(avr);
}

static void say(lle_board_t *board, const char *what, int cause)
{
	char text[RESET_LOG_LEN];
	snprintf(text, sizeof(text), "MCU %s (%s reset) at t=%llu ns", what, CAUSE_NAMES[cause],
	         (unsigned long long)lle_board_time(board));
	lle_log_append(board->bench, board->name, text);
}

static void assert_reset(lle_board_t *board, int cause, uint64_t hold_ns)
{
	avr_t *avr = board->avr;
	avr_regbit_t flag = cause_flag(avr, cause);
	uint8_t mcusr = cause == LLE_RESET_POWER_ON ? 0 : avr->data[flag.reg];
	mcusr |= (uint8_t)(flag.mask << flag.bit);
	board->resets++;
	board->held_cause = cause;
	board->held_until_ns = hold_ns ? lle_board_time(board) + hold_ns : 0;
	/* Held: the watchdog starts only once the reset is released. */
	reset_core(board, cause == LLE_RESET_WATCHDOG && !hold_ns, mcusr);
	say(board, hold_ns ? "held in reset" : "reset", cause);
}

bool lle_reset_step(lle_board_t *board)
{
	avr_t *avr = board->avr;
	if (!board->held_until_ns && avr->run != board->run) /* simavr's watchdog timed out (see above) */
		assert_reset(board, LLE_RESET_WATCHDOG, 0);
	if (board->held_until_ns && lle_board_time(board) >= board->held_until_ns) {
		board->held_until_ns = 0;
		/* Released: the MCU starts from its reset state, whatever reached its inputs meanwhile. */
		reset_core(board, board->held_cause == LLE_RESET_WATCHDOG, avr->data[avr->reset_flags.porf.reg]);
		say(board, "released", board->held_cause);
	}
	return board->held_until_ns != 0;
}

static uint64_t next_timer_cycle(const avr_t *avr)
{
	uint64_t next = UINT64_MAX;
	for (const avr_cycle_timer_slot_t *t = avr->cycle_timers.timer; t; t = t->next)
		if (t->when < next)
			next = t->when;
	return next;
}

void lle_reset_hold_run(lle_board_t *board)
{
	avr_t *avr = board->avr;
	uint64_t to = lle_ns_to_cycles_ceil(avr, board->held_until_ns);
	if (board->stop_cycle < to)
		to = board->stop_cycle;
	uint64_t next = next_timer_cycle(avr);
	if (next < to)
		to = next;
	if (to > avr->cycle)
		avr->cycle = to;
	avr_cycle_timer_process(avr);
}

uint64_t lle_reset_held_next_ns(const lle_board_t *board)
{
	uint64_t next = next_timer_cycle(board->avr);
	uint64_t t = next == UINT64_MAX ? UINT64_MAX : lle_cycles_to_ns(board->avr, next);
	return t < board->held_until_ns ? t : board->held_until_ns;
}

int lle_board_reset(lle_bench_t *bench, int index, int cause, uint64_t hold_ns)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board)
		return lle_fail(bench, LLE_ERR_ARG, "no board %d", index);
	if (cause < 0 || cause >= CAUSE_COUNT)
		return lle_fail(bench, LLE_ERR_ARG,
		                "unknown reset cause %d (0 power-on, 1 external, 2 brown-out, 3 watchdog)", cause);
	if (bench->running)
		return lle_fail(bench, LLE_ERR_ARG, "board '%s' cannot be reset while the bench is running", board->name);
	if (bench->status != LLE_OK)
		return bench->status;
	assert_reset(board, cause, hold_ns);
	return LLE_OK;
}

int64_t lle_board_resets(const lle_bench_t *bench, int index)
{
	lle_board_t *board = lle_board_get(bench, index);
	return board ? (int64_t)board->resets : lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "no board %d", index);
}
