/* Host command TRACK; see track.h. */
#include "track.h"

#include "display.h"
#include "frame.h"
#include "frame_hold.h"
#include "progmem.h"
#include "radio.h"
#include "radio_commands.h"
#include "radio_time.h"
#include "track_pattern.h"

#include <stdbool.h>
#include <stdint.h>

#define TRACK_MILLI 1000.0f
#define TRACK_CENTI 100.0f

static const char status_fix[] PROGMEM = "fix";
static const char status_check[] PROGMEM = "check";
static const char status_warm[] PROGMEM = "warm";
static const char status_lost[] PROGMEM = "lost";
static const char *const status_names[RADIO_TRACK_LOST + 1u] PROGMEM = {
    [RADIO_TRACK_FIX] = status_fix,
    [RADIO_TRACK_CHECKED] = status_check,
    [RADIO_TRACK_WARM] = status_warm,
    [RADIO_TRACK_LOST] = status_lost,
};

/* Show plane (held), ask the robot (TRACK_STEP) and send its TRK line; plane RADIO_TRACK_NONE: only ask
 * what comes next. False after ERR RADIO. Its own frame, off track_cmd's. */
static __attribute__((noinline)) bool step(uint8_t plane, radio_track_reply_t *reply)
{
    if (plane != RADIO_TRACK_NONE) {
        frame_t pattern;
        frame_clear(&pattern);
        for (uint8_t r = 0; r < FRAME_ROWS; r++)
            for (uint8_t c = 0; c < FRAME_COLS; c++)
                if (track_pattern_lit(plane, (plane & 1u) ? r : c))
                    frame_set_index(&pattern, FRAME_LED_INDEX(r, c));
        display_show_held(&pattern, DISPLAY_ALL_PHASES);
        display_sync();
        if (!radio_cmd_keep_alive(FRAME_HOLD_MS)) { /* a hold longer than half the robot's silence timeout */
            display_blank();
            return false;
        }
    }
    radio_stopwatch_t sw;
    radio_stopwatch_start(&sw);
    radio_outcome_t outcome = radio_track((uint16_t)(plane | (radio_cmd_frame_shown() << 8)), reply);
    if (outcome != RADIO_DONE) {
        display_blank();
        radio_cmd_error(outcome);
        return false;
    }
    if (plane == RADIO_TRACK_NONE)
        return true;
    uint32_t age_us = radio_stopwatch_us(&sw);
    hostproto_begin();
    hostproto_put_lit("TRK st=");
    hostproto_put_str_P((const char *)pgm_read_ptr(&status_names[reply->status]));
    hostproto_put_lit(" x=");
    hostproto_put_fixed(reply->x, TRACK_MILLI);
    hostproto_put_lit(" y=");
    hostproto_put_fixed(reply->y, TRACK_MILLI);
    hostproto_put_lit(" th=");
    hostproto_put_fixed(reply->heading_deg, TRACK_CENTI);
    hostproto_put_lit(" used=");
    hostproto_put_hex8(reply->used);
    hostproto_put_lit(" lit=");
    hostproto_put_hex8(reply->lit);
    hostproto_put_lit(" plane=");
    hostproto_put_u32(plane);
    hostproto_put_lit(" age_us=");
    hostproto_put_u32(age_us);
    hostproto_end();
    return true;
}

void track_cmd(hostproto_args_t *args)
{
    uint32_t n;
    if (!hostproto_arg_uint(args, TRACK_LINES_MAX, &n) || !hostproto_args_end(args) || !radio_cmd_paired())
        return;
    radio_track_reply_t reply;
    uint8_t plane = RADIO_TRACK_NONE;
    for (uint16_t lines = 0;;) {
        if (!step(plane, &reply))
            return;
        if (reply.status == RADIO_TRACK_NO_POSE || reply.status == RADIO_TRACK_LOST) {
            display_blank();
            hostproto_error_P(PSTR("TRACK"), reply.status == RADIO_TRACK_LOST ? PSTR("lost") : PSTR("no-track"));
            return;
        }
        if (plane != RADIO_TRACK_NONE)
            lines++;
        if (lines == n)
            break;
        plane = reply.next;
    }
    display_blank();
    hostproto_begin_ok("TRACK");
    hostproto_put_lit(" n=");
    hostproto_put_u32(n);
    hostproto_end();
}
