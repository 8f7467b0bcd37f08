/* The robot's radio protocol handler; see link.h. "PS §x" = nRF24L01+ Product Specification v1.0. */
#include "link.h"

#include "board.h"
#include "decide.h"
#include "goto.h"
#include "ldr.h"
#include "nrf24.h"
#include "pairing.h"
#include "pose.h"
#include "radio_proto.h"
#include "servo.h"
#include "track.h"
#include "watchdog.h"

#include <stdbool.h>
#include <string.h>

#if !defined(BOARD_RADIO_SCANNER_ADDRESS_BYTES) || !defined(BOARD_RADIO_ROBOT_ADDRESS_BYTES)
#error "robot: the board's [radio] section must give scanner_address and robot_address"
#endif

static const uint8_t robot_address[] = BOARD_RADIO_ROBOT_ADDRESS_BYTES;
static const uint8_t scanner_address[] = BOARD_RADIO_SCANNER_ADDRESS_BYTES;
_Static_assert(sizeof robot_address == BOARD_RADIO_ADDRESS_WIDTH && sizeof scanner_address == BOARD_RADIO_ADDRESS_WIDTH,
               "robot: radio addresses must be address_width bytes");

/* Payloads read per link_service() call: a full RX FIFO plus what may arrive meanwhile. */
#define LINK_READS_PER_SERVICE (2u * NRF24_FIFO_DEPTH)

link_stats_t link_stats;

/* The robot's epoch: its pairing counter (common/pairing.h), advanced at every boot, so a request
 * recorded before a reset is for an older epoch and only ever gets an EPOCH_REPLY. Within the
 * epoch, the last request accepted: none yet, so the first one for this epoch is accepted whatever
 * its (session, sequence) — none for it can have been sent before this boot. */
static uint16_t epoch;
static bool have_last;
static uint16_t last_session;
static uint16_t last_seq;

void link_init(void)
{
    epoch = pairing_advance();
}

void link_pair(const uint8_t key[RADIO_KEY_LEN])
{
    pairing_store(key);
    link_init(); /* epoch 1 under the new key */
    have_last = false;
}

uint16_t link_epoch(void)
{
    return epoch;
}


nrf24_err_t link_start(void)
{
    /* The IRQ pin (INT0) signals received requests only; the robot's own transmissions are polled
     * (PS §9.1 CONFIG MASK_TX_DS, MASK_MAX_RT). */
    nrf24_err_t err = nrf24_init(robot_address, scanner_address, NRF24_IRQ_MASK_TX);
    if (err == NRF24_OK)
        nrf24_listen();
    return err;
}

/* Build the answer to an accepted request in *reply (header echoed). */
static void answer(const radio_msg_t *request, radio_msg_t *reply)
{
    memset(reply, 0, sizeof *reply);
    reply->session = request->session; /* the tag's context: the request answered */
    reply->seq = request->seq;
    uint8_t reset = watchdog_reset_flags();

    if (request->type == RADIO_MSG_SAMPLE_REQUEST || request->type == RADIO_MSG_DECIDE_REQUEST) {
        radio_sample_reply_t *r = &reply->u.sample_reply;
        uint16_t raw[LDR_COUNT];
        if (request->type == RADIO_MSG_DECIDE_REQUEST) {
            r->lit = decide_frame(raw); /* robot/decide.h: as soon as proven, by the hold at the latest */
        } else {
            ldr_sample(raw);
            r->lit = ldr_lit_bits(raw);
        }
        reply->type = RADIO_MSG_SAMPLE_REPLY;
        r->frame = request->u.sample_request.frame;
        r->cal = ldr_cal_state();
        r->sensors = LDR_COUNT;
        for (uint8_t k = 0; k < LDR_COUNT; k++)
            r->raw[k] = raw[k];
        r->reset = reset;
    } else if (request->type == RADIO_MSG_POINTS_LOW || request->type == RADIO_MSG_POINTS_HIGH) {
        pose_hold_points(request->type == RADIO_MSG_POINTS_HIGH, &request->u.points);
        reply->type = RADIO_MSG_POINTS_REPLY;
    } else if (request->type == RADIO_MSG_ESTIMATE) {
        pose_estimate(&request->u.estimate, &reply->u.estimate_reply);
        if (pose_last())
            track_acquire(pose_last()); /* a cold fix: tracking starts from it (robot/track.h) */
        reply->type = RADIO_MSG_ESTIMATE_REPLY;
    } else if (request->type == RADIO_MSG_DRIVE) {
        radio_drive_t d = request->u.drive;
        servo_drive(&d.left_us, &d.right_us, d.ms);
        pose_forget(); /* it moves: the estimate held is not where it will be */
        goto_forget();
        reply->type = RADIO_MSG_DRIVE_REPLY;
    } else if (request->type == RADIO_MSG_TRACK_STEP) {
        track_step(request->u.sample_request.frame, &reply->u.track_reply);
        reply->type = RADIO_MSG_TRACK_REPLY;
    } else if (request->type == RADIO_MSG_GOTO_STEP) {
        goto_step(&request->u.go, &reply->u.goto_reply);
        reply->type = RADIO_MSG_GOTO_REPLY;
    } else { /* RADIO_MSG_CALIBRATE */
        radio_cal_reply_t *r = &reply->u.cal_reply;
        ldr_calibrate(request->u.calibrate.step);
        reply->type = RADIO_MSG_CAL_REPLY;
        r->cal = ldr_cal_state();
        r->sensors = LDR_COUNT;
        r->step = ldr_step();
        for (uint8_t k = 0; k < LDR_COUNT; k++)
            r->dark[k] = ldr_dark(k);
        r->reset = reset;
    }
}

