/*
 * servo.c — a continuous-rotation hobby servo (FEETECH FS90R V2.0 class), in simavr's parts style.
 *
 * Facts used (board file [robot.drive], docs/parts.md "servo"):
 *   - RC servo signal: one positive pulse per frame; its width commands the servo. Rest point
 *     (neutral) 1.5 ms, adjustable on the servo; wider pulses turn the shaft counter-clockwise (seen
 *     from the shaft end), narrower ones clockwise, faster the further the width is from the rest
 *     point (Pololu, FS90R product page); full speed at 1.0 / 2.0 ms (Addicore, FS90R page); no
 *     rotation within the dead band, +-45 us around the rest point on V2.0 (Pololu).
 *   - No-load speed 100 rpm at 4.8 V, 130 rpm at 6 V (Pololu / GIE spec table); the board file gives
 *     the speed at the servo's supply.
 * Choices where the sheets are silent (each a config word, so a bench measurement replaces it):
 *   - Speed curve: 0 inside the dead band, then linear in |width - neutral| up to full speed at
 *     full_speed_offset, saturated beyond: w = sign * w_max * min(1, (|d| - db) / (full - db)).
 *   - Response: the shaft speed follows the curve's target with a first-order lag of time constant
 *     tau (the motor and gear train's mechanical time constant, with the same tau speeding up and
 *     slowing down). Between changes of the target the closed form
 *         w(t) = target + (w(t0) - target) exp(-(t - t0) / tau)
 *     is exact; the target changes at the falling edge of a pulse whose width gives another target,
 *     and when the motor loses its drive (below).
 *   - The frame: analog servos take frames of >= ~15 ms (shorter ones are logged: the amplifier of an
 *     analog servo overheats); no pulse begun within frame_max of the last one means no more commands,
 *     and an analog servo's amplifier drives the motor only after pulses: the target becomes 0 (the
 *     motor coasts down with the same lag). A signal held high for longer than frame_max is no pulse
 *     either (logged).
 *   - A pulse outside [pulse_min, pulse_max] is outside the servo's range: logged, and the speed curve
 *     (saturated) still applies.
 * Not modelled: the supply's sag under load, the servo's load-dependent speed (the wheels' load is
 * small; a measured no_load_rpm can be replaced by a loaded one), the amplifier's pulse-to-pulse
 * stretching, backlash. Zero delay from the falling edge to the new target.
 */
#include "servo.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "props.h"

#define SERVO_US_PER_S 1e6
#define SERVO_MS_PER_S 1e3
#define SERVO_SECONDS_PER_MINUTE 60.0
#define SERVO_LOG_LEN 200

static void servo_say(servo_t *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void servo_say(servo_t *p, const char *fmt, ...)
{
	char text[SERVO_LOG_LEN];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(text, sizeof(text), fmt, ap);
	va_end(ap);
	if (p->log)
		p->log(p->log_ctx, p->name, text);
	else
		fprintf(stderr, "%s: %s\n", p->name, text);
}

static double servo_now_s(const servo_t *p)
{
	return (double)p->avr->cycle / (double)p->avr->frequency;
}

double servo_curve(const servo_config_t *cfg, double width_us)
{
	double d = width_us - cfg->neutral_us;
	double beyond = fabs(d) - cfg->dead_band_us;
	if (beyond <= 0)
		return 0.0;
	double fraction = fmin(1.0, beyond / (cfg->full_speed_offset_us - cfg->dead_band_us));
	double w_max = cfg->no_load_rpm * 2.0 * M_PI / SERVO_SECONDS_PER_MINUTE;
	return copysign(fraction * w_max, d);
}

double servo_speed(const servo_t *p, double t_s)
{
	double dt = t_s - p->t0_s;
	return p->target_rad_s + (p->w0_rad_s - p->target_rad_s) * exp(-dt * SERVO_MS_PER_S / p->cfg.tau_ms);
}

/* The target becomes `target` now: the observer integrates up to here first, then the lag restarts. */
static void servo_retarget(servo_t *p, double target)
{
	if (target == p->target_rad_s)
		return;
	if (p->observer)
		p->observer(p->observer_ctx, p, p->avr->cycle);
	double now = servo_now_s(p);
	p->w0_rad_s = servo_speed(p, now);
	p->t0_s = now;
	p->target_rad_s = target;
}

/* Cycle timer: frame_max after the last rising edge without a new one (or with the signal still high). */
static avr_cycle_count_t servo_silence_timer(avr_t *avr, avr_cycle_count_t when, void *param)
{
	(void)avr;
	(void)when;
	servo_t *p = param;
	if (p->level && p->held_high++ == 0)
		servo_say(p, "signal held high for more than frame_max (%.0f us): not a pulse, the motor is off "
		             "(said once)", p->cfg.frame_max_us);
	p->powered = false;
	p->have_rise = false;
	servo_retarget(p, 0.0);
	return 0;
}

/* A whole pulse of width_us ended now. */
static void servo_pulse(servo_t *p, double width_us)
{
	p->pulses++;
	p->last_pulse_us = width_us;
	if ((width_us < p->cfg.pulse_min_us || width_us > p->cfg.pulse_max_us) && p->out_of_range++ == 0)
		servo_say(p, "pulse of %.1f us is outside the servo's range %.0f..%.0f us (the curve saturates; said "
		             "once, counted)", width_us, p->cfg.pulse_min_us, p->cfg.pulse_max_us);
	avr_raise_irq(p->irq + SERVO_IRQ_PULSE_US, (uint32_t)lround(width_us));
	servo_retarget(p, servo_curve(&p->cfg, width_us));
}

/* Hook on PWM: the signal pin changed. */
static void servo_pwm_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	servo_t *p = param;
	bool level = value & 1;
	if (level == p->level)
		return;
	p->level = level;
	uint64_t now = p->avr->cycle;
	double f = (double)p->avr->frequency;
	if (level) {
		if (p->have_rise) {
			double frame_us = (double)(now - p->rise_cycle) * SERVO_US_PER_S / f;
			if (frame_us < p->cfg.frame_min_us && p->short_frames++ == 0)
				servo_say(p, "frame of %.1f us is shorter than an analog servo takes (%.0f us; said once, "
				             "counted)", frame_us, p->cfg.frame_min_us);
		}
		p->have_rise = true;
		p->powered = true;
		p->rise_cycle = now;
		avr_cycle_timer_cancel(p->avr, servo_silence_timer, p);
		avr_cycle_timer_register(p->avr, (avr_cycle_count_t)ceil(p->cfg.frame_max_us * f / SERVO_US_PER_S),
		                         servo_silence_timer, p);
	} else if (p->have_rise) {
		servo_pulse(p, (double)(now - p->rise_cycle) * SERVO_US_PER_S / f);
	}
}

