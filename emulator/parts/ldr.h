/*
 * ldr.h — the robot's light sensors: LED light at each LDR, CdS dynamics, divider, ADC input.
 *
 * One part holds all of a robot's LDRs (GL5528 class, docs/parts.md
 * "ldr") and lives on the robot board, wired to that board's ADC (simavr 1.6 avr_adc.h):
 *   - optics: every lit LED of the floor is a point source with a cos^m beam (white 5 mm LED), seen by
 *     a downward-facing LDR at height h: E = I0 (h/d)^(m+1) / d^2, summed over the LEDs lit at this
 *     instant, plus ambient light;
 *   - LDR: the conductance follows a first-order lag towards G(E) = 1/R(E) + 1/R_dark with
 *     R(E) = R10 (E/10 lx)^-gamma, time constant tau_rise while brightening, tau_decay while
 *     darkening, integrated exactly over the piecewise-constant illuminance;
 *   - divider and ADC: at the instant a conversion starts (simavr's ADC_IRQ_OUT_TRIGGER) the divider
 *     voltage of the sampled channel's LDR is raised, in mV, on ADC_IRQ_ADC0 + channel.
 * The equations, units and choices are spelled out at the top of ldr.c.
 *
 * Inputs from the bench: ldr_set_lit (the floor's lit set changed now: a light link from the
 * scanner's matrix part calls it), ldr_set_pose, ldr_set_ambient, ldr_set_height and ldr_set_noise
 * (physical quantities settable at any time, effective at the board's present), and the runtime
 * properties of lle_part_set: dead=, stuck= (faults of a cell), flicker_hz=, flicker_depth= (the
 * ambient light's ripple), r10_ohm=, gamma=, r_dark_ohm= (each cell's own constants: part
 * tolerance), described at the top of ldr.c.
 */
#ifndef LEDLOC_LDR_H
#define LEDLOC_LDR_H

#include <stdbool.h>
#include <stdint.h>

#include "matrix.h"
#include "part.h"

/* ATmega328P datasheet (Atmel-8271) §24.1 "Features": eight single-ended input channels ADC0..ADC7
 * (ADC6/ADC7 on TQFP/QFN only); simavr 1.6 keeps one input value per channel (avr_adc_t.adc_values[8]).
 * One LDR per channel at most. */
#define LDR_ADC_CHANNELS 8
#define LDR_MAX_SENSORS LDR_ADC_CHANNELS
#define LDR_MAX_LEDS MATRIX_MAX_LEDS
#define LDR_BITMAP_BYTES MATRIX_BITMAP_BYTES
#define LDR_NAME_LEN 32

enum {
	LDR_IRQ_TRIGGER = 0, /* input: an avr_adc_mux_t, raised by the board's ADC_IRQ_OUT_TRIGGER */
	LDR_IRQ_OUT0,        /* outputs: LDR k's divider voltage in mV, raised when its channel is sampled */
	LDR_IRQ_COUNT = LDR_IRQ_OUT0 + LDR_MAX_SENSORS,
};

/* Plain names, in enum order ("ldr.TRIGGER", "ldr.OUT3"). */
static const char *const ldr_irq_names[LDR_IRQ_COUNT] = {
	[LDR_IRQ_TRIGGER] = "TRIGGER",
	[LDR_IRQ_OUT0 + 0] = "OUT0", [LDR_IRQ_OUT0 + 1] = "OUT1", [LDR_IRQ_OUT0 + 2] = "OUT2",
	[LDR_IRQ_OUT0 + 3] = "OUT3", [LDR_IRQ_OUT0 + 4] = "OUT4", [LDR_IRQ_OUT0 + 5] = "OUT5",
	[LDR_IRQ_OUT0 + 6] = "OUT6", [LDR_IRQ_OUT0 + 7] = "OUT7",
};

/* Which way round the divider is (board file [robot.ldr] divider). */
typedef enum ldr_divider {
	LDR_DIVIDER_TO_GND = 0, /* "ldr-to-gnd": LDR to GND, R_fixed to AVCC; more light reads lower */
	LDR_DIVIDER_TO_AVCC,    /* "ldr-to-avcc": LDR to AVCC, R_fixed to GND; more light reads higher */
} ldr_divider_t;

