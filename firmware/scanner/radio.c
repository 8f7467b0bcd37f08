/* The scanner's radio master; see radio.h. "PS §x" = nRF24L01+ Product Specification v1.0. */
#include "radio.h"

#include "board.h"
#include "frame_hold.h"
#include "nrf24.h"
#include "pairing.h"
#include "progmem.h"
#include "radio_proto.h"
#include "radio_time.h"
#include "watchdog.h"

#include <string.h>
#include <util/delay.h>

#if !defined(BOARD_RADIO_SCANNER_ADDRESS_BYTES) || !defined(BOARD_RADIO_ROBOT_ADDRESS_BYTES)
#error "scanner: the board's [radio] section must give scanner_address and robot_address"
#endif

/* In flash: copied to the stack only while the chip is configured (RAM is the scanner's scarcest). */
static const uint8_t scanner_address[] PROGMEM = BOARD_RADIO_SCANNER_ADDRESS_BYTES;
static const uint8_t robot_address[] PROGMEM = BOARD_RADIO_ROBOT_ADDRESS_BYTES;
_Static_assert(sizeof scanner_address == BOARD_RADIO_ADDRESS_WIDTH && sizeof robot_address == BOARD_RADIO_ADDRESS_WIDTH,
               "scanner: radio addresses must be address_width bytes");

_Static_assert(RADIO_ATTEMPTS >= 1 && RADIO_ATTEMPTS <= 255, "radio request_attempts must be 1..255");
/* An attempt must leave time to listen after the longest possible transmission of its request. */
_Static_assert(NRF24_TX_WORST_US < RADIO_REPLY_TIMEOUT_US,
               "radio reply_timeout_ms is shorter than one request's worst-case transmission (ARC, ARD)");

radio_stats_t radio_stats;

/* The session is the scanner's pairing counter (common/pairing.h), advanced at every boot and when
 * seq wraps, so no (session, seq) is ever used twice under one key: a reply recorded before checks
 * under none of the requests that follow. The robot's epoch is what its last EPOCH_REPLY said. */
static uint16_t session;
static uint16_t seq;
static uint16_t robot_epoch;
static bool up;
static nrf24_err_t last_err = NRF24_ERR_NO_RESPONSE;

static bool bring_up(void)
{
    /* The scanner has no IRQ line: every flag is polled, none drives the pin (PS §9.1 CONFIG). */
    uint8_t own[BOARD_RADIO_ADDRESS_WIDTH], peer[BOARD_RADIO_ADDRESS_WIDTH];
    memcpy_P(own, scanner_address, sizeof own);
    memcpy_P(peer, robot_address, sizeof peer);
    last_err = nrf24_init(own, peer, NRF24_IRQ_MASK_ALL);
    up = last_err == NRF24_OK;
    return up;
}

void radio_init(void)
{
    session = pairing_advance();
    radio_time_init();
    (void)bring_up();
}

bool radio_check(nrf24_err_t *err)
{
    if (up && !nrf24_alive()) {
        up = false;
        last_err = NRF24_ERR_VERIFY;
    }
    if (!up)
        (void)bring_up();
    if (err)
        *err = last_err;
    return up;
}

uint16_t radio_session(void)
{
    return session;
}

void radio_pair(const uint8_t key[RADIO_KEY_LEN])
{
    pairing_store(key);
    session = pairing_advance();
    seq = 0;
    robot_epoch = 0;
}

bool radio_paired(void)
{
    return pairing_paired();
}

/* One buffer for the request, the payloads received and the reply they are parsed into: the MAC,
 * the deepest stretch of the scanner's stack (LOC -> scan -> exchange -> SipHash), then runs with a
 * single 32-byte buffer live instead of two. */
typedef union {
    uint8_t wire[NRF24_MAX_PAYLOAD];
    radio_msg_t msg;
} radio_slot_t;
_Static_assert(NRF24_MAX_PAYLOAD >= RADIO_MAX_MESSAGE, "a message is one payload");

