/*
 * Host tests of firmware/scanner/search.c against the ideal sensing model (sim.h).
 *
 * Oracles: the frame counts that follow from each strategy's definition (the paper section 2.3,
 * docs/geometry.md "Search strategies"), the display's constraint (every pattern is a set of rows x a
 * set of columns), and each LDR's visible set computed directly from the pose in double precision.
 */
#include "search.h"
#include "sim.h"

#include <string.h>

#define RHO_SINGLE 0.45 /* < 0.5: every LDR sees at most one LED */
#define RHO_PAIR   0.60 /* < sqrt(2)/2: at most two LEDs, and then neighbours */
#define RHO_WIDE   1.00
#define RANDOM_POSES 2000u
/* Poses keep the robot's centre where its ring can reach the floor. */
#define POSE_MIN (-1.0)
#define POSE_MAX ((double)FRAME_COLS)

static const char *const NAMES[SEARCH_STRATEGY_COUNT] = { "paper", "gray", "raster" };

typedef struct {
    unsigned frames;
    bool all_product;  /* every pattern rows x cols */
    bool all_nonempty;
    bool retry_stable; /* asking again before feeding returns the same pattern */
} run_info_t;

/* Run a strategy against a world; the search is left in *s. */
static run_info_t run(search_t *s, search_strategy_t strategy, sim_world_t *w, bool check_retry)
{
    run_info_t info = { 0, true, true, true };
    frame_t pattern, again;
    search_begin(s, strategy);
    while (search_next_frame(s, &pattern)) {
        if (check_retry) {
            search_next_frame(s, &again);
            if (!frame_equal(&pattern, &again))
                info.retry_stable = false;
        }
        if (!frame_is_product(&pattern))
            info.all_product = false;
        if (frame_count(&pattern) == 0)
            info.all_nonempty = false;
        search_feed(s, sim_lit_bits(w, &pattern), NULL);
        info.frames++;
        if (info.frames > 4u * FRAME_LEDS) /* a runaway machine: stop the test */
            break;
    }
    return info;
}

/* A world where LDR 0 sees exactly the LEDs of set and the others see nothing. */
static void world_single(sim_world_t *w, const frame_t *set)
{
    memset(w, 0, sizeof *w);
    w->count = SEARCH_SENSORS;
    w->visible[0] = *set;
}

/* Halvings until item i of [0, n) is alone, by the documented split rule (lower subgroup =
 * floor(n / 2) items): the paper search spends two frames on each. */
static unsigned halving_depth(unsigned i, unsigned n)
{
    unsigned lo = 0, depth = 0;
    while (n > 1) {
        unsigned lower = n / 2;
        if (i < lo + lower) {
            n = lower;
        } else {
            lo += lower;
            n -= lower;
        }
        depth++;
    }
    return depth;
}

static unsigned ceil_log2(unsigned n)
{
    unsigned b = 0;
    while ((1u << b) < n)
        b++;
    return b;
}

/* Frames for one visible LED: paper 2 per halving level (columns, then rows; 4 log2 G on a square
 * power-of-two grid), gray a plane and its complement per bit and axis, raster every LED. */
static unsigned expected_single_frames_at(search_strategy_t strategy, unsigned led)
{
    switch (strategy) {
    case SEARCH_PAPER:
        return 2u * halving_depth(led % FRAME_COLS, FRAME_COLS)
               + 2u * halving_depth(led / FRAME_COLS, FRAME_ROWS);
    case SEARCH_GRAY:
        return 2u * ceil_log2(FRAME_COLS) + 2u * ceil_log2(FRAME_ROWS);
    default:
        return FRAME_LEDS;
    }
}

static unsigned expected_single_frames(search_strategy_t strategy)
{
    return expected_single_frames_at(strategy, 0);
}

static sim_pose_t random_pose(void)
{
    sim_pose_t p = { rng_uniform(POSE_MIN, POSE_MAX), rng_uniform(POSE_MIN, POSE_MAX),
                     rng_uniform(0.0, 360.0) };
    return p;
}

