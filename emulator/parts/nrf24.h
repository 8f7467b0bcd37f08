/*
 * nrf24.h — Nordic nRF24L01+ 2.4 GHz transceiver with Enhanced ShockBurst, in simavr's parts style.
 *
 * Datasheet: Nordic Semiconductor, nRF24L01+ Single Chip 2.4GHz Transceiver, Product Specification
 * v1.0 (2008): §6.1 radio control (states, Table 15, timing Table 16), §7 Enhanced ShockBurst
 * (packet format §7.3, automatic packet transaction handling §7.4, multiceiver §7.6, timing §7.7,
 * transaction diagrams §7.8), §8 data and control interface (SPI commands §8.3.1 Table 20, FIFOs
 * §8.4, interrupt §8.5), §9 register map (Table 28). What the model does, rule by rule, and what it
 * leaves out, is in the comment at the top of nrf24.c.
 *
 * Inputs:  SPI_IN (a byte from the SPI master: wire the board's SPI_IRQ_OUTPUT to it), CSN (active
 *          low), CE, SCK, MOSI (pin-level SPI for bit-banged drivers, mode 0, MSB first).
 * Outputs: SPI_OUT (the byte shifted out for the SPI_IN byte, raised synchronously inside the
 *          SPI_IN hook: wire it to the board's SPI_IRQ_INPUT), MISO (floating while CSN is high),
 *          IRQ (active low: the OR of RX_DR, TX_DS and MAX_RT not masked in CONFIG).
 * Only the level of CSN, CE, SCK and MOSI matters (0 = LOW, anything else = HIGH).
 */
#ifndef LEDLOC_NRF24_H
#define LEDLOC_NRF24_H

#include <stdbool.h>
#include <stdint.h>

#include "part.h"

#define NRF24_NAME_LEN 32
#define NRF24_PIPES 6            /* §7.6: six data pipes */
#define NRF24_FIFO_DEPTH 3       /* §8.4: three levels each way */
#define NRF24_ADDR_MAX 5         /* §7.3.2: 3..5 address bytes */
#define NRF24_PAYLOAD_MAX 32     /* §7.3.4: 0..32 payload bytes */
#define NRF24_REG_COUNT 0x20     /* §9.1: register addresses 00..1F (5-bit address in the commands) */
#define NRF24_NOTE_KINDS 24      /* room for the kinds of loud report nrf24.c counts (nrf24_note_t) */

enum {
	NRF24_IRQ_SPI_IN = 0, /* byte from the SPI master (8-bit value) */
	NRF24_IRQ_CSN,        /* chip select, active low: a command starts when it falls, commits when it rises */
	NRF24_IRQ_CE,         /* chip enable, a level: activates RX or TX mode */
	NRF24_IRQ_SCK,        /* pin-level SPI clock: MOSI sampled on the rising edge while CSN is low */
	NRF24_IRQ_MOSI,       /* pin-level SPI data in */
	NRF24_IRQ_SPI_OUT,    /* byte shifted out for the current SPI_IN byte */
	NRF24_IRQ_MISO,       /* pin-level SPI data out, floating while CSN is high */
	NRF24_IRQ_IRQ,        /* interrupt, active low */
	NRF24_IRQ_COUNT
};

/* Plain names, in enum order: what the bench and tests use ("robot_radio.CSN"). */
static const char *const nrf24_irq_names[NRF24_IRQ_COUNT] = {
	[NRF24_IRQ_SPI_IN] = "SPI_IN", [NRF24_IRQ_CSN] = "CSN",         [NRF24_IRQ_CE] = "CE",
	[NRF24_IRQ_SCK] = "SCK",       [NRF24_IRQ_MOSI] = "MOSI",       [NRF24_IRQ_SPI_OUT] = "SPI_OUT",
	[NRF24_IRQ_MISO] = "MISO",     [NRF24_IRQ_IRQ] = "IRQ",
};

