/*
 * matrix.c — the LED matrix as a part: an LED conducts while its anode net is driven HIGH and its
 * column's sink net is LOW (the decoder's active-low output switching the column transistor on;
 * 74HC138 function table). The wiring — which anode and sink net each LED hangs on — comes from
 * the board file as data, so the part knows nothing of latches or quadrants.
 *
 * The part keeps the exact timeline of the lit set: one entry per cycle in which the set changed.
 * Several input changes within one CPU cycle (simavr raises a port's pins one after another for a
 * single port write) are one physical instant, so only the cycle's final state is kept.
 *
 * Observers (matrix_observe: the bench's light links to the robots' LDRs) are told every time an
 * entry is added or changed, with the cycle and the new lit set; within one cycle the last call is
 * the final state (a same-cycle intermediate lasts no time).
 *
 * Config: rows=R cols=C map=a:s,a:s,...  (one anode:sink pair per LED, in LED index order).
 *
 * Faults (runtime properties, each list replacing the previous one): dead_leds=<i,...>|none — LED i
 * is open and never conducts, whatever its nets do; dead_sinks=<j,...>|none — the column transistor
 * of sink net j never conducts (its gate or channel is open), so no LED on that net does. The lit set
 * is recomputed at once, so a change shows in the timeline and reaches observers at the present.
 */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "matrix.h"
#include "props.h"

static void notify(const matrix_t *m, const uint8_t *lit)
{
	for (int i = 0; i < m->observer_count; i++)
		m->observers[i].fn(m->observers[i].ctx, m->avr->cycle, lit);
}

static void record(matrix_t *m)
{
	uint8_t lit[MATRIX_BITMAP_BYTES] = {0};
	uint32_t sinking = m->sink_low & ~m->dead_sinks;
	/* No column sinking (the decoder off while the latches load) or no anode high: nothing is lit. */
	for (int i = 0; sinking && m->anode_high && i < m->leds; i++)
		if ((m->anode_high >> m->led_anode[i] & 1) && (sinking >> m->led_sink[i] & 1))
			lit[i / 8] |= (uint8_t)(1u << (i % 8));
	for (int b = 0; b < MATRIX_BITMAP_BYTES; b++)
		lit[b] &= (uint8_t)~m->dead_leds[b];
	matrix_change_t *last = m->len ? &m->changes[m->len - 1] : NULL;
	if (last && memcmp(last->lit, lit, sizeof(lit)) == 0)
		return;
	if (last && last->cycle == m->avr->cycle) { /* the same instant: keep its final state only */
		memcpy(last->lit, lit, sizeof(lit));
		if (m->len > 1 && memcmp(m->changes[m->len - 2].lit, lit, sizeof(lit)) == 0)
			m->len--; /* and it came back to what it was: nothing happened */
		notify(m, lit); /* the instant's final state supersedes what observers were told before */
		return;
	}
	if (m->len == m->cap) {
		size_t cap = m->cap ? 2 * m->cap : 1024;
		matrix_change_t *c = realloc(m->changes, cap * sizeof(*c));
		if (!c)
			return;
		m->changes = c;
		m->cap = cap;
	}
	m->changes[m->len].cycle = m->avr->cycle;
	memcpy(m->changes[m->len].lit, lit, sizeof(lit));
	m->len++;
	notify(m, lit);
}

/* Hook on ANODEn: a latch output; HIGH (and not floating) feeds the LEDs on that net. */
static void on_anode(struct avr_irq_t *irq, uint32_t value, void *param)
{
	matrix_t *m = param;
	int n = (int)(irq - m->irq) - MATRIX_IRQ_ANODE0;
	uint64_t bit = 1ull << n;
	bool high = value && !(irq->flags & IRQ_FLAG_FLOATING);
	m->anode_high = high ? m->anode_high | bit : m->anode_high & ~bit;
	record(m);
}

/* Hook on SINKn: a decoder output; LOW switches the column sink on. */
static void on_sink(struct avr_irq_t *irq, uint32_t value, void *param)
{
	matrix_t *m = param;
	int n = (int)(irq - m->irq) - MATRIX_IRQ_SINK0;
	uint32_t bit = 1u << n;
	m->sink_low = value ? m->sink_low & ~bit : m->sink_low | bit;
	record(m);
}

void matrix_init(avr_t *avr, matrix_t *m, const char *name)
{
	(void)name;
	m->avr = avr;
	for (int i = 0; i < MATRIX_IRQ_COUNT; i++) {
		if (i < MATRIX_IRQ_SINK0)
			snprintf(m->names[i], sizeof(m->names[i]), "ANODE%d", i - MATRIX_IRQ_ANODE0);
		else
			snprintf(m->names[i], sizeof(m->names[i]), "SINK%d", i - MATRIX_IRQ_SINK0);
		m->name_ptrs[i] = m->names[i];
	}
	m->irq = avr_alloc_irq(&avr->irq_pool, 0, MATRIX_IRQ_COUNT, m->name_ptrs);
	for (int i = 0; i < MATRIX_MAX_ANODES; i++)
		avr_irq_register_notify(m->irq + MATRIX_IRQ_ANODE0 + i, on_anode, m);
	for (int i = 0; i < MATRIX_MAX_SINKS; i++) {
		avr_irq_register_notify(m->irq + MATRIX_IRQ_SINK0 + i, on_sink, m);
		m->irq[MATRIX_IRQ_SINK0 + i].value = 1; /* an unconnected sink is off */
	}
	record(m); /* the power-on state: nothing lit */
}

