/*
 * ldr.c — a robot's LDRs (GL5528 class) under the LED floor, their dividers and the ADC inputs, in
 * simavr's parts style.
 *
 * Facts used (docs/parts.md "ldr", docs/simavr.md "ADC", docs/geometry.md "Optics and LDR model"):
 *
 * Geometry. LED (r, c) is a point source at (x, y) = (c * pitch, r * pitch) in the floor plane (x along
 * the columns, y along the rows). The robot's centre is at (x0, y0) with heading th counter-clockwise
 * from +x; LDR k sits on the ring of radius R at angle a_k = th + angle0 + k * 360 / sensors, i.e. at
 * (x0 + R cos a_k, y0 + R sin a_k), at height h above the LED plane, facing down.
 *
 * Optics (white 5 mm LED: I0 ~ 5 cd at 20 mA, half-angle 30 deg). A lit LED radiates
 * I(theta) = I0 cos^m(theta) with m = -ln 2 / ln cos(half angle) (I falls to half at the half angle);
 * a downward-facing LDR at distance d (d^2 = lateral^2 + h^2, both in metres) receives, by the
 * inverse-square and cosine laws with cos(theta) = h / d on both sides,
 *     E = I0 (h/d)^(m+1) / d^2  [lx = cd / m^2]
 * summed over the LEDs lit at this instant, plus the ambient illuminance. The table E[k][led] for the
 * present pose is built whenever the pose changes; a change of the lit set only re-sums it.
 *
 * LDR. G(E) = 1/R(E) + 1/R_dark with R(E) = R10 (E / 10 lx)^-gamma, i.e. R(E) in parallel with the
 * dark resistance; E = 0 gives G = 1/R_dark. The conductance G follows a first-order lag towards
 * G(E): dG/dt = (G(E) - G) / tau, tau = tau_rise while G(E) > G (brightening), tau_decay otherwise
 * (GL5528: rise ~ 20 ms to 63 %, decay ~ 30 ms to 37 %; the board file gives both). The illuminance
 * is piecewise constant between changes (lit set, pose, ambient), and within one such interval G
 * moves monotonically towards the same target, so tau does not change inside it and the closed form
 *     G(t0 + dt) = G(E) + (G(t0) - G(E)) exp(-dt / tau)
 * is exact. G is advanced with it lazily — just before the illuminance changes and whenever a value
 * is needed (a conversion, a query) — over the board's cycles: no fixed step, no averaged light, so
 * the 1/8-duty multiplex waveform is integrated as it is. At start every LDR is settled at G(E) of
 * the start illuminance (ambient, nothing lit).
 *
 * Divider. ldr-to-gnd: V = AVCC R / (R + R_fixed); ldr-to-avcc: V = AVCC R_fixed / (R + R_fixed).
 *
 * Faults (runtime properties, lle_part_set; each list replaces the previous one). They are faults of
 * the electrical path: the cell's own conductance G keeps following the light underneath, so clearing
 * a fault reads the cell as it would be now.
 *   dead=<k,...>|none: LDR k is open-circuit, R = infinity, G = 0. No current flows through R_fixed,
 *     so the ADC pin sits at R_fixed's rail: AVCC for ldr-to-gnd (R / (R + R_fixed) -> 1), 0 V for
 *     ldr-to-avcc (R_fixed / (R + R_fixed) -> 0). (The ADC input's own resistance, R_AIN = 100 MOhm
 *     typical in the ATmega328P datasheet's "ADC characteristics", is neglected here as everywhere
 *     in this model.)
 *   stuck=<k>:<ohm>[,...]|none: LDR k's resistance is fixed at ohm >= 0 (0: a shorted cell; large: a
 *     cracked one). dead wins over stuck on the same LDR (nothing is connected to be stuck).
 *
 * Part tolerance (runtime properties r10_ohm=, gamma=, r_dark_ohm=, each <k>:<value>[,...]|none; each
 * list replaces the previous one, the LDRs it does not name have the config's value). A real robot's
 * eight cells are not the board file's nominal part: the GL55xx data sheets give the light resistance
 * at 10 lx as a range (GL5528: 10..20 kOhm, GL5537-1: 20..30 kOhm), the dark resistance as a minimum
 * (1 MOhm, 2 MOhm) and gamma as a typical value (0.6, 0.7). Each cell then follows its own G(E). The
 * values taken are those of CdS cells at all (the GL55 family spans R10 2 kOhm..1 MOhm, gamma 0.5..0.8):
 * r10_ohm 100 Ohm..10 MOhm, gamma 0.3..1.2, r_dark_ohm 10 kOhm..1 GOhm; anything else is refused.
 *
 * Flicker (flicker_hz=<f>, 0..10 kHz, and flicker_depth=<d>, 0..1): the ambient illuminance becomes
 * E_amb(t) = ambient (1 + d sin(2 pi f t)), t the board's simulated time. f is the light's frequency:
 * lamps on 50/60 Hz mains flicker at 100/120 Hz (the power, ~ the square of the current, peaks twice
 * per mains cycle), so mains flicker is flicker_hz=100 or 120. The target G(E(t)) now varies within
 * an interval, and has no closed-form lag response (G ~ E^gamma of a sine, tau switching with the
 * sign of G(E) - G), so the lag is integrated over sub-steps of at most 1 / (32 f), each exactly with
 * the light at its midpoint (midpoint rule: the fundamental of the ripple is attenuated by
 * sinc(pi / 32) ~ 1 - 0.16 %, no phase error). The path without flicker (f = 0, d = 0 or no ambient
 * light) is the exact closed form above, unchanged. Conversions sample G at their instant as before.
 * Above 10 kHz the CdS lag (tau ~ tens of ms) leaves a ripple of < 1e-3 of the light's, while the
 * sub-steps cost grows with f: refused.
 *
 * Motion (ldr_follow: the drive part gives the pose while the robot drives, src/motion.c). The light now
 * changes continuously with the pose, and between changes of the lit set it is integrated over
 * sub-steps, each exactly (the closed form above) with the light of the pose at its midpoint (midpoint
 * rule; the pose itself is the drive's, exact to < 1 um). A sub-step lasts at most min(tau) / 8 and
 * moves no LDR by more than height / 32 (the light's spatial scale is the height, not the pitch: one
 * LED's light, E ~ (r^2 + h^2)^-p with p = (m + 3) / 2 ~ 3.9, has |d ln E / ds| <= p / h, at r = h; a
 * sum of LEDs no more). The speed bound is the drive's (v + w R over the interval). To leading order the
 * conductance's relative error along the motion is then at most
 *     B = k ds / 96 + ds^2 (2 gamma p / h^2 + k^2) / 24,   k = gamma p / h, ds = h / 32
 * (the midpoint rule's error per sub-step, h^3/24 of the target's curvature and h^3/(12 tau) of its slope,
 * accumulated over the lag's memory tau): B = gamma p / 3072 + (2 gamma p + (gamma p)^2) / 24576, 0.12 %
 * on rev-a, 0.14 % on rev-b, whatever the speed. tests/parts/test_ldr_motion.py checks it against a
 * fine-step reference. A robot standing still (speed bound exactly 0) takes the exact static path above;
 * when it comes to rest the table is rebuilt for the pose it stopped at. Flicker's sub-step limit applies
 * as well when both are on.
 *
 * ADC (simavr 1.6 avr_adc.c). simavr raises ADC_IRQ_OUT_TRIGGER with the avr_adc_mux_t of ADMUX when a
 * conversion starts (ADSC written, or the next free-running conversion), and converts, when ADCL/ADCH
 * is read, the millivolts last raised on ADC_IRQ_ADC0 + channel as (mV * 1023) / Vref (it scales by
 * 1023, not the datasheet's 1024: §24.7 ADC = Vin * 1024 / Vref). On the trigger the part computes the
 * voltage of the muxed channel's LDR at that instant and raises it, rounded to the nearest mV (the IRQ
 * carries whole mV), on its OUT<k> IRQ, which is connected to ADC_IRQ_ADC0 + channel[k]. The
 * datasheet's sample-and-hold instant (1.5 ADC clocks after the start, §24.4) is ~12 us later at
 * prescaler 128: G moves by < 0.1 % in that time (tau >= ms), so the start is used. Only single-ended
 * channels are modelled: any other mux kind (differential, temperature, bandgap, ...) and a channel
 * with no LDR are logged loudly (the first time per kind and per channel) and left to simavr.
 * avr->avcc/aref are the bench's business (set from the board file); the divider's supply is the
 * part's own avcc_mv config word.
 *
 * Config: "key=value" words, all required: rows, cols, pitch_mm, sensors, radius_mm, angle0_deg,
 * height_mm, intensity_cd, half_angle_deg, ambient_lux, r10_ohm, gamma, r_dark_ohm, tau_rise_ms,
 * tau_decay_ms, r_fixed_ohm, divider (ldr-to-gnd | ldr-to-avcc), avcc_mv, channels=c0,c1,... (LDR k
 * -> ADC channel ck). An unknown, repeated, missing or out-of-range key is refused, naming the key.
 */
