/*
 * bench_internal.h — the bench's shared structures. Not part of the public API.
 */
#ifndef LEDLOC_BENCH_INTERNAL_H
#define LEDLOC_BENCH_INTERNAL_H

#include <stdbool.h>
#include <stdint.h>

#include "sim_avr.h"
#include "ledloc_emu.h"
#include "air_packet.h"

#define LLE_MAX_BOARDS 8
#define LLE_MAX_LINKS 16
#define LLE_MAX_WATCHES 64
#define LLE_NAME_LEN 32
#define LLE_ERROR_LEN 512
#define LLE_NS_PER_S 1000000000ull

/* Default lockstep quantum: a few µs, below every cross-board latency of the real system
 * (the radio's shortest on-air time is tens of µs). */
#define LLE_DEFAULT_QUANTUM_NS 4000ull
/* simavr's run_cycle_limit: instructions run back to back between timer checks. */
#define LLE_DEFAULT_BATCH_CYCLES 100000ull
/* While a pty is open, its input is read at least this often in simulated time (a character at
 * 115200 baud takes 87 µs). */
#define LLE_PTY_POLL_NS 50000ull
/* With a single board, run in chunks of this length so that bridges are pumped. */
#define LLE_SOLO_CHUNK_NS 1000000ull

/* A growable byte FIFO with a timestamp per byte. */
typedef struct lle_bytes {
	uint8_t *data;
	uint64_t *t_ns;
	size_t head, len, cap;
} lle_bytes_t;

bool lle_bytes_push(lle_bytes_t *q, uint8_t byte, uint64_t t_ns);
size_t lle_bytes_pop(lle_bytes_t *q, uint8_t *out, size_t max);
void lle_bytes_free(lle_bytes_t *q);

struct lle_board;
typedef void (*lle_event_fn)(struct lle_board *board, uint32_t value, void *ctx);

/* An event delivered to a board at a simulated time (the sender's timestamp plus latency). */
typedef struct lle_event {
	uint64_t when_ns;
	uint64_t seq; /* ties are delivered in posting order */
	lle_event_fn fn;
	void *ctx;
	uint32_t value;
} lle_event_t;

typedef struct lle_event_queue {
	lle_event_t *heap;
	size_t len, cap;
	uint64_t next_seq;
} lle_event_queue_t;

struct avr_uart_t;

/* The firmware's USART0 line as its registers set it. */
typedef struct lle_uart_line {
	uint32_t clocks_per_bit; /* (UBRR0 + 1) * 16, or * 8 with U2X0 */
	uint8_t data_bits, parity, stop_bits; /* parity as UPM01:0: 0 none, 2 even, 3 odd */
	bool u2x;
} lle_uart_line_t;

/* A USART0 register whose write the bench watches, and the handler it had (NULL: a plain store). */
typedef struct lle_uart_hook {
	uint16_t addr;
	avr_io_write_t write;
	void *param;
} lle_uart_hook_t;

#define LLE_UART_HOOKS 5

typedef struct lle_uart_bridge {
	avr_irq_t *irq;        /* the board's UART IRQs (INPUT, OUTPUT, XON, XOFF) */
	struct avr_uart_t *simavr;         /* simavr's USART0 ... */
	lle_uart_hook_t hooks[LLE_UART_HOOKS]; /* ... and its line registers' handlers, which the bench wraps */
	int hook_count;
	uint32_t baud;         /* the host line's rate (the board file's, or the port's) */
	uint8_t host_data_bits, host_parity; /* the host line's frame (stop bits: 1) */
	bool rx_ready;         /* the board's receive FIFO has room (XON seen after XOFF) */
	bool sending;          /* a character is on the line towards the board */
	lle_bytes_t to_board;  /* host bytes not yet accepted */
	lle_bytes_t to_host;   /* bytes the board sent, not yet read */
	int pty_master;        /* -1 when no pty is open */
	int pty_slave;         /* held open by the bench so the master never sees a hang-up */
	char pty_path[64];
} lle_uart_bridge_t;

