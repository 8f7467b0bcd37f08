/* Host command GOTO; see goto.h. */
#include "goto.h"

#include "board.h"
#include "frame.h"
#include "locate.h"
#include "progmem.h"
#include "radio.h"
#include "radio_commands.h"
#include "radio_time.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define GOTO_MILLI 1000UL
#define GOTO_X_MAX ((FRAME_COLS - 1u) * GOTO_MILLI)
#define GOTO_Y_MAX ((FRAME_ROWS - 1u) * GOTO_MILLI)
_Static_assert(GOTO_X_MAX <= UINT16_MAX && GOTO_Y_MAX <= UINT16_MAX, "GOTO_STEP's coordinates are 16-bit");
/* A SAMPLE at least this often while a leg runs. It is taken when the robot receives it, at the
 * latest one radio budget after it is sent, and the robot stops one servo frame early at worst
 * (robot/servo.h): both must fit the silence timeout. */
#define GOTO_KEEPALIVE_MS ((uint16_t)(BOARD_DRIVE_SILENCE_TIMEOUT_MS / 2u))
#define GOTO_KEEPALIVE_US ((uint32_t)GOTO_KEEPALIVE_MS * 1000UL)
_Static_assert(GOTO_KEEPALIVE_US + RADIO_ATTEMPTS * RADIO_REPLY_TIMEOUT_US + BOARD_DRIVE_FRAME_US
                   < (uint32_t)BOARD_DRIVE_SILENCE_TIMEOUT_MS * 1000UL,
               "GOTO's keepalive must reach the robot within its silence timeout");

/* Wait out a leg of ms, a SAMPLE every GOTO_KEEPALIVE_MS (the exchanges' own time adds to the wait:
 * the robot is at rest all the sooner); false after ERR RADIO. Its own frame: the sample's reply is not
 * on the stack while GOTO fixes. */
static __attribute__((noinline)) bool keep_alive(uint16_t ms)
{
    for (;;) {
        uint16_t now = ms < GOTO_KEEPALIVE_MS ? ms : GOTO_KEEPALIVE_MS;
        radio_time_wait_us(now * 1000UL);
        ms = (uint16_t)(ms - now);
        if (ms == 0)
            return true;
        radio_reply_t reply;
        radio_outcome_t outcome = radio_sample(0, &reply);
        if (outcome != RADIO_DONE) {
            radio_cmd_error(outcome);
            return false;
        }
    }
}

/* The arguments into *target; false after ERR. Its own frame, as step's: neither is on the stack while
 * GOTO fixes (the scanner's deepest path, scanner/locate.h). */
static bool parse(hostproto_args_t *args, radio_goto_t *target)
{
    uint32_t x, y, tolerance = GOTO_TOLERANCE_MILLI;
    bool present;
    if (!hostproto_arg_uint(args, GOTO_X_MAX, &x) || !hostproto_arg_uint(args, GOTO_Y_MAX, &y)
        || !hostproto_arg_optional_uint(args, GOTO_TOLERANCE_MAX_MILLI, &tolerance, &present)
        || !hostproto_args_end(args) || !radio_cmd_paired())
        return false;
    *target = (radio_goto_t){ (uint16_t)x, (uint16_t)y, (uint16_t)tolerance };
    return true;
}

/* GOTO_STEP; false after ERR RADIO. */
static __attribute__((noinline)) bool step(radio_goto_t *target, radio_goto_reply_t *answer)
{
    uint16_t retries;
    uint32_t t_us;
    radio_outcome_t outcome = radio_words(RADIO_MSG_GOTO_STEP, RADIO_MSG_GOTO_REPLY, &target->x_milli, answer,
                                          &retries, &t_us);
    if (outcome != RADIO_DONE)
        radio_cmd_error(outcome);
    return outcome == RADIO_DONE;
}

void goto_cmd(hostproto_args_t *args)
{
    radio_goto_t target;
    if (!parse(args, &target))
        return;
    for (uint8_t legs = 0;; legs++) {
        if (!locate_fix())
            return;
        radio_goto_reply_t answer = { RADIO_GOTO_NO_POSE, 0 };
        if (legs < GOTO_LEGS_MAX && !step(&target, &answer))
            return;
        if (answer.status == RADIO_GOTO_ARRIVED) {
            hostproto_begin_ok("GOTO");
            hostproto_put_lit(" legs=");
            hostproto_put_u32(legs);
            hostproto_end();
            return;
        }
        if (answer.status == RADIO_GOTO_NO_POSE) { /* or the legs are used up: no GOTO_STEP was sent */
            hostproto_error_P(PSTR("GOTO"), legs == GOTO_LEGS_MAX ? PSTR("legs-exhausted") : PSTR("no-pose"));
            return;
        }
        if (!keep_alive(answer.ms))
            return;
    }
}