#include "ldr.h"

#include <ctype.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_adc.h"
#include "props.h"

/* GL5528 data sheet: the light resistance is specified at 10 lx (R10). */
#define LDR_R10_LUX 10.0
#define LDR_MM_PER_M 1000.0
#define LDR_MS_PER_S 1000.0
#define LDR_FULL_TURN_DEG 360.0
#define LDR_RIGHT_ANGLE_DEG 90.0
#define LDR_LOG_LEN 240
#define LDR_BITS_PER_BYTE 8
/* Flicker: sub-steps per period of the light's ripple, and the highest frequency taken. */
#define LDR_FLICKER_STEPS_PER_PERIOD 32.0
#define LDR_FLICKER_MAX_HZ 10000.0
/* Motion: sub-steps of at most height / 32 of any LDR's path and min(tau) / 8 ("Motion" above). */
#define LDR_MOTION_STEPS_PER_HEIGHT 32.0
#define LDR_MOTION_STEPS_PER_TAU 8.0

static void ldr_say(ldr_t *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void ldr_say(ldr_t *p, const char *fmt, ...)
{
	char text[LDR_LOG_LEN];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(text, sizeof(text), fmt, ap);
	va_end(ap);
	if (p->log)
		p->log(p->log_ctx, p->name, text);
	else
		fprintf(stderr, "%s: %s\n", p->name, text);
}

static double deg_to_rad(double deg)
{
	return deg * (2.0 * M_PI / LDR_FULL_TURN_DEG);
}

static bool led_is_lit(const uint8_t *bitmap, int led)
{
	return (bitmap[led / LDR_BITS_PER_BYTE] >> (led % LDR_BITS_PER_BYTE)) & 1u;
}

/* --- the model --------------------------------------------------------------------------------- */

/* LDR k's G(E) = (E / 10 lx)^gamma / R10 + 1 / R_dark, in S, with that cell's own constants. */
static double conductance_at(const ldr_t *p, int k, double lux)
{
	const ldr_cell_t *c = &p->cell[k];
	double light = lux > 0 ? pow(lux / LDR_R10_LUX, c->gamma) / c->r10_ohm : 0.0;
	return light + 1.0 / c->r_dark_ohm;
}

static bool ldr_flickers(const ldr_t *p)
{
	return p->flicker_hz > 0 && p->flicker_depth > 0 && p->ambient_lux > 0;
}

/* The ambient illuminance at t_s of the board's time: ambient (1 + depth sin(2 pi f t)). */
static double ldr_ambient_at(const ldr_t *p, double t_s)
{
	if (!ldr_flickers(p))
		return p->ambient_lux;
	return p->ambient_lux * (1.0 + p->flicker_depth * sin(2.0 * M_PI * p->flicker_hz * t_s));
}

/* exp(-dt / tau) of the lag brightening and darkening over dt_s. */
typedef struct {
	double rise, decay;
} ldr_decay_t;

static ldr_decay_t ldr_decay_over(const ldr_t *p, double dt_s)
{
	return (ldr_decay_t){exp(-dt_s * LDR_MS_PER_S / p->cfg.tau_rise_ms),
	                     exp(-dt_s * LDR_MS_PER_S / p->cfg.tau_decay_ms)};
}

/* The exact first-order step of LDR k's G towards a constant target, over the time of `over`. */
static void ldr_step(ldr_t *p, int k, double target, ldr_decay_t over)
{
	p->g[k] = target + (p->g[k] - target) * (target > p->g[k] ? over.rise : over.decay);
}

/* Flicker: sub-steps of at most 1 / (32 f) from t0_s on, each with the light at its midpoint. */
static void ldr_advance_flicker(ldr_t *p, double t0_s, double dt_s)
{
	double steps = ceil(dt_s * p->flicker_hz * LDR_FLICKER_STEPS_PER_PERIOD);
	double h_s = dt_s / steps;
	ldr_decay_t over = ldr_decay_over(p, h_s);
	for (double i = 0; i < steps; i++) {
		double ambient = ldr_ambient_at(p, t0_s + (i + 0.5) * h_s);
		for (int k = 0; k < p->cfg.sensors; k++)
			ldr_step(p, k, conductance_at(p, k, p->led_lux[k] + ambient), over);
	}
}

static void ldr_lux_at(const ldr_t *p, double x_mm, double y_mm, double heading_deg, double *lux);
static void ldr_resum(ldr_t *p);
static void ldr_build_table(ldr_t *p);

/* The robot drives: sub-steps ("Motion" above) from t0_s on, each with the light at its midpoint pose;
 * then the pose, the light and the targets of the present. */
static void ldr_advance_moving(ldr_t *p, double t0_s, double dt_s, double speed_mm_s)
{
	const ldr_config_t *c = &p->cfg;
	double ds_mm = c->height_mm / LDR_MOTION_STEPS_PER_HEIGHT;
	double tau_s = fmin(c->tau_rise_ms, c->tau_decay_ms) / LDR_MS_PER_S;
	double steps = fmax(ceil(dt_s * speed_mm_s / ds_mm), ceil(dt_s * LDR_MOTION_STEPS_PER_TAU / tau_s));
	if (ldr_flickers(p))
		steps = fmax(steps, ceil(dt_s * p->flicker_hz * LDR_FLICKER_STEPS_PER_PERIOD));
	double h_s = dt_s / steps, lux[LDR_MAX_SENSORS], x, y, heading;
	ldr_decay_t over = ldr_decay_over(p, h_s);
	for (double i = 0; i < steps; i++) {
		double mid = t0_s + (i + 0.5) * h_s;
		p->motion.pose_at(p->motion.ctx, mid, &x, &y, &heading);
		ldr_lux_at(p, x, y, heading, lux);
		double ambient = ldr_ambient_at(p, mid);
		for (int k = 0; k < c->sensors; k++)
			ldr_step(p, k, conductance_at(p, k, lux[k] + ambient), over);
	}
	p->motion.pose_at(p->motion.ctx, t0_s + dt_s, &p->x_mm, &p->y_mm, &p->heading_deg);
	p->table_stale = true;
}

/* Advance every G to the board's present: the exact first-order step, sub-steps under flicker, or
 * along the motion while the robot drives. */
static void ldr_advance(ldr_t *p)
{
	uint64_t now = p->avr->cycle;
	if (now <= p->g_cycle)
		return;
	double t0_s = (double)p->g_cycle / (double)p->avr->frequency;
	double dt_s = (double)(now - p->g_cycle) / (double)p->avr->frequency;
	double speed = p->motion.speed_bound ? p->motion.speed_bound(p->motion.ctx, t0_s, t0_s + dt_s,
	                                                             p->cfg.radius_mm)
	                                     : 0.0;
	if (speed > 0)
		ldr_advance_moving(p, t0_s, dt_s, speed);
	else if (ldr_flickers(p))
		ldr_advance_flicker(p, t0_s, dt_s);
	else {
		ldr_decay_t over = ldr_decay_over(p, dt_s);
		for (int k = 0; k < p->cfg.sensors; k++)
			ldr_step(p, k, p->g_target[k], over);
	}
	p->g_cycle = now;
	if (speed > 0)
		ldr_resum(p); /* the light and targets of the pose reached */
}

/* The illuminance changed (lit set, pose or ambient): re-sum the LEDs and the targets. While the robot
 * drives the table is stale and the light is summed directly for the present pose; once it stands
 * still the table is rebuilt for the pose it stopped at. */
static void ldr_resum(ldr_t *p)
{
	if (p->table_stale) {
		double now_s = (double)p->avr->cycle / (double)p->avr->frequency;
		if (p->motion.speed_bound && p->motion.speed_bound(p->motion.ctx, now_s, now_s, p->cfg.radius_mm) > 0) {
			ldr_lux_at(p, p->x_mm, p->y_mm, p->heading_deg, p->led_lux);
			for (int k = 0; k < p->cfg.sensors; k++)
				p->g_target[k] = conductance_at(p, k, p->led_lux[k] + p->ambient_lux);
			return;
		}
		ldr_build_table(p);
	}
	for (int k = 0; k < p->cfg.sensors; k++) {
		double sum = 0.0;
		for (int j = 0; j < p->lit_count; j++)
			sum += p->table[k][p->lit_led[j]];
		p->led_lux[k] = sum;
		p->g_target[k] = conductance_at(p, k, sum + p->ambient_lux);
	}
}

/* Where LDR k is for the robot at (x, y, heading). */
static void ldr_sensor_at(const ldr_t *p, double x_mm, double y_mm, double heading_deg, int k, double *sx,
                          double *sy)
{
	const ldr_config_t *c = &p->cfg;
	double a = deg_to_rad(heading_deg + c->angle0_deg + k * LDR_FULL_TURN_DEG / c->sensors);
	*sx = x_mm + c->radius_mm * cos(a);
	*sy = y_mm + c->radius_mm * sin(a);
}

/* The light of LED i alone at an LDR at (sx, sy): E = I0 (h/d)^(m+1) / d^2, d in metres. */
static double ldr_led_lux(const ldr_t *p, double sx, double sy, int i)
{
	const ldr_config_t *c = &p->cfg;
	double h_m = c->height_mm / LDR_MM_PER_M;
	double h2 = h_m * h_m;
	double half_power = (p->beam_m + 1.0) / 2.0; /* (h/d)^(m+1) = (h^2/d^2)^((m+1)/2) */
	double dx = (sx - (i % c->cols) * c->pitch_mm) / LDR_MM_PER_M;
	double dy = (sy - (i / c->cols) * c->pitch_mm) / LDR_MM_PER_M;
	double d2 = dx * dx + dy * dy + h2;
	return c->intensity_cd * pow(h2 / d2, half_power) / d2;
}

/* E[k][i] for the present pose. */
static void ldr_build_table(ldr_t *p)
{
	const ldr_config_t *c = &p->cfg;
	for (int k = 0; k < c->sensors; k++) {
		double sx, sy;
		ldr_sensor_at(p, p->x_mm, p->y_mm, p->heading_deg, k, &sx, &sy);
		for (int i = 0; i < c->rows * c->cols; i++)
			p->table[k][i] = ldr_led_lux(p, sx, sy, i);
	}
	p->table_stale = false;
}

/* The lit LEDs' light at each LDR for the robot at (x, y, heading), summed directly (no table). */
static void ldr_lux_at(const ldr_t *p, double x_mm, double y_mm, double heading_deg, double *lux)
{
	const ldr_config_t *c = &p->cfg;
	for (int k = 0; k < c->sensors; k++) {
		double sx, sy, sum = 0.0;
		ldr_sensor_at(p, x_mm, y_mm, heading_deg, k, &sx, &sy);
		for (int j = 0; j < p->lit_count; j++)
			sum += ldr_led_lux(p, sx, sy, p->lit_led[j]);
		lux[k] = sum;
	}
}

void ldr_set_lit(ldr_t *p, const uint8_t *bitmap)
{
	ldr_advance(p);
	memset(p->lit, 0, sizeof(p->lit));
	p->lit_count = 0;
	for (int i = 0; i < p->cfg.rows * p->cfg.cols; i++) {
		if (i % LDR_BITS_PER_BYTE == 0 && !bitmap[i / LDR_BITS_PER_BYTE]) {
			i += LDR_BITS_PER_BYTE - 1; /* nothing lit in this byte */
			continue;
		}
		if (led_is_lit(bitmap, i)) {
			p->lit[i / LDR_BITS_PER_BYTE] |= (uint8_t)(1u << (i % LDR_BITS_PER_BYTE));
			p->lit_led[p->lit_count++] = (uint16_t)i;
		}
	}
	ldr_resum(p);
}

void ldr_set_pose(ldr_t *p, double x_mm, double y_mm, double heading_deg)
{
	ldr_advance(p);
	p->x_mm = x_mm;
	p->y_mm = y_mm;
	p->heading_deg = heading_deg;
	ldr_build_table(p);
	ldr_resum(p);
}

void ldr_set_ambient(ldr_t *p, double lux)
{
	ldr_advance(p);
	p->ambient_lux = lux;
	ldr_resum(p);
}

void ldr_set_height(ldr_t *p, double height_mm)
{
	ldr_advance(p);
	p->cfg.height_mm = height_mm;
	ldr_build_table(p);
	ldr_resum(p);
}

void ldr_follow(ldr_t *p, const ldr_motion_t *motion)
{
	ldr_advance(p);
	p->motion = motion ? *motion : (ldr_motion_t){0};
}

void ldr_sync(ldr_t *p)
{
	ldr_advance(p);
}

void ldr_set_noise(ldr_t *p, double sigma_mv)
{
	p->noise_mv = sigma_mv;
}

/* Uniform in (0, 1]: 53 bits of the next splitmix64 output. */
static double ldr_uniform(ldr_t *p)
{
	p->rng = lle_part_mix(p->rng);
	return ((double)(p->rng >> 11) + 1.0) * 0x1.0p-53;
}

/* Standard normal (Box-Muller; the second value of each pair is not kept). */
static double ldr_gaussian(ldr_t *p)
{
	double u1 = ldr_uniform(p), u2 = ldr_uniform(p);
	return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

double ldr_illuminance(ldr_t *p, int k)
{
	if (p->motion.speed_bound)
		ldr_advance(p); /* the pose moves on: its light now */
	return p->led_lux[k] + ldr_ambient_at(p, (double)p->avr->cycle / (double)p->avr->frequency);
}

double ldr_resistance(ldr_t *p, int k)
{
	if (p->dead & (1u << k))
		return INFINITY;
	if (p->stuck & (1u << k))
		return p->stuck_ohm[k];
	ldr_advance(p);
	return 1.0 / p->g[k];
}

double ldr_voltage_mv(ldr_t *p, int k)
{
	double r = ldr_resistance(p, k), rf = p->cfg.r_fixed_ohm;
	bool to_gnd = p->cfg.divider == LDR_DIVIDER_TO_GND;
	if (isinf(r)) /* open: no current through R_fixed, the pin sits at R_fixed's rail */
		return to_gnd ? p->cfg.avcc_mv : 0.0;
	double low_side = to_gnd ? r : rf; /* between the ADC pin and GND */
	return p->cfg.avcc_mv * low_side / (r + rf);
}

/* --- the ADC ------------------------------------------------------------------------------------ */

static const char *const mux_kind_names[] = {
	[ADC_MUX_NONE] = "none", [ADC_MUX_NOISE] = "noise", [ADC_MUX_SINGLE] = "single-ended",
	[ADC_MUX_DIFF] = "differential", [ADC_MUX_TEMP] = "temperature sensor",
	[ADC_MUX_REF] = "internal reference", [ADC_MUX_VCC4] = "VCC/4",
};

static int sensor_on_channel(const ldr_t *p, unsigned channel)
{
	for (int k = 0; k < p->cfg.sensors; k++)
		if ((unsigned)p->cfg.channel[k] == channel)
			return k;
	return -1;
}

/* Hook on TRIGGER (the board's ADC_IRQ_OUT_TRIGGER): a conversion of the muxed input starts now. */
static void ldr_trigger_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	ldr_t *p = param;
	/* simavr sends the mux as the low 32 bits of a union with avr_adc_mux_t; read it back the same way. */
	union {
		avr_adc_mux_t mux;
		uint32_t v;
	} e;
	memset(&e, 0, sizeof(e));
	e.v = value;
	unsigned kind = e.mux.kind, src = e.mux.src;
	if (kind != ADC_MUX_SINGLE) {
		p->unmodelled++;
		if (!(p->logged_kinds & (1u << kind))) {
			p->logged_kinds |= 1u << kind;
			const char *what = kind < sizeof(mux_kind_names) / sizeof(mux_kind_names[0]) && mux_kind_names[kind]
			                           ? mux_kind_names[kind]
			                           : "unknown";
			ldr_say(p, "not modelled: ADC conversion of a %s input (mux kind %u, src %u); only single-ended "
			           "LDR channels are, simavr converts this one on its own (said once per kind)",
			        what, kind, src);
		}
		return;
	}
	int k = sensor_on_channel(p, src);
	if (k < 0) {
		p->unmodelled++;
		if (src < sizeof(p->logged_channels) * CHAR_BIT && !(p->logged_channels & (1u << src))) {
			p->logged_channels |= 1u << src;
			ldr_say(p, "ADC conversion of channel ADC%u, which has no LDR: simavr reads whatever was last "
			           "raised on it (said once per channel)", src);
		}
		return;
	}
	p->samples++;
	double mv = ldr_voltage_mv(p, k);
	if (p->noise_mv > 0) {
		mv += p->noise_mv * ldr_gaussian(p);
		mv = fmin(fmax(mv, 0.0), p->cfg.avcc_mv); /* the divider cannot leave its rails */
	}
	avr_raise_irq(p->irq + LDR_IRQ_OUT0 + k, (uint32_t)lround(mv > 0 ? mv : 0));
}

/* --- lifetime ----------------------------------------------------------------------------------- */

int ldr_init(avr_t *avr, ldr_t *p, const char *name, const ldr_config_t *cfg, const lle_part_env_t *env,
             char *err, size_t err_len)
{
	memset(p, 0, sizeof(*p));
	p->avr = avr;
	snprintf(p->name, sizeof(p->name), "%s", name ? name : "ldr");
	p->log = env ? env->log : NULL;
	p->log_ctx = env ? env->log_ctx : NULL;
	p->cfg = *cfg;
	p->adc_trigger = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER);
	if (!p->adc_trigger) {
		snprintf(err, err_len, "the board's MCU has no ADC for the LDRs");
		return -1;
	}
	/* I falls to half at the half angle: cos^m(half angle) = 1/2. */
	p->beam_m = -log(2.0) / log(cos(deg_to_rad(cfg->half_angle_deg)));
	p->ambient_lux = cfg->ambient_lux;
	p->rng = env ? env->seed : 0;
	for (int k = 0; k < cfg->sensors; k++)
		p->cell[k] = (ldr_cell_t){.r10_ohm = cfg->r10_ohm, .gamma = cfg->gamma, .r_dark_ohm = cfg->r_dark_ohm};
	ldr_build_table(p);
	ldr_resum(p);
	for (int k = 0; k < cfg->sensors; k++)
		p->g[k] = p->g_target[k]; /* settled at the start illuminance */
	p->g_cycle = avr->cycle;

	/* simavr copies the names (strdup); its prototype just lacks the inner const. */
	p->irq = avr_alloc_irq(&avr->irq_pool, 0, LDR_IRQ_COUNT, (const char **)ldr_irq_names);
	avr_irq_register_notify(p->irq + LDR_IRQ_TRIGGER, ldr_trigger_hook, p);
	avr_connect_irq(p->adc_trigger, p->irq + LDR_IRQ_TRIGGER);
	for (int k = 0; k < cfg->sensors; k++)
		avr_connect_irq(p->irq + LDR_IRQ_OUT0 + k,
		                avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + cfg->channel[k]));
	return 0;
}