typedef struct lle_board {
	struct lle_bench *bench;
	int index;
	char name[LLE_NAME_LEN];
	avr_t *avr;
	uint64_t stop_cycle;     /* where the current run slice ends */
	uint64_t sleep_cycles;   /* cycles skipped asleep */
	uint64_t slices;         /* lockstep slices run (a cost figure: each is one scheduling step) */
	uint64_t steps;          /* avr_run calls (each runs one instruction batch or one sleep skip) */
	lle_event_queue_t events;
	lle_uart_bridge_t uart;
	bool failed;
	char last_error[256];    /* the last error simavr logged for this board */
	char warning[LLE_ERROR_LEN]; /* what the bench assumed loading the image ("" when nothing) */
	struct lle_gdb *gdb;     /* a debugger stub on this board (src/gdb.c), or NULL */
	avr_run_t run;           /* simavr's run callback after load: another one is simavr's watchdog asking
	                            for a reset (src/reset.c) */
	uint64_t held_until_ns;  /* the MCU is held in reset until this time (0: not held) */
	int held_cause;          /* enum lle_reset_cause of the reset being held */
	uint64_t resets;         /* MCU resets since load (the power-up at load not counted) */
} lle_board_t;

/* src/gdb.c: called before every avr_run of a board with a stub; serves the debugger while it holds
 * the board. lle_gdb_free closes the stub. */
int lle_gdb_before_step(lle_board_t *board);
void lle_gdb_free(lle_board_t *board);

#define LLE_LINK_PENDING 64 /* edges a link can carry at once */

typedef struct lle_link {
	lle_board_t *from, *to;
	avr_irq_t *to_irq;
	uint64_t latency_ns;
	uint64_t pending_sent[LLE_LINK_PENDING]; /* send times of the edges in flight, oldest first */
	size_t pending_head, pending_len;
} lle_link_t;

typedef struct lle_link_record {
	uint64_t sent_ns, delivered_ns;
} lle_link_record_t;

typedef struct lle_watch {
	lle_board_t *board;      /* whose clock timestamps the changes */
	uint64_t *t_ns;
	uint32_t *value;
	size_t len, cap;
} lle_watch_t;

#define LLE_MAX_PARTS 32
#define LLE_MAX_DRIVES 16

/* A chip model on a board, made from its lle_part_kind_t (emulator/parts/part.h). */
typedef struct lle_part {
	char name[LLE_NAME_LEN];
	const struct lle_part_kind *kind;
	lle_board_t *board;
	void *state;             /* kind->size bytes */
	uint64_t reports;        /* violations and unmodelled use it has logged */
	char last_report[160];
} lle_part_t;

#define LLE_MAX_RADIOS 8

/* An unmodulated carrier a radio sends (nRF24L01+ CONT_WAVE): on `channel` over [from_ns, to_ns). */
typedef struct lle_air_carrier {
	int channel;             /* -1: none */
	uint64_t from_ns, to_ns; /* to_ns UINT64_MAX while it lasts */
} lle_air_carrier_t;

typedef struct lle_air_radio {
	lle_board_t *board;
	void *state;             /* the radio part (nrf24_t) */
	char name[LLE_NAME_LEN];
	bool muted;              /* absent / out of range / off: neither heard nor hears */
	lle_air_carrier_t carrier, last_carrier; /* the one on now (or none) and the one before it */
} lle_air_radio_t;

struct delivery;

typedef struct lle_air {
	int radio_count;
	lle_air_radio_t radios[LLE_MAX_RADIOS];
	uint64_t packets;        /* numbered from 1 in the order they went on the air */
	uint64_t rng;
	double drop_probability, corrupt_probability;
	uint64_t delay_ns;
	double burst_enter, burst_leave, burst_loss; /* Gilbert-Elliott: good->bad, bad->good, loss when bad */
	bool burst_bad;          /* the burst model's state before the next packet */
	uint64_t *drop_numbers;
	size_t drop_count;
	lle_air_record_t *trace;
	size_t trace_len, trace_cap;
	struct delivery *deliveries;
} lle_air_t;

