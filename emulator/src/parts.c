/*
 * parts.c — chip models on the bench: made by kind name from data, wired IRQ to IRQ, reachable
 * by name ("latch0.CP", "scanner.PC0") for wiring, tests and traces, and given runtime properties
 * (faults, physical quantities) by "key=value" words through their kind's set hook.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_spi.h"
#include "part.h"
#include "hc138.h"
#include "hc574.h"
#include "ldr.h"
#include "matrix.h"
#include "nrf24.h"
#include "servo.h"
#include "drive.h"
#include "bench_internal.h"

static const lle_part_kind_t *const KINDS[] = {&hc574_kind, &hc138_kind, &matrix_kind, &nrf24_kind, &ldr_kind, &servo_kind,
                                             &drive_kind};

static const lle_part_kind_t *find_kind(const char *kind)
{
	for (size_t i = 0; i < sizeof(KINDS) / sizeof(KINDS[0]); i++)
		if (strcmp(KINDS[i]->kind, kind) == 0)
			return KINDS[i];
	return NULL;
}

lle_part_t *lle_part_find(const lle_bench_t *bench, const char *name)
{
	for (int i = 0; i < bench->part_count; i++)
		if (strcmp(bench->parts[i].name, name) == 0)
			return (lle_part_t *)&bench->parts[i];
	return NULL;
}

/* env->log: a part reports a violation or unmodelled use. */
static void part_log(void *ctx, const char *part_name, const char *text)
{
	lle_part_t *part = ctx;
	part->reports++;
	snprintf(part->last_report, sizeof(part->last_report), "%s", text);
	lle_log_append(part->board->bench, part_name, text);
}

int lle_part_add(lle_bench_t *bench, int board_index, const char *kind_name, const char *name, const char *config)
{
	lle_board_t *board = lle_board_get(bench, board_index);
	const lle_part_kind_t *kind = kind_name ? find_kind(kind_name) : NULL;
	if (!board)
		return lle_fail(bench, LLE_ERR_ARG, "no board %d for part '%s'", board_index, name ? name : "");
	if (!kind)
		return lle_fail(bench, LLE_ERR_ARG, "unknown part kind '%s' (known: hc574, hc138, matrix, nrf24, ldr, servo, "
		                "drive)",
		                kind_name ? kind_name : "");
	if (!name || !*name || strlen(name) >= LLE_NAME_LEN || strchr(name, '.'))
		return lle_fail(bench, LLE_ERR_ARG, "part name must be 1..%d characters without '.'", LLE_NAME_LEN - 1);
	if (lle_part_find(bench, name) || lle_bench_board_index(bench, name) >= 0)
		return lle_fail(bench, LLE_ERR_ARG, "the name '%s' is taken on this bench", name);
	if (bench->part_count == LLE_MAX_PARTS)
		return lle_fail(bench, LLE_ERR_ARG, "a bench holds at most %d parts", LLE_MAX_PARTS);
	lle_part_t *part = &bench->parts[bench->part_count];
	*part = (lle_part_t){.kind = kind, .board = board, .state = calloc(1, kind->size)};
	if (!part->state)
		return lle_fail(bench, LLE_ERR_SYS, "out of memory for part '%s'", name);
	snprintf(part->name, sizeof(part->name), "%s", name);
	uint64_t name_hash = 1469598103934665603ull; /* FNV-1a: each part gets its own power-up state */
	for (const char *c = name; *c; c++)
		name_hash = (name_hash ^ (uint8_t)*c) * 1099511628211ull;
	lle_part_env_t env = {.seed = lle_part_mix(bench->seed ^ name_hash), .log = part_log, .log_ctx = part,
	                      .strict = bench->strict};
	if (kind == &nrf24_kind) /* a radio: on the bench's air */
		env.air = lle_air_join(bench, board, name, part->state);
	char err[256] = "";
	if (kind->init(board->avr, part->state, part->name, config, &env, err, sizeof(err)) != 0) {
		free(part->state);
		return lle_fail(bench, LLE_ERR_ARG, "part '%s' (%s): %s", name, kind_name, err);
	}
	return bench->part_count++;
}

/* One "key=value" word of lle_part_set, handed to the kind's set hook. */
static int part_set_word(lle_bench_t *bench, lle_part_t *part, const char *word, size_t len)
{
	const char *eq = memchr(word, '=', len);
	if (!eq || eq == word)
		return lle_fail(bench, LLE_ERR_ARG, "part '%s' (%s): '%.*s' is not key=value", part->name,
		                part->kind->kind, (int)len, word);
	char *key = strndup(word, (size_t)(eq - word));
	char *value = strndup(eq + 1, len - (size_t)(eq - word) - 1);
	char err[256] = "";
	int rc = LLE_OK;
	if (!key || !value)
		rc = lle_fail(bench, LLE_ERR_SYS, "out of memory setting part '%s'", part->name);
	else if (part->kind->set(part->state, key, value, err, sizeof(err)) != 0)
		rc = lle_fail(bench, LLE_ERR_ARG, "part '%s' (%s): %s", part->name, part->kind->kind, err);
	free(key);
	free(value);
	return rc;
}

