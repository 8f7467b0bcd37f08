/* Host command LOC; see locate.h. */
#include "locate.h"

#include "check.h"
#include "display.h"
#include "estimate.h"
#include "frame.h"
#include "frame_hold.h"
#include "hostproto.h"
#include "points.h"
#include "progmem.h"
#include "radio.h"
#include "radio_commands.h"
#include "radio_time.h"
#include "recalibrate.h"
#include "search.h"
#include "verify.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

/* The estimators the robot runs (robot/pose.h), by the radio's numbers. */
typedef enum {
    LOCATE_CIRCLE3 = 0,
    LOCATE_TWO_POINTS,
    LOCATE_RIGID_FIT,
    LOCATE_ESTIMATOR_COUNT
} locate_estimator_t;
_Static_assert(LOCATE_CIRCLE3 == RADIO_EST_CIRCLE3 && LOCATE_TWO_POINTS == RADIO_EST_TWO_POINTS
                   && LOCATE_RIGID_FIT == RADIO_EST_RIGID_FIT && LOCATE_ESTIMATOR_COUNT == RADIO_EST_COUNT,
               "LOC names the radio's estimators");


static const char strategy_paper[] PROGMEM = "paper";
static const char strategy_gray[] PROGMEM = "gray";
static const char strategy_raster[] PROGMEM = "raster";
static const char *const strategy_names[SEARCH_STRATEGY_COUNT] PROGMEM = {
    [SEARCH_PAPER] = strategy_paper,
    [SEARCH_GRAY] = strategy_gray,
    [SEARCH_RASTER] = strategy_raster,
};
static const char estimator_circle3[] PROGMEM = "circle3";
static const char estimator_two_points[] PROGMEM = "two-points";
static const char estimator_rigid_fit[] PROGMEM = "rigid-fit";
static const char *const estimator_names[LOCATE_ESTIMATOR_COUNT] PROGMEM = {
    [LOCATE_CIRCLE3] = estimator_circle3,
    [LOCATE_TWO_POINTS] = estimator_two_points,
    [LOCATE_RIGID_FIT] = estimator_rigid_fit,
};
static const char sensor_none[] PROGMEM = "none";
static const char sensor_found[] PROGMEM = "found";
static const char sensor_multiple[] PROGMEM = "multiple";
static const char sensor_ambiguous[] PROGMEM = "ambiguous";
static const char *const sensor_names[] PROGMEM = {
    [SEARCH_SENSOR_NONE] = sensor_none,
    [SEARCH_SENSOR_FOUND] = sensor_found,
    [SEARCH_SENSOR_MULTIPLE] = sensor_multiple,
    [SEARCH_SENSOR_AMBIGUOUS] = sensor_ambiguous,
};

#define LOCATE_DEFAULT_STRATEGY SEARCH_GRAY
#define LOCATE_DEFAULT_ESTIMATOR LOCATE_RIGID_FIT
#define LOCATE_PAPER_ESTIMATOR LOCATE_CIRCLE3 /* the paper's own pipeline: LOC paper, no estimator */
#define LOCATE_MILLI 1000.0f
#define LOCATE_CENTI 100.0f
#define LOCATE_HEX_LEDS 4u /* LEDs per hex digit of the SHOW BITS format */
/* The radio exchanges of a fix after the scan, at most: the points (POINTS_LOW, POINTS_HIGH), then
 * up to two estimates (the second without a blind LDR), each an ESTIMATE that may find the points
 * lost (no-points: sent again, asked again): 2 + 2 x (1 + 2 + 1). */
#define LOCATE_FIX_EXCHANGES_MAX 10u

typedef struct {
    uint8_t strategy;  /* search_strategy_t */
    uint8_t estimator; /* locate_estimator_t */
    bool trace;
    bool verify;       /* test the LEDs around the fix (verify.h) */
} locate_request_t;

typedef struct {
    uint32_t show_us;
    uint32_t radio_us;
    uint16_t retries;
} locate_cost_t;

/* The search and verification states are large (search.h: ~160 bytes on 16x16, verify.h ~170):
 * kept off the stack. */
static search_t search;
/* VERIFY's plan is made only once the check frames' levels have been judged: they share the space. */
static union {
    verify_t verify;
    check_levels_t check_levels;
} late;

