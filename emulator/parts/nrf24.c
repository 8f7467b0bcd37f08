/*
 * nrf24.c — Nordic nRF24L01+ transceiver (Product Specification v1.0), in simavr's parts style.
 *
 * What is modelled, rule by rule (section numbers are the Product Specification's):
 *
 * SPI (§8.3). Mode 0, MSB first; multi-byte register values LSByte first. A command starts when CSN
 * falls; the chip shifts STATUS out while the command byte shifts in, and that STATUS is the value
 * *before* the command: every command takes effect when CSN rises (register writes, FIFO writes,
 * reads that remove a payload, flushes). Two interfaces carry the same commands: SPI_IN / SPI_OUT,
 * a byte at a time (the SPI master's bytes; the answer is raised inside the SPI_IN hook), and the
 * SCK / MOSI / MISO pins for bit-banged drivers (MOSI sampled on SCK rising while CSN is low, MISO
 * presented after CSN falls and after each SCK falling edge, floating while CSN is high). Bytes
 * while CSN is high are ignored. Commands (Table 20): R_REGISTER and W_REGISTER (1-5 bytes; a
 * short write keeps the upper bytes), R_RX_PAYLOAD, W_TX_PAYLOAD, FLUSH_TX, FLUSH_RX, REUSE_TX_PL,
 * R_RX_PL_WID (needs FEATURE.EN_DPL), W_ACK_PAYLOAD (needs EN_ACK_PAY), W_TX_PAYLOAD_NOACK (needs
 * EN_DYN_ACK), NOP, and the nRF24L01 (non-plus) ACTIVATE 0x50 0x73, accepted as a no-op because
 * drivers send it to probe the chip.
 *
 * Registers (§9.1, Table 28): reset values; undefined bits read 0; RF_SETUP bit 0 (obsolete) reads
 * back as written; EN_CRC reads 1 while any EN_AA bit is set; RX_ADDR_P2..P5 hold their LSByte, the
 * upper bytes are RX_ADDR_P1's; STATUS RX_DR, TX_DS, MAX_RT are cleared by writing 1; RX_P_NO = 7
 * when the RX FIFO is empty; TX_FULL; FIFO_STATUS; OBSERVE_TX: ARC_CNT counts retransmissions of the
 * present packet (reset when a new transmission starts), PLOS_CNT counts lost packets (one per
 * MAX_RT, saturating at 15, reset by any write to RF_CH). The section 7.4.2 text says PLOS_CNT
 * counts "retransmissions"; the register table says "lost packets": the model follows the table.
 *
 * FIFOs (§8.4): three payloads each way. The PRX keeps its ACK payloads in the TX FIFO, first in
 * first out per pipe.
 *
 * States and timing (§6.1, Figure 4, Tables 15 and 16): power-on reset 100 ms, modelled only when
 * the config asks for it (por_us=100000): SPI before it ends is answered but reported, the chip's
 * behaviour being undefined. By default it is over at init, because a bench board starts its
 * firmware at t = 0 while on the real UNO / Nano the bootloader runs for longer than 100 ms after
 * power-on before the firmware can talk to the radio. Then power down (PWR_UP = 0; SPI and
 * registers alive) -> start-up Tpd2stby = 1.5 ms -> standby-I. From standby with CE high, PRIM_RX = 1
 * -> Tstby2a = 130 µs -> RX; PRIM_RX = 0 and a payload to send -> 130 µs -> TX; nothing to send ->
 * standby-II, where a payload written starts a transmission 130 µs later. CE is a level: a PTX
 * transaction, once started, runs to its end (TX_DS or MAX_RT) whatever CE does, so a pulse of any
 * length starts one; after it, CE low -> standby-I, CE high -> the next payload (at once when the
 * radio is still in TX, after 130 µs when it was in RX for an ACK) or standby-II. RX ends when CE
 * falls or PRIM_RX is cleared. Register writes are accepted in every state; a CONFIG write takes
 * effect at once (PWR_UP = 0 powers down at once, abandoning whatever was in progress).
 *
 * On-air time (§7.7): (8 * (1 preamble + AW + payload + CRC bytes) + 9 PCF bits) / data rate.
 *
 * Enhanced ShockBurst (§7.3, §7.4, §7.8):
 *   - PTX: the PID (2 bits) advances for each new payload and stays for its retransmissions. When
 *     EN_AA.ENAA_P0 is set and the payload was not written with W_TX_PAYLOAD_NOACK, the PTX waits
 *     for an ACK on pipe 0 (ERX_P0 enabled, address RX_ADDR_P0, which must equal TX_ADDR; RX_PW_P0
 *     does not matter; the ACK's PID must be the packet's). The ACK must have arrived ARD
 *     (250 µs * (ARD + 1)) after the end of the packet, when the retransmission starts: "the ARD
 *     time must never be shorter than the sum of the startup time and the time on-air for the ACK
 *     packet" (§7.4.2). ACK -> TX_DS and the payload leaves the FIFO (RX_DR too and the payload into
 *     the RX FIFO, pipe 0, when the ACK carries one; an ACK payload that finds the RX FIFO full is
 *     refused like any packet, so the PTX retransmits). No ACK -> retransmit at ARD after the end
 *     of the try, up to ARC times, then MAX_RT: the payload stays in the FIFO and nothing is sent
 *     until MAX_RT is cleared *and* CE rises again or a new payload is written (§7.8.7: "a toggle of
 *     the CE starts a new transmitting sequence of the same packet"; clearing MAX_RT alone restarts
 *     nothing). Without an ACK to wait for, TX_DS comes at the end of the packet. So every
 *     transmission ends with TX_DS or MAX_RT, unless PWR_UP is cleared or the TX FIFO is flushed
 *     under it (reported).
 *   - REUSE_TX_PL (§7.4.2, Table 20): the last payload stays in the FIFO (and keeps its PID) after
 *     TX_DS until W_TX_PAYLOAD or FLUSH_TX; each transmission needs a CE rising edge.
 *   - PRX, in RX on the packet's channel and data rate with the same address width and CRC length,
 *     listening since the packet's preamble at the latest: it accepts a packet when its address
 *     matches an enabled pipe (EN_RXADDR), the CRC is good, the length fits (RX_PW_Px, which must
 *     be 1..32, or 1..32 with dynamic payload length, FEATURE.EN_DPL and DYNPD.DPL_Px; 0 bytes are
 *     only used in empty ACK packets, §7.3.3.1) and the RX FIFO has room (else: dropped, no ACK).
 *     On a pipe with auto-ACK, a packet with the PID and CRC of the last one accepted on that pipe
 *     is a retransmission: not delivered, but still acknowledged (§7.3.3.2). An accepted packet sets
 *     RX_DR. With EN_AA for the pipe and NO_ACK clear, the PRX turns round (130 µs), sends the ACK to
 *     the pipe's address with the packet's PID, and turns back to RX (130 µs); it hears nothing
 *     meanwhile. With EN_ACK_PAY the ACK carries the oldest ACK payload queued for that pipe; that
 *     payload leaves the TX FIFO, with TX_DS, when the next new packet arrives on the pipe (§7.8.4:
 *     "the TX_DS IRQ for the ACK packet payload is asserted after a new packet from PTX is
 *     received"); a lost ACK is resent with the same payload for the retransmission.
 *   - The CRC (§7.3.5: CRC-8 X^8+X^2+X+1 or CRC-16 X^16+X^12+X^5+1, initial value all ones, over
 *     address, PCF and payload) is computed for the duplicate check; a corrupted packet is one the
 *     air marked with crc_ok = 0.
 * IRQ (§8.5): active low, the OR of RX_DR, TX_DS and MAX_RT not masked in CONFIG.
 *
 * The air: a packet goes on the air through env->air.transmit when its transmission starts; the
 * air calls nrf24_air_receive on every other radio when its last bit has arrived. No air (transmit
 * NULL): a transmission finds no receiver.
 *
 * Choices where the datasheet is silent, said here once: the NO_ACK bit of an ACK packet is set (so
 * no radio ever acknowledges an acknowledgement); an ACK payload is chosen when the packet it
 * acknowledges arrives; the PCF is always sent, ShockBurst compatibility mode (no PCF: 9 bits less
 * on the air) is not distinguished; duplicate detection only on pipes with auto-ACK (it needs the
 * PCF's PID); a receiver listening by the end of the preamble catches the packet (this absorbs the
 * cycle rounding between boards where two turnarounds meet).
 *
 * Received power detector (§6.4). RPD is 1 when power above -64 dBm is on the channel the radio
 * receives on; the air has no path loss, so any other radio's packet (as the air traces it, muted
 * senders excepted) or constant carrier on that channel counts: radios on one bench are centimetres
 * apart (0 dBm less ~40 dB at a metre is well above -64 dBm). "The RPD can be read out at any time
 * while nRF24L01+ is in receive mode": it is 1 if such power was on the channel in the last
 * Tdelay_AGC = 40 µs of the receive period; "the RPD status is latched when a valid packet is
 * received" (address and CRC) and "at the end of a receive period" (CE low, PRIM_RX cleared, power
 * down): outside receive mode it reads the latched value. The datasheet calls it correct only after
 * Tstby2a + Tdelay_AGC = 170 µs in RX; earlier reads follow the same rule (channel scanners such as
 * RF24's read it after 128 µs, and find carriers on real chips). Reset value 0.
 *
 * Constant carrier (Appendix C, "Constant carrier wave output for testing"): with RF_SETUP.CONT_WAVE
 * (and PLL_LOCK) set, PWR_UP = 1, PRIM_RX = 0 and CE high the radio sends an unmodulated carrier on
 * RF_CH, which other radios' RPD sees. Packets sent meanwhile are modelled as without it.
 *
 * Beyond the datasheet, as real chips do it, said once in the log (counted) but no failure:
 *   - SETUP_AW = 00, "illegal" in Table 28: real chips use 2-byte addresses (the promiscuous-sniffing
 *     trick published by Travis Goodspeed in 2011, and RF24's channel scanner, rely on it); so does
 *     the model;
 *   - R_RX_PAYLOAD reading fewer bytes than the payload: "payload is deleted from FIFO after it is
 *     read" (Table 20), whatever was clocked: the rest is lost;
 *   - R_RX_PAYLOAD reading more bytes than the payload (drivers that read their buffer's size with
 *     dynamic payload length do): the payload is read and deleted; the extra bytes are undefined
 *     on the chip, the model gives 0x00.
 *
 * Not modelled, reported loudly through env->log (and `failed` set in strict mode): the reserved
 * RF_DR 11 setting, RX_PW > 32, writes to reserved or read-only registers and to reserved bits,
 * reads past a register, PLL_LOCK without CONT_WAVE, commands without the FEATURE bit they need,
 * unknown commands, partial bytes on the pins, both SPI interfaces in one command, SPI during
 * power-on reset, a full TX FIFO written, an empty RX FIFO read (R_RX_PAYLOAD, and R_RX_PL_WID,
 * which reads 0: the datasheet defines both only for the payload on top of the FIFO), FLUSH_RX while
 * an ACK is being sent, REUSE_TX_PL during a transmission or with nothing to reuse, FLUSH_TX under a
 * transmission, an ACK payload without dynamic payload length, an ACK that arrives after the PTX's
 * ARD closed its window (ARD too short). Output power (RF_PWR) and LNA gain are accepted silently:
 * the air has no range model.
 */
