/*
 * spi_fix.c — the SPI master's byte time as the ATmega328P datasheet gives it, installed on every
 * board.
 *
 * simavr 1.6 (avr_spi.c) completes every byte written to SPDR a fixed 100 µs later, whatever SPCR
 * and SPSR say; on the chip a byte takes 8 SCK periods, SCK = f_osc / divider (ATmega328P datasheet
 * §19.5.1, SPCR SPR1:0 and SPSR SPI2X, Table 19-5): 2..128 CPU cycles per bit. At 16 MHz with
 * f_osc/4 that is 2 µs per byte instead of 100 µs, so without this fix every radio command and
 * timing would be 50 times too slow.
 *
 * simavr muxes several handlers on one I/O address (avr_register_io_write adds, it does not
 * replace), so a second handler cannot stop the built-in timer. What works is to swap the SPDR
 * write entry of avr->io[] (after checking that it is simavr's SPI handler, param = the avr_spi_t)
 * for one that does the same work as simavr 1.6's avr_spi_write and avr_spi_raise, apart from the
 * delay. simavr 1.6, as disassembled from Debian's libsimavr 1.6+dfsg-3 (it differs from later
 * upstream versions):
 *   - SPDR write: clear SPIF; store the byte in SPDR; schedule completion 100 µs on (re-registering
 *     the same cycle timer, which cancels a byte still in progress);
 *   - completion: if SPE and MSTR, raise the SPI interrupt (sets SPIF) and raise SPI_IRQ_OUTPUT with
 *     SPDR. A slave part answers synchronously on SPI_IRQ_INPUT, whose simavr hook stores the byte
 *     that the next SPDR read returns and raises the interrupt again (harmless: already raised).
 * So SPI_IRQ_OUTPUT is raised when the byte is complete, not when SPDR is written: simavr's
 * SPI_IRQ_INPUT hook sets SPIF at once, and an answer at write time would end the byte at once.
 * The slave sees the byte at the moment its last bit has been shifted, as on the wire.
 *
 * Only master mode is modelled (simavr has no slave clocking either): a byte written while SPE is
 * set and MSTR clear is logged loudly, and so is a write while a byte is still being shifted
 * (datasheet §19.5.2: WCOL is set and the write is ignored on the chip; simavr and this fix restart
 * the byte instead). Each is said once per board.
 *
 * The fix keeps no state of its own, so nothing outlives the avr_t: the write entry keeps simavr's
 * avr_spi_t as its param, a byte in progress is simavr's cycle timer for it, the board comes from
 * lle_board_of, and "said once" is simavr's IRQ_FLAG_USER ("can be used by irq users") on the SPI
 * module's own IRQs, which nothing else in the bench sets.
 */
#include <stdio.h>
#include <string.h>

#include "avr_spi.h"
#include "sim_io.h"
#include "bench_internal.h"

#define SPI_KIND "spi"
#define SPI_PORT 0               /* AVR_IOCTL_SPI_GETIRQ(0): the ATmega328P's only SPI */
#define SPI_BITS_PER_BYTE 8u     /* §19.2: eight bits shifted per SPDR write */
#define SPI_LOG_LEN 200

/* §19.5.1, Table 19-5: SCK = f_osc / divider, indexed by SPR1:SPR0; SPI2X (SPSR bit 0) halves it. */
static const uint8_t SPI_DIVIDER[4] = {4, 16, 64, 128};
#define SPI_SPR_BITS 2           /* avr_spi_t.spr[0] = SPR0, spr[1] = SPR1, spr[2] = SPI2X */
#define SPI_SPR_SPI2X 2

/* "Said once" marks, on the SPI module's IRQs. */
#define SPI_SAID_SLAVE SPI_IRQ_INPUT
#define SPI_SAID_COLLISION SPI_IRQ_OUTPUT

static void spi_fix_say_once(avr_t *avr, avr_spi_t *spi, int mark, const char *text)
{
	avr_irq_t *irq = spi->io.irq + mark;
	if (irq->flags & IRQ_FLAG_USER)
		return;
	irq->flags |= IRQ_FLAG_USER;
	lle_board_t *board = lle_board_of(avr);
	char line[SPI_LOG_LEN];
	snprintf(line, sizeof(line), "SPI: %s (said once)", text);
	if (board)
		lle_log_append(board->bench, board->name, line);
	else
		fprintf(stderr, "%s\n", line);
}

