/*
 * ledloc_emu.h — the emulated bench: N AVR boards under simavr in one simulated clock.
 *
 * Data-oriented C API, loaded from Python with ctypes (harness/ledloc/emu/capi.py). Time is simulated
 * nanoseconds everywhere. Every call that can fail returns a negative LLE_ERR_* code and leaves a
 * human-readable reason in lle_bench_error(); nothing blocks in wall time.
 */
#ifndef LEDLOC_EMU_H
#define LEDLOC_EMU_H

#include <stddef.h>
#include <stdint.h>

#include "air_packet.h" /* emulator/parts/: the packet radios put on the air */

#ifdef __cplusplus
extern "C" {
#endif

#define LLE_API_VERSION 1

enum lle_status {
	LLE_OK = 0,
	LLE_ERR_ARG = -1,       /* a bad argument (unknown board, bad pin, quantum too large) */
	LLE_ERR_ELF = -2,       /* the ELF cannot be read or does not match the board description */
	LLE_ERR_CRASH = -3,     /* a board crashed (invalid opcode, invalid PC, simavr gave up) */
	LLE_ERR_HALT = -4,      /* a board stopped for good (sleep with interrupts disabled) */
	LLE_ERR_CAUSALITY = -5, /* an event would reach a board in its past: a bench bug, never ignored */
	LLE_ERR_SYS = -6,       /* an operating-system call failed (pty, memory) */
	LLE_ERR_SIMAVR = -7,    /* simavr logged an error while the board ran */
	LLE_ERR_STRICT = -8,    /* strict mode: a part was used in a way it does not model */
	LLE_ERR_UART = -9,      /* a character crossed a UART line whose two ends disagree on rate or format */
};

typedef struct lle_bench lle_bench_t;

int lle_api_version(void);

/* A bench with its seed (all randomness in parts is drawn from it). */
lle_bench_t *lle_bench_new(uint64_t seed);
void lle_bench_free(lle_bench_t *bench);
const char *lle_bench_error(const lle_bench_t *bench);

/* The lockstep quantum: the most any board may run ahead of another. It must not exceed the
 * smallest latency of any cross-board link, or an event could reach a board in its past. */
int lle_bench_set_quantum_ns(lle_bench_t *bench, uint64_t quantum_ns);
uint64_t lle_bench_quantum_ns(const lle_bench_t *bench);
/* Strict (the default): an error that simavr logs while a board runs (invalid opcode, bad memory
 * access, full timer pool), and a part used in a way it does not model or against its timing (a
 * 74HC574 set-up/hold violation, a 74HC138 address race, the radio's unmodelled use), stops the bench
 * with that message; otherwise it is only logged. Set before the parts are added. */
void lle_bench_set_strict(lle_bench_t *bench, int strict);
/* simavr's instruction batching (avr->run_cycle_limit) for every board, 1 = off. */
int lle_bench_set_batch_cycles(lle_bench_t *bench, uint64_t cycles);

/*
 * Load a board from an ELF or an Intel HEX file (told apart by content). The tags of an ELF's .mmcu
 * section (simavr's MCU and F_CPU, ledloc's board revision and role) that are present must be
 * expect_mcu, expect_f_cpu and, where given (non-NULL), expect_revision and expect_role: every
 * mismatch is refused at once with LLE_ERR_ELF. Tags that are absent (all of them for a HEX file or
 * an ELF without the section) are taken from the expectations, and lle_board_warning says so. A .mmcu
 * section anywhere but 0x910000 is refused (it corrupts the image). Voltages in mV (simavr silently
 * assumes 3300 otherwise). Returns the board index (>= 0) or a negative error.
 */
int lle_bench_add_board(lle_bench_t *bench, const char *name, const char *elf_path,
                        const char *expect_mcu, uint32_t expect_f_cpu,
                        const char *expect_revision, const char *expect_role,
                        uint32_t vcc_mv, uint32_t avcc_mv, uint32_t aref_mv);
/* One line saying what was assumed loading the board's image (missing tags), "" when nothing. */
const char *lle_board_warning(const lle_bench_t *bench, int board);
int lle_bench_board_count(const lle_bench_t *bench);
int lle_bench_board_index(const lle_bench_t *bench, const char *name);

/* Run every board to simulated time t_ns (lockstep). Returns LLE_OK or the first error; after an
 * error the bench stays stopped where it failed and the reason names the board and its PC. */
int lle_bench_run_until(lle_bench_t *bench, uint64_t t_ns);
/* As lle_bench_run_until, but return early (LLE_OK) once the board has at least min_bytes of UART
 * output waiting for the host. The bench time then lies between its start and t_ns. */
int lle_bench_run_until_uart(lle_bench_t *bench, uint64_t t_ns, int board, size_t min_bytes);
/* As lle_bench_run_until_uart, but return early once the board has max_bytes waiting or one of them
 * is `byte` (a line's end: one call per line, not per character); byte -1 waits for max_bytes only. */
int lle_bench_run_until_uart_byte(lle_bench_t *bench, uint64_t t_ns, int board, size_t max_bytes, int byte);
/* The bench time: the time every board has reached. */
uint64_t lle_bench_now_ns(const lle_bench_t *bench);

uint64_t lle_board_now_ns(const lle_bench_t *bench, int board);
uint64_t lle_board_cycles(const lle_bench_t *bench, int board);
uint32_t lle_board_frequency(const lle_bench_t *bench, int board);
uint32_t lle_board_pc(const lle_bench_t *bench, int board);
/* Cycles the board spent asleep (skipped instantly), for the awake-fraction figure. */
uint64_t lle_board_sleep_cycles(const lle_bench_t *bench, int board);
/* Cost counters: lockstep slices run, and simavr steps (instruction batches or sleep skips). */
uint64_t lle_board_slices(const lle_bench_t *bench, int board);
uint64_t lle_board_steps(const lle_bench_t *bench, int board);
/* Current level of a pin as the board drives it (port 'B'.., bit 0..7), or a negative error. */
int lle_board_pin(const lle_bench_t *bench, int board, char port, int bit);
/* The board's SPI master as the firmware configured it now: SPCR (mode, bit order) and the SCK
 * divider of f_osc from SPR1:0 and SPI2X (ATmega328P datasheet §19.5.1, Table 19-5); the VCD derives
 * the SPI pins' edges from it (src/spi_fix.c). */
int lle_spi_config(const lle_bench_t *bench, int board, uint8_t *spcr, uint32_t *divider);

/* --- resetting a board's MCU (src/reset.c; ATmega328P datasheet §10 "System Control and Reset") -- */
enum lle_reset_cause {
	LLE_RESET_POWER_ON = 0, /* MCUSR = PORF only */
	LLE_RESET_EXTERNAL,     /* the RESET pin: EXTRF (earlier flags stay set) */
	LLE_RESET_BROWN_OUT,    /* BORF */
	LLE_RESET_WATCHDOG,     /* WDRF; the watchdog stays on at its shortest timeout (§11.9.2) */
};
/* Reset the board's MCU at its present: held in reset for hold_ns (nothing executes, every pin no
 * part drives floats), then it starts from the reset vector with MCUSR telling the cause. The parts
 * on the board and the bench keep their state. Not while the bench runs. */
int lle_board_reset(lle_bench_t *bench, int board, int cause, uint64_t hold_ns);
/* MCU resets of the board since load (requested ones and the watchdog's), or a negative error. */
int64_t lle_board_resets(const lle_bench_t *bench, int board);
/* The most stack the board's firmware has used since load, in bytes: the SRAM is painted at load and
 * the stack's deepest write is the lowest unpainted address at or above static_end (the end of .data,
 * .bss and .noinit: the ELF's __heap_start; the firmware uses no heap). A negative error. */
int64_t lle_board_stack_peak(const lle_bench_t *bench, int board, uint32_t static_end);

/* --- A board's EEPROM (non-volatile: kept over every reset and power cycle, emulator/src/eeprom.c) --- */
/* Copy len bytes of the board's EEPROM from offset; a negative error outside E2END. */
int lle_eeprom_read(lle_bench_t *bench, int board, uint32_t offset, uint8_t *data, size_t len);
/* Write them, as a programmer would (not while the bench runs). */
int lle_eeprom_write(lle_bench_t *bench, int board, uint32_t offset, const uint8_t *data, size_t len);

/* --- UART0 of a board, bridged to the host -------------------------------------------------- */
/* The host line's baud rate (the default is 115200): host bytes arrive one character time apart. A
 * character that crosses the line while the firmware's USART0 (UBRR0, U2X0, UCSR0B/C, whatever the
 * order they were written in) is at a rate or frame format its receiver, or the host's, could not
 * read (ATmega328P §20.8.3) stops the bench with LLE_ERR_UART and both lines' settings. */
int lle_uart_set_baud(lle_bench_t *bench, int board, uint32_t baud);
/* The host line's frame: 5..8 data bits, parity 'N', 'E' or 'O' (the default is 8N1). */
int lle_uart_set_format(lle_bench_t *bench, int board, int data_bits, char parity);
/* Queue bytes from the host; they enter the board's receiver as its flow control allows. */
int lle_uart_write(lle_bench_t *bench, int board, const uint8_t *data, size_t len);
/* Take up to len bytes the board has transmitted; returns the count. */
size_t lle_uart_read(lle_bench_t *bench, int board, uint8_t *buf, size_t len);
size_t lle_uart_available(const lle_bench_t *bench, int board);
/* The offset of the first waiting byte from the board equal to `byte`, or -1 (none); *t_ns (if not
 * NULL) gets the simulated time the firmware wrote it to UDR0. */
long lle_uart_find(const lle_bench_t *bench, int board, uint8_t byte, uint64_t *t_ns);
/* Host bytes not yet accepted by the board's receiver. */
size_t lle_uart_host_pending(const lle_bench_t *bench, int board);
/* Drop host bytes not yet accepted by the board (pyserial's reset_output_buffer). */
void lle_uart_discard_host_pending(lle_bench_t *bench, int board);
/* Simulated time at which the board transmitted the oldest byte not yet read (UINT64_MAX if none). */
uint64_t lle_uart_oldest_ns(const lle_bench_t *bench, int board);
/* Serve the board's UART on a new pseudo-terminal as well; its path is written to path_out. */
int lle_uart_open_pty(lle_bench_t *bench, int board, char *path_out, size_t path_len);
/* Move bytes between the pty and the board (called by the run loop too). Returns bytes moved. */
int lle_uart_pump_pty(lle_bench_t *bench, int board);
void lle_uart_close_pty(lle_bench_t *bench, int board);
/* Run for duration_ns of simulated time, no faster than the wall clock (for people at a serial
 * terminal): whenever simulated time is ahead it waits in wall time, waking at once for pty input.
 * *wall_origin_ns (0 on the first call) and sim_origin_ns anchor the two clocks across calls. */
int lle_bench_run_paced(lle_bench_t *bench, uint64_t duration_ns, uint64_t *wall_origin_ns,
                        uint64_t sim_origin_ns);

/* --- cross-board pin links (a wire with a propagation latency) ------------------------------ */
int lle_link_pin(lle_bench_t *bench, int from_board, char from_port, int from_bit,
                 int to_board, char to_port, int to_bit, uint64_t latency_ns);
/* Each delivery on any link: the sender's time and the time the receiver got it. */
size_t lle_link_trace(const lle_bench_t *bench, uint64_t *sent_ns, uint64_t *delivered_ns, size_t max);

/* --- parts: chip models (emulator/parts/) on a board, and IRQs by name ------------------------ */
/* An IRQ is named "<board>.P<port><bit>" (a board pin, e.g. "scanner.PC0") or "<part>.<IRQ>"
 * (e.g. "latch0.CP"). config: "key=value" words for the part kind (NULL for none). */
int lle_part_add(lle_bench_t *bench, int board, const char *kind, const char *name, const char *config);
/* Runtime properties of a part (faults, physical quantities): "key=value" words separated by spaces,
 * values that are lists separated by commas, `none` to clear a list. Effective at the part's board's
 * present. Words take effect in order; the first bad one (unknown key, bad value) is refused with
 * LLE_ERR_ARG, a reason naming the part, the key and what it allows, and stops the rest. Properties:
 *   hc574   stuck=<bit>:<0|1>[,...]|none   output Q<bit> stuck LOW/HIGH (driven whatever D, CP, OE do)
 *   matrix  dead_leds=<led>[,...]|none     open LEDs (index row*cols+col): never conduct
 *           dead_sinks=<net>[,...]|none    dead column transistors: no LED on that sink net conducts
 *   ldr     dead=<k>[,...]|none            LDR k open-circuit: only the fixed resistor in its divider
 *           stuck=<k>:<ohm>[,...]|none     LDR k's resistance fixed (shorted or cracked cell)
 *           flicker_hz=<f> flicker_depth=<d> ambient light E(t) = ambient (1 + d sin(2 pi f t))
 * (emulator/parts/<kind>.c says what each does in full.) */
int lle_part_set(lle_bench_t *bench, const char *part, const char *words);
/* Violations and unmodelled use the part has logged. */
int64_t lle_part_reports(const lle_bench_t *bench, const char *name);
/* Wire src to dst (simavr's avr_connect_irq): both on one board. */
int lle_irq_connect(lle_bench_t *bench, const char *src, const char *dst);
int lle_irq_raise(lle_bench_t *bench, const char *ref, uint32_t value, int floating);
int64_t lle_irq_value(lle_bench_t *bench, const char *ref);
int lle_irq_floating(lle_bench_t *bench, const char *ref);

/* The matrix part's exact timeline: entry i says that from t_ns[i] on the LEDs whose bits are set in
 * bitmaps[32*i .. 32*i+31] conduct (bit k of byte k/8 = LED k = row*cols + col). With t_ns NULL,
 * returns the number of entries. lle_matrix_forget keeps only the current state. */
size_t lle_matrix_timeline(lle_bench_t *bench, const char *part, uint64_t *t_ns, uint8_t *bitmaps, size_t max);
int lle_matrix_forget(lle_bench_t *bench, const char *part);

/* --- traces (tests and VCD): every change of a watched IRQ with its simulated time ------------ */
int lle_watch_irq(lle_bench_t *bench, const char *ref);
size_t lle_watch_trace(const lle_bench_t *bench, int watch, uint64_t *t_ns, uint32_t *value, size_t max);

/* --- the air between radio parts ---------------------------------------------------------- */

enum lle_air_fate {
	LLE_AIR_DROPPED = 1,   /* the fault plan kept it from every receiver */
	LLE_AIR_CORRUPTED = 2, /* delivered with a bad CRC */
	LLE_AIR_DELAYED = 4,   /* delivered late by the plan's delay */
	LLE_AIR_MUTED = 8,     /* with DROPPED: the sender, or every other radio, is muted */
	LLE_AIR_BURST = 16,    /* with DROPPED: lost in a bad state of the burst model */
};

/* One packet that went on the air. */
typedef struct lle_air_record {
	uint64_t number;       /* 1, 2, ... in the order packets went on the air */
	uint64_t start_ns, end_ns; /* first bit sent, last bit delivered */
	char from[32];         /* the sending radio part, or "injected" */
	uint8_t fate;          /* lle_air_fate bits */
	lle_air_packet_t packet;
} lle_air_record_t;

/* The fault plan, drawn from the bench seed: each packet is dropped / corrupted with these
 * probabilities and delivered delay_ns late. Explicit packet numbers can be dropped as well. */
int lle_air_set_faults(lle_bench_t *bench, double drop_probability, double corrupt_probability, uint64_t delay_ns);
int lle_air_drop_packets(lle_bench_t *bench, const uint64_t *numbers, size_t count);
/* Bursty loss (Gilbert-Elliott), drawn from the air's seeded stream: before each packet the channel
 * goes good -> bad with p_enter and bad -> good with p_leave; a packet sent in the bad state is lost
 * with loss_in_burst, on top of drop_probability. All zeros: off (the channel is good). */
int lle_air_set_bursts(lle_bench_t *bench, double p_enter, double p_leave, double loss_in_burst);
/* A muted radio (robot absent, out of range, off) is neither heard nor hears: its packets are traced
 * DROPPED | MUTED and nothing reaches it while muted. muted = 0 un-mutes. */
int lle_air_set_muted(lle_bench_t *bench, const char *radio_part, int muted);
/* Put a packet on the air from outside (python-can's send()), now. */
int lle_air_inject(lle_bench_t *bench, const lle_air_packet_t *packet);
/* Copy trace records first.. into out (at most max); returns how many. */
size_t lle_air_trace(const lle_bench_t *bench, lle_air_record_t *out, size_t first, size_t max);
size_t lle_air_record_size(void);
uint64_t lle_air_airtime_ns(const lle_air_packet_t *packet);

/* --- debugging ------------------------------------------------------------------------------ */
/* A GDB remote stub for board `index` on 127.0.0.1:port (0: any free port); returns the port, or an
 * error. The board waits (60 s at most, wall time) for the debugger before its first instruction; while
 * the debugger holds it the whole bench stands still in simulated time (src/gdb.c). */
int lle_gdb_attach(lle_bench_t *bench, int index, int port);

/* --- simavr's log, captured (nothing reaches stdout) ---------------------------------------- */
size_t lle_log_read(lle_bench_t *bench, char *buf, size_t len);

/* --- light: the LED floor seen by a robot's LDRs (emulator/parts/ldr.h, src/light.c) ---------- */
/* Feed every change of a matrix part's lit set to an ldr part, latency_ns later (at least the
 * lockstep quantum when the two are on different boards; keep the quantum at or below it). */
int lle_light_link(lle_bench_t *bench, const char *matrix_part, const char *ldr_part, uint64_t latency_ns);
/* Effective at the LDR board's present: the robot's centre in mm in the floor frame (LED (0, 0) at the
 * origin, x along columns, y along rows) and heading in degrees counter-clockwise from +x; ambient lx. */
int lle_ldr_set_pose(lle_bench_t *bench, const char *part, double x_mm, double y_mm, double heading_deg);
int lle_ldr_set_ambient(lle_bench_t *bench, const char *part, double lux);
/* The LDRs' height above the LED plane (mm, > 0) and their noise (mV standard deviation on each
 * conversion, >= 0; seeded from the bench seed). */
int lle_ldr_set_height(lle_bench_t *bench, const char *part, double height_mm);
int lle_ldr_set_noise(lle_bench_t *bench, const char *part, double sigma_mv);
/* LDR k at its board's present: illuminance (lx), resistance (ohm; exact, or sub-stepped under
 * flicker), divider voltage (mV), faults and flicker (lle_part_set) included: a dead LDR's resistance
 * is +infinity. NaN (and the reason in lle_bench_error) for an unknown part or sensor. */
double lle_ldr_illuminance(lle_bench_t *bench, const char *part, int k);
double lle_ldr_resistance(lle_bench_t *bench, const char *part, int k);
double lle_ldr_voltage_mv(lle_bench_t *bench, const char *part, int k);

/* --- motion: the robot's servo wheels and its drive (emulator/parts/servo.h, drive.h, src/motion.c) - */
/* Tie two servo parts (left, right wheel) to a drive part, and the drive to an ldr part (NULL: none),
 * all on one board: from now on the LDRs see the floor from the pose the drive integrates. */
int lle_drive_link(lle_bench_t *bench, const char *drive, const char *left, const char *right, const char *ldr);
/* Put the robot at a pose now (mm, mm, degrees; the LDRs follow); read the pose at the board's present. */
int lle_drive_set_pose(lle_bench_t *bench, const char *drive, double x_mm, double y_mm, double heading_deg);
int lle_drive_pose(lle_bench_t *bench, const char *drive, double *pose);
/* Wheel 0 (left) or 1 (right): its ground speed now, m/s, forward positive (slip, mismatch included). */
double lle_drive_wheel_speed(lle_bench_t *bench, const char *drive, int wheel);
/* A servo now: what 0 = shaft speed, 1 = its target (rad/s, CCW seen from the shaft end positive),
 * 2 = the width of the last whole pulse (us, 0 before the first). NaN for a bad part or what. */
double lle_servo_speed(lle_bench_t *bench, const char *servo, int what);

#ifdef __cplusplus
}
#endif
#endif
