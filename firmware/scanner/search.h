/*
 * Search strategies: which LED(s) each LDR of the robot sits on (docs/architecture.md "Search strategies and
 * estimators (device code)", the paper section 2.3).
 *
 * A strategy is a pure state machine: it does no I/O, keeps no globals and never recurses. The
 * caller owns a search_t and drives it:
 *
 *     search_t s;
 *     frame_t pattern;
 *     search_begin(&s, SEARCH_GRAY);
 *     while (search_next_frame(&s, &pattern)) {
 *         display_show(&pattern); display_sync(); ... settle ...
 *         radio_sample(frame_no++, true, &reply);           (the robot's per-LDR bits and levels)
 *         search_feed(&s, reply.lit_bits, reply.raw);
 *     }
 *     const search_result_t *res = search_result(&s);   (res->status, res->sensor[k], ...)
 *
 * search_next_frame() called again before search_feed() returns the same pattern again (a retry
 * after a failed radio exchange) and does not count another frame. search_feed() without a pending
 * pattern is ignored. Every pattern is a set of rows x a set of columns (a product set), so the
 * matrix wiring shows it directly.
 *
 * Strategies
 *
 *   SEARCH_PAPER  the modified binary search exactly as the paper section 2.3 describes. Columns:
 *                 the group of all columns is divided into two subgroups, each is lit separately
 *                 (all rows x the subgroup's columns); a subgroup is labelled 1 if ANY LDR saw
 *                 light; every labelled subgroup of more than one column is divided again, down to
 *                 single columns. Rows: for every labelled column (ascending), the same halving of
 *                 its LEDs (the subgroup's rows x that column) down to single LEDs. The outcome is
 *                 the labelled LED set (result.labelled), the OR over all LDRs.
 *                 Split rule (SEARCH_SPLIT_LOWER_FLOOR): a group [lo, lo + n) splits into the lower
 *                 subgroup [lo, lo + floor(n/2)) and the upper subgroup [lo + floor(n/2), lo + n);
 *                 for odd n the upper (higher-index) subgroup is the larger one. The lower subgroup
 *                 is lit first; labelled subgroups are refined depth-first, lower first, so columns
 *                 are labelled in ascending order, then each column's LEDs in ascending row order.
 *                 The column phase ends before the rows phase starts. A group of one column (a
 *                 1-column matrix) or one LED (a 1-row matrix) cannot be divided: it counts as
 *                 labelled without a frame and the next phase tests it.
 *                 Frames: 4*log2(16) = 16 on 16x16 for one visible LED; 2 when nothing is seen;
 *                 worst case (every LED labelled) 2(C-1) + C*2(R-1) = 510 (SEARCH_PAPER_MAX_FRAMES).
 *                 Per LDR: the deepest frames light one LED each, so the per-LDR bits of those
 *                 frames give every LDR's visible set (count, lowest LED, centroid) at no extra cost.
 *
 *   SEARCH_GRAY   coded patterns with complement frames, decoded per LDR. For each bit b of the
 *                 reflected Gray code g(i) = i ^ (i >> 1) of the column index, most significant
 *                 first: the plane frame (all rows x the columns whose g has bit b set), then its
 *                 complement (all rows x the other columns); then the same for rows (the rows whose
 *                 g has bit b set x all columns, and the complement). 2*ceil(log2 C) +
 *                 2*ceil(log2 R) frames = 16 on 16x16, whatever the pose. Per LDR each bit reads
 *                   1      lit in the plane frame only,
 *                   0      lit in the complement only,
 *                   mixed  lit in both (it sees LEDs on both sides of that bit's boundary),
 *                   none   lit in neither.
 *                 Decoding an axis: all bits none -> nothing seen; some none -> inconsistent
 *                 (AMBIGUOUS); no mixed bit -> the one index (FOUND on that axis); one mixed bit ->
 *                 the two indices that agree with the other bits; if they are neighbours i, i+1 the
 *                 LDR straddles the boundary between them, and the decode is the boundary LED on
 *                 the lower-index side, i (the "lower boundary" rule), with the straddle recorded
 *                 in the centroid (i + 0.5); otherwise, or with two or more mixed bits, AMBIGUOUS.
 *                 Both axes together: led = (row, column) of the decodes, so for a boundary on both
 *                 axes the lowest corner of the 2x2 box, count = the LEDs of the box (1, 2 or 4) and
 *                 the centroid = the box's centre. (Per axis only the bit values seen are known, so
 *                 three LEDs of a 2x2 box read as the whole box.)
 *                 (Gray neighbours differ in one bit, so an LDR that sees two adjacent columns gets
 *                 exactly one mixed bit; ideal-disk LDRs with sensing range < 1 pitch never see
 *                 more than two adjacent columns or rows.) With calibration (raw_margin > 0) a bit
 *                 lit in both frames is decided by the raw levels when one frame is brighter than
 *                 the other by more than raw_margin (a real LDR sums light: a half-floor frame can
 *                 trip the threshold from further away than one LED alone).
 *
 *   SEARCH_RASTER one LED at a time in index order (row-major): R*C = 256 frames; the slow
 *                 baseline, and an oracle for the others: every LDR's exact visible set.
 *
 * Results (search_result()): per LDR k, status NONE / FOUND (exactly one LED) / MULTIPLE (several
 * LEDs, or a Gray boundary: led is the lowest-index one, the centroid is their mean) / AMBIGUOUS
 * (cannot be decoded; led is SEARCH_NO_LED). PAPER and RASTER also give the labelled LED set (the
 * LEDs any LDR saw when lit alone), GRAY leaves it empty.
 *
 * Memory: sizeof(search_t) is 163 bytes on the AVR for 16x16 and 8 LDRs (`make -C tests/device
 * avr` prints it); no heap, no recursion, the paper search's pending groups are an explicit stack of
 * SEARCH_STACK_DEPTH entries (ceil(log2(max(R, C))) + 1: the depth-first worst case plus a spare);
 * a push past it would end the search with SEARCH_ERROR, never write outside the state.
 * Integer arithmetic only.
 */