#include "nrf24.h"

#include <ctype.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* --- register map (§9.1, Table 28) ------------------------------------------------------------ */
enum {
	NRF24_CONFIG = 0x00,
	NRF24_EN_AA = 0x01,
	NRF24_EN_RXADDR = 0x02,
	NRF24_SETUP_AW = 0x03,
	NRF24_SETUP_RETR = 0x04,
	NRF24_RF_CH = 0x05,
	NRF24_RF_SETUP = 0x06,
	NRF24_STATUS = 0x07,
	NRF24_OBSERVE_TX = 0x08,
	NRF24_RPD = 0x09,
	NRF24_RX_ADDR_P0 = 0x0A,
	NRF24_RX_ADDR_P1 = 0x0B,
	NRF24_RX_ADDR_P2 = 0x0C, /* .. P5 = 0x0F */
	NRF24_TX_ADDR = 0x10,
	NRF24_RX_PW_P0 = 0x11, /* .. P5 = 0x16 */
	NRF24_FIFO_STATUS = 0x17,
	NRF24_DYNPD = 0x1C,
	NRF24_FEATURE = 0x1D,
};

/* CONFIG */
#define CONFIG_MASK_RX_DR (1u << 6)
#define CONFIG_MASK_TX_DS (1u << 5)
#define CONFIG_MASK_MAX_RT (1u << 4)
#define CONFIG_EN_CRC (1u << 3)  /* forced high while any EN_AA bit is high */
#define CONFIG_CRCO (1u << 2)    /* 0: 1 byte CRC, 1: 2 bytes */
#define CONFIG_PWR_UP (1u << 1)
#define CONFIG_PRIM_RX (1u << 0)
/* STATUS */
#define STATUS_RX_DR (1u << 6)
#define STATUS_TX_DS (1u << 5)
#define STATUS_MAX_RT (1u << 4)
#define STATUS_FLAGS (STATUS_RX_DR | STATUS_TX_DS | STATUS_MAX_RT)
#define STATUS_RX_P_NO_SHIFT 1
#define STATUS_RX_P_NO_EMPTY 7u  /* 111: RX FIFO empty */
#define STATUS_TX_FULL (1u << 0)
#define STATUS_RESERVED (1u << 7)
/* SETUP_AW: AW 1:0, 01/10/11 -> 3/4/5 bytes; 00 "illegal", 2 bytes on real chips */
#define SETUP_AW_MASK 0x03u
#define SETUP_AW_ILLEGAL 0u
#define SETUP_AW_OFFSET 2u       /* width = AW + 2 */
/* SETUP_RETR: ARD 7:4 (250 µs * (ARD + 1), end of a packet to the start of its retransmission), ARC 3:0 */
#define SETUP_RETR_ARD_SHIFT 4
#define SETUP_RETR_ARC_MASK 0x0Fu
/* RF_SETUP */
#define RF_SETUP_CONT_WAVE (1u << 7)
#define RF_SETUP_RF_DR_LOW (1u << 5)
#define RF_SETUP_PLL_LOCK (1u << 4)
#define RF_SETUP_RF_DR_HIGH (1u << 3)
/* OBSERVE_TX: PLOS_CNT 7:4, ARC_CNT 3:0 */
#define OBSERVE_PLOS_SHIFT 4
#define OBSERVE_CNT_MASK 0x0Fu
#define OBSERVE_PLOS_MAX 15u
/* FIFO_STATUS */
#define FIFO_TX_REUSE (1u << 6)
#define FIFO_TX_FULL (1u << 5)
#define FIFO_TX_EMPTY (1u << 4)
#define FIFO_RX_FULL (1u << 1)
#define FIFO_RX_EMPTY (1u << 0)
/* FEATURE */
#define FEATURE_EN_DPL (1u << 2)
#define FEATURE_EN_ACK_PAY (1u << 1)
#define FEATURE_EN_DYN_ACK (1u << 0)
/* EN_AA, EN_RXADDR, DYNPD: one bit per pipe */
#define PIPE_BIT(p) (1u << (p))

typedef enum { REG_RESERVED = 0, REG_RW, REG_RO, REG_STATUS, REG_ADDR } reg_kind_t;

typedef struct reg_info {
	const char *name;
	reg_kind_t kind;
	uint8_t reset;   /* every byte of an address register */
	uint8_t defined; /* bits that exist: the others read 0 ("only 0 allowed") */
} reg_info_t;

static const reg_info_t REGS[NRF24_REG_COUNT] = {
	[NRF24_CONFIG] = {"CONFIG", REG_RW, 0x08, 0x7F},
	[NRF24_EN_AA] = {"EN_AA", REG_RW, 0x3F, 0x3F},
	[NRF24_EN_RXADDR] = {"EN_RXADDR", REG_RW, 0x03, 0x3F},
	[NRF24_SETUP_AW] = {"SETUP_AW", REG_RW, 0x03, 0x03},
	[NRF24_SETUP_RETR] = {"SETUP_RETR", REG_RW, 0x03, 0xFF},
	[NRF24_RF_CH] = {"RF_CH", REG_RW, 0x02, 0x7F},
	[NRF24_RF_SETUP] = {"RF_SETUP", REG_RW, 0x0E, 0xBF},
	[NRF24_STATUS] = {"STATUS", REG_STATUS, 0x0E, 0x7F},
	[NRF24_OBSERVE_TX] = {"OBSERVE_TX", REG_RO, 0x00, 0xFF},
	[NRF24_RPD] = {"RPD", REG_RO, 0x00, 0x01},
	[NRF24_RX_ADDR_P0] = {"RX_ADDR_P0", REG_ADDR, 0xE7, 0xFF},
	[NRF24_RX_ADDR_P1] = {"RX_ADDR_P1", REG_ADDR, 0xC2, 0xFF},
	[NRF24_RX_ADDR_P2] = {"RX_ADDR_P2", REG_RW, 0xC3, 0xFF},
	[NRF24_RX_ADDR_P2 + 1] = {"RX_ADDR_P3", REG_RW, 0xC4, 0xFF},
	[NRF24_RX_ADDR_P2 + 2] = {"RX_ADDR_P4", REG_RW, 0xC5, 0xFF},
	[NRF24_RX_ADDR_P2 + 3] = {"RX_ADDR_P5", REG_RW, 0xC6, 0xFF},
	[NRF24_TX_ADDR] = {"TX_ADDR", REG_ADDR, 0xE7, 0xFF},
	[NRF24_RX_PW_P0] = {"RX_PW_P0", REG_RW, 0x00, 0x3F},
	[NRF24_RX_PW_P0 + 1] = {"RX_PW_P1", REG_RW, 0x00, 0x3F},
	[NRF24_RX_PW_P0 + 2] = {"RX_PW_P2", REG_RW, 0x00, 0x3F},
	[NRF24_RX_PW_P0 + 3] = {"RX_PW_P3", REG_RW, 0x00, 0x3F},
	[NRF24_RX_PW_P0 + 4] = {"RX_PW_P4", REG_RW, 0x00, 0x3F},
	[NRF24_RX_PW_P0 + 5] = {"RX_PW_P5", REG_RW, 0x00, 0x3F},
	[NRF24_FIFO_STATUS] = {"FIFO_STATUS", REG_RO, 0x11, 0x73},
	[NRF24_DYNPD] = {"DYNPD", REG_RW, 0x00, 0x3F},
	[NRF24_FEATURE] = {"FEATURE", REG_RW, 0x00, 0x07},
};

/* --- SPI commands (§8.3.1, Table 20) ---------------------------------------------------------- */
#define CMD_REGISTER_MASK 0xE0u
#define CMD_R_REGISTER 0x00u      /* 000A AAAA */
#define CMD_W_REGISTER 0x20u      /* 001A AAAA */
#define CMD_ADDR_MASK 0x1Fu
#define CMD_R_RX_PL_WID 0x60u
#define CMD_R_RX_PAYLOAD 0x61u
#define CMD_W_TX_PAYLOAD 0xA0u
#define CMD_W_ACK_PAYLOAD 0xA8u   /* 1010 1PPP */
#define CMD_W_ACK_PAYLOAD_MASK 0xF8u
#define CMD_ACK_PIPE_MASK 0x07u
#define CMD_W_TX_PAYLOAD_NOACK 0xB0u
#define CMD_FLUSH_TX 0xE1u
#define CMD_FLUSH_RX 0xE2u
#define CMD_REUSE_TX_PL 0xE3u
#define CMD_ACTIVATE 0x50u        /* nRF24L01 (non-plus) only, followed by ... */
#define CMD_ACTIVATE_KEY 0x73u    /* ... this byte */
#define CMD_NOP 0xFFu
#define SPI_IDLE_OUT 0x00u        /* MISO during bytes that carry no data out */
#define SPI_BITS 8u
#define SPI_MSB 7u

