"""GOTO: the robot driven to a point of the floor in closed loop on the fixes (scanner/goto.h, the leg
planned on the robot by robot/goto.h), on the emulated bench.

Oracles: the emulator's true pose (the drive model integrating the servo pulses the robot made, not the
device's fix), the target the test asked for, the issue's closed-loop figure (a square of 6 pitches ends
within 0.5 pitch of its start), the host protocol's words and the board file's floor and silence
timeout.
"""

from __future__ import annotations

import math

import pytest

from ledloc.board import firmware as facts
from ledloc.board.description import Board
from ledloc.emu import radio_auth as auth
from ledloc.emu.bench import Bench
from ledloc.emu.pairing import bench_key
from ledloc.faults.plan import FaultPlan, RobotAbsent
from ledloc.host.client import ScannerClient
from ledloc.host.goto import TOLERANCE_MAX_MILLI, Goto, goto
from ledloc.host.locate import locate
from ledloc.runs.bringup import emulated_scanner
from tests.conftest import radio_timeout_s
from tests.radio.test_authentication import HEADER_LEN, Forger, genuine_requests, hostile_rig, robot_sent
from tests.radio.test_drive import EDGE_US, Pins

pytestmark = pytest.mark.emulator_only

# A single fix's error: the default pipeline's p95 is 0.20 pitch on rev-a (ledloc.runs.accuracy's guard)
# and 0.25 on rev-b (README, the false-diagnosis survey). The device stops when its fix is within the
# tolerance, so the true pose is within the tolerance plus that fix's error.
FIX_ERROR_PITCH = 0.25
SQUARE_CLOSURE_PITCH = 0.5  # issue 15: GOTO around a square of 6 pitches ends within 0.5 pitch of the start
# GOTO_REPLY: the status is the first byte after the reply header (docs/radio-protocol.md "GOTO_STEP")
REPLY_HEADER_LEN = facts.define(auth.PROTO_H, "RADIO_REPLY_HEADER_LEN")
DRIVING, NO_POSE = (facts.define(auth.PROTO_H, f"RADIO_GOTO_{n}") for n in ("DRIVING", "NO_POSE"))