/* The divider from SPR1:0 and SPI2X, as the registers are now (§19.5.1, Table 19-5). */
static uint32_t spi_divider(avr_t *avr, const avr_spi_t *spi)
{
	uint8_t spr = 0;
	for (int i = 0; i < SPI_SPR_BITS; i++)
		spr |= (uint8_t)(avr_regbit_get(avr, spi->spr[i]) << i);
	uint32_t divider = SPI_DIVIDER[spr];
	if (avr_regbit_get(avr, spi->spr[SPI_SPR_SPI2X]))
		divider /= 2;
	return divider;
}

/* Cycle timer: the byte has been shifted; what simavr 1.6's avr_spi_raise does. */
static avr_cycle_count_t spi_fix_complete(avr_t *avr, avr_cycle_count_t when, void *param)
{
	(void)when;
	avr_spi_t *spi = param;
	if (avr_regbit_get(avr, spi->spe) && avr_regbit_get(avr, spi->mstr)) {
		avr_raise_interrupt(avr, &spi->spi);
		avr_raise_irq(spi->io.irq + SPI_IRQ_OUTPUT, avr->data[spi->r_spdr]);
	}
	return 0;
}

/* I/O write hook on SPDR, in place of simavr's: the same work with the datasheet's byte time. */
static void spi_fix_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	avr_spi_t *spi = param;
	if (addr != spi->r_spdr)
		return;
	if (avr_regbit_get(avr, spi->spe) && !avr_regbit_get(avr, spi->mstr))
		spi_fix_say_once(avr, spi, SPI_SAID_SLAVE,
		                 "SPDR written in slave mode (SPE=1, MSTR=0): slave mode is not modelled, the byte "
		                 "is never clocked");
	if (avr_cycle_timer_status(avr, spi_fix_complete, spi))
		spi_fix_say_once(avr, spi, SPI_SAID_COLLISION,
		                 "SPDR written while a byte is being shifted: the chip sets WCOL and ignores the write "
		                 "(datasheet 19.5.2); WCOL is not modelled, the byte restarts as in simavr");
	avr_regbit_clear(avr, spi->spi.raised); /* SPIF */
	avr_core_watch_write(avr, addr, v);
	avr_cycle_count_t cycles = (avr_cycle_count_t)SPI_BITS_PER_BYTE * spi_divider(avr, spi);
	avr_cycle_timer_register(avr, cycles, spi_fix_complete, spi); /* replaces a byte in progress */
}

static avr_spi_t *find_spi(avr_t *avr)
{
	for (avr_io_t *io = avr->io_port; io; io = io->next)
		if (io->kind && strcmp(io->kind, SPI_KIND) == 0 && io->irq_ioctl_get == AVR_IOCTL_SPI_GETIRQ(SPI_PORT))
			return (avr_spi_t *)io;
	return NULL;
}

int lle_spi_config(const lle_bench_t *bench, int index, uint8_t *spcr, uint32_t *divider)
{
	lle_board_t *board = lle_board_get(bench, index);
	if (!board)
		return lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "no board %d", index);
	avr_spi_t *spi = find_spi(board->avr);
	if (!spi)
		return lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "board '%s' has no SPI", board->name);
	*spcr = board->avr->data[spi->r_spcr];
	*divider = spi_divider(board->avr, spi);
	return LLE_OK;
}

int lle_spi_fix_install(lle_board_t *board)
{
	avr_t *avr = board->avr;
	avr_spi_t *spi = find_spi(avr);
	if (!spi)
		return LLE_OK; /* a core without SPI */
	avr_io_addr_t io = AVR_DATA_TO_IO(spi->r_spdr);
	if (avr->io[io].w.param != spi) /* someone else shares the register: do not guess */
		return lle_fail(board->bench, LLE_ERR_SYS, "board '%s': SPDR has an unexpected write handler", board->name);
	avr->io[io].w.c = spi_fix_write; /* param stays simavr's avr_spi_t */
	return LLE_OK;
}
