/*
 * servo.h — a continuous-rotation hobby servo (FEETECH FS90R class), one per wheel.
 *
 * Input: the signal pin (PWM). The part times each pulse from its rising to its falling edge in the
 * board's cycles (any timer or bit-banging in the firmware makes the same edges) and turns its width
 * into a target shaft speed by the speed curve; the shaft speed follows the target with a first-order
 * lag. Positive speeds are counter-clockwise seen from the shaft end (the FS90R turns CCW for pulses
 * above its rest point). The figures and choices are at the top of servo.c and in docs/parts.md "servo".
 *
 * Output: PULSE_US, the width of each pulse in whole µs, raised at its falling edge (for traces).
 * Readings: servo_speed (the shaft speed now) and the lag's closed form (servo_lag) for the drive model.
 */
#ifndef LEDLOC_SERVO_H
#define LEDLOC_SERVO_H

#include <stdbool.h>
#include <stdint.h>

#include "part.h"
#include "sim_cycle_timers.h"

#define SERVO_NAME_LEN 32

enum {
	SERVO_IRQ_PWM = 0, /* input: the signal pin */
	SERVO_IRQ_PULSE_US, /* output: the width of the pulse just ended, µs */
	SERVO_IRQ_COUNT
};

static const char *const servo_irq_names[SERVO_IRQ_COUNT] = {
	[SERVO_IRQ_PWM] = "PWM",
	[SERVO_IRQ_PULSE_US] = "PULSE_US",
};

/* Config words, all required (board file [robot.drive]). */
typedef struct servo_config {
	double neutral_us, dead_band_us, full_speed_offset_us;
	double pulse_min_us, pulse_max_us;
	double frame_min_us, frame_max_us;
	double no_load_rpm; /* at the servo's supply */
	double tau_ms;
} servo_config_t;

struct servo_t;
/* Told just before the target changes at `cycle` (the lag's closed form still the old one). */
typedef void (*servo_change_fn)(void *ctx, struct servo_t *servo, uint64_t cycle);

typedef struct servo_t {
	avr_irq_t *irq;
	avr_t *avr;
	char name[SERVO_NAME_LEN];
	lle_part_log_fn log;
	void *log_ctx;
	servo_config_t cfg;

	bool level;               /* the signal's level now */
	bool have_rise;
	uint64_t rise_cycle;      /* the last rising edge */
	double last_pulse_us;     /* the width of the last whole pulse (0: none yet) */

	/* The lag's closed form: w(t) = target + (w0 - target) exp(-(t - t0) / tau), rad/s, t in s. */
	double target_rad_s;
	double w0_rad_s;
	double t0_s;
	bool powered;             /* a pulse began within frame_max of the last one */

	uint32_t pulses;          /* whole pulses measured */
	uint32_t out_of_range;    /* ... outside [pulse_min, pulse_max] (logged the first time) */
	uint32_t short_frames;    /* frames shorter than frame_min (logged the first time) */
	uint32_t held_high;       /* signal high for longer than frame_max (logged the first time) */

	servo_change_fn observer;
	void *observer_ctx;
} servo_t;

int servo_init(avr_t *avr, servo_t *p, const char *name, const servo_config_t *cfg, const lle_part_env_t *env);
void servo_release(servo_t *p);
/* The shaft speed at t_s of the board's time (t_s at or after the last change), rad/s, CCW positive. */
double servo_speed(const servo_t *p, double t_s);
/* The target speed the shaft is heading for (rad/s) for a pulse of width_us (the speed curve). */
double servo_curve(const servo_config_t *cfg, double width_us);
/* One observer (the drive model); NULL to remove. */
void servo_observe(servo_t *p, servo_change_fn fn, void *ctx);

extern const lle_part_kind_t servo_kind;

#endif
