/* The radio protocol's wire format; see radio_proto.h and docs/radio-protocol.md. No hardware
 * access: builds for the AVR and on a host (unit tests). */
#include "radio_proto.h"

#include "progmem.h"
#include "siphash.h"

#include <stddef.h>
#include <string.h>

#define BITS_PER_BYTE 8u
#define BYTE_MASK 0xFFu
#define SERIAL_HALF 0x8000u /* serial-number arithmetic on 16 bits: "ahead" is 1 .. 2^15 - 1 */

/* Body offsets. Requests: one u16 after the header. */
#define OFF_REQ_VALUE RADIO_REQUEST_HEADER_LEN
/* Replies */
#define OFF_REPLY_BODY RADIO_REPLY_HEADER_LEN
/* SAMPLE_REPLY */
#define OFF_SR_FRAME   (OFF_REPLY_BODY + 0u)
#define OFF_SR_CAL     (OFF_REPLY_BODY + 2u)
#define OFF_SR_SENSORS (OFF_REPLY_BODY + 3u)
#define OFF_SR_LIT     (OFF_REPLY_BODY + 4u)
#define OFF_SR_RAW     (OFF_REPLY_BODY + 5u)
#define OFF_SR_RESET   (OFF_SR_RAW + 2u * RADIO_MAX_SENSORS)
/* CAL_REPLY */
#define OFF_CR_CAL     (OFF_REPLY_BODY + 0u)
#define OFF_CR_SENSORS (OFF_REPLY_BODY + 1u)
#define OFF_CR_STEP    (OFF_REPLY_BODY + 2u)
#define OFF_CR_DARK    (OFF_REPLY_BODY + 4u)
#define OFF_CR_RESET   (OFF_CR_DARK + 2u * RADIO_MAX_SENSORS)
/* EPOCH_REPLY */
#define OFF_ER_EPOCH   (OFF_REPLY_BODY + 0u)

/* ESTIMATE_REPLY */
#define OFF_EST_STATUS (OFF_REPLY_BODY + 0u)
#define OFF_EST_USED   (OFF_REPLY_BODY + 1u)
#define OFF_EST_FLOATS (OFF_REPLY_BODY + 2u)

/* DRIVE: left, right (i16), ms (u16), in that order, after the request header; DRIVE_REPLY: no body.
 * GOTO_STEP: x, y, tolerance (u16), laid out alike. */
#define OFF_DR_FIELDS OFF_REQ_VALUE
#define DR_FIELDS 3u
/* GOTO_REPLY */
#define OFF_GR_STATUS (OFF_REPLY_BODY + 0u)
#define OFF_GR_MS     (OFF_REPLY_BODY + 1u)

_Static_assert(RADIO_LEN_DRIVE == OFF_DR_FIELDS + 2u * DR_FIELDS + RADIO_TAG_LEN, "layout");
_Static_assert(sizeof(radio_drive_t) == 2u * DR_FIELDS, "radio_drive_t: three 16-bit fields, no padding");
_Static_assert(RADIO_LEN_GOTO_STEP == RADIO_LEN_DRIVE && sizeof(radio_goto_t) == sizeof(radio_drive_t),
               "GOTO_STEP's body is laid out as DRIVE's: three 16-bit fields");
_Static_assert(RADIO_LEN_GOTO_REPLY == OFF_GR_MS + 2u + RADIO_TAG_LEN, "layout");
/* TRACK_REPLY: status, next, used, lit, then x, y, heading as IEEE binary32 (ESTIMATE_REPLY's) */
#define OFF_TR_STATUS (OFF_REPLY_BODY + 0u)
#define OFF_TR_NEXT   (OFF_REPLY_BODY + 1u)
#define OFF_TR_USED   (OFF_REPLY_BODY + 2u)
#define OFF_TR_LIT    (OFF_REPLY_BODY + 3u)
#define OFF_TR_FLOATS (OFF_REPLY_BODY + 4u)
_Static_assert(RADIO_LEN_TRACK_REPLY == OFF_TR_FLOATS + 4u * RADIO_TRACK_FLOATS + RADIO_TAG_LEN, "layout");
_Static_assert(offsetof(radio_track_reply_t, heading_deg) - offsetof(radio_track_reply_t, x)
                   == 4u * (RADIO_TRACK_FLOATS - 1u),
               "TRACK_REPLY's floats are consecutive in radio_track_reply_t");