/* Where the pose comes from while the robot drives (the drive part, tied by the bench: src/motion.c).
 * All NULL: the pose is what ldr_set_pose set. */
typedef struct ldr_motion {
	void *ctx;
	/* The pose at t_s; the part asks at increasing times (the source may forget what lies before). */
	void (*pose_at)(void *ctx, double t_s, double *x_mm, double *y_mm, double *heading_deg);
	/* An upper bound of the speed (mm/s) of any point within radius_mm of the centre over [t0_s, t1_s];
	 * exactly 0 when the robot stands still. */
	double (*speed_bound)(void *ctx, double t0_s, double t1_s, double radius_mm);
	/* The pose is set from outside (ldr_set_pose follows): the source goes there too. */
	void (*set_pose)(void *ctx, double x_mm, double y_mm, double heading_deg);
} ldr_motion_t;

/* Everything the config words give (all of them are required; units in the names). */
typedef struct ldr_config {
	int rows, cols;          /* the LED floor; LED k = row * cols + col */
	double pitch_mm;         /* LED (r, c) is at x = c * pitch, y = r * pitch */
	int sensors;             /* LDRs on the ring */
	double radius_mm;        /* ring radius around the robot centre */
	double angle0_deg;       /* LDR k at angle0 + k * 360 / sensors from the robot's +x, counter-clockwise */
	double height_mm;        /* LDR face above the LED plane */
	double intensity_cd;     /* I0: on-axis luminous intensity of a lit LED */
	double half_angle_deg;   /* beam half-angle: m = -ln 2 / ln cos(half angle) */
	double ambient_lux;      /* the ambient illuminance at start (settable later) */
	double r10_ohm;          /* resistance at 10 lx */
	double gamma;            /* R = R10 (E / 10 lx)^-gamma */
	double r_dark_ohm;       /* in parallel: the dark resistance */
	double tau_rise_ms;      /* conductance time constant while brightening */
	double tau_decay_ms;     /* ... while darkening */
	double r_fixed_ohm;      /* the divider's fixed resistor */
	ldr_divider_t divider;
	double avcc_mv;          /* the divider's supply (AVCC) */
	int channel[LDR_MAX_SENSORS]; /* LDR k -> ADC channel */
} ldr_config_t;

/* One cell's own constants (part tolerance, ldr.c): the config's unless set. */
typedef struct ldr_cell {
	double r10_ohm, gamma, r_dark_ohm;
} ldr_cell_t;
#define LDR_CELL_R10_MIN_OHM 100.0
#define LDR_CELL_R10_MAX_OHM 10e6
#define LDR_CELL_GAMMA_MIN 0.3
#define LDR_CELL_GAMMA_MAX 1.2
#define LDR_CELL_R_DARK_MIN_OHM 10e3
#define LDR_CELL_R_DARK_MAX_OHM 1e9