/* Parse an authentic payload in place: from a copy on this frame, which exists only now, after the
 * MAC (noinline: else the copy's room would be taken in the caller's frame, for the MAC too). */
static __attribute__((noinline)) radio_result_t parse_in_place(radio_slot_t *slot, uint8_t len, uint16_t s)
{
    uint8_t copy[RADIO_MAX_MESSAGE];
    memcpy(copy, slot->wire, len);
    radio_result_t r = radio_proto_parse_reply(copy, len, &slot->msg);
    slot->msg.session = session;
    slot->msg.seq = s;
    return r;
}

/* Decode the payload in the slot as the reply to one of this exchange's requests (seq first ..
 * current, newest first): its tag checks only under the (session, seq) it answers. */
static radio_result_t decode_reply(radio_slot_t *slot, uint8_t len, uint16_t first_seq)
{
    uint16_t s = seq;
    radio_result_t r;
    while ((r = radio_proto_check(pairing_key_byte, slot->wire, len, session, s)) == RADIO_ERR_TAG
           && s != first_seq)
        s--;
    return r == RADIO_OK ? parse_in_place(slot, len, s) : r;
}

/* How long an attempt listens for its reply: a DECIDE_REQUEST's comes when the robot has decided the
 * frame, at the latest after the hold and one more sample (robot/decide.h; a sample takes under half
 * a reply timeout, robot/ldr.c), so it listens the hold and a reply timeout longer. */
#define RADIO_DECIDE_LISTEN_US (FRAME_HOLD_US + RADIO_REPLY_TIMEOUT_US + RADIO_REPLY_TIMEOUT_US)

/* ... and polls for it every few display ticks (rev-a: a phase is 250 us, so every 1 ms), idle between:
 * a decision takes tens of ms, a poll every tick would only keep the CPU awake. */
#define RADIO_DECIDE_POLL_TICKS 4u

static uint32_t listen_us(uint8_t type)
{
    return type == RADIO_MSG_DECIDE_REQUEST ? RADIO_DECIDE_LISTEN_US : RADIO_REPLY_TIMEOUT_US;
}

/* Send *request (session and sequence filled in here) until a reply of reply_type that `accept`
 * takes arrives. *retries and *t_us as in radio.h. */