/* --- timing (§6.1.7 Table 16, §7.4.2, §7.7) ----------------------------------------------------- */
#define NS_PER_US 1000ull
#define NS_PER_S 1000000000ull
#define NRF24_TPOR_NS (100000ull * NS_PER_US)  /* power on reset (Figure 4 / Table 16): 100 ms */
#define NRF24_TPOR_US (NRF24_TPOR_NS / NS_PER_US)
#define NRF24_TPD2STBY_NS (1500ull * NS_PER_US) /* power down -> standby-I: 1.5 ms */
#define NRF24_TSTBY2A_NS (130ull * NS_PER_US)   /* standby -> TX/RX, and the TX <-> RX turnarounds */
#define NRF24_TDELAY_AGC_NS (40ull * NS_PER_US)  /* §6.4: RPD settles this long after RX begins */
#define NRF24_ARD_STEP_NS (250ull * NS_PER_US)  /* ARD: 250 µs * (ARD + 1) */
#define AIR_PREAMBLE_BYTES 1u                   /* §7.3.1 */
#define AIR_PCF_BITS 9u                         /* §7.3.3: 6-bit length, 2-bit PID, NO_ACK */
#define AIR_BITS_PER_BYTE 8u
#define RATE_250K 250u                          /* §6.3 (RF_SETUP RF_DR_LOW:RF_DR_HIGH = 10) */
#define RATE_1M 1000u                           /* 00 */
#define RATE_2M 2000u                           /* 01 */
#define BITS_PER_KBIT 1000ull
#define PID_MASK 0x03u                          /* §7.3.3.2: 2 bits */
#define PCF_LEN_BITS 6u
#define PCF_PID_BITS 2u
/* §7.3.5 CRC */
#define CRC8_POLY 0x07u        /* X^8 + X^2 + X + 1 */
#define CRC8_INIT 0xFFu
#define CRC16_POLY 0x1021u     /* X^16 + X^12 + X^5 + 1 */
#define CRC16_INIT 0xFFFFu
#define CRC8_WIDTH 8u
#define CRC16_WIDTH 16u
#define CRC_BYTES_SHORT 1u
#define CRC_BYTES_LONG 2u

/* A receiver that is listening by the end of the preamble still detects the address. */
#define RX_LOCK_BITS (AIR_PREAMBLE_BYTES * AIR_BITS_PER_BYTE)

/* simavr's frequency when an ELF names none (docs/parts.md: "else 1 MHz"). */
#define NRF24_FALLBACK_HZ 1000000u
#define NRF24_LOG_LEN 240
#define NRF24_NOTE_REPEAT 8 /* reports of one kind logged before the rest are only counted */

/* Kinds of loud report (each is counted; the first NRF24_NOTE_REPEAT of a kind are logged). */
typedef enum {
	NOTE_POR = 0,
	NOTE_RESERVED_REGISTER,
	NOTE_RESERVED_BITS,
	NOTE_READ_ONLY,
	NOTE_SHORT_ADDRESS,
	NOTE_PAYLOAD_READ,
	NOTE_TEST_MODE,
	NOTE_ILLEGAL_VALUE,
	NOTE_LENGTH,
	NOTE_TX_FULL,
	NOTE_RX_EMPTY,
	NOTE_FEATURE_OFF,
	NOTE_UNKNOWN_COMMAND,
	NOTE_SPI_MIXED,
	NOTE_PARTIAL_BYTE,
	NOTE_REUSE,
	NOTE_FLUSH,
	NOTE_ACK_PAYLOAD_DPL,
	NOTE_ACTIVATE,
	NOTE_FREQUENCY,
	NOTE_LATE_ACK,
	NOTE_COUNT
} nrf24_note_t;

_Static_assert(NOTE_COUNT <= NRF24_NOTE_KINDS, "nrf24_t.note_count is too small");

static const char *const STATE_NAMES[NRF24_STATE_COUNT] = {
	[NRF24_POWER_DOWN] = "power-down",     [NRF24_START_UP] = "start-up",
	[NRF24_STANDBY_I] = "standby-I",       [NRF24_STANDBY_II] = "standby-II",
	[NRF24_RX_SETTLING] = "rx-settling",   [NRF24_RX] = "rx",
	[NRF24_TX_SETTLING] = "tx-settling",   [NRF24_TX] = "tx",
	[NRF24_TX_ACK_WAIT] = "tx-ack-wait",   [NRF24_ACK_SETTLING] = "ack-settling",
	[NRF24_ACK_TX] = "ack-tx",             [NRF24_ACK_RETURN] = "ack-return",
};

static void nrf24_evaluate(nrf24_t *r, uint64_t t);
static bool nrf24_rpd(nrf24_t *r, uint64_t t);
static void nrf24_update_carrier(nrf24_t *r);
static avr_cycle_count_t nrf24_timer(avr_t *avr, avr_cycle_count_t when, void *param);

/* --- reports ---------------------------------------------------------------------------------- */

static void nrf24_say(nrf24_t *r, const char *text)
{
	if (r->log)
		r->log(r->log_ctx, r->name, text);
	else
		fprintf(stderr, "%s: %s\n", r->name, text);
}

