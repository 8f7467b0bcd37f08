/*
 * The robot's side of the radio protocol (common/radio_proto.h, docs/radio-protocol.md): a PRX on its
 * own address that answers the paired scanner's requests.
 *
 * Per request: read it from the RX FIFO, check it (pipe = own address, length, integrity check with
 * the pair's addresses, version, type, fields), check freshness ((session, sequence) newer than the
 * last request accepted; old and replayed requests are dropped without an answer), then act (sample
 * the LDRs / take the dark reference / drive the servos, robot/servo.h) and answer: the radio switches to PTX, sends the reply to the
 * scanner's address (auto-ACK, up to ARC retransmits), and goes back to RX.
 */
#ifndef LEDLOC_ROBOT_LINK_H
#define LEDLOC_ROBOT_LINK_H

#include "nrf24.h"

#include <stdint.h>

typedef enum {
    LINK_IDLE = 0,   /* nothing was waiting in the RX FIFO */
    LINK_HANDLED,    /* one or more payloads read (answered or dropped) */
    LINK_MORE,       /* the per-call bound was reached with payloads still waiting: call again */
    LINK_DEAD,       /* the radio stopped answering: restart it with link_start() */
} link_result_t;

/* Configure the radio (own address = robot, peer = scanner; IRQ pin = RX_DR only) and enter RX. */
nrf24_err_t link_start(void);

/* Handle what the radio has received (bounded: at most a few FIFO's worth per call). */
link_result_t link_service(void);

typedef struct {
    uint16_t accepted;   /* requests answered */
    uint16_t rejected;   /* failed length/check/version/type/field, or not on our pipe */
    uint16_t stale;      /* old or replayed (session, sequence) */
    uint16_t reply_lost; /* replies that got no ACK (MAX_RT) or failed */
} link_stats_t;
extern link_stats_t link_stats;

#endif
