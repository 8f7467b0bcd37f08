/*
 * hc138.c — 74HC138 3-to-8 line decoder, inverting, in simavr's parts style.
 *
 * Behaviour (Nexperia 74HC138 data sheet, "Functional description", function table):
 *   E1 E2 E3 | Y[A2A1A0] | other Y
 *   L  L  H  |     L     |    H
 *   otherwise: all Y H
 * Combinational and zero-delay (t_pd ≈ 12-14 ns at 5 V, "Dynamic characteristics", far below one
 * AVR cycle): the outputs are re-evaluated on every input level change. An output is raised only
 * when its level changes, and outputs going HIGH are raised before the one going LOW, so a
 * consumer never sees two outputs LOW at once.
 *
 * Floating inputs, one rule at power-up and whenever a driver lets go (an MCU reset tri-states its
 * pins): an input with a pull resistor (config pull_<input>=0|1, from the board file) reads the pull's
 * level — the RC of a 10 kΩ pull and a few pF of input settles in well under one AVR cycle; an input
 * without one keeps the level it last had, the charge on its gate (a CMOS input has no defined
 * level of its own, datasheet "Recommended operating conditions": V_I must be driven), and is LOW at
 * power-up, the gate uncharged. A floating raise of an unpulled input is logged once per pin.
 *
 * Config: "e1=L e2=L e3=H" style keys tie an enable to a fixed level (values 0/1, low/high, l/h,
 * any case). A tied enable takes that level at once, ignores every raise on its IRQ and logs that
 * once. rev-a ties E1 and E2 LOW: "e1=0 e2=0". "pull_e3=0" (any input A0..E3) is a pull resistor.
 * Any other key is refused with a reason.
 *
 * Inputs: only the level matters (0 = LOW, non-zero = HIGH).
 *
 * Races (violations): the outputs' propagation delays from A0..A2 and from E1..E3 differ (datasheet
 * "Dynamic characteristics": t_pd An->Yn up to 36 ns, En->Yn up to 40 ns at 4.5 V, with their own
 * skews), so an address input that changes while the decoder is enabled, or in the same CPU cycle
 * as it is enabled or disabled, lets a wrong output go LOW for a moment: a wrong column lights. The
 * model evaluates in simavr's pin order and logs each such change as a violation (counted, and a
 * failure in strict mode: kind->failed). Firmware must change the address with the decoder off.
 *
 * Note for consumers: simavr raises the pins of one port write one by one in the same cycle, so
 * an address change on A0..A2 while enabled passes through intermediate addresses, each lasting
 * zero time (same avr->cycle). A consumer that integrates over time (the matrix) sees no light
 * from them; one that counts edges should count only the last state of a cycle.
 */
#include "hc138.h"
#include "props.h"

#include <ctype.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#define HC138_LOG_LEN 200
#define HC138_BIT(i) ((uint8_t)(1u << (i)))
#define HC138_ALL_HIGH ((uint8_t)((1u << HC138_OUTPUTS) - 1u))
/* Enable levels that select an output (function table). */
#define HC138_E1_ACTIVE false
#define HC138_E2_ACTIVE false
#define HC138_E3_ACTIVE true

