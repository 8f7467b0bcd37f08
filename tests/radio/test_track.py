"""TRACK: the robot's pose kept frame by frame while it drives (scanner/track.h, robot/track.h), on the
emulated bench.

Oracles: the emulator's true pose (the drive model integrating the servo pulses the robot made; the LDR
part lit by the floor at that pose), the issue's accuracy goals (position 0.25 pitch, heading 5 degrees),
the host protocol's words, and the geometry of the patterns (a jump of one period, 4 lines, is what the
code frames cannot see and the check frames must).
"""

from __future__ import annotations

import math

import pytest

from ledloc.board import firmware as facts
from ledloc.board.description import Board
from ledloc.emu.bench import Bench
from ledloc.host.client import ScannerClient
from ledloc.host.locate import locate
from ledloc.host.route import offset_us
from ledloc.host.track import LINES_MAX, TrackLine, track
from ledloc.reference.geometry import heading_error_deg

pytestmark = pytest.mark.emulator_only

POSITION_PITCH = 0.25  # issue 15: position p95 within 0.25 pitch ...
HEADING_DEG = 5.0  # ... and heading within 5 degrees of the true pose
WARM_FRAMES = 3  # robot/track.h: every TRACK needs two code frames per axis: the fourth frame fixes
CYCLE_FRAMES = facts.define("firmware/robot/track.c", "TRACK_CYCLE")  # four code frames and a check frame
PERIOD = 4  # the code frames' square waves: lines 4 apart look alike


def started(client: ScannerClient, board: Board, bench: Bench, pose: tuple[float, float, float]) -> None:
    bench.light.pose = pose
    fix = locate(client, board)
    assert fix.ok, fix.terminal


def assert_near(line: TrackLine, true: tuple[float, float, float], what: str) -> None:
    error = math.hypot(line.x - true[0], line.y - true[1])
    assert error <= POSITION_PITCH, f"{what}: {line} is {error:.3f} pitch from the true {true}"
    assert heading_error_deg(line.heading_deg, true[2]) <= HEADING_DEG, f"{what}: {line}, true {true}"


def test_without_a_fix_there_is_no_track(scanner: ScannerClient, bench: Bench, board: Board) -> None:
    """A robot that was never fixed holds no track: TRACK refuses before it shows a frame."""
    result = track(scanner, board, 3)
    assert result.terminal == "ERR TRACK no-track" and not result.lines, result


def test_a_standing_robot_is_tracked_where_it_stands(scanner: ScannerClient, bench: Bench,
                                                     board: Board) -> None:
    """From a LOC, every fix and check line is within the issue's bounds of the true pose, the first
    WARM_FRAMES lines are warm (no fix before each axis has two code frames), and a check frame in every
    cycle."""
    pose = (6.3, 7.6, 41.0)
    started(scanner, board, bench, pose)
    n = 3 * CYCLE_FRAMES
    result = track(scanner, board, n)
    assert result.terminal == f"OK TRACK n={n}", result
    lines = result.lines
    assert len(lines) == n
    assert [line.status for line in lines[:WARM_FRAMES]] == ["warm"] * WARM_FRAMES
    statuses = [line.status for line in lines[WARM_FRAMES:]]
    assert set(statuses) <= {"fix", "check"}, statuses
    assert statuses.count("check") >= (n - WARM_FRAMES) // CYCLE_FRAMES
    for line in lines[WARM_FRAMES:]:
        assert_near(line, bench.drive.pose, "standing")


