/*
 * The scanner <-> robot radio protocol, version RADIO_PROTO_VERSION (docs/radio-protocol.md has the
 * byte layouts, the rules and the threat model). Pure logic, no hardware: both boards link it, and it
 * builds on a host compiler for unit tests.
 *
 * A message is one nRF24L01+ payload (<= 32 bytes, dynamic length):
 *
 *   requests  [0] version  [1] type  [2..3] session  [4..5] sequence  [6..7] epoch  body  tag
 *   replies   [0] version  [1] type  body  tag
 *   tag       [n-8..n-1] SipHash-2-4 (common/siphash.h) under the pair's 128-bit key over
 *             context || bytes [0, n-8): a request's context is empty, a reply's the (session,
 *             sequence) of the request it answers, which the reply does not repeat on the air.
 *
 * All multi-byte fields little-endian (LSByte first, like the chip's registers). The key is the
 * pair's secret (common/pairing.h): nobody without it can make a message either board accepts, and
 * no message, old or new, checks under another pair's key.
 *
 * Freshness: requests carry (session, sequence) and the robot's epoch. The session is the scanner's
 * boot count and the epoch the robot's (both in EEPROM), so a request recorded before either board's
 * reset is stale after it. The robot answers a request for another epoch only with EPOCH_REPLY (its
 * current epoch; it acts on nothing), and within its epoch accepts a request only if its (session,
 * sequence) is newer (radio_proto_newer) than the last one it accepted. A reply checks only under
 * the (session, sequence) of a request the scanner has in flight, so an old reply never does.
 */
#ifndef LEDLOC_RADIO_PROTO_H
#define LEDLOC_RADIO_PROTO_H

#include "siphash.h"

#include <stdbool.h>
#include <stdint.h>

#define RADIO_PROTO_VERSION 3u /* the only version sent and read: 1 and 2 had no authentication */
#define RADIO_MAX_MESSAGE   32u /* one nRF24L01+ payload */
#define RADIO_MAX_SENSORS   8u  /* lit bits are one byte; raw levels have 8 slots */
#define RADIO_ADC_MAX       1023u   /* 10-bit ADC level */
#define RADIO_RAW_INVALID   0xFFFFu /* a raw/dark slot whose conversion failed */

/* Byte offsets. */
#define RADIO_OFF_VERSION 0u
#define RADIO_OFF_TYPE    1u
#define RADIO_OFF_SESSION 2u /* requests only */
#define RADIO_OFF_SEQ     4u
#define RADIO_OFF_EPOCH   6u
#define RADIO_REQUEST_HEADER_LEN 8u
#define RADIO_REPLY_HEADER_LEN   2u
#define RADIO_TAG_LEN     8u /* SIPHASH_TAG_LEN: the whole 64-bit SipHash-2-4 output */
#define RADIO_KEY_LEN     16u

typedef enum {
    RADIO_MSG_SAMPLE_REQUEST = 0x01, /* scanner -> robot: sample the LDRs for this frame */
    RADIO_MSG_CALIBRATE = 0x02,      /* scanner -> robot: the floor is dark, take the dark reference */
    RADIO_MSG_DRIVE = 0x03,          /* scanner -> robot: drive the wheels for a while (ms 0: stop) */
    RADIO_MSG_POINTS_LOW = 0x04,     /* scanner -> robot: the search's points of LDRs 0..3 */
    RADIO_MSG_POINTS_HIGH = 0x05,    /* scanner -> robot: ... of LDRs 4..7 */
    RADIO_MSG_ESTIMATE = 0x06,       /* scanner -> robot: estimate the pose from the points held */
    RADIO_MSG_GOTO_STEP = 0x07,      /* scanner -> robot: drive one leg toward a point of the floor */
    RADIO_MSG_TRACK_STEP = 0x08,     /* scanner -> robot: a tracking pattern is shown: sample, fix, say what next */
    RADIO_MSG_DECIDE_REQUEST = 0x09, /* scanner -> robot: a frame was just shown: decide it (SAMPLE_REPLY) */
    RADIO_MSG_SAMPLE_REPLY = 0x81,   /* robot -> scanner */
    RADIO_MSG_CAL_REPLY = 0x82,      /* robot -> scanner */
    RADIO_MSG_EPOCH_REPLY = 0x83,    /* robot -> scanner: the request was for another epoch; mine is */
    RADIO_MSG_DRIVE_REPLY = 0x84,    /* robot -> scanner: taken (no body; the tag says which request) */
    RADIO_MSG_POINTS_REPLY = 0x85,   /* robot -> scanner: points held (no body) */
    RADIO_MSG_ESTIMATE_REPLY = 0x86, /* robot -> scanner: the estimate */
    RADIO_MSG_GOTO_REPLY = 0x87,     /* robot -> scanner: the leg's time, or arrived, or no pose */
    RADIO_MSG_TRACK_REPLY = 0x88,    /* robot -> scanner: the tracked pose, its status, the next pattern */
} radio_msg_type_t;
#define RADIO_REPLY_BIT 0x80u /* set in every reply's type, clear in every request's */

