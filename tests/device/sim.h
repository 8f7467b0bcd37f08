/*
 * Host test support: a tiny check framework and the ideal sensing model that the device code is
 * tested against (the oracle). Written from the model's definition (docs/geometry.md), in double
 * precision, independently of the code under test:
 *
 *   LED (r, c) is at (x, y) = (c, r) pitches. The robot at (x, y) with heading th (degrees CCW from
 *   +x) has LDR k at (x, y) + R (cos a_k, sin a_k), a_k = th + sensor0 + k * 360 / N. LDR k "sees"
 *   LED L iff |LDR k - L| <= rho (disk sensing model). For a pattern, LDR k reports light iff it
 *   sees at least one lit LED (the ideal OR-threshold model).
 */
#ifndef LEDLOC_TEST_SIM_H
#define LEDLOC_TEST_SIM_H

#include "frame.h"

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* ---------------------------------------------------------------- checks */

static unsigned check_passed, check_failed;

#define CHECK(cond, ...)                                                                         \
    do {                                                                                         \
        if (cond) {                                                                              \
            check_passed++;                                                                      \
        } else {                                                                                 \
            check_failed++;                                                                      \
            if (check_failed <= 40) {                                                            \
                printf("FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                         \
                printf(__VA_ARGS__);                                                             \
                printf("\n");                                                                    \
            }                                                                                    \
        }                                                                                        \
    } while (0)

static inline int check_summary(const char *name)
{
    printf("%s: %u checks passed, %u failed\n", name, check_passed, check_failed);
    return check_failed == 0 ? 0 : 1;
}

/* ---------------------------------------------------------------- random numbers */

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

static inline void rng_seed(uint64_t seed)
{
    rng_state = seed ? seed : 0x9E3779B97F4A7C15ull;
}

static inline uint64_t rng_next(void) /* xorshift64* */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545F4914F6CDD1Dull;
}

static inline double rng_uniform(double lo, double hi)
{
    return lo + (hi - lo) * ((double)(rng_next() >> 11) / 9007199254740992.0);
}

static inline unsigned rng_below(unsigned n)
{
    return (unsigned)(rng_next() % n);
}

/* SEED from the environment (the pytest wrapper passes one), else a fixed default. */
static inline uint64_t rng_seed_from_env(uint64_t fallback)
{
    const char *env = getenv("SEED");
    uint64_t seed = env != NULL ? strtoull(env, NULL, 0) : fallback;
    rng_seed(seed);
    return seed;
}

/* ---------------------------------------------------------------- the model */

#define SIM_PI 3.14159265358979323846
#define SIM_MAX_SENSORS 8

typedef struct {
    double x, y, heading_deg;
} sim_pose_t;

typedef struct {
    double radius;      /* R, pitches */
    double sensor0_deg;
    unsigned count;     /* N */
    double rho;         /* sensing radius, pitches */
} sim_robot_t;

typedef struct {
    unsigned count;
    frame_t visible[SIM_MAX_SENSORS]; /* LEDs LDR k sees */
    double sx[SIM_MAX_SENSORS], sy[SIM_MAX_SENSORS];
    unsigned frames;                  /* patterns answered */
} sim_world_t;

static inline void sim_sensor_pos(const sim_robot_t *robot, const sim_pose_t *pose, unsigned k, double *x,
                           double *y)
{
    double a = (pose->heading_deg + robot->sensor0_deg + 360.0 * k / robot->count) * SIM_PI / 180.0;
    *x = pose->x + robot->radius * cos(a);
    *y = pose->y + robot->radius * sin(a);
}

static inline void sim_place(sim_world_t *w, const sim_robot_t *robot, const sim_pose_t *pose)
{
    w->count = robot->count;
    w->frames = 0;
    for (unsigned k = 0; k < robot->count; k++) {
        frame_clear(&w->visible[k]);
        sim_sensor_pos(robot, pose, k, &w->sx[k], &w->sy[k]);
        for (unsigned r = 0; r < FRAME_ROWS; r++)
            for (unsigned c = 0; c < FRAME_COLS; c++) {
                double dx = w->sx[k] - c, dy = w->sy[k] - r;
                if (dx * dx + dy * dy <= robot->rho * robot->rho)
                    frame_set_index(&w->visible[k], FRAME_LED_INDEX(r, c));
            }
    }
}

/* Bit k: LDR k sees a lit LED of the pattern. */
static inline uint8_t sim_lit_bits(sim_world_t *w, const frame_t *pattern)
{
    uint8_t bits = 0;
    w->frames++;
    for (unsigned k = 0; k < w->count; k++)
        for (unsigned i = 0; i < FRAME_BYTES; i++)
            if (w->visible[k].bits[i] & pattern->bits[i]) {
                bits |= (uint8_t)(1u << k);
                break;
            }
    return bits;
}

static inline bool frame_equal(const frame_t *a, const frame_t *b)
{
    for (unsigned i = 0; i < FRAME_BYTES; i++)
        if (a->bits[i] != b->bits[i])
            return false;
    return true;
}

/* Whether the pattern is (set of rows) x (set of columns): exactly the LEDs whose row has a lit LED
 * and whose column has a lit LED. */
static inline bool frame_is_product(const frame_t *f)
{
    bool row_any[FRAME_ROWS] = { false }, col_any[FRAME_COLS] = { false };
    for (unsigned r = 0; r < FRAME_ROWS; r++)
        for (unsigned c = 0; c < FRAME_COLS; c++)
            if (frame_get(f, (led_coord_t)r, (led_coord_t)c))
                row_any[r] = col_any[c] = true;
    for (unsigned r = 0; r < FRAME_ROWS; r++)
        for (unsigned c = 0; c < FRAME_COLS; c++)
            if (frame_get(f, (led_coord_t)r, (led_coord_t)c) != (row_any[r] && col_any[c]))
                return false;
    return true;
}

/* Oracle statistics of a visible set: LEDs, lowest index, sums of rows and columns. */
typedef struct {
    unsigned count, lowest, sum_row, sum_col;
    unsigned min_r, max_r, min_c, max_c;
} sim_set_stats_t;

static inline sim_set_stats_t sim_stats(const frame_t *set)
{
    sim_set_stats_t st = { 0, 0xFFFF, 0, 0, 0xFFFF, 0, 0xFFFF, 0 };
    for (unsigned r = 0; r < FRAME_ROWS; r++)
        for (unsigned c = 0; c < FRAME_COLS; c++) {
            if (!frame_get(set, (led_coord_t)r, (led_coord_t)c))
                continue;
            unsigned i = FRAME_LED_INDEX(r, c);
            if (st.count == 0)
                st.lowest = i;
            st.count++;
            st.sum_row += r;
            st.sum_col += c;
            if (r < st.min_r) st.min_r = r;
            if (r > st.max_r) st.max_r = r;
            if (c < st.min_c) st.min_c = c;
            if (c > st.max_c) st.max_c = c;
        }
    return st;
}

/* The robot geometry from the board header, in pitches (the same source the device uses). */
static inline sim_robot_t sim_board_robot(double rho)
{
    sim_robot_t robot;
    robot.radius = (double)(BOARD_ROBOT_SENSOR_RADIUS_MM) / (double)(BOARD_MATRIX_PITCH_MM);
    robot.sensor0_deg = (double)(BOARD_ROBOT_SENSOR0_ANGLE_DEG);
    robot.count = BOARD_ROBOT_SENSOR_COUNT;
    robot.rho = rho;
    return robot;
}

#endif