_Static_assert(RADIO_LEN_SAMPLE_REPLY == OFF_SR_RESET + 1u + RADIO_TAG_LEN, "layout");
_Static_assert(RADIO_LEN_CAL_REPLY == OFF_CR_RESET + 1u + RADIO_TAG_LEN, "layout");
_Static_assert(RADIO_LEN_SAMPLE_REPLY <= RADIO_MAX_MESSAGE && RADIO_LEN_CAL_REPLY <= RADIO_MAX_MESSAGE,
               "a message must fit one nRF24L01+ payload (32 bytes)");
_Static_assert(RADIO_LEN_POINTS <= RADIO_MAX_MESSAGE && RADIO_LEN_ESTIMATE_REPLY <= RADIO_MAX_MESSAGE,
               "a message must fit one nRF24L01+ payload (32 bytes)");
_Static_assert(sizeof(float) == 4u, "ESTIMATE_REPLY's numbers are IEEE binary32");
/* The reply parser copies the levels' and the floats' bytes as they are: the wire's order is the AVR's
 * (and the host's that runs the unit tests). */
_Static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the radio's fields are little-endian, as this CPU");
_Static_assert(offsetof(radio_estimate_reply_t, residual) - offsetof(radio_estimate_reply_t, x)
                   == 4u * (RADIO_ESTIMATE_FLOATS - 1u),
               "ESTIMATE_REPLY's floats are consecutive in radio_estimate_reply_t");
_Static_assert(RADIO_TAG_LEN == SIPHASH_TAG_LEN && RADIO_KEY_LEN == SIPHASH_KEY_LEN, "SipHash-2-4's sizes");

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & BYTE_MASK);
    p[1] = (uint8_t)(v >> BITS_PER_BYTE);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (uint16_t)((uint16_t)p[1] << BITS_PER_BYTE));
}

/* Each type's length, by its number: requests 1..RADIO_TYPES, replies the same numbers with
 * RADIO_REPLY_BIT set (most are their request's; 0x83 is EPOCH_REPLY, DRIVE's is 0x84; DECIDE_REQUEST
 * is answered by a SAMPLE_REPLY: 0x89 is no type). */
#define RADIO_TYPES 9u
static const uint8_t lengths[2][RADIO_TYPES] PROGMEM = {
    { RADIO_LEN_SAMPLE_REQUEST, RADIO_LEN_CALIBRATE, RADIO_LEN_DRIVE, RADIO_LEN_POINTS, RADIO_LEN_POINTS,
      RADIO_LEN_ESTIMATE, RADIO_LEN_GOTO_STEP, RADIO_LEN_TRACK_STEP, RADIO_LEN_DECIDE_REQUEST },
    { RADIO_LEN_SAMPLE_REPLY, RADIO_LEN_CAL_REPLY, RADIO_LEN_EPOCH_REPLY, RADIO_LEN_DRIVE_REPLY,
      RADIO_LEN_POINTS_REPLY, RADIO_LEN_ESTIMATE_REPLY, RADIO_LEN_GOTO_REPLY, RADIO_LEN_TRACK_REPLY, 0u },
};
_Static_assert(RADIO_MSG_DECIDE_REQUEST == RADIO_TYPES && RADIO_MSG_TRACK_REPLY == (RADIO_REPLY_BIT | 8u)
                   && RADIO_MSG_EPOCH_REPLY == (RADIO_REPLY_BIT | 3u)
                   && RADIO_MSG_DRIVE_REPLY == (RADIO_REPLY_BIT | 4u),
               "the length table's order is the types' numbers");

static uint8_t length_of(uint8_t type)
{
    uint8_t n = (uint8_t)(type & (uint8_t)~RADIO_REPLY_BIT);
    return n >= 1u && n <= RADIO_TYPES ? pgm_read_byte(&lengths[type >> 7][n - 1u]) : 0u;
}

static bool is_request(uint8_t type)
{
    return !(type & RADIO_REPLY_BIT) && length_of(type) != 0;
}