/* Total lengths (header + body + tag). */
#define RADIO_LEN_SAMPLE_REQUEST (RADIO_REQUEST_HEADER_LEN + 2u + RADIO_TAG_LEN)                     /* 18 */
#define RADIO_LEN_CALIBRATE      (RADIO_REQUEST_HEADER_LEN + 2u + RADIO_TAG_LEN)                     /* 18 */
#define RADIO_LEN_DRIVE          (RADIO_REQUEST_HEADER_LEN + 6u + RADIO_TAG_LEN)                     /* 22 */
#define RADIO_LEN_SAMPLE_REPLY   (RADIO_REPLY_HEADER_LEN + 6u + 2u * RADIO_MAX_SENSORS + RADIO_TAG_LEN) /* 32 */
#define RADIO_LEN_CAL_REPLY      (RADIO_REPLY_HEADER_LEN + 5u + 2u * RADIO_MAX_SENSORS + RADIO_TAG_LEN) /* 31 */
#define RADIO_LEN_EPOCH_REPLY    (RADIO_REPLY_HEADER_LEN + 2u + RADIO_TAG_LEN)                       /* 12 */
#define RADIO_LEN_DRIVE_REPLY    (RADIO_REPLY_HEADER_LEN + RADIO_TAG_LEN)                            /* 10 */
#define RADIO_LEN_POINTS         (RADIO_REQUEST_HEADER_LEN + 2u * RADIO_POINTS_WORDS + RADIO_TAG_LEN) /* 32 */
#define RADIO_LEN_ESTIMATE       (RADIO_REQUEST_HEADER_LEN + 2u + RADIO_TAG_LEN)                     /* 18 */
#define RADIO_LEN_POINTS_REPLY   (RADIO_REPLY_HEADER_LEN + RADIO_TAG_LEN)                            /* 10 */
#define RADIO_LEN_ESTIMATE_REPLY (RADIO_REPLY_HEADER_LEN + 2u + 4u * RADIO_ESTIMATE_FLOATS + RADIO_TAG_LEN) /* 32 */
#define RADIO_LEN_GOTO_STEP      (RADIO_REQUEST_HEADER_LEN + 6u + RADIO_TAG_LEN)                     /* 22 */
#define RADIO_LEN_GOTO_REPLY     (RADIO_REPLY_HEADER_LEN + 3u + RADIO_TAG_LEN)                       /* 13 */
#define RADIO_LEN_TRACK_STEP     (RADIO_REQUEST_HEADER_LEN + 2u + RADIO_TAG_LEN)                     /* 18 */
#define RADIO_LEN_DECIDE_REQUEST (RADIO_REQUEST_HEADER_LEN + 2u + RADIO_TAG_LEN)                     /* 18 */
#define RADIO_LEN_TRACK_REPLY    (RADIO_REPLY_HEADER_LEN + 4u + 4u * RADIO_TRACK_FLOATS + RADIO_TAG_LEN) /* 26 */
/* POINTS: the estimator's input, exact (docs/radio-protocol.md "Points"). An LDR's point is the
 * centroid of the n LEDs it stands for, (sum_col / n, sum_row / n) in pitches; the LED rule sends its
 * one LED as n = 1. Two words per LDR: word 0 = sum_col | ((n - 1) & 0xF) << 12, word 1 = sum_row |
 * ((n - 1) >> 4) << 12, so 12-bit sums and 1 <= n <= 256 (the scanner's build rejects a floor where
 * that does not hold). POINTS_LOW carries LDRs 0..3, POINTS_HIGH 4..7 (zero words past the ring). */
#define RADIO_POINTS_PER_MESSAGE 4u
#define RADIO_POINTS_WORDS       (2u * RADIO_POINTS_PER_MESSAGE)
#define RADIO_POINT_SUM_BITS     12u
#define RADIO_POINT_SUM_MASK     0x0FFFu
#define RADIO_POINT_COUNT_MAX    256u

