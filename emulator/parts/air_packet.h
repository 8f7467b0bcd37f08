/*
 * air_packet.h — what radios put on the air, and how a radio part reaches the air.
 *
 * A packet is an Enhanced ShockBurst frame as the nRF24L01+ sends it (Product Specification v1.0
 * §7.3: preamble, address, 9-bit packet control field with payload length, PID and NO_ACK, payload,
 * CRC). An ACK is a packet like any other (sent by the PRX to the PTX's address with the PID of the
 * packet it acknowledges); `ack` only marks it for traces. The bench's air (emulator/src/air.c)
 * carries packets between radio parts, possibly on different boards, after their on-air time.
 */
#ifndef LEDLOC_AIR_PACKET_H
#define LEDLOC_AIR_PACKET_H

#include <stdint.h>

#define AIR_MAX_ADDRESS 5
#define AIR_MAX_PAYLOAD 32

typedef struct lle_air_packet {
	uint8_t channel;                 /* RF_CH: 2400 + channel MHz */
	uint16_t rate_kbps;              /* 250, 1000 or 2000 */
	uint8_t address_width;           /* 3..5 bytes */
	uint8_t address[AIR_MAX_ADDRESS]; /* LSByte first, as written to TX_ADDR / RX_ADDR_Px */
	uint8_t pid;                     /* 2-bit packet identity */
	uint8_t no_ack;                  /* NO_ACK flag of the packet control field */
	uint8_t crc_bytes;               /* 1 or 2 */
	uint8_t crc_ok;                  /* 1 as sent; the air's corruption fault clears it */
	uint8_t ack;                     /* for traces: an auto-ACK (possibly with payload) */
	uint8_t len;                     /* payload length 0..32 */
	uint8_t payload[AIR_MAX_PAYLOAD];
} lle_air_packet_t;

/* A radio part's way onto the air: transmit() puts a packet on the air at the radio's present
 * (its board's avr->cycle); the air delivers it to every listening radio airtime_ns later. carrier()
 * says that the radio sends an unmodulated carrier on `channel` from now on (-1: it stopped);
 * sense() whether another radio's packet or carrier was on `channel` at some time in [from_ns, to_ns]
 * (every radio on the bench is in range: the air has no path loss). */
typedef struct lle_air_port {
	void *ctx;
	void (*transmit)(void *ctx, const lle_air_packet_t *packet, uint64_t airtime_ns);
	void (*carrier)(void *ctx, int channel);
	int (*sense)(void *ctx, uint8_t channel, uint64_t from_ns, uint64_t to_ns);
} lle_air_port_t;

#endif
