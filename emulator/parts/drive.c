/*
 * drive.c — the robot's differential drive: its pose integrated from the two servo wheels' speeds in
 * the board's simulated time.
 *
 * Kinematics (unicycle): with the wheels' ground speeds v_l, v_r (forward positive) and the wheel base
 * b, the body moves at v = (v_l + v_r) / 2 along its heading and turns at w = (v_r - v_l) / b. For
 * speeds constant over [t, t + h] the motion is exact: a straight line of length v h when w = 0, else
 * the arc of radius v / w: heading += w h, and the centre moves by the chord 2 (v / w) sin(w h / 2) in
 * the direction heading + w h / 2 (the same chord formula, its limit, as w -> 0).
 *
 * The servos' shaft speeds are not constant: each follows its target with a first-order lag
 * (servo.c), w_i(t) = a_i + c_i exp(-(t - t0_i) / tau_i), and there is no closed form for the position
 * along such a path (the heading is a sum of a linear and an exponential term inside a cosine). So:
 *   - while a wheel's lag is still running, the motion is integrated over sub-steps h = tau / 16 on a
 *     grid from the last target change, each an exact arc with the wheels' exact mean speeds over the
 *     sub-step (so the heading at every grid point is exact; only the position is approximated). To
 *     leading order in h the position error over a whole transient is at most
 *         h^2 / 12 * (w_max * dV + v_max * dW)
 *     with dV, dW the total change of v and w over the transient and v_max, w_max their largest
 *     magnitudes (the sub-step's error is h^3/12 (|w| |v'| + |v| |w'|), summed over the transient's
 *     sub-steps): on rev-a (tau 30 ms, 40 mm wheels, 76 mm base, 105 rpm) a full-speed start, stop or
 *     reversal moves the pose by < 1 um from the exact path (tests/parts/test_drive.py checks it against
 *     a fine-step reference);
 *   - a lag is over once its remaining displacement |c_i| r tau exp(-(t - t0_i) / tau) is below 1 pm
 *     (22 tau after a full-speed step); from then on the wheel's speed is its target and the arcs are
 *     exact, of any length.
 * Sub-step points are fixed by the motion (the grid, the slip periods), not by who asks when, so the
 * pose does not depend on how often it is read.
 *
 * Wheel: ground speed = rim speed x (1 - slip); rim speed = shaft speed x the wheel's effective radius:
 * r (1 - m/2) on the left, r (1 + m/2) on the right with the mismatch m (a tyre worn or inflated on one
 * side). The slip is the mean `slip`, or, with slip_sigma > 0, redrawn for each wheel every
 * slip_period_ms from the bench seed (a Gaussian around the mean, clipped to 0..0.9), piecewise constant:
 * its changes are sub-step points too. Not modelled: lateral skid, the caster's drag, the robot's
 * inertia beyond the servos' lag, the floor's edge.
 */
#include "drive.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "props.h"

#define DRIVE_MM_PER_M 1000.0
#define DRIVE_MS_PER_S 1000.0
#define DRIVE_HALF_TURN_DEG 180.0
#define DRIVE_LAG_STEPS_PER_TAU 16.0
#define DRIVE_LAG_OVER_M 1e-12       /* the lag's remaining displacement below which it is over */
#define DRIVE_SMALL_TURN_RAD 1e-6    /* below: the chord's series, 2 sin(x/2)/x = 1 - x^2/24 */
#define DRIVE_SLIP_MAX 0.9
#define DRIVE_SLIP_SIGMA_MAX 0.5
#define DRIVE_MISMATCH_MAX 0.2

typedef struct drive_state {
	double t, x, y, th;
} drive_state_t;

static double drive_now_s(const drive_t *d)
{
	return (double)d->avr->cycle / (double)d->avr->frequency;
}

/* The effective radius of wheel i (m), forward positive: the right shaft turns clockwise to go forward. */
static double drive_radius(const drive_t *d, int i)
{
	double r = d->wheel_radius_m * (i == 0 ? 1.0 - d->mismatch / 2.0 : 1.0 + d->mismatch / 2.0);
	return i == 0 ? r : -r;
}

