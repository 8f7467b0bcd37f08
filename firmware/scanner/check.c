/* The check frames and their judgement; see check.h. */
#include "check.h"

#include "geometry.h"

/* Inside the LEDs' hull: LED (r, c) sits at (c, r), so the hull is [0, cols-1] x [0, rows-1]. */
static bool over_floor(geo_vec_t p)
{
    return p.x >= 0.0f && p.y >= 0.0f && p.x <= (float)(FRAME_COLS - 1) && p.y <= (float)(FRAME_ROWS - 1);
}

void check_pattern(check_frame_t which, frame_t *pattern)
{
    if (which == CHECK_FULL)
        frame_fill(pattern);
    else
        frame_clear(pattern);
}

void check_judge(const check_readings_t *r, const est_result_t *fix, const est_ring_t *ring,
                 check_findings_t *out)
{
    uint8_t all = (uint8_t)((1u << SEARCH_SENSORS) - 1u);
    uint8_t dark = r->lit[CHECK_DARK];
    out->blind = 0;
    out->stuck = 0;
    for (uint8_t k = 0; k < SEARCH_SENSORS; k++) {
        uint16_t a = r->raw[CHECK_FULL][k], b = r->raw[CHECK_DARK][k];
        uint16_t change = a > b ? (uint16_t)(a - b) : (uint16_t)(b - a);
        uint8_t bit = (uint8_t)(1u << k);
        if ((dark & bit) && change <= CHECK_STILL_COUNTS)
            out->stuck |= bit;
        if (fix && !(r->lit[CHECK_FULL] & bit) && over_floor(est_sensor_position(ring, fix, k)))
            out->blind |= bit;
    }
    /* LDRs that respond to the floor: not stuck, not blind. The ambient rose if all of them (at least
     * two, so that one stray LED under a lone responding LDR is not taken for the room) see light. */
    uint8_t responding = (uint8_t)(all & ~out->stuck & ~out->blind);
    uint8_t seen = (uint8_t)(dark & responding);
    uint8_t n = 0;
    for (uint8_t bits = responding; bits; bits &= (uint8_t)(bits - 1u))
        n++;
    out->ambient = n >= 2 && seen == responding;
    out->stray = out->ambient ? 0 : seen;
}

uint8_t check_suspect_sensors(const check_findings_t *f)
{
    return (uint8_t)(f->blind | f->stuck | f->stray);
}
