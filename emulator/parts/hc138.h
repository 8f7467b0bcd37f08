/*
 * hc138.h — 74HC138: 3-to-8 line decoder/demultiplexer, inverting (active-low outputs).
 *
 * Datasheet: Nexperia 74HC138; 74HCT138 product data sheet, "Functional description" (function
 * table) and "Dynamic characteristics" (t_pd ≈ 12-14 ns at 5 V: the model is zero-delay).
 *
 * Inputs A0..A2 (address), E1, E2 (enables, active low), E3 (enable, active high); outputs
 * Y0..Y7 (active low). Unless E1 = E2 = LOW and E3 = HIGH all Y are HIGH; otherwise only
 * Y[A2A1A0] is LOW. Enables can be tied to a level by config ("e1=0 e2=0"); the full rules are
 * in the comment at the top of hc138.c.
 */
#ifndef LEDLOC_HC138_H
#define LEDLOC_HC138_H

#include <stdbool.h>
#include <stdint.h>

#include "part.h"

/* Datasheet, "General description": three address inputs decode to one of eight outputs. */
#define HC138_ADDR_BITS 3
#define HC138_OUTPUTS (1 << HC138_ADDR_BITS)
#define HC138_NAME_LEN 32

enum {
	HC138_IRQ_A0 = 0,
	HC138_IRQ_A1,
	HC138_IRQ_A2,
	HC138_IRQ_E1, /* enable, active low */
	HC138_IRQ_E2, /* enable, active low */
	HC138_IRQ_E3, /* enable, active high */
	HC138_IRQ_Y0, /* outputs, active low */
	HC138_IRQ_Y1,
	HC138_IRQ_Y2,
	HC138_IRQ_Y3,
	HC138_IRQ_Y4,
	HC138_IRQ_Y5,
	HC138_IRQ_Y6,
	HC138_IRQ_Y7,
	HC138_IRQ_COUNT
};

/* Plain names, in enum order: what the bench and tests use ("decoder.E3"). */
static const char *const hc138_irq_names[HC138_IRQ_COUNT] = {
	[HC138_IRQ_A0] = "A0", [HC138_IRQ_A1] = "A1", [HC138_IRQ_A2] = "A2",
	[HC138_IRQ_E1] = "E1", [HC138_IRQ_E2] = "E2", [HC138_IRQ_E3] = "E3",
	[HC138_IRQ_Y0] = "Y0", [HC138_IRQ_Y1] = "Y1", [HC138_IRQ_Y2] = "Y2", [HC138_IRQ_Y3] = "Y3",
	[HC138_IRQ_Y4] = "Y4", [HC138_IRQ_Y5] = "Y5", [HC138_IRQ_Y6] = "Y6", [HC138_IRQ_Y7] = "Y7",
};

typedef struct hc138_t {
	avr_irq_t *irq;          /* HC138_IRQ_COUNT IRQs, in enum order */
	avr_t *avr;              /* whose cycle counter times the inputs (same-cycle races) */
	char name[HC138_NAME_LEN];
	lle_part_log_fn log;
	void *log_ctx;

	uint8_t in_level;        /* bit i: level of input IRQ i (A0..A2, E1..E3); tied inputs hold their tie */
	uint8_t tied;            /* bit i: input IRQ i is tied by config and ignores raises */
	uint8_t tied_logged;     /* bit i: "raise on a tied input ignored" already said */
	uint8_t float_logged;    /* bit i: "floating input" already said */
	uint8_t y_level;         /* bit j: the level last raised on Yj */
	uint8_t pull_mask;       /* bit i: a pull resistor on input IRQ i (config pull_<input>=) ... */
	uint8_t pull_level;      /* ... to this level: what the input reads while floating */
	uint32_t changes;        /* evaluations that changed at least one output */

	uint64_t address_cycle;  /* cycle of the last address input change, and which input ... */
	uint8_t address_input;
	bool address_changed;    /* ... valid once one happened */
	uint64_t enable_cycle;   /* cycle of the last change of "enabled" (E1 E2 E3 = L L H), which input ... */
	uint8_t enable_input;
	bool enable_changed;     /* ... valid once one happened */
	uint32_t violations;     /* address changes racing the enables: glitches on a wrong Y */
	bool strict;             /* a violation is a failure (kind->failed) */
} hc138_t;

/* Allocate the IRQs on avr's pool; inputs start LOW (pulled ones at their pull's level, see
 * hc138_pull), so all Y start HIGH. env may be NULL. */
void hc138_init(avr_t *avr, hc138_t *p, const char *name, const lle_part_env_t *env);
/* Tie input HC138_IRQ_E1/E2/E3 to level: raises on it are ignored from now on. Returns -1 for
 * another input. */
int hc138_tie(hc138_t *p, int input, bool level);
/* A pull resistor on input HC138_IRQ_A0..E3 to level: the input takes that level now if nothing has
 * driven it yet, and whenever it floats. */
void hc138_pull(hc138_t *p, int input, bool level);
/* Free the IRQs (before the avr_t is terminated). */
void hc138_release(hc138_t *p);

extern const lle_part_kind_t hc138_kind;

#endif