static void nrf24_note(nrf24_t *r, nrf24_note_t kind, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

static void nrf24_report(nrf24_t *r, nrf24_note_t kind, bool fails, const char *fmt, va_list ap);

/* Unmodelled or undefined use: logged loudly, counted, and a failure in strict mode. */
static void nrf24_note(nrf24_t *r, nrf24_note_t kind, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	nrf24_report(r, kind, true, fmt, ap);
	va_end(ap);
}

static void nrf24_tell(nrf24_t *r, nrf24_note_t kind, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* Use beyond the datasheet that the model follows as real chips do: logged and counted, no failure. */
static void nrf24_tell(nrf24_t *r, nrf24_note_t kind, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	nrf24_report(r, kind, false, fmt, ap);
	va_end(ap);
}

static void nrf24_report(nrf24_t *r, nrf24_note_t kind, bool fails, const char *fmt, va_list ap)
{
	r->reports++;
	if (r->strict && fails)
		r->failed = true;
	uint16_t seen = r->note_count[kind];
	if (seen < UINT16_MAX)
		r->note_count[kind]++;
	if (seen >= NRF24_NOTE_REPEAT)
		return;
	char text[NRF24_LOG_LEN];
	int n = vsnprintf(text, sizeof(text), fmt, ap);
	if (seen + 1 == NRF24_NOTE_REPEAT && n >= 0 && (size_t)n < sizeof(text))
		snprintf(text + n, sizeof(text) - (size_t)n, " (further reports of this kind are only counted)");
	nrf24_say(r, text);
}

/* --- time ------------------------------------------------------------------------------------- */

static uint64_t nrf24_hz(nrf24_t *r)
{
	if (r->avr->frequency)
		return r->avr->frequency;
	nrf24_note(r, NOTE_FREQUENCY, "the board's clock frequency is 0: timing as if %u Hz", NRF24_FALLBACK_HZ);
	return NRF24_FALLBACK_HZ;
}

static uint64_t nrf24_now_ns(nrf24_t *r)
{
	return (uint64_t)(((unsigned __int128)r->avr->cycle * NS_PER_S) / nrf24_hz(r));
}

/* Arm the part's one timer for the absolute time t_ns (the first cycle at or after it). Chained
 * events add their delays to the exact time of the previous event, never to a rounded cycle. */
static void nrf24_schedule(nrf24_t *r, uint64_t t_ns)
{
	r->event_ns = t_ns;
	unsigned __int128 num = (unsigned __int128)t_ns * nrf24_hz(r);
	uint64_t cycle = (uint64_t)((num + NS_PER_S - 1) / NS_PER_S);
	uint64_t delay = cycle > r->avr->cycle ? cycle - r->avr->cycle : 0;
	avr_cycle_timer_register(r->avr, delay, nrf24_timer, r);
}

static void nrf24_unschedule(nrf24_t *r)
{
	avr_cycle_timer_cancel(r->avr, nrf24_timer, r);
}

/* --- settings --------------------------------------------------------------------------------- */

static bool cfg(const nrf24_t *r, uint8_t bit)
{
	return (r->reg[NRF24_CONFIG] & bit) != 0;
}

static uint8_t nrf24_aw(const nrf24_t *r)
{
	return (uint8_t)((r->reg[NRF24_SETUP_AW] & SETUP_AW_MASK) + SETUP_AW_OFFSET);
}

static uint8_t nrf24_crc_bytes(const nrf24_t *r)
{
	if (!cfg(r, CONFIG_EN_CRC) && !r->reg[NRF24_EN_AA])
		return 0;
	return cfg(r, CONFIG_CRCO) ? CRC_BYTES_LONG : CRC_BYTES_SHORT;
}

static uint16_t nrf24_rate_kbps(const nrf24_t *r)
{
	uint8_t s = r->reg[NRF24_RF_SETUP];
	if (s & RF_SETUP_RF_DR_LOW)
		return RATE_250K; /* 10; the reserved 11 is reported and taken as 250 kbps */
	return (s & RF_SETUP_RF_DR_HIGH) ? RATE_2M : RATE_1M;
}

static bool nrf24_dpl(const nrf24_t *r, uint8_t pipe)
{
	return (r->reg[NRF24_FEATURE] & FEATURE_EN_DPL) && (r->reg[NRF24_DYNPD] & PIPE_BIT(pipe));
}

static uint64_t airtime_ns(uint8_t aw, uint8_t len, uint8_t crc_bytes, uint16_t rate_kbps)
{
	uint64_t bits = (uint64_t)AIR_BITS_PER_BYTE * (AIR_PREAMBLE_BYTES + aw + len + crc_bytes) + AIR_PCF_BITS;
	return bits * NS_PER_S / ((uint64_t)rate_kbps * BITS_PER_KBIT);
}

uint64_t nrf24_airtime_ns(const nrf24_t *r, uint8_t payload_len)
{
	return airtime_ns(nrf24_aw(r), payload_len, nrf24_crc_bytes(r), nrf24_rate_kbps(r));
}

static uint64_t nrf24_ard_ns(const nrf24_t *r)
{
	return NRF24_ARD_STEP_NS * ((r->reg[NRF24_SETUP_RETR] >> SETUP_RETR_ARD_SHIFT) + 1u);
}

/* The five address bytes of a pipe, LSByte first (P2..P5: own LSByte, P1's upper bytes). */
static void nrf24_pipe_address(const nrf24_t *r, uint8_t pipe, uint8_t out[NRF24_ADDR_MAX])
{
	if (pipe == 0) {
		memcpy(out, r->rx_addr_p0, NRF24_ADDR_MAX);
		return;
	}
	memcpy(out, r->rx_addr_p1, NRF24_ADDR_MAX);
	if (pipe > 1)
		out[0] = r->reg[NRF24_RX_ADDR_P2 + pipe - 2];
}

/* --- STATUS, FIFO_STATUS, IRQ ------------------------------------------------------------------ */

static uint8_t nrf24_status(const nrf24_t *r)
{
	uint8_t s = r->reg[NRF24_STATUS] & STATUS_FLAGS;
	uint8_t pipe = r->rx_count ? r->rx[0].pipe : STATUS_RX_P_NO_EMPTY;
	s |= (uint8_t)(pipe << STATUS_RX_P_NO_SHIFT);
	if (r->tx_count == NRF24_FIFO_DEPTH)
		s |= STATUS_TX_FULL;
	return s;
}

static uint8_t nrf24_fifo_status(const nrf24_t *r)
{
	uint8_t s = 0;
	if (r->reuse)
		s |= FIFO_TX_REUSE;
	if (r->tx_count == NRF24_FIFO_DEPTH)
		s |= FIFO_TX_FULL;
	if (r->tx_count == 0)
		s |= FIFO_TX_EMPTY;
	if (r->rx_count == NRF24_FIFO_DEPTH)
		s |= FIFO_RX_FULL;
	if (r->rx_count == 0)
		s |= FIFO_RX_EMPTY;
	return s;
}

/* IRQ pin: active low, asserted while a STATUS flag is set and its CONFIG mask bit is clear. */
static void nrf24_update_irq(nrf24_t *r)
{
	uint8_t flags = r->reg[NRF24_STATUS];
	uint8_t masks = r->reg[NRF24_CONFIG];
	bool asserted = ((flags & STATUS_RX_DR) && !(masks & CONFIG_MASK_RX_DR)) ||
	                ((flags & STATUS_TX_DS) && !(masks & CONFIG_MASK_TX_DS)) ||
	                ((flags & STATUS_MAX_RT) && !(masks & CONFIG_MASK_MAX_RT));
	bool level = !asserted;
	if (level != r->irq_level) {
		r->irq_level = level;
		avr_raise_irq(r->irq + NRF24_IRQ_IRQ, level);
	}
}

static void nrf24_set_flags(nrf24_t *r, uint8_t flags)
{
	r->reg[NRF24_STATUS] |= flags;
	nrf24_update_irq(r);
}

/* --- FIFOs ------------------------------------------------------------------------------------ */

static void nrf24_rx_push(nrf24_t *r, uint8_t pipe, const uint8_t *data, uint8_t len)
{
	nrf24_rx_entry_t *e = &r->rx[r->rx_count++];
	e->pipe = pipe;
	e->len = len;
	memcpy(e->data, data, len);
}

static void nrf24_rx_pop(nrf24_t *r)
{
	memmove(&r->rx[0], &r->rx[1], (size_t)(r->rx_count - 1) * sizeof(r->rx[0]));
	r->rx_count--;
}

static void nrf24_tx_remove(nrf24_t *r, int index)
{
	memmove(&r->tx[index], &r->tx[index + 1], (size_t)(r->tx_count - index - 1) * sizeof(r->tx[0]));
	r->tx_count--;
}

static int nrf24_tx_find(const nrf24_t *r, uint32_t serial)
{
	for (int i = 0; serial && i < r->tx_count; i++)
		if (r->tx[i].serial == serial)
			return i;
	return -1;
}

static bool nrf24_tx_ready(const nrf24_t *r)
{
	return r->tx_count > 0 && !r->tx_hold;
}

/* A PTX transaction is in progress: it runs to its end (TX_DS or MAX_RT). */
static bool nrf24_ptx_busy(const nrf24_t *r)
{
	return r->state == NRF24_TX_SETTLING || r->state == NRF24_TX || r->state == NRF24_TX_ACK_WAIT;
}

/* --- CRC (§7.3.5), for the duplicate check ----------------------------------------------------- */

typedef struct crc_acc {
	uint16_t value, poly, top;
	unsigned width;
} crc_acc_t;

static void crc_bits(crc_acc_t *c, uint32_t bits, unsigned count)
{
	uint16_t mask = (uint16_t)((1u << c->width) - 1u);
	for (unsigned i = count; i-- > 0;) {
		unsigned in = (bits >> i) & 1u;
		unsigned out = (c->value & c->top) != 0;
		c->value = (uint16_t)((c->value << 1) & mask);
		if (in ^ out)
			c->value ^= c->poly;
	}
}

/* Over the address (MSByte first on the air), the PCF (length, PID, NO_ACK) and the payload. */
static uint16_t packet_crc(const lle_air_packet_t *p)
{
	crc_acc_t c;
	if (p->crc_bytes == CRC_BYTES_LONG)
		c = (crc_acc_t){.value = CRC16_INIT, .poly = CRC16_POLY, .width = CRC16_WIDTH};
	else if (p->crc_bytes == CRC_BYTES_SHORT)
		c = (crc_acc_t){.value = CRC8_INIT, .poly = CRC8_POLY, .width = CRC8_WIDTH};
	else
		return 0;
	c.top = (uint16_t)(1u << (c.width - 1));
	for (int i = p->address_width; i-- > 0;)
		crc_bits(&c, p->address[i], AIR_BITS_PER_BYTE);
	crc_bits(&c, p->len, PCF_LEN_BITS);
	crc_bits(&c, p->pid, PCF_PID_BITS);
	crc_bits(&c, p->no_ack, 1);
	for (int i = 0; i < p->len; i++)
		crc_bits(&c, p->payload[i], AIR_BITS_PER_BYTE);
	return c.value;
}

/* --- the radio -------------------------------------------------------------------------------- */

static void nrf24_packet_header(const nrf24_t *r, lle_air_packet_t *p)
{
	memset(p, 0, sizeof(*p));
	p->channel = r->reg[NRF24_RF_CH];
	p->rate_kbps = nrf24_rate_kbps(r);
	p->address_width = nrf24_aw(r);
	p->crc_bytes = nrf24_crc_bytes(r);
	p->crc_ok = 1;
}

static void nrf24_air_send(nrf24_t *r, const lle_air_packet_t *p, uint64_t airtime)
{
	if (r->air.transmit)
		r->air.transmit(r->air.ctx, p, airtime);
}

/* A new transmit sequence (a payload's first try, or a retry after MAX_RT): ARC_CNT starts at 0. */
static void nrf24_transmit(nrf24_t *r, uint64_t t);

static void nrf24_start_sequence(nrf24_t *r, uint64_t t, bool settle)
{
	r->reg[NRF24_OBSERVE_TX] &= (uint8_t)~OBSERVE_CNT_MASK;
	if (settle) {
		r->state = NRF24_TX_SETTLING;
		nrf24_schedule(r, t + NRF24_TSTBY2A_NS);
	} else {
		nrf24_transmit(r, t);
	}
}

/* The head of the TX FIFO goes on the air at t (first try or retransmission). */
static void nrf24_transmit(nrf24_t *r, uint64_t t)
{
	if (r->tx_count == 0) { /* flushed while settling or waiting (reported then): nothing to send */
		r->state = NRF24_STANDBY_I;
		nrf24_evaluate(r, t);
		return;
	}
	nrf24_tx_entry_t *e = &r->tx[0];
	if (!e->sent) {
		r->pid = (uint8_t)((r->pid + 1u) & PID_MASK);
		e->sent = true;
	}
	lle_air_packet_t p;
	nrf24_packet_header(r, &p);
	memcpy(p.address, r->tx_addr, NRF24_ADDR_MAX);
	p.pid = r->pid;
	p.no_ack = e->no_ack;
	p.len = e->len;
	memcpy(p.payload, e->data, e->len);
	if (r->tx_pid != r->pid)
		r->ack_window_closed = false; /* a new packet: a late ACK can no longer be for the old one */
	r->tx_expect_ack = (r->reg[NRF24_EN_AA] & PIPE_BIT(0)) && !e->no_ack;
	r->tx_pid = r->pid;
	uint64_t air = airtime_ns(p.address_width, p.len, p.crc_bytes, p.rate_kbps);
	r->tx_end_ns = t + air;
	r->state = NRF24_TX;
	r->packets_sent++;
	nrf24_schedule(r, r->tx_end_ns);
	nrf24_air_send(r, &p, air);
}

/* What a PTX does when a transaction is over at t: the next payload, or standby. */
static void nrf24_after_transaction(nrf24_t *r, uint64_t t, bool in_rx)
{
	if (cfg(r, CONFIG_PWR_UP) && r->ce && !cfg(r, CONFIG_PRIM_RX) && nrf24_tx_ready(r)) {
		nrf24_start_sequence(r, t, in_rx); /* still in TX: at once; back from RX: turnaround */
		return;
	}
	r->state = r->ce ? NRF24_STANDBY_II : NRF24_STANDBY_I;
	nrf24_evaluate(r, t);
}

/* TX_DS: the packet was acknowledged (or needed no ACK). */
static void nrf24_tx_done(nrf24_t *r, uint64_t t, bool in_rx)
{
	if (r->tx_count) {
		if (r->reuse) {
			r->tx[0].done = true;
			r->tx_hold = true; /* REUSE_TX_PL: each transmission starts with a CE pulse (§7.4.2) */
		} else {
			r->last_tx = r->tx[0];
			r->last_tx_valid = true;
			nrf24_tx_remove(r, 0);
		}
	}
	nrf24_set_flags(r, STATUS_TX_DS);
	nrf24_after_transaction(r, t, in_rx);
}

/* MAX_RT: ARC retransmissions without an ACK. The payload stays; PLOS_CNT counts the loss. */
static void nrf24_max_rt(nrf24_t *r, uint64_t t)
{
	uint8_t plos = r->reg[NRF24_OBSERVE_TX] >> OBSERVE_PLOS_SHIFT;
	if (plos < OBSERVE_PLOS_MAX)
		plos++;
	r->reg[NRF24_OBSERVE_TX] = (uint8_t)((plos << OBSERVE_PLOS_SHIFT) | (r->reg[NRF24_OBSERVE_TX] & OBSERVE_CNT_MASK));
	r->tx_hold = true;
	nrf24_set_flags(r, STATUS_MAX_RT);
	nrf24_after_transaction(r, t, true);
}

/* PRX: the ACK for the packet just received goes on the air after the turnaround. */
static void nrf24_ack_send(nrf24_t *r, uint64_t t)
{
	lle_air_packet_t p;
	nrf24_packet_header(r, &p);
	nrf24_pipe_address(r, r->ack_pipe, p.address);
	p.pid = r->ack_pid;
	p.no_ack = 1; /* the datasheet is silent: no radio acknowledges an acknowledgement */
	p.ack = 1;
	int i = nrf24_tx_find(r, r->ack_serial);
	if (i >= 0) {
		p.len = r->tx[i].len;
		memcpy(p.payload, r->tx[i].data, p.len);
	}
	uint64_t air = airtime_ns(p.address_width, p.len, p.crc_bytes, p.rate_kbps);
	r->state = NRF24_ACK_TX;
	r->acks_sent++;
	nrf24_schedule(r, t + air);
	nrf24_air_send(r, &p, air);
}

/* The part's one timer: the timed transition of the present state is due. */
static avr_cycle_count_t nrf24_timer(avr_t *avr, avr_cycle_count_t when, void *param)
{
	(void)avr;
	(void)when;
	nrf24_t *r = param;
	uint64_t t = r->event_ns;
	switch (r->state) {
	case NRF24_START_UP:
		r->state = NRF24_STANDBY_I;
		nrf24_evaluate(r, t);
		break;
	case NRF24_RX_SETTLING:
		r->state = NRF24_RX;
		r->rx_since_ns = t;
		break;
	case NRF24_TX_SETTLING:
		nrf24_transmit(r, t);
		break;
	case NRF24_TX: /* the packet's last bit has left */
		if (r->tx_expect_ack) {
			r->state = NRF24_TX_ACK_WAIT;
			nrf24_schedule(r, t + nrf24_ard_ns(r));
		} else {
			nrf24_tx_done(r, t, false);
		}
		break;
	case NRF24_TX_ACK_WAIT: { /* ARD elapsed without an ACK */
		r->missed_try_end_ns = r->tx_end_ns;
		r->ack_window_closed = true;
		uint8_t arc_cnt = r->reg[NRF24_OBSERVE_TX] & OBSERVE_CNT_MASK;
		if (arc_cnt < (r->reg[NRF24_SETUP_RETR] & SETUP_RETR_ARC_MASK)) {
			r->reg[NRF24_OBSERVE_TX]++; /* ARC_CNT, in the low nibble, stays below 16 */
			nrf24_transmit(r, t);
		} else {
			nrf24_max_rt(r, t);
		}
		break;
	}
	case NRF24_ACK_SETTLING:
		nrf24_ack_send(r, t);
		break;
	case NRF24_ACK_TX:
		if (cfg(r, CONFIG_PRIM_RX) && r->ce) {
			r->state = NRF24_ACK_RETURN;
			nrf24_schedule(r, t + NRF24_TSTBY2A_NS);
		} else {
			r->rpd = nrf24_rpd(r, t); /* the receive period ends */
			r->state = NRF24_STANDBY_I;
			nrf24_evaluate(r, t);
		}
		break;
	case NRF24_ACK_RETURN:
		r->state = NRF24_RX;
		r->rx_since_ns = t;
		nrf24_evaluate(r, t);
		break;
	default:
		break;
	}
	return 0;
}

/* A PRX receive period: from RX requested (settling) to CE low, PRIM_RX cleared or power-down,
 * through the turnarounds of the ACKs it sends. */
static bool nrf24_receiving(const nrf24_t *r)
{
	switch (r->state) {
	case NRF24_RX_SETTLING:
	case NRF24_RX:
	case NRF24_ACK_SETTLING:
	case NRF24_ACK_TX:
	case NRF24_ACK_RETURN:
		return true;
	default:
		return false;
	}
}

/* RPD at time t (§6.4, see the top of the file): in a receive period, a valid packet in it or power on
 * the channel within the last Tdelay_AGC; else the value latched when the last one ended. */
static bool nrf24_rpd(nrf24_t *r, uint64_t t)
{
	if (!nrf24_receiving(r))
		return r->rpd;
	uint64_t from = t > NRF24_TDELAY_AGC_NS ? t - NRF24_TDELAY_AGC_NS : 0;
	if (from < r->listen_from_ns)
		from = r->listen_from_ns;
	return r->rpd_packet ||
	       (r->air.sense && r->air.sense(r->air.ctx, r->reg[NRF24_RF_CH], from, t));
}

/* Appendix C: CONT_WAVE, powered, PRIM_RX = 0 and CE high send a constant carrier on RF_CH. */
static void nrf24_update_carrier(nrf24_t *r)
{
	bool on = (r->reg[NRF24_RF_SETUP] & RF_SETUP_CONT_WAVE) && cfg(r, CONFIG_PWR_UP) && !cfg(r, CONFIG_PRIM_RX) &&
	          r->ce && r->state != NRF24_START_UP && r->state != NRF24_POWER_DOWN;
	int channel = on ? r->reg[NRF24_RF_CH] : -1;
	if (channel != r->carrier_channel && r->air.carrier)
		r->air.carrier(r->air.ctx, channel);
	r->carrier_channel = channel;
}

static void nrf24_evaluate_mode(nrf24_t *r, uint64_t t);

/* After anything that may change the mode: the mode's transitions, then what follows from a receive
 * period starting or ending (RPD) and from the carrier test mode. */
static void nrf24_evaluate(nrf24_t *r, uint64_t t)
{
	bool was_receiving = nrf24_receiving(r);
	bool rpd = nrf24_rpd(r, t);
	nrf24_evaluate_mode(r, t);
	if (was_receiving && !nrf24_receiving(r))
		r->rpd = rpd; /* latched at the end of the receive period */
	if (!was_receiving && nrf24_receiving(r)) {
		r->listen_from_ns = t;
		r->rpd_packet = false;
	}
	nrf24_update_carrier(r);
}

/*
 * Level-driven transitions (§6.1, Table 15) after anything that may change the mode: CE, CONFIG,
 * a payload written, the end of a transaction. Transactions in progress run to their end.
 */
static void nrf24_evaluate_mode(nrf24_t *r, uint64_t t)
{
	if (!cfg(r, CONFIG_PWR_UP)) {
		if (r->state != NRF24_POWER_DOWN) {
			nrf24_unschedule(r);
			r->state = NRF24_POWER_DOWN;
		}
		return;
	}
	switch (r->state) {
	case NRF24_POWER_DOWN:
		r->state = NRF24_START_UP;
		nrf24_schedule(r, t + NRF24_TPD2STBY_NS);
		return;
	case NRF24_RX_SETTLING:
	case NRF24_RX:
		if (r->ce && cfg(r, CONFIG_PRIM_RX))
			return;
		nrf24_unschedule(r);
		r->state = NRF24_STANDBY_I;
		break;
	case NRF24_STANDBY_I:
	case NRF24_STANDBY_II:
		break;
	default: /* start-up, or a transaction in progress */
		return;
	}
	if (!r->ce) {
		r->state = NRF24_STANDBY_I;
	} else if (cfg(r, CONFIG_PRIM_RX)) {
		r->state = NRF24_RX_SETTLING;
		nrf24_schedule(r, t + NRF24_TSTBY2A_NS);
	} else if (nrf24_tx_ready(r)) {
		nrf24_start_sequence(r, t, true);
	} else {
		r->state = NRF24_STANDBY_II;
	}
}

/* --- receiving -------------------------------------------------------------------------------- */

static bool crc_accepts(const nrf24_t *r, const lle_air_packet_t *p)
{
	uint8_t crc = nrf24_crc_bytes(r);
	return p->crc_bytes == crc && (crc == 0 || p->crc_ok);
}

static bool address_is(const lle_air_packet_t *p, const uint8_t address[NRF24_ADDR_MAX])
{
	return memcmp(p->address, address, p->address_width) == 0;
}

/* PTX waiting for an ACK on pipe 0. */
static void nrf24_ptx_receive(nrf24_t *r, const lle_air_packet_t *p, uint64_t t)
{
	if (!(r->reg[NRF24_EN_RXADDR] & PIPE_BIT(0)) || !address_is(p, r->rx_addr_p0) || !crc_accepts(r, p) ||
	    p->pid != r->tx_pid)
		return;
	if (p->len) {
		if (r->rx_count == NRF24_FIFO_DEPTH) {
			r->packets_dropped++;
			return; /* refused like any packet: no ACK seen, the PTX retransmits */
		}
		if (!nrf24_dpl(r, 0))
			nrf24_note(r, NOTE_ACK_PAYLOAD_DPL,
			           "ACK with a %u-byte payload received without dynamic payload length on pipe 0 "
			           "(FEATURE.EN_DPL, DYNPD.DPL_P0): the datasheet requires it; stored with its length",
			           p->len);
		nrf24_rx_push(r, 0, p->payload, p->len);
		r->reg[NRF24_STATUS] |= STATUS_RX_DR;
	}
	r->packets_received++;
	nrf24_unschedule(r);
	nrf24_tx_done(r, t, true);
}

/* A PTX whose ACK window closed at ARD sees the ACK arrive afterwards: the driver's ARD is too short
 * for the turnaround and the ACK (§7.4.2, and Table 28's SETUP_RETR note: at least 500 µs at
 * 250 kbps). The chip has left RX and misses it, like the model; said loudly, it is a driver bug. */
static void nrf24_late_ack(nrf24_t *r, const lle_air_packet_t *p, uint64_t t)
{
	if (!address_is(p, r->rx_addr_p0) || p->pid != r->tx_pid || !crc_accepts(r, p))
		return;
	uint64_t ack_ns = airtime_ns(p->address_width, p->len, p->crc_bytes, p->rate_kbps);
	nrf24_note(r, NOTE_LATE_ACK,
	           "an ACK (%u payload bytes) ended %" PRIu64 " us after its packet, later than ARD = %" PRIu64
	           " us: ARD must cover the %" PRIu64 " us turnaround and the ACK's %" PRIu64 " us on air "
	           "(datasheet 7.4.2); the PTX had left RX and misses it",
	           p->len, (uint64_t)((t - r->missed_try_end_ns) / NS_PER_US), (uint64_t)(nrf24_ard_ns(r) / NS_PER_US),
	           (uint64_t)(NRF24_TSTBY2A_NS / NS_PER_US), (uint64_t)(ack_ns / NS_PER_US));
}

/* The oldest ACK payload queued for a pipe (W_ACK_PAYLOAD), 0 for none. */
static uint32_t nrf24_ack_payload_for(const nrf24_t *r, uint8_t pipe)
{
	if (!(r->reg[NRF24_FEATURE] & FEATURE_EN_ACK_PAY))
		return 0;
	int i = nrf24_tx_find(r, r->ack_inflight[pipe]);
	if (i >= 0)
		return r->ack_inflight[pipe];
	for (i = 0; i < r->tx_count; i++)
		if (r->tx[i].ack_pipe == pipe)
			return r->tx[i].serial;
	return 0;
}

/* PRX in RX mode. */
static void nrf24_prx_receive(nrf24_t *r, const lle_air_packet_t *p, uint64_t t)
{
	uint64_t air = airtime_ns(p->address_width, p->len, p->crc_bytes, p->rate_kbps);
	uint64_t lock_ns = RX_LOCK_BITS * NS_PER_S / ((uint64_t)p->rate_kbps * BITS_PER_KBIT);
	if (r->rx_since_ns + air > t + lock_ns) { /* began listening after the preamble */
		r->packets_missed++;
		return;
	}
	int pipe = -1;
	uint8_t address[NRF24_ADDR_MAX];
	for (uint8_t i = 0; i < NRF24_PIPES && pipe < 0; i++) {
		nrf24_pipe_address(r, i, address);
		if ((r->reg[NRF24_EN_RXADDR] & PIPE_BIT(i)) && address_is(p, address))
			pipe = i;
	}
	if (pipe < 0)
		return; /* not for us */
	uint8_t width = r->reg[NRF24_RX_PW_P0 + pipe];
	bool fits = p->len > 0 && p->len <= NRF24_PAYLOAD_MAX &&
	            (nrf24_dpl(r, (uint8_t)pipe) || (width <= NRF24_PAYLOAD_MAX && p->len == width));
	if (!crc_accepts(r, p) || !fits || r->rx_count == NRF24_FIFO_DEPTH) {
		r->packets_dropped++;
		return;
	}
	r->rpd_packet = true; /* a valid packet latches RPD (§6.4) */
	bool auto_ack = (r->reg[NRF24_EN_AA] & PIPE_BIT(pipe)) != 0;
	uint16_t crc = packet_crc(p);
	bool duplicate = auto_ack && r->last_valid[pipe] && r->last_pid[pipe] == p->pid && r->last_crc[pipe] == crc;
	if (duplicate) {
		r->duplicates++;
	} else {
		nrf24_rx_push(r, (uint8_t)pipe, p->payload, p->len);
		r->packets_received++;
		r->last_valid[pipe] = true;
		r->last_pid[pipe] = p->pid;
		r->last_crc[pipe] = crc;
		uint8_t flags = STATUS_RX_DR;
		int i = nrf24_tx_find(r, r->ack_inflight[pipe]);
		if (i >= 0) { /* the new packet shows that the ACK payload arrived (§7.8.4) */
			nrf24_tx_remove(r, i);
			flags |= STATUS_TX_DS;
		}
		r->ack_inflight[pipe] = 0;
		nrf24_set_flags(r, flags);
	}
	if (!auto_ack || p->no_ack)
		return;
	r->ack_pipe = (uint8_t)pipe;
	r->ack_pid = p->pid;
	r->ack_serial = nrf24_ack_payload_for(r, (uint8_t)pipe);
	r->ack_inflight[pipe] = r->ack_serial;
	r->state = NRF24_ACK_SETTLING;
	nrf24_schedule(r, t + NRF24_TSTBY2A_NS);
}

void nrf24_air_receive(nrf24_t *r, const lle_air_packet_t *packet)
{
	if (packet->channel != r->reg[NRF24_RF_CH] || packet->rate_kbps != nrf24_rate_kbps(r) ||
	    packet->address_width != nrf24_aw(r) || !packet->rate_kbps)
		return;
	uint64_t t = nrf24_now_ns(r);
	if (r->state == NRF24_RX)
		nrf24_prx_receive(r, packet, t);
	else if (r->state == NRF24_TX_ACK_WAIT)
		nrf24_ptx_receive(r, packet, t);
	else if (r->ack_window_closed && !cfg(r, CONFIG_PRIM_RX))
		nrf24_late_ack(r, packet, t);
}

/* --- registers -------------------------------------------------------------------------------- */

/* R_REGISTER: the register's bytes, LSByte first; returns how many. */
static uint8_t nrf24_read_register(nrf24_t *r, uint8_t addr, uint8_t *out)
{
	const reg_info_t *info = &REGS[addr];
	switch (info->kind) {
	case REG_RESERVED:
		nrf24_note(r, NOTE_RESERVED_REGISTER, "R_REGISTER of reserved address 0x%02X: reads 0", addr);
		out[0] = 0;
		return 1;
	case REG_ADDR:
		memcpy(out, addr == NRF24_RX_ADDR_P0 ? r->rx_addr_p0 : addr == NRF24_RX_ADDR_P1 ? r->rx_addr_p1 : r->tx_addr,
		       NRF24_ADDR_MAX);
		return NRF24_ADDR_MAX;
	default:
		break;
	}
	switch (addr) {
	case NRF24_CONFIG:
		out[0] = (uint8_t)(r->reg[NRF24_CONFIG] | (r->reg[NRF24_EN_AA] ? CONFIG_EN_CRC : 0));
		break;
	case NRF24_STATUS:
		out[0] = nrf24_status(r);
		break;
	case NRF24_FIFO_STATUS:
		out[0] = nrf24_fifo_status(r);
		break;
	case NRF24_RPD:
		out[0] = nrf24_rpd(r, nrf24_now_ns(r));
		break;
	default:
		out[0] = r->reg[addr];
		break;
	}
	return 1;
}

/* Side effects and checks of a one-byte register write (the value is already masked and stored). */
static void nrf24_register_written(nrf24_t *r, uint8_t addr, uint8_t v)
{
	switch (addr) {
	case NRF24_CONFIG:
		nrf24_update_irq(r);
		nrf24_evaluate(r, nrf24_now_ns(r));
		break;
	case NRF24_SETUP_AW:
		if ((v & SETUP_AW_MASK) == SETUP_AW_ILLEGAL)
			nrf24_tell(r, NOTE_SHORT_ADDRESS, "SETUP_AW = 00, illegal in the datasheet: 2-byte addresses, as on "
			           "real chips");
		break;
	case NRF24_RF_CH: /* PLOS_CNT is reset by writing RF_CH */
		r->reg[NRF24_OBSERVE_TX] &= OBSERVE_CNT_MASK;
		nrf24_update_carrier(r);
		break;
	case NRF24_RF_SETUP:
		if ((v & RF_SETUP_PLL_LOCK) && !(v & RF_SETUP_CONT_WAVE))
			nrf24_note(r, NOTE_TEST_MODE, "RF_SETUP.PLL_LOCK without CONT_WAVE (forced PLL lock) is not modelled");
		if ((v & RF_SETUP_RF_DR_LOW) && (v & RF_SETUP_RF_DR_HIGH))
			nrf24_note(r, NOTE_ILLEGAL_VALUE, "RF_SETUP data rate 11 is reserved: the model uses 250 kbps");
		nrf24_update_carrier(r);
		break;
	default:
		if (addr >= NRF24_RX_PW_P0 && addr < NRF24_RX_PW_P0 + NRF24_PIPES && v > NRF24_PAYLOAD_MAX)
			nrf24_note(r, NOTE_ILLEGAL_VALUE, "%s = %u is illegal (1..32 bytes, 0 = pipe unused): the pipe "
			           "accepts nothing", REGS[addr].name, v);
		break;
	}
}

/* W_REGISTER, at CSN rising: n data bytes, LSByte first. */
static void nrf24_write_register(nrf24_t *r, uint8_t addr, const uint8_t *data, uint8_t n)
{
	const reg_info_t *info = &REGS[addr];
	uint8_t width = info->kind == REG_ADDR ? NRF24_ADDR_MAX : 1;
	if (info->kind == REG_RESERVED) {
		nrf24_note(r, NOTE_RESERVED_REGISTER, "W_REGISTER to reserved address 0x%02X: ignored", addr);
		return;
	}
	if (info->kind == REG_RO) {
		nrf24_note(r, NOTE_READ_ONLY, "W_REGISTER to read-only %s: ignored", info->name);
		return;
	}
	if (n > width)
		nrf24_note(r, NOTE_LENGTH, "W_REGISTER %s with %u data bytes, the register has %u: the rest ignored",
		           info->name, n, width);
	if (info->kind == REG_ADDR) { /* a short write keeps the upper bytes */
		uint8_t *dst = addr == NRF24_RX_ADDR_P0 ? r->rx_addr_p0 : addr == NRF24_RX_ADDR_P1 ? r->rx_addr_p1 : r->tx_addr;
		memcpy(dst, data, n < width ? n : width);
		return;
	}
	uint8_t v = data[0];
	if (addr == NRF24_STATUS) {
		if (v & STATUS_RESERVED)
			nrf24_note(r, NOTE_RESERVED_BITS, "W_REGISTER STATUS = 0x%02X: bit 7 is reserved (only 0 allowed)", v);
		r->reg[NRF24_STATUS] &= (uint8_t)~(v & STATUS_FLAGS); /* write 1 to clear; RX_P_NO, TX_FULL read-only */
		nrf24_update_irq(r);
		return;
	}
	if (v & ~info->defined)
		nrf24_note(r, NOTE_RESERVED_BITS, "W_REGISTER %s = 0x%02X sets reserved bits 0x%02X (only 0 allowed): "
		           "they read 0", info->name, v, (uint8_t)(v & ~info->defined));
	v &= info->defined;
	r->reg[addr] = v;
	nrf24_register_written(r, addr, v);
}

/* --- SPI commands ----------------------------------------------------------------------------- */

static const char *command_name(uint8_t cmd)
{
	if ((cmd & CMD_REGISTER_MASK) == CMD_R_REGISTER)
		return "R_REGISTER";
	if ((cmd & CMD_REGISTER_MASK) == CMD_W_REGISTER)
		return "W_REGISTER";
	if ((cmd & CMD_W_ACK_PAYLOAD_MASK) == CMD_W_ACK_PAYLOAD)
		return "W_ACK_PAYLOAD";
	switch (cmd) {
	case CMD_R_RX_PL_WID: return "R_RX_PL_WID";
	case CMD_R_RX_PAYLOAD: return "R_RX_PAYLOAD";
	case CMD_W_TX_PAYLOAD: return "W_TX_PAYLOAD";
	case CMD_W_TX_PAYLOAD_NOACK: return "W_TX_PAYLOAD_NOACK";
	case CMD_FLUSH_TX: return "FLUSH_TX";
	case CMD_FLUSH_RX: return "FLUSH_RX";
	case CMD_REUSE_TX_PL: return "REUSE_TX_PL";
	case CMD_ACTIVATE: return "ACTIVATE";
	case CMD_NOP: return "NOP";
	default: return "unknown";
	}
}

/* The command byte has arrived: snapshot what it shifts out, note how many bytes it takes. */
static void nrf24_decode(nrf24_t *r, uint8_t cmd)
{
	nrf24_spi_t *s = &r->spi;
	s->cmd = cmd;
	s->in_max = 0;
	s->out_len = 0;
	if ((cmd & CMD_REGISTER_MASK) == CMD_R_REGISTER) {
		s->out_len = nrf24_read_register(r, cmd & CMD_ADDR_MASK, s->out);
	} else if ((cmd & CMD_REGISTER_MASK) == CMD_W_REGISTER) {
		s->in_max = REGS[cmd & CMD_ADDR_MASK].kind == REG_ADDR ? NRF24_ADDR_MAX : 1;
	} else if ((cmd & CMD_W_ACK_PAYLOAD_MASK) == CMD_W_ACK_PAYLOAD || cmd == CMD_W_TX_PAYLOAD ||
	           cmd == CMD_W_TX_PAYLOAD_NOACK) {
		s->in_max = NRF24_PAYLOAD_MAX;
	} else if (cmd == CMD_R_RX_PAYLOAD) {
		if (r->rx_count) {
			s->out_len = r->rx[0].len;
			memcpy(s->out, r->rx[0].data, s->out_len);
		} else {
			nrf24_note(r, NOTE_RX_EMPTY, "R_RX_PAYLOAD with the RX FIFO empty: reads 0x%02X", SPI_IDLE_OUT);
		}
	} else if (cmd == CMD_R_RX_PL_WID) {
		if (!(r->reg[NRF24_FEATURE] & FEATURE_EN_DPL))
			nrf24_note(r, NOTE_FEATURE_OFF, "R_RX_PL_WID without FEATURE.EN_DPL: the command is not enabled");
		else if (!r->rx_count)
			nrf24_note(r, NOTE_RX_EMPTY, "R_RX_PL_WID with the RX FIFO empty: reads 0");
		s->out[0] = (r->reg[NRF24_FEATURE] & FEATURE_EN_DPL) && r->rx_count ? r->rx[0].len : 0;
		s->out_len = 1;
	} else if (cmd == CMD_ACTIVATE) {
		s->in_max = 1;
	} else if (cmd != CMD_FLUSH_TX && cmd != CMD_FLUSH_RX && cmd != CMD_REUSE_TX_PL && cmd != CMD_NOP) {
		nrf24_note(r, NOTE_UNKNOWN_COMMAND, "unknown SPI command 0x%02X: ignored", cmd);
	}
}

/* One byte in, the answer out (STATUS for the command byte, then the command's data). */
static uint8_t nrf24_spi_byte(nrf24_t *r, uint8_t in)
{
	nrf24_spi_t *s = &r->spi;
	if (s->via_bytes && s->via_pins)
		nrf24_note(r, NOTE_SPI_MIXED, "one SPI command carried on both SPI_IN and the SCK/MOSI pins: "
		           "they are one bus on the chip");
	uint64_t now = nrf24_now_ns(r);
	if (now < r->por_end_ns && !r->note_count[NOTE_POR])
		nrf24_note(r, NOTE_POR, "SPI at %" PRIu64 " us, before the power-on reset ends at %" PRIu64 " us: "
		           "undefined on the chip, answered by the model (said once)", (uint64_t)(now / NS_PER_US),
		           (uint64_t)(r->por_end_ns / NS_PER_US));
	uint8_t reply;
	if (s->count == 0) {
		reply = nrf24_status(r);
		nrf24_decode(r, in);
	} else {
		uint8_t index = (uint8_t)(s->count - 1);
		uint8_t takes = s->out_len > s->in_max ? s->out_len : s->in_max;
		reply = index < s->out_len ? s->out[index] : SPI_IDLE_OUT;
		if (index < s->in_max)
			s->in[s->in_len++] = in;
		else if (index >= takes && !s->overrun_said && s->cmd == CMD_R_RX_PAYLOAD && takes) {
			s->overrun_said = true;
			nrf24_tell(r, NOTE_PAYLOAD_READ, "R_RX_PAYLOAD read past the %u-byte payload: the extra bytes are "
			           "undefined on the chip, 0x00 here", takes);
		} else if (index >= takes && !s->overrun_said) {
			s->overrun_said = true;
			nrf24_note(r, NOTE_LENGTH, "%s (0x%02X) takes %u data bytes, more were clocked: they carry 0x%02X "
			           "out and are ignored", command_name(s->cmd), s->cmd, takes, SPI_IDLE_OUT);
		}
	}
	if (s->count < UINT8_MAX)
		s->count++;
	return reply;
}

/* The answer for the next byte of the command (pin-level interface: presented before its clock). */
static uint8_t nrf24_next_out(nrf24_t *r)
{
	const nrf24_spi_t *s = &r->spi;
	if (s->count == 0)
		return nrf24_status(r);
	uint8_t index = (uint8_t)(s->count - 1);
	return index < s->out_len ? s->out[index] : SPI_IDLE_OUT;
}

static void nrf24_push_tx(nrf24_t *r, uint8_t ack_pipe, bool no_ack)
{
	nrf24_spi_t *s = &r->spi;
	if (r->reuse && ack_pipe == NRF24_NOT_ACK_PAYLOAD) { /* W_TX_PAYLOAD ends reuse */
		r->reuse = false;
		if (r->tx_count && r->tx[0].done)
			nrf24_tx_remove(r, 0);
	}
	if (r->tx_count == NRF24_FIFO_DEPTH) {
		nrf24_note(r, NOTE_TX_FULL, "%s with the TX FIFO full: the payload is lost", command_name(s->cmd));
		return;
	}
	nrf24_tx_entry_t *e = &r->tx[r->tx_count++];
	memset(e, 0, sizeof(*e));
	e->len = s->in_len;
	memcpy(e->data, s->in, s->in_len);
	e->ack_pipe = ack_pipe;
	e->no_ack = no_ack;
	if (++r->tx_serial == 0) /* 0 means "no entry" */
		++r->tx_serial;
	e->serial = r->tx_serial;
	if (ack_pipe == NRF24_NOT_ACK_PAYLOAD && !(r->reg[NRF24_STATUS] & STATUS_MAX_RT))
		r->tx_hold = false; /* a payload written starts sending from standby-II */
	nrf24_evaluate(r, nrf24_now_ns(r));
}

static void nrf24_flush_tx(nrf24_t *r)
{
	if (nrf24_ptx_busy(r))
		nrf24_note(r, NOTE_FLUSH, "FLUSH_TX during a transmission (%s): not specified; the model sends no "
		           "retransmission and the transaction ends without TX_DS or MAX_RT unless the ACK comes",
		           nrf24_state_name(r));
	r->tx_count = 0;
	r->reuse = false;
	memset(r->ack_inflight, 0, sizeof(r->ack_inflight));
	r->ack_serial = 0;
}

static void nrf24_reuse(nrf24_t *r)
{
	if (nrf24_ptx_busy(r))
		nrf24_note(r, NOTE_REUSE, "REUSE_TX_PL during a transmission (%s): the datasheet forbids it",
		           nrf24_state_name(r));
	if (r->tx_count == 0 && r->last_tx_valid) { /* the last payload sent comes back */
		r->tx[0] = r->last_tx;
		r->tx[0].done = true;
		r->tx_count = 1;
	} else if (r->tx_count == 0) {
		nrf24_note(r, NOTE_REUSE, "REUSE_TX_PL with nothing ever sent: ignored");
		return;
	}
	r->reuse = true; /* a payload not yet sent is reused from its first transmission on */
}

/* CSN rising: the command takes effect. */
static void nrf24_commit(nrf24_t *r)
{
	nrf24_spi_t *s = &r->spi;
	if (s->count == 0)
		return;
	uint8_t cmd = s->cmd;
	if ((cmd & CMD_REGISTER_MASK) == CMD_W_REGISTER) {
		if (s->in_len)
			nrf24_write_register(r, cmd & CMD_ADDR_MASK, s->in, s->in_len);
		else
			nrf24_note(r, NOTE_LENGTH, "W_REGISTER 0x%02X without data bytes: nothing written", cmd & CMD_ADDR_MASK);
		return;
	}
	if ((cmd & CMD_W_ACK_PAYLOAD_MASK) == CMD_W_ACK_PAYLOAD || cmd == CMD_W_TX_PAYLOAD || cmd == CMD_W_TX_PAYLOAD_NOACK) {
		uint8_t pipe = cmd & CMD_ACK_PIPE_MASK;
		if (!s->in_len)
			nrf24_note(r, NOTE_LENGTH, "%s without data bytes: nothing written", command_name(cmd));
		else if (cmd == CMD_W_TX_PAYLOAD)
			nrf24_push_tx(r, NRF24_NOT_ACK_PAYLOAD, false);
		else if (cmd == CMD_W_TX_PAYLOAD_NOACK && !(r->reg[NRF24_FEATURE] & FEATURE_EN_DYN_ACK))
			nrf24_note(r, NOTE_FEATURE_OFF, "W_TX_PAYLOAD_NOACK without FEATURE.EN_DYN_ACK: ignored");
		else if (cmd == CMD_W_TX_PAYLOAD_NOACK)
			nrf24_push_tx(r, NRF24_NOT_ACK_PAYLOAD, true);
		else if (!(r->reg[NRF24_FEATURE] & FEATURE_EN_ACK_PAY))
			nrf24_note(r, NOTE_FEATURE_OFF, "W_ACK_PAYLOAD without FEATURE.EN_ACK_PAY: ignored");
		else if (pipe >= NRF24_PIPES)
			nrf24_note(r, NOTE_ILLEGAL_VALUE, "W_ACK_PAYLOAD for pipe %u (0..5): ignored", pipe);
		else
			nrf24_push_tx(r, pipe, false);
		return;
	}
	switch (cmd) {
	case CMD_R_RX_PAYLOAD: /* the payload leaves the FIFO once read, however much of it (Table 20) */
		if (s->count > 1 && r->rx_count) {
			if (s->count - 1 < r->rx[0].len)
				nrf24_tell(r, NOTE_PAYLOAD_READ, "R_RX_PAYLOAD read %u of the %u-byte payload: the rest is "
				           "deleted with it", s->count - 1, r->rx[0].len);
			nrf24_rx_pop(r);
		}
		break;
	case CMD_FLUSH_TX:
		nrf24_flush_tx(r);
		break;
	case CMD_FLUSH_RX:
		if (r->state == NRF24_ACK_SETTLING || r->state == NRF24_ACK_TX)
			nrf24_note(r, NOTE_FLUSH, "FLUSH_RX while an acknowledgement is being sent: the datasheet says "
			           "it should not be executed then");
		r->rx_count = 0;
		break;
	case CMD_REUSE_TX_PL:
		nrf24_reuse(r);
		break;
	case CMD_ACTIVATE:
		if (s->in_len != 1 || s->in[0] != CMD_ACTIVATE_KEY)
			nrf24_note(r, NOTE_ACTIVATE, "ACTIVATE (nRF24L01 only) without its 0x%02X key: ignored", CMD_ACTIVATE_KEY);
		break; /* with the key: a no-op on the nRF24L01+ */
	default:
		break;
	}
}

/* --- hooks ------------------------------------------------------------------------------------ */

static void nrf24_drive_miso(nrf24_t *r, bool level, bool floating)
{
	if (level == r->miso_level && floating == r->miso_floating)
		return;
	r->miso_level = level;
	r->miso_floating = floating;
	avr_raise_irq_float(r->irq + NRF24_IRQ_MISO, level, floating);
}

/* Hook for CSN: falling starts a command, rising makes it take effect. */
static void nrf24_csn_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	nrf24_t *r = param;
	bool high = value != 0;
	if (high == r->csn_high)
		return;
	r->csn_high = high;
	nrf24_spi_t *s = &r->spi;
	if (!high) {
		memset(s, 0, sizeof(*s));
		s->selected = true;
		s->shift_out = nrf24_status(r);
		nrf24_drive_miso(r, (s->shift_out >> SPI_MSB) & 1u, false);
		return;
	}
	if (s->bits)
		nrf24_note(r, NOTE_PARTIAL_BYTE, "CSN rose after %u bits of a byte on the SPI pins: the bits are ignored",
		           s->bits);
	s->selected = false;
	nrf24_commit(r);
	nrf24_drive_miso(r, r->miso_level, true);
}

/* Hook for SPI_IN: a whole byte from the SPI master; the answer goes out at once on SPI_OUT. */
static void nrf24_spi_in_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	nrf24_t *r = param;
	if (!r->spi.selected)
		return; /* CSN high: the chip is not listening and MISO floats */
	r->spi.via_bytes = true;
	uint8_t reply = nrf24_spi_byte(r, (uint8_t)value);
	avr_raise_irq(r->irq + NRF24_IRQ_SPI_OUT, reply);
}

