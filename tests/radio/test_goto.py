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

from ledloc.board.description import Board
from ledloc.emu.bench import Bench
from ledloc.faults.plan import FaultPlan, RobotAbsent
from ledloc.host.client import ScannerClient
from ledloc.host.goto import TOLERANCE_MAX_MILLI, Goto, goto
from ledloc.host.locate import locate
from ledloc.runs.bringup import emulated_scanner
from tests.radio.test_drive import EDGE_US, Pins

pytestmark = pytest.mark.emulator_only

# A single fix's error: the default pipeline's p95 is 0.20 pitch on rev-a (ledloc.runs.accuracy's guard)
# and 0.25 on rev-b (README, the false-diagnosis survey). The device stops when its fix is within the
# tolerance, so the true pose is within the tolerance plus that fix's error.
FIX_ERROR_PITCH = 0.25
SQUARE_CLOSURE_PITCH = 0.5  # issue 15: GOTO around a square of 6 pitches ends within 0.5 pitch of the start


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