/* Index of token in a PROGMEM name table, or -1. */
static int8_t lookup(const char *token, const char *const *table_P, uint8_t count)
{
    for (uint8_t i = 0; i < count; i++)
        if (strcmp_P(token, (const char *)pgm_read_ptr(&table_P[i])) == 0)
            return (int8_t)i;
    return -1;
}

/* Arguments in any order, each at most once; false after sending ERR ARG. */
static bool parse(hostproto_args_t *args, locate_request_t *req)
{
    bool have_strategy = false, have_estimator = false;
    req->strategy = LOCATE_DEFAULT_STRATEGY;
    req->estimator = LOCATE_DEFAULT_ESTIMATOR;
    req->trace = false;
    req->verify = false;
    for (const char *token; (token = hostproto_next_token(args)) != NULL;) {
        int8_t s = lookup(token, strategy_names, SEARCH_STRATEGY_COUNT);
        int8_t e = lookup(token, estimator_names, LOCATE_ESTIMATOR_COUNT);
        if (s >= 0 && !have_strategy) {
            req->strategy = (uint8_t)s;
            have_strategy = true;
        } else if (e >= 0 && !have_estimator) {
            req->estimator = (uint8_t)e;
            have_estimator = true;
        } else if (strcmp_P(token, PSTR("TRACE")) == 0 && !req->trace) {
            req->trace = true;
        } else if (strcmp_P(token, PSTR("VERIFY")) == 0 && !req->verify) {
            req->verify = true;
        } else {
            if (s >= 0 || e >= 0)
                hostproto_error("ARG", "repeated");
            else
                hostproto_error("ARG", "unknown-option");
            return false;
        }
    }
    if (!have_estimator && req->strategy == SEARCH_PAPER)
        req->estimator = LOCATE_PAPER_ESTIMATOR;
    return true;
}

/* The pattern as SHOW BITS hex: digit i = LEDs 4i (its MSB) .. 4i+3. */
static void put_pattern(const frame_t *pattern)
{
    for (uint16_t first = 0; first < FRAME_LEDS; first += LOCATE_HEX_LEDS) {
        uint8_t digit = 0;
        for (uint8_t j = 0; j < LOCATE_HEX_LEDS; j++) {
            uint16_t led = (uint16_t)(first + j);
            digit = (uint8_t)(digit << 1);
            if (led < FRAME_LEDS && frame_get(pattern, (led_coord_t)(led / FRAME_COLS), (led_coord_t)(led % FRAME_COLS)))
                digit |= 1u;
        }
        hostproto_put_char(digit < 10u ? (char)('0' + digit) : (char)('A' + (digit - 10u)));
    }
}

static void put_frame_line(uint16_t frame, uint8_t bits, const frame_t *pattern)
{
    hostproto_begin();
    hostproto_put_lit("FRM n=");
    hostproto_put_u32(frame);
    hostproto_put_lit(" bits=");
    hostproto_put_hex8(bits);
    hostproto_put_lit(" leds=");
    put_pattern(pattern);
    hostproto_end();
}

/* The end of a LOC that lost the robot (the floor is blank). */
static void radio_failed(radio_outcome_t outcome)
{
    hostproto_error_P(PSTR("RADIO"), outcome == RADIO_DEAD ? PSTR("dead") : PSTR("no-reply"));
}

typedef enum {
    SCAN_DONE = 0,
    SCAN_FAILED,      /* ERR RADIO sent */
    SCAN_ROBOT_RESET, /* a reply says the robot lost its calibration (recalibrate.h): scan again */
} scan_end_t;

/* A frame's hold of 0: the robot decides the frame as soon as its samples prove it, by the hold at the
 * latest (robot/decide.h: DECIDE_REQUEST): every search frame. The check frames keep the hold: check.h
 * weighs their levels, not only their bits, against how far an LDR settles in one hold. */
#define LOCATE_DECIDED 0UL