/* The tag of bytes [0, n) of a message: a reply's covers its request's (session, seq) first. */
static void tag_of(siphash_key_fn key, uint16_t session, uint16_t seq, const uint8_t *buf, uint8_t n,
                   uint8_t *tag)
{
    uint8_t context[RADIO_CONTEXT_LEN];
    put_u16(&context[0], session);
    put_u16(&context[2], seq);
    siphash24(key, context, is_request(buf[RADIO_OFF_TYPE]) ? 0u : RADIO_CONTEXT_LEN, buf, n, tag);
}

/* Sensor levels: n valid slots (0..1023 or RADIO_RAW_INVALID), the rest 0. */
static bool levels_valid(const uint16_t *levels, uint8_t sensors)
{
    for (uint8_t k = 0; k < RADIO_MAX_SENSORS; k++) {
        uint16_t v = levels[k];
        if (k < sensors ? (v > RADIO_ADC_MAX && v != RADIO_RAW_INVALID) : v != 0)
            return false;
    }
    return true;
}

static bool sensors_valid(uint8_t sensors)
{
    return sensors >= 1 && sensors <= RADIO_MAX_SENSORS;
}

/* Bits of the sensors that exist. */
static uint8_t sensor_mask(uint8_t sensors)
{
    return sensors >= RADIO_MAX_SENSORS ? (uint8_t)BYTE_MASK : (uint8_t)((1u << sensors) - 1u);
}


/* A reply's body: every field in its range (requests' bodies are any values: the robot clamps DRIVE's
 * and judges the points, estimators and targets itself, robot/pose.h, robot/goto.h). */
static bool reply_valid(const radio_msg_t *msg)
{
    switch (msg->type) {
    case RADIO_MSG_SAMPLE_REPLY: {
        const radio_sample_reply_t *r = &msg->u.sample_reply;
        return sensors_valid(r->sensors) && !(r->cal & (uint8_t)~RADIO_CAL_KNOWN)
               && !(r->reset & (uint8_t)~RADIO_RESET_KNOWN)
               && !(r->lit & (uint8_t)~sensor_mask(r->sensors)) && levels_valid(r->raw, r->sensors);
    }
    case RADIO_MSG_CAL_REPLY: {
        const radio_cal_reply_t *r = &msg->u.cal_reply;
        return sensors_valid(r->sensors) && !(r->cal & (uint8_t)~RADIO_CAL_KNOWN)
               && !(r->reset & (uint8_t)~RADIO_RESET_KNOWN) && levels_valid(r->dark, r->sensors);
    }
    case RADIO_MSG_GOTO_REPLY:
        return msg->u.goto_reply.status < RADIO_GOTO_STATUS_COUNT;
    case RADIO_MSG_TRACK_REPLY: {
        const radio_track_reply_t *r = &msg->u.track_reply;
        return r->status < RADIO_TRACK_STATUS_COUNT && (r->next < RADIO_TRACK_PLANES || r->next == RADIO_TRACK_NONE);
    }
    default: /* EPOCH_REPLY, DRIVE_REPLY, POINTS_REPLY; ESTIMATE_REPLY: the scanner judges its status
              * (scanner/radio.c) */
        return true;
    }
}

/* Write the tag after bytes [0, len - RADIO_TAG_LEN) of buf; returns len. */
static uint8_t seal(siphash_key_fn key, uint16_t session, uint16_t seq, uint8_t *buf, uint8_t len)
{
    uint8_t n = (uint8_t)(len - RADIO_TAG_LEN);
    tag_of(key, session, seq, buf, n, &buf[n]);
    return len;
}

uint8_t radio_proto_encode_request(siphash_key_fn key, const radio_request_t *req, uint8_t *buf)
{
    if (!is_request(req->type))
        return 0;
    buf[RADIO_OFF_VERSION] = RADIO_PROTO_VERSION;
    buf[RADIO_OFF_TYPE] = req->type;
    put_u16(&buf[RADIO_OFF_SESSION], req->session);
    put_u16(&buf[RADIO_OFF_SEQ], req->seq);
    put_u16(&buf[RADIO_OFF_EPOCH], req->epoch);
    uint8_t len = length_of(req->type);
    /* The body's words: POINTS' eight, DRIVE's and GOTO_STEP's three (left, right, ms; x, y,
     * tolerance; a signed and an unsigned type of one size may alias, C11 §6.5 p7), the other requests'
     * one value the union's first word. */
    const uint16_t *words = (req->type == RADIO_MSG_POINTS_LOW || req->type == RADIO_MSG_POINTS_HIGH)
                                ? req->points->word
                                : (const uint16_t *)&req->drive;
    for (uint8_t k = 0; OFF_REQ_VALUE + 2u * k < (uint8_t)(len - RADIO_TAG_LEN); k++)
        put_u16(&buf[OFF_REQ_VALUE + 2u * k], words[k]);
    return seal(key, 0, 0, buf, len);
}

