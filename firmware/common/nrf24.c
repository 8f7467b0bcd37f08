/*
 * nRF24L01+ driver; see nrf24.h. "PS §x" = nRF24L01+ Product Specification v1.0 section x.
 *
 * Facts relied on (PS §8.3, docs/parts.md "nrf24"): a command starts when CSN falls and takes
 * effect when CSN rises; the first byte shifted out is STATUS as it was *before* the command;
 * multi-byte registers are LSByte first; STATUS flags clear by writing 1; RX_P_NO = 7 when the RX
 * FIFO is empty; a transmission always ends with TX_DS or MAX_RT, and after MAX_RT the payload stays
 * in the TX FIFO until FLUSH_TX. Registers may be written in any mode; this driver changes the mode
 * bits only in standby-I (CE low), as PS §6.1.6 Table 15 expects.
 */
#include "nrf24.h"

#include "board.h"
#include "gpio.h"
#include "progmem.h"
#include "spi.h"

#include <util/delay.h>

/* ---------------------------------------------------------------- board settings -> registers */

/* PS §6.3: RF_CH 0..125, f = 2400 + RF_CH MHz. */
#define NRF24_RF_CH_MAX 125
_Static_assert(BOARD_RADIO_CHANNEL >= 0 && BOARD_RADIO_CHANNEL <= NRF24_RF_CH_MAX,
               "radio channel must be 0..125");

/* PS §6.2 / §9.1 RF_SETUP: RF_DR_LOW:RF_DR_HIGH = 00 1 Mbps, 01 2 Mbps, 10 250 kbps. */
#if BOARD_RADIO_DATA_RATE_KBPS == 250
#define NRF24_RF_DR_BITS _BV(NRF24_RF_DR_LOW)
#elif BOARD_RADIO_DATA_RATE_KBPS == 1000
#define NRF24_RF_DR_BITS 0u
#elif BOARD_RADIO_DATA_RATE_KBPS == 2000
#define NRF24_RF_DR_BITS _BV(NRF24_RF_DR_HIGH)
#else
#error "radio data_rate_kbps must be 250, 1000 or 2000"
#endif
#define NRF24_RF_SETUP_VALUE ((uint8_t)(NRF24_RF_DR_BITS | NRF24_RF_PWR_0DBM))

/* PS §9.1 SETUP_AW: 01/10/11 = 3/4/5 bytes. */
#define NRF24_AW_MIN 3
#define NRF24_SETUP_AW_VALUE ((uint8_t)(BOARD_RADIO_ADDRESS_WIDTH - NRF24_AW_MIN + 1))
_Static_assert(BOARD_RADIO_ADDRESS_WIDTH >= NRF24_AW_MIN && BOARD_RADIO_ADDRESS_WIDTH <= NRF24_MAX_ADDRESS,
               "radio address_width must be 3..5 bytes");

/* PS §9.1 CONFIG CRCO: 0 = 1 byte, 1 = 2 bytes; EN_CRC is forced on by auto-ACK anyway (PS §7.3.5). */
#if BOARD_RADIO_CRC_BYTES == 1
#define NRF24_CRC_BITS _BV(NRF24_EN_CRC)
#elif BOARD_RADIO_CRC_BYTES == 2
#define NRF24_CRC_BITS (_BV(NRF24_EN_CRC) | _BV(NRF24_CRCO))
#else
#error "radio crc_bytes must be 1 or 2"
#endif

/* PS §9.1 SETUP_RETR: ARD (7:4) = delay / 250 µs - 1 (250..4000 µs), ARC (3:0) = 0..15 retransmits. */
#define NRF24_ARD_STEP_US 250u
#define NRF24_ARD_MAX 15u
#define NRF24_ARC_MAX 15u
_Static_assert(BOARD_RADIO_AUTO_RETRANSMIT_DELAY_US % NRF24_ARD_STEP_US == 0
                   && BOARD_RADIO_AUTO_RETRANSMIT_DELAY_US >= NRF24_ARD_STEP_US
                   && BOARD_RADIO_AUTO_RETRANSMIT_DELAY_US <= NRF24_ARD_STEP_US * (NRF24_ARD_MAX + 1u),
               "radio auto_retransmit_delay_us must be a multiple of 250 in 250..4000");