/* Hook for SCK: sample MOSI on the rising edge, present the next MISO bit on the falling edge. */
static void nrf24_sck_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	nrf24_t *r = param;
	bool level = value != 0;
	if (level == r->sck)
		return;
	r->sck = level;
	nrf24_spi_t *s = &r->spi;
	if (!s->selected)
		return;
	if (level) {
		s->shift_in = (uint8_t)((s->shift_in << 1) | r->mosi);
		if (++s->bits == SPI_BITS) {
			s->via_pins = true;
			nrf24_spi_byte(r, s->shift_in);
			s->bits = 0;
			s->shift_in = 0;
			s->shift_out = nrf24_next_out(r);
		}
		return;
	}
	nrf24_drive_miso(r, (s->shift_out >> (SPI_MSB - s->bits)) & 1u, false);
}

/* Hook for MOSI: only its level at SCK rising edges matters. */
static void nrf24_mosi_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	((nrf24_t *)param)->mosi = value != 0;
}

/* Hook for CE: a level; a rising edge also re-arms transmission after MAX_RT or REUSE_TX_PL. */
static void nrf24_ce_hook(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	nrf24_t *r = param;
	bool level = value != 0;
	if (level == r->ce)
		return;
	r->ce = level;
	if (level && !(r->reg[NRF24_STATUS] & STATUS_MAX_RT))
		r->tx_hold = false;
	nrf24_evaluate(r, nrf24_now_ns(r));
}