/* ESTIMATE's estimators (the value's low byte; its high byte: the LDRs whose points to use). */
#define RADIO_EST_CIRCLE3    0u
#define RADIO_EST_TWO_POINTS 1u
#define RADIO_EST_RIGID_FIT  2u
#define RADIO_EST_COUNT      3u
/* ESTIMATE_REPLY: status (bits 0..6) | has_heading (bit 7), used, then x, y, heading, radius and
 * residual as IEEE binary32 (both AVRs' float; estimate.h's est_result_t, bit for bit). */
#define RADIO_ESTIMATE_FLOATS      5u
#define RADIO_ESTIMATE_HAS_HEADING 0x80u

/* GOTO_STEP's coordinates: thousandths of a pitch (x along the columns, y along the rows, from LED
 * (0, 0), as LOC reports them). GOTO_REPLY's status: */
#define RADIO_GOTO_DRIVING 0u /* a leg started: the robot is at rest again `ms` from now */
#define RADIO_GOTO_ARRIVED 1u /* the last estimate is within the tolerance of the target: no leg */
#define RADIO_GOTO_NO_POSE 2u /* no estimate with a heading since the robot last moved or reset: no leg */
#define RADIO_GOTO_STATUS_COUNT 3u

/* TRACK_STEP's value: the pattern shown (RADIO_TRACK_PLANES of them, robot/track.h; RADIO_TRACK_NONE: none,
 * the robot only says what to show next) | the scanner's frame number's low byte << 8, by which the robot
 * knows a request sent again (its reply lost) from the next frame's. TRACK_REPLY's status: */
#define RADIO_TRACK_FIX     0u /* a new estimate from the tracking frames */
#define RADIO_TRACK_CHECKED 1u /* the last estimate moved on by odometry, a check frame agrees with it */
#define RADIO_TRACK_WARM    2u /* moved on by odometry only: not every pattern seen since the cold fix */
#define RADIO_TRACK_LOST    3u /* the frames contradict the track: it is dropped (the pose: the prediction) */
#define RADIO_TRACK_NO_POSE 4u /* no track (TRACK_STEP without a pattern shown): a cold fix is needed */
#define RADIO_TRACK_STATUS_COUNT 5u
#define RADIO_TRACK_CODE_PLANES 8u /* the patterns (common/track_pattern.h): columns and rows, four phases */
#define RADIO_TRACK_PLANES 10u     /* ... and a check pattern for each axis */
#define RADIO_TRACK_NONE 0xFFu     /* value: no pattern shown; next: no pattern to show, fix cold first */
#define RADIO_TRACK_FLOATS 3u      /* x, y, heading */

/* The context a reply's tag covers: its request's session and sequence. */
#define RADIO_CONTEXT_LEN 4u

/* The robot's reset byte (replies): its MCUSR at its last start-up, ATmega328P §10.9.1
 * (bit 0 PORF power-on, 1 EXTRF external, 2 BORF brown-out, 3 WDRF watchdog). */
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

/* GOTO_STEP: the target and how near is near enough, thousandths of a pitch (three words, laid out
 * as DRIVE's: the request encoder and the parser treat both bodies alike). */
typedef struct {
    uint16_t x_milli;
    uint16_t y_milli;
    uint16_t tolerance_milli;
} radio_goto_t;

typedef struct {
    uint8_t status; /* RADIO_GOTO_* */
    uint16_t ms;    /* DRIVING: from the reply until the wheels are at rest (robot/goto.h); else 0 */
} radio_goto_reply_t;

typedef struct {
    uint8_t status;       /* RADIO_TRACK_* */
    uint8_t next;         /* the pattern to show next, 0 .. RADIO_TRACK_PLANES - 1, or RADIO_TRACK_NONE */
    uint8_t used;         /* bit k: LDR k's point was in the fit (RADIO_TRACK_FIX), else 0 */
    uint8_t lit;          /* bit k: LDR k saw light in the frame shown (0 without one) */
    float x, y, heading_deg; /* the pose: pitches and degrees [0, 360), as ESTIMATE_REPLY's */
} radio_track_reply_t;

typedef struct {
    uint16_t word[RADIO_POINTS_WORDS]; /* four LDRs' points, as RADIO_POINTS_* says */
} radio_points_t;

typedef struct {
    uint8_t estimator; /* RADIO_EST_* */
    uint8_t valid;     /* bit k: use LDR k's point */
} radio_estimate_t;

typedef struct {
    uint8_t status;   /* the estimator's est_status_t (estimate.h); the scanner checks its range */
    bool has_heading;
    uint8_t used;     /* bit k: LDR k's point was used */
    float x, y, heading_deg, radius, residual;
} radio_estimate_reply_t;

