/* Host commands RADIO, SAMPLE, CAL, DRIVE, STOP; see radio_commands.h. */
#include "radio_commands.h"

#include "board.h"
#include "hostproto.h"
#include "locate.h"
#include "nrf24.h"
#include "radio.h"
#include "radio_time.h"
#include "recalibrate.h"

#include <stdbool.h>
#include <stddef.h>

static uint16_t frames_shown;

uint16_t radio_cmd_frame_shown(void)
{
    return ++frames_shown;
}

static void put_levels(const uint16_t *levels, uint8_t n)
{
    for (uint8_t k = 0; k < n; k++) {
        if (k > 0)
            hostproto_put_char(',');
        hostproto_put_u32(levels[k]);
    }
}

static void put_cost(uint16_t retries, uint32_t t_us)
{
    hostproto_put_lit(" retries=");
    hostproto_put_u32(retries);
    hostproto_put_lit(" t_us=");
    hostproto_put_u32(t_us);
}

/* The robot's last reset cause: its MCUSR flags at start-up (docs/radio-protocol.md). */
static void put_reset(uint8_t reset)
{
    hostproto_put_lit(" reset=");
    hostproto_put_hex8(reset);
}

void radio_cmd_error(radio_outcome_t outcome)
{
    if (outcome == RADIO_DEAD)
        hostproto_error("RADIO", "dead");
    else if (outcome == RADIO_UNPAIRED)
        hostproto_error("RADIO", "unpaired");
    else
        hostproto_error("RADIO", "no-reply");
}

/* Commands that talk to the robot refuse at once without a key: there is nothing they may send. */
bool radio_cmd_paired(void)
{
    if (radio_paired())
        return true;
    radio_cmd_error(RADIO_UNPAIRED);
    return false;
}

void radio_cmd_pair(hostproto_args_t *args)
{
    const char *token = hostproto_next_token(args);
    uint8_t key[RADIO_KEY_LEN];
    if (token != NULL && hostproto_parse_hex_bytes(token, key, RADIO_KEY_LEN) != HOSTPROTO_NUM_OK) {
        hostproto_error("ARG", "bad-number");
        return;
    }
    if (!hostproto_args_end(args))
        return;
    if (token != NULL)
        radio_pair(key);
    hostproto_begin_ok("PAIR"); /* the key is never echoed */
    hostproto_put_lit(" paired=");
    hostproto_put_u32(radio_paired());
    hostproto_put_lit(" resyncs=");
    hostproto_put_u32(radio_stats.resyncs);
    hostproto_end();
}

void radio_cmd_loc(hostproto_args_t *args)
{
    if (radio_cmd_paired())
        locate_cmd(args);
}

void radio_cmd_radio(hostproto_args_t *args)
{
    if (!hostproto_args_end(args))
        return;
    nrf24_err_t err;
    bool ok = radio_check(&err);
    hostproto_begin_ok("RADIO");
    if (ok) {
        hostproto_put_lit(" status=ok");
    } else {
        hostproto_put_lit(" status=dead reason=");
        hostproto_put_str_P(nrf24_err_name_P(err));
    }
    /* The board's settings, decimal literals of the generated header: one string made at compile time. */
    hostproto_put_lit(" channel=" HOSTPROTO_STR(BOARD_RADIO_CHANNEL) " rate=" HOSTPROTO_STR(BOARD_RADIO_DATA_RATE_KBPS)
                      " aw=" HOSTPROTO_STR(BOARD_RADIO_ADDRESS_WIDTH)
                      " arc=" HOSTPROTO_STR(BOARD_RADIO_AUTO_RETRANSMIT_COUNT)
                      " ard_us=" HOSTPROTO_STR(BOARD_RADIO_AUTO_RETRANSMIT_DELAY_US));
    hostproto_put_lit(" session=");
    hostproto_put_u32(radio_session());
    hostproto_put_lit(" exchanges=");
    hostproto_put_u32(radio_stats.exchanges);
    hostproto_put_lit(" failures=");
    hostproto_put_u32(radio_stats.failures);
    hostproto_put_lit(" retries=");
    hostproto_put_u32(radio_stats.retries);
    hostproto_put_lit(" rejected=");
    hostproto_put_u32(radio_stats.rejected);
    hostproto_end();
}

void radio_cmd_sample(hostproto_args_t *args)
{
    uint32_t frame = frames_shown;
    const char *token = hostproto_next_token(args);
    if (token != NULL) {
        hostproto_num_t r = hostproto_parse_uint(token, UINT16_MAX, &frame);
        if (r != HOSTPROTO_NUM_OK) {
            if (r == HOSTPROTO_NUM_BAD)
                hostproto_error("ARG", "bad-number");
            else
                hostproto_error("ARG", "out-of-range");
            return;
        }
    }
    if (!hostproto_args_end(args) || !radio_cmd_paired())
        return;

    radio_reply_t reply;
    radio_outcome_t outcome = radio_sample((uint16_t)frame, false, &reply);
    if (outcome != RADIO_DONE) {
        radio_cmd_error(outcome);
        return;
    }
    hostproto_begin_ok("SAMPLE");
    hostproto_put_lit(" frame=");
    hostproto_put_u32(reply.frame);
    hostproto_put_lit(" bits=");
    hostproto_put_hex8(reply.lit_bits);
    hostproto_put_lit(" raw=");
    put_levels(reply.raw, reply.sensors);
    put_cost(reply.retries, reply.t_us);
    hostproto_put_lit(" cal=");
    hostproto_put_u32(reply.cal);
    put_reset(reply.reset);
    hostproto_end();
}