static void test_gray_code(void)
{
    for (unsigned i = 0; i < 256; i++) {
        uint8_t g = search_gray_encode((uint8_t)i);
        CHECK(search_gray_decode(g) == i, "gray round trip %u", i);
        if (i > 0) {
            uint8_t d = (uint8_t)(g ^ search_gray_encode((uint8_t)(i - 1)));
            CHECK(d != 0 && (d & (d - 1)) == 0, "gray neighbours %u-1, %u differ in one bit", i, i);
        }
    }
}

/* One visible LED anywhere: the frame counts of docs/geometry.md, and the LED recovered. */
static void test_single_led(void)
{
    search_t s;
    sim_world_t w;
    frame_t set;
    for (int st = 0; st < SEARCH_STRATEGY_COUNT; st++) {
        unsigned bad_frames = 0, bad_decode = 0, bad_shape = 0, frames_seen = 0;
        for (unsigned led = 0; led < FRAME_LEDS; led++) {
            frame_clear(&set);
            frame_set_index(&set, led);
            world_single(&w, &set);
            run_info_t info = run(&s, (search_strategy_t)st, &w, led % 17 == 0);
            const search_result_t *res = search_result(&s);
            frames_seen = info.frames;
            if (info.frames != expected_single_frames_at((search_strategy_t)st, led)
                || res->frames != info.frames
                || w.frames != info.frames)
                bad_frames++;
            if (!info.all_product || !info.all_nonempty || !info.retry_stable)
                bad_shape++;
            bool ok = res->status == SEARCH_DONE && res->sensor[0].status == SEARCH_SENSOR_FOUND
                      && res->sensor[0].led == led && res->sensor[0].count == 1
                      && res->sensor[0].sum_col == led % FRAME_COLS
                      && res->sensor[0].sum_row == led / FRAME_COLS;
            for (unsigned k = 1; k < SEARCH_SENSORS; k++)
                ok = ok && res->sensor[k].status == SEARCH_SENSOR_NONE
                     && res->sensor[k].led == SEARCH_NO_LED;
            if (st != SEARCH_GRAY)
                ok = ok && frame_equal(&res->labelled, &set);
            if (!ok)
                bad_decode++;
        }
        CHECK(bad_frames == 0, "%s: %u of %u single-LED poses not %u frames", NAMES[st], bad_frames,
              FRAME_LEDS, expected_single_frames((search_strategy_t)st));
        CHECK(bad_shape == 0, "%s: %u runs with a non-product, empty or unstable pattern", NAMES[st],
              bad_shape);
        CHECK(bad_decode == 0, "%s: %u single LEDs not recovered", NAMES[st], bad_decode);
        printf("single visible LED: %-6s %u frames for the last LED (expected %u)\n", NAMES[st], frames_seen,
               expected_single_frames_at((search_strategy_t)st, FRAME_LEDS - 1));
        if (FRAME_ROWS == 16 && FRAME_COLS == 16)
            CHECK(frames_seen == (st == SEARCH_RASTER ? 256u : 16u),
                  "%s on 16x16: %u frames for one LED (4 log2 16 = 16 / 256 expected)", NAMES[st],
                  frames_seen);
    }
}

/* The split rule on its own: the first frames of the paper search light all rows x columns
 * [0, floor(C/2)), then [floor(C/2), C); with LDR 0 seeing only the last column, the third frame
 * lights the upper part of the upper subgroup, again floor-split. */
static void test_paper_split_rule(void)
{
    search_t s;
    frame_t pattern, expect;
    search_begin(&s, SEARCH_PAPER);
    unsigned lo = 0, n = FRAME_COLS, frame = 0;
    bool ok = true;
    while (n > 1 && search_next_frame(&s, &pattern)) {
        unsigned lower = n / 2;
        frame_clear(&expect);
        if (frame % 2 == 0)
            frame_set_rect(&expect, 0, (led_coord_t)lo, FRAME_ROWS - 1, (led_coord_t)(lo + lower - 1));
        else
            frame_set_rect(&expect, 0, (led_coord_t)(lo + lower), FRAME_ROWS - 1, (led_coord_t)(lo + n - 1));
        ok = ok && frame_equal(&pattern, &expect);
        bool lit = frame_get(&pattern, 0, FRAME_COLS - 1);
        search_feed(&s, lit ? 0x01 : 0x00, NULL);
        if (frame % 2 == 1) { /* the upper subgroup holds the last column */
            lo += lower;
            n -= lower;
        }
        frame++;
    }
    CHECK(ok, "paper: column frames do not follow the lower-floor split rule");
    CHECK(frame == 2u * halving_depth(FRAME_COLS - 1, FRAME_COLS), "paper: %u column frames", frame);
}