struct lle_bench {
	uint64_t seed;
	uint64_t quantum_ns;
	uint64_t batch_cycles;
	uint64_t target_ns;      /* the time the current lle_bench_run_until aims at */
	lle_board_t *running;    /* the board inside avr_run now, NULL between slices */
	lle_board_t *wait_board; /* lle_bench_run_until_uart: stop once this board ... */
	size_t wait_bytes;       /* ... has this many bytes for the host */
	int wait_byte;           /* ... or one of them is this byte (-1: any bytes count alone) */
	int board_count;
	lle_board_t boards[LLE_MAX_BOARDS];
	int link_count;
	lle_link_t links[LLE_MAX_LINKS];
	lle_link_record_t *link_trace;
	size_t link_trace_len, link_trace_cap;
	int watch_count;
	lle_watch_t watches[LLE_MAX_WATCHES];
	int part_count;
	lle_part_t parts[LLE_MAX_PARTS];
	int drive_count;
	void *drives[LLE_MAX_DRIVES]; /* parts.c: part outputs driving board input pins */
	lle_air_t air;
	char *log;
	size_t log_len, log_cap;
	bool strict;             /* an error logged by simavr stops the bench */
	int status;              /* sticky: the first fatal error */
	char error[LLE_ERROR_LEN];
};

/* --- time (clock.h would be one function; kept here) ----------------------------------------- */
static inline uint64_t lle_cycles_to_ns(const avr_t *avr, uint64_t cycles)
{
	return (uint64_t)(((unsigned __int128)cycles * LLE_NS_PER_S) / avr->frequency);
}

/* The first cycle at or after t_ns. */
static inline uint64_t lle_ns_to_cycles_ceil(const avr_t *avr, uint64_t t_ns)
{
	unsigned __int128 num = (unsigned __int128)t_ns * avr->frequency;
	return (uint64_t)((num + LLE_NS_PER_S - 1) / LLE_NS_PER_S);
}

static inline uint64_t lle_board_time(const lle_board_t *board)
{
	return lle_cycles_to_ns(board->avr, board->avr->cycle);
}

/* --- bench.c -------------------------------------------------------------------------------- */
int lle_fail(struct lle_bench *bench, int status, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));
lle_board_t *lle_board_get(const struct lle_bench *bench, int index);
/* Point stdout at /dev/null around simavr calls that print; returns what to restore. */
int lle_stdout_mute(void);
void lle_stdout_unmute(int saved);

/* --- events.c ------------------------------------------------------------------------------- */
/* Post an event to a board at when_ns; refuses (LLE_ERR_CAUSALITY) a time in the board's past. */
int lle_event_post(lle_board_t *board, uint64_t when_ns, lle_event_fn fn, void *ctx, uint32_t value);
/* The time of the board's earliest pending event, UINT64_MAX if none. */
uint64_t lle_event_next_ns(const lle_board_t *board);
void lle_event_queue_free(lle_event_queue_t *q);

/* --- board.c -------------------------------------------------------------------------------- */
int lle_board_load(struct lle_bench *bench, lle_board_t *board, const char *name, const char *elf_path,
                   const char *expect_mcu, uint32_t expect_f_cpu, const char *expect_revision,
                   const char *expect_role, uint32_t vcc_mv, uint32_t avcc_mv, uint32_t aref_mv);
void lle_board_unload(lle_board_t *board);
/* Run the board until its cycle reaches the one for t_ns (or a failure). */
int lle_board_run_to(lle_board_t *board, uint64_t t_ns);
/* Make the board's current run slice end no later than t_ns. */
void lle_board_limit_slice(lle_board_t *board, uint64_t t_ns);
/* The earliest time this board can next act on its own: now while awake, else its next timer. */
uint64_t lle_board_next_activity_ns(const lle_board_t *board);
avr_irq_t *lle_board_pin_irq(lle_board_t *board, char port, int bit);