int lle_part_set(lle_bench_t *bench, const char *name, const char *words)
{
	lle_part_t *part = name ? lle_part_find(bench, name) : NULL;
	if (!part)
		return lle_fail(bench, LLE_ERR_ARG, "no part '%s' to set", name ? name : "");
	if (!part->kind->set)
		return lle_fail(bench, LLE_ERR_ARG, "part '%s' (%s) has no settable properties (hc574, matrix, ldr and "
		                "drive have)", part->name, part->kind->kind);
	for (const char *word = words ? words : ""; *word;) {
		size_t len = strcspn(word, " \t\r\n");
		if (len) {
			int rc = part_set_word(bench, part, word, len);
			if (rc != LLE_OK)
				return rc;
		}
		word += len + (word[len] != '\0');
	}
	return LLE_OK;
}

void lle_parts_free(lle_bench_t *bench)
{
	for (int i = 0; i < bench->drive_count; i++)
		free(bench->drives[i]);
	bench->drive_count = 0;
	for (int i = 0; i < bench->part_count; i++) {
		if (bench->parts[i].kind->release)
			bench->parts[i].kind->release(bench->parts[i].state);
		free(bench->parts[i].state);
	}
	bench->part_count = 0;
}

int lle_parts_check(lle_bench_t *bench)
{
	for (int i = 0; bench->strict && i < bench->part_count; i++) {
		lle_part_t *part = &bench->parts[i];
		if (part->kind->failed && part->kind->failed(part->state))
			return lle_fail(bench, LLE_ERR_STRICT, "part '%s' was used in a way it does not model (strict): %s",
			                part->name, part->last_report);
	}
	return LLE_OK;
}

static avr_irq_t *part_irq(lle_part_t *part, const char *irq_name)
{
	const lle_part_kind_t *kind = part->kind;
	int index = -1;
	if (kind->irq_lookup)
		index = kind->irq_lookup(irq_name);
	for (int i = 0; kind->irq_names && i < kind->irq_count && index < 0; i++)
		if (kind->irq_names[i] && strcmp(kind->irq_names[i], irq_name) == 0)
			index = i;
	return index >= 0 ? kind->irqs(part->state) + index : NULL;
}

/* A board's peripheral IRQs by name: the SPI master's bytes (simavr: SPI_IRQ_OUTPUT is the byte the
 * firmware sends, SPI_IRQ_INPUT the byte a slave answers with) and the ADC's conversion start. */
static avr_irq_t *board_peripheral_irq(lle_board_t *board, const char *what)
{
	static const struct {
		const char *name;
		uint32_t ioctl;
		int irq;
	} peripherals[] = {
		{"SPI_OUTPUT", AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_OUTPUT},
		{"SPI_INPUT", AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_INPUT},
		{"ADC_TRIGGER", AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER}, /* a conversion starts (mux as value) */
	};
	for (size_t i = 0; i < sizeof(peripherals) / sizeof(peripherals[0]); i++)
		if (strcmp(what, peripherals[i].name) == 0)
			return avr_io_getirq(board->avr, peripherals[i].ioctl, peripherals[i].irq);
	return NULL;
}

avr_irq_t *lle_irq_resolve(lle_bench_t *bench, const char *ref, lle_board_t **owner)
{
	const char *dot = ref ? strchr(ref, '.') : NULL;
	if (!dot || dot == ref || strlen(ref) >= 2 * LLE_NAME_LEN) {
		lle_fail(bench, LLE_ERR_ARG, "'%s' is not <board or part>.<pin or IRQ>", ref ? ref : "");
		return NULL;
	}
	char name[2 * LLE_NAME_LEN];
	snprintf(name, sizeof(name), "%.*s", (int)(dot - ref), ref);
	const char *what = dot + 1;
	avr_irq_t *irq = NULL;
	lle_part_t *part = lle_part_find(bench, name);
	int board = lle_bench_board_index(bench, name);
	if (part) {
		irq = part_irq(part, what);
		*owner = part->board;
	} else if (board >= 0 && strlen(what) == 3 && what[0] == 'P' && what[2] >= '0' && what[2] <= '7') {
		*owner = &bench->boards[board];
		irq = lle_board_pin_irq(*owner, what[1], what[2] - '0');
	} else if (board >= 0) {
		*owner = &bench->boards[board];
		irq = board_peripheral_irq(*owner, what);
	}
	if (!irq)
		lle_fail(bench, LLE_ERR_ARG, "no IRQ '%s' (%s)", ref,
		         part ? "the part has no such IRQ" : board >= 0 ? "the board has no such pin" : "no such board or part");
	return irq;
}

/* A part driving a board's input pin: besides the pin's IRQ, the port's external state is set, or
 * simavr would let an enabled pull-up override the driven level on the next port write. */
typedef struct pin_drive {
	avr_t *avr;
	avr_irq_t *pin;
	char port;
	uint8_t mask;
} pin_drive_t;

static void drive_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	pin_drive_t *d = param;
	avr_ioport_external_t ext = {.name = d->port, .mask = d->mask, .value = value ? d->mask : 0};
	avr_ioctl(d->avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(d->port), &ext);
	avr_raise_irq(d->pin, value & 1);
}

