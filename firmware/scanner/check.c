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

static uint8_t count_bits(uint8_t bits)
{
    uint8_t n = 0;
    for (; bits; bits &= (uint8_t)(bits - 1u))
        n++;
    return n;
}

void check_judge(const check_readings_t *r, const est_result_t *fix, const est_ring_t *ring,
                 check_findings_t *out)
{
    uint8_t all = (uint8_t)((1u << SEARCH_SENSORS) - 1u);
    uint8_t dark = r->lit[CHECK_DARK];
    uint8_t persistent = r->shown > CHECK_SINKS_OFF ? (uint8_t)(dark & r->lit[CHECK_SINKS_OFF]) : 0;
    out->blind = 0;
    for (uint8_t k = 0; k < SEARCH_SENSORS; k++) {
        uint8_t bit = (uint8_t)(1u << k);
        if (fix && !(r->lit[CHECK_FULL] & bit) && over_floor(est_sensor_position(ring, fix, k)))
            out->blind |= bit;
    }
    /* The room's light reaches every LDR that can see (at least two, so that one stuck LDR among
     * blind ones is not taken for the room). */
    uint8_t seeing = (uint8_t)(all & ~out->blind);
    out->ambient = count_bits(seeing) >= 2 && (persistent & seeing) == seeing;
    out->stuck = out->ambient ? 0 : persistent;
    out->stray = (uint8_t)(dark & ~persistent);
}

uint8_t check_suspect_sensors(const check_findings_t *f)
{
    return (uint8_t)(f->blind | f->stuck | f->stray);
}