/* Standard normal from the bench seed, wheel i, slip period k (Box-Muller on two splitmix64 draws). */
static double drive_gaussian(const drive_t *d, int i, double k)
{
	uint64_t a = lle_part_mix(d->seed ^ lle_part_mix((uint64_t)k * DRIVE_WHEELS + (uint64_t)i));
	uint64_t b = lle_part_mix(a);
	double u1 = ((double)(a >> 11) + 1.0) * 0x1.0p-53, u2 = ((double)(b >> 11) + 1.0) * 0x1.0p-53;
	return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

/* Wheel i's slip during the slip period holding t_s. */
static double drive_slip(const drive_t *d, int i, double t_s)
{
	if (d->slip_sigma <= 0)
		return d->slip;
	double s = d->slip + d->slip_sigma * drive_gaussian(d, i, floor(t_s / d->slip_period_s));
	return fmin(fmax(s, 0.0), DRIVE_SLIP_MAX);
}

static double drive_tau_s(const servo_t *w)
{
	return w->cfg.tau_ms / DRIVE_MS_PER_S;
}

/* The lag of wheel i still moves the robot at t_s (see the top of the file). */
static bool drive_lag_running(const drive_t *d, int i, double t_s)
{
	const servo_t *w = d->wheel[i];
	double tau = drive_tau_s(w);
	double left = fabs(w->w0_rad_s - w->target_rad_s) * exp(-(t_s - w->t0_s) / tau);
	return left * d->wheel_radius_m * tau > DRIVE_LAG_OVER_M;
}

/* Wheel i's exact mean shaft speed over [t1, t2] (t1 < t2), rad/s. */
static double drive_mean_shaft(const drive_t *d, int i, double t1, double t2)
{
	const servo_t *w = d->wheel[i];
	if (!drive_lag_running(d, i, t1))
		return w->target_rad_s;
	double tau = drive_tau_s(w);
	double decay = exp(-(t1 - w->t0_s) / tau) - exp(-(t2 - w->t0_s) / tau);
	return w->target_rad_s + (w->w0_rad_s - w->target_rad_s) * tau * decay / (t2 - t1);
}

double drive_wheel_speed(const drive_t *d, int wheel, double t_s)
{
	return servo_speed(d->wheel[wheel], t_s) * drive_radius(d, wheel) * (1.0 - drive_slip(d, wheel, t_s));
}

/* One arc from s to t2 with the wheels' exact mean ground speeds (slip constant on it). */
static void drive_arc(const drive_t *d, drive_state_t *s, double t2)
{
	double h = t2 - s->t;
	if (h <= 0)
		return;
	double ground[DRIVE_WHEELS];
	for (int i = 0; i < DRIVE_WHEELS; i++)
		ground[i] = drive_mean_shaft(d, i, s->t, t2) * drive_radius(d, i) * (1.0 - drive_slip(d, i, s->t));
	double v = (ground[0] + ground[1]) / 2.0, w = (ground[1] - ground[0]) / d->wheel_base_m;
	double turn = w * h;
	double chord = fabs(turn) < DRIVE_SMALL_TURN_RAD ? v * h * (1.0 - turn * turn / 24.0) : 2.0 * v * sin(turn / 2.0) / w;
	double direction = s->th + turn / 2.0;
	s->x += chord * cos(direction);
	s->y += chord * sin(direction);
	s->th += turn;
	s->t = t2;
}

/* The next sub-step point after t (the lag's grid, a slip period's end), or t_end if sooner; *on_grid
 * says whether it is one (a point a checkpoint may be kept at). */
static double drive_next_point(const drive_t *d, double t, double t_end, bool *on_grid)
{
	double next = t_end;
	bool grid = false;
	if (drive_lag_running(d, 0, t) || drive_lag_running(d, 1, t)) {
		double h = fmin(drive_tau_s(d->wheel[0]), drive_tau_s(d->wheel[1])) / DRIVE_LAG_STEPS_PER_TAU;
		double point = d->segment_s + (floor((t - d->segment_s) / h) + 1.0) * h;
		if (point <= t)
			point += h;
		if (point <= next) {
			next = point;
			grid = true;
		}
	} else {
		grid = true; /* exact arcs: any point is as good as another */
	}
	if (d->slip_sigma > 0) {
		double period_end = (floor(t / d->slip_period_s) + 1.0) * d->slip_period_s;
		if (period_end <= next) {
			next = period_end;
			grid = true;
		}
	}
	*on_grid = grid;
	return next;
}

/* Integrate *s to t_end; with keep, *kept is the state at the last sub-step point <= t_end. */
static void drive_integrate(const drive_t *d, drive_state_t *s, double t_end, drive_state_t *kept)
{
	while (s->t < t_end) {
		bool on_grid;
		double next = drive_next_point(d, s->t, t_end, &on_grid);
		drive_arc(d, s, next);
		if (kept && on_grid)
			*kept = *s;
	}
}

static drive_state_t drive_state(const drive_t *d)
{
	return (drive_state_t){.t = d->t_s, .x = d->x_m, .y = d->y_m, .th = d->th};
}

static void drive_keep(drive_t *d, const drive_state_t *s)
{
	d->t_s = s->t;
	d->x_m = s->x;
	d->y_m = s->y;
	d->th = s->th;
}

drive_pose_t drive_pose_at(drive_t *d, double t_s, bool commit)
{
	drive_state_t s = drive_state(d), kept = s;
	if (d->wheel[0] && d->wheel[1])
		drive_integrate(d, &s, t_s, commit ? &kept : NULL);
	if (commit)
		drive_keep(d, &kept);
	return (drive_pose_t){.x_mm = s.x * DRIVE_MM_PER_M, .y_mm = s.y * DRIVE_MM_PER_M,
	                      .heading_deg = s.th * DRIVE_HALF_TURN_DEG / M_PI};
}

/* The motion is about to change now: the LDR integrates up to here, and the state is kept exactly at now. */
static void drive_break(drive_t *d)
{
	if (d->before_change)
		d->before_change(d->before_change_ctx);
	double now = drive_now_s(d);
	drive_state_t s = drive_state(d);
	if (d->wheel[0] && d->wheel[1])
		drive_integrate(d, &s, now, NULL);
	drive_keep(d, &s);
}

double drive_speed_bound(const drive_t *d, double t0_s, double t1_s, double radius_mm)
{
	if (!d->wheel[0] || !d->wheel[1])
		return 0.0;
	double rims = 0.0; /* |v_l| + |v_r| bound: each shaft speed is monotone between target changes */
	for (int i = 0; i < DRIVE_WHEELS; i++) {
		const servo_t *w = d->wheel[i];
		double shaft = drive_lag_running(d, i, t0_s) ? fmax(fabs(servo_speed(w, t0_s)), fabs(servo_speed(w, t1_s)))
		                                             : fabs(w->target_rad_s);
		rims += shaft * fabs(drive_radius(d, i));
	}
	/* |v| <= rims / 2, |w| <= rims / b; slip only slows the wheels. */
	return rims * (0.5 + radius_mm / DRIVE_MM_PER_M / d->wheel_base_m) * DRIVE_MM_PER_M;
}

void drive_set_pose(drive_t *d, double x_mm, double y_mm, double heading_deg)
{
	drive_break(d);
	d->x_m = x_mm / DRIVE_MM_PER_M;
	d->y_m = y_mm / DRIVE_MM_PER_M;
	d->th = heading_deg * M_PI / DRIVE_HALF_TURN_DEG;
}

/* Observer of both servos: a wheel's target changes now (its old lag still in place). */
static void drive_on_wheel(void *ctx, servo_t *servo, uint64_t cycle)
{
	(void)servo;
	(void)cycle;
	drive_t *d = ctx;
	drive_break(d);
	d->segment_s = d->t_s;
}

void drive_attach(drive_t *d, servo_t *left, servo_t *right)
{
	d->wheel[0] = left;
	d->wheel[1] = right;
	d->t_s = d->segment_s = drive_now_s(d);
	servo_observe(left, drive_on_wheel, d);
	servo_observe(right, drive_on_wheel, d);
}

/* --- the part kind ------------------------------------------------------------------------------ */

static const props_real_key_t DRIVE_KEYS[] = {
	{"wheel_diameter_mm", 0, true},
	{"wheel_base_mm", 0, true},
};
#define DRIVE_KEY_COUNT (sizeof(DRIVE_KEYS) / sizeof(DRIVE_KEYS[0]))

static int drive_kind_init(avr_t *avr, void *part, const char *name, const char *config, const lle_part_env_t *env,
                           char *err, size_t err_len)
{
	double v[DRIVE_KEY_COUNT];
	if (props_config_reals(config, DRIVE_KEYS, DRIVE_KEY_COUNT, v, err, err_len) != 0)
		return -1;
	drive_t *d = part;
	memset(d, 0, sizeof(*d));
	d->avr = avr;
	snprintf(d->name, sizeof(d->name), "%s", name ? name : "drive");
	d->wheel_radius_m = v[0] / 2.0 / DRIVE_MM_PER_M;
	d->wheel_base_m = v[1] / DRIVE_MM_PER_M;
	d->slip_period_s = 0.1;
	d->seed = env ? env->seed : 0;
	d->t_s = d->segment_s = drive_now_s(d);
	return 0;
}

/* set hook: slip=, slip_sigma=, slip_period_ms=, mismatch=; the motion so far is integrated first. */
static int drive_kind_set(void *part, const char *key, const char *value, char *err, size_t err_len)
{
	drive_t *d = part;
	double v;
	drive_break(d);
	if (strcmp(key, "slip") == 0)
		return props_real(key, value, 0.0, DRIVE_SLIP_MAX, &d->slip, err, err_len);
	if (strcmp(key, "slip_sigma") == 0)
		return props_real(key, value, 0.0, DRIVE_SLIP_SIGMA_MAX, &d->slip_sigma, err, err_len);
	if (strcmp(key, "mismatch") == 0)
		return props_real(key, value, -DRIVE_MISMATCH_MAX, DRIVE_MISMATCH_MAX, &d->mismatch, err, err_len);
	if (strcmp(key, "slip_period_ms") == 0) {
		if (props_real(key, value, 1.0, HUGE_VAL, &v, err, err_len) != 0)
			return -1;
		d->slip_period_s = v / DRIVE_MS_PER_S;
		return 0;
	}
	return props_unknown(key, "drive", "slip, slip_sigma, slip_period_ms, mismatch", err, err_len);
}

static avr_irq_t *drive_kind_irqs(void *part)
{
	(void)part;
	return NULL;
}

const lle_part_kind_t drive_kind = {
	.kind = "drive",
	.size = sizeof(drive_t),
	.irq_count = DRIVE_IRQ_COUNT,
	.init = drive_kind_init,
	.irqs = drive_kind_irqs,
	.set = drive_kind_set,
};