static radio_outcome_t exchange(radio_request_t *request, uint8_t reply_type, radio_slot_t *slot,
                                bool (*accept)(const radio_request_t *request, const radio_msg_t *reply),
                                uint16_t *retries, uint32_t *t_us)
{
    uint8_t *wire = slot->wire; /* a request is encoded anew every attempt */
    const radio_msg_t *reply = &slot->msg;
    radio_stopwatch_t sw;
    uint16_t tries = 0;
    bool resync = false;
    radio_outcome_t outcome = RADIO_NO_REPLY;

    radio_stats.exchanges++;
    radio_stopwatch_start(&sw);
    if (!pairing_paired()) {
        outcome = RADIO_UNPAIRED;
        goto done;
    }
    /* A chip that lost its configuration (its power-on reset ending after the boot-time bring-up, a
     * brown-out) reads back its reset values: configure it again. A few SPI bytes when all is well. */
    if (up && !nrf24_alive())
        up = false;
    if (!up && !bring_up()) {
        outcome = RADIO_DEAD;
        goto done;
    }
    (void)nrf24_command(NRF24_FLUSH_RX); /* nothing from before this exchange */

    uint16_t first_seq = (uint16_t)(seq + 1u);
    for (uint8_t attempt = 0; attempt < RADIO_ATTEMPTS; attempt++) {
        uint32_t attempt_start = radio_stopwatch_us(&sw);
        if (attempt > 0 && !resync) /* an attempt after an EPOCH_REPLY is no retry */
            tries++;
        resync = false;
        /* A frame shown for a hold already has settled: the attempts after that only sample it
         * (a lost decision is not waited for a second time). */
        if (request->type == RADIO_MSG_DECIDE_REQUEST && attempt_start >= FRAME_HOLD_US)
            request->type = RADIO_MSG_SAMPLE_REQUEST;
        if (++seq == 0) /* the sequence wrapped: a new session, never an old (session, seq) */
            session = pairing_advance();
        request->session = session;
        request->seq = seq;
        request->epoch = robot_epoch;
        uint8_t n = radio_proto_encode_request(pairing_key_byte, request, wire);
        if (n == 0) /* a request this code built wrongly: no point in retrying */
            break;

        uint8_t arc = 0;
        nrf24_err_t err = nrf24_send(wire, n, &arc);
        tries = (uint16_t)(tries + arc);
        if (err != NRF24_OK && err != NRF24_ERR_MAX_RT) {
            if (!nrf24_alive()) {
                up = false;
                last_err = err;
                outcome = RADIO_DEAD;
                goto done;
            }
            continue; /* a transmission that did not finish: next attempt */
        }

        nrf24_listen();
        while (radio_stopwatch_us(&sw) - attempt_start < listen_us(request->type)) {
            uint8_t len, pipe;
            nrf24_rx_t rx = nrf24_receive(wire, &len, &pipe);
            if (rx == NRF24_RX_EMPTY) {
                watchdog_kick(); /* waiting for the reply (scanner/main.c: the watchdog) */
                if (request->type == RADIO_MSG_DECIDE_REQUEST)
                    for (uint8_t tick = 0; tick < RADIO_DECIDE_POLL_TICKS; tick++)
                        radio_time_doze();
                else
                    _delay_us(RADIO_RX_POLL_US);
                continue;
            }
            if (rx == NRF24_RX_NO_RESPONSE) {
                nrf24_standby();
                up = false;
                last_err = NRF24_ERR_NO_RESPONSE;
                outcome = RADIO_DEAD;
                goto done;
            }
            if (rx == NRF24_RX_OK && pipe == NRF24_PIPE_OWN
                && decode_reply(slot, len, first_seq) == RADIO_OK) {
                if (reply->type == RADIO_MSG_EPOCH_REPLY) { /* the robot has reset: ask again at once */
                    robot_epoch = reply->epoch;
                    radio_stats.resyncs++;
                    resync = true;
                    break;
                }
                if (reply->type == reply_type && accept(request, reply)) {
                    nrf24_standby();
                    outcome = RADIO_DONE;
                    goto done;
                }
            }
            radio_stats.rejected++;
        }
        nrf24_standby();
    }

done:
    *retries = tries;
    *t_us = radio_stopwatch_us(&sw);
    radio_stats.retries += tries;
    if (outcome != RADIO_DONE)
        radio_stats.failures++;
    return outcome;
}

/* The robot's sensor count must be the board file's (when the scanner's header gives it). */
static bool sensors_expected(uint8_t sensors)
{
#if defined(BOARD_ROBOT_SENSOR_COUNT)
    return sensors == BOARD_ROBOT_SENSOR_COUNT;
#else
    return sensors >= 1;
#endif
}

static bool accept_sample(const radio_request_t *request, const radio_msg_t *reply)
{
    return reply->u.sample_reply.frame == request->value
           && sensors_expected(reply->u.sample_reply.sensors);
}

static bool accept_cal(const radio_request_t *request, const radio_msg_t *reply)
{
    (void)request;
    return sensors_expected(reply->u.cal_reply.sensors);
}

radio_outcome_t radio_sample(uint16_t frame, bool decide, radio_reply_t *out)
{
    radio_request_t request = { .type = decide ? RADIO_MSG_DECIDE_REQUEST : RADIO_MSG_SAMPLE_REQUEST,
                                .value = frame };
    radio_slot_t slot;
    memset(out, 0, sizeof *out);

    radio_outcome_t outcome = exchange(&request, RADIO_MSG_SAMPLE_REPLY, &slot, accept_sample,
                                       &out->retries, &out->t_us);
    if (outcome == RADIO_DONE) {
        const radio_sample_reply_t *r = &slot.msg.u.sample_reply;
        out->frame = r->frame;
        out->lit_bits = r->lit;
        out->sensors = r->sensors;
        out->cal = r->cal;
        out->reset = r->reset;
        memcpy(out->raw, r->raw, sizeof out->raw);
    }
    return outcome;
}

