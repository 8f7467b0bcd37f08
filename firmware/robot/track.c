/* Tracking on the robot; see track.h and docs/tracking.md. */
#include "track.h"

#include "board.h"
#include "geometry.h"
#include "ldr.h"
#include "pose.h"
#include "servo.h"
#include "track_pattern.h"

#include <math.h>
#include <string.h>

#if !defined(BOARD_DRIVE_WHEEL_DIAMETER_MM) || !defined(BOARD_DRIVE_WHEEL_BASE_MM) || !defined(BOARD_DRIVE_NO_LOAD_RPM)
#error "robot: tracking needs the board's [robot.drive] wheel_diameter_mm, wheel_base_mm and no_load_rpm"
#endif

#define TRACK_CYCLE 5u   /* code frames of columns, rows, columns, rows, then a check frame */
#define TRACK_CHECK_AT 4u
#define TRACK_AXES 2u
#define TRACK_PLANE_OF(value) ((uint8_t)((value) & 0xFFu))

/* Wheel travel per odometry unit (servo_odometry: a tick of offset for one frame), mm: the no-load
 * ground speed over the linear range of the offset, for one frame's time. */
#define TRACK_MM_PER_UNIT                                                                                   \
    ((float)BOARD_DRIVE_NO_LOAD_RPM / 60.0f * GEO_PI * (float)BOARD_DRIVE_WHEEL_DIAMETER_MM                  \
     / ((float)(BOARD_DRIVE_FULL_SPEED_OFFSET_US - BOARD_DRIVE_DEAD_BAND_US) * (float)SERVO_TICKS_PER_US)    \
     * ((float)BOARD_DRIVE_FRAME_US / 1e6f))
#define TRACK_PITCH_PER_UNIT (TRACK_MM_PER_UNIT / (float)BOARD_MATRIX_PITCH_MM)
#define TRACK_BASE_PITCH ((float)BOARD_DRIVE_WHEEL_BASE_MM / (float)BOARD_MATRIX_PITCH_MM)

static const uint8_t axis_lines[TRACK_AXES] = { BOARD_MATRIX_COLS, BOARD_MATRIX_ROWS };

/* A pose: pitches, and the heading in radians. */
typedef struct {
    float x, y, th;
} track_pose_t;

/* A code frame of one axis: its plane, the lit LDRs, and the dead reckoning when they were sampled. */
typedef struct {
    uint8_t plane;
    uint8_t bits;
    track_pose_t odo;
} track_sample_t;

static struct {
    bool have;            /* a track: `pose` is where the robot is now */
    track_pose_t pose;    /* the robot's pose on the floor */
    track_pose_t odo;     /* dead reckoning alone, from wherever it began: its motion is what counts */
    geo_vec_t moved;      /* the centre's motion over the last frame (the next one's prediction) */
    float blur;           /* the farthest an LDR moved over the last frame, pitches */
    uint8_t at;           /* the next frame's place in the cycle */
    uint8_t checks;       /* check frames shown: their axis alternates */
    uint8_t samples[TRACK_AXES];           /* code frames held per axis (0..2) since the track (re)started */
    track_sample_t sample[TRACK_AXES][2];  /* [axis][0]: the last code frame, [1]: the one before */
    uint8_t since[TRACK_AXES];             /* frames since the axis's last code frame */
    uint16_t last_value;  /* the last request (track.h: the same one again) and its reply */
    bool have_reply;
    radio_track_reply_t reply;
} track;

/* Move p by the body-frame motion (ds forward, dth turned) at its heading, the arc's chord taken at the
 * mean heading (exact for the straight line and the turn in place; for an arc the chord's length is
 * ds * sinc(dth / 2): 0.99 of ds for a 30-degree turn between two frames). */
static void advance(track_pose_t *p, float ds, float dth)
{
    float mid = p->th + 0.5f * dth;
    p->x += ds * cosf(mid);
    p->y += ds * sinf(mid);
    p->th += dth;
}

/* The odometry since the last call, into the track's pose and its dead reckoning. */
static void propagate(void)
{
    int32_t left, right;
    servo_odometry(&left, &right);
    float dl = (float)left * TRACK_PITCH_PER_UNIT, dr = (float)right * TRACK_PITCH_PER_UNIT;
    float ds = 0.5f * (dl + dr), dth = (dr - dl) / TRACK_BASE_PITCH; /* counter-clockwise: right forward */
    geo_vec_t before = geo_vec(track.pose.x, track.pose.y);
    advance(&track.pose, ds, dth);
    advance(&track.odo, ds, dth);
    /* the heading back into [0, 2 pi) (a frame turns less than a turn: 1.4 rad at full speed in place) */
    if (track.pose.th < 0.0f)
        track.pose.th += 2.0f * GEO_PI;
    else if (track.pose.th >= 2.0f * GEO_PI)
        track.pose.th -= 2.0f * GEO_PI;
    track.moved = geo_sub(geo_vec(track.pose.x, track.pose.y), before);
    /* the farthest an LDR moved in the frame: the centre's motion and the ring's arc */
    track.blur = sqrtf(geo_norm2(track.moved)) + fabsf(dth) * GEO_SENSOR_RADIUS_PITCH;
}

