/* The robot's wheel servos; see servo.h. Datasheet: ATmega328P (Atmel-8271) §16 "16-bit
 * Timer/Counter1 with PWM": Table 16-4 mode 0 (Normal, TOP = 0xFFFF, OCR1A written at once, no double
 * buffering); Table 16-5 CS12:0 = 010: clkI/O / 8; TIMSK1.OCIE1A enables TIMER1_COMPA_vect, set when
 * TCNT1 matches OCR1A (TIFR1.OCF1A, cleared by writing 1). */
#include "servo.h"

#include "board.h"
#include "gpio.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#if !defined(BOARD_PIN_SERVO_LEFT) || !defined(BOARD_PIN_SERVO_RIGHT) || !defined(BOARD_DRIVE_FRAME_US)
#error "robot: the board must name servo_left, servo_right and give [robot.drive]"
#endif

#define SERVO_CS ((uint8_t)_BV(CS11)) /* Table 16-5: clkI/O / 8 */
_Static_assert(SERVO_TICKS_PER_US * SERVO_PRESCALER * 1000000UL == (unsigned long)(F_CPU),
               "servo: F_CPU / 8 must be a whole number of ticks per µs");
#define SERVO_FRAME_TICKS ((unsigned long)BOARD_DRIVE_FRAME_US * SERVO_TICKS_PER_US)
_Static_assert(SERVO_FRAME_TICKS < 65536UL, "servo: one frame must fit Timer1's 16 bits at clk/8");
#define SERVO_NEUTRAL_TICKS ((uint16_t)(BOARD_DRIVE_NEUTRAL_US * SERVO_TICKS_PER_US))
#define SERVO_FULL_US ((int16_t)BOARD_DRIVE_FULL_SPEED_OFFSET_US)
/* Frames of silence allowed: the stop comes at most the timeout after the last message (servo.h). */
#define SERVO_SILENCE_FRAMES ((unsigned long)BOARD_DRIVE_SILENCE_TIMEOUT_MS * 1000UL / BOARD_DRIVE_FRAME_US)
_Static_assert(SERVO_SILENCE_FRAMES >= 2 && SERVO_SILENCE_FRAMES <= 255, "servo: silence_timeout_ms is 2..255 frames");
/* The first compare match a few ticks after the timer starts: the first pulse begins at once. */
#define SERVO_START_TICKS 4u

typedef enum { PHASE_FRAME = 0, PHASE_LEFT, PHASE_RIGHT } servo_phase_t;

static volatile servo_phase_t phase;
static volatile bool running;
static volatile uint16_t left_ticks, right_ticks; /* the pulse widths, read at each pulse's start */
static volatile uint16_t frames_left;             /* pulses still to send (the drive's time) */
static volatile uint16_t then_left, then_right;   /* the second segment's widths, ticks ... */
static volatile uint16_t then_frames;             /* ... and frames, taken when frames_left ends */
static volatile uint8_t silence_left;             /* frame starts left before the silence stop */
static volatile bool next_frame;                  /* the next frame start sends pulses */
static uint16_t frame_start;
/* Odometry (servo_odometry): per wheel, the pulse's offset beyond the dead band, ticks, summed over the
 * frames begun since the last read (forward positive). */
static volatile int32_t odo_left, odo_right;

#define SERVO_DEAD_BAND_TICKS ((int16_t)(BOARD_DRIVE_DEAD_BAND_US * SERVO_TICKS_PER_US))

/* An offset in ticks with the dead band taken off: the part the speed is linear in (servo.h). */
static int16_t beyond_dead_band(int16_t ticks)
{
    return ticks > SERVO_DEAD_BAND_TICKS    ? (int16_t)(ticks - SERVO_DEAD_BAND_TICKS)
           : ticks < -SERVO_DEAD_BAND_TICKS ? (int16_t)(ticks + SERVO_DEAD_BAND_TICKS)
                                            : 0;
}

static void servo_stop(void)
{
    TCCR1B = 0; /* no clock: the timer stops */
    TIMSK1 = 0;
    gpio_low(BOARD_PIN_SERVO_LEFT);
    gpio_low(BOARD_PIN_SERVO_RIGHT);
    running = false;
}

/* Every edge comes first in its branch, so each pulse's two edges share the interrupt's latency; what
 * the next frame does is decided after the edge (next_frame). */