const matrix_change_t *matrix_changes(const matrix_t *m, size_t *len)
{
	*len = m->len;
	return m->changes;
}

int matrix_observe(matrix_t *m, matrix_observer_fn fn, void *ctx)
{
	if (m->observer_count == MATRIX_MAX_OBSERVERS)
		return -1;
	m->observers[m->observer_count].fn = fn;
	m->observers[m->observer_count].ctx = ctx;
	m->observer_count++;
	return 0;
}

void matrix_forget(matrix_t *m)
{
	if (m->len > 1) {
		m->changes[0] = m->changes[m->len - 1];
		m->len = 1;
	}
}

/* --- the part kind: names, config, lifetime ----------------------------------------------------- */

/* "ANODE<n>" and "SINK<n>" name the nets. */
static int irq_lookup(const char *name)
{
	static const struct {
		const char *prefix;
		int first, count;
	} nets[] = {{"ANODE", MATRIX_IRQ_ANODE0, MATRIX_MAX_ANODES}, {"SINK", MATRIX_IRQ_SINK0, MATRIX_MAX_SINKS}};
	for (size_t i = 0; i < sizeof(nets) / sizeof(nets[0]); i++) {
		size_t len = strlen(nets[i].prefix);
		char *end;
		if (strncmp(name, nets[i].prefix, len) != 0 || !name[len])
			continue;
		long n = strtol(name + len, &end, 10);
		if (!*end && n >= 0 && n < nets[i].count)
			return nets[i].first + (int)n;
	}
	return -1;
}

static int parse_map(matrix_t *m, const char *map, char *err, size_t err_len)
{
	const char *p = map;
	for (int i = 0; i < m->leds; i++) {
		int anode, sink, used;
		if (sscanf(p, "%d:%d%n", &anode, &sink, &used) != 2 || anode < 0 || anode >= MATRIX_MAX_ANODES ||
		    sink < 0 || sink >= MATRIX_MAX_SINKS) {
			snprintf(err, err_len, "map: entry %d is not anode:sink within 0..%d:0..%d", i,
			         MATRIX_MAX_ANODES - 1, MATRIX_MAX_SINKS - 1);
			return -1;
		}
		m->led_anode[i] = (int8_t)anode;
		m->led_sink[i] = (int8_t)sink;
		p += used;
		if (*p == ',')
			p++;
	}
	if (*p && *p != ' ') {
		snprintf(err, err_len, "map: more entries than rows*cols = %d", m->leds);
		return -1;
	}
	return 0;
}

static int kind_init(avr_t *avr, void *state, const char *name, const char *config, const lle_part_env_t *env,
                     char *err, size_t err_len)
{
	(void)env;
	matrix_t *m = state;
	const char *rows = config ? strstr(config, "rows=") : NULL;
	const char *cols = config ? strstr(config, "cols=") : NULL;
	const char *map = config ? strstr(config, "map=") : NULL;
	if (!rows || !cols || !map) {
		snprintf(err, err_len, "config needs rows=, cols= and map=");
		return -1;
	}
	m->rows = atoi(rows + 5);
	m->cols = atoi(cols + 5);
	m->leds = m->rows * m->cols;
	if (m->rows <= 0 || m->cols <= 0 || m->leds > MATRIX_MAX_LEDS) {
		snprintf(err, err_len, "rows*cols must be 1..%d", MATRIX_MAX_LEDS);
		return -1;
	}
	if (parse_map(m, map + 4, err, err_len) != 0)
		return -1;
	matrix_init(avr, m, name);
	return 0;
}

/* set hook: dead_leds=<i,...>|none or dead_sinks=<j,...>|none; the lit set is recomputed now. */
static int kind_set(void *state, const char *key, const char *value, char *err, size_t err_len)
{
	matrix_t *m = state;
	const props_list_spec_t leds = {.key = "dead_leds", .index_name = "LED", .index_count = m->leds};
	const props_list_spec_t sinks = {.key = "dead_sinks", .index_name = "sink net", .index_count = MATRIX_MAX_SINKS};
	bool is_leds = strcmp(key, leds.key) == 0;
	if (!is_leds && strcmp(key, sinks.key) != 0)
		return props_unknown(key, "matrix", "dead_leds, dead_sinks", err, err_len);
	props_item_t items[MATRIX_MAX_LEDS];
	int count = props_list(is_leds ? &leds : &sinks, value, items, err, err_len);
	if (count < 0)
		return -1;
	if (is_leds) {
		memset(m->dead_leds, 0, sizeof(m->dead_leds));
		for (int i = 0; i < count; i++)
			m->dead_leds[items[i].index / 8] |= (uint8_t)(1u << (items[i].index % 8));
	} else {
		m->dead_sinks = 0;
		for (int i = 0; i < count; i++)
			m->dead_sinks |= 1u << items[i].index;
	}
	record(m);
	return 0;
}

static avr_irq_t *kind_irqs(void *state)
{
	return ((matrix_t *)state)->irq;
}

static void kind_release(void *state)
{
	free(((matrix_t *)state)->changes);
}

const lle_part_kind_t matrix_kind = {
	.kind = "matrix",
	.size = sizeof(matrix_t),
	.irq_count = MATRIX_IRQ_COUNT,
	.irq_lookup = irq_lookup,
	.init = kind_init,
	.irqs = kind_irqs,
	.release = kind_release,
	.set = kind_set,
};