_Static_assert(BOARD_RADIO_AUTO_RETRANSMIT_COUNT >= 0 && BOARD_RADIO_AUTO_RETRANSMIT_COUNT <= NRF24_ARC_MAX,
               "radio auto_retransmit_count must be 0..15");
/* PS §9.1 SETUP_RETR note: "In 250kbps mode (even when the payload is not in ACK) the ARD must be
 * 500µS or more" (no ACK payloads here, so the 1/2 Mbps limits do not apply). */
#define NRF24_ARD_MIN_250K_US 500u
_Static_assert(BOARD_RADIO_DATA_RATE_KBPS != 250 || BOARD_RADIO_AUTO_RETRANSMIT_DELAY_US >= NRF24_ARD_MIN_250K_US,
               "at 250 kbps the auto-retransmit delay must be at least 500 us");
#define NRF24_SETUP_RETR_VALUE                                                                   \
    ((uint8_t)(((BOARD_RADIO_AUTO_RETRANSMIT_DELAY_US / NRF24_ARD_STEP_US - 1u) << NRF24_ARD_SHIFT) \
               | BOARD_RADIO_AUTO_RETRANSMIT_COUNT))

/* Pipes 0 (ACKs while transmitting) and 1 (our address): auto-ACK and dynamic payload length on both
 * (PS §7.4.1: "a PTX that transmits to a PRX with DPL enabled must have the DPL_P0 bit in DYNPD
 * set"; DPL on pipe x needs ENAA_Px). */
#define NRF24_PIPE_BIT(p) ((uint8_t)(1u << (p)))
#define NRF24_PIPES_USED (NRF24_PIPE_BIT(NRF24_PIPE_PEER) | NRF24_PIPE_BIT(NRF24_PIPE_OWN))
#define NRF24_FEATURE_VALUE ((uint8_t)_BV(NRF24_EN_DPL))

/* Bounded waits, as loop counts of NRF24_TX_POLL_US delays (time only gets longer with interrupts). */
#define NRF24_TX_POLL_ROUNDS ((NRF24_TX_TIMEOUT_US + NRF24_TX_POLL_US - 1u) / NRF24_TX_POLL_US)
_Static_assert(NRF24_TX_POLL_ROUNDS <= UINT16_MAX, "TX poll bound must fit 16 bits");

nrf24_stats_t nrf24_stats;

static uint8_t config_base; /* CONFIG without PRIM_RX: masks, CRC, PWR_UP */

/* ---------------------------------------------------------------- SPI transactions */

/* CSN and CE are changed with single sbi/cbi instructions only: the scanner's display interrupt
 * rewrites other bits of the same ports (scanner/display.h). */
static inline void csn_low(void) { gpio_low(BOARD_PIN_RADIO_CSN); }
static inline void csn_high(void) { gpio_high(BOARD_PIN_RADIO_CSN); }
static inline void ce_low(void) { gpio_low(BOARD_PIN_RADIO_CE); }
static inline void ce_high(void) { gpio_high(BOARD_PIN_RADIO_CE); }

uint8_t nrf24_command(uint8_t command)
{
    csn_low();
    uint8_t status = spi_transfer(command);
    csn_high();
    return status;
}

uint8_t nrf24_status(void)
{
    return nrf24_command(NRF24_NOP);
}

void nrf24_read_regs(uint8_t reg, uint8_t *buf, uint8_t n)
{
    csn_low();
    (void)spi_transfer((uint8_t)(NRF24_R_REGISTER | (reg & NRF24_REGISTER_MASK)));
    for (uint8_t i = 0; i < n; i++)
        buf[i] = spi_transfer(NRF24_NOP); /* LSByte first (PS §8.3.1) */
    csn_high();
}

