/* The robot's pose estimate for the scanner; see pose.h. */
#include "pose.h"

#include "board.h"

#include <string.h>

#if !defined(BOARD_MATRIX_ROWS) || !defined(BOARD_MATRIX_COLS)
#error "robot: the board header must give the floor's rows and columns ([matrix])"
#endif
_Static_assert(EST_MAX_SENSORS <= 2u * RADIO_POINTS_PER_MESSAGE, "two POINTS messages carry every LDR");

static radio_points_t held[2];
static geo_vec_t ring_points[EST_MAX_SENSORS]; /* the board's ring in the robot frame (pose_init) */

void pose_init(void)
{
    est_ring_t ring = est_ring_board();
    for (uint8_t k = 0; k < EST_MAX_SENSORS; k++)
        est_ring_point(&ring, k, &ring_points[k]);
}
est_ring_t pose_ring(void)
{
    est_ring_t ring = est_ring_board();
    ring.points = ring_points;
    return ring;
}

static uint8_t held_halves; /* bit h: held[h] arrived since the robot's reset */

void pose_hold_points(uint8_t half, const radio_points_t *points)
{
    held[half & 1u] = *points;
    held_halves |= (uint8_t)(1u << (half & 1u));
}

/* LDR k's point from its two words (radio_proto.h RADIO_POINTS_*); false if its sums lie past the
 * floor's last row or column for its count (no LED there to stand on). */
static bool point_of(uint8_t k, est_input_t *in)
{
    uint16_t count, sum_col, sum_row;
    radio_point_unpack(&held[k / RADIO_POINTS_PER_MESSAGE].word[2u * (k % RADIO_POINTS_PER_MESSAGE)], &count,
                       &sum_col, &sum_row);
    if ((uint32_t)sum_col > (uint32_t)count * (BOARD_MATRIX_COLS - 1u)
        || (uint32_t)sum_row > (uint32_t)count * (BOARD_MATRIX_ROWS - 1u))
        return false;
    /* The centroid as the scanner's search made it before the estimators moved here: the same
     * float division, so the same bits. */
    est_input_set(in, k, (float)sum_col / (float)count, (float)sum_row / (float)count);
    return true;
}

static est_status_t run(const radio_estimate_t *request, est_result_t *fix)
{
    est_input_t in;
    est_ring_t ring = pose_ring();
    memset(fix, 0, sizeof *fix);
    est_input_clear(&in);
    if (request->estimator >= RADIO_EST_COUNT || (request->valid >> EST_MAX_SENSORS) != 0)
        return EST_BAD_INPUT;
    for (uint8_t k = 0; k < EST_MAX_SENSORS; k++) {
        if (!(request->valid & (1u << k)))
            continue;
        if (!(held_halves & (1u << (k / RADIO_POINTS_PER_MESSAGE))))
            return EST_NO_POINTS;
        if (!point_of(k, &in))
            return EST_BAD_INPUT;
    }
    switch (request->estimator) {
    case RADIO_EST_CIRCLE3:
        return est_circle3(&in, fix);
    case RADIO_EST_TWO_POINTS:
        return est_two_points_radius(&in, &ring, fix);
    default:
        return est_rigid_fit(&in, &ring, fix);
    }
}

static est_result_t last;
static bool last_valid;

void pose_estimate(const radio_estimate_t *request, est_result_t *out)
{
    out->status = (uint8_t)run(request, out);
    last = *out;
    last_valid = out->status == EST_OK && out->has_heading;
}

const est_result_t *pose_last(void)
{
    return last_valid ? &last : NULL;
}

void pose_forget(void)
{
    last_valid = false;
}