void radio_cmd_cal(hostproto_args_t *args)
{
    uint32_t settle_ms = RADIO_CAL_SETTLE_MS;
    uint32_t step = 0;
    bool present;
    if (!hostproto_arg_optional_uint(args, RADIO_CAL_SETTLE_MAX_MS, &settle_ms, &present))
        return;
    if (present && !hostproto_arg_optional_uint(args, RADIO_CAL_STEP_MAX, &step, &present))
        return;
    if (!hostproto_args_end(args) || !radio_cmd_paired())
        return;

    radio_cal_t cal;
    radio_outcome_t outcome = recalibrate_dark(settle_ms, (uint16_t)step, &cal);
    if (outcome != RADIO_DONE) {
        radio_cmd_error(outcome);
        return;
    }
    hostproto_begin_ok("CAL");
    hostproto_put_lit(" dark=");
    put_levels(cal.dark, cal.sensors);
    hostproto_put_lit(" step=");
    hostproto_put_u32(cal.step);
    hostproto_put_lit(" cal=");
    hostproto_put_u32(cal.cal);
    put_cost(cal.retries, cal.t_us);
    put_reset(cal.reset);
    hostproto_end();
}

/* DRIVE's pulse widths: 0 .. twice neutral, so the offset sent is within +-neutral (the robot clamps it
 * to its servos' full-speed offset, board file [robot.drive]). */
#define DRIVE_NEUTRAL_US ((uint16_t)BOARD_DRIVE_NEUTRAL_US)
#define DRIVE_WIDTH_MAX_US (2UL * BOARD_DRIVE_NEUTRAL_US)

/* Send the drive; reply OK <name_P> retries= t_us=. */
static void drive_send(int16_t left_us, int16_t right_us, uint16_t ms, const char *name_P)
{
    uint16_t retries;
    uint32_t t_us;
    radio_drive_t drive = { left_us, right_us, ms };
    radio_goto_reply_t none;
    radio_outcome_t outcome = radio_words(RADIO_MSG_DRIVE, RADIO_MSG_DRIVE_REPLY, (const uint16_t *)&drive, &none,
                                          &retries, &t_us);
    if (outcome != RADIO_DONE) {
        radio_cmd_error(outcome);
        return;
    }
    hostproto_begin_ok_P(name_P);
    put_cost(retries, t_us);
    hostproto_end();
}

void radio_cmd_drive(hostproto_args_t *args)
{
    uint32_t v[3]; /* left, right, ms */
    for (uint8_t i = 0; i < 3; i++)
        if (!hostproto_arg_uint(args, i < 2 ? DRIVE_WIDTH_MAX_US : UINT16_MAX, &v[i]))
            return;
    if (hostproto_args_end(args))
        drive_send((int16_t)(v[0] - DRIVE_NEUTRAL_US), (int16_t)(v[1] - DRIVE_NEUTRAL_US), (uint16_t)v[2],
                   PSTR("DRIVE"));
}

void radio_cmd_stop(hostproto_args_t *args)
{
    if (hostproto_args_end(args))
        drive_send(0, 0, 0, PSTR("STOP")); /* neutral, 0 ms */
}

/* A SAMPLE at least this often. It is taken when the robot receives it, at the latest one radio budget
 * after it is sent, and the robot stops one servo frame early at worst (robot/servo.h): both must fit
 * the silence timeout. */
#define RADIO_KEEPALIVE_MS ((uint16_t)(BOARD_DRIVE_SILENCE_TIMEOUT_MS / 2u))
#define RADIO_KEEPALIVE_US ((uint32_t)RADIO_KEEPALIVE_MS * 1000UL)
_Static_assert(RADIO_KEEPALIVE_US + RADIO_ATTEMPTS * RADIO_REPLY_TIMEOUT_US + BOARD_DRIVE_FRAME_US
                   < (uint32_t)BOARD_DRIVE_SILENCE_TIMEOUT_MS * 1000UL,
               "the keepalive must reach the robot within its silence timeout");

bool radio_cmd_keep_alive(uint16_t ms)
{
    for (;;) {
        uint16_t now = ms < RADIO_KEEPALIVE_MS ? ms : RADIO_KEEPALIVE_MS;
        radio_time_wait_us(now * 1000UL);
        ms = (uint16_t)(ms - now);
        if (ms == 0)
            return true;
        radio_reply_t reply;
        radio_outcome_t outcome = radio_sample(0, false, &reply);
        if (outcome != RADIO_DONE) {
            radio_cmd_error(outcome);
            return false;
        }
    }
}