/* Radio control states (§6.1.1, Figure 4), with the transitional ones the timing needs. */
typedef enum nrf24_state {
	NRF24_POWER_DOWN = 0, /* PWR_UP = 0: SPI and registers alive, radio off */
	NRF24_START_UP,       /* PWR_UP set: crystal starting, Tpd2stby */
	NRF24_STANDBY_I,      /* powered, CE low (or a transaction over) */
	NRF24_STANDBY_II,     /* PTX, CE high, nothing to send */
	NRF24_RX_SETTLING,    /* standby -> RX, Tstby2a */
	NRF24_RX,             /* PRX listening */
	NRF24_TX_SETTLING,    /* standby (or RX after an ACK) -> TX, Tstby2a */
	NRF24_TX,             /* PTX: a packet on the air */
	NRF24_TX_ACK_WAIT,    /* PTX: in RX on pipe 0 waiting for the ACK, until ARD after the packet */
	NRF24_ACK_SETTLING,   /* PRX: RX -> TX turnaround before the ACK */
	NRF24_ACK_TX,         /* PRX: the ACK on the air */
	NRF24_ACK_RETURN,     /* PRX: TX -> RX turnaround after the ACK */
	NRF24_STATE_COUNT
} nrf24_state_t;

typedef struct nrf24_rx_entry {
	uint8_t pipe;
	uint8_t len;
	uint8_t data[NRF24_PAYLOAD_MAX];
} nrf24_rx_entry_t;

typedef struct nrf24_tx_entry {
	uint8_t len;
	uint8_t data[NRF24_PAYLOAD_MAX];
	uint8_t ack_pipe;   /* W_ACK_PAYLOAD pipe, or NRF24_NOT_ACK_PAYLOAD */
	bool no_ack;        /* written with W_TX_PAYLOAD_NOACK */
	bool sent;          /* has been on the air (has its PID) */
	bool done;          /* acknowledged (TX_DS) but kept by REUSE_TX_PL */
	uint32_t serial;    /* identity, to find an ACK payload in flight */
} nrf24_tx_entry_t;

#define NRF24_NOT_ACK_PAYLOAD 0xFF

/* One SPI command: CSN low to CSN high (§8.3). */
typedef struct nrf24_spi {
	bool selected;                       /* CSN low */
	uint8_t count;                       /* bytes exchanged, command included (saturating) */
	uint8_t cmd;                         /* byte 0 */
	uint8_t in[NRF24_PAYLOAD_MAX];       /* data bytes in, after the command */
	uint8_t in_len;
	uint8_t in_max;                      /* data bytes the command takes */
	uint8_t out[NRF24_PAYLOAD_MAX];      /* data bytes out, after STATUS (snapshot at the command) */
	uint8_t out_len;
	bool overrun_said;                   /* "more bytes than the command takes" said already */
	bool via_bytes, via_pins;            /* which interface carried this command */
	/* pin-level interface */
	uint8_t shift_in, shift_out, bits;
} nrf24_spi_t;