/* --- life cycle ------------------------------------------------------------------------------- */

static void nrf24_reset_registers(nrf24_t *r)
{
	for (int a = 0; a < NRF24_REG_COUNT; a++)
		r->reg[a] = REGS[a].kind == REG_ADDR ? 0 : REGS[a].reset;
	r->reg[NRF24_STATUS] = 0; /* flags clear; RX_P_NO and TX_FULL are derived (reset 0x0E) */
	r->reg[NRF24_FIFO_STATUS] = 0; /* derived (reset 0x11) */
	memset(r->rx_addr_p0, REGS[NRF24_RX_ADDR_P0].reset, NRF24_ADDR_MAX);
	memset(r->rx_addr_p1, REGS[NRF24_RX_ADDR_P1].reset, NRF24_ADDR_MAX);
	memset(r->tx_addr, REGS[NRF24_TX_ADDR].reset, NRF24_ADDR_MAX);
}

void nrf24_init(avr_t *avr, nrf24_t *r, const char *name, const lle_part_env_t *env, uint64_t por_ns)
{
	memset(r, 0, sizeof(*r));
	r->avr = avr;
	snprintf(r->name, sizeof(r->name), "%s", name ? name : "nrf24");
	if (env) {
		r->log = env->log;
		r->log_ctx = env->log_ctx;
		r->strict = env->strict;
		r->air = env->air;
	}
	/* simavr copies the names (strdup); its prototype just lacks the inner const. */
	r->irq = avr_alloc_irq(&avr->irq_pool, 0, NRF24_IRQ_COUNT, (const char **)nrf24_irq_names);
	nrf24_reset_registers(r);
	r->state = NRF24_POWER_DOWN;
	r->carrier_channel = -1;
	r->csn_high = true; /* deselected until CSN is seen low */
	r->por_end_ns = nrf24_now_ns(r) + por_ns;
	r->irq_level = true;
	avr_raise_irq(r->irq + NRF24_IRQ_IRQ, 1);
	r->miso_floating = true;
	avr_raise_irq_float(r->irq + NRF24_IRQ_MISO, 0, 1);

	avr_irq_register_notify(r->irq + NRF24_IRQ_SPI_IN, nrf24_spi_in_hook, r);
	avr_irq_register_notify(r->irq + NRF24_IRQ_CSN, nrf24_csn_hook, r);
	avr_irq_register_notify(r->irq + NRF24_IRQ_CE, nrf24_ce_hook, r);
	avr_irq_register_notify(r->irq + NRF24_IRQ_SCK, nrf24_sck_hook, r);
	avr_irq_register_notify(r->irq + NRF24_IRQ_MOSI, nrf24_mosi_hook, r);
}