/* Show a pattern in one decoder phase (DISPLAY_ALL_PHASES: multiplexed), hold it hold_us for the LDRs
 * to settle (or have the robot decide it: LOCATE_DECIDED), and sample the robot (the floor blanked when
 * it fails: ERR RADIO sent, or the robot reset). *frame gets the frame's number; during_hold (or NULL)
 * runs while the frame is held (the previous frame's trace goes out), or before the robot is asked to
 * decide it. (Scalars, not a struct by value: the scan's stack is the scanner's deepest.) */
static scan_end_t show_and_sample(const frame_t *pattern, uint8_t phase, uint32_t hold_us, radio_stopwatch_t *sw,
                                  locate_cost_t *cost, radio_reply_t *reply, uint16_t *frame,
                                  void (*during_hold)(void))
{
    uint32_t shown_at = radio_stopwatch_us(sw);
    display_show_held(pattern, phase);
    display_sync();
    *frame = radio_cmd_frame_shown();
    uint32_t held_from = radio_stopwatch_us(sw);
    if (during_hold)
        during_hold();
    radio_stopwatch_wait_until(sw, held_from + hold_us);
    cost->show_us += radio_stopwatch_us(sw) - shown_at;

    radio_outcome_t outcome = radio_sample(*frame, hold_us == LOCATE_DECIDED, reply);
    cost->radio_us += reply->t_us;
    cost->retries = (uint16_t)(cost->retries + reply->retries);
    if (outcome != RADIO_DONE) {
        display_blank();
        radio_failed(outcome);
        return SCAN_FAILED;
    }
    if (recalibrate_lost(reply->cal)) { /* its lit bits are not the calibrated decision */
        display_blank();
        return SCAN_ROBOT_RESET;
    }
    return SCAN_DONE;
}

/* The traced frame whose FRM line is still to be sent (sent while the next frame is held). */
static struct {
    frame_t pattern;
    uint16_t frame;
    uint8_t bits;
    bool pending;
} traced;

static void put_traced(void)
{
    if (traced.pending)
        put_frame_line(traced.frame, traced.bits, &traced.pattern);
    traced.pending = false;
}

/* Run the search to its end, then the check frames (check.h); the floor is blank at the end. */
static scan_end_t scan(const locate_request_t *req, radio_stopwatch_t *sw, locate_cost_t *cost,
                       check_readings_t *checks)
{
    frame_t pattern;
    radio_reply_t reply;
    uint16_t frame;
    traced.pending = false;

    search_begin(&search, (search_strategy_t)req->strategy);
    while (search_next_frame(&search, &pattern)) {
        scan_end_t end =
            show_and_sample(&pattern, DISPLAY_ALL_PHASES, LOCATE_DECIDED, sw, cost, &reply, &frame, put_traced);
        if (end != SCAN_DONE)
            return end;
        search_feed(&search, reply.lit_bits, reply.raw);
        if (req->trace) {
            traced.pattern = pattern;
            traced.frame = frame;
            traced.bits = reply.lit_bits;
            traced.pending = true;
        }
    }
    /* the sinks-off and dark-again frames only when an LDR saw the dark floor lit: whose light? */
    for (uint8_t c = 0; c < CHECK_FRAMES || (c < CHECK_MAX_FRAMES && checks->lit[CHECK_DARK]); c++) {
        (c == CHECK_FULL ? frame_fill : frame_clear)(&pattern); /* the floor lit, else dark */
        display_sinks(c != CHECK_SINKS_OFF);
        scan_end_t end =
            show_and_sample(&pattern, DISPLAY_ALL_PHASES, FRAME_HOLD_US, sw, cost, &reply, &frame, put_traced);
        display_sinks(true);
        if (end != SCAN_DONE)
            return end;
        checks->lit[c] = reply.lit_bits;
        for (uint8_t k = 0; k < SEARCH_SENSORS; k++)
            late.check_levels[k][c] = reply.raw[k];
    }
    display_blank();
    return SCAN_DONE;
}

/* The robot's estimate by the estimator from the points of the LDRs in valid; the points are sent
 * again once if the robot lost them (it reset since). False after sending ERR RADIO. */