void ldr_release(ldr_t *p)
{
	if (p->link_free)
		p->link_free(p->link);
	p->link = NULL;
	p->link_free = NULL;
	if (p->irq) {
		avr_unconnect_irq(p->adc_trigger, p->irq + LDR_IRQ_TRIGGER);
		avr_free_irq(p->irq, LDR_IRQ_COUNT);
	}
	p->irq = NULL;
}

/* --- config ------------------------------------------------------------------------------------- */

typedef enum { KEY_INT, KEY_REAL, KEY_DIVIDER, KEY_CHANNELS } key_type_t;

static const struct ldr_key {
	const char *key;
	key_type_t type;
	size_t offset;
} KEYS[] = {
	{"rows", KEY_INT, offsetof(ldr_config_t, rows)},
	{"cols", KEY_INT, offsetof(ldr_config_t, cols)},
	{"pitch_mm", KEY_REAL, offsetof(ldr_config_t, pitch_mm)},
	{"sensors", KEY_INT, offsetof(ldr_config_t, sensors)},
	{"radius_mm", KEY_REAL, offsetof(ldr_config_t, radius_mm)},
	{"angle0_deg", KEY_REAL, offsetof(ldr_config_t, angle0_deg)},
	{"height_mm", KEY_REAL, offsetof(ldr_config_t, height_mm)},
	{"intensity_cd", KEY_REAL, offsetof(ldr_config_t, intensity_cd)},
	{"half_angle_deg", KEY_REAL, offsetof(ldr_config_t, half_angle_deg)},
	{"ambient_lux", KEY_REAL, offsetof(ldr_config_t, ambient_lux)},
	{"r10_ohm", KEY_REAL, offsetof(ldr_config_t, r10_ohm)},
	{"gamma", KEY_REAL, offsetof(ldr_config_t, gamma)},
	{"r_dark_ohm", KEY_REAL, offsetof(ldr_config_t, r_dark_ohm)},
	{"tau_rise_ms", KEY_REAL, offsetof(ldr_config_t, tau_rise_ms)},
	{"tau_decay_ms", KEY_REAL, offsetof(ldr_config_t, tau_decay_ms)},
	{"r_fixed_ohm", KEY_REAL, offsetof(ldr_config_t, r_fixed_ohm)},
	{"divider", KEY_DIVIDER, offsetof(ldr_config_t, divider)},
	{"avcc_mv", KEY_REAL, offsetof(ldr_config_t, avcc_mv)},
	{"channels", KEY_CHANNELS, offsetof(ldr_config_t, channel)},
};
#define LDR_KEY_COUNT (sizeof(KEYS) / sizeof(KEYS[0]))

