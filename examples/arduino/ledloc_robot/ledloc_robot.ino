/*
 * ledloc_robot — an Arduino Nano sketch for the ledloc bench, written as a user of the paper's rig
 * would: its eight LDRs read with analogRead, an nRF24L01+ driven with the SPI library by the small
 * driver below, the radio's IRQ on attachInterrupt, millis (Timer0) and the interrupt-driven Serial at
 * 57600 baud. Every SEND_MS it reads the LDRs and sends their readings (analogRead >> 2, one byte
 * each) to the scanner's address without auto-acknowledgement, then prints, once the radio's IRQ
 * says the packet is out:
 *
 *   TX <packets sent> <ldr0> ... <ldr7>
 *
 * Pins and radio settings as fixtures/boards/rev-a.toml has them (tests/examples/test_arduino.py
 * checks them against the board file).
 */
#include <Arduino.h>
#include <SPI.h>

const uint8_t LDR[8] = {A0, A1, A2, A3, A4, A5, A6, A7};
const uint8_t RADIO_CSN = 10;
const uint8_t RADIO_CE = 9;
const uint8_t RADIO_IRQ = 2;
const uint8_t RADIO_CHANNEL = 76;
const uint8_t SCANNER_ADDRESS[5] = {0x31, 0x43, 0x53, 0x4C, 0x4C}; /* "LLSC1", LSByte first */
const unsigned long SEND_MS = 20;

/* nRF24L01+ Product Specification v1.0: commands (Table 20), registers (Table 28). */
const uint8_t W_REGISTER = 0x20, W_TX_PAYLOAD = 0xA0, FLUSH_TX = 0xE1, NOP = 0xFF;
const uint8_t CONFIG = 0x00, EN_AA = 0x01, SETUP_AW = 0x03, SETUP_RETR = 0x04, RF_CH = 0x05,
              RF_SETUP = 0x06, STATUS = 0x07, TX_ADDR = 0x10;
const uint8_t CONFIG_PTX = 0x4E;     /* MASK_RX_DR, EN_CRC, CRCO (2 bytes), PWR_UP; PRIM_RX = 0 */
const uint8_t RF_SETUP_1MBPS = 0x06; /* 1 Mbps, 0 dBm */
const uint8_t STATUS_FLAGS = 0x70;   /* RX_DR, TX_DS, MAX_RT: write 1 to clear */
const uint8_t TX_DS = 0x20;

static const SPISettings RADIO_SPI(8000000, MSBFIRST, SPI_MODE0); /* §8.3: mode 0, MSB first */
static volatile bool radio_irq;
static unsigned long packets, last_send;
static uint8_t readings[8];

/* One SPI command (§8.3): CSN low, the command byte (STATUS comes back), len data bytes. */
static uint8_t radio_command(uint8_t command, const uint8_t *data, uint8_t len)
{
	SPI.beginTransaction(RADIO_SPI);
	digitalWrite(RADIO_CSN, LOW);
	uint8_t status = SPI.transfer(command);
	for (uint8_t i = 0; i < len; i++)
		SPI.transfer(data[i]);
	digitalWrite(RADIO_CSN, HIGH);
	SPI.endTransaction();
	return status;
}

static void radio_write(uint8_t reg, uint8_t value)
{
	radio_command(W_REGISTER | reg, &value, 1);
}

static void on_radio_irq(void)
{
	radio_irq = true;
}

void setup()
{
	pinMode(RADIO_CSN, OUTPUT);
	digitalWrite(RADIO_CSN, HIGH);
	pinMode(RADIO_CE, OUTPUT);
	digitalWrite(RADIO_CE, LOW);
	pinMode(RADIO_IRQ, INPUT);
	SPI.begin();
	Serial.begin(57600);
	delay(100); /* the radio's power-on reset (Table 16) */
	radio_write(SETUP_AW, 0x03); /* 5-byte addresses */
	radio_write(RF_CH, RADIO_CHANNEL);
	radio_write(RF_SETUP, RF_SETUP_1MBPS);
	radio_write(EN_AA, 0x00); /* no auto-acknowledgement: nobody needs to answer */
	radio_write(SETUP_RETR, 0x00);
	radio_command(W_REGISTER | TX_ADDR, SCANNER_ADDRESS, sizeof(SCANNER_ADDRESS));
	radio_command(FLUSH_TX, NULL, 0);
	radio_write(STATUS, STATUS_FLAGS);
	radio_write(CONFIG, CONFIG_PTX);
	delay(2); /* Tpd2stby, 1.5 ms */
	attachInterrupt(digitalPinToInterrupt(RADIO_IRQ), on_radio_irq, FALLING);
	Serial.println("READY ledloc_robot");
}

void loop()
{
	if (millis() - last_send >= SEND_MS) {
		last_send = millis();
		for (uint8_t k = 0; k < 8; k++)
			readings[k] = (uint8_t)(analogRead(LDR[k]) >> 2);
		radio_command(W_TX_PAYLOAD, readings, sizeof(readings));
		digitalWrite(RADIO_CE, HIGH); /* a pulse of at least 10 us starts the transmission (§6.1.5) */
		delayMicroseconds(15);
		digitalWrite(RADIO_CE, LOW);
	}
	if (radio_irq) {
		radio_irq = false;
		uint8_t status = radio_command(NOP, NULL, 0);
		radio_write(STATUS, STATUS_FLAGS);
		if (status & TX_DS) {
			packets++;
			Serial.print("TX ");
			Serial.print(packets);
			for (uint8_t k = 0; k < 8; k++) {
				Serial.print(' ');
				Serial.print(readings[k]);
			}
			Serial.println();
		}
	}
}