void servo_observe(servo_t *p, servo_change_fn fn, void *ctx)
{
	p->observer = fn;
	p->observer_ctx = ctx;
}

int servo_init(avr_t *avr, servo_t *p, const char *name, const servo_config_t *cfg, const lle_part_env_t *env)
{
	memset(p, 0, sizeof(*p));
	p->avr = avr;
	snprintf(p->name, sizeof(p->name), "%s", name ? name : "servo");
	p->log = env ? env->log : NULL;
	p->log_ctx = env ? env->log_ctx : NULL;
	p->cfg = *cfg;
	p->t0_s = servo_now_s(p); /* at rest, unpowered */
	p->irq = avr_alloc_irq(&avr->irq_pool, 0, SERVO_IRQ_COUNT, (const char **)servo_irq_names);
	avr_irq_register_notify(p->irq + SERVO_IRQ_PWM, servo_pwm_hook, p);
	return 0;
}

void servo_release(servo_t *p)
{
	if (p->irq) {
		avr_cycle_timer_cancel(p->avr, servo_silence_timer, p);
		avr_free_irq(p->irq, SERVO_IRQ_COUNT);
	}
	p->irq = NULL;
}

/* --- the part kind ------------------------------------------------------------------------------ */

static const props_real_key_t SERVO_KEYS[] = {
	{"neutral_us", 0, true},   {"dead_band_us", 0, false}, {"full_speed_offset_us", 0, true},
	{"pulse_min_us", 0, true}, {"pulse_max_us", 0, true},  {"frame_min_us", 0, true},
	{"frame_max_us", 0, true}, {"no_load_rpm", 0, true},   {"tau_ms", 0, true},
};
#define SERVO_KEY_COUNT (sizeof(SERVO_KEYS) / sizeof(SERVO_KEYS[0]))

static int servo_kind_init(avr_t *avr, void *part, const char *name, const char *config, const lle_part_env_t *env,
                           char *err, size_t err_len)
{
	double v[SERVO_KEY_COUNT];
	if (props_config_reals(config, SERVO_KEYS, SERVO_KEY_COUNT, v, err, err_len) != 0)
		return -1;
	servo_config_t cfg = {.neutral_us = v[0], .dead_band_us = v[1], .full_speed_offset_us = v[2],
	                      .pulse_min_us = v[3], .pulse_max_us = v[4], .frame_min_us = v[5],
	                      .frame_max_us = v[6], .no_load_rpm = v[7], .tau_ms = v[8]};
	if (cfg.dead_band_us >= cfg.full_speed_offset_us) {
		snprintf(err, err_len, "dead_band_us: %g must be below full_speed_offset_us %g", cfg.dead_band_us,
		         cfg.full_speed_offset_us);
		return -1;
	}
	if (cfg.pulse_min_us >= cfg.pulse_max_us || cfg.frame_min_us >= cfg.frame_max_us) {
		snprintf(err, err_len, "pulse_min_us/frame_min_us: each must be below its _max_us");
		return -1;
	}
	return servo_init(avr, part, name, &cfg, env);
}

static avr_irq_t *servo_kind_irqs(void *part)
{
	return ((servo_t *)part)->irq;
}

static void servo_kind_release(void *part)
{
	servo_release(part);
}

const lle_part_kind_t servo_kind = {
	.kind = "servo",
	.size = sizeof(servo_t),
	.irq_count = SERVO_IRQ_COUNT,
	.irq_names = servo_irq_names,
	.init = servo_kind_init,
	.irqs = servo_kind_irqs,
	.release = servo_kind_release,
};