/* --- parts.c -------------------------------------------------------------------------------- */
/* Resolve "<board>.P<port><bit>" (a board pin) or "<part>.<IRQ name>"; the owning board's clock
 * timestamps what happens on it. NULL (and the reason in the bench error) if there is none. */
avr_irq_t *lle_irq_resolve(struct lle_bench *bench, const char *ref, lle_board_t **owner);
lle_part_t *lle_part_find(const struct lle_bench *bench, const char *name);
void lle_parts_free(struct lle_bench *bench);
/* Strict mode: fail the bench if a part reports use it does not model. */
int lle_parts_check(struct lle_bench *bench);

/* --- log.c ---------------------------------------------------------------------------------- */
/* Route simavr's global logger into the bench log of the board the message is about. */
void lle_log_install(void);
/* The board an avr_t belongs to (simavr's callbacks only pass the avr_t); NULL unregisters. */
void lle_board_register(avr_t *avr, lle_board_t *board);
lle_board_t *lle_board_of(const avr_t *avr);
void lle_log_append(struct lle_bench *bench, const char *board_name, const char *text);

/* --- uart_bridge.c / pty_bridge.c ----------------------------------------------------------- */
int lle_uart_attach(lle_board_t *board);
void lle_uart_detach(lle_board_t *board);
/* After an MCU reset: simavr's receive FIFO is empty again, so the line may send. */
void lle_uart_reset(lle_board_t *board);
void lle_pty_pump_all(struct lle_bench *bench);

/* --- air.c ---------------------------------------------------------------------------------- */
/* A radio part joins the air; the returned port is its env->air. */
struct lle_air_port lle_air_join(struct lle_bench *bench, lle_board_t *board, const char *name, void *state);
uint64_t lle_air_min_latency_ns(void);
void lle_air_seed(struct lle_bench *bench);
void lle_air_free(struct lle_bench *bench);

/* --- extint_fix.c -------------------------------------------------------------------------- */
/* Correct simavr 1.6's INTn level polling and EIFR write-one-to-clear on this board. */
int lle_extint_fix_install(lle_board_t *board);
/* After an MCU reset: simavr's extint reset turns its every-cycle level polling back on. */
void lle_extint_fix_reset(lle_board_t *board);

/* --- reset.c ------------------------------------------------------------------------------- */
/* Hook the board's I/O ports so that a pin the firmware drives again after a reset is no longer
 * floating (called once at load). */
int lle_reset_install(lle_board_t *board);
/* In lle_board_run_to, before each step: a pending watchdog reset or the end of a hold. Returns true
 * when the board must not execute now (held in reset). */
bool lle_reset_step(lle_board_t *board);
/* While held in reset: let time pass to stop_cycle (or the release) running only cycle timers. */
void lle_reset_hold_run(lle_board_t *board);
/* A board held in reset acts next at its next cycle timer or its release, whichever comes first. */
uint64_t lle_reset_held_next_ns(const lle_board_t *board);

/* --- spi_fix.c ----------------------------------------------------------------------------- */
/* Give simavr 1.6's SPI master the datasheet's byte time (8 SCK periods) on this board. */
int lle_spi_fix_install(lle_board_t *board);

/* --- mmcu_tags.c ---------------------------------------------------------------------------- */
typedef struct lle_mmcu_info {
	bool has_section;        /* a .mmcu section at LEDLOC_MMCU_SECTION_ADDR; absent tags are empty / 0 */
	char mcu[64];
	uint32_t f_cpu;
	char revision[64];
	char role[64];
	char firmware[64];
} lle_mmcu_info_t;
/* Read simavr's and ledloc's tags from the ELF's .mmcu section (none is not an error, a misplaced one
 * is); the reason on failure in err. */
int lle_mmcu_read(const char *elf_path, lle_mmcu_info_t *info, char *err, size_t err_len);

#endif