/* Nothing visible: paper stops after the first two column frames; everyone reports NONE. */
static void test_nothing_visible(void)
{
    search_t s;
    sim_world_t w;
    frame_t none;
    frame_clear(&none);
    for (int st = 0; st < SEARCH_STRATEGY_COUNT; st++) {
        world_single(&w, &none);
        run_info_t info = run(&s, (search_strategy_t)st, &w, false);
        const search_result_t *res = search_result(&s);
        unsigned expect = st == SEARCH_PAPER ? 2u : expected_single_frames((search_strategy_t)st);
        CHECK(info.frames == expect, "%s: nothing visible: %u frames, expected %u", NAMES[st], info.frames,
              expect);
        CHECK(res->status == SEARCH_DONE, "%s: status %u", NAMES[st], res->status);
        bool none_found = frame_count(&res->labelled) == 0;
        for (unsigned k = 0; k < SEARCH_SENSORS; k++)
            none_found = none_found && res->sensor[k].status == SEARCH_SENSOR_NONE;
        CHECK(none_found, "%s: something reported with nothing visible", NAMES[st]);
    }
}

/* Compare one LDR's result with its oracle visible set (PAPER and RASTER: exact visible sets). */
static bool matches_visible_set(const search_sensor_t *sn, const frame_t *visible)
{
    sim_set_stats_t st = sim_stats(visible);
    if (st.count == 0)
        return sn->status == SEARCH_SENSOR_NONE && sn->led == SEARCH_NO_LED && sn->count == 0;
    return sn->status == (st.count == 1 ? SEARCH_SENSOR_FOUND : SEARCH_SENSOR_MULTIPLE)
           && sn->led == st.lowest && sn->count == st.count && sn->sum_row == st.sum_row
           && sn->sum_col == st.sum_col;
}

/* GRAY on a visible set of at most two neighbouring LEDs: the LED, or the lower boundary LED with the
 * boundary as centroid (which is then the set's centroid). */
static bool gray_matches(const search_sensor_t *sn, const frame_t *visible)
{
    sim_set_stats_t st = sim_stats(visible);
    if (st.count == 0)
        return sn->status == SEARCH_SENSOR_NONE && sn->led == SEARCH_NO_LED;
    if (st.count == 1)
        return sn->status == SEARCH_SENSOR_FOUND && sn->led == st.lowest && sn->count == 1
               && sn->sum_row == st.sum_row && sn->sum_col == st.sum_col;
    /* the centroids agree: sum / count equal, compared cross-multiplied */
    return sn->status == SEARCH_SENSOR_MULTIPLE && sn->led == st.lowest
           && (unsigned)sn->sum_col * st.count == st.sum_col * (unsigned)sn->count
           && (unsigned)sn->sum_row * st.count == st.sum_row * (unsigned)sn->count;
}

/* Any visible set: what GRAY decodes is the set's bounding box (its lowest corner as led, the box's
 * centre as centroid), or AMBIGUOUS; NONE exactly when nothing is seen. (Gray codes with complements
 * see per axis only which bit values occur, so an L of three LEDs reads as its 2x2 box.) */
static bool gray_box_ok(const search_sensor_t *sn, const frame_t *visible)
{
    sim_set_stats_t st = sim_stats(visible);
    if (st.count == 0)
        return sn->status == SEARCH_SENSOR_NONE;
    if (sn->status == SEARCH_SENSOR_AMBIGUOUS)
        return sn->led == SEARCH_NO_LED;
    if (sn->status != SEARCH_SENSOR_FOUND && sn->status != SEARCH_SENSOR_MULTIPLE)
        return false;
    unsigned n_r = st.max_r - st.min_r + 1, n_c = st.max_c - st.min_c + 1;
    return sn->led == FRAME_LED_INDEX(st.min_r, st.min_c) && sn->count == n_r * n_c
           && 2u * sn->sum_col == sn->count * (st.min_c + st.max_c)
           && 2u * sn->sum_row == sn->count * (st.min_r + st.max_r)
           && (sn->status == SEARCH_SENSOR_FOUND) == (sn->count == 1);
}

