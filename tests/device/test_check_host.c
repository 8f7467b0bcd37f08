/*
 * Host tests of firmware/scanner/check.c: what the check frames' readings say about the hardware.
 *
 * Oracle: the definitions in check.h, applied by hand to readings built for each case — blind (over
 * the floor where the fix puts it, dark with the floor lit), stray light (lit on the dark floor, gone
 * with the sinks off), stuck (lit on the dark floor and with the sinks off, not on every LDR that
 * sees), the room's light (on every LDR that sees, at least two) — and the fix's LDR places from the
 * ring's exact geometry.
 */
#include "check.h"
#include "geometry.h"
#include "sim.h"

#include <string.h>

#define ALL ((uint8_t)((1u << SEARCH_SENSORS) - 1u))
#define BIT(k) ((uint8_t)(1u << (k)))

static est_result_t fix_at(float x, float y, float heading)
{
    est_result_t fix;
    memset(&fix, 0, sizeof fix);
    fix.status = EST_OK;
    fix.has_heading = true;
    fix.x = x;
    fix.y = y;
    fix.heading_deg = heading;
    return fix;
}

static check_readings_t readings(uint8_t full, uint8_t dark, int sinks_off /* -1: not shown */)
{
    check_readings_t r;
    memset(&r, 0, sizeof r);
    r.lit[CHECK_FULL] = full;
    r.lit[CHECK_DARK] = dark;
    r.shown = CHECK_FRAMES;
    if (sinks_off >= 0) {
        r.shown = CHECK_MAX_FRAMES;
        r.lit[CHECK_SINKS_OFF] = (uint8_t)sinks_off;
    }
    return r;
}

static void expect(const char *what, const check_readings_t *r, const est_result_t *fix, uint8_t blind,
                   uint8_t stuck, uint8_t stray, bool ambient)
{
    est_ring_t ring = est_ring_board();
    check_findings_t f;
    check_judge(r, fix, &ring, &f);
    CHECK(f.blind == blind && f.stuck == stuck && f.stray == stray && f.ambient == ambient,
          "%s: blind %02x stuck %02x stray %02x ambient %d, want %02x %02x %02x %d", what, f.blind, f.stuck,
          f.stray, f.ambient, blind, stuck, stray, ambient);
    CHECK(check_suspect_sensors(&f) == (uint8_t)(f.blind | f.stuck | f.stray), "%s: suspects", what);
}

/* The centre of the floor: every LDR of the ring inside the LEDs' hull. */
static est_result_t centred(void)
{
    return fix_at((float)(FRAME_COLS - 1) / 2.0f, (float)(FRAME_ROWS - 1) / 2.0f, 10.0f);
}

static void test_a_sound_floor(void)
{
    est_result_t fix = centred();
    check_readings_t r = readings(ALL, 0, -1);
    expect("sound floor", &r, &fix, 0, 0, 0, false);
    expect("sound floor, no fix", &r, NULL, 0, 0, 0, false);
}

static void test_blind_needs_a_place_over_the_floor(void)
{
    est_result_t fix = centred();
    check_readings_t r = readings((uint8_t)(ALL & ~BIT(3)), 0, -1);
    expect("LDR 3 dark with the floor lit, over the floor", &r, &fix, BIT(3), 0, 0, false);
    expect("... without a fix nothing can be said", &r, NULL, 0, 0, 0, false);
    /* Put LDR 3 half a pitch beyond the floor's left edge: dark there is no fault. */
    est_ring_t ring = est_ring_board();
    est_result_t probe = fix_at(0.0f, (float)(FRAME_ROWS - 1) / 2.0f, 0.0f);
    geo_vec_t p3 = est_sensor_position(&ring, &probe, 3);
    est_result_t off = fix_at(-0.5f - p3.x, (float)(FRAME_ROWS - 1) / 2.0f, 0.0f);
    geo_vec_t q3 = est_sensor_position(&ring, &off, 3);
    CHECK(fabsf(q3.x + 0.5f) < 1e-4f, "LDR 3 placed at x = -0.5 (got %f)", (double)q3.x);
    expect("LDR 3 dark with the floor lit, beyond the floor", &r, &off, 0, 0, 0, false);
}

static void test_light_on_the_dark_floor(void)
{
    est_result_t fix = centred();
    check_readings_t stray = readings(ALL, BIT(2), 0);
    expect("gone with the sinks off: an LED that stays on", &stray, &fix, 0, 0, BIT(2), false);
    check_readings_t stuck = readings(ALL, BIT(5), BIT(5));
    expect("stays with the sinks off, one LDR: stuck", &stuck, &fix, 0, BIT(5), 0, false);
    check_readings_t both = readings(ALL, BIT(0) | BIT(1), BIT(1));
    expect("one of each", &both, &fix, 0, BIT(1), BIT(0), false);
    check_readings_t room = readings(ALL, ALL, ALL);
    expect("every LDR, staying: the room", &room, &fix, 0, 0, 0, true);
    check_readings_t room_blind = readings((uint8_t)(ALL & ~BIT(6)), (uint8_t)(ALL & ~BIT(6)),
                                           (uint8_t)(ALL & ~BIT(6)));
    expect("every LDR that sees, staying: the room (a blind one aside)", &room_blind, &fix, BIT(6), 0, 0, true);
    check_readings_t some = readings(ALL, (uint8_t)(ALL & ~BIT(4)), (uint8_t)(ALL & ~BIT(4)));
    expect("all but one LDR that sees: stuck, not the room", &some, &fix, 0, (uint8_t)(ALL & ~BIT(4)), 0,
           false);
    check_readings_t lone = readings(BIT(7), BIT(7), BIT(7));
    expect("the one LDR that sees of eight: stuck, not the room (that takes two)", &lone, &fix,
           (uint8_t)(ALL & ~BIT(7)), BIT(7), 0, false);
}

int main(void)
{
    printf("check host tests: grid %ux%u, %u LDRs\n", FRAME_ROWS, FRAME_COLS, SEARCH_SENSORS);
    test_a_sound_floor();
    test_blind_needs_a_place_over_the_floor();
    test_light_on_the_dark_floor();
    return check_summary("test_check_host");
}