uint8_t radio_proto_encode(siphash_key_fn key, const radio_msg_t *msg, uint8_t *buf)
{
    uint8_t len = length_of(msg->type);
    if (len == 0 || is_request(msg->type) || !reply_valid(msg))
        return 0;

    memset(buf, 0, len);
    buf[RADIO_OFF_VERSION] = RADIO_PROTO_VERSION;
    buf[RADIO_OFF_TYPE] = msg->type;

    switch (msg->type) {
    case RADIO_MSG_SAMPLE_REPLY: {
        const radio_sample_reply_t *r = &msg->u.sample_reply;
        put_u16(&buf[OFF_SR_FRAME], r->frame);
        buf[OFF_SR_CAL] = r->cal;
        buf[OFF_SR_SENSORS] = r->sensors;
        buf[OFF_SR_LIT] = r->lit;
        for (uint8_t k = 0; k < RADIO_MAX_SENSORS; k++)
            put_u16(&buf[OFF_SR_RAW + 2u * k], r->raw[k]);
        buf[OFF_SR_RESET] = r->reset;
        break;
    }
    case RADIO_MSG_CAL_REPLY: {
        const radio_cal_reply_t *r = &msg->u.cal_reply;
        buf[OFF_CR_CAL] = r->cal;
        buf[OFF_CR_SENSORS] = r->sensors;
        put_u16(&buf[OFF_CR_STEP], r->step);
        for (uint8_t k = 0; k < RADIO_MAX_SENSORS; k++)
            put_u16(&buf[OFF_CR_DARK + 2u * k], r->dark[k]);
        buf[OFF_CR_RESET] = r->reset;
        break;
    }
    case RADIO_MSG_EPOCH_REPLY:
        put_u16(&buf[OFF_ER_EPOCH], msg->epoch);
        break;
    case RADIO_MSG_ESTIMATE_REPLY: {
        const radio_estimate_reply_t *r = &msg->u.estimate_reply;
        buf[OFF_EST_STATUS] = (uint8_t)(r->status | (r->has_heading ? RADIO_ESTIMATE_HAS_HEADING : 0u));
        buf[OFF_EST_USED] = r->used;
        memcpy(&buf[OFF_EST_FLOATS], &r->x, 4u * RADIO_ESTIMATE_FLOATS); /* both ends little-endian */
        break;
    }
    case RADIO_MSG_GOTO_REPLY:
        buf[OFF_GR_STATUS] = msg->u.goto_reply.status;
        put_u16(&buf[OFF_GR_MS], msg->u.goto_reply.ms);
        break;
    case RADIO_MSG_TRACK_REPLY: {
        const radio_track_reply_t *r = &msg->u.track_reply;
        buf[OFF_TR_STATUS] = r->status;
        buf[OFF_TR_NEXT] = r->next;
        buf[OFF_TR_USED] = r->used;
        buf[OFF_TR_LIT] = r->lit;
        memcpy(&buf[OFF_TR_FLOATS], &r->x, 4u * RADIO_TRACK_FLOATS);
        break;
    }
    default: /* RADIO_MSG_DRIVE_REPLY, RADIO_MSG_POINTS_REPLY: no body */
        break;
    }
    return seal(key, msg->session, msg->seq, buf, len);
}

