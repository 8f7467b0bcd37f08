/*
 * light.c — the bench side of light: links from the scanner's LED matrix to a robot's LDR part, and
 * the LDR part's settable quantities (pose, ambient, height, noise) and readings (illuminance, resistance, voltage).
 *
 * A light link observes the matrix part (matrix_observe): every change of the lit set, stamped with
 * the matrix board's time, is posted to the LDR's board as an event at that time + the link latency
 * (a cross-board link needs a latency of at least the lockstep quantum, like a pin link, so the
 * event never reaches the robot in its past). The event hands the bitmap to ldr_set_lit. Light
 * itself is instantaneous; the latency (a few us by default) is a lockstep device and is negligible
 * against the LDR's time constants (tens of ms). Changes are delivered in the order they happened;
 * several in one matrix cycle are delivered in order at the same instant, the last being the final
 * state of that cycle, so the intermediate ones last no time and the LDR integrates nothing for them.
 * On a link within one board with latency 0, the change is handed over at once.
 *
 * The link starts in step: at lle_light_link the LDR part takes the matrix's present lit set.
 * The bitmaps in flight are kept in a FIFO owned by the link, which the LDR part frees with itself.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bench_internal.h"
#include "ldr.h"
#include "matrix.h"

typedef struct light_link {
	lle_bench_t *bench;
	avr_t *from_avr;     /* the matrix's board: its cycles stamp the changes */
	lle_board_t *to;     /* the LDR's board */
	ldr_t *ldr;
	uint64_t latency_ns;
	bool direct;         /* same board, no latency: hand over at once */
	uint8_t (*fifo)[MATRIX_BITMAP_BYTES]; /* bitmaps in flight, oldest at head */
	size_t head, len, cap;
} light_link_t;

static void link_free(void *ctx)
{
	light_link_t *link = ctx;
	if (link)
		free(link->fifo);
	free(link);
}

static bool fifo_push(light_link_t *link, const uint8_t *lit)
{
	if (link->len == link->cap) {
		size_t cap = link->cap ? 2 * link->cap : 16;
		uint8_t(*fifo)[MATRIX_BITMAP_BYTES] = malloc(cap * sizeof(*fifo));
		if (!fifo)
			return false;
		for (size_t i = 0; i < link->len; i++)
			memcpy(fifo[i], link->fifo[(link->head + i) % link->cap], MATRIX_BITMAP_BYTES);
		free(link->fifo);
		link->fifo = fifo;
		link->head = 0;
		link->cap = cap;
	}
	memcpy(link->fifo[(link->head + link->len) % link->cap], lit, MATRIX_BITMAP_BYTES);
	link->len++;
	return true;
}

/* Event on the LDR's board: the oldest change in flight arrives. */
static void link_deliver(lle_board_t *board, uint32_t value, void *ctx)
{
	(void)board;
	(void)value;
	light_link_t *link = ctx;
	if (!link->len)
		return;
	ldr_set_lit(link->ldr, link->fifo[link->head]);
	link->head = (link->head + 1) % link->cap;
	link->len--;
}

/* Matrix observer: the lit set changed in cycle `cycle` of the matrix's board. */
static void link_on_change(void *ctx, uint64_t cycle, const uint8_t *lit)
{
	light_link_t *link = ctx;
	if (link->direct) {
		ldr_set_lit(link->ldr, lit);
		return;
	}
	if (!fifo_push(link, lit)) {
		link->bench->status = lle_fail(link->bench, LLE_ERR_SYS, "out of memory in the light link");
		return;
	}
	uint64_t when = lle_cycles_to_ns(link->from_avr, cycle) + link->latency_ns;
	if (lle_event_post(link->to, when, link_deliver, link, 0) != LLE_OK)
		link->len--; /* refused (the reason is the bench's sticky error): drop it again */
}

static lle_part_t *find_kind(lle_bench_t *bench, const char *name, const lle_part_kind_t *kind, const char *what)
{
	lle_part_t *part = name ? lle_part_find(bench, name) : NULL;
	if (!part || part->kind != kind) {
		lle_fail(bench, LLE_ERR_ARG, "no %s part '%s'", what, name ? name : "");
		return NULL;
	}
	return part;
}