ISR(TIMER1_COMPA_vect)
{
    servo_phase_t p = phase;
    if (p == PHASE_LEFT) {
        gpio_low(BOARD_PIN_SERVO_LEFT);
        gpio_high(BOARD_PIN_SERVO_RIGHT);
        OCR1A = (uint16_t)(OCR1A + right_ticks);
        phase = PHASE_RIGHT;
    } else if (p == PHASE_RIGHT) {
        gpio_low(BOARD_PIN_SERVO_RIGHT);
        OCR1A = (uint16_t)(frame_start + SERVO_FRAME_TICKS);
        phase = PHASE_FRAME;
        if (frames_left == 0 && then_frames != 0) { /* the first segment's last pulse is out */
            left_ticks = then_left;
            right_ticks = then_right;
            frames_left = then_frames;
            then_frames = 0;
            next_frame = silence_left != 0;
        }
    } else if (next_frame) {
        gpio_high(BOARD_PIN_SERVO_LEFT);
        frame_start = OCR1A;
        OCR1A = (uint16_t)(frame_start + left_ticks);
        phase = PHASE_LEFT;
        odo_left += beyond_dead_band((int16_t)(left_ticks - SERVO_NEUTRAL_TICKS));
        odo_right += beyond_dead_band((int16_t)(SERVO_NEUTRAL_TICKS - right_ticks)); /* mirrored */
        frames_left--;
        silence_left--;
        next_frame = frames_left != 0 && silence_left != 0;
    } else {
        servo_stop();
    }
}

void servo_init(void)
{
    gpio_output_low(BOARD_PIN_SERVO_LEFT);
    gpio_output_low(BOARD_PIN_SERVO_RIGHT);
}

static int16_t clamp_offset(int16_t us)
{
    return us > SERVO_FULL_US ? SERVO_FULL_US : us < -SERVO_FULL_US ? (int16_t)-SERVO_FULL_US : us;
}

void servo_heard(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        silence_left = (uint8_t)(SERVO_SILENCE_FRAMES - 1u);
        next_frame = frames_left != 0;
    }
}

void servo_drive(int16_t *left_us, int16_t *right_us, uint16_t ms)
{
    *left_us = clamp_offset(*left_us);
    *right_us = clamp_offset(*right_us);
    /* Whole frames, rounded up: ms * 1000 / frame, in 32 bits. */
    servo_segment_t seg = { *left_us, *right_us,
                            (uint16_t)(((uint32_t)ms * 1000UL + BOARD_DRIVE_FRAME_US - 1UL) / BOARD_DRIVE_FRAME_US) };
    servo_segment_t none = { 0, 0, 0 };
    servo_run(&seg, &none);
}

static uint16_t left_width(const servo_segment_t *seg)
{
    return (uint16_t)(SERVO_NEUTRAL_TICKS + seg->left_us * (int16_t)SERVO_TICKS_PER_US);
}

static uint16_t right_width(const servo_segment_t *seg)
{
    return (uint16_t)(SERVO_NEUTRAL_TICKS - seg->right_us * (int16_t)SERVO_TICKS_PER_US); /* mirrored */
}

void servo_run(const servo_segment_t *first, const servo_segment_t *then)
{
    if (first->frames == 0) { /* nothing to turn: the second segment is the whole drive */
        first = then;
        then = &(const servo_segment_t){ 0, 0, 0 };
    }
    uint16_t frames = first->frames;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        left_ticks = left_width(first);
        right_ticks = right_width(first);
        then_left = left_width(then);
        then_right = right_width(then);
        then_frames = then->frames;
        frames_left = frames;
        silence_left = (uint8_t)(SERVO_SILENCE_FRAMES - 1u);
        next_frame = frames != 0;
        if (!running && frames) {
            TCCR1B = 0;
            TCCR1A = 0; /* Table 16-4 mode 0, with WGM13:12 = 0 in TCCR1B */
            TCNT1 = 0;
            OCR1A = SERVO_START_TICKS;
            phase = PHASE_FRAME;
            TIFR1 = _BV(OCF1A);
            TIMSK1 = _BV(OCIE1A);
            running = true;
            TCCR1B = SERVO_CS;
        }
    }
}

bool servo_running(void)
{
    return running;
}

void servo_odometry(int32_t *left, int32_t *right)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        *left = odo_left;
        *right = odo_right;
        odo_left = 0;
        odo_right = 0;
    }
}
