/*
 * motion.c — the bench side of the robot's motion: ties two servo parts (the wheels) to a drive part,
 * and the drive to the LDR part, so the LDRs see the floor from the pose the drive integrates
 * (emulator/parts/drive.c, ldr.c "Motion"). All three live on the robot's board, so nothing crosses a
 * lockstep boundary: the drive is told of every wheel target change at the cycle it happens, makes the
 * LDR integrate its light up to there with the motion so far, then takes the new speeds.
 *
 * The pose set from outside (lle_ldr_set_pose, lle_drive_set_pose) puts the drive there and the LDR
 * with it. Readings: the pose and each wheel's speeds at the robot board's present.
 */
#include <math.h>

#include "bench_internal.h"
#include "drive.h"
#include "ldr.h"
#include "servo.h"

static lle_part_t *find_of_kind(lle_bench_t *bench, const char *name, const lle_part_kind_t *kind, const char *what)
{
	lle_part_t *part = name ? lle_part_find(bench, name) : NULL;
	if (!part || part->kind != kind) {
		lle_fail(bench, LLE_ERR_ARG, "no %s part '%s'", what, name ? name : "");
		return NULL;
	}
	return part;
}

static void motion_pose_at(void *ctx, double t_s, double *x_mm, double *y_mm, double *heading_deg)
{
	drive_pose_t pose = drive_pose_at(ctx, t_s, true);
	*x_mm = pose.x_mm;
	*y_mm = pose.y_mm;
	*heading_deg = pose.heading_deg;
}

static double motion_speed_bound(void *ctx, double t0_s, double t1_s, double radius_mm)
{
	return drive_speed_bound(ctx, t0_s, t1_s, radius_mm);
}

static void motion_set_pose(void *ctx, double x_mm, double y_mm, double heading_deg)
{
	drive_set_pose(ctx, x_mm, y_mm, heading_deg);
}

static void motion_before_change(void *ctx)
{
	ldr_sync(ctx);
}

int lle_drive_link(lle_bench_t *bench, const char *drive, const char *left, const char *right, const char *ldr)
{
	lle_part_t *dp = find_of_kind(bench, drive, &drive_kind, "drive");
	lle_part_t *lp = dp ? find_of_kind(bench, left, &servo_kind, "servo") : NULL;
	lle_part_t *rp = lp ? find_of_kind(bench, right, &servo_kind, "servo") : NULL;
	lle_part_t *sp = rp && ldr ? find_of_kind(bench, ldr, &ldr_kind, "ldr") : NULL;
	if (!rp || (ldr && !sp))
		return LLE_ERR_ARG;
	if (lp == rp)
		return lle_fail(bench, LLE_ERR_ARG, "the left and right wheels are the same servo '%s'", left);
	if (lp->board != dp->board || rp->board != dp->board || (sp && sp->board != dp->board))
		return lle_fail(bench, LLE_ERR_ARG, "drive '%s', its servos and its ldr must be on one board", drive);
	drive_t *d = dp->state;
	if (d->wheel[0])
		return lle_fail(bench, LLE_ERR_ARG, "drive '%s' has its wheels already", drive);
	drive_attach(d, lp->state, rp->state);
	if (sp) {
		ldr_t *l = sp->state;
		d->x_m = l->x_mm / 1000.0; /* start where the LDRs are */
		d->y_m = l->y_mm / 1000.0;
		d->th = l->heading_deg * M_PI / 180.0;
		d->before_change = motion_before_change;
		d->before_change_ctx = l;
		ldr_motion_t motion = {.ctx = d, .pose_at = motion_pose_at, .speed_bound = motion_speed_bound,
		                       .set_pose = motion_set_pose};
		ldr_follow(l, &motion);
	}
	return LLE_OK;
}

static drive_t *find_drive(lle_bench_t *bench, const char *name)
{
	lle_part_t *p = find_of_kind(bench, name, &drive_kind, "drive");
	return p ? p->state : NULL;
}

int lle_drive_set_pose(lle_bench_t *bench, const char *name, double x_mm, double y_mm, double heading_deg)
{
	drive_t *d = find_drive(bench, name);
	if (!d)
		return LLE_ERR_ARG;
	if (!isfinite(x_mm) || !isfinite(y_mm) || !isfinite(heading_deg))
		return lle_fail(bench, LLE_ERR_ARG, "pose (%g mm, %g mm, %g deg) is not finite", x_mm, y_mm, heading_deg);
	drive_set_pose(d, x_mm, y_mm, heading_deg);
	if (d->before_change_ctx)
		ldr_set_pose(d->before_change_ctx, x_mm, y_mm, heading_deg);
	return LLE_OK;
}

int lle_drive_pose(lle_bench_t *bench, const char *name, double *pose)
{
	drive_t *d = find_drive(bench, name);
	if (!d)
		return LLE_ERR_ARG;
	drive_pose_t p = drive_pose_at(d, (double)d->avr->cycle / (double)d->avr->frequency, false);
	pose[0] = p.x_mm;
	pose[1] = p.y_mm;
	pose[2] = p.heading_deg;
	return LLE_OK;
}

double lle_drive_wheel_speed(lle_bench_t *bench, const char *name, int wheel)
{
	drive_t *d = find_drive(bench, name);
	if (d && (wheel < 0 || wheel >= DRIVE_WHEELS || !d->wheel[wheel]))
		lle_fail(bench, LLE_ERR_ARG, "drive '%s' has no wheel %d (0 left, 1 right; linked?)", name, wheel);
	else if (d)
		return drive_wheel_speed(d, wheel, (double)d->avr->cycle / (double)d->avr->frequency);
	return NAN;
}

double lle_servo_speed(lle_bench_t *bench, const char *name, int what)
{
	lle_part_t *p = find_of_kind(bench, name, &servo_kind, "servo");
	if (!p)
		return NAN;
	const servo_t *s = p->state;
	switch (what) {
	case 0:
		return servo_speed(s, (double)s->avr->cycle / (double)s->avr->frequency);
	case 1:
		return s->target_rad_s;
	case 2:
		return s->last_pulse_us;
	default:
		lle_fail(bench, LLE_ERR_ARG, "servo reading %d: 0 speed, 1 target, 2 last pulse", what);
		return NAN;
	}
}