int lle_light_link(lle_bench_t *bench, const char *matrix_part, const char *ldr_part, uint64_t latency_ns)
{
	lle_part_t *mp = find_kind(bench, matrix_part, &matrix_kind, "matrix");
	lle_part_t *lp = mp ? find_kind(bench, ldr_part, &ldr_kind, "ldr") : NULL;
	if (!lp)
		return LLE_ERR_ARG;
	ldr_t *ldr = lp->state;
	matrix_t *matrix = mp->state;
	if (ldr->link)
		return lle_fail(bench, LLE_ERR_ARG, "ldr part '%s' already has a light link", ldr_part);
	bool same_board = mp->board == lp->board;
	if (!same_board && latency_ns < bench->quantum_ns)
		return lle_fail(bench, LLE_ERR_ARG,
		                "light link latency %llu ns is below the lockstep quantum %llu ns: lower the quantum first",
		                (unsigned long long)latency_ns, (unsigned long long)bench->quantum_ns);
	light_link_t *link = calloc(1, sizeof(*link));
	if (!link)
		return lle_fail(bench, LLE_ERR_SYS, "out of memory for a light link");
	*link = (light_link_t){.bench = bench, .from_avr = mp->board->avr, .to = lp->board, .ldr = ldr,
	                       .latency_ns = latency_ns, .direct = same_board && latency_ns == 0};
	if (matrix_observe(matrix, link_on_change, link) != 0) {
		free(link);
		return lle_fail(bench, LLE_ERR_ARG, "matrix part '%s' has %d light links already", matrix_part,
		                MATRIX_MAX_OBSERVERS);
	}
	ldr->link = link;
	ldr->link_free = link_free;
	size_t len;
	const matrix_change_t *changes = matrix_changes(matrix, &len);
	if (len)
		ldr_set_lit(ldr, changes[len - 1].lit); /* start in step with the floor */
	return LLE_OK;
}

static ldr_t *find_ldr(lle_bench_t *bench, const char *part)
{
	lle_part_t *p = find_kind(bench, part, &ldr_kind, "ldr");
	return p ? p->state : NULL;
}

static ldr_t *find_sensor(lle_bench_t *bench, const char *part, int k)
{
	ldr_t *ldr = find_ldr(bench, part);
	if (ldr && (k < 0 || k >= ldr->cfg.sensors)) {
		lle_fail(bench, LLE_ERR_ARG, "ldr part '%s' has sensors 0..%d, not %d", part, ldr->cfg.sensors - 1, k);
		return NULL;
	}
	return ldr;
}

int lle_ldr_set_pose(lle_bench_t *bench, const char *part, double x_mm, double y_mm, double heading_deg)
{
	ldr_t *ldr = find_ldr(bench, part);
	if (!ldr)
		return LLE_ERR_ARG;
	if (!isfinite(x_mm) || !isfinite(y_mm) || !isfinite(heading_deg))
		return lle_fail(bench, LLE_ERR_ARG, "pose (%g mm, %g mm, %g deg) is not finite", x_mm, y_mm, heading_deg);
	if (ldr->motion.set_pose) /* the robot drives: it is put there, and the LDRs with it */
		ldr->motion.set_pose(ldr->motion.ctx, x_mm, y_mm, heading_deg);
	ldr_set_pose(ldr, x_mm, y_mm, heading_deg);
	return LLE_OK;
}

int lle_ldr_set_ambient(lle_bench_t *bench, const char *part, double lux)
{
	ldr_t *ldr = find_ldr(bench, part);
	if (!ldr)
		return LLE_ERR_ARG;
	if (!isfinite(lux) || lux < 0)
		return lle_fail(bench, LLE_ERR_ARG, "ambient illuminance must be finite and >= 0 lx, got %g", lux);
	ldr_set_ambient(ldr, lux);
	return LLE_OK;
}

int lle_ldr_set_height(lle_bench_t *bench, const char *part, double height_mm)
{
	ldr_t *ldr = find_ldr(bench, part);
	if (!ldr)
		return LLE_ERR_ARG;
	if (!isfinite(height_mm) || height_mm <= 0)
		return lle_fail(bench, LLE_ERR_ARG, "LDR height must be finite and > 0 mm, got %g", height_mm);
	ldr_set_height(ldr, height_mm);
	return LLE_OK;
}

int lle_ldr_set_noise(lle_bench_t *bench, const char *part, double sigma_mv)
{
	ldr_t *ldr = find_ldr(bench, part);
	if (!ldr)
		return LLE_ERR_ARG;
	if (!isfinite(sigma_mv) || sigma_mv < 0)
		return lle_fail(bench, LLE_ERR_ARG, "LDR noise must be finite and >= 0 mV, got %g", sigma_mv);
	ldr_set_noise(ldr, sigma_mv);
	return LLE_OK;
}

double lle_ldr_illuminance(lle_bench_t *bench, const char *part, int k)
{
	ldr_t *ldr = find_sensor(bench, part, k);
	return ldr ? ldr_illuminance(ldr, k) : NAN;
}

double lle_ldr_resistance(lle_bench_t *bench, const char *part, int k)
{
	ldr_t *ldr = find_sensor(bench, part, k);
	return ldr ? ldr_resistance(ldr, k) : NAN;
}

double lle_ldr_voltage_mv(lle_bench_t *bench, const char *part, int k)
{
	ldr_t *ldr = find_sensor(bench, part, k);
	return ldr ? ldr_voltage_mv(ldr, k) : NAN;
}