/* The pose the robot had when the dead reckoning was `then`, were it at `now` now: the motion between
 * the two taken back, in the floor's frame (rotated by the difference of the two frames' headings). */
static __attribute__((noinline)) track_pose_t back_to(const track_pose_t *now, const track_pose_t *then)
{
    float rot = track.pose.th - now->th;
    float c = cosf(rot), s = sinf(rot), dx = now->x - then->x, dy = now->y - then->y;
    return (track_pose_t){ track.pose.x - (c * dx - s * dy), track.pose.y - (s * dx + c * dy),
                           track.pose.th - (now->th - then->th) };
}

/* A pose with its heading's cosine and sine, taken once for all eight LDRs. */
typedef struct {
    geo_vec_t at;
    float c, s;
} track_placed_t;

static track_placed_t placed(const track_pose_t *p)
{
    return (track_placed_t){ geo_vec(p->x, p->y), cosf(p->th), sinf(p->th) };
}

static geo_vec_t sensor_at(const est_ring_t *ring, const track_placed_t *p, uint8_t k)
{
    geo_vec_t q;
    est_ring_point(ring, k, &q);
    return geo_add(p->at, geo_rotate_cs(q, p->c, p->s));
}

static float axis_of(geo_vec_t v, uint8_t axis)
{
    return axis ? v.y : v.x;
}

static int16_t nearest(float v)
{
    return (int16_t)lroundf(v);
}

/* Places in units of 1 / TRACK_UNITS_PER_LINE of a line, integers: the scan below runs 17 offsets x 2
 * frames x 2 axes x 8 LDRs per fix, 15 ms of the robot's time in float arithmetic. (Units as coarse as
 * its steps moved LDRs near the middle between two lines to the other line: p95 0.25 -> 0.43 pitch.) */
#define TRACK_UNITS_PER_LINE 64
#define TRACK_UNITS_PER_STEP (TRACK_UNITS_PER_LINE / TRACK_STEPS_PER_LINE)

static int16_t units_of(float v)
{
    return (int16_t)lroundf(v * (float)TRACK_UNITS_PER_LINE);
}

/* The line nearest a place in units (halves up), floored also below 0. */
static int16_t line_at(int16_t units)
{
    int16_t x = (int16_t)(units + TRACK_UNITS_PER_LINE / 2);
    return x >= 0 ? (int16_t)(x / TRACK_UNITS_PER_LINE)
                  : (int16_t)-((TRACK_UNITS_PER_LINE - 1 - x) / TRACK_UNITS_PER_LINE);
}

/* Does LDR k, shift units from its predicted place along axis (now, in units), see in both code frames
 * what they showed there (at[j]: where it was predicted at frame j, in units)? */
static bool fits_at(uint8_t k, uint8_t axis, int16_t now, const int16_t at[2], int16_t shift)
{
    int16_t line = line_at((int16_t)(now + shift));
    bool fits = line >= 0 && line < axis_lines[axis];
    for (uint8_t j = 0; j < 2u && fits; j++) {
        const track_sample_t *sample = &track.sample[axis][j];
        fits = track_pattern_lit(sample->plane, line_at((int16_t)(at[j] + shift))) == ((sample->bits >> k) & 1u);
    }
    return fits;
}

/* How far LDR k must be from its predicted place along axis (now) for what it saw in the axis's two code
 * frames to be what the patterns showed there, the motion since each frame (at[j]: where the prediction
 * puts it at frame j) taken into account. The offsets that fit, in steps of 1 / TRACK_STEPS_PER_LINE
 * within TRACK_SHIFT_MAX lines: both frames' stripes, shifted by the motion, meet in one interval per
 * period of 4 (two frames a quarter period apart make it one line long, less apart up to one and a half),
 * so they form one run within the window; none, or two runs: false. The offset: the least move that
 * puts the prediction into the run. */