static bool estimate(uint8_t estimator, uint8_t valid, const radio_points_t points[2], est_result_t *fix,
                     locate_cost_t *cost)
{
    radio_outcome_t outcome = radio_estimate(estimator, valid, fix, &cost->retries, &cost->radio_us);
    if (outcome == RADIO_DONE && fix->status == EST_NO_POINTS) {
        outcome = radio_send_points(points, &cost->retries, &cost->radio_us);
        if (outcome == RADIO_DONE)
            outcome = radio_estimate(estimator, valid, fix, &cost->retries, &cost->radio_us);
    }
    if (outcome != RADIO_DONE) {
        radio_failed(outcome);
        return false;
    }
    return true;
}

/* An LED as row,col. */
static void put_led(uint16_t led)
{
    hostproto_put_u32(led / FRAME_COLS);
    hostproto_put_char(',');
    hostproto_put_u32(led % FRAME_COLS);
}

static const char finding_blind[] PROGMEM = "blind";
static const char finding_stray[] PROGMEM = "stray-light";
static const char finding_dark_led[] PROGMEM = "dark-led";

/* The start of an FLT line: the LDR and the kind of finding. */
static void begin_finding(uint8_t k, const char *kind_P)
{
    hostproto_begin();
    hostproto_put_lit("FLT i=");
    hostproto_put_u32(k);
    hostproto_put_lit(" kind=");
    hostproto_put_str_P(kind_P);
}

static void put_sensors(const search_result_t *res, points_rule_t rule, uint8_t valid)
{
    for (uint8_t k = 0; k < SEARCH_SENSORS; k++) {
        const search_sensor_t *sn = &res->sensor[k];
        hostproto_begin();
        hostproto_put_lit("SNS i=");
        hostproto_put_u32(k);
        hostproto_put_lit(" st=");
        hostproto_put_str_P((const char *)pgm_read_ptr(&sensor_names[sn->status]));
        if (sn->led < FRAME_LEDS) {
            hostproto_put_lit(" led=");
            put_led(sn->led);
            hostproto_put_lit(" n=");
            hostproto_put_u32(sn->count);
        }
        uint16_t n, sum_col, sum_row;
        if ((valid & (1u << k)) && points_of_sensor(sn, rule, &n, &sum_col, &sum_row)) {
            hostproto_put_lit(" x=");
            hostproto_put_fixed((float)sum_col / (float)n, LOCATE_MILLI);
            hostproto_put_lit(" y=");
            hostproto_put_fixed((float)sum_row / (float)n, LOCATE_MILLI);
        }
        hostproto_end();
    }
}

/* Test the LEDs around the fix (verify.h); false after sending the terminal ERR (RADIO, or ROBOT
 * reset: the robot reset during verification, its verdicts are void). The floor is left dark long
 * enough for every LDR to settle from full-duty light, so the next command starts as after a
 * multiplexed frame. */
static bool verify_leds(const est_result_t *fix, const check_findings_t *findings,
                        radio_stopwatch_t *sw, locate_cost_t *cost)
{
    frame_t pattern;
    radio_reply_t reply;
    uint16_t frame;
    uint8_t phase = 0;
    locate_cost_t own = { 0, 0, 0 }; /* show_us and radio_us stay the scan's; verify_us is the total */
    scan_end_t end = SCAN_DONE;
    verify_plan(&late.verify, fix, search_result(&search), findings->stray, findings->blind);
    while (end == SCAN_DONE && verify_next(&late.verify, &pattern, &phase)) {
        end = show_and_sample(&pattern, phase, VERIFY_HOLD_US, sw, &own, &reply, &frame, NULL);
        if (end == SCAN_DONE)
            verify_feed(&late.verify, reply.raw);
    }
    cost->retries = (uint16_t)(cost->retries + own.retries);
    if (end == SCAN_ROBOT_RESET)
        hostproto_error_P(PSTR("ROBOT"), PSTR("reset"));
    if (end != SCAN_DONE)
        return false;
    display_blank();
    radio_stopwatch_wait_until(sw, radio_stopwatch_us(sw) + VERIFY_HOLD_US);
    return true;
}

/* The LEDs found dark by LDRs known to work (a blind LDR that saw none of its test LEDs is dead: its
 * LEDs' darkness says nothing). */