/* The owner name of a resolved reference ("latch0" of "latch0.Q3"). */
static void ref_owner(const char *ref, char *name, size_t len)
{
	snprintf(name, len, "%.*s", (int)(strchr(ref, '.') - ref), ref);
}

static bool board_pin_ref(const lle_bench_t *bench, const char *ref, char *port, int *bit)
{
	char name[2 * LLE_NAME_LEN];
	ref_owner(ref, name, sizeof(name));
	const char *what = strchr(ref, '.') + 1;
	if (lle_bench_board_index(bench, name) < 0 || strlen(what) != 3 || what[0] != 'P')
		return false;
	*port = what[1];
	*bit = what[2] - '0';
	return true;
}

static bool part_ref(const lle_bench_t *bench, const char *ref)
{
	char name[2 * LLE_NAME_LEN];
	ref_owner(ref, name, sizeof(name));
	return lle_part_find(bench, name) != NULL;
}

int lle_irq_connect(lle_bench_t *bench, const char *src_ref, const char *dst_ref)
{
	lle_board_t *src_owner, *dst_owner;
	avr_irq_t *src = lle_irq_resolve(bench, src_ref, &src_owner);
	avr_irq_t *dst = src ? lle_irq_resolve(bench, dst_ref, &dst_owner) : NULL;
	if (!src || !dst)
		return LLE_ERR_ARG;
	if (src_owner != dst_owner) /* zero-latency wires across boards would break causality */
		return lle_fail(bench, LLE_ERR_ARG,
		                "%s and %s are on different boards: join boards with a link that has a latency",
		                src_ref, dst_ref);
	char port;
	int bit;
	if (board_pin_ref(bench, dst_ref, &port, &bit) && part_ref(bench, src_ref)) {
		pin_drive_t *d = bench->drive_count < LLE_MAX_DRIVES ? calloc(1, sizeof(*d)) : NULL;
		if (!d)
			return lle_fail(bench, LLE_ERR_ARG, "at most %d part outputs drive board pins", LLE_MAX_DRIVES);
		bench->drives[bench->drive_count++] = d;
		*d = (pin_drive_t){.avr = dst_owner->avr, .pin = dst, .port = port, .mask = (uint8_t)(1u << bit)};
		avr_irq_register_notify(src, drive_pin, d);
		drive_pin(src, src->value, d);
		return LLE_OK;
	}
	avr_connect_irq(src, dst);
	/* simavr only forwards changes: give dst the level src already has. */
	avr_raise_irq_float(dst, src->value, (src->flags & IRQ_FLAG_FLOATING) != 0);
	return LLE_OK;
}

int lle_irq_raise(lle_bench_t *bench, const char *ref, uint32_t value, int floating)
{
	lle_board_t *owner;
	avr_irq_t *irq = lle_irq_resolve(bench, ref, &owner);
	if (!irq)
		return LLE_ERR_ARG;
	avr_raise_irq_float(irq, value, floating != 0);
	return LLE_OK;
}

int64_t lle_irq_value(lle_bench_t *bench, const char *ref)
{
	lle_board_t *owner;
	avr_irq_t *irq = lle_irq_resolve(bench, ref, &owner);
	return irq ? (int64_t)irq->value : LLE_ERR_ARG;
}

int lle_irq_floating(lle_bench_t *bench, const char *ref)
{
	lle_board_t *owner;
	avr_irq_t *irq = lle_irq_resolve(bench, ref, &owner);
	return irq ? (irq->flags & IRQ_FLAG_FLOATING) != 0 : LLE_ERR_ARG;
}

size_t lle_matrix_timeline(lle_bench_t *bench, const char *name, uint64_t *t_ns, uint8_t *bitmaps, size_t max)
{
	lle_part_t *part = lle_part_find(bench, name);
	if (!part || part->kind != &matrix_kind) {
		lle_fail(bench, LLE_ERR_ARG, "no matrix part '%s'", name);
		return 0;
	}
	size_t len;
	const matrix_change_t *changes = matrix_changes(part->state, &len);
	size_t n = len < max ? len : max;
	for (size_t i = 0; t_ns && i < n; i++) {
		t_ns[i] = lle_cycles_to_ns(part->board->avr, changes[i].cycle);
		memcpy(bitmaps + i * MATRIX_BITMAP_BYTES, changes[i].lit, MATRIX_BITMAP_BYTES);
	}
	return t_ns ? n : len;
}

int lle_matrix_forget(lle_bench_t *bench, const char *name)
{
	lle_part_t *part = lle_part_find(bench, name);
	if (!part || part->kind != &matrix_kind)
		return lle_fail(bench, LLE_ERR_ARG, "no matrix part '%s'", name);
	matrix_forget(part->state);
	return LLE_OK;
}

int64_t lle_part_reports(const lle_bench_t *bench, const char *name)
{
	lle_part_t *part = lle_part_find(bench, name);
	return part ? (int64_t)part->reports : lle_fail((lle_bench_t *)bench, LLE_ERR_ARG, "no part '%s'", name);
}