/* Range rules: lower bound (open or closed), upper bound (open or closed; HUGE_VAL for none). */
static const struct ldr_range {
	const char *key;
	double low;
	bool low_open;
	double high;
	bool high_open;
} RANGES[] = {
	{"pitch_mm", 0, true, HUGE_VAL, true},
	{"radius_mm", 0, false, HUGE_VAL, true},
	{"height_mm", 0, true, HUGE_VAL, true},
	{"intensity_cd", 0, false, HUGE_VAL, true},
	/* the cos^m beam needs 0 < half angle < 90 deg for a finite m > 0 */
	{"half_angle_deg", 0, true, LDR_RIGHT_ANGLE_DEG, true},
	{"ambient_lux", 0, false, HUGE_VAL, true},
	{"r10_ohm", 0, true, HUGE_VAL, true},
	{"gamma", 0, true, HUGE_VAL, true},
	{"r_dark_ohm", 0, true, HUGE_VAL, true},
	{"tau_rise_ms", 0, true, HUGE_VAL, true},
	{"tau_decay_ms", 0, true, HUGE_VAL, true},
	{"r_fixed_ohm", 0, true, HUGE_VAL, true},
	{"avcc_mv", 0, true, HUGE_VAL, true},
};

static bool parse_int(const char *text, size_t len, int *out)
{
	long v;
	if (!props_long(text, len, &v) || v < INT32_MIN || v > INT32_MAX)
		return false;
	*out = (int)v;
	return true;
}