static __attribute__((noinline)) bool offset_of(uint8_t k, uint8_t axis, float now, const geo_vec_t at[2],
                                                float *offset)
{
    int8_t lo = 0, hi = 0, runs = 0;
    bool in_run = false;
    int16_t now_units = units_of(now), at_units[2] = { units_of(axis_of(at[0], axis)), units_of(axis_of(at[1], axis)) };
    for (int8_t i = -TRACK_SHIFT_MAX * TRACK_STEPS_PER_LINE; i <= TRACK_SHIFT_MAX * TRACK_STEPS_PER_LINE; i++) {
        bool fits = fits_at(k, axis, now_units, at_units, (int16_t)(i * TRACK_UNITS_PER_STEP));
        if (fits && !in_run) {
            runs++;
            lo = i;
        }
        if (fits)
            hi = i;
        in_run = fits;
    }
    /* A prediction inside the run stays; else it moves to the run's nearer edge, found to a unit by
     * halving the step between the run's end and the next step out (a move by whole steps would put it
     * up to a step inside, the next fix's prediction biased by as much). */
    int16_t in = 0, out = 0;
    if (lo > 0) {
        in = (int16_t)(lo * TRACK_UNITS_PER_STEP);
        out = (int16_t)(in - TRACK_UNITS_PER_STEP);
    } else if (hi < 0) {
        in = (int16_t)(hi * TRACK_UNITS_PER_STEP);
        out = (int16_t)(in + TRACK_UNITS_PER_STEP);
    }
    while (in - out > 1 || out - in > 1) {
        int16_t mid = (int16_t)((in + out) / 2);
        *(fits_at(k, axis, now_units, at_units, mid) ? &in : &out) = mid;
    }
    *offset = (float)in / (float)TRACK_UNITS_PER_LINE;
    return runs == 1;
}

/* The fix from the code planes' last frames; true when taken into the track. */
static __attribute__((noinline)) bool fix(radio_track_reply_t *reply)
{
    est_ring_t ring = pose_ring();
    track_placed_t then[TRACK_AXES][2], here = placed(&track.pose);
    for (uint8_t axis = 0; axis < TRACK_AXES; axis++)
        for (uint8_t j = 0; j < 2u; j++) {
            track_pose_t back = back_to(&track.odo, &track.sample[axis][j].odo);
            then[axis][j] = placed(&back);
        }
    est_input_t in;
    est_input_clear(&in);
    for (uint8_t k = 0; k < EST_MAX_SENSORS; k++) {
        geo_vec_t now = sensor_at(&ring, &here, k);
        float offset[TRACK_AXES];
        bool decided = true;
        for (uint8_t axis = 0; axis < TRACK_AXES; axis++) {
            geo_vec_t at[2] = { sensor_at(&ring, &then[axis][0], k), sensor_at(&ring, &then[axis][1], k) };
            decided = offset_of(k, axis, axis_of(now, axis), at, &offset[axis]) && decided;
        }
        if (decided) /* the prediction moved the least that makes it agree with the frames */
            est_input_set(&in, k, now.x + offset[0], now.y + offset[1]);
    }
    est_result_t result;
    reply->used = in.valid; /* on LOST: the LDRs decided */
    for (;;) {
        if (__builtin_popcount(in.valid) < (int)TRACK_MIN_POINTS || est_rigid_fit(&in, &ring, &result) != EST_OK
            || !result.has_heading)
            return false;
        uint8_t worst = 0;
        float worst_d2 = 0.0f;
        for (uint8_t k = 0; k < EST_MAX_SENSORS; k++) {
            if (!(result.used & (1u << k)))
                continue;
            float d2 = geo_norm2(geo_sub(est_sensor_position(&ring, &result, k), in.p[k]));
            if (d2 > worst_d2) {
                worst_d2 = d2;
                worst = k;
            }
        }
        if (worst_d2 <= TRACK_OUTLIER_PITCH * TRACK_OUTLIER_PITCH)
            break;
        in.valid &= (uint8_t)~(1u << worst);
    }
    reply->used = result.used;
    float dx = result.x - track.pose.x, dy = result.y - track.pose.y;
    if (dx * dx + dy * dy > TRACK_JUMP_PITCH * TRACK_JUMP_PITCH)
        return false;
    track.pose = (track_pose_t){ result.x, result.y, result.heading_deg * GEO_RAD_PER_DEG };
    return true;
}

/* A check frame of plane: false when more of the LDRs it can judge contradict the pose than agree. */
static __attribute__((noinline)) bool check(uint8_t plane, uint8_t lit)
{
    est_ring_t ring = pose_ring();
    uint8_t axis = plane & 1u;
    int8_t score = 0;
    track_placed_t here = placed(&track.pose);
    for (uint8_t k = 0; k < EST_MAX_SENSORS; k++) {
        float v = axis_of(sensor_at(&ring, &here, k), axis);
        bool expected = track_pattern_lit(plane, nearest(v));
        if (track_pattern_lit(plane, nearest(v - TRACK_CHECK_MARGIN_PITCH)) != expected
            || track_pattern_lit(plane, nearest(v + TRACK_CHECK_MARGIN_PITCH)) != expected)
            continue; /* near an edge of the pattern: either may be right */
        score = (int8_t)(score + (expected == ((lit >> k) & 1u) ? 1 : -1));
    }
    return score >= 0;
}