void nrf24_write_regs(uint8_t reg, const uint8_t *buf, uint8_t n)
{
    csn_low();
    (void)spi_transfer((uint8_t)(NRF24_W_REGISTER | (reg & NRF24_REGISTER_MASK)));
    for (uint8_t i = 0; i < n; i++)
        (void)spi_transfer(buf[i]);
    csn_high();
}

uint8_t nrf24_read_reg(uint8_t reg)
{
    uint8_t value;
    nrf24_read_regs(reg, &value, 1);
    return value;
}

uint8_t nrf24_write_reg(uint8_t reg, uint8_t value)
{
    csn_low();
    uint8_t status = spi_transfer((uint8_t)(NRF24_W_REGISTER | (reg & NRF24_REGISTER_MASK)));
    (void)spi_transfer(value);
    csn_high();
    return status;
}

static bool status_sane(uint8_t status)
{
    return !(status & NRF24_STATUS_RESERVED);
}

/* ---------------------------------------------------------------- init and verification */

const char *nrf24_err_name_P(nrf24_err_t err)
{
    switch (err) {
    case NRF24_OK: return PSTR("ok");
    case NRF24_ERR_NO_RESPONSE: return PSTR("no-response");
    case NRF24_ERR_VERIFY: return PSTR("verify");
    case NRF24_ERR_TX_TIMEOUT: return PSTR("tx-timeout");
    case NRF24_ERR_MAX_RT: return PSTR("max-rt");
    case NRF24_ERR_ARG: return PSTR("arg");
    }
    return PSTR("unknown");
}

static bool write_verify(uint8_t reg, uint8_t value)
{
    (void)nrf24_write_reg(reg, value);
    return nrf24_read_reg(reg) == value;
}

static bool write_verify_address(uint8_t reg, const uint8_t *address)
{
    uint8_t back[NRF24_MAX_ADDRESS];
    nrf24_write_regs(reg, address, BOARD_RADIO_ADDRESS_WIDTH);
    nrf24_read_regs(reg, back, BOARD_RADIO_ADDRESS_WIDTH);
    for (uint8_t i = 0; i < BOARD_RADIO_ADDRESS_WIDTH; i++)
        if (back[i] != address[i])
            return false;
    return true;
}

/* FEATURE (and DYNPD) exist on the nRF24L01+ at once; the older nRF24L01 keeps them locked (they read
 * 0) until ACTIVATE 0x73, which toggles the lock — so it is sent only when the write did not stick. */
static bool feature_enable(void)
{
    if (write_verify(NRF24_FEATURE, NRF24_FEATURE_VALUE))
        return true;
    csn_low();
    (void)spi_transfer(NRF24_ACTIVATE);
    (void)spi_transfer(NRF24_ACTIVATE_KEY);
    csn_high();
    return write_verify(NRF24_FEATURE, NRF24_FEATURE_VALUE);
}

