/* Host command GOTO; see goto.h. */
#include "goto.h"

#include "board.h"
#include "frame.h"
#include "locate.h"
#include "progmem.h"
#include "radio.h"
#include "radio_commands.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define GOTO_MILLI 1000UL
#define GOTO_X_MAX ((FRAME_COLS - 1u) * GOTO_MILLI)
#define GOTO_Y_MAX ((FRAME_ROWS - 1u) * GOTO_MILLI)
_Static_assert(GOTO_X_MAX <= UINT16_MAX && GOTO_Y_MAX <= UINT16_MAX, "GOTO_STEP's coordinates are 16-bit");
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
        if (!radio_cmd_keep_alive(answer.ms))
            return;
    }
}
