/*
 * The scanner <-> robot radio protocol, version RADIO_PROTO_VERSION (docs/radio-protocol.md has the
 * byte layouts and the rules). Pure logic, no hardware: both boards link it, and it builds on a host
 * compiler for unit tests.
 *
 * A message is one nRF24L01+ payload (<= 32 bytes, dynamic length):
 *
 *   header   [0] version  [1] type  [2..3] session (u16)  [4..5] sequence (u16)
 *   body     per type, fixed length
 *   trailer  [n-2..n-1] check: CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over
 *            sender address || receiver address || bytes [0, n-2)
 *
 * All multi-byte fields little-endian (LSByte first, like the chip's registers). The addresses are
 * the pair's radio addresses from the board file (BOARD_RADIO_*_ADDRESS_BYTES, LSByte first), so a
 * message only checks between the paired scanner and robot, in its direction. The chip's own CRC
 * guards against air corruption; this check guards the message structure against software faults,
 * stray senders and forged packets (it is not cryptographic).
 *
 * Freshness: requests carry (session, sequence); the robot accepts a request only if that pair is
 * newer (serial-number arithmetic, radio_proto_newer) than the last request it accepted, and
 * ignores old and replayed ones without answering. The session is the scanner's boot count (kept in
 * its EEPROM), so a scanner reset does not fall behind the robot's last accepted sequence. A reply
 * echoes the session and sequence of its request.
 */
#ifndef LEDLOC_RADIO_PROTO_H
#define LEDLOC_RADIO_PROTO_H

#include <stdbool.h>
#include <stdint.h>

#define RADIO_PROTO_VERSION 2u     /* what this code sends (replies: in their request's version) */
#define RADIO_PROTO_VERSION_MIN 1u /* the oldest it still reads: v1 replies have no `reset` byte */
#define RADIO_MAX_MESSAGE   32u /* one nRF24L01+ payload */
#define RADIO_MAX_SENSORS   8u  /* lit bits are one byte; raw levels have 8 slots */
#define RADIO_ADC_MAX       1023u   /* 10-bit ADC level */
#define RADIO_RAW_INVALID   0xFFFFu /* a raw/dark slot whose conversion failed */

/* Byte offsets. */
#define RADIO_OFF_VERSION 0u
#define RADIO_OFF_TYPE    1u
#define RADIO_OFF_SESSION 2u
#define RADIO_OFF_SEQ     4u
#define RADIO_HEADER_LEN  6u
#define RADIO_CHECK_LEN   2u

typedef enum {
    RADIO_MSG_SAMPLE_REQUEST = 0x01, /* scanner -> robot: sample the LDRs for this frame */
    RADIO_MSG_CALIBRATE = 0x02,      /* scanner -> robot: the floor is dark, take the dark reference */
    RADIO_MSG_SAMPLE_REPLY = 0x81,   /* robot -> scanner */
    RADIO_MSG_CAL_REPLY = 0x82,      /* robot -> scanner */
    /* Version 2 only (docs/radio-protocol.md "DRIVE"): */
    RADIO_MSG_DRIVE = 0x03,          /* scanner -> robot: drive the wheels for a while (ms 0: stop) */
    RADIO_MSG_DRIVE_REPLY = 0x83,    /* robot -> scanner: taken (echoes the session and sequence) */
} radio_msg_type_t;

/* Total lengths (header + body + check) in version 2; a version 1 reply lacks the `reset` byte. */
#define RADIO_LEN_SAMPLE_REQUEST (RADIO_HEADER_LEN + 2u + RADIO_CHECK_LEN)                 /* 10 */
#define RADIO_LEN_CALIBRATE      (RADIO_HEADER_LEN + 2u + RADIO_CHECK_LEN)                 /* 10 */
#define RADIO_LEN_SAMPLE_REPLY   (RADIO_HEADER_LEN + 6u + 2u * RADIO_MAX_SENSORS + RADIO_CHECK_LEN) /* 30 */
#define RADIO_LEN_CAL_REPLY      (RADIO_HEADER_LEN + 5u + 2u * RADIO_MAX_SENSORS + RADIO_CHECK_LEN) /* 29 */
#define RADIO_LEN_V1_REPLY_LESS  1u /* version 1 replies: 29 and 28 bytes */
#define RADIO_LEN_DRIVE          (RADIO_HEADER_LEN + 6u + RADIO_CHECK_LEN)                 /* 14 */
#define RADIO_LEN_DRIVE_REPLY    (RADIO_HEADER_LEN + RADIO_CHECK_LEN) /* 8: no body, the header says it all */

/* The robot's reset byte (replies, version 2): its MCUSR at its last start-up, ATmega328P §10.9.1
 * (bit 0 PORF power-on, 1 EXTRF external, 2 BORF brown-out, 3 WDRF watchdog). 0 in a v1 reply. */
#define RADIO_RESET_KNOWN 0x0Fu

/* Calibration state byte (SAMPLE_REPLY.cal, CAL_REPLY.cal). */
#define RADIO_CAL_CALIBRATED 0x01u /* dark references measured (CALIBRATE) since the robot's reset;
                                      otherwise the board model's dark level is the reference */
