/*
 * drive.h — the robot's body on the floor: a differential drive on two servo wheels (servo.h), its
 * pose integrated in the board's simulated time. The rules, the error bound and the choices are at the
 * top of drive.c and in docs/parts.md "drive".
 *
 * The pose is in the LDR part's frame: centre (x, y) in mm from LED (0, 0), heading th counter-clockwise
 * from +x. The left wheel sits at +wheel_base/2 on the body's y axis, the right one at -wheel_base/2;
 * both servos' shafts point outwards, so the left wheel rolls forward when its shaft turns
 * counter-clockwise (seen from its end) and the right wheel when its shaft turns clockwise.
 *
 * Runtime properties (lle_part_set): slip=<0..0.9> (the wheels' mean slip: ground speed = (1 - s) x rim
 * speed), slip_sigma=<0..0.5> and slip_period_ms=<> (each wheel's slip redrawn every period from the
 * bench seed: mean + sigma x N(0, 1), clipped to 0..0.9), mismatch=<-0.2..0.2> (the right wheel's
 * effective radius is r (1 + m/2), the left one's r (1 - m/2)).
 */
#ifndef LEDLOC_DRIVE_H
#define LEDLOC_DRIVE_H

#include <stdbool.h>
#include <stdint.h>

#include "part.h"
#include "servo.h"

#define DRIVE_NAME_LEN 32
#define DRIVE_WHEELS 2 /* 0 = left, 1 = right */

/* No IRQs of its own: the wheels are the servo parts, tied to the drive by the bench (lle_drive_link). */
enum {
	DRIVE_IRQ_COUNT = 0
};

typedef struct drive_pose {
	double x_mm, y_mm, heading_deg;
} drive_pose_t;

typedef struct drive_t {
	avr_t *avr;
	char name[DRIVE_NAME_LEN];
	double wheel_radius_m, wheel_base_m;
	servo_t *wheel[DRIVE_WHEELS];

	/* The integrated state: the pose at t_s (a checkpoint), in metres and radians. */
	double t_s, x_m, y_m, th;
	double segment_s; /* the last change of a wheel's target (the sub-step grid starts here) */

	double slip, slip_sigma, slip_period_s, mismatch;
	uint64_t seed;

	/* Called before the motion changes (a wheel's target, the pose set, a property): the LDR part
	 * integrates its light up to the present with the motion so far. */
	void (*before_change)(void *ctx);
	void *before_change_ctx;
} drive_t;

/* The pose at t_s (>= the last checkpoint). commit: keep the state at the last sub-step point <= t_s
 * (callers that ask at increasing times: the LDR part); otherwise nothing changes. */
drive_pose_t drive_pose_at(drive_t *d, double t_s, bool commit);
/* An upper bound of the speed (mm/s) of any point within radius_mm of the centre over [t0_s, t1_s]
 * (no wheel target change inside); exactly 0 when both wheels are at rest (target 0, lag over). */
double drive_speed_bound(const drive_t *d, double t0_s, double t1_s, double radius_mm);
/* Put the robot at a pose now (the wheels keep turning). */
void drive_set_pose(drive_t *d, double x_mm, double y_mm, double heading_deg);
/* Tie the wheels (both servo parts on the drive's board). */
void drive_attach(drive_t *d, servo_t *left, servo_t *right);
/* A wheel's ground speed (m/s, forward positive) at t_s: rim speed x (1 - slip) with the mismatch. */
double drive_wheel_speed(const drive_t *d, int wheel, double t_s);

extern const lle_part_kind_t drive_kind;

#endif
