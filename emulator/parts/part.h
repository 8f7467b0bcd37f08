/*
 * part.h — how a chip model plugs into the bench.
 *
 * Every part is one file in simavr's parts style (see simavr's examples/parts/): a struct, an IRQ
 * enum ending in <PART>_IRQ_COUNT, an irq_names[] table, <part>_init(avr, part, name, ...), one
 * commented hook per input. Besides that, each file exports one lle_part_kind_t so the bench can
 * create the part by name from data (the board file) and reach its IRQs by name ("latch0.CP").
 *
 * Parts never touch the bench's clock directly: they live on one board's avr_t (its IRQ pool, its
 * cycle counter for timestamps, its cycle timers) and say what they see through their IRQs. A part's
 * cycle timers take the part's state (the struct init got) as their param: that is how the bench
 * tells them from the MCU's own and keeps them over a reset of the board's MCU (src/reset.c).
 */
#ifndef LEDLOC_PART_H
#define LEDLOC_PART_H

#include <stddef.h>
#include <stdint.h>

#include "sim_avr.h"
#include "sim_irq.h"

#include "air_packet.h"

/* A part's log line goes to the bench log under the part's name (unmodelled use is said loudly). */
typedef void (*lle_part_log_fn)(void *ctx, const char *part_name, const char *text);

typedef struct lle_part_env {
	uint64_t seed;          /* the bench seed mixed with the part's name: power-up state */
	lle_part_log_fn log;    /* where to report violations and unmodelled use */
	void *log_ctx;
	int strict;             /* unmodelled use is an error: the part logs it and sets its `failed` flag */
	lle_air_port_t air;     /* radio parts: the bench's air (transmit is NULL for other parts) */
} lle_part_env_t;

typedef struct lle_part_kind {
	const char *kind;                   /* "hc574" */
	size_t size;                        /* sizeof the part's struct */
	int irq_count;                      /* <PART>_IRQ_COUNT */
	const char *const *irq_names;       /* the part's irq_names[] (without simavr's type prefixes) */
	int (*irq_lookup)(const char *name); /* instead of irq_names, for numbered IRQs: index or -1 */
	/*
	 * Initialise the part in *part (zeroed, size bytes) on avr. config holds "key=value" words
	 * separated by spaces (NULL or "" when the part takes none). Returns 0, or -1 with a reason
	 * naming the bad key in err.
	 */
	int (*init)(avr_t *avr, void *part, const char *name, const char *config, const lle_part_env_t *env,
	            char *err, size_t err_len);
	avr_irq_t *(*irqs)(void *part);     /* the part's IRQ array (irq_count entries) */
	void (*release)(void *part);        /* free what init allocated (may be NULL) */
	/* Strict mode: has the part been used in a way it does not model? (NULL: it never is) */
	int (*failed)(const void *part);
	/*
	 * A runtime property (a fault, a physical quantity), effective at the part's board's present: one
	 * "key=value" word of lle_part_set, split at the first '='. Returns 0, or -1 with a reason naming
	 * the key and what it allows in err (and the part unchanged). NULL: the kind has none.
	 */
	int (*set)(void *part, const char *key, const char *value, char *err, size_t err_len);
} lle_part_kind_t;

/* Deterministic 64-bit mix (splitmix64) for power-up states drawn from the seed. */
static inline uint64_t lle_part_mix(uint64_t x)
{
	x += 0x9E3779B97F4A7C15ull;
	x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
	x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
	return x ^ (x >> 31);
}

#endif