static void test_random_poses(double rho, bool gray_exact)
{
    sim_robot_t robot = sim_board_robot(rho);
    search_t s;
    sim_world_t w;
    unsigned bad[SEARCH_STRATEGY_COUNT] = { 0 }, shape[SEARCH_STRATEGY_COUNT] = { 0 };
    unsigned long frames_sum[SEARCH_STRATEGY_COUNT] = { 0 };
    unsigned frames_max[SEARCH_STRATEGY_COUNT] = { 0 };
    unsigned labelled_bad = 0, ldr_seen = 0, max_seen = 0, gray_ambiguous = 0;
    for (unsigned n = 0; n < RANDOM_POSES; n++) {
        sim_pose_t pose = random_pose();
        sim_place(&w, &robot, &pose);
        frame_t uni;
        frame_clear(&uni);
        for (unsigned k = 0; k < robot.count; k++) {
            unsigned c = frame_count(&w.visible[k]);
            ldr_seen += c > 0;
            if (c > max_seen)
                max_seen = c;
            for (unsigned i = 0; i < FRAME_BYTES; i++)
                uni.bits[i] |= w.visible[k].bits[i];
        }
        for (int st = 0; st < SEARCH_STRATEGY_COUNT; st++) {
            if (st == SEARCH_RASTER && n % 8 != 0)
                continue; /* slow and simple: a sample is enough */
            run_info_t info = run(&s, (search_strategy_t)st, &w, false);
            const search_result_t *res = search_result(&s);
            frames_sum[st] += info.frames;
            if (info.frames > frames_max[st])
                frames_max[st] = info.frames;
            if (!info.all_product || !info.all_nonempty || res->status != SEARCH_DONE)
                shape[st]++;
            bool ok = true;
            for (unsigned k = 0; k < robot.count; k++) {
                const search_sensor_t *sn = &res->sensor[k];
                if (st == SEARCH_GRAY) {
                    if (gray_exact)
                        ok = ok && gray_matches(sn, &w.visible[k]);
                    gray_ambiguous += sn->status == SEARCH_SENSOR_AMBIGUOUS;
                    ok = ok && gray_box_ok(sn, &w.visible[k]);
                } else {
                    ok = ok && matches_visible_set(sn, &w.visible[k]);
                }
            }
            if (st != SEARCH_GRAY && !frame_equal(&res->labelled, &uni))
                labelled_bad++;
            if (!ok)
                bad[st]++;
        }
    }
    printf("random poses rho=%.2f: %u poses, %.2f LDRs see light per pose, max %u LEDs per LDR\n", rho,
           RANDOM_POSES, (double)ldr_seen / RANDOM_POSES, max_seen);
    for (int st = 0; st < SEARCH_STRATEGY_COUNT; st++) {
        unsigned runs = st == SEARCH_RASTER ? (RANDOM_POSES + 7) / 8 : RANDOM_POSES;
        printf("  %-6s frames mean %.1f max %u; per-LDR mismatches in %u poses\n", NAMES[st],
               (double)frames_sum[st] / runs, frames_max[st], bad[st]);
        CHECK(bad[st] == 0, "%s rho=%.2f: per-LDR decode wrong in %u poses", NAMES[st], rho, bad[st]);
        CHECK(shape[st] == 0, "%s rho=%.2f: %u runs with a bad pattern or status", NAMES[st], rho, shape[st]);
    }
    CHECK(frames_max[SEARCH_PAPER] <= SEARCH_PAPER_MAX_FRAMES, "paper frames %u above the worst case",
          frames_max[SEARCH_PAPER]);
    CHECK(frames_max[SEARCH_GRAY] == SEARCH_GRAY_FRAMES, "gray frames %u", frames_max[SEARCH_GRAY]);
    CHECK(labelled_bad == 0, "rho=%.2f: labelled set differs from the union of visible sets in %u runs",
          rho, labelled_bad);
    if (rho < 0.5)
        CHECK(max_seen <= 1, "model: rho %.2f lets an LDR see %u LEDs", rho, max_seen);
    if (gray_exact)
        CHECK(gray_ambiguous == 0, "gray rho=%.2f: %u ambiguous LDRs", rho, gray_ambiguous);
    else
        printf("  gray: %u ambiguous LDR decodes (allowed for rho >= 1)\n", gray_ambiguous);
}