/* "c0,c1,..." into cfg->channel; returns the count or -1. */
static int parse_channels(const char *text, size_t len, int *channel)
{
	int count = 0;
	const char *p = text, *end = text + len;
	while (p < end) {
		const char *comma = memchr(p, ',', (size_t)(end - p));
		const char *stop = comma ? comma : end;
		if (count == LDR_MAX_SENSORS || !parse_int(p, (size_t)(stop - p), &channel[count]))
			return -1;
		count++;
		p = comma ? comma + 1 : end;
		if (comma && p == end)
			return -1; /* a trailing comma */
	}
	return count;
}

static int check_config(const ldr_config_t *c, int channels, char *err, size_t err_len)
{
	if (c->rows < 1 || c->cols < 1 || c->rows * c->cols > LDR_MAX_LEDS) {
		snprintf(err, err_len, "rows, cols: rows*cols must be 1..%d, got %d x %d", LDR_MAX_LEDS, c->rows, c->cols);
		return -1;
	}
	if (c->sensors < 1 || c->sensors > LDR_MAX_SENSORS) {
		snprintf(err, err_len, "sensors: must be 1..%d (one per ADC channel), got %d", LDR_MAX_SENSORS, c->sensors);
		return -1;
	}
	for (size_t i = 0; i < sizeof(RANGES) / sizeof(RANGES[0]); i++) {
		const struct ldr_range *r = &RANGES[i];
		const struct ldr_key *key = NULL;
		for (size_t j = 0; j < LDR_KEY_COUNT && !key; j++)
			if (strcmp(KEYS[j].key, r->key) == 0)
				key = &KEYS[j];
		double v = *(const double *)((const char *)c + key->offset);
		bool low_ok = r->low_open ? v > r->low : v >= r->low;
		bool high_ok = r->high_open ? v < r->high : v <= r->high;
		if (!low_ok || !high_ok) {
			if (isinf(r->high))
				snprintf(err, err_len, "%s: must be %s %g, got %g", r->key, r->low_open ? ">" : ">=", r->low, v);
			else
				snprintf(err, err_len, "%s: must be strictly between %g and %g, got %g", r->key, r->low,
				         r->high, v);
			return -1;
		}
	}
	if (channels != c->sensors) {
		snprintf(err, err_len, "channels: lists %d ADC channels for %d sensors", channels, c->sensors);
		return -1;
	}
	for (int k = 0; k < channels; k++) {
		if (c->channel[k] < 0 || c->channel[k] >= LDR_ADC_CHANNELS) {
			snprintf(err, err_len, "channels: entry %d is ADC%d; the ADC has single-ended channels 0..%d", k,
			         c->channel[k], LDR_ADC_CHANNELS - 1);
			return -1;
		}
		for (int j = 0; j < k; j++)
			if (c->channel[j] == c->channel[k]) {
				snprintf(err, err_len, "channels: ADC%d is given to LDR %d and LDR %d", c->channel[k], j, k);
				return -1;
			}
	}
	return 0;
}

