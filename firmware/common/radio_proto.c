/* The radio protocol's wire format; see radio_proto.h and docs/radio-protocol.md. No hardware
 * access: builds for the AVR and on a host (unit tests). */
#include "radio_proto.h"

#include "progmem.h"

#include <string.h>

#define CRC16_POLY 0x1021u
#define CRC16_TOP  0x8000u
#define BITS_PER_BYTE 8u
#define BYTE_MASK 0xFFu
#define SERIAL_HALF 0x8000u /* serial-number arithmetic on 16 bits: "ahead" is 1 .. 2^15 - 1 */

/* Body offsets, after the header. */
#define OFF_BODY RADIO_HEADER_LEN
/* SAMPLE_REQUEST / CALIBRATE: one u16. */
#define OFF_REQ_VALUE (OFF_BODY + 0u)
/* SAMPLE_REPLY */
#define OFF_SR_FRAME   (OFF_BODY + 0u)
#define OFF_SR_CAL     (OFF_BODY + 2u)
#define OFF_SR_SENSORS (OFF_BODY + 3u)
#define OFF_SR_LIT     (OFF_BODY + 4u)
#define OFF_SR_RAW     (OFF_BODY + 5u)
#define OFF_SR_RESET   (OFF_SR_RAW + 2u * RADIO_MAX_SENSORS) /* version 2 */
/* CAL_REPLY */
#define OFF_CR_CAL     (OFF_BODY + 0u)
#define OFF_CR_SENSORS (OFF_BODY + 1u)
#define OFF_CR_STEP  (OFF_BODY + 2u)
#define OFF_CR_DARK    (OFF_BODY + 4u)
#define OFF_CR_RESET   (OFF_CR_DARK + 2u * RADIO_MAX_SENSORS) /* version 2 */

/* DRIVE: left, right (i16), ms (u16), in that order; DRIVE_REPLY: no body. */
#define OFF_DR_FIELDS (OFF_BODY + 0u)
#define DR_FIELDS 3u

_Static_assert(RADIO_LEN_DRIVE == OFF_DR_FIELDS + 2u * DR_FIELDS + RADIO_CHECK_LEN, "layout");
_Static_assert(sizeof(radio_drive_t) == 2u * DR_FIELDS, "radio_drive_t: three 16-bit fields, no padding");
_Static_assert(RADIO_LEN_SAMPLE_REPLY == OFF_SR_RESET + 1u + RADIO_CHECK_LEN, "layout");
_Static_assert(RADIO_LEN_CAL_REPLY == OFF_CR_RESET + 1u + RADIO_CHECK_LEN, "layout");
_Static_assert(RADIO_LEN_SAMPLE_REPLY <= RADIO_MAX_MESSAGE && RADIO_LEN_CAL_REPLY <= RADIO_MAX_MESSAGE,
               "a message must fit one nRF24L01+ payload (32 bytes)");

uint16_t radio_crc16(uint16_t crc, const uint8_t *data, uint8_t n)
{
    for (uint8_t i = 0; i < n; i++) {
        crc ^= (uint16_t)((uint16_t)data[i] << BITS_PER_BYTE);
        for (uint8_t b = 0; b < BITS_PER_BYTE; b++)
            crc = (crc & CRC16_TOP) ? (uint16_t)((uint16_t)(crc << 1) ^ CRC16_POLY) : (uint16_t)(crc << 1);
    }
    return crc;
}

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & BYTE_MASK);
    p[1] = (uint8_t)(v >> BITS_PER_BYTE);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (uint16_t)((uint16_t)p[1] << BITS_PER_BYTE));
}

/* The check over sender || receiver || bytes [0, n). */
static uint16_t check_of(const uint8_t *sender, const uint8_t *receiver, uint8_t width,
                         const uint8_t *buf, uint8_t n)
{
    uint16_t crc = radio_crc16(RADIO_CRC_INIT, sender, width);
    crc = radio_crc16(crc, receiver, width);
    return radio_crc16(crc, buf, n);
}

static bool version_known(uint8_t version)
{
    return version >= RADIO_PROTO_VERSION_MIN && version <= RADIO_PROTO_VERSION;
}