/* Worst cases of the paper search: every LED visible (2G^2 - 2 frames), and random visible sets
 * (the explicit stack never overflows: status DONE, labelled = union). */
static void test_paper_worst_case(void)
{
    search_t s;
    sim_world_t w;
    frame_t all;
    frame_fill(&all);
    world_single(&w, &all);
    run_info_t info = run(&s, SEARCH_PAPER, &w, false);
    const search_result_t *res = search_result(&s);
    CHECK(info.frames == SEARCH_PAPER_MAX_FRAMES, "paper, all LEDs visible: %u frames, expected %u",
          info.frames, SEARCH_PAPER_MAX_FRAMES);
    CHECK(FRAME_ROWS != 16 || FRAME_COLS != 16 || info.frames == 2u * 16u * 16u - 2u,
          "paper worst case on 16x16 is 2G^2 - 2 = 510 frames, got %u", info.frames);
    CHECK(res->status == SEARCH_DONE && frame_equal(&res->labelled, &all), "paper, all visible: status %u",
          res->status);
    CHECK(res->sensor[0].count == FRAME_LEDS && res->sensor[0].led == 0, "paper all visible: count %u",
          res->sensor[0].count);
    printf("paper worst case (every LED labelled): %u frames\n", info.frames);

    /* The explicit stack's high-water mark in the worst case: ceil(log2(max(R, C))) entries, within
     * SEARCH_STACK_DEPTH (which keeps one spare). */
    unsigned high = 0;
    frame_t pattern;
    search_begin(&s, SEARCH_PAPER);
    while (search_next_frame(&s, &pattern)) {
        if (s.u.paper.depth > high)
            high = s.u.paper.depth;
        search_feed(&s, sim_lit_bits(&w, &pattern), NULL);
    }
    printf("paper stack high-water mark: %u of %u entries\n", high, (unsigned)SEARCH_STACK_DEPTH);
    CHECK(high <= SEARCH_CLOG2(SEARCH_MAX_DIM) && high < SEARCH_STACK_DEPTH, "stack high-water %u", high);

    unsigned bad = 0;
    for (unsigned n = 0; n < 300; n++) {
        memset(&w, 0, sizeof w);
        w.count = SEARCH_SENSORS;
        unsigned density = 1u + rng_below(60); /* percent */
        frame_t uni;
        frame_clear(&uni);
        for (unsigned k = 0; k < SEARCH_SENSORS; k++)
            for (unsigned i = 0; i < FRAME_LEDS; i++)
                if (rng_below(100) < density / (k + 1)) {
                    frame_set_index(&w.visible[k], i);
                    frame_set_index(&uni, i);
                }
        info = run(&s, SEARCH_PAPER, &w, n % 10 == 0);
        res = search_result(&s);
        bool ok = res->status == SEARCH_DONE && info.all_product && info.all_nonempty && info.retry_stable
                  && frame_equal(&res->labelled, &uni) && info.frames <= SEARCH_PAPER_MAX_FRAMES;
        for (unsigned k = 0; k < SEARCH_SENSORS; k++)
            ok = ok && matches_visible_set(&res->sensor[k], &w.visible[k]);
        bad += !ok;
    }
    CHECK(bad == 0, "paper, random visible sets: %u of 300 wrong", bad);
}

