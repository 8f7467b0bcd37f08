/*
 * hc574.c — 74HC574 octal D-type flip-flop with 3-state outputs, in simavr's parts style.
 *
 * Behaviour (Nexperia 74HC574 data sheet, "Functional description", function table):
 *   - the eight flip-flops load D0..D7 on the LOW->HIGH transition of CP, and only then; CP HIGH,
 *     CP LOW and the HIGH->LOW transition change nothing;
 *   - OE HIGH puts Q0..Q7 in the high-impedance state: the Q IRQs are raised floating
 *     (avr_raise_irq_float(..., 1)) with the level they last drove; the flip-flops keep their data
 *     and still load on CP; OE LOW drives Q = stored data again.
 *
 * Timing ("Dynamic characteristics", 5 V): set-up 12-20 ns, hold 5 ns, CP->Q 15-36 ns, all far
 * below one AVR cycle (62.5 ns at 16 MHz), so the model is zero-delay. What one cycle cannot
 * resolve is a D input and CP changing in the same port write: simavr then raises the pins one by
 * one in the same CPU cycle (same avr->cycle). A D level change in the same cycle as a CP rising
 * edge is a set-up/hold violation: it is logged (part, D pin, cycle, what was latched) and counted
 * in `violations`. The datasheet leaves the latched value undefined; this model chooses, per pin:
 *   - D changed before the CP edge (set-up violation): the new level is latched;
 *   - D changed after the CP edge (hold violation): the level before the write stays latched.
 * Both are what a zero-delay evaluation in simavr's pin order gives, so the choice is reproducible
 * and follows the firmware's pin order; a test should treat either case as a firmware bug.
 *
 * Power-up: the contents are undefined on the real chip. They are drawn from env->seed with
 * lle_part_mix (a bench seed reproduces them) and driven on Q at init, as a real chip with OE LOW
 * shows garbage until the first load. Inputs start LOW (CP LOW, so the first CP raise to HIGH is a
 * rising edge; OE LOW, so outputs are driven).
 *
 * Inputs: only the level matters (0 = LOW, non-zero = HIGH); a raise that does not change the
 * level does nothing. A raise with IRQ_FLAG_FLOATING (simavr keeps that flag across plain
 * avr_raise_irq until avr_raise_irq_float(..., 0)) is an undriven CMOS input, one rule at power-up
 * and whenever a driver lets go (an MCU reset tri-states its pins): with a pull resistor (config
 * pull_<input>=0|1, from the board file) it reads the pull's level, which an RC of 10 kΩ and a few pF
 * reaches within one AVR cycle; without one it keeps the level it last had (the charge on its gate;
 * LOW at power-up, uncharged) and "floating input" is logged once per pin.
 *
 * Strict mode: a set-up/hold violation is a failure (kind->failed), as unmodelled use is for the
 * radio: the latched value is undefined on the chip, so a run that goes on after one proves nothing.
 *
 * Stuck-at faults (property stuck=<bit>:<0|1>[,...]|none, the list replaces the previous one): output
 * Q<bit> is stuck LOW or HIGH — a fault of the output pin (shorted to a rail, a dead output stage), so
 * it drives that level whatever D, CP and OE do, OE HIGH included; the flip-flop behind it still loads,
 * and clearing the fault shows its data again (or floats the pin while OE is HIGH). Setting or
 * clearing raises, at once, the Q IRQs whose state changes.
 *
 * Outputs are filtered by the part — a Q IRQ is raised only when its level or its floating state
 * changes. IRQ_FLAG_FILTERED is not set on them: simavr 1.6 compares only the value, so it would
 * swallow a float/drive change that keeps the level.
 */
#include "hc574.h"
#include "props.h"

#include <ctype.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* Output enable is active low (function table: OE H -> Z). */
#define HC574_OE_DISABLED true
#define HC574_LOG_LEN 200

#define HC574_BIT(i) ((uint16_t)(1u << (i)))
#define HC574_BYTE_MASK ((1u << HC574_BITS) - 1u)