typedef struct ldr_t {
	avr_irq_t *irq;          /* LDR_IRQ_COUNT IRQs, in enum order */
	avr_t *avr;              /* the robot board: its cycle counter is the part's clock */
	avr_irq_t *adc_trigger;  /* the board's ADC_IRQ_OUT_TRIGGER (connected to LDR_IRQ_TRIGGER) */
	char name[LDR_NAME_LEN];
	lle_part_log_fn log;
	void *log_ctx;
	ldr_config_t cfg;
	double beam_m;           /* m = -ln 2 / ln cos(half angle) */

	double x_mm, y_mm, heading_deg;            /* the pose now (the table's unless table_stale) */
	ldr_motion_t motion;                       /* the pose's source while the robot drives */
	bool table_stale;                          /* the pose moved on since the table was built */
	double table[LDR_MAX_SENSORS][LDR_MAX_LEDS]; /* lx at LDR k from LED i alone, for the pose */
	uint8_t lit[LDR_BITMAP_BYTES];             /* the LEDs lit now (bit i of byte i/8 = LED i) */
	uint16_t lit_led[LDR_MAX_LEDS];            /* ... as a list, ascending (the sums' order) */
	int lit_count;
	double led_lux[LDR_MAX_SENSORS];           /* illuminance from the lit LEDs now (no ambient) */
	double ambient_lux;                        /* ambient illuminance now */
	double g_target[LDR_MAX_SENSORS];          /* G(E) for the illuminance now, in S */
	ldr_cell_t cell[LDR_MAX_SENSORS];          /* each cell's R10, gamma, R_dark */

	double g[LDR_MAX_SENSORS]; /* conductance (S) at cycle g_cycle; advanced lazily */
	uint64_t g_cycle;

	uint8_t dead;            /* fault: bit k = LDR k open-circuit (no LDR in its divider) */
	uint8_t stuck;           /* fault: bit k = LDR k's resistance fixed at stuck_ohm[k] */
	double stuck_ohm[LDR_MAX_SENSORS];
	double flicker_hz;       /* the ambient light's ripple frequency (the light's, twice the mains') */
	double flicker_depth;    /* ... and depth: E_amb(t) = ambient (1 + depth sin(2 pi f t)) */

	double noise_mv;         /* sensor noise: Gaussian, this standard deviation, on each conversion */
	uint64_t rng;            /* its generator state, drawn from the bench seed */

	uint64_t samples;        /* conversions that sampled an LDR */
	uint64_t unmodelled;     /* conversions of anything else (logged the first time per kind) */
	uint32_t logged_kinds;   /* bit: mux kind already logged */
	uint32_t logged_channels; /* bit: "no LDR on channel" already logged */

	/* The light link that feeds ldr_set_lit, owned by the bench side and freed with the part. */
	void *link;
	void (*link_free)(void *link);
} ldr_t;

/*
 * Initialise from a parsed config on avr: allocate the IRQs, connect them to the board's ADC, start
 * with nothing lit, the robot at (0, 0) heading 0 and every LDR settled at its steady state for the
 * ambient light. Returns 0, or -1 with the reason in err (the board has no ADC).
 */
int ldr_init(avr_t *avr, ldr_t *p, const char *name, const ldr_config_t *cfg, const lle_part_env_t *env,
             char *err, size_t err_len);
void ldr_release(ldr_t *p);
/* Parse "key=value" words into cfg; -1 with a reason naming the key on any unknown, missing or bad key. */
int ldr_parse_config(const char *config, ldr_config_t *cfg, char *err, size_t err_len);

/* Follow a moving pose from now on (motion NULL: stop following). The light is integrated along the
 * motion (ldr.c "Motion"); a robot standing still takes the exact static path. */
void ldr_follow(ldr_t *p, const ldr_motion_t *motion);
/* Integrate the light up to the board's present (before the motion changes). */
void ldr_sync(ldr_t *p);

/* The lit set changed now (bitmap: LDR_BITMAP_BYTES, bit i = LED i; bits beyond rows*cols ignored). */
void ldr_set_lit(ldr_t *p, const uint8_t *bitmap);
/* The robot's pose: centre in mm in the floor frame of LED (0, 0), heading counter-clockwise from +x. */
void ldr_set_pose(ldr_t *p, double x_mm, double y_mm, double heading_deg);
void ldr_set_ambient(ldr_t *p, double lux);
/* The LDR faces' height above the LED plane (mm): another sensing range for the same board. */
void ldr_set_height(ldr_t *p, double height_mm);
/* Sensor noise (mV, standard deviation, >= 0) added to the divider voltage at each conversion; 0 off. */
void ldr_set_noise(ldr_t *p, double sigma_mv);

/* At the board's present: the illuminance (lx, flicker included), resistance (ohm) and divider
 * voltage (mV) of LDR k (0 <= k < sensors), faults included: a dead LDR's resistance is infinite, a
 * stuck one's fixed. */
double ldr_illuminance(ldr_t *p, int k);
double ldr_resistance(ldr_t *p, int k);
double ldr_voltage_mv(ldr_t *p, int k);

extern const lle_part_kind_t ldr_kind;

#endif
