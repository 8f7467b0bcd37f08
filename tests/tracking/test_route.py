"""Routes planned as DRIVE steps (ledloc.host.route), without an emulator: the planned pulses and
frames, integrated by this test's own unicycle (small steps, not the module's closed form), end where the
path's geometry says — the square and the circle back at their start.

Oracles: the board file's [robot.drive] through the servo's linear speed rule as docs/radio-protocol.md
and firmware/robot/goto.c state it (restated here), the servo holding its last pulse until frame_max
after it began, and plane geometry.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ledloc.board.description import Board
from ledloc.host.route import SPEED_SLACK, Route, RouteError, Step, parse_route, route

SPEEDS = (0.5, 1.0, 2.5, 5.0)  # pitches per second: the benchmark's
CLOSURE_PITCH = 0.03  # whole microseconds and whole frames: each segment a few hundredths off at most
CLOSURE_DEG = 0.3
EULER_STEPS = 4000


def ground_mm_s(board: Board, offset: int) -> float:
    """goto.c's rule: linear beyond the dead band up to the no-load speed at the full-speed offset."""
    d = board.drive
    top = d.no_load_rpm / 60 * math.pi * d.wheel_diameter_mm
    return math.copysign(max(abs(offset) - d.dead_band_us, 0) / (d.full_speed_offset_us - d.dead_band_us)
                         * top, offset)


def drive_s(board: Board, step: Step) -> float:
    """From the first pulse's end (the servo takes its width) to frame_max after the last one began."""
    d = board.drive
    return ((step.frames - 1) * d.frame_us + d.frame_max_us - d.neutral_us) / 1e6 if step.frames else 0.0


def integrate(board: Board, r: Route) -> tuple[float, float, float]:
    """The route's end by midpoint-heading Euler steps; (x, y) pitches, heading radians unwrapped."""
    x, y, th = r.start.x, r.start.y, math.radians(r.start.heading_deg)
    pitch, base = board.matrix.pitch_mm, board.drive.wheel_base_mm
    for step in r.steps:
        vl, vr = ground_mm_s(board, step.left_us), ground_mm_s(board, step.right_us)
        dt = drive_s(board, step) / EULER_STEPS
        for _ in range(EULER_STEPS if step.frames else 0):
            dth = (vr - vl) / base * dt
            x += (vl + vr) / 2 / pitch * dt * math.cos(th + dth / 2)
            y += (vl + vr) / 2 / pitch * dt * math.sin(th + dth / 2)
            th += dth
    return x, y, th


def heading_off_deg(a_rad: float, b_deg: float) -> float:
    return abs((math.degrees(a_rad) - b_deg + 180) % 360 - 180)


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("name", ["square", "circle"])
def test_square_and_circle_return_to_their_start(board: Board, name: str, speed: float) -> None:
    r = route(board, name, speed)
    x, y, th = integrate(board, r)
    assert math.hypot(x - r.start.x, y - r.start.y) <= CLOSURE_PITCH
    assert heading_off_deg(th, r.start.heading_deg) <= CLOSURE_DEG
    turned = math.degrees(th - math.radians(r.start.heading_deg))
    assert turned == pytest.approx(360.0, abs=CLOSURE_DEG), "one turn counter-clockwise in all"


@pytest.mark.parametrize("speed", SPEEDS)
def test_each_segment_runs_near_the_asked_speed(board: Board, speed: float) -> None:
    pitch = board.matrix.pitch_mm
    side, turn = route(board, "square", speed).steps[:2]
    (arc,) = route(board, "circle", speed).steps
    centre = [(ground_mm_s(board, s.left_us) + ground_mm_s(board, s.right_us)) / 2 / pitch
              for s in (side, arc)]
    wheel = ground_mm_s(board, turn.right_us) / pitch
    for v in (*centre, wheel):
        assert abs(v - speed) <= SPEED_SLACK * speed * (1 + 1e-9)
    assert turn.left_us == -turn.right_us and side.left_us == side.right_us


def test_a_side_of_the_square_is_six_pitches(board: Board) -> None:
    r = route(board, "square", 1.0)
    x, y, th = integrate(board, Route("side", r.start, r.steps[:1], 1.0))
    assert (x - r.start.x, y - r.start.y) == pytest.approx((6.0, 0.0), abs=0.01)


def test_the_drive_command_is_neutral_plus_the_offset_for_whole_frames(board: Board) -> None:
    d = board.drive
    step = route(board, "square", 1.0).steps[1]  # the spin: left backwards
    left, right, ms = (int(w) for w in step.command(d).split()[1:])  # type: ignore[union-attr]
    assert (left - d.neutral_us, right - d.neutral_us) == (step.left_us, step.right_us) and step.left_us < 0
    assert ms * 1000 == step.frames * d.frame_us


def test_a_path_file_ends_where_its_geometry_says(board: Board) -> None:
    text = """# a corner and a quarter circle
start 4 4 0
line 3        # to (7, 4)
spin 90       # facing +y
arc 2 90      # about (5, 4): to (5, 6), facing -x
stop 1.5
line -1       # backwards: to (6, 6)
"""
    r = parse_route(board, text, 1.0, "corner.path")
    assert [s.kind for s in r.steps] == ["line", "spin", "arc", "stop", "line"]
    assert r.steps[3].rest_s == 1.5 and r.steps[3].command(board.drive) is None
    x, y, th = integrate(board, r)
    assert (x, y) == pytest.approx((6.0, 6.0), abs=CLOSURE_PITCH)
    assert heading_off_deg(th, 180.0) <= CLOSURE_DEG


@pytest.mark.parametrize("text, named", [
    ("line 3\nfly 2\n", "p:2: unknown segment 'fly'"),
    ("line\n", "p:1: line takes 1 number"),
    ("arc 2\n", "p:1: arc takes 2 number"),
    ("spin ninety\n", "p:1: not a number"),
    ("line inf\n", "p:1: numbers must be finite"),
    ("line 1\nstart 4 4 0\n", "p:2: start comes before"),
    ("# nothing\n\n", "p: no segment"),
    ("stop 0\n", "p:1: stop wants a time > 0"),
    ("arc 0 90\n", "p:1: an arc's radius must be > 0"),
    ("start 7.5 7.5 0\nline 7\n", "p:2: the robot's LDRs leave the floor"),
])
def test_a_bad_path_file_is_refused_naming_its_line(board: Board, text: str, named: str) -> None:
    with pytest.raises(RouteError, match=named):
        parse_route(board, text, 1.0, "p")


def test_a_speed_beyond_the_servos_is_refused(board: Board) -> None:
    d = board.drive
    top = d.no_load_rpm / 60 * math.pi * d.wheel_diameter_mm / board.matrix.pitch_mm
    with pytest.raises(RouteError, match="above the servos' full speed"):
        route(board, "square", top * 1.01)
    route(board, "square", top * 0.99)
    with pytest.raises(RouteError, match="above the servos' full speed"):  # the outer wheel of the circle
        route(board, "circle", top * 0.95)
    with pytest.raises(RouteError, match="below the slowest"):
        route(board, "square", 0.01)
    with pytest.raises(RouteError, match="> 0 pitches per second"):
        route(board, "square", 0.0)


def test_a_missing_path_file_is_refused(tmp_path: Path, board: Board) -> None:
    with pytest.raises(RouteError, match="not square, circle or a readable path file"):
        route(board, str(tmp_path / "nope.path"), 1.0)