def distance(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def at_rest(bench: Bench) -> bool:
    return abs(bench.drive.wheel_speed(0)) < 1e-9 and abs(bench.drive.wheel_speed(1)) < 1e-9


def reach(client: ScannerClient, board: Board, bench: Bench, target: tuple[float, float],
          tolerance: float) -> Goto:
    result = goto(client, board, *target, tolerance=tolerance)
    assert result.ok, f"GOTO {target}: {result.terminal} after {len(result.fixes)} fixes"
    assert result.position is not None and distance(result.position, target) <= tolerance + 1e-3, (
        f"the last fix {result.position} is not within {tolerance} of {target}")
    assert result.legs == len(result.fixes) - 1, "one fix before every leg, and the last"
    return result


def test_goto_ends_within_its_tolerance_of_the_target(scanner: ScannerClient, bench: Bench,
                                                      board: Board) -> None:
    """From a known pose to a point 4 pitches off at 20 degrees off the heading: it turns and drives,
    in legs of at most 2 pitches, and the TRUE pose ends within the tolerance (plus one fix's error)."""
    start, target, tolerance = (6.0, 6.0, 30.0), (10.0, 7.5), 0.2
    bench.light.pose = start
    result = reach(scanner, board, bench, target, tolerance)
    true = bench.drive.pose
    assert result.legs is not None and result.legs >= 2, "4.3 pitches take at least three legs of 2"
    assert distance(true, target) <= tolerance + FIX_ERROR_PITCH, f"true pose {true}, target {target}"
    assert distance(true, start) > 3.5, "it went there"
    assert at_rest(bench)


def test_goto_around_a_square_of_six_pitches_closes_within_half_a_pitch(scanner: ScannerClient,
                                                                         bench: Bench, board: Board) -> None:
    start = (5.0, 5.0, 0.0)
    bench.light.pose = start
    corners = [(11.0, 5.0), (11.0, 11.0), (5.0, 11.0), (5.0, 5.0)]
    for corner in corners:
        reach(scanner, board, bench, corner, 0.2)
        true = bench.drive.pose
        assert distance(true, corner) <= 0.2 + FIX_ERROR_PITCH, f"at {true}, not {corner}"
    assert distance(bench.drive.pose, start) <= SQUARE_CLOSURE_PITCH


def test_the_robot_lost_mid_leg_ends_in_err_and_the_robot_stops(board: Board, firmware) -> None:
    """The robot goes out of range during the first leg: the keepalive SAMPLE gets no reply, GOTO ends
    ERR RADIO no-reply, and the robot, hearing nothing, stops within its silence timeout of the last
    request it heard (robot/servo.h) — it does not drive on to the end of its leg."""
    d = board.drive
    plan_seed = 5
    with emulated_scanner(board, firmware, seed=plan_seed) as (bench, client):
        bench.light.pose = (8.0, 8.0, 0.0)
        first = locate(client, board)  # the robot new to the scanner is calibrated here, not in the GOTO
        assert first.ok and first.scan_us is not None, first.terminal
        # GOTO's first fix takes as long (the same pose and pipeline); its leg turns ~180 degrees (~2 s)
        lost_ms = first.scan_us / 1000 + 1000.0
        plan = FaultPlan(plan_seed, (RobotAbsent(at_ms=lost_ms),))
        pins = Pins(bench, board)
        started_ns = bench.now_ns
        plan.install(bench, board)
        result = goto(client, board, 4.0, 8.0)
        assert result.terminal == "ERR RADIO no-reply", result.terminal
        assert len(result.fixes) == 1, "lost during the first leg"
        # the silence stop, the servo's hold of its last pulse, and the lag's decay (drive.c: 22 tau)
        bench.run_for(d.silence_timeout_ms / 1000 + d.frame_max_us * 1e-6 + 40 * d.tau_ms / 1000)
        pulses = pins.pulses(0)
        assert pulses and pulses[0][0] < started_ns * 1e-9 + lost_ms / 1000, "the leg had begun"
        last_rise = pulses[-1][0] - started_ns * 1e-9
        assert last_rise <= lost_ms / 1000 + d.silence_timeout_ms / 1000 + EDGE_US * 1e-6, (
            f"a pulse {last_rise - lost_ms / 1000:.3f} s after the robot was lost")
        assert at_rest(bench)


@pytest.mark.parametrize("args, reason", [
    ("", "missing-argument"),
    ("5000", "missing-argument"),
    ("-1 5000", "bad-number"),
    ("5.5 3", "bad-number"),
    ("{x_off} 5000", "out-of-range"),
    ("5000 {y_off}", "out-of-range"),
    ("5000 5000 {tol_off}", "out-of-range"),
    ("5000 5000 250 1", "too-many-arguments"),
])
def test_bad_arguments_are_refused(scanner: ScannerClient, bench: Bench, board: Board, args: str,
                                   reason: str) -> None:
    """A target off the floor (past its last LED) or a tolerance past the largest is out of range; nothing
    is sent to the robot."""
    words = args.format(x_off=(board.matrix.cols - 1) * 1000 + 1, y_off=(board.matrix.rows - 1) * 1000 + 1,
                        tol_off=TOLERANCE_MAX_MILLI + 1)
    pose = bench.drive.pose
    assert scanner.command(f"GOTO {words}".strip()).terminal == f"ERR ARG {reason}"
    assert bench.drive.pose == pose


def goto_step(bench: Bench, board: Board, client: ScannerClient, forger: Forger,
              target: tuple[float, float]) -> bytes:
    """An authentic GOTO_STEP (the pair's key, numbers just after the scanner's last request) put on
    the air, as the scanner's GOTO would send it, and a SAMPLE after it (the scanner's next sequence
    number is then stale: its second attempt is taken); the body of the robot's GOTO_REPLY (status, ms)."""
    latest = genuine_requests(bench)[-1].packet
    session, seq, _ = auth.request_numbers(latest.payload)
    header = bytearray(latest.payload[:HEADER_LEN])
    header[auth.OFF_TYPE] = auth.GOTO_STEP
    header[auth.OFF_SEQ:auth.OFF_SEQ + 2] = ((seq + 1) & 0xFFFF).to_bytes(2, "little")
    body = bytes(header) + b"".join(round(v * 1000).to_bytes(2, "little") for v in (*target, 0.1))
    before = len(bench.air.records())
    forger.send(latest, auth.seal(bench_key(bench.seed), body), forger.robot_address)
    bench.run_for(radio_timeout_s(board))
    replies = [r for r in robot_sent(bench, before) if r.packet.payload[auth.OFF_TYPE] == auth.GOTO_REPLY]
    # one reply, sent again by the chip up to its retransmit count: no scanner is listening to ACK it
    assert replies and {r.packet.payload for r in replies} == {replies[0].packet.payload}, "one GOTO_REPLY"
    client.require("SAMPLE", timeout=radio_timeout_s(board))
    return replies[0].packet.payload[REPLY_HEADER_LEN:-auth.TAG_LEN]


def test_the_robot_drives_no_leg_without_a_fresh_estimate(board: Board, firmware) -> None:
    """GOTO_STEP on the robot alone (robot/goto.h): without an estimate it answers no-pose and nothing
    moves; after a LOC it drives a leg; the same request again while that leg runs (its reply lost, the
    scanner asking again) gets the same answer, another target no-pose; and once the leg is over, its
    estimate is gone: no second leg from where it was."""
    with hostile_rig(board, firmware) as (bench, client):
        bench.drive.set_pose(8.0, 8.0, 0.0)
        pins = Pins(bench, board)
        forger = Forger(bench, board, seed=3)
        client.require("SAMPLE", timeout=radio_timeout_s(board))  # a genuine request to number ours after

        def step(target: tuple[float, float]) -> bytes:
            return goto_step(bench, board, client, forger, target)

        assert step((11.0, 8.0))[0] == NO_POSE
        bench.run_for(0.2)
        assert not pins.pulses(0) and not pins.pulses(1), "a robot without a pose drove"
        fix = locate(client, board)
        assert fix.ok, fix.terminal
        leg = step((11.0, 8.0))
        assert leg[0] == DRIVING
        assert step((11.0, 8.0)) == leg, "the same request again: the same leg"
        assert step((11.0, 9.0))[0] == NO_POSE, "a leg from the old fix"
        assert pins.pulses(0), "the leg did not start"
        bench.run_for(int.from_bytes(leg[1:3], "little") / 1000)
        assert step((11.0, 8.0))[0] == NO_POSE, "a second leg from the old fix"