static void hc574_say(hc574_t *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void hc574_say(hc574_t *p, const char *fmt, ...)
{
	char text[HC574_LOG_LEN];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(text, sizeof(text), fmt, ap);
	va_end(ap);
	if (p->log)
		p->log(p->log_ctx, p->name, text);
	else
		fprintf(stderr, "%s: %s\n", p->name, text);
}

static bool hc574_level(const hc574_t *p, int input)
{
	return (p->in_level & HC574_BIT(input)) != 0;
}

/*
 * Common front end of every input hook: returns true when this raise changes the input's level,
 * and records the new level. A floating raise keeps the last level (and is said once per pin).
 */
static bool hc574_input_changes(hc574_t *p, avr_irq_t *irq, uint32_t value, int input)
{
	bool level = value != 0;
	if (irq->flags & IRQ_FLAG_FLOATING) {
		if (!(p->pull_mask & HC574_BIT(input))) {
			if (!(p->float_logged & HC574_BIT(input))) {
				p->float_logged |= HC574_BIT(input);
				hc574_say(p, "floating input %s without a pull resistor: keeps its last level, %d (said once "
				          "per pin)", hc574_irq_names[input], hc574_level(p, input));
			}
			return false;
		}
		level = (p->pull_level & HC574_BIT(input)) != 0;
	}
	if (level == hc574_level(p, input))
		return false;
	if (level)
		p->in_level |= HC574_BIT(input);
	else
		p->in_level &= (uint16_t)~HC574_BIT(input);
	return true;
}

/* Raise the Q IRQs whose driven state (level, floating) differs from what they show now. */
static void hc574_drive(hc574_t *p)
{
	/* OE HIGH floats every output but the stuck ones, which drive their level regardless. */
	bool disabled = hc574_level(p, HC574_IRQ_OE) == HC574_OE_DISABLED;
	uint8_t floating = disabled ? (uint8_t)(~p->stuck_mask & HC574_BYTE_MASK) : 0;
	uint8_t driven = (uint8_t)((p->stored & ~p->stuck_mask) | (p->stuck_level & p->stuck_mask));
	/* A floating output keeps the level it last drove; a driven one shows the flip-flop or its fault.
	 * Kept as masks on purpose: Debian's GCC 12.2 at -O2 miscompiled the equivalent per-bit
	 * "bool now != bool was || ..." test in this loop (it tested only `was`). */
	uint8_t level = (uint8_t)((driven & ~floating) | (p->q_level & floating));
	uint8_t changed = (uint8_t)((level ^ p->q_level) | (floating ^ p->q_floating));
	for (int i = 0; i < HC574_BITS; i++)
		if ((changed >> i) & 1u)
			avr_raise_irq_float(p->irq + HC574_IRQ_Q0 + i, (level >> i) & 1u, (floating >> i) & 1u);
	p->q_level = level;
	p->q_floating = floating;
}

static void hc574_violation(hc574_t *p, int bit, uint64_t cycle, bool before_edge)
{
	p->violations++; /* every one is logged too: the bench counts a part's reports */
	bool latched = (p->stored >> bit) & 1u;
	hc574_say(p,
	          "set-up/hold violation: D%d changed in cycle %" PRIu64 ", the cycle of a CP rising edge, %s "
	          "it; latched %d (%s; datasheet: undefined)",
	          bit, cycle, before_edge ? "before" : "after", latched,
	          before_edge ? "the new level" : "the level before the write");
}

/* Hook for D0..D7: remember when each data input changed, to catch a hold violation. */
static void hc574_d_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	hc574_t *p = param;
	int input = (int)irq->irq; /* IRQs were allocated with base 0: irq->irq is the enum value */
	if (!hc574_input_changes(p, irq, value, input))
		return;
	int bit = input - HC574_IRQ_D0;
	uint64_t now = p->avr->cycle;
	p->d_cycle[bit] = now;
	p->d_changed |= (uint8_t)(1u << bit);
	if (p->cp_rose && p->cp_rise_cycle == now)
		hc574_violation(p, bit, now, false); /* the flip-flop keeps what the edge latched */
}

/* Hook for CP: load all eight flip-flops on the LOW->HIGH transition. */
static void hc574_cp_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	hc574_t *p = param;
	if (!hc574_input_changes(p, irq, value, HC574_IRQ_CP) || !hc574_level(p, HC574_IRQ_CP))
		return;
	uint64_t now = p->avr->cycle;
	p->cp_rise_cycle = now;
	p->cp_rose = true;
	p->loads++;
	p->stored = (uint8_t)(p->in_level & HC574_BYTE_MASK); /* D0..D7 are input IRQs 0..7 */
	for (int bit = 0; bit < HC574_BITS; bit++)
		if ((p->d_changed >> bit) & 1u && p->d_cycle[bit] == now)
			hc574_violation(p, bit, now, true); /* the new level was latched above */
	hc574_drive(p);
}

/* Hook for OE: float or drive the outputs; the flip-flops are not touched. */
static void hc574_oe_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	hc574_t *p = param;
	if (hc574_input_changes(p, irq, value, HC574_IRQ_OE))
		hc574_drive(p);
}