#ifndef LEDLOC_SCANNER_SEARCH_H
#define LEDLOC_SCANNER_SEARCH_H

#include "board.h"
#include "frame.h"

#include <stdbool.h>
#include <stdint.h>

#if !defined(BOARD_ROBOT_SENSOR_COUNT)
#error "scanner: the board header must give BOARD_ROBOT_SENSOR_COUNT ([robot] sensor_count)"
#endif

#define SEARCH_SENSORS BOARD_ROBOT_SENSOR_COUNT
_Static_assert(SEARCH_SENSORS >= 1 && SEARCH_SENSORS <= 8,
               "robot sensor_count must be 1..8: the robot reports one lit bit per LDR in a byte");

/* ceil(log2(n)) for 1 <= n <= 256, as a constant expression. */
#define SEARCH_CLOG2(n)                                                                          \
    ((n) <= 1 ? 0 : (n) <= 2 ? 1 : (n) <= 4 ? 2 : (n) <= 8 ? 3 : (n) <= 16 ? 4 : (n) <= 32 ? 5    \
     : (n) <= 64 ? 6 : (n) <= 128 ? 7 : 8)

#define SEARCH_COL_BITS SEARCH_CLOG2(FRAME_COLS) /* Gray bit planes per axis */
#define SEARCH_ROW_BITS SEARCH_CLOG2(FRAME_ROWS)
#define SEARCH_MAX_DIM  (FRAME_ROWS > FRAME_COLS ? FRAME_ROWS : FRAME_COLS)
/* Depth-first halving keeps only labelled groups of more than one item: at most one pending upper
 * sibling per level plus the two subgroups just tested, i.e. at most ceil(log2 n) entries for a group
 * of n (4 on 16x16, reached when every LED is labelled); one spare entry on top. */
#define SEARCH_STACK_DEPTH (SEARCH_CLOG2(SEARCH_MAX_DIM) + 1)

/* Worst-case frames of each strategy (also its default hard cap). A full halving tree over n items
 * tests 2(n - 1) subgroups. */
#define SEARCH_PAPER_MAX_FRAMES  (2u * (FRAME_COLS - 1u) + (unsigned)FRAME_COLS * 2u * (FRAME_ROWS - 1u))
#define SEARCH_GRAY_FRAMES       (2u * SEARCH_COL_BITS + 2u * SEARCH_ROW_BITS)
#define SEARCH_RASTER_FRAMES     ((unsigned)FRAME_LEDS)
_Static_assert(SEARCH_PAPER_MAX_FRAMES <= UINT16_MAX, "frame counter too small");

#define SEARCH_NO_LED 0xFFFFu /* "no LED" in search_sensor_t.led */

/* The paper search's split rule, SEARCH_SPLIT_LOWER_FLOOR: a group of n >= 2 items splits into a
 * lower subgroup of floor(n / 2) items (lit first) and an upper subgroup of the other ceil(n / 2). */
#define SEARCH_SPLIT_LOWER_FLOOR(n) ((uint16_t)((n) / 2u))

typedef enum {
    SEARCH_PAPER = 0,
    SEARCH_GRAY,
    SEARCH_RASTER,
    SEARCH_STRATEGY_COUNT
} search_strategy_t;

typedef enum {
    SEARCH_RUNNING = 0, /* more frames to come */
    SEARCH_DONE,        /* finished; results complete */
    SEARCH_CAPPED,      /* stopped at the frame cap (search_set_frame_cap); results partial */
    SEARCH_ERROR,       /* bad strategy, or an internal bound was hit (a bug): results invalid */
} search_status_t;

