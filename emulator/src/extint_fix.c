/*
 * extint_fix.c — corrections to simavr 1.6's external interrupts (INTn), installed on every board.
 *
 * 1. Level polling. After reset ISCn1:0 = 00 selects the low-level mode (ATmega328P datasheet
 *    §13.2.1, EICRA), and simavr then polls a low INTn pin every cycle with a cycle timer, even while
 *    EIMSK has the interrupt disabled. A scanner that drives PD2 (INT0) as a data-bus output would
 *    run at half speed and never batch instructions. Here the poll is on only while the interrupt is
 *    enabled in EIMSK and in level mode; that is the only time the level matters (§13.2.2, EIMSK).
 *    An INTn enabled while its pin is already low is raised once at once, as on the chip; simavr
 *    polls again only after the pin's next falling edge, and that gap is logged.
 * 2. EIFR. The flags are cleared by writing a logical one to them (§13.2.3, EIFR); simavr 1.6 stores
 *    the written value instead, so a driver's `EIFR = _BV(INTF0)` would raise INTF0.
 */
#include <string.h>

#include "avr_extint.h"
#include "avr_ioport.h"
#include "bench_internal.h"

#define EXTINT_KIND "extint"
#define ISC_LOW_LEVEL 0 /* ISCn1:0 = 00 (§13.2.1, Table 13-2) */

static avr_extint_t *find_extint(avr_t *avr)
{
	for (avr_io_t *io = avr->io_port; io; io = io->next)
		if (io->kind && strcmp(io->kind, EXTINT_KIND) == 0)
			return (avr_extint_t *)io;
	return NULL;
}

static bool is_declared(const avr_extint_t *x, int n)
{
	return x->eint[n].port_ioctl != 0;
}

static uint8_t isc_mode(avr_t *avr, const avr_extint_t *x, int n)
{
	return (uint8_t)(avr_regbit_get(avr, x->eint[n].isc[0]) | avr_regbit_get(avr, x->eint[n].isc[1]) << 1);
}

static int pin_level(avr_t *avr, const avr_extint_t *x, int n)
{
	avr_irq_t *irq = avr_io_getirq(avr, x->eint[n].port_ioctl, x->eint[n].port_pin);
	return irq ? (int)(irq->value & 1) : 1;
}

/* Re-derive each INTn's polling from EIMSK and EICRA, after a write to either. */
static void update_polling(avr_t *avr, avr_extint_t *x, uint8_t was_enabled)
{
	for (int n = 0; n < EXTINT_COUNT; n++) {
		if (!is_declared(x, n))
			continue;
		uint8_t enabled = avr_regbit_get(avr, x->eint[n].vector.enable);
		bool level = isc_mode(avr, x, n) == ISC_LOW_LEVEL;
		avr_extint_set_strict_lvl_trig(avr, (uint8_t)n, enabled && level);
		if (enabled && level && !(was_enabled >> n & 1) && pin_level(avr, x, n) == 0) {
			avr_raise_interrupt(avr, &x->eint[n].vector);
			lle_board_t *board = lle_board_of(avr);
			if (board)
				lle_log_append(board->bench, board->name,
				               "INT level interrupt enabled while its pin is low: raised once; simavr "
				               "re-polls only after the next falling edge");
		}
	}
}

static uint8_t enabled_mask(avr_t *avr, const avr_extint_t *x)
{
	uint8_t mask = 0;
	for (int n = 0; n < EXTINT_COUNT; n++)
		if (is_declared(x, n) && avr_regbit_get(avr, x->eint[n].vector.enable))
			mask |= (uint8_t)(1u << n);
	return mask;
}

/* I/O write hook on EIMSK and EICRA: store the value, then update the polling. */
static void on_control_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	avr_extint_t *x = param;
	uint8_t was = enabled_mask(avr, x);
	avr_core_watch_write(avr, addr, v);
	update_polling(avr, x, was);
}

/* I/O write hook on EIFR: writing 1 clears a flag (and its pending interrupt), writing 0 leaves it. */
static void on_flag_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	avr_extint_t *x = param;
	for (int n = 0; n < EXTINT_COUNT; n++) {
		avr_int_vector_t *vec = &x->eint[n].vector;
		if (is_declared(x, n) && vec->raised.reg == addr && (v >> vec->raised.bit & 1))
			avr_clear_interrupt(avr, vec);
	}
}

/* EIMSK is 0 after a reset (§13.2.2): no INTn is polled until the firmware enables one. simavr's
 * extint reset turns the polling of every INTn back on, so this runs after every reset too. */
void lle_extint_fix_reset(lle_board_t *board)
{
	avr_extint_t *x = find_extint(board->avr);
	for (int n = 0; x && n < EXTINT_COUNT; n++)
		if (is_declared(x, n))
			avr_extint_set_strict_lvl_trig(board->avr, (uint8_t)n, 0);
}

int lle_extint_fix_install(lle_board_t *board)
{
	avr_t *avr = board->avr;
	avr_extint_t *x = find_extint(avr);
	if (!x)
		return LLE_OK; /* a core without INTn pins */
	lle_extint_fix_reset(board);
	avr_io_addr_t eimsk = 0, eicra = 0, eifr = 0;
	for (int n = 0; n < EXTINT_COUNT; n++) {
		if (!is_declared(x, n))
			continue;
		eimsk = x->eint[n].vector.enable.reg;
		eicra = x->eint[n].isc[0].reg;
		eifr = x->eint[n].vector.raised.reg;
	}
	if (eimsk)
		avr_register_io_write(avr, eimsk, on_control_write, x);
	if (eicra && eicra != eimsk)
		avr_register_io_write(avr, eicra, on_control_write, x);
	if (eifr)
		avr_register_io_write(avr, eifr, on_flag_write, x);
	return LLE_OK;
}