static void hc138_say(hc138_t *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void hc138_say(hc138_t *p, const char *fmt, ...)
{
	char text[HC138_LOG_LEN];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(text, sizeof(text), fmt, ap);
	va_end(ap);
	if (p->log)
		p->log(p->log_ctx, p->name, text);
	else
		fprintf(stderr, "%s: %s\n", p->name, text);
}

static bool hc138_level(const hc138_t *p, int input)
{
	return (p->in_level & HC138_BIT(input)) != 0;
}

static void hc138_set_level(hc138_t *p, int input, bool level)
{
	if (level)
		p->in_level |= HC138_BIT(input);
	else
		p->in_level &= (uint8_t)~HC138_BIT(input);
}

static bool hc138_enabled(const hc138_t *p)
{
	return hc138_level(p, HC138_IRQ_E1) == HC138_E1_ACTIVE && hc138_level(p, HC138_IRQ_E2) == HC138_E2_ACTIVE &&
	       hc138_level(p, HC138_IRQ_E3) == HC138_E3_ACTIVE;
}

/* The output levels the function table gives for the current inputs (bit j = Yj). */
static uint8_t hc138_decode(const hc138_t *p)
{
	if (!hc138_enabled(p))
		return HC138_ALL_HIGH;
	unsigned address = 0;
	for (int bit = 0; bit < HC138_ADDR_BITS; bit++)
		if (hc138_level(p, HC138_IRQ_A0 + bit))
			address |= 1u << bit;
	return (uint8_t)(HC138_ALL_HIGH & ~(1u << address));
}

/* Raise the outputs that change: those going HIGH first, then the one going LOW. */
static void hc138_evaluate(hc138_t *p)
{
	uint8_t next = hc138_decode(p), changed = next ^ p->y_level;
	if (!changed)
		return;
	p->changes++;
	uint8_t rising = changed & next, falling = changed & (uint8_t)~next;
	for (int j = 0; j < HC138_OUTPUTS; j++)
		if ((rising >> j) & 1u)
			avr_raise_irq(p->irq + HC138_IRQ_Y0 + j, 1);
	for (int j = 0; j < HC138_OUTPUTS; j++)
		if ((falling >> j) & 1u)
			avr_raise_irq(p->irq + HC138_IRQ_Y0 + j, 0);
	p->y_level = next;
}

static void hc138_violation(hc138_t *p, uint64_t cycle, const char *when, int enable)
{
	p->violations++;
	hc138_say(p, "race: %s changed in cycle %" PRIu64 " %s%s%s: a wrong Y glitches LOW (t_pd from An and En "
	          "differ); change the address with the decoder off",
	          hc138_irq_names[p->address_input], cycle, when, enable >= 0 ? hc138_irq_names[enable] : "",
	          enable >= 0 ? " switched the decoder" : "");
}

/* The input's level changed: note it for the race check, then re-evaluate. */
static void hc138_take(hc138_t *p, int input, bool level)
{
	uint64_t now = p->avr ? p->avr->cycle : 0;
	bool was_enabled = hc138_enabled(p);
	hc138_set_level(p, input, level);
	if (input <= HC138_IRQ_A2) {
		p->address_input = (uint8_t)input;
		if (was_enabled)
			hc138_violation(p, now, "while the decoder was enabled", -1);
		else if (p->enable_changed && p->enable_cycle == now)
			hc138_violation(p, now, "the cycle ", p->enable_input);
		p->address_cycle = now;
		p->address_changed = true;
	} else if (hc138_enabled(p) != was_enabled) {
		if (p->address_changed && p->address_cycle == now)
			hc138_violation(p, now, "the cycle ", input);
		p->enable_cycle = now;
		p->enable_input = (uint8_t)input;
		p->enable_changed = true;
	}
	hc138_evaluate(p);
}

/* Hook for A0..A2, E1, E2, E3: take the new level and re-evaluate. */
static void hc138_input_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	hc138_t *p = param;
	int input = (int)irq->irq; /* IRQs were allocated with base 0: irq->irq is the enum value */
	if (p->tied & HC138_BIT(input)) {
		if (!(p->tied_logged & HC138_BIT(input))) {
			p->tied_logged |= HC138_BIT(input);
			hc138_say(p, "%s is tied %s by config: raises on it are ignored (said once)",
			          hc138_irq_names[input], hc138_level(p, input) ? "HIGH" : "LOW");
		}
		return;
	}
	bool level = value != 0;
	if (irq->flags & IRQ_FLAG_FLOATING) {
		if (!(p->pull_mask & HC138_BIT(input))) {
			if (!(p->float_logged & HC138_BIT(input))) {
				p->float_logged |= HC138_BIT(input);
				hc138_say(p, "floating input %s without a pull resistor: keeps its last level, %d (said "
				          "once per pin)", hc138_irq_names[input], hc138_level(p, input));
			}
			return;
		}
		level = (p->pull_level & HC138_BIT(input)) != 0;
	}
	if (level != hc138_level(p, input))
		hc138_take(p, input, level);
}

void hc138_init(avr_t *avr, hc138_t *p, const char *name, const lle_part_env_t *env)
{
	memset(p, 0, sizeof(*p));
	p->avr = avr;
	snprintf(p->name, sizeof(p->name), "%s", name ? name : "hc138");
	p->log = env ? env->log : NULL;
	p->log_ctx = env ? env->log_ctx : NULL;
	p->strict = env ? env->strict != 0 : false;
	/* simavr copies the names (strdup); its prototype just lacks the inner const. */
	p->irq = avr_alloc_irq(&avr->irq_pool, 0, HC138_IRQ_COUNT, (const char **)hc138_irq_names);

	/* Inputs start LOW: disabled, all Y HIGH. Raise them once so the IRQs hold that. */
	p->y_level = hc138_decode(p);
	for (int j = 0; j < HC138_OUTPUTS; j++)
		avr_raise_irq(p->irq + HC138_IRQ_Y0 + j, (p->y_level >> j) & 1u);

	for (int i = HC138_IRQ_A0; i <= HC138_IRQ_E3; i++)
		avr_irq_register_notify(p->irq + i, hc138_input_hook, p);
}