/* One received payload. Returns false if the radio stopped answering. */
static bool handle(const uint8_t *buf, uint8_t len, uint8_t pipe)
{
    radio_msg_t request, reply;
    if (!pairing_paired()) {
        link_stats.unpaired++; /* nothing can be checked without the key: refused, no answer */
        return true;
    }
    if (pipe != NRF24_PIPE_OWN || radio_proto_check(pairing_key_byte, buf, len, 0, 0) != RADIO_OK
        || radio_proto_parse_request(buf, len, &request) != RADIO_OK) {
        link_stats.rejected++;
        return true;
    }
    if (request.epoch != epoch) {
        /* Genuine, but for another epoch: recorded before a reset, or a scanner that has not heard
         * of it. Say which epoch is current, under the request's (session, seq); act on nothing. */
        link_stats.other_epoch++;
        memset(&reply, 0, sizeof reply);
        reply.type = RADIO_MSG_EPOCH_REPLY;
        reply.session = request.session;
        reply.seq = request.seq;
        reply.epoch = epoch;
    } else if (have_last && !radio_proto_newer(request.session, request.seq, last_session, last_seq)) {
        link_stats.stale++; /* old or replayed: no answer, no action */
        return true;
    } else {
        have_last = true;
        last_session = request.session;
        last_seq = request.seq;
        /* The scanner is there: a driving robot keeps going (robot/servo.h). Only here, for an
         * authentic, fresh request of this epoch: a forged, replayed or old-epoch one never does. */
        servo_heard();
        answer(&request, &reply);
    }

    uint8_t wire[RADIO_MAX_MESSAGE];
    uint8_t n = radio_proto_encode(pairing_key_byte, &reply, wire);

    /* PTX for one payload (nrf24_send leaves RX itself), then back to RX. If the reply is lost the
     * scanner asks again with a new sequence number, which is then fresh. */
    nrf24_err_t err = n ? nrf24_send(wire, n, NULL) : NRF24_ERR_ARG;
    nrf24_listen();
    if (err == NRF24_OK) {
        if (reply.type != RADIO_MSG_EPOCH_REPLY)
            link_stats.accepted++;
        return true;
    }
    link_stats.reply_lost++;
    return err == NRF24_ERR_MAX_RT || err == NRF24_ERR_ARG || nrf24_alive();
}

link_result_t link_service(void)
{
    uint8_t buf[NRF24_MAX_PAYLOAD];
    uint8_t len, pipe;
    bool any = false;

    for (uint8_t i = 0; i < LINK_READS_PER_SERVICE; i++) {
        nrf24_rx_t rx = nrf24_receive(buf, &len, &pipe);
        if (rx == NRF24_RX_NO_RESPONSE)
            return LINK_DEAD;
        if (rx == NRF24_RX_EMPTY) {
            /* PS §9.1 STATUS RX_DR note: clear RX_DR, then look at the FIFO again — a payload that
             * arrives after this clear raises RX_DR (and the IRQ pin) anew, so none is left behind. */
            (void)nrf24_write_reg(NRF24_STATUS, _BV(NRF24_RX_DR));
            if (!nrf24_rx_pending())
                return any ? LINK_HANDLED : LINK_IDLE;
            continue;
        }
        any = true;
        if (rx == NRF24_RX_OK && !handle(buf, len, pipe))
            return LINK_DEAD;
    }
    return LINK_MORE;
}