typedef struct nrf24_t {
	avr_irq_t *irq;                      /* NRF24_IRQ_COUNT IRQs, in enum order */
	avr_t *avr;                          /* whose cycle counter and cycle timers the part uses */
	char name[NRF24_NAME_LEN];
	lle_part_log_fn log;
	void *log_ctx;
	int strict;
	bool failed;                         /* strict mode: unmodelled use was reported (stays set) */
	uint32_t reports;                    /* loud reports logged */
	lle_air_port_t air;

	/* registers (§9.1); CONFIG, STATUS flags and the one-byte registers live in reg[] */
	uint8_t reg[NRF24_REG_COUNT];
	uint8_t rx_addr_p0[NRF24_ADDR_MAX], rx_addr_p1[NRF24_ADDR_MAX], tx_addr[NRF24_ADDR_MAX];

	/* FIFOs (§8.4) */
	nrf24_rx_entry_t rx[NRF24_FIFO_DEPTH];
	uint8_t rx_count;
	nrf24_tx_entry_t tx[NRF24_FIFO_DEPTH];
	uint8_t tx_count;
	uint32_t tx_serial;
	bool reuse;                          /* REUSE_TX_PL active (FIFO_STATUS.TX_REUSE) */
	nrf24_tx_entry_t last_tx;            /* the last payload that left the FIFO after TX_DS ... */
	bool last_tx_valid;                  /* ... for REUSE_TX_PL */

	/* radio */
	nrf24_state_t state;
	uint64_t event_ns;                   /* when the pending timed transition happens */
	uint64_t rx_since_ns;                /* when RX (listening) began */
	uint64_t listen_from_ns;             /* when the present receive period began (RX requested) */
	bool rpd;                            /* RPD as latched at the end of the last receive period ... */
	bool rpd_packet;                     /* ... and "a valid packet arrived" in the present one (§6.4) */
	int carrier_channel;                 /* CONT_WAVE: the channel of the carrier sent, -1 none */
	bool ce, csn_high, sck, mosi;        /* input levels */
	bool tx_hold;                        /* PTX: no new transmission until CE rises or a payload is written */
	uint8_t pid;                         /* PTX: PID of the packet at the head of the TX FIFO */
	bool tx_expect_ack;                  /* PTX: the packet on the air wants an ACK */
	uint8_t tx_pid;                      /* PTX: PID of the packet on the air */
	uint64_t tx_end_ns;                  /* PTX: end of the packet on the air */
	uint64_t missed_try_end_ns;          /* PTX: end of the last try whose ACK window closed unanswered ... */
	bool ack_window_closed;              /* ... valid while its packet is still the one being sent */
	/* PRX */
	uint8_t ack_pipe, ack_pid;           /* the ACK being sent */
	uint32_t ack_serial;                 /* its payload (TX FIFO entry), 0 for none */
	uint32_t ack_inflight[NRF24_PIPES];  /* per pipe: ACK payload sent, waiting for a new packet */
	bool last_valid[NRF24_PIPES];        /* per pipe: PID and CRC of the last packet accepted */
	uint8_t last_pid[NRF24_PIPES];
	uint16_t last_crc[NRF24_PIPES];

	nrf24_spi_t spi;
	uint64_t por_end_ns;                 /* power-on reset ends (Table 16) */
	bool irq_level;                      /* the IRQ pin as last raised */
	bool miso_level, miso_floating;
	uint16_t note_count[NRF24_NOTE_KINDS]; /* reports per kind, to keep a flood short */

	/* counters for traces and tests */
	uint32_t packets_sent;               /* data packets put on the air (retransmissions included) */
	uint32_t acks_sent;                  /* PRX: ACKs put on the air */
	uint32_t packets_received;           /* PRX: new packets into the RX FIFO; PTX: ACKs accepted */
	uint32_t duplicates;                 /* PRX: duplicates discarded (and still acknowledged) */
	uint32_t packets_dropped;            /* PRX: addressed to it but refused (FIFO full, length, CRC) */
	uint32_t packets_missed;             /* RX began after the packet's preamble */
} nrf24_t;

/*
 * Initialise the part on avr: register reset values, radio in power-down, power-on reset ending
 * por_ns after avr->cycle (0: over; the bench's config key por_us), IRQ high, MISO floating. env may
 * be NULL (no air, reports to stderr).
 */
void nrf24_init(avr_t *avr, nrf24_t *r, const char *name, const lle_part_env_t *env, uint64_t por_ns);
/* Cancel the part's timer and free its IRQs (before the avr_t is terminated). */
void nrf24_release(nrf24_t *r);

/* The air delivers a packet at the end of its on-air time; the radio decides from its state now. */
void nrf24_air_receive(nrf24_t *r, const lle_air_packet_t *packet);
/* On-air time of one packet with this payload length and the current settings (§7.7). */
uint64_t nrf24_airtime_ns(const nrf24_t *r, uint8_t payload_len);
/* "power-down", "standby-I", "rx", ... for traces and tests. */
const char *nrf24_state_name(const nrf24_t *r);

extern const lle_part_kind_t nrf24_kind;

#endif