nrf24_err_t nrf24_init(const uint8_t *own_address, const uint8_t *peer_address, uint8_t irq_mask)
{
    spi_init();
    gpio_output_high(BOARD_PIN_RADIO_CSN); /* no transaction */
    gpio_output_low(BOARD_PIN_RADIO_CE);   /* standby: no RX/TX while configuring */
    (void)spi_take_fault();

    /* Probe: a chip answers with a STATUS whose bit 7 is 0 and keeps what is written to SETUP_AW. */
    if (!status_sane(nrf24_status()) || spi_take_fault())
        return NRF24_ERR_NO_RESPONSE;

    config_base = (uint8_t)((irq_mask & NRF24_IRQ_MASK_ALL) | NRF24_CRC_BITS | _BV(NRF24_PWR_UP));

    bool ok = write_verify(NRF24_SETUP_AW, NRF24_SETUP_AW_VALUE)
              && write_verify(NRF24_RF_CH, BOARD_RADIO_CHANNEL)
              /* RF_SETUP bit 0 (obsolete LNA_HCURR) reads back as written: 0 here */
              && write_verify(NRF24_RF_SETUP, NRF24_RF_SETUP_VALUE)
              && write_verify(NRF24_SETUP_RETR, NRF24_SETUP_RETR_VALUE)
              && write_verify(NRF24_EN_AA, NRF24_PIPES_USED)
              && write_verify(NRF24_EN_RXADDR, NRF24_PIPE_BIT(NRF24_PIPE_OWN))
              && write_verify_address(NRF24_RX_ADDR_P1, own_address)
              && write_verify_address(NRF24_RX_ADDR_P0, peer_address)
              && write_verify_address(NRF24_TX_ADDR, peer_address)
              && feature_enable()
              && write_verify(NRF24_DYNPD, NRF24_PIPES_USED);
    if (!ok || spi_take_fault())
        return status_sane(nrf24_status()) ? NRF24_ERR_VERIFY : NRF24_ERR_NO_RESPONSE;

    (void)nrf24_command(NRF24_FLUSH_TX);
    (void)nrf24_command(NRF24_FLUSH_RX);
    (void)nrf24_write_reg(NRF24_STATUS, NRF24_IRQ_FLAGS); /* write 1 to clear (PS §9.1 STATUS) */

    /* PWR_UP last (PRIM_RX = 0, CE low): power down -> standby-I takes Tpd2stby (PS §6.1.7). There is
     * no ready flag to poll, so this is a fixed, bounded wait. */
    if (!write_verify(NRF24_CONFIG, config_base))
        return status_sane(nrf24_status()) ? NRF24_ERR_VERIFY : NRF24_ERR_NO_RESPONSE;
    _delay_us(NRF24_T_PD2STBY_US + NRF24_POWER_UP_MARGIN_US);

    return spi_take_fault() ? NRF24_ERR_NO_RESPONSE : NRF24_OK;
}

bool nrf24_alive(void)
{
    bool alive = status_sane(nrf24_status()) && nrf24_read_reg(NRF24_RF_CH) == BOARD_RADIO_CHANNEL
                 && nrf24_read_reg(NRF24_SETUP_AW) == NRF24_SETUP_AW_VALUE;
    return !spi_take_fault() && alive;
}

/* ---------------------------------------------------------------- modes */

void nrf24_standby(void)
{
    ce_low();
}

void nrf24_listen(void)
{
    ce_low(); /* mode bits change in standby-I only */
    (void)nrf24_write_reg(NRF24_EN_RXADDR, NRF24_PIPE_BIT(NRF24_PIPE_OWN));
    (void)nrf24_write_reg(NRF24_CONFIG, (uint8_t)(config_base | _BV(NRF24_PRIM_RX)));
    ce_high(); /* PS §6.1.6 Table 15: PWR_UP = 1, PRIM_RX = 1, CE = 1 -> RX after Tstby2a */
}

/* ---------------------------------------------------------------- transmit */

