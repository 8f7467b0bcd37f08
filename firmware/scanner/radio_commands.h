/*
 * Host commands for the radio (bring-up), rows of the scanner's command table (commands.c):
 *
 *   RADIO
 *     -> OK RADIO status=ok channel=<RF_CH> rate=<kbps> aw=<bytes> arc=<n> ard_us=<us> session=<n>
 *              exchanges=<n> failures=<n> retries=<n> rejected=<n>
 *     -> OK RADIO status=dead reason=<no-response|verify|tx-timeout|...> channel=<RF_CH> rate=<kbps> ...
 *        Checks the chip by read-back (and brings it up if it was down) before answering.
 *   SAMPLE [frame]
 *     -> OK SAMPLE frame=<n> bits=<HH> raw=<r0>,<r1>,...,<r(n-1)> retries=<n> t_us=<n> cal=<n> reset=<HH>
 *        One sample of what is on display now. frame: the number sent (and echoed), by default the
 *        count of SHOW/CAL frames shown since reset (mod 2^16). bits: bit k = LDR k lit, two hex
 *        digits. raw: one level per LDR (0..1023). cal: the robot's calibration state (bit 0
 *        calibrated, bit 1 lit step set by CAL). reset: the robot's last reset cause, its MCUSR at
 *        start-up (bit 0 power-on, 1 external, 2 brown-out, 3 watchdog; 00 from a version 1 robot).
 *        retries, t_us: scanner/radio.h.
 *   CAL [settle_ms [step]]
 *     -> OK CAL dark=<d0>,...,<d(n-1)> step=<q12> cal=<n> retries=<n> t_us=<n> reset=<HH>
 *        Blanks the floor (it stays dark afterwards: SHOW the next pattern), waits settle_ms
 *        (default RADIO_CAL_SETTLE_MS) for the LDRs to settle, then has the robot take its dark
 *        reference. step: the lit threshold's conductance step over dark, Q12 of 1 / R_fixed
 *        (1..65535), 0 or absent = the robot's board default (docs/radio-protocol.md). Once a CAL
 *        has succeeded, LOC re-calibrates a robot that has reset since, with this step
 *        (scanner/recalibrate.h).
 *   PAIR [<32 hex digits>]
 *     -> OK PAIR paired=<0|1> resyncs=<n>
 *        With a key: stores the pair's 128-bit key (common/pairing.h; the robot's `PAIR` gets the
 *        same one) and starts a new session. The key is never echoed nor readable by any command.
 *        resyncs: EPOCH_REPLYs taken since reset (the robot had reset; docs/radio-protocol.md).
 *   DRIVE left right ms
 *     -> OK DRIVE retries=<n> t_us=<n>
 *        The robot drives its wheels for ms (0..65535; rounded up to whole servo frames), each at the
 *        speed of a pulse of left / right us on a servo mounted to roll forward for wider pulses:
 *        BOARD_DRIVE_NEUTRAL_US stops, neutral +- BOARD_DRIVE_FULL_SPEED_OFFSET_US is full speed forward /
 *        backward (the robot mirrors its right servo itself). Widths 0 .. 2 x neutral are taken; the
 *        robot clamps them to the full-speed range. It stops earlier when it has accepted no request
 *        (authentic and fresh: any type counts) for BOARD_DRIVE_SILENCE_TIMEOUT_MS: to drive longer,
 *        keep talking to it (robot/servo.h).
 *   STOP
 *     -> OK STOP retries=<n> t_us=<n>
 *        DRIVE neutral neutral 0: the robot stops at its next servo frame.
 *   Errors: ERR RADIO dead (the chip does not answer), ERR RADIO no-reply (no valid reply after
 *   BOARD_RADIO_REQUEST_ATTEMPTS attempts of BOARD_RADIO_REPLY_TIMEOUT_MS), ERR RADIO unpaired
 *   (SAMPLE, CAL, LOC, DRIVE and STOP without a key: nothing is sent), ERR ARG ... (arguments).
 *
 * Like LOC, SAMPLE and CAL are bounded by the radio budget (attempts x reply timeout, plus CAL's
 * settle time), not by the host reply budget; RADIO takes a few SPI bytes (~2 ms if it has to bring
 * the chip up).
 */
#ifndef LEDLOC_SCANNER_RADIO_COMMANDS_H
#define LEDLOC_SCANNER_RADIO_COMMANDS_H

#include "hostproto.h"
#include "radio.h"

#include <stdbool.h>
#include <stdint.h>

/* Ten time constants of the LDR's darkening (GL5528 class: tau ~30 ms, docs/parts.md). The
 * conductance decays exponentially toward dark from up to ~1000 times its dark value (an LED right
 * underneath), so 5 tau still leaves it several times too bright (~50 counts low on rev-a); after
 * 10 tau the excess is ~5e-5 of where it started: below one count. */
#define RADIO_CAL_SETTLE_MS 300u
#define RADIO_CAL_SETTLE_MAX_MS 5000u
#define RADIO_CAL_STEP_MAX 65535u

void radio_cmd_radio(hostproto_args_t *args);
void radio_cmd_sample(hostproto_args_t *args);
void radio_cmd_cal(hostproto_args_t *args);
void radio_cmd_pair(hostproto_args_t *args);
/* LOC (scanner/locate.h), refused with ERR RADIO unpaired without a key. */
void radio_cmd_loc(hostproto_args_t *args);
void radio_cmd_drive(hostproto_args_t *args);
void radio_cmd_stop(hostproto_args_t *args);

/* The terminal ERR RADIO line of an exchange that failed (dead, unpaired, no-reply). */
void radio_cmd_error(radio_outcome_t outcome);
/* True when a radio key is stored; else false after ERR RADIO unpaired (nothing may be sent). */
bool radio_cmd_paired(void);

/* Wait ms while the robot drives (GOTO's legs, TRACK's frames): a SAMPLE every half silence timeout, so
 * that it keeps hearing the scanner (robot/servo.h); the exchanges' own time adds to the wait. False
 * after ERR RADIO. Not inlined: the sample's reply is in a frame of its own, off the caller's. */
bool radio_cmd_keep_alive(uint16_t ms) __attribute__((noinline));

/* SHOW calls this for every frame it puts on display: the next SAMPLE's default frame number. */
uint16_t radio_cmd_frame_shown(void);

#endif