int ldr_parse_config(const char *config, ldr_config_t *cfg, char *err, size_t err_len)
{
	memset(cfg, 0, sizeof(*cfg));
	bool seen[LDR_KEY_COUNT] = {false};
	int channels = 0;
	for (const char *word = config ? config : ""; *word;) {
		if (isspace((unsigned char)*word)) {
			word++;
			continue;
		}
		size_t len = 0;
		while (word[len] && !isspace((unsigned char)word[len]))
			len++;
		const char *eq = memchr(word, '=', len);
		size_t key_len = eq ? (size_t)(eq - word) : len;
		const struct ldr_key *key = NULL;
		size_t index = 0;
		for (; index < LDR_KEY_COUNT; index++)
			if (strlen(KEYS[index].key) == key_len && strncmp(KEYS[index].key, word, key_len) == 0) {
				key = &KEYS[index];
				break;
			}
		if (!key) {
			snprintf(err, err_len, "unknown config key '%.*s'", (int)key_len, word);
			return -1;
		}
		if (!eq) {
			snprintf(err, err_len, "%s: needs a value (%s=...)", key->key, key->key);
			return -1;
		}
		if (seen[index]) {
			snprintf(err, err_len, "%s: given twice", key->key);
			return -1;
		}
		seen[index] = true;
		const char *value = eq + 1;
		size_t value_len = len - key_len - 1;
		void *field = (char *)cfg + key->offset;
		bool ok = false;
		switch (key->type) {
		case KEY_INT:
			ok = parse_int(value, value_len, field);
			break;
		case KEY_REAL:
			ok = props_double(value, value_len, field);
			break;
		case KEY_DIVIDER:
			if (value_len == strlen("ldr-to-gnd") && strncmp(value, "ldr-to-gnd", value_len) == 0) {
				cfg->divider = LDR_DIVIDER_TO_GND;
				ok = true;
			} else if (value_len == strlen("ldr-to-avcc") && strncmp(value, "ldr-to-avcc", value_len) == 0) {
				cfg->divider = LDR_DIVIDER_TO_AVCC;
				ok = true;
			}
			break;
		case KEY_CHANNELS:
			channels = parse_channels(value, value_len, cfg->channel);
			ok = channels >= 0;
			break;
		}
		if (!ok) {
			static const char *const expected[] = {
				[KEY_INT] = "an integer", [KEY_REAL] = "a finite number",
				[KEY_DIVIDER] = "ldr-to-gnd or ldr-to-avcc",
				[KEY_CHANNELS] = "a comma-separated list of ADC channel numbers",
			};
			snprintf(err, err_len, "%s: '%.*s' is not %s", key->key, (int)value_len, value, expected[key->type]);
			return -1;
		}
		word += len;
	}
	for (size_t i = 0; i < LDR_KEY_COUNT; i++)
		if (!seen[i]) {
			snprintf(err, err_len, "%s: missing required key", KEYS[i].key);
			return -1;
		}
	return check_config(cfg, channels, err, err_len);
}

