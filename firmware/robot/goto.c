/* GOTO_STEP's leg on the robot; see goto.h. */
#include "goto.h"

#include "board.h"
#include "estimate.h"
#include "geometry.h"
#include "pose.h"
#include "servo.h"

#include <math.h>
#include <string.h>

#if !defined(BOARD_DRIVE_WHEEL_DIAMETER_MM) || !defined(BOARD_DRIVE_WHEEL_BASE_MM) || !defined(BOARD_DRIVE_NO_LOAD_RPM)
#error "robot: GOTO needs the board's [robot.drive] wheel_diameter_mm, wheel_base_mm and no_load_rpm"
#endif

#define GOTO_MILLI 1000.0f
#define GOTO_US_PER_S 1e6f
#define GOTO_SECONDS_PER_MINUTE 60.0f
#define GOTO_HALF_TURN_DEG 180.0f
/* The pulse offset, and the wheels' ground speed it gives (mm/s) by the servo's linear curve. */
#define GOTO_SPAN_US ((float)(BOARD_DRIVE_FULL_SPEED_OFFSET_US - BOARD_DRIVE_DEAD_BAND_US))
#define GOTO_OFFSET_US ((int16_t)(BOARD_DRIVE_DEAD_BAND_US + GOTO_SPEED_FRACTION * GOTO_SPAN_US + 0.5f))
#define GOTO_WHEEL_MM_S                                                                                   \
    ((float)(GOTO_OFFSET_US - BOARD_DRIVE_DEAD_BAND_US) / GOTO_SPAN_US * (float)BOARD_DRIVE_NO_LOAD_RPM       \
     / GOTO_SECONDS_PER_MINUTE * GEO_PI * (float)BOARD_DRIVE_WHEEL_DIAMETER_MM)
/* Frames per mm of a wheel's travel at that speed. */
#define GOTO_FRAMES_PER_MM (GOTO_US_PER_S / GOTO_WHEEL_MM_S / (float)BOARD_DRIVE_FRAME_US)
/* After the last frame: its pulse held until frame_max, then the lag dies away (goto.h). */
#define GOTO_REST_MS                                                                                      \
    ((float)(BOARD_DRIVE_FRAME_MAX_US - BOARD_DRIVE_FRAME_US) / GOTO_MILLI                                 \
     + GOTO_SETTLE_TAUS * (float)BOARD_DRIVE_TAU_MS)
_Static_assert(GOTO_OFFSET_US > BOARD_DRIVE_DEAD_BAND_US && GOTO_OFFSET_US <= BOARD_DRIVE_FULL_SPEED_OFFSET_US,
               "GOTO's pulse offset must turn the wheels, within full speed");

/* The leg being driven: its request and the answer it got (goto.h: a request again for it). */
static radio_goto_t leg_request;
static radio_goto_reply_t leg_reply = { RADIO_GOTO_NO_POSE, 0 };

void goto_forget(void)
{
    leg_reply.status = RADIO_GOTO_NO_POSE;
}

/* Whole frames, rounded to the nearest (mm >= 0). */
static uint16_t frames_for(float mm)
{
    return (uint16_t)(mm * GOTO_FRAMES_PER_MM + 0.5f);
}

void goto_step(const radio_goto_t *request, radio_goto_reply_t *reply)
{
    const est_result_t *pose = pose_last();
    if (!pose && servo_running() && leg_reply.status == RADIO_GOTO_DRIVING
        && memcmp(request, &leg_request, sizeof leg_request) == 0) {
        *reply = leg_reply; /* the scanner asks again: its reply was lost; what is left is within this ms */
        return;
    }
    reply->ms = 0;
    if (!pose) {
        reply->status = RADIO_GOTO_NO_POSE;
        return;
    }
    float dx = (float)request->x_milli / GOTO_MILLI - pose->x;
    float dy = (float)request->y_milli / GOTO_MILLI - pose->y;
    float d = sqrtf(dx * dx + dy * dy);
    if (d <= (float)request->tolerance_milli / GOTO_MILLI) {
        reply->status = RADIO_GOTO_ARRIVED;
        return;
    }
    float turn = geo_heading_deg(dy, dx) - pose->heading_deg; /* (-360, 360) */
    if (turn >= GOTO_HALF_TURN_DEG)
        turn -= GEO_FULL_TURN_DEG;
    else if (turn < -GOTO_HALF_TURN_DEG)
        turn += GEO_FULL_TURN_DEG;
    float leg = d < GOTO_LEG_MAX_PITCH ? d : GOTO_LEG_MAX_PITCH;
    int16_t spin = turn > 0.0f ? GOTO_OFFSET_US : (int16_t)-GOTO_OFFSET_US; /* counter-clockwise: right forward */
    servo_segment_t turning = { (int16_t)-spin, spin,
                                frames_for(fabsf(turn) * GEO_RAD_PER_DEG * (float)BOARD_DRIVE_WHEEL_BASE_MM / 2.0f) };
    servo_segment_t straight = { GOTO_OFFSET_US, GOTO_OFFSET_US, frames_for(leg * (float)BOARD_MATRIX_PITCH_MM) };
    servo_run(&turning, &straight);
    pose_forget();
    reply->status = RADIO_GOTO_DRIVING;
    /* rounded up to whole ms (the cast truncates a positive value) */
    reply->ms = (uint16_t)((float)(turning.frames + straight.frames) * ((float)BOARD_DRIVE_FRAME_US / GOTO_MILLI)
                           + GOTO_REST_MS + 1.0f);
    leg_request = *request;
    leg_reply = *reply;
}