nrf24_err_t nrf24_send(const uint8_t *payload, uint8_t len, uint8_t *retransmits)
{
    if (retransmits)
        *retransmits = 0;
    if (len == 0 || len > NRF24_MAX_PAYLOAD)
        return NRF24_ERR_ARG;

    ce_low();
    /* PTX: pipe 0 open for the ACK (RX_ADDR_P0 = TX_ADDR since init), PRIM_RX = 0. */
    (void)nrf24_write_reg(NRF24_EN_RXADDR, NRF24_PIPES_USED);
    (void)nrf24_write_reg(NRF24_CONFIG, config_base);
    (void)nrf24_command(NRF24_FLUSH_TX); /* exactly this payload in the FIFO */
    (void)nrf24_write_reg(NRF24_STATUS, (uint8_t)(_BV(NRF24_TX_DS) | _BV(NRF24_MAX_RT)));

    csn_low();
    (void)spi_transfer(NRF24_W_TX_PAYLOAD);
    for (uint8_t i = 0; i < len; i++)
        (void)spi_transfer(payload[i]);
    csn_high();

    /* PS §6.1.5: a CE pulse of at least Thce starts the transmission of the one payload; with the
     * FIFO empty afterwards the chip returns to standby-I. */
    ce_high();
    _delay_us(NRF24_T_HCE_US);
    ce_low();

    uint8_t status = 0;
    for (uint16_t rounds = (uint16_t)NRF24_TX_POLL_ROUNDS; rounds > 0; rounds--) {
        _delay_us(NRF24_TX_POLL_US);
        status = nrf24_status();
        if (!status_sane(status))
            break;
        if (status & (_BV(NRF24_TX_DS) | _BV(NRF24_MAX_RT)))
            break;
    }

    uint8_t arc = (uint8_t)(nrf24_read_reg(NRF24_OBSERVE_TX) & NRF24_ARC_CNT_MASK);
    /* Clear both flags; the STATUS shifted out by this write is the value before it, so a flag that
     * rose after the last poll is still seen. */
    status |= nrf24_write_reg(NRF24_STATUS, (uint8_t)(_BV(NRF24_TX_DS) | _BV(NRF24_MAX_RT)));
    if (retransmits)
        *retransmits = arc;
    nrf24_stats.retransmits = (uint16_t)(nrf24_stats.retransmits + arc);

    if (spi_take_fault() || !status_sane(status)) {
        (void)nrf24_command(NRF24_FLUSH_TX);
        return NRF24_ERR_NO_RESPONSE;
    }
    if (status & _BV(NRF24_TX_DS)) {
        nrf24_stats.sent++;
        return NRF24_OK;
    }
    /* MAX_RT: the payload is still in the TX FIFO (PS §7.4.2); drop it. Neither flag: the chip did not
     * finish within the bound — drop the payload too, so the next send starts clean. */
    (void)nrf24_command(NRF24_FLUSH_TX);
    if (status & _BV(NRF24_MAX_RT)) {
        nrf24_stats.max_rt++;
        return NRF24_ERR_MAX_RT;
    }
    return NRF24_ERR_TX_TIMEOUT;
}

/* ---------------------------------------------------------------- receive */

bool nrf24_rx_pending(void)
{
    return !(nrf24_read_reg(NRF24_FIFO_STATUS) & _BV(NRF24_FIFO_RX_EMPTY));
}

nrf24_rx_t nrf24_receive(uint8_t *buf, uint8_t *len, uint8_t *pipe)
{
    uint8_t status = nrf24_status();
    if (!status_sane(status) || spi_take_fault())
        return NRF24_RX_NO_RESPONSE;
    uint8_t p = (uint8_t)((status & NRF24_RX_P_NO_MASK) >> NRF24_RX_P_NO_SHIFT);
    if (p == NRF24_PIPE_NONE)
        return NRF24_RX_EMPTY;

    csn_low();
    (void)spi_transfer(NRF24_R_RX_PL_WID);
    uint8_t width = spi_transfer(NRF24_NOP);
    csn_high();
    /* PS §8.3.1 R_RX_PL_WID: "Flush RX FIFO if the read value is larger than 32 bytes." A width of 0
     * cannot carry a payload either (PS §7.3.4: 1..32 with DPL). */
    if (width == 0 || width > NRF24_MAX_PAYLOAD) {
        (void)nrf24_command(NRF24_FLUSH_RX);
        (void)nrf24_write_reg(NRF24_STATUS, _BV(NRF24_RX_DR));
        nrf24_stats.bad_width++;
        return NRF24_RX_BAD_WIDTH;
    }

    csn_low();
    (void)spi_transfer(NRF24_R_RX_PAYLOAD);
    for (uint8_t i = 0; i < width; i++)
        buf[i] = spi_transfer(NRF24_NOP);
    csn_high(); /* the payload leaves the FIFO here */
    (void)nrf24_write_reg(NRF24_STATUS, _BV(NRF24_RX_DR));
    if (spi_take_fault())
        return NRF24_RX_NO_RESPONSE;

    nrf24_stats.received++;
    *len = width;
    *pipe = p;
    return NRF24_RX_OK;
}
