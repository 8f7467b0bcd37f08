/*
 * The firmware's radio protocol checks (firmware/common/radio_proto.c, siphash.c), built for the host,
 * against N hostile packets (benchmarks/radio_auth.py builds and runs this):
 *
 *   ./radio_auth_host <N> <seed>
 *
 * One genuine SAMPLE_REQUEST and SAMPLE_REPLY are made under the key; then each hostile packet is one
 * of: a request or a reply with every field valid and a guessed tag (random, or right under another
 * key), or a genuine packet with one bit flipped; the receiver's whole check (radio_proto_check, then
 * radio_proto_parse_request / _reply) must refuse every one. Prints one line:
 *   packets=<N> accepted=<n> tag=<n> length=<n> ns_per_packet=<host ns>
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include "radio_proto.h"
#include "siphash.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const uint8_t pair_key[RADIO_KEY_LEN] = { 0x5b, 0x13, 0xe2, 0x07, 0x9c, 0x41, 0xd8, 0x66,
                                                 0x3a, 0xf0, 0x2d, 0x91, 0xc4, 0x7e, 0x58, 0xb2 };
static uint8_t other_key[RADIO_KEY_LEN];

static uint8_t key_byte(uint8_t i) { return pair_key[i]; }
static uint8_t other_byte(uint8_t i) { return other_key[i]; }

static uint64_t state;
static uint32_t rnd(void) /* xorshift64* */
{
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return (uint32_t)((state * 2685821657736338717ULL) >> 32);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s <packets> <seed>\n", argv[0]);
        return 2;
    }
    unsigned long n = strtoul(argv[1], NULL, 10);
    state = strtoull(argv[2], NULL, 10) | 1u;
    for (unsigned i = 0; i < RADIO_KEY_LEN; i++)
        other_key[i] = (uint8_t)rnd();

    const uint16_t session = 7, seq = 1234;
    uint8_t request[RADIO_MAX_MESSAGE], reply[RADIO_MAX_MESSAGE];
    radio_request_t req = { .type = RADIO_MSG_SAMPLE_REQUEST, .session = session, .seq = seq, .epoch = 3,
                            .value = 42 };
    uint8_t request_len = radio_proto_encode_request(key_byte, &req, request);
    radio_msg_t msg;
    memset(&msg, 0, sizeof msg);
    msg.type = RADIO_MSG_SAMPLE_REPLY;
    msg.session = session;
    msg.seq = seq;
    msg.u.sample_reply.frame = 42;
    msg.u.sample_reply.cal = RADIO_CAL_CALIBRATED;
    msg.u.sample_reply.sensors = RADIO_MAX_SENSORS;
    for (unsigned k = 0; k < RADIO_MAX_SENSORS; k++)
        msg.u.sample_reply.raw[k] = (uint16_t)(500 + k);
    msg.u.sample_reply.reset = 1;
    uint8_t reply_len = radio_proto_encode(key_byte, &msg, reply);
    /* the genuine ones pass: the check is not refusing everything */
    if (!request_len || !reply_len || radio_proto_check(key_byte, request, request_len, 0, 0) != RADIO_OK
        || radio_proto_check(key_byte, reply, reply_len, session, seq) != RADIO_OK) {
        fprintf(stderr, "radio_auth_host: a genuine packet does not check\n");
        return 1;
    }

    unsigned long accepted = 0, tag = 0, length = 0;
    uint8_t p[RADIO_MAX_MESSAGE];
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (unsigned long i = 0; i < n; i++) {
        int is_reply = (int)(rnd() & 1u);
        const uint8_t *genuine = is_reply ? reply : request;
        uint8_t len = is_reply ? reply_len : request_len;
        memcpy(p, genuine, len);
        uint8_t n_body = (uint8_t)(len - RADIO_TAG_LEN);
        switch (rnd() % 3u) {
        case 0: /* valid fields, a guessed tag */
            if (!is_reply)
                p[RADIO_OFF_SEQ] = (uint8_t)(p[RADIO_OFF_SEQ] + 1u + rnd() % 200u);
            for (uint8_t k = 0; k < RADIO_TAG_LEN; k++)
                p[n_body + k] = (uint8_t)rnd();
            break;
        case 1: { /* right under another pair's key */
            uint8_t ctx[4] = { (uint8_t)session, (uint8_t)(session >> 8), (uint8_t)seq, (uint8_t)(seq >> 8) };
            siphash24(other_byte, ctx, is_reply ? 4u : 0u, p, n_body, &p[n_body]);
            break;
        }
        default: { /* one bit of a genuine packet flipped */
            uint32_t bit = rnd() % (uint32_t)(len * 8u);
            p[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
            break;
        }
        }
        radio_result_t r = radio_proto_check(key_byte, p, len, session, seq);
        if (r == RADIO_OK
            && (is_reply ? radio_proto_parse_reply : radio_proto_parse_request)(p, len, &msg) == RADIO_OK)
            accepted++;
        else if (r == RADIO_ERR_TAG)
            tag++;
        else if (r == RADIO_ERR_LENGTH)
            length++;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)(n ? n : 1);
    printf("packets=%lu accepted=%lu tag=%lu length=%lu ns_per_packet=%.1f\n", n, accepted, tag, length, ns);
    return accepted ? 1 : 0;
}