@pytest.mark.parametrize("heading", [0.0, 25.0, 90.0])
def test_a_robot_driven_straight_is_followed_to_where_it_stops(scanner: ScannerClient, bench: Bench,
                                                               board: Board, heading: float) -> None:
    """DRIVE at 2.5 pitch/s (5 cm/s, the issue's speed) for 2 s, TRACK through it and after: the track
    is never lost, the fixes move along the drive, and once the robot is at rest the fixes are within
    the issue's bounds of the true pose, more than 4 pitches from the start. Along an axis (0 and 90
    degrees) the robot moves about one line between two code frames of that axis: the phases must follow
    the motion (track_pattern.h). The wheels slip by 10 % and differ by 4 % (the odometry knows neither:
    alone it would end half a pitch short and 3 degrees off), so the frames, not the dead reckoning,
    keep it right."""
    d = board.drive
    bench.drive.set_slip(0.10)
    bench.drive.set_mismatch(0.04)
    lean = 1.5 * math.sin(math.radians(heading))  # a drive up the floor starts further right and lower
    start = (4.0 + lean, 5.0 - lean, heading)
    started(scanner, board, bench, start)
    width = d.neutral_us + round(offset_us(d, 2.5 * board.matrix.pitch_mm))
    assert scanner.command(f"DRIVE {width} {width} 2000").ok
    result = track(scanner, board, 20)
    assert result.terminal == "OK TRACK n=20", result
    assert "lost" not in [line.status for line in result.lines]
    fixes = [line for line in result.lines if line.status == "fix"]
    moved = math.hypot(fixes[-1].x - start[0], fixes[-1].y - start[1])
    true = bench.drive.pose
    assert math.hypot(true[0] - start[0], true[1] - start[1]) > 4.0, f"it drove: {true}"
    assert moved > 4.0, f"the fixes followed: {fixes[-1]}"
    for line in fixes[-3:]:  # the drive ended more than 3 frames before the last line
        assert_near(line, true, "at rest after the drive")


@pytest.mark.parametrize("jump", [(PERIOD, 0.0), (0.0, PERIOD)], ids=["columns", "rows"])
def test_a_robot_moved_by_a_whole_period_is_lost_within_one_cycle(scanner: ScannerClient, bench: Bench,
                                                                  board: Board,
                                                                  jump: tuple[float, float]) -> None:
    """Put 4 lines away (unseen: no wheel turned), the robot looks to the code frames exactly as where
    it was; the check frames of period 8 must tell: ERR TRACK lost within one cycle of frames after the
    first code frames — a wrong track lives at most that long."""
    pose = (5.5, 5.5, 10.0)
    started(scanner, board, bench, pose)
    result = track(scanner, board, WARM_FRAMES + 1)
    assert result.ok, result
    bench.light.pose = (pose[0] + jump[0], pose[1] + jump[1], pose[2])
    result = track(scanner, board, WARM_FRAMES + 2 * CYCLE_FRAMES)
    assert result.terminal == "ERR TRACK lost", result
    lines = result.lines
    assert lines[-1].status == "lost"
    assert len(lines) <= WARM_FRAMES + 2 * CYCLE_FRAMES, "caught by the first check frame of its axis"


def test_a_robot_moved_by_half_a_period_is_lost_at_its_first_fix(scanner: ScannerClient, bench: Bench,
                                                                 board: Board) -> None:
    """Put 2.5 lines away: no LDR's frames fit near its prediction (or the fit lies too far from it):
    the first fix after the warm frames is lost, no wrong pose is reported."""
    pose = (6.0, 6.0, 30.0)
    started(scanner, board, bench, pose)
    assert track(scanner, board, WARM_FRAMES + 1).ok
    bench.light.pose = (pose[0] + 2.5, pose[1], pose[2])
    result = track(scanner, board, 2 * CYCLE_FRAMES)
    assert result.terminal == "ERR TRACK lost", result
    assert [line.status for line in result.lines] == ["warm"] * WARM_FRAMES + ["lost"], result


@pytest.mark.parametrize("args, reason", [
    ("", "missing-argument"),
    ("x", "bad-number"),
    ("-1", "bad-number"),
    (str(LINES_MAX + 1), "out-of-range"),
    ("3 3", "too-many-arguments"),
])
def test_bad_arguments_are_refused(scanner: ScannerClient, bench: Bench, board: Board, args: str,
                                   reason: str) -> None:
    assert scanner.command(f"TRACK {args}".strip()).terminal == f"ERR ARG {reason}"


def test_track_zero_shows_nothing(scanner: ScannerClient, bench: Bench, board: Board) -> None:
    started(scanner, board, bench, (7.0, 7.0, 0.0))
    result = track(scanner, board, 0)
    assert result.terminal == "OK TRACK n=0" and not result.lines, result