radio_outcome_t radio_calibrate(uint16_t step, radio_cal_t *out)
{
    radio_request_t request = { .type = RADIO_MSG_CALIBRATE, .value = step };
    radio_slot_t slot;
    memset(out, 0, sizeof *out);

    radio_outcome_t outcome = exchange(&request, RADIO_MSG_CAL_REPLY, &slot, accept_cal, &out->retries,
                                       &out->t_us);
    if (outcome == RADIO_DONE) {
        const radio_cal_reply_t *r = &slot.msg.u.cal_reply;
        out->cal = r->cal;
        out->sensors = r->sensors;
        out->step = r->step;
        out->reset = r->reset;
        memcpy(out->dark, r->dark, sizeof out->dark);
    }
    return outcome;
}

/* Any reply of the type asked for whose tag checks under one of this exchange's requests answers it
 * (DRIVE_REPLY and POINTS_REPLY have no body to compare). */
static bool accept_any(const radio_request_t *request, const radio_msg_t *reply)
{
    (void)request;
    (void)reply;
    return true;
}

radio_outcome_t radio_words(uint8_t type, uint8_t reply_type, const uint16_t words[3], radio_goto_reply_t *out,
                            uint16_t *retries, uint32_t *t_us)
{
    radio_request_t request = { .type = type };
    memcpy(&request.drive, words, sizeof request.drive); /* radio_goto_t is laid out alike (radio_proto.h) */
    radio_slot_t slot;
    radio_outcome_t outcome = exchange(&request, reply_type, &slot, accept_any, retries, t_us);
    *out = slot.msg.u.goto_reply; /* parsed replies are zeroed first: DRIVE_REPLY's is zeros */
    return outcome;
}

/* One exchange's retries and time added to a running total. */
static void add_cost(uint16_t *retries, uint32_t *t_us, uint16_t r, uint32_t t)
{
    *retries = (uint16_t)(*retries + r);
    *t_us += t;
}

radio_outcome_t radio_send_points(const radio_points_t points[2], uint16_t *retries, uint32_t *t_us)
{
    radio_outcome_t outcome = RADIO_DONE;
    for (uint8_t half = 0; half < 2u && outcome == RADIO_DONE; half++) {
        radio_request_t request = { .type = half ? RADIO_MSG_POINTS_HIGH : RADIO_MSG_POINTS_LOW,
                                    .points = &points[half] };
        radio_slot_t slot;
        uint16_t r;
        uint32_t t;
        outcome = exchange(&request, RADIO_MSG_POINTS_REPLY, &slot, accept_any, &r, &t);
        add_cost(retries, t_us, r, t);
    }
    return outcome;
}

radio_outcome_t radio_estimate(uint8_t estimator, uint8_t valid, radio_estimate_reply_t *out, uint16_t *retries,
                               uint32_t *t_us)
{
    radio_request_t request = { .type = RADIO_MSG_ESTIMATE, .value = (uint16_t)(estimator | (valid << 8)) };
    radio_slot_t slot;
    uint16_t r;
    uint32_t t;
    radio_outcome_t outcome = exchange(&request, RADIO_MSG_ESTIMATE_REPLY, &slot, accept_any, &r, &t);
    add_cost(retries, t_us, r, t);
    if (outcome == RADIO_DONE)
        *out = slot.msg.u.estimate_reply;
    return outcome;
}

radio_outcome_t radio_track(uint16_t value, radio_track_reply_t *out)
{
    radio_request_t request = { .type = RADIO_MSG_TRACK_STEP, .value = value };
    radio_slot_t slot;
    uint16_t retries;
    uint32_t t_us;
    radio_outcome_t outcome = exchange(&request, RADIO_MSG_TRACK_REPLY, &slot, accept_any, &retries, &t_us);
    *out = slot.msg.u.track_reply;
    return outcome;
}