static void put_dark_leds(uint8_t blind)
{
    for (uint8_t i = 0; i < late.verify.n; i++) {
        const verify_item_t *it = &late.verify.item[i];
        if (it->state != VERIFY_DARK || (blind & (1u << it->owner)))
            continue;
        begin_finding(it->owner, finding_dark_led);
        hostproto_put_lit(" led=");
        put_led(it->led);
        hostproto_end();
    }
}

/* One FLT line per finding about an LDR: what, and where the fix puts it (when there is one). */
static void put_findings(const check_findings_t *f, const est_result_t *fix)
{
    est_ring_t ring = est_ring_board();
    for (uint8_t k = 0; k < SEARCH_SENSORS; k++) {
        uint8_t bit = (uint8_t)(1u << k);
        const char *kind = (f->blind & bit)   ? finding_blind
                           : (f->stray & bit) ? finding_stray
                                              : NULL;
        if (!kind)
            continue;
        begin_finding(k, kind);
        if (fix) {
            geo_vec_t p = est_sensor_position(&ring, fix, k);
            hostproto_put_lit(" x=");
            hostproto_put_fixed(p.x, LOCATE_MILLI);
            hostproto_put_lit(" y=");
            hostproto_put_fixed(p.y, LOCATE_MILLI);
        }
        hostproto_end();
    }
}

/* One fix by req, answered as LOC answers it (its SNS and FLT lines, then the terminal line), or, as_fix,
 * with the OK LOC line's fields as an information line "FIX ..." (the robot holds the estimate).
 * True when there is a fix; false after the terminal ERR. */