void hc138_pull(hc138_t *p, int input, bool level)
{
	p->pull_mask |= HC138_BIT(input);
	if (level)
		p->pull_level |= HC138_BIT(input);
	if (!(p->tied & HC138_BIT(input)) && (p->irq[input].flags & IRQ_FLAG_INIT)) { /* nothing drove it yet */
		hc138_set_level(p, input, level);
		hc138_evaluate(p);
	}
}

int hc138_tie(hc138_t *p, int input, bool level)
{
	if (input < HC138_IRQ_E1 || input > HC138_IRQ_E3)
		return -1;
	p->tied |= HC138_BIT(input);
	hc138_set_level(p, input, level);
	hc138_evaluate(p);
	return 0;
}

void hc138_release(hc138_t *p)
{
	if (p->irq)
		avr_free_irq(p->irq, HC138_IRQ_COUNT);
	p->irq = NULL;
}

/* --- the bench's view ------------------------------------------------------------------------ */

static int hc138_kind_init(avr_t *avr, void *part, const char *name, const char *config,
                           const lle_part_env_t *env, char *err, size_t err_len)
{
	int tie[HC138_IRQ_COUNT], pull[HC138_IRQ_COUNT];
	for (int i = 0; i < HC138_IRQ_COUNT; i++)
		tie[i] = pull[i] = -1;
	/* Parse everything first: a refused config allocates nothing. */
	for (const char *word = config ? config : ""; *word;) {
		if (isspace((unsigned char)*word)) {
			word++;
			continue;
		}
		size_t len = strcspn(word, " \t\r\n");
		const char *eq = memchr(word, '=', len);
		size_t key_len = eq ? (size_t)(eq - word) : len;
		int input = -1, *slot = tie;
		for (int i = HC138_IRQ_E1; i <= HC138_IRQ_E3; i++) /* the tie keys are the enable names */
			if (strlen(hc138_irq_names[i]) == key_len && strncasecmp(hc138_irq_names[i], word, key_len) == 0)
				input = i;
		if (input < 0 && (input = props_pull_input(word, key_len, hc138_irq_names, HC138_IRQ_A0, HC138_IRQ_E3)) >= 0)
			slot = pull;
		if (input < 0) {
			snprintf(err, err_len, "unknown config key '%.*s' (hc138 takes e1, e2, e3 = 0|1|low|high and "
			         "pull_<a0..e3> = 0|1)", (int)key_len, word);
			return -1;
		}
		int level = eq ? props_level(eq + 1, len - key_len - 1) : -1;
		if (level < 0) {
			snprintf(err, err_len, "config key '%.*s': '%.*s' is not a level (0, 1, low or high)",
			         (int)key_len, word, (int)(eq ? len - key_len - 1 : 0), eq ? eq + 1 : "");
			return -1;
		}
		if (slot[input] >= 0) {
			snprintf(err, err_len, "config key '%.*s' given twice", (int)key_len, word);
			return -1;
		}
		slot[input] = level;
		word += len;
	}
	hc138_init(avr, part, name, env);
	for (int i = HC138_IRQ_E1; i <= HC138_IRQ_E3; i++)
		if (tie[i] >= 0)
			hc138_tie(part, i, tie[i] != 0);
	for (int i = HC138_IRQ_A0; i <= HC138_IRQ_E3; i++)
		if (pull[i] >= 0)
			hc138_pull(part, i, pull[i] != 0);
	return 0;
}

static avr_irq_t *hc138_kind_irqs(void *part)
{
	return ((hc138_t *)part)->irq;
}

static void hc138_kind_release(void *part)
{
	hc138_release(part);
}

/* kind->failed: strict mode's verdict on the races. */
static int hc138_kind_failed(const void *part)
{
	const hc138_t *p = part;
	return p->strict && p->violations;
}

const lle_part_kind_t hc138_kind = {
	.kind = "hc138",
	.size = sizeof(hc138_t),
	.irq_count = HC138_IRQ_COUNT,
	.irq_names = hc138_irq_names,
	.init = hc138_kind_init,
	.irqs = hc138_kind_irqs,
	.release = hc138_kind_release,
	.failed = hc138_kind_failed,
};
