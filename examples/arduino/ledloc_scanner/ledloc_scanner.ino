/*
 * ledloc_scanner — an Arduino UNO sketch for the ledloc bench, written as a user of the paper's rig
 * would: the Arduino core's pinMode/digitalWrite, millis/micros (Timer0) and the interrupt-driven
 * Serial, no ledloc code but the tags (ledloc_tags.c). It multiplexes the LED floor through the four
 * 74HC574 latches and the 74HC138 and answers a line protocol on Serial at 115200 baud:
 *
 *   PING          -> PONG <millis> <micros>
 *   LED <r> <c>   -> OK LED <r> <c>     (LED row r, column c lit from the next refresh on)
 *   CLEAR         -> OK CLEAR           (every LED off)
 *   anything else -> ERR <the line>
 *
 * Pins and wiring as fixtures/boards/rev-a.toml has them (tests/examples/test_arduino.py checks
 * these tables against the board file): the data bus on D2..D9, latch k clocked by LATCH_CP[k],
 * the decoder's E3 on A4, its address A0..A2 on bus bits 0..2; latch k's output b lights row
 * LATCH_ROW_BASE[k] + b, decoder output Yj sinks column j of each latch's eight columns.
 */
#include <Arduino.h>

const uint8_t BUS[8] = {2, 3, 4, 5, 6, 7, 8, 9};
const uint8_t LATCH_CP[4] = {A0, A1, A2, A3};
const uint8_t DECODER_E3 = A4;
const uint8_t LATCH_ROW_BASE[4] = {0, 8, 0, 8};
const uint8_t LATCH_COL_BASE[4] = {0, 0, 8, 8};
const uint8_t LATCHES = 4;
const uint8_t PHASES = 8;        /* decoder outputs */
const uint8_t LATCH_ROWS = 8;    /* a latch's outputs */
const unsigned long PHASE_US = 1000;
const uint8_t LINE_MAX = 32;

static uint8_t frame[PHASES][LATCHES]; /* bit b of frame[p][k]: latch k's output b in phase p */
static char line[LINE_MAX + 1];
static uint8_t line_len;

static void put_bus(uint8_t value)
{
	for (uint8_t bit = 0; bit < 8; bit++)
		digitalWrite(BUS[bit], (value >> bit) & 1 ? HIGH : LOW);
}

/* One decoder phase: the decoder off while the bus carries the latches' bytes and then the
 * address (the 74HC138 would glitch a wrong column otherwise), each latch loaded on its clock's
 * rising edge, one write after its data, then the decoder on. */
static void show_phase(uint8_t phase)
{
	digitalWrite(DECODER_E3, LOW);
	for (uint8_t k = 0; k < LATCHES; k++) {
		put_bus(frame[phase][k]);
		digitalWrite(LATCH_CP[k], HIGH);
		digitalWrite(LATCH_CP[k], LOW);
	}
	put_bus(phase);
	digitalWrite(DECODER_E3, HIGH);
}

static bool set_led(int r, int c)
{
	for (uint8_t k = 0; k < LATCHES; k++) {
		int bit = r - LATCH_ROW_BASE[k], phase = c - LATCH_COL_BASE[k];
		if (bit >= 0 && bit < LATCH_ROWS && phase >= 0 && phase < PHASES) {
			frame[phase][k] |= (uint8_t)(1u << bit);
			return true;
		}
	}
	return false;
}

static void answer(const char *text)
{
	if (strcmp(text, "PING") == 0) {
		Serial.print("PONG ");
		Serial.print(millis());
		Serial.print(' ');
		Serial.println(micros());
		return;
	}
	if (strcmp(text, "CLEAR") == 0) {
		memset(frame, 0, sizeof(frame));
		Serial.println("OK CLEAR");
		return;
	}
	int r, c;
	if (sscanf(text, "LED %d %d", &r, &c) == 2 && set_led(r, c)) {
		Serial.print("OK LED ");
		Serial.print(r);
		Serial.print(' ');
		Serial.println(c);
		return;
	}
	Serial.print("ERR ");
	Serial.println(text);
}

static void serve_serial(void)
{
	while (Serial.available()) {
		char ch = (char)Serial.read();
		if (ch == '\r')
			continue;
		if (ch == '\n') {
			line[line_len] = '\0';
			answer(line);
			line_len = 0;
		} else if (line_len < LINE_MAX) {
			line[line_len++] = ch;
		}
	}
}

void setup()
{
	for (uint8_t bit = 0; bit < 8; bit++)
		pinMode(BUS[bit], OUTPUT);
	for (uint8_t k = 0; k < LATCHES; k++)
		pinMode(LATCH_CP[k], OUTPUT);
	pinMode(DECODER_E3, OUTPUT);
	digitalWrite(DECODER_E3, LOW);
	Serial.begin(115200);
	Serial.println("READY ledloc_scanner");
}

void loop()
{
	static uint8_t phase;
	static unsigned long since;
	if (micros() - since >= PHASE_US) {
		since += PHASE_US;
		show_phase(phase);
		phase = (uint8_t)((phase + 1) % PHASES);
	}
	serve_serial();
}