radio_result_t radio_proto_check(siphash_key_fn key, const uint8_t *buf, uint8_t len, uint16_t session,
                                 uint16_t seq)
{
    if (len < RADIO_REPLY_HEADER_LEN + RADIO_TAG_LEN || len > RADIO_MAX_MESSAGE)
        return RADIO_ERR_LENGTH;
    /* Every byte of the tag is compared (no early exit), so the time taken tells nothing about how
     * much of a guess was right. */
    uint8_t n = (uint8_t)(len - RADIO_TAG_LEN);
    uint8_t tag[RADIO_TAG_LEN];
    tag_of(key, session, seq, buf, n, tag);
    uint8_t diff = 0;
    for (uint8_t i = 0; i < RADIO_TAG_LEN; i++)
        diff |= (uint8_t)(tag[i] ^ buf[n + i]);
    return diff ? RADIO_ERR_TAG : RADIO_OK;
}

/* The header of a payload to parse as a request (reply false) or a reply (true); RADIO_OK if the
 * version, the type (of that direction) and its length are right. */
static radio_result_t parse_header(const uint8_t *buf, uint8_t len, radio_msg_t *msg, bool reply)
{
    memset(msg, 0, sizeof *msg);
    msg->type = buf[RADIO_OFF_TYPE];
    if (buf[RADIO_OFF_VERSION] != RADIO_PROTO_VERSION)
        return RADIO_ERR_VERSION;
    uint8_t expected = length_of(msg->type);
    if (expected == 0 || ((msg->type & RADIO_REPLY_BIT) != 0) != reply) /* a type of the other direction */
        return RADIO_ERR_TYPE;
    return len == expected ? RADIO_OK : RADIO_ERR_LENGTH;
}

radio_result_t radio_proto_parse_request(const uint8_t *buf, uint8_t len, radio_msg_t *msg)
{
    radio_result_t r = parse_header(buf, len, msg, false);
    if (r != RADIO_OK)
        return r;
    msg->session = get_u16(&buf[RADIO_OFF_SESSION]);
    msg->seq = get_u16(&buf[RADIO_OFF_SEQ]);
    msg->epoch = get_u16(&buf[RADIO_OFF_EPOCH]);
    switch (msg->type) {
    case RADIO_MSG_SAMPLE_REQUEST:
    case RADIO_MSG_DECIDE_REQUEST:
    case RADIO_MSG_TRACK_STEP: /* its value in the same place: sample_request.frame */
        msg->u.sample_request.frame = get_u16(&buf[OFF_REQ_VALUE]);
        break;
    case RADIO_MSG_CALIBRATE:
        msg->u.calibrate.step = get_u16(&buf[OFF_REQ_VALUE]);
        break;
    case RADIO_MSG_DRIVE:
    case RADIO_MSG_GOTO_STEP: /* radio_goto_t is laid out as radio_drive_t, at the union's start */
        for (uint8_t k = 0; k < DR_FIELDS; k++)
            ((uint16_t *)&msg->u.drive)[k] = get_u16(&buf[OFF_DR_FIELDS + 2u * k]);
        break;
    case RADIO_MSG_POINTS_LOW:
    case RADIO_MSG_POINTS_HIGH:
        for (uint8_t k = 0; k < RADIO_POINTS_WORDS; k++)
            msg->u.points.word[k] = get_u16(&buf[OFF_REQ_VALUE + 2u * k]);
        break;
    default: /* RADIO_MSG_ESTIMATE */
        msg->u.estimate.estimator = buf[OFF_REQ_VALUE];
        msg->u.estimate.valid = buf[OFF_REQ_VALUE + 1u];
        break;
    }
    return RADIO_OK;
}