static void test_frame_cap_and_errors(void)
{
    search_t s;
    frame_t pattern;
    search_begin(&s, SEARCH_RASTER);
    search_set_frame_cap(&s, 5);
    unsigned frames = 0;
    while (search_next_frame(&s, &pattern)) {
        search_feed(&s, 0x01, NULL);
        frames++;
    }
    CHECK(frames == 5 && search_result(&s)->status == SEARCH_CAPPED, "cap 5: %u frames, status %u", frames,
          search_result(&s)->status);
    CHECK(frame_count(&pattern) == 0, "a finished search hands out a cleared pattern");

    search_begin(&s, SEARCH_GRAY);
    search_set_frame_cap(&s, 60000); /* never raised above the worst case */
    CHECK(s.frame_cap == SEARCH_GRAY_FRAMES, "cap raised to %u", s.frame_cap);

    search_begin(&s, (search_strategy_t)SEARCH_STRATEGY_COUNT);
    CHECK(!search_next_frame(&s, &pattern) && search_result(&s)->status == SEARCH_ERROR,
          "unknown strategy: status %u", search_result(&s)->status);

    /* feed without a pending pattern is ignored */
    search_begin(&s, SEARCH_PAPER);
    search_feed(&s, 0xFF, NULL);
    CHECK(search_result(&s)->frames == 0, "unsolicited feed counted");
    /* raster: the LDR is attributed the LED of the frame it saw */
    search_begin(&s, SEARCH_RASTER);
    unsigned n = 0;
    while (search_next_frame(&s, &pattern)) {
        search_feed(&s, n == 3 ? 0x01 : 0x00, NULL);
        n++;
    }
    CHECK(search_result(&s)->sensor[0].led == 3, "raster: LED %u", search_result(&s)->sensor[0].led);
}

/* GRAY calibration: a leak trips every LDR when half the floor is lit, so every bit reads mixed; the
 * raw levels (lower = brighter) still tell the frame holding the LDR's LED. */
static void test_gray_raw_margin(void)
{
    const uint16_t dark = 900, leak = 80, near = 500, margin = 100;
    unsigned bad_with = 0, ambiguous_without = 0;
    for (unsigned led = 0; led < FRAME_LEDS; led += 7) {
        for (int calibrated = 0; calibrated < 2; calibrated++) {
            search_t s;
            frame_t pattern;
            search_begin(&s, SEARCH_GRAY);
            if (calibrated)
                search_set_raw_margin(&s, margin);
            while (search_next_frame(&s, &pattern)) {
                bool own =
                    frame_get(&pattern, (led_coord_t)(led / FRAME_COLS), (led_coord_t)(led % FRAME_COLS));
                bool half = frame_count(&pattern) * 2u >= FRAME_LEDS;
                uint8_t bits = (own || half) ? 0x01 : 0x00;
                uint16_t raw[SEARCH_SENSORS];
                for (unsigned k = 0; k < SEARCH_SENSORS; k++)
                    raw[k] = dark;
                raw[0] = (uint16_t)((own ? near : dark) - (half ? leak : 0));
                search_feed(&s, bits, raw);
            }
            const search_sensor_t *sn = &search_result(&s)->sensor[0];
            if (calibrated)
                bad_with += !(sn->status == SEARCH_SENSOR_FOUND && sn->led == led);
            else
                ambiguous_without += sn->status == SEARCH_SENSOR_AMBIGUOUS;
        }
    }
    CHECK(bad_with == 0, "gray with raw margin: %u LEDs not recovered", bad_with);

    /* An invalid raw slot (failed conversion, 0xFFFF) must not decide a bit: without it the leak
     * makes the LDR ambiguous again, never a wrong LED. */
    search_t s;
    frame_t pattern;
    unsigned wrong = 0;
    const unsigned led = FRAME_LED_INDEX(FRAME_ROWS / 2, FRAME_COLS / 3);
    search_begin(&s, SEARCH_GRAY);
    search_set_raw_margin(&s, margin);
    unsigned n = 0;
    while (search_next_frame(&s, &pattern)) {
        bool own = frame_get(&pattern, (led_coord_t)(led / FRAME_COLS), (led_coord_t)(led % FRAME_COLS));
        uint16_t raw[SEARCH_SENSORS];
        for (unsigned k = 0; k < SEARCH_SENSORS; k++)
            raw[k] = dark;
        raw[0] = n % 2 == 0 ? SEARCH_RAW_INVALID : (uint16_t)(own ? near : dark);
        search_feed(&s, 0x01, raw);
        n++;
    }
    const search_sensor_t *sn = &search_result(&s)->sensor[0];
    wrong += sn->status != SEARCH_SENSOR_AMBIGUOUS;
    CHECK(wrong == 0, "gray: invalid raw levels decided a bit (status %u led %u)", sn->status, sn->led);
    CHECK(ambiguous_without > 0, "gray without calibration should fail on the leak (none did)");
}

