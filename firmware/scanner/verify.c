/* LED verification; see verify.h. */
#include "verify.h"

#include "display.h"
#include "geometry.h"

#include <string.h>

static geo_vec_t led_at(uint16_t led)
{
    return geo_vec((float)(led % FRAME_COLS), (float)(led / FRAME_COLS));
}

/* Add the LEDs within VERIFY_JUDGE_PITCH of p for LDR k (not `alive`, an LED it decoded alone). */
static void add_around(verify_t *v, uint8_t k, geo_vec_t p, uint16_t alive)
{
    int16_t r0 = (int16_t)floorf(p.y - VERIFY_JUDGE_PITCH), r1 = (int16_t)ceilf(p.y + VERIFY_JUDGE_PITCH);
    int16_t c0 = (int16_t)floorf(p.x - VERIFY_JUDGE_PITCH), c1 = (int16_t)ceilf(p.x + VERIFY_JUDGE_PITCH);
    for (int16_t r = r0 < 0 ? 0 : r0; r <= r1 && r < FRAME_ROWS; r++) {
        for (int16_t c = c0 < 0 ? 0 : c0; c <= c1 && c < FRAME_COLS; c++) {
            uint16_t led = FRAME_LED_INDEX(r, c);
            if (led == alive || geo_dist(led_at(led), p) > VERIFY_JUDGE_PITCH)
                continue;
            if (v->n == VERIFY_MAX_ITEMS) {
                v->untested++;
                continue;
            }
            v->item[v->n++] = (verify_item_t){ .led = led, .owner = k, .state = VERIFY_PENDING };
        }
    }
}

void verify_plan(verify_t *v, const est_result_t *fix, const est_ring_t *ring, const search_result_t *res,
                 uint8_t skip)
{
    memset(v, 0, sizeof *v);
    for (uint8_t k = 0; k < SEARCH_SENSORS; k++) {
        v->at[k] = est_sensor_position(ring, fix, k);
        if (skip & (1u << k))
            continue;
        const search_sensor_t *sn = &res->sensor[k];
        add_around(v, k, v->at[k], sn->status == SEARCH_SENSOR_FOUND ? sn->led : SEARCH_NO_LED);
    }
}

/* Can item j be lit with item i: another LDR's, and each LED beyond the other's LDR's reach? */
static bool apart(const verify_t *v, const verify_item_t *i, const verify_item_t *j)
{
    return i->owner != j->owner && geo_dist(led_at(j->led), v->at[i->owner]) > VERIFY_APART_PITCH
           && geo_dist(led_at(i->led), v->at[j->owner]) > VERIFY_APART_PITCH;
}

bool verify_next(verify_t *v, frame_t *pattern, uint8_t *phase)
{
    frame_clear(pattern);
    v->lit = 0;
    for (uint8_t i = 0; i < v->n; i++) {
        const verify_item_t *it = &v->item[i];
        if (it->state != VERIFY_PENDING)
            continue;
        uint8_t its_phase = display_phase_of_column((uint8_t)(it->led % FRAME_COLS));
        if (v->lit == 0) {
            *phase = its_phase;
        } else {
            if (its_phase != *phase)
                continue;
            bool ok = true;
            for (uint8_t j = 0; j < i && ok; j++)
                if (v->lit & (1ul << j))
                    ok = apart(v, &v->item[j], it);
            if (!ok)
                continue;
        }
        v->lit |= 1ul << i;
        frame_set_index(pattern, it->led);
    }
    return v->lit != 0;
}

void verify_feed(verify_t *v, uint8_t lit_bits)
{
    for (uint8_t i = 0; i < v->n; i++)
        if (v->lit & (1ul << i))
            v->item[i].state = (lit_bits >> v->item[i].owner & 1u) ? VERIFY_SEEN : VERIFY_DARK;
    v->lit = 0;
}

uint8_t verify_dark_count(const verify_t *v, uint8_t except)
{
    uint8_t n = 0;
    for (uint8_t i = 0; i < v->n; i++)
        n = (uint8_t)(n + (v->item[i].state == VERIFY_DARK && !(except & (1u << v->item[i].owner))));
    return n;
}

uint8_t verify_seeing(const verify_t *v)
{
    uint8_t seeing = 0;
    for (uint8_t i = 0; i < v->n; i++)
        if (v->item[i].state == VERIFY_SEEN)
            seeing |= (uint8_t)(1u << v->item[i].owner);
    return seeing;
}