void nrf24_release(nrf24_t *r)
{
	if (!r->irq)
		return;
	nrf24_unschedule(r);
	avr_free_irq(r->irq, NRF24_IRQ_COUNT);
	r->irq = NULL;
}

const char *nrf24_state_name(const nrf24_t *r)
{
	return r->state < NRF24_STATE_COUNT ? STATE_NAMES[r->state] : "?";
}

/* --- the bench's view ------------------------------------------------------------------------- */

#define NRF24_CONFIG_POR_US "por_us"

/* Config: "por_us=<n>": the power-on reset still to run at init, in µs (default 0: over, see the top
 * of this file; NRF24_TPOR_NS is the datasheet's). */
static int nrf24_kind_init(avr_t *avr, void *part, const char *name, const char *config,
                           const lle_part_env_t *env, char *err, size_t err_len)
{
	uint64_t por_ns = 0;
	const char *word = config ? config : "";
	for (;;) {
		while (isspace((unsigned char)*word))
			word++;
		if (!*word)
			break;
		size_t len = strcspn(word, " \t\r\n");
		const char *eq = memchr(word, '=', len);
		size_t key_len = eq ? (size_t)(eq - word) : len;
		if (eq && key_len == strlen(NRF24_CONFIG_POR_US) && strncmp(word, NRF24_CONFIG_POR_US, key_len) == 0) {
			char *end;
			unsigned long long us = strtoull(eq + 1, &end, 10);
			if (end == eq + 1 || end != word + len || eq[1] == '-') {
				snprintf(err, err_len, "%s must be a whole number of microseconds", NRF24_CONFIG_POR_US);
				return -1;
			}
			por_ns = (uint64_t)us * NS_PER_US;
		} else {
			snprintf(err, err_len, "unknown config key '%.*s' (nrf24 takes %s=<us>, e.g. %llu for the "
			         "datasheet's power-on reset)", (int)key_len, word, NRF24_CONFIG_POR_US,
			         (unsigned long long)NRF24_TPOR_US);
			return -1;
		}
		word += len;
	}
	nrf24_init(avr, part, name, env, por_ns);
	return 0;
}

static avr_irq_t *nrf24_kind_irqs(void *part)
{
	return ((nrf24_t *)part)->irq;
}

static void nrf24_kind_release(void *part)
{
	nrf24_release(part);
}

/* kind->failed: strict mode's verdict. */
static int nrf24_kind_failed(const void *part)
{
	return ((const nrf24_t *)part)->failed;
}

const lle_part_kind_t nrf24_kind = {
	.failed = nrf24_kind_failed,
	.kind = "nrf24",
	.size = sizeof(nrf24_t),
	.irq_count = NRF24_IRQ_COUNT,
	.irq_names = nrf24_irq_names,
	.init = nrf24_kind_init,
	.irqs = nrf24_kind_irqs,
	.release = nrf24_kind_release,
};