/* --- runtime properties (faults, flicker) --------------------------------------------------------- */

/* dead=<k,...>|none or stuck=<k>:<ohm>[,...]|none: replace that fault list. */
static int ldr_set_faults(ldr_t *p, bool dead, const char *value, char *err, size_t err_len)
{
	const props_list_spec_t spec = {.key = dead ? "dead" : "stuck", .index_name = "LDR",
	                                .index_count = p->cfg.sensors, .value_name = dead ? NULL : "ohm",
	                                .value_min = 0, .value_max = HUGE_VAL};
	props_item_t items[LDR_MAX_SENSORS];
	int count = props_list(&spec, value, items, err, err_len);
	if (count < 0)
		return -1;
	uint8_t mask = 0;
	for (int i = 0; i < count; i++) {
		mask |= (uint8_t)(1u << items[i].index);
		if (!dead)
			p->stuck_ohm[items[i].index] = items[i].value;
	}
	*(dead ? &p->dead : &p->stuck) = mask;
	return 0;
}

/* The cells' own constants (part tolerance), each list replacing the last: the LDRs it names get its
 * value, the others the config's (the board file's nominal part); every cell then settles at once at
 * the present light (another cell is another conductance, not a lag). */
static const struct ldr_cell_key {
	const char *key;
	size_t offset, nominal; /* in ldr_cell_t, and the nominal value's in ldr_config_t */
	double low, high;
} CELL_KEYS[] = {
	{"r10_ohm", offsetof(ldr_cell_t, r10_ohm), offsetof(ldr_config_t, r10_ohm), LDR_CELL_R10_MIN_OHM,
	 LDR_CELL_R10_MAX_OHM},
	{"gamma", offsetof(ldr_cell_t, gamma), offsetof(ldr_config_t, gamma), LDR_CELL_GAMMA_MIN, LDR_CELL_GAMMA_MAX},
	{"r_dark_ohm", offsetof(ldr_cell_t, r_dark_ohm), offsetof(ldr_config_t, r_dark_ohm), LDR_CELL_R_DARK_MIN_OHM,
	 LDR_CELL_R_DARK_MAX_OHM},
};

