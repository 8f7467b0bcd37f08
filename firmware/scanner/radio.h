/*
 * The scanner as radio master (docs/radio-protocol.md): requests to the paired robot, replies back,
 * bounded in time and retried.
 *
 * One exchange (radio_sample, radio_calibrate) makes up to BOARD_RADIO_REQUEST_ATTEMPTS attempts.
 * An attempt sends the request with a new sequence number (nrf24_send: auto-ACK, up to ARC chip
 * retransmits), then listens for the reply; it ends at BOARD_RADIO_REPLY_TIMEOUT_MS after its start.
 * It listens even when the request got no ACK (MAX_RT): the robot may have received it and only the
 * ACK been lost. A reply counts if it passes the protocol checks, is of the expected type, and echoes
 * this exchange's session and one of its sequence numbers (and, for samples, the frame). So a whole
 * exchange takes at most attempts x reply timeout (80 ms on rev-a) plus a few µs, never longer.
 *
 * retries = the chip's retransmissions (OBSERVE_TX.ARC_CNT of every attempt) + the attempts after the
 * first. t_us = the exchange's duration, from the first request to the accepted reply.
 *
 * The display keeps refreshing throughout: nothing here disables interrupts, and the radio pins are
 * driven with single sbi/cbi instructions only (scanner/display.h).
 */
#ifndef LEDLOC_SCANNER_RADIO_H
#define LEDLOC_SCANNER_RADIO_H

#include "board.h"
#include "nrf24.h"
#include "radio_proto.h"

#include <stdbool.h>
#include <stdint.h>

#if !defined(BOARD_RADIO_REPLY_TIMEOUT_MS) || !defined(BOARD_RADIO_REQUEST_ATTEMPTS)
#error "scanner: the board's [radio] section must give reply_timeout_ms and request_attempts"
#endif

#define RADIO_REPLY_TIMEOUT_US ((unsigned long)BOARD_RADIO_REPLY_TIMEOUT_MS * 1000UL)
#define RADIO_ATTEMPTS BOARD_RADIO_REQUEST_ATTEMPTS
/* STATUS is polled this often while a reply is awaited. */
#define RADIO_RX_POLL_US 20u

typedef enum {
    RADIO_DONE = 0, /* the reply arrived */
    RADIO_DEAD,     /* the radio chip does not answer (missing, unpowered, broken) */
    RADIO_NO_REPLY, /* no valid reply within the bounded attempts */
    RADIO_UNPAIRED, /* no key (host PAIR): nothing is sent */
} radio_outcome_t;

typedef struct {
    uint16_t frame;                  /* echoed frame number */
    uint8_t lit_bits;                /* bit k: LDR k saw light */
    uint8_t sensors;                 /* LDRs reported */
    uint8_t cal;                     /* RADIO_CAL_* of the robot */
    uint8_t reset;                   /* the robot's last reset cause (RADIO_RESET_KNOWN bits) */
    uint16_t raw[RADIO_MAX_SENSORS]; /* levels 0..1023 (RADIO_RAW_INVALID: conversion failed) */
    uint16_t retries;
    uint32_t t_us;
} radio_reply_t;

typedef struct {
    uint8_t cal;
    uint8_t reset;                    /* the robot's last reset cause (RADIO_RESET_KNOWN bits) */
    uint8_t sensors;
    uint16_t step;                    /* the lit step (Q12), as the robot now uses it */
    uint16_t dark[RADIO_MAX_SENSORS]; /* dark references */
    uint16_t retries;
    uint32_t t_us;
} radio_cal_t;

/* Boot: the session number (EEPROM boot counter), the stopwatch, one try to bring the radio up
 * (no wait if it does not answer; radio_check and every exchange try again). Interrupts may be on. */
void radio_init(void);

/* Is the radio up? Brings it up if it was not (a few SPI bytes when nothing answers, ~2 ms when it
 * does), else verifies it by read-back. *err: the last failure (NRF24_OK when up). */
bool radio_check(nrf24_err_t *err);

/* Ask the robot to sample its LDRs for `frame` (the frame on display now): at once (SAMPLE_REQUEST),
 * or decide: the frame was just shown, the robot answers when its samples prove every LDR's answer,
 * by the frame hold at the latest (DECIDE_REQUEST, robot/decide.h). */
radio_outcome_t radio_sample(uint16_t frame, bool decide, radio_reply_t *reply);

/* Ask the robot to take its dark reference now (the floor must be dark and settled).
 * step: the lit threshold's conductance step (Q12 of 1 / R_fixed), 0 = the robot's board default. */
radio_outcome_t radio_calibrate(uint16_t step, radio_cal_t *cal);

/* The two requests of three words: DRIVE (left, right, ms: drive for ms with these pulse offsets,
 * docs/radio-protocol.md "DRIVE") and GOTO_STEP (x, y, tolerance: the robot plans and starts one leg
 * toward the target from its last estimate, robot/goto.h). *out: GOTO_REPLY's answer (status, the leg's
 * time until the robot is at rest); zeros for DRIVE_REPLY, which has no body. */
radio_outcome_t radio_words(uint8_t type, uint8_t reply_type, const uint16_t words[3], radio_goto_reply_t *out,
                            uint16_t *retries, uint32_t *t_us);

/* The estimators run on the robot (robot/pose.h). radio_send_points: POINTS_LOW and POINTS_HIGH
 * (points[0]: LDRs 0..3, points[1]: 4..7), the robot holds them; radio_estimate: ESTIMATE with an
 * estimator (RADIO_EST_*) over the held points of the LDRs in valid, *out the robot's result (its
 * status unchecked: the caller's). Both add their retries and time to *retries and *t_us. */
radio_outcome_t radio_send_points(const radio_points_t points[2], uint16_t *retries, uint32_t *t_us);
radio_outcome_t radio_estimate(uint8_t estimator, uint8_t valid, radio_estimate_reply_t *out, uint16_t *retries,
                               uint32_t *t_us);

/* TRACK_STEP with value (the pattern shown | the frame's number << 8, radio_proto.h): the robot samples,
 * fixes or checks its track and says what to show next (robot/track.h); *out its reply. */
radio_outcome_t radio_track(uint16_t value, radio_track_reply_t *out);

uint16_t radio_session(void);

/* Host PAIR: store the pair's new key (common/pairing.h) and start over at session 1. */
void radio_pair(const uint8_t key[RADIO_KEY_LEN]);
bool radio_paired(void);

typedef struct {
    uint32_t exchanges; /* radio_sample / radio_calibrate calls */
    uint32_t failures;  /* ... that ended RADIO_DEAD or RADIO_NO_REPLY */
    uint32_t retries;   /* sum of the exchanges' retries */
    uint32_t rejected;  /* received payloads that failed the checks or belonged to nothing pending */
    uint32_t resyncs;   /* EPOCH_REPLYs taken: the robot had reset since the last exchange */
} radio_stats_t;
extern radio_stats_t radio_stats;

#endif