static bool locate_run(const locate_request_t *req, bool as_fix)
{
    locate_cost_t cost = { 0, 0, 0 };
    radio_stopwatch_t sw;
    check_readings_t checks;
    uint8_t recal = 0;
    /* A robot new to the scanner is calibrated first, the floor dark and settled (recalibrate.h);
     * not a recovery, so not counted in recal. */
    if (!recalibrate_known() && !recalibrate_robot(&recal))
        return false;
    recal = 0;
    radio_stopwatch_start(&sw);
    check_findings_t findings;
    for (;;) {
        scan_end_t end = scan(req, &sw, &cost, &checks);
        if (end == SCAN_FAILED)
            return false;
        if (end == SCAN_DONE) {
            /* Stray-lit LDRs are known before the fix. Light that rose since calibration (every
             * working LDR sees the dark floor lit), and light on the dark floor that is not provably
             * an LED's nor the room's (check.h: unsure), are calibrated away and scanned again. */
            check_judge(&checks, late.check_levels, NULL, &findings);
            if (!(findings.ambient || findings.unsure) || recal >= RECAL_MAX)
                break;
        }
        if (!recalibrate_robot(&recal))
            return false;
    }

    const search_result_t *res = search_result(&search);
    points_rule_t rule = req->strategy == SEARCH_PAPER ? POINTS_LED : POINTS_CENTROID;
    radio_points_t points[2];
    est_result_t fix;
    uint8_t valid = points_from_search(res, rule, points);
    radio_outcome_t sent = radio_send_points(points, &cost.retries, &cost.radio_us);
    if (sent != RADIO_DONE) {
        radio_failed(sent);
        return false;
    }
    /* Stray-lit LDRs' points are not used. An LDR blind (or weak) to the lit floor needs the fix
     * to be judged; if the fix used it, fit again without it. */
    valid &= (uint8_t)~check_suspect_sensors(&findings);
    if (!estimate(req->estimator, valid, points, &fix, &cost))
        return false;
    est_status_t status = (est_status_t)fix.status;
    if (status == EST_OK && fix.has_heading) {
        uint8_t unseen = check_judge(&checks, late.check_levels, &fix, &findings);
        if (fix.used & unseen) {
            valid &= (uint8_t)~unseen;
            if (!estimate(req->estimator, valid, points, &fix, &cost))
                return false;
            status = (est_status_t)fix.status;
        }
    }
    uint32_t t_us = radio_stopwatch_us(&sw);
    bool verified = req->verify && status == EST_OK && fix.has_heading && !findings.ambient
                    && !(findings.stray | findings.unsure);
    /* Blind LDRs are verified too: one that sees a test LED works, and the LEDs around it are dark. */
    if (verified && !verify_leds(&fix, &findings, &sw, &cost))
        return false;
    if (verified)
        findings.blind &= (uint8_t)~verify_seeing(&late.verify);
    uint32_t verify_us = radio_stopwatch_us(&sw) - t_us;

    put_sensors(res, rule, valid);
    put_findings(&findings, status == EST_OK && fix.has_heading ? &fix : NULL);
    if (verified)
        put_dark_leds(findings.blind);
    if (findings.stray) { /* proven (check.h): whatever else the room's light did */
        hostproto_error_P(PSTR("FAULT"), PSTR("stray-light"));
        return false;
    }
    if (findings.ambient || findings.unsure) {
        hostproto_error_P(PSTR("AMBIENT"),
                          findings.ambient ? PSTR("changed-since-calibration") : PSTR("unsettled"));
        return false;
    }
    if (res->status != SEARCH_DONE) {
        hostproto_error_P(PSTR("NOFIX"), res->status == SEARCH_CAPPED ? PSTR("search-capped") : PSTR("search-error"));
        return false;
    }
    if (status != EST_OK) {
        hostproto_error_P(PSTR("NOFIX"), est_status_reason_P(status));
        return false;
    }
    if (as_fix) {
        hostproto_begin();
        hostproto_put_lit("FIX");
    } else {
        hostproto_begin_ok("LOC");
    }
    hostproto_put_lit(" x=");
    hostproto_put_fixed(fix.x, LOCATE_MILLI);
    hostproto_put_lit(" y=");
    hostproto_put_fixed(fix.y, LOCATE_MILLI);
    hostproto_put_lit(" th=");
    if (fix.has_heading)
        hostproto_put_fixed(fix.heading_deg, LOCATE_CENTI);
    else
        hostproto_put_char('-');
    hostproto_put_lit(" est=");
    hostproto_put_str_P((const char *)pgm_read_ptr(&estimator_names[req->estimator]));
    hostproto_put_lit(" res=");
    hostproto_put_fixed(fix.residual, LOCATE_MILLI);
    hostproto_put_lit(" frames=");
    hostproto_put_u32(res->frames);
    hostproto_put_lit(" checks=");
    for (uint8_t c = 0; c < CHECK_SHOWN(&checks); c++) {
        if (c)
            hostproto_put_char(',');
        hostproto_put_hex8(checks.lit[c]);
    }
    hostproto_put_lit(" faults=");
    hostproto_put_hex8(check_suspect_sensors(&findings));
    hostproto_put_lit(" retries=");
    hostproto_put_u32(cost.retries);
    hostproto_put_lit(" t_us=");
    hostproto_put_u32(t_us);
    hostproto_put_lit(" strat=");
    hostproto_put_str_P((const char *)pgm_read_ptr(&strategy_names[req->strategy]));
    hostproto_put_lit(" pt=");
    hostproto_put_str_P(rule == POINTS_LED ? PSTR("led") : PSTR("centroid"));
    hostproto_put_lit(" used=");
    hostproto_put_hex8(fix.used);
    hostproto_put_lit(" hold_us=");
    hostproto_put_u32(FRAME_HOLD_US);
    hostproto_put_lit(" show_us=");
    hostproto_put_u32(cost.show_us);
    hostproto_put_lit(" radio_us=");
    hostproto_put_u32(cost.radio_us);
    if (verified) {
        hostproto_put_lit(" verify=");
        hostproto_put_u32(late.verify.n);
        hostproto_put_char(',');
        hostproto_put_u32(verify_dark_count(&late.verify, findings.blind));
        hostproto_put_char(',');
        hostproto_put_u32(late.verify.untested);
        hostproto_put_lit(" verify_us=");
        hostproto_put_u32(verify_us);
    }
    hostproto_put_lit(" recal=");
    hostproto_put_u32(recal);
    hostproto_end();
    return true;
}

void locate_cmd(hostproto_args_t *args)
{
    locate_request_t req;
    if (parse(args, &req))
        (void)locate_run(&req, false);
}

bool locate_fix(void)
{
    locate_request_t req;
    char end = '\0';
    hostproto_args_t none = { &end };
    (void)parse(&none, &req); /* no arguments: LOC's defaults (no ERR: nothing to refuse) */
    return locate_run(&req, true);
}