static int ldr_set_cells(ldr_t *p, const struct ldr_cell_key *ck, const char *value, char *err, size_t err_len)
{
	const props_list_spec_t spec = {.key = ck->key, .index_name = "LDR", .index_count = p->cfg.sensors,
	                                .value_name = ck->key, .value_min = ck->low, .value_max = ck->high};
	props_item_t items[LDR_MAX_SENSORS];
	int count = props_list(&spec, value, items, err, err_len);
	if (count < 0)
		return -1;
	for (int k = 0; k < p->cfg.sensors; k++)
		*(double *)((char *)&p->cell[k] + ck->offset) = *(const double *)((const char *)&p->cfg + ck->nominal);
	for (int i = 0; i < count; i++)
		*(double *)((char *)&p->cell[items[i].index] + ck->offset) = items[i].value;
	ldr_resum(p);
	for (int k = 0; k < p->cfg.sensors; k++)
		p->g[k] = p->g_target[k];
	return 0;
}

/* set hook: dead=, stuck=, flicker_hz=, flicker_depth=, r10_ohm=, gamma=, r_dark_ohm=; G is first
 * brought to the present. */
static int ldr_kind_set(void *part, const char *key, const char *value, char *err, size_t err_len)
{
	ldr_t *p = part;
	ldr_advance(p); /* what happened so far happened under the old properties */
	if (strcmp(key, "dead") == 0 || strcmp(key, "stuck") == 0)
		return ldr_set_faults(p, strcmp(key, "dead") == 0, value, err, err_len);
	if (strcmp(key, "flicker_hz") == 0)
		return props_real(key, value, 0.0, LDR_FLICKER_MAX_HZ, &p->flicker_hz, err, err_len);
	if (strcmp(key, "flicker_depth") == 0)
		return props_real(key, value, 0.0, 1.0, &p->flicker_depth, err, err_len);
	for (size_t i = 0; i < sizeof(CELL_KEYS) / sizeof(CELL_KEYS[0]); i++)
		if (strcmp(key, CELL_KEYS[i].key) == 0)
			return ldr_set_cells(p, &CELL_KEYS[i], value, err, err_len);
	return props_unknown(key, "ldr", "dead, stuck, flicker_hz, flicker_depth, r10_ohm, gamma, r_dark_ohm", err,
	                     err_len);
}

/* --- the part kind ------------------------------------------------------------------------------ */

static int ldr_kind_init(avr_t *avr, void *part, const char *name, const char *config, const lle_part_env_t *env,
                         char *err, size_t err_len)
{
	ldr_config_t cfg;
	if (ldr_parse_config(config, &cfg, err, err_len) != 0)
		return -1;
	return ldr_init(avr, part, name, &cfg, env, err, err_len);
}

static avr_irq_t *ldr_kind_irqs(void *part)
{
	return ((ldr_t *)part)->irq;
}

static void ldr_kind_release(void *part)
{
	ldr_release(part);
}

const lle_part_kind_t ldr_kind = {
	.kind = "ldr",
	.size = sizeof(ldr_t),
	.irq_count = LDR_IRQ_COUNT,
	.irq_names = ldr_irq_names,
	.init = ldr_kind_init,
	.irqs = ldr_kind_irqs,
	.release = ldr_kind_release,
	.set = ldr_kind_set,
};