/* Replies of version 1 end before the reset byte. */
static uint8_t length_of(uint8_t type, uint8_t version)
{
    uint8_t less = version == RADIO_PROTO_VERSION_MIN ? RADIO_LEN_V1_REPLY_LESS : 0u;
    switch (type) {
    case RADIO_MSG_SAMPLE_REQUEST: return RADIO_LEN_SAMPLE_REQUEST;
    case RADIO_MSG_CALIBRATE: return RADIO_LEN_CALIBRATE;
    case RADIO_MSG_SAMPLE_REPLY: return (uint8_t)(RADIO_LEN_SAMPLE_REPLY - less);
    case RADIO_MSG_CAL_REPLY: return (uint8_t)(RADIO_LEN_CAL_REPLY - less);
    case RADIO_MSG_DRIVE: return less ? 0u : RADIO_LEN_DRIVE; /* not in version 1 */
    case RADIO_MSG_DRIVE_REPLY: return less ? 0u : RADIO_LEN_DRIVE_REPLY;
    default: return 0;
    }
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

/* DRIVE's three 16-bit fields (left, right, ms), as unsigned words: a signed and an unsigned type
 * of one size may alias (C11 §6.5 p7). */
static uint16_t *drive_words(radio_msg_t *msg)
{
    return (uint16_t *)&msg->u.drive;
}

static bool body_valid(const radio_msg_t *msg)
{
    switch (msg->type) {
    case RADIO_MSG_SAMPLE_REQUEST:
    case RADIO_MSG_CALIBRATE:
        return true;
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
    case RADIO_MSG_DRIVE:       /* any offset and time: the robot clamps */
    case RADIO_MSG_DRIVE_REPLY:
        return true;
    default:
        return false;
    }
}

uint8_t radio_proto_encode(const radio_link_t *link, const radio_msg_t *msg, uint8_t *buf)
{
    uint8_t version = msg->version ? msg->version : (uint8_t)RADIO_PROTO_VERSION;
    uint8_t len = length_of(msg->type, version);
    bool v2 = version != RADIO_PROTO_VERSION_MIN;
    if (len == 0 || !version_known(version) || !body_valid(msg))
        return 0;
    if (!v2 && ((msg->type == RADIO_MSG_SAMPLE_REPLY && msg->u.sample_reply.reset)
                || (msg->type == RADIO_MSG_CAL_REPLY && msg->u.cal_reply.reset)))
        return 0; /* version 1 cannot carry it */

    memset(buf, 0, len);
    buf[RADIO_OFF_VERSION] = version;
    buf[RADIO_OFF_TYPE] = msg->type;
    put_u16(&buf[RADIO_OFF_SESSION], msg->session);
    put_u16(&buf[RADIO_OFF_SEQ], msg->seq);

    switch (msg->type) {
    case RADIO_MSG_SAMPLE_REQUEST:
        put_u16(&buf[OFF_REQ_VALUE], msg->u.sample_request.frame);
        break;
    case RADIO_MSG_CALIBRATE:
        put_u16(&buf[OFF_REQ_VALUE], msg->u.calibrate.step);
        break;
    case RADIO_MSG_SAMPLE_REPLY: {
        const radio_sample_reply_t *r = &msg->u.sample_reply;
        put_u16(&buf[OFF_SR_FRAME], r->frame);
        buf[OFF_SR_CAL] = r->cal;
        buf[OFF_SR_SENSORS] = r->sensors;
        buf[OFF_SR_LIT] = r->lit;
        for (uint8_t k = 0; k < RADIO_MAX_SENSORS; k++)
            put_u16(&buf[OFF_SR_RAW + 2u * k], r->raw[k]);
        if (v2)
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
        if (v2)
            buf[OFF_CR_RESET] = r->reset;
        break;
    }
    case RADIO_MSG_DRIVE:
        for (uint8_t k = 0; k < DR_FIELDS; k++)
            put_u16(&buf[OFF_DR_FIELDS + 2u * k], drive_words((radio_msg_t *)msg)[k]);
        break;
    case RADIO_MSG_DRIVE_REPLY:
        break;
    default:
        return 0;
    }

    uint8_t n = (uint8_t)(len - RADIO_CHECK_LEN);
    put_u16(&buf[n], check_of(link->self, link->peer, link->width, buf, n));
    return len;
}

radio_result_t radio_proto_decode(const radio_link_t *link, const uint8_t *buf, uint8_t len,
                                  radio_msg_t *msg)
{
    if (len < RADIO_HEADER_LEN + RADIO_CHECK_LEN || len > RADIO_MAX_MESSAGE)
        return RADIO_ERR_LENGTH;
    uint8_t n = (uint8_t)(len - RADIO_CHECK_LEN);
    if (get_u16(&buf[n]) != check_of(link->peer, link->self, link->width, buf, n))
        return RADIO_ERR_CHECK;

    memset(msg, 0, sizeof *msg);
    msg->version = buf[RADIO_OFF_VERSION];
    msg->type = buf[RADIO_OFF_TYPE];
    msg->session = get_u16(&buf[RADIO_OFF_SESSION]);
    msg->seq = get_u16(&buf[RADIO_OFF_SEQ]);
    if (!version_known(msg->version))
        return RADIO_ERR_VERSION;
    bool v2 = msg->version != RADIO_PROTO_VERSION_MIN;
    uint8_t expected = length_of(msg->type, msg->version);
    if (expected == 0)
        return RADIO_ERR_TYPE;
    if (len != expected)
        return RADIO_ERR_LENGTH;

    switch (msg->type) {
    case RADIO_MSG_SAMPLE_REQUEST:
        msg->u.sample_request.frame = get_u16(&buf[OFF_REQ_VALUE]);
        break;
    case RADIO_MSG_CALIBRATE:
        msg->u.calibrate.step = get_u16(&buf[OFF_REQ_VALUE]);
        break;
    case RADIO_MSG_SAMPLE_REPLY: {
        radio_sample_reply_t *r = &msg->u.sample_reply;
        r->frame = get_u16(&buf[OFF_SR_FRAME]);
        r->cal = buf[OFF_SR_CAL];
        r->sensors = buf[OFF_SR_SENSORS];
        r->lit = buf[OFF_SR_LIT];
        for (uint8_t k = 0; k < RADIO_MAX_SENSORS; k++)
            r->raw[k] = get_u16(&buf[OFF_SR_RAW + 2u * k]);
        r->reset = v2 ? buf[OFF_SR_RESET] : 0u;
        break;
    }
    case RADIO_MSG_CAL_REPLY: {
        radio_cal_reply_t *r = &msg->u.cal_reply;
        r->cal = buf[OFF_CR_CAL];
        r->sensors = buf[OFF_CR_SENSORS];
        r->step = get_u16(&buf[OFF_CR_STEP]);
        for (uint8_t k = 0; k < RADIO_MAX_SENSORS; k++)
            r->dark[k] = get_u16(&buf[OFF_CR_DARK + 2u * k]);
        r->reset = v2 ? buf[OFF_CR_RESET] : 0u;
        break;
    }
    case RADIO_MSG_DRIVE:
        for (uint8_t k = 0; k < DR_FIELDS; k++)
            drive_words(msg)[k] = get_u16(&buf[OFF_DR_FIELDS + 2u * k]);
        break;
    case RADIO_MSG_DRIVE_REPLY:
        break;
    default:
        return RADIO_ERR_TYPE;
    }
    return body_valid(msg) ? RADIO_OK : RADIO_ERR_FIELD;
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

const char *radio_result_name_P(radio_result_t result)
{
    switch (result) {
    case RADIO_OK: return PSTR("ok");
    case RADIO_ERR_LENGTH: return PSTR("length");
    case RADIO_ERR_CHECK: return PSTR("check");
    case RADIO_ERR_VERSION: return PSTR("version");
    case RADIO_ERR_TYPE: return PSTR("type");
    case RADIO_ERR_FIELD: return PSTR("field");
    }
    return PSTR("unknown");
}