/* GRAY on explicit neighbour pairs and 2x2 boxes: the lower-boundary rule. */
static void test_gray_boundaries(void)
{
    search_t s;
    sim_world_t w;
    frame_t set;
    unsigned bad = 0, bad_far = 0;
    for (unsigned r = 0; r + 1 < FRAME_ROWS; r++)
        for (unsigned c = 0; c + 1 < FRAME_COLS; c++)
            for (unsigned shape = 0; shape < 3; shape++) {
                frame_clear(&set);
                frame_set_index(&set, FRAME_LED_INDEX(r, c));
                if (shape == 0 || shape == 2)
                    frame_set_index(&set, FRAME_LED_INDEX(r, c + 1));
                if (shape == 1 || shape == 2)
                    frame_set_index(&set, FRAME_LED_INDEX(r + 1, c));
                if (shape == 2)
                    frame_set_index(&set, FRAME_LED_INDEX(r + 1, c + 1));
                world_single(&w, &set);
                run(&s, SEARCH_GRAY, &w, false);
                bad += !gray_matches(&search_result(&s)->sensor[0], &set);
            }
    /* any two LEDs: their bounding box, or AMBIGUOUS when it is more than 2 wide or high */
    for (unsigned n = 0; n < 500; n++) {
        unsigned a = rng_below(FRAME_LEDS), b = rng_below(FRAME_LEDS);
        frame_clear(&set);
        frame_set_index(&set, a);
        frame_set_index(&set, b);
        world_single(&w, &set);
        run(&s, SEARCH_GRAY, &w, false);
        bad_far += !gray_box_ok(&search_result(&s)->sensor[0], &set);
    }
    CHECK(bad == 0, "gray: %u neighbour pairs / boxes decoded wrongly", bad);
    CHECK(bad_far == 0, "gray: %u random pairs decoded to something but their bounding box", bad_far);
}

/* The paper search's mean frame count with the whole ring on the floor, for comparison with
 * docs/geometry.md ("typical means: 34 / 57 / 80 / 103 frames at rho = 0.35 / 0.5 / 0.71 / 1.0").
 * Printed, and checked within 5 %: the notes' pose distribution is not stated. */
static void test_paper_frame_means(void)
{
    static const double rhos[] = { 0.35, 0.5, 0.71, 1.0 };
    static const double notes[] = { 34.0, 57.0, 80.0, 103.0 };
    search_t s;
    sim_world_t w;
    for (unsigned i = 0; i < sizeof rhos / sizeof rhos[0]; i++) {
        sim_robot_t robot = sim_board_robot(rhos[i]);
        unsigned long sum = 0;
        for (unsigned n = 0; n < RANDOM_POSES; n++) {
            sim_pose_t pose = { rng_uniform(robot.radius, FRAME_COLS - 1 - robot.radius),
                                rng_uniform(robot.radius, FRAME_ROWS - 1 - robot.radius),
                                rng_uniform(0.0, 360.0) };
            sim_place(&w, &robot, &pose);
            sum += run(&s, SEARCH_PAPER, &w, false).frames;
        }
        double mean = (double)sum / RANDOM_POSES;
        printf("paper frames, ring on the floor, rho=%.2f: mean %.1f (notes: %.0f)\n", rhos[i], mean,
               notes[i]);
        if (FRAME_ROWS == 16 && FRAME_COLS == 16)
            CHECK(fabs(mean - notes[i]) <= 0.05 * notes[i], "paper mean frames %.1f vs notes %.0f", mean,
                  notes[i]);
    }
}

int main(void)
{
    uint64_t seed = rng_seed_from_env(20240601u);
    printf("search host tests: grid %ux%u, %u LDRs, seed %llu\n", FRAME_ROWS, FRAME_COLS, SEARCH_SENSORS,
           (unsigned long long)seed);
    printf("sizeof(search_t) = %u bytes (host), stack depth %u\n", (unsigned)sizeof(search_t),
           (unsigned)SEARCH_STACK_DEPTH);
    test_gray_code();
    test_single_led();
    test_paper_split_rule();
    test_nothing_visible();
    test_random_poses(RHO_SINGLE, true);
    test_random_poses(RHO_PAIR, true);
    test_random_poses(RHO_WIDE, false);
    test_paper_worst_case();
    test_paper_frame_means();
    test_frame_cap_and_errors();
    test_gray_raw_margin();
    test_gray_boundaries();
    return check_summary("test_search_host");
}
