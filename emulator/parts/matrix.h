/*
 * matrix.h — the LED floor: which LEDs conduct at every instant, from the anode and sink nets.
 */
#ifndef LEDLOC_MATRIX_H
#define LEDLOC_MATRIX_H

#include <stddef.h>
#include <stdint.h>

#include "part.h"

#define MATRIX_MAX_ANODES 64
#define MATRIX_MAX_SINKS 16
#define MATRIX_MAX_LEDS 256
#define MATRIX_BITMAP_BYTES (MATRIX_MAX_LEDS / 8)
#define MATRIX_MAX_OBSERVERS 4 /* light links reading the floor (one per robot on the bench) */

enum {
	MATRIX_IRQ_ANODE0 = 0,                                 /* inputs: HIGH drives the anode net */
	MATRIX_IRQ_SINK0 = MATRIX_IRQ_ANODE0 + MATRIX_MAX_ANODES, /* inputs: LOW sinks the column net */
	MATRIX_IRQ_COUNT = MATRIX_IRQ_SINK0 + MATRIX_MAX_SINKS,
};

/* One change of the lit set: from this cycle on, these LEDs conduct (bit i = LED i = row*cols+col). */
typedef struct matrix_change {
	uint64_t cycle;
	uint8_t lit[MATRIX_BITMAP_BYTES];
} matrix_change_t;

/* Called whenever the timeline gains or changes an entry: from `cycle` (the matrix board's) on, the
 * LEDs in `lit` conduct. Several calls in one cycle: the last one is that instant's final state. */
typedef void (*matrix_observer_fn)(void *ctx, uint64_t cycle, const uint8_t *lit);

typedef struct matrix_t {
	avr_irq_t *irq;
	avr_t *avr;
	int rows, cols, leds;
	int8_t led_anode[MATRIX_MAX_LEDS]; /* the anode net of each LED */
	int8_t led_sink[MATRIX_MAX_LEDS];  /* the sink net of each LED */
	uint64_t anode_high;               /* nets driven high now (floating counts as not driven) */
	uint32_t sink_low;                 /* nets sinking now */
	uint8_t dead_leds[MATRIX_BITMAP_BYTES]; /* fault: open LEDs (bit i = LED i), never conduct */
	uint32_t dead_sinks;               /* fault: sink nets whose column transistor never conducts */
	char names[MATRIX_IRQ_COUNT][8];   /* "ANODE63", "SINK15": simavr wants a name per IRQ */
	const char *name_ptrs[MATRIX_IRQ_COUNT];
	matrix_change_t *changes;          /* the exact timeline, oldest first */
	size_t len, cap;
	struct {
		matrix_observer_fn fn;
		void *ctx;
	} observers[MATRIX_MAX_OBSERVERS];
	int observer_count;
} matrix_t;

void matrix_init(avr_t *avr, matrix_t *m, const char *name);
/* The timeline so far; matrix_forget drops all but the current state (bounded memory in long runs). */
const matrix_change_t *matrix_changes(const matrix_t *m, size_t *len);
void matrix_forget(matrix_t *m);
/* Add an observer of the lit set (0, or -1 when MATRIX_MAX_OBSERVERS are already there). */
int matrix_observe(matrix_t *m, matrix_observer_fn fn, void *ctx);

extern const lle_part_kind_t matrix_kind;

#endif