void hc574_init(avr_t *avr, hc574_t *p, const char *name, const lle_part_env_t *env)
{
	memset(p, 0, sizeof(*p));
	p->avr = avr;
	snprintf(p->name, sizeof(p->name), "%s", name ? name : "hc574");
	p->log = env ? env->log : NULL;
	p->log_ctx = env ? env->log_ctx : NULL;
	p->strict = env ? env->strict != 0 : false;
	/* simavr copies the names (strdup); its prototype just lacks the inner const. */
	p->irq = avr_alloc_irq(&avr->irq_pool, 0, HC574_IRQ_COUNT, (const char **)hc574_irq_names);

	/* Power-up contents: undefined on the chip, drawn from the seed here. */
	p->stored = (uint8_t)(lle_part_mix(env ? env->seed : 0) & HC574_BYTE_MASK);
	/* The Q IRQs are fresh (IRQ_FLAG_INIT): raise all eight once so they hold the contents. */
	for (int i = 0; i < HC574_BITS; i++)
		avr_raise_irq_float(p->irq + HC574_IRQ_Q0 + i, (p->stored >> i) & 1u, 0);
	p->q_level = p->stored;
	p->q_floating = 0;

	for (int i = HC574_IRQ_D0; i <= HC574_IRQ_D7; i++)
		avr_irq_register_notify(p->irq + i, hc574_d_hook, p);
	avr_irq_register_notify(p->irq + HC574_IRQ_CP, hc574_cp_hook, p);
	avr_irq_register_notify(p->irq + HC574_IRQ_OE, hc574_oe_hook, p);
}

void hc574_release(hc574_t *p)
{
	if (p->irq)
		avr_free_irq(p->irq, HC574_IRQ_COUNT);
	p->irq = NULL;
}

/* --- the bench's view ------------------------------------------------------------------------ */

void hc574_pull(hc574_t *p, int input, bool level)
{
	p->pull_mask |= HC574_BIT(input);
	if (level)
		p->pull_level |= HC574_BIT(input);
	if (p->irq[input].flags & IRQ_FLAG_INIT) { /* nothing drove it yet: it sits at the pull's level */
		if (level)
			p->in_level |= HC574_BIT(input);
		else
			p->in_level &= (uint16_t)~HC574_BIT(input);
		hc574_drive(p);
	}
}

static int hc574_kind_init(avr_t *avr, void *part, const char *name, const char *config,
                           const lle_part_env_t *env, char *err, size_t err_len)
{
	int pull[HC574_IRQ_Q0];
	for (int i = 0; i < HC574_IRQ_Q0; i++)
		pull[i] = -1;
	/* Parse everything first: a refused config allocates nothing. */
	for (const char *word = config ? config : ""; *word;) {
		if (isspace((unsigned char)*word)) {
			word++;
			continue;
		}
		size_t len = strcspn(word, " \t\r\n");
		const char *eq = memchr(word, '=', len);
		size_t key_len = eq ? (size_t)(eq - word) : len;
		int input = props_pull_input(word, key_len, hc574_irq_names, HC574_IRQ_D0, HC574_IRQ_OE);
		if (input < 0) {
			snprintf(err, err_len, "unknown config key '%.*s' (hc574 takes pull_<d0..d7, cp, oe> = 0|1)",
			         (int)key_len, word);
			return -1;
		}
		int level = eq ? props_level(eq + 1, len - key_len - 1) : -1;
		if (level < 0 || pull[input] >= 0) {
			snprintf(err, err_len, "config key '%.*s': %s", (int)key_len, word,
			         level < 0 ? "not a level (0, 1, low or high)" : "given twice");
			return -1;
		}
		pull[input] = level;
		word += len;
	}
	hc574_init(avr, part, name, env);
	for (int i = 0; i < HC574_IRQ_Q0; i++)
		if (pull[i] >= 0)
			hc574_pull(part, i, pull[i] != 0);
	return 0;
}

/* set hook: stuck=<bit>:<0|1>[,...]|none replaces the stuck-at faults and drives the outputs now. */
static int hc574_kind_set(void *part, const char *key, const char *value, char *err, size_t err_len)
{
	static const props_list_spec_t stuck = {.key = "stuck", .index_name = "bit", .index_count = HC574_BITS,
	                                        .value_name = "level", .value_min = 0, .value_max = 1,
	                                        .value_integer = true};
	hc574_t *p = part;
	if (strcmp(key, stuck.key) != 0)
		return props_unknown(key, "hc574", "stuck", err, err_len);
	props_item_t items[HC574_BITS];
	int count = props_list(&stuck, value, items, err, err_len);
	if (count < 0)
		return -1;
	p->stuck_mask = p->stuck_level = 0;
	for (int i = 0; i < count; i++) {
		p->stuck_mask |= (uint8_t)(1u << items[i].index);
		p->stuck_level |= (uint8_t)((items[i].value != 0) << items[i].index);
	}
	hc574_drive(p);
	return 0;
}

static avr_irq_t *hc574_kind_irqs(void *part)
{
	return ((hc574_t *)part)->irq;
}

static void hc574_kind_release(void *part)
{
	hc574_release(part);
}

/* kind->failed: strict mode's verdict on the set-up/hold violations. */
static int hc574_kind_failed(const void *part)
{
	const hc574_t *p = part;
	return p->strict && p->violations;
}

const lle_part_kind_t hc574_kind = {
	.kind = "hc574",
	.size = sizeof(hc574_t),
	.irq_count = HC574_IRQ_COUNT,
	.irq_names = hc574_irq_names,
	.init = hc574_kind_init,
	.irqs = hc574_kind_irqs,
	.release = hc574_kind_release,
	.failed = hc574_kind_failed,
	.set = hc574_kind_set,
};