/* Code frames from here on: the axes' frames held so far do not count (the motion since is not known
 * well enough to take them back: a DRIVE may have changed it). */
static void restart(void)
{
    track.at = 0;
    track.samples[0] = track.samples[1] = 0;
    track.since[0] = track.since[1] = 0;
    track.moved = geo_vec(0.0f, 0.0f);
    track.blur = 0.0f;
}

/* The next frame's plane: a check frame, or a code frame of the cycle's axis at the phase a quarter
 * period on from its last one as the LDRs will see it (less the centre's predicted motion until then,
 * track_pattern.h). */
static uint8_t next_plane(void)
{
    if (track.at == TRACK_CHECK_AT)
        return (uint8_t)(RADIO_TRACK_CODE_PLANES + (track.checks & 1u));
    uint8_t axis = track.at & 1u;
    uint8_t phase = 0;
    if (track.samples[axis]) {
        float ahead = axis_of(track.moved, axis) * (float)(track.since[axis] + 1u);
        phase = (uint8_t)((track.sample[axis][0].plane >> 1) + 1 - nearest(ahead));
    }
    return (uint8_t)(axis | ((phase % TRACK_PHASES) << 1));
}

void track_acquire(const est_result_t *fix_in)
{
    propagate(); /* the odometry until now belongs to no track */
    track.have = true;
    track.pose = (track_pose_t){ fix_in->x, fix_in->y, fix_in->heading_deg * GEO_RAD_PER_DEG };
    track.have_reply = false;
    restart();
}

/* The pose's heading in degrees [0, 360): th is kept within one turn of that range (propagate). */
static float heading_deg(float th)
{
    float deg = th * GEO_DEG_PER_RAD;
    return deg < 0.0f ? deg + GEO_FULL_TURN_DEG : deg >= GEO_FULL_TURN_DEG ? deg - GEO_FULL_TURN_DEG : deg;
}

void track_step(uint16_t value, radio_track_reply_t *reply)
{
    if (track.have_reply && value == track.last_value) {
        *reply = track.reply; /* sent again: its reply was lost */
        return;
    }
    uint8_t plane = TRACK_PLANE_OF(value);
    memset(reply, 0, sizeof *reply);
    reply->status = RADIO_TRACK_NO_POSE;
    if (track.have) {
        uint16_t raw[LDR_COUNT];
        uint8_t lit = 0;
        if (plane < RADIO_TRACK_PLANES) {
            ldr_sample(raw);
            lit = ldr_lit_bits(raw);
        }
        propagate();
        reply->status = RADIO_TRACK_WARM;
        reply->lit = lit;
        if (plane < RADIO_TRACK_PLANES && track.blur > TRACK_BLUR_MAX_PITCH) {
            reply->status = RADIO_TRACK_LOST; /* faster than the frames can follow (track.h) */
        } else if (plane >= RADIO_TRACK_PLANES) {
            restart(); /* a new TRACK: what happened since the last frame is not known */
        } else {
            uint8_t axis = plane & 1u;
            track.since[0]++;
            track.since[1]++;
            if (plane < RADIO_TRACK_CODE_PLANES) {
                track.sample[axis][1] = track.sample[axis][0];
                track.sample[axis][0] = (track_sample_t){ plane, lit, track.odo };
                track.since[axis] = 0;
                if (track.samples[axis] < 2u)
                    track.samples[axis]++;
                if (track.samples[0] == 2u && track.samples[1] == 2u)
                    reply->status = fix(reply) ? RADIO_TRACK_FIX : RADIO_TRACK_LOST;
            } else {
                track.checks++;
                reply->status = check(plane, lit) ? RADIO_TRACK_CHECKED : RADIO_TRACK_LOST;
            }
            track.at = (uint8_t)((track.at + 1u) % TRACK_CYCLE);
        }
        track.have = reply->status != RADIO_TRACK_LOST;
    }
    reply->next = track.have ? next_plane() : RADIO_TRACK_NONE;
    reply->x = track.pose.x;
    reply->y = track.pose.y;
    reply->heading_deg = heading_deg(track.pose.th);
    track.last_value = value;
    track.have_reply = true;
    track.reply = *reply;
}