radio_result_t radio_proto_parse_reply(const uint8_t *buf, uint8_t len, radio_msg_t *msg)
{
    radio_result_t res = parse_header(buf, len, msg, true);
    if (res != RADIO_OK)
        return res;
    switch (msg->type) {
    case RADIO_MSG_SAMPLE_REPLY: {
        radio_sample_reply_t *r = &msg->u.sample_reply;
        r->frame = get_u16(&buf[OFF_SR_FRAME]);
        r->cal = buf[OFF_SR_CAL];
        r->sensors = buf[OFF_SR_SENSORS];
        r->lit = buf[OFF_SR_LIT];
        memcpy(r->raw, &buf[OFF_SR_RAW], sizeof r->raw); /* both ends little-endian (below) */
        r->reset = buf[OFF_SR_RESET];
        break;
    }
    case RADIO_MSG_CAL_REPLY: {
        radio_cal_reply_t *r = &msg->u.cal_reply;
        r->cal = buf[OFF_CR_CAL];
        r->sensors = buf[OFF_CR_SENSORS];
        r->step = get_u16(&buf[OFF_CR_STEP]);
        memcpy(r->dark, &buf[OFF_CR_DARK], sizeof r->dark);
        r->reset = buf[OFF_CR_RESET];
        break;
    }
    case RADIO_MSG_ESTIMATE_REPLY: {
        radio_estimate_reply_t *r = &msg->u.estimate_reply;
        r->status = (uint8_t)(buf[OFF_EST_STATUS] & (uint8_t)~RADIO_ESTIMATE_HAS_HEADING);
        r->has_heading = (buf[OFF_EST_STATUS] & RADIO_ESTIMATE_HAS_HEADING) != 0;
        r->used = buf[OFF_EST_USED];
        memcpy(&r->x, &buf[OFF_EST_FLOATS], 4u * RADIO_ESTIMATE_FLOATS);
        break;
    }
    case RADIO_MSG_GOTO_REPLY:
        msg->u.goto_reply.status = buf[OFF_GR_STATUS];
        msg->u.goto_reply.ms = get_u16(&buf[OFF_GR_MS]);
        break;
    case RADIO_MSG_TRACK_REPLY: {
        radio_track_reply_t *r = &msg->u.track_reply;
        r->status = buf[OFF_TR_STATUS];
        r->next = buf[OFF_TR_NEXT];
        r->used = buf[OFF_TR_USED];
        r->lit = buf[OFF_TR_LIT];
        memcpy(&r->x, &buf[OFF_TR_FLOATS], 4u * RADIO_TRACK_FLOATS);
        break;
    }
    case RADIO_MSG_EPOCH_REPLY:
        msg->epoch = get_u16(&buf[OFF_ER_EPOCH]);
        break;
    default: /* RADIO_MSG_DRIVE_REPLY, RADIO_MSG_POINTS_REPLY: no body */
        break;
    }
    return reply_valid(msg) ? RADIO_OK : RADIO_ERR_FIELD;
}

/* a is ahead of b by 1 .. 2^15 - 1, modulo 2^16 (RFC 1982 serial-number arithmetic). */
static bool serial_ahead(uint16_t a, uint16_t b)
{
    uint16_t ahead = (uint16_t)(a - b);
    return ahead != 0 && ahead < SERIAL_HALF;
}

bool radio_proto_newer(uint16_t session, uint16_t seq, uint16_t last_session, uint16_t last_seq)
{
    if (session != last_session)
        return serial_ahead(session, last_session);
    return serial_ahead(seq, last_seq);
}

#define POINT_COUNT_LOW_BITS 4u
#define POINT_COUNT_LOW_MASK 0x0Fu

void radio_point_pack(uint16_t n, uint16_t sum_col, uint16_t sum_row, uint16_t word[2])
{
    uint16_t m = (uint16_t)(n - 1u);
    word[0] = (uint16_t)((sum_col & RADIO_POINT_SUM_MASK) | (m & POINT_COUNT_LOW_MASK) << RADIO_POINT_SUM_BITS);
    word[1] = (uint16_t)((sum_row & RADIO_POINT_SUM_MASK) | (m >> POINT_COUNT_LOW_BITS) << RADIO_POINT_SUM_BITS);
}

void radio_point_unpack(const uint16_t word[2], uint16_t *n, uint16_t *sum_col, uint16_t *sum_row)
{
    *n = (uint16_t)(((word[1] >> RADIO_POINT_SUM_BITS) << POINT_COUNT_LOW_BITS) + (word[0] >> RADIO_POINT_SUM_BITS)
                    + 1u);
    *sum_col = word[0] & RADIO_POINT_SUM_MASK;
    *sum_row = word[1] & RADIO_POINT_SUM_MASK;
}

const char *radio_result_name_P(radio_result_t result)
{
    switch (result) {
    case RADIO_OK: return PSTR("ok");
    case RADIO_ERR_LENGTH: return PSTR("length");
    case RADIO_ERR_TAG: return PSTR("tag");
    case RADIO_ERR_VERSION: return PSTR("version");
    case RADIO_ERR_TYPE: return PSTR("type");
    case RADIO_ERR_FIELD: return PSTR("field");
    }
    return PSTR("unknown");
}