#define RADIO_CAL_STEP_SET 0x02u /* the lit step came from CALIBRATE, not the board default */
#define RADIO_CAL_KNOWN (RADIO_CAL_CALIBRATED | RADIO_CAL_STEP_SET)

typedef struct {
    uint16_t frame; /* the scanner's frame number, echoed in the reply */
} radio_sample_request_t;

typedef struct {
    uint16_t step; /* lit threshold: conductance above the dark reference's by step / 4096 / R_fixed
                      (Q12); 0 = the robot's board default (docs/radio-protocol.md "Calibration") */
} radio_calibrate_t;

typedef struct {
    uint16_t frame;                      /* echo of the request's frame */
    uint8_t cal;                         /* RADIO_CAL_* */
    uint8_t sensors;                     /* LDRs on the robot, 1..8 */
    uint8_t lit;                         /* bit k: LDR k saw light (k < sensors) */
    uint16_t raw[RADIO_MAX_SENSORS];     /* 0..1023, RADIO_RAW_INVALID; 0 past `sensors` */
    uint8_t reset;                       /* RADIO_RESET_KNOWN bits: the robot's last reset cause */
} radio_sample_reply_t;

typedef struct {
    uint8_t cal;                         /* RADIO_CAL_* after this calibration */
    uint8_t sensors;
    uint16_t step;                       /* the lit step in use (Q12 of 1 / R_fixed) */
    uint16_t dark[RADIO_MAX_SENSORS];    /* dark references: 0..1023, RADIO_RAW_INVALID; 0 past `sensors` */
    uint8_t reset;                       /* as in radio_sample_reply_t */
} radio_cal_reply_t;

/* DRIVE's wheel speeds: pulse offsets from the servos' neutral, µs, forward positive; any value is
 * valid on the air, the robot clamps them to its servos' full-speed offset (board file [robot.drive]). */
typedef struct {
    int16_t left_us;  /* the left wheel's pulse offset, forward positive */
    int16_t right_us; /* the right wheel's */
    uint16_t ms;      /* how long to drive; 0 = stop now */
} radio_drive_t;


typedef struct {
    uint8_t version; /* set by decode; encode writes it (1 or 2; 0 = RADIO_PROTO_VERSION) */
    uint8_t type;    /* radio_msg_type_t */
    uint16_t session;
    uint16_t seq;
    union {
        radio_sample_request_t sample_request;
        radio_calibrate_t calibrate;
        radio_sample_reply_t sample_reply;
        radio_cal_reply_t cal_reply;
        radio_drive_t drive; /* DRIVE_REPLY has no body */
    } u;
} radio_msg_t;

/* The pair a message travels between, as this board sees it. */
typedef struct {
    const uint8_t *self;  /* this board's radio address (LSByte first) */
    const uint8_t *peer;  /* the paired board's */
    uint8_t width;        /* address width in bytes (3..5) */
} radio_link_t;

typedef enum {
    RADIO_OK = 0,
    RADIO_ERR_LENGTH,  /* shorter than header + check, or not the length of its type */
    RADIO_ERR_CHECK,   /* integrity check failed (corrupt, or not from the paired peer) */
    RADIO_ERR_VERSION, /* a protocol version outside RADIO_PROTO_VERSION_MIN .. RADIO_PROTO_VERSION */
    RADIO_ERR_TYPE,    /* unknown type */
    RADIO_ERR_FIELD,   /* a field out of range (sensor count, level, padding, reserved bits) */
} radio_result_t;

/* CRC-16/CCITT-FALSE update: poly 0x1021, MSB first, no reflection ("123456789" -> 0x29B1 from
 * RADIO_CRC_INIT). */
#define RADIO_CRC_INIT 0xFFFFu
uint16_t radio_crc16(uint16_t crc, const uint8_t *data, uint8_t n);

/* The message's wire form in buf (RADIO_MAX_MESSAGE bytes), sent from link->self to link->peer.
 * Returns its length, or 0 if msg is not encodable (unknown type, field out of range). */
uint8_t radio_proto_encode(const radio_link_t *link, const radio_msg_t *msg, uint8_t *buf);

/* Parse and check a message received by link->self from link->peer. On RADIO_OK every field of *msg
 * is valid; on RADIO_ERR_VERSION / _TYPE / _FIELD the header fields are set (the check passed). */
radio_result_t radio_proto_decode(const radio_link_t *link, const uint8_t *buf, uint8_t len,
                                  radio_msg_t *msg);

/* True if (session, seq) comes after (last_session, last_seq): a different session counts if it is
 * ahead of the last one, the same session if seq is ahead of the last seq; "ahead" is by 1 .. 2^15 - 1
 * modulo 2^16 (RFC 1982 serial-number arithmetic), so both counters may wrap. */
bool radio_proto_newer(uint16_t session, uint16_t seq, uint16_t last_session, uint16_t last_seq);

/* A short name for reports ("ok", "length", "check", "version", "type", "field"). */
const char *radio_result_name_P(radio_result_t result);

#endif