typedef struct {
    uint8_t type;    /* radio_msg_type_t */
    uint16_t session; /* requests: on the air; replies: their request's (the tag's context) */
    uint16_t seq;
    uint16_t epoch;   /* requests: the robot's epoch they are for; EPOCH_REPLY: the robot's */
    union {
        radio_sample_request_t sample_request;
        radio_calibrate_t calibrate;
        radio_sample_reply_t sample_reply;
        radio_cal_reply_t cal_reply;
        radio_drive_t drive; /* DRIVE_REPLY and POINTS_REPLY have no body */
        radio_points_t points;
        radio_estimate_t estimate;
        radio_estimate_reply_t estimate_reply;
        radio_goto_t go;
        radio_goto_reply_t goto_reply;
        radio_track_reply_t track_reply;
    } u;
} radio_msg_t;

typedef enum {
    RADIO_OK = 0,
    RADIO_ERR_LENGTH,  /* shorter than header + tag, or not the length of its type */
    RADIO_ERR_TAG,     /* the tag does not check under the pair's key (forged, corrupt, replayed reply) */
    RADIO_ERR_VERSION, /* not RADIO_PROTO_VERSION */
    RADIO_ERR_TYPE,    /* unknown type */
    RADIO_ERR_FIELD,   /* a field out of range (sensor count, level, padding, reserved bits) */
} radio_result_t;

/* A request as the scanner builds it: SAMPLE_REQUEST's and DECIDE_REQUEST's value is the frame, CALIBRATE's the step,
 * ESTIMATE's the estimator | valid << 8, TRACK_STEP's the pattern | frame << 8; DRIVE's body is `drive`, GOTO_STEP's `go`, POINTS_*'s the words `points`
 * points at (the caller's: a request on the stack stays small on the exchange's deep path). */
typedef struct {
    uint8_t type;
    uint16_t session;
    uint16_t seq;
    uint16_t epoch;
    union {
        uint16_t value;
        radio_drive_t drive;
        radio_goto_t go;
        const radio_points_t *points;
    };
} radio_request_t;

/* The request's wire form in buf (RADIO_MAX_MESSAGE bytes), tagged under key. Returns its length, or
 * 0 if it is not a request type. (The scanner's only encoder: it never builds a radio_msg_t.) */
uint8_t radio_proto_encode_request(siphash_key_fn key, const radio_request_t *req, uint8_t *buf);

/* A reply's wire form in buf, tagged under key; its tag covers msg->session and msg->seq (its
 * request's), which are not sent. Returns its length, or 0 if msg is not an encodable reply (a
 * request type, unknown type, field out of range). (The robot's only encoder.) */
uint8_t radio_proto_encode(siphash_key_fn key, const radio_msg_t *msg, uint8_t *buf);

/* Is a received payload authentic: a length a message can have and a tag that checks under key?
 * (session, seq) is the request a reply may answer (its tag's context); ignored for a request. Only
 * RADIO_OK, RADIO_ERR_LENGTH or RADIO_ERR_TAG. Nothing else of a payload is read before this. */
radio_result_t radio_proto_check(siphash_key_fn key, const uint8_t *buf, uint8_t len, uint16_t session,
                                 uint16_t seq);

/* Parse a payload that radio_proto_check passed. On RADIO_OK every field of *msg is valid. Each role
 * parses only what it receives, so neither links the other's half (docs/flash-budget.md): the robot
 * requests (a reply type is RADIO_ERR_TYPE), the scanner replies (a request type is RADIO_ERR_TYPE;
 * a reply's session and seq are not on the air: the caller knows them, the ones it checked under). */
radio_result_t radio_proto_parse_request(const uint8_t *buf, uint8_t len, radio_msg_t *msg);
radio_result_t radio_proto_parse_reply(const uint8_t *buf, uint8_t len, radio_msg_t *msg);

/* True if (session, seq) comes after (last_session, last_seq): a different session counts if it is
 * ahead of the last one, the same session if seq is ahead of the last seq; "ahead" is by 1 .. 2^15 - 1
 * modulo 2^16 (RFC 1982 serial-number arithmetic), so both counters may wrap. */
bool radio_proto_newer(uint16_t session, uint16_t seq, uint16_t last_session, uint16_t last_seq);

/* One LDR's point in POINTS' two words (n = 1 .. RADIO_POINT_COUNT_MAX LEDs, sums <= 4095), and back. */
void radio_point_pack(uint16_t n, uint16_t sum_col, uint16_t sum_row, uint16_t word[2]);
void radio_point_unpack(const uint16_t word[2], uint16_t *n, uint16_t *sum_col, uint16_t *sum_row);

/* A short name for reports ("ok", "length", "tag", "version", "type", "field"). */
const char *radio_result_name_P(radio_result_t result);

#endif