typedef enum {
    SEARCH_SENSOR_NONE = 0,  /* saw no light */
    SEARCH_SENSOR_FOUND,     /* exactly one LED: led */
    SEARCH_SENSOR_MULTIPLE,  /* several LEDs / a Gray boundary: led = lowest, centroid = their mean */
    SEARCH_SENSOR_AMBIGUOUS, /* saw light, but the code does not decode to an LED or a boundary */
} search_sensor_status_t;

typedef struct {
    uint8_t status;   /* search_sensor_status_t */
    uint16_t led;     /* FOUND / MULTIPLE: LED index r * cols + c; otherwise SEARCH_NO_LED */
    uint16_t count;   /* LEDs seen (Gray boundary: the 2 or 4 LEDs around it) */
    uint16_t sum_row; /* sums of the row and column numbers of those LEDs: */
    uint16_t sum_col; /* the centroid is (sum_col / count, sum_row / count) */
} search_sensor_t;

typedef struct {
    uint8_t status;   /* search_status_t */
    uint16_t frames;  /* frames emitted (each fed once) */
    search_sensor_t sensor[SEARCH_SENSORS];
    frame_t labelled; /* PAPER, RASTER: the labelled LEDs (lit alone, some LDR saw light) */
} search_result_t;

/* One group of the paper search: items [lo, lo + n) of the current axis. */
typedef struct {
    uint16_t lo;
    uint16_t n;
} search_group_t;

typedef struct {
    uint8_t strategy;    /* search_strategy_t */
    bool pending;        /* a pattern was handed out and awaits search_feed */
    uint16_t frame_cap;
    uint16_t raw_margin; /* GRAY calibration, raw units; 0 = decide by the lit bits only */
    search_result_t res;
    union {
        struct {
            uint8_t phase;      /* 0 columns, 1 rows, 2 done */
            uint8_t half;       /* 0: testing the lower subgroup of top, 1: the upper */
            bool lower_lit;     /* the lower subgroup's label */
            uint8_t depth;      /* entries in stack */
            uint16_t column;    /* rows phase: the labelled column being refined */
            search_group_t stack[SEARCH_STACK_DEPTH];
            uint8_t col_labelled[(FRAME_COLS + 7) / 8];
        } paper;
        struct {
            uint8_t plane;      /* frame number: plane / 2, odd = complement */
            uint8_t has1[2][SEARCH_SENSORS]; /* [axis 0 cols, 1 rows][LDR]: bit b lit in plane b */
            uint8_t has0[2][SEARCH_SENSORS]; /* ... lit in the complement of plane b */
            bool raw_plane_valid;                /* raw_plane holds the last plane frame's levels */
            uint16_t raw_plane[SEARCH_SENSORS]; /* raw levels of the last plane frame */
        } gray;
        struct {
            uint16_t next;      /* LED lit by the current / next frame */
        } raster;
    } u;
} search_t;

/* Start a search (any previous state is discarded). An unknown strategy gives status SEARCH_ERROR
 * and no frames. The frame cap is the strategy's worst case; raw_margin is 0. */
void search_begin(search_t *s, search_strategy_t strategy);
/* Lower (never raise above the worst case) the hard frame cap; call right after search_begin. */
void search_set_frame_cap(search_t *s, uint16_t max_frames);
/* GRAY calibration margin (raw units, see above); 0 turns it off. */
void search_set_raw_margin(search_t *s, uint16_t margin);
/* The next pattern to show into *pattern; false (pattern cleared) when the search has finished. */
bool search_next_frame(search_t *s, frame_t *pattern);
/* What the robot saw during the pattern: bit k of lit_bits = LDR k saw light; raw = the LDRs'
 * levels in ADC counts (may be NULL; used only by GRAY with raw_margin > 0; SEARCH_RAW_INVALID
 * slots are ignored). The divider reads lower for more light (SEARCH_RAW_BRIGHTER_IS_LOWER). */
void search_feed(search_t *s, uint8_t lit_bits, const uint16_t raw[SEARCH_SENSORS]);
/* The results; complete once search_next_frame() has returned false and status is SEARCH_DONE. */
const search_result_t *search_result(const search_t *s);

/* A raw level whose conversion failed (the radio's RADIO_RAW_INVALID): never used for a decision. */
#define SEARCH_RAW_INVALID 0xFFFFu

/* [robot.ldr] divider = "ldr-to-gnd" (rev-a): more light, lower resistance, lower reading. */
#ifndef SEARCH_RAW_BRIGHTER_IS_LOWER
#define SEARCH_RAW_BRIGHTER_IS_LOWER 1
#endif

/* The reflected binary Gray code and its inverse (for indices below 256). */
uint8_t search_gray_encode(uint8_t index);
uint8_t search_gray_decode(uint8_t code);

#endif
