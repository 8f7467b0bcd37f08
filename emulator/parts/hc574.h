/*
 * hc574.h — 74HC574: octal D-type flip-flop, positive edge-triggered, 3-state outputs.
 *
 * Datasheet: Nexperia 74HC574; 74HCT574 product data sheet (rev. 7), "General description" and
 * "Functional description" (function table), "Dynamic characteristics" (t_su, t_h, t_pd).
 *
 * Inputs D0..D7, CP, OE (active low); outputs Q0..Q7. Only the level of an input raise matters
 * (0 = LOW, anything else = HIGH). The model is zero-delay: set-up, hold and CP->Q times are a few
 * tens of ns, far below one AVR cycle. What it does, in full, is in the comment at the top of
 * hc574.c (power-up contents, same-cycle set-up/hold violations, floating inputs, 3-state outputs).
 */
#ifndef LEDLOC_HC574_H
#define LEDLOC_HC574_H

#include <stdbool.h>
#include <stdint.h>

#include "part.h"

/* Datasheet, "General description": eight flip-flops sharing one CP and one OE. */
#define HC574_BITS 8
#define HC574_NAME_LEN 32

enum {
	HC574_IRQ_D0 = 0,
	HC574_IRQ_D1,
	HC574_IRQ_D2,
	HC574_IRQ_D3,
	HC574_IRQ_D4,
	HC574_IRQ_D5,
	HC574_IRQ_D6,
	HC574_IRQ_D7,
	HC574_IRQ_CP, /* clock: the flip-flops load D on its LOW->HIGH transition */
	HC574_IRQ_OE, /* output enable, active low: HIGH floats Q0..Q7, keeps the data */
	HC574_IRQ_Q0,
	HC574_IRQ_Q1,
	HC574_IRQ_Q2,
	HC574_IRQ_Q3,
	HC574_IRQ_Q4,
	HC574_IRQ_Q5,
	HC574_IRQ_Q6,
	HC574_IRQ_Q7,
	HC574_IRQ_COUNT
};

/* Plain names, in enum order: what the bench and tests use ("latch0.CP"). */
static const char *const hc574_irq_names[HC574_IRQ_COUNT] = {
	[HC574_IRQ_D0] = "D0", [HC574_IRQ_D1] = "D1", [HC574_IRQ_D2] = "D2", [HC574_IRQ_D3] = "D3",
	[HC574_IRQ_D4] = "D4", [HC574_IRQ_D5] = "D5", [HC574_IRQ_D6] = "D6", [HC574_IRQ_D7] = "D7",
	[HC574_IRQ_CP] = "CP", [HC574_IRQ_OE] = "OE",
	[HC574_IRQ_Q0] = "Q0", [HC574_IRQ_Q1] = "Q1", [HC574_IRQ_Q2] = "Q2", [HC574_IRQ_Q3] = "Q3",
	[HC574_IRQ_Q4] = "Q4", [HC574_IRQ_Q5] = "Q5", [HC574_IRQ_Q6] = "Q6", [HC574_IRQ_Q7] = "Q7",
};

typedef struct hc574_t {
	avr_irq_t *irq;                /* HC574_IRQ_COUNT IRQs, in enum order */
	avr_t *avr;                    /* whose cycle counter timestamps the inputs */
	char name[HC574_NAME_LEN];
	lle_part_log_fn log;
	void *log_ctx;

	uint16_t in_level;             /* bit i: level last seen on input IRQ i (D0..D7, CP, OE) */
	uint16_t float_logged;         /* bit i: "floating input" already said for input IRQ i */
	uint16_t pull_mask;            /* bit i: a pull resistor on input IRQ i (config pull_<input>=) ... */
	uint16_t pull_level;           /* ... to this level: what the input reads while floating */
	bool strict;                   /* a violation is a failure (kind->failed) */
	uint8_t stored;                /* the flip-flops' contents, bit i = Q i */
	uint8_t q_level;               /* the level last raised on each Q */
	uint8_t q_floating;            /* bit i: Q i was last raised floating (OE HIGH) */
	uint8_t stuck_mask;            /* fault: bit i set = output Q i stuck ... */
	uint8_t stuck_level;           /* ... at this bit's level (lle_part_set stuck=) */

	uint64_t d_cycle[HC574_BITS];  /* cycle of the last level change of each D ... */
	uint8_t d_changed;             /* ... valid where this bit is set */
	uint64_t cp_rise_cycle;        /* cycle of the last CP rising edge ... */
	bool cp_rose;                  /* ... valid once one happened */

	uint32_t violations;           /* same-cycle set-up/hold violations, one per D pin and edge */
	uint32_t loads;                /* CP rising edges (loads) seen */
} hc574_t;

/*
 * Allocate the IRQs on avr's pool, draw the power-up contents from env->seed and drive them on Q
 * (OE starts LOW). env may be NULL (seed 0, reports to stderr). The bench's kind init also checks
 * the config (pull_<input>=0|1, hc574_pull). Runtime property (lle_part_set): stuck=<bit>:<0|1>[,...]|none.
 */
void hc574_init(avr_t *avr, hc574_t *p, const char *name, const lle_part_env_t *env);
/* A pull resistor on input HC574_IRQ_D0..OE to level: the input takes that level now if nothing has
 * driven it yet, and whenever it floats. */
void hc574_pull(hc574_t *p, int input, bool level);
/* Free the IRQs (before the avr_t is terminated). */
void hc574_release(hc574_t *p);

extern const lle_part_kind_t hc574_kind;

#endif
