"""The drive part (emulator/parts/drive.c) against closed forms and a fine-step reference.

Oracles: unicycle kinematics of a differential drive on the board file's wheels (diameter, base), with
each wheel's speed the servo's first-order response to its pulses (the FS90R curve of the board file,
tests/parts/test_servo.py): for a straight line and a spin in place the pose has a closed form, the lag
included; for an arc, after the lag, the robot runs on a circle of radius (b / 2) (v_r + v_l) / (v_r - v_l).
Through the transients the pose is compared with a fine-step integration done here (numpy, 2 us steps,
trapezoidal: error < 1e-10 m) within the drive's stated bound (drive.c: < 1 um per full-speed change).

Bench: the idle host board with the two servos and the drive (no LDR), pulses by tests.parts.conftest.Wheels.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest

from ledloc.board.description import Board
from ledloc.emu.bench import Bench, BenchError
from ledloc.emu.drive import DRIVE_PART, Drive

from .conftest import HOST, Wheels

pytestmark = pytest.mark.emulator_only

RPM_TO_RAD_S = 2 * math.pi / 60
DRIVE_BOUND_M = 1e-6          # drive.c: the sub-stepped lag's position error, per full-speed change
EXACT_M = 1e-9                # closed forms the drive computes exactly: rounding (and 62.5 ns edges)
EXACT_RAD = 1e-9
REFERENCE_STEP_S = 2e-6
FRAMES = 25                   # 0.5 s of pulses: the lag (tau 30-40 ms) is long over


@pytest.fixture
def wheels(new_bench: Callable[..., Bench], board: Board) -> Iterator[Wheels]:
    with new_bench() as bench:
        Drive.attach(bench, board, robot=HOST, pins=False, ldr=None)
        yield Wheels(bench)


def curve(board: Board, width_us: float) -> float:
    """Shaft speed (rad/s, CCW from the shaft end) the board file's FS90R curve gives a pulse."""
    d = board.drive
    off = width_us - d.neutral_us
    beyond = abs(off) - d.dead_band_us
    if beyond <= 0:
        return 0.0
    return math.copysign(min(1.0, beyond / (d.full_speed_offset_us - d.dead_band_us)), off) * d.no_load_rpm \
        * RPM_TO_RAD_S


def ground_speed(board: Board, wheels: Wheels, wheel: int, t: np.ndarray,
                 radius_scale: float = 1.0) -> np.ndarray:
    """Wheel `wheel`'s ground speed (m/s, forward positive) at times t: the lag through every pulse's fall
    (both shafts point outwards: the right one turns CW to roll forward)."""
    tau = board.drive.tau_ms / 1000
    r = board.drive.wheel_diameter_mm / 2000 * radius_scale
    w = np.zeros_like(t)
    w_at, t_at, target = 0.0, 0.0, 0.0
    changes = [(tf, curve(board, width)) for tf, wh, width in wheels.falls if wh == wheel]
    for i, (tf, new_target) in enumerate(changes):
        w_at = target + (w_at - target) * math.exp(-(tf - t_at) / tau)
        t_at, target = tf, new_target
        end = changes[i + 1][0] if i + 1 < len(changes) else math.inf
        span = (t >= tf) & (t < end)
        w[span] = target + (w_at - target) * np.exp(-(t[span] - tf) / tau)
    return (r if wheel == 0 else -r) * w


def reference_pose(board: Board, wheels: Wheels, t_end: float, scales: tuple[float, float] = (1.0, 1.0),
                   start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[float, float, float]:
    """(x m, y m, heading rad) at t_end by trapezoidal integration on a 2 us grid."""
    t = np.arange(0.0, t_end + REFERENCE_STEP_S / 2, REFERENCE_STEP_S)
    t[-1] = t_end
    vl = ground_speed(board, wheels, 0, t, scales[0])
    vr = ground_speed(board, wheels, 1, t, scales[1])
    v, omega = (vl + vr) / 2, (vr - vl) / (board.drive.wheel_base_mm / 1000)
    dt = np.diff(t)
    th = start[2] + np.concatenate(([0.0], np.cumsum((omega[1:] + omega[:-1]) / 2 * dt)))
    vx, vy = v * np.cos(th), v * np.sin(th)
    x = start[0] + np.sum((vx[1:] + vx[:-1]) / 2 * dt)
    y = start[1] + np.sum((vy[1:] + vy[:-1]) / 2 * dt)
    return float(x), float(y), float(th[-1])


def pose_m(wheels: Wheels) -> tuple[float, float, float]:
    x, y, heading = wheels.bench.drive.pose_mm()
    return x / 1000, y / 1000, math.radians(heading)


def lagged_distance(speed: float, t: float, tau: float) -> float:
    """Distance covered t after a step from rest to `speed` through a first-order lag of tau."""
    return speed * (t - tau * (1 - math.exp(-t / tau)))


SATURATION_MARGIN_US = 50     # past full speed: a pulse a cycle short still runs at full speed


def full(board: Board, forward: int, wheel: int) -> float:
    """A pulse width that drives wheel `wheel` at full speed forward (forward=1) or backward (-1)."""
    d = board.drive
    ccw = forward if wheel == 0 else -forward
    return d.neutral_us + ccw * (d.full_speed_offset_us + SATURATION_MARGIN_US)


def v_max(board: Board) -> float:
    return board.drive.no_load_rpm * RPM_TO_RAD_S * board.drive.wheel_diameter_mm / 2000


def test_straight_line_is_the_lagged_closed_form(wheels: Wheels, board: Board) -> None:
    wheels.frames(full(board, 1, 0), full(board, 1, 1), FRAMES)
    t0 = wheels.falls[0][0]
    x, y, th = pose_m(wheels)
    expected = lagged_distance(v_max(board), wheels.now() - t0, board.drive.tau_ms / 1000)
    assert x == pytest.approx(expected, abs=EXACT_M)
    assert abs(y) < EXACT_M and abs(th) < EXACT_RAD


def test_spin_in_place_turns_by_the_lagged_closed_form(wheels: Wheels, board: Board) -> None:
    """Left wheel backward, right forward: the centre stays, the heading turns CCW at 2 v / b."""
    wheels.frames(full(board, -1, 0), full(board, 1, 1), FRAMES)
    t0 = wheels.falls[0][0]
    x, y, th = pose_m(wheels)
    rate = 2 * v_max(board) / (board.drive.wheel_base_mm / 1000)
    expected = lagged_distance(rate, wheels.now() - t0, board.drive.tau_ms / 1000)
    assert math.hypot(x, y) < EXACT_M
    assert th == pytest.approx(expected, abs=EXACT_RAD)


def test_arc_runs_on_the_closed_form_circle(wheels: Wheels, board: Board) -> None:
    """Once the lag is over, constant wheel speeds: every pose lies on one circle of radius
    (b / 2) (v_r + v_l) / (v_r - v_l) around a fixed centre, turning at (v_r - v_l) / b."""
    d = board.drive
    left = d.neutral_us + 250  # forward, part speed
    wheels.frames(left, full(board, 1, 1), FRAMES)
    # The width as it landed on the host's cycles (a cycle long, see tests/parts/test_servo.py).
    vl = curve(board, wheels.bench.drive.last_pulse_us(0)) * d.wheel_diameter_mm / 2000
    vr = v_max(board)
    b = d.wheel_base_mm / 1000
    radius = b / 2 * (vr + vl) / (vr - vl)
    centres, headings, times = [], [], []
    for _ in range(4):
        wheels.frames(left, full(board, 1, 1), 5)
        x, y, th = pose_m(wheels)
        centres.append((x - radius * math.sin(th), y + radius * math.cos(th)))
        headings.append(th)
        times.append(wheels.now())
    for cx, cy in centres[1:]:
        assert math.hypot(cx - centres[0][0], cy - centres[0][1]) < EXACT_M
    rate = (headings[-1] - headings[0]) / (times[-1] - times[0])
    assert rate == pytest.approx((vr - vl) / b, rel=1e-9)


@pytest.mark.parametrize("left_forward, right_forward", [(1, 1), (1, -1), (-1, 1)],
                         ids=["straight", "cw", "ccw"])
def test_transients_match_the_fine_step_reference_within_the_bound(
        wheels: Wheels, board: Board, left_forward: int, right_forward: int) -> None:
    """Start, change to a part speed and reverse, each through the lag: the pose within drive.c's bound
    of the reference after every change (three full-speed-sized changes: three times the bound)."""
    d = board.drive
    segments = [(full(board, left_forward, 0), full(board, right_forward, 1), 4),
                (d.neutral_us + 150, full(board, 1, 1), 3),
                (full(board, -left_forward, 0), full(board, -right_forward, 1), 6)]
    for changes, (left, right, frames) in enumerate(segments, start=1):
        wheels.frames(left, right, frames)
        x, y, th = pose_m(wheels)
        rx, ry, rth = reference_pose(board, wheels, wheels.now())
        assert math.hypot(x - rx, y - ry) < changes * DRIVE_BOUND_M
        assert th == pytest.approx(rth, abs=1e-8)


def test_mismatch_curves_a_straight_command(wheels: Wheels, board: Board) -> None:
    """A right wheel 2 % larger than the left turns the robot left: reference with the radii scaled."""
    m = 0.02
    wheels.bench.drive.set_mismatch(m)
    wheels.frames(full(board, 1, 0), full(board, 1, 1), FRAMES)
    x, y, th = pose_m(wheels)
    rx, ry, rth = reference_pose(board, wheels, wheels.now(), scales=(1 - m / 2, 1 + m / 2))
    assert th > 0 and y > 0
    assert math.hypot(x - rx, y - ry) < DRIVE_BOUND_M
    assert th == pytest.approx(rth, abs=1e-8)


def test_slip_shortens_the_path_by_its_fraction(wheels: Wheels, board: Board) -> None:
    wheels.bench.drive.set_slip(0.1)
    wheels.frames(full(board, 1, 0), full(board, 1, 1), FRAMES)
    x, _, _ = pose_m(wheels)
    t = wheels.now() - wheels.falls[0][0]
    expected = 0.9 * lagged_distance(v_max(board), t, board.drive.tau_ms / 1000)
    assert x == pytest.approx(expected, abs=EXACT_M)


def run_with_seeded_slip(new_bench: Callable[..., Bench], board: Board,
                         seed: int) -> tuple[float, float, float]:
    with new_bench(seed) as bench:
        Drive.attach(bench, board, robot=HOST, pins=False, ldr=None)
        bench.drive.set_slip(0.05, sigma=0.03, period_ms=50)
        w = Wheels(bench)
        w.frames(full(board, 1, 0), full(board, 1, 1), FRAMES)
        return bench.drive.pose_mm()


def test_seeded_slip_replays_with_the_seed_and_differs_without(new_bench: Callable[..., Bench],
                                                                board: Board) -> None:
    a, again, other = (run_with_seeded_slip(new_bench, board, seed) for seed in (7, 7, 8))
    assert a == again
    assert a != other
    assert abs(a[2]) > 1e-6, "each wheel slips on its own: a straight command turns"


@pytest.mark.parametrize("word", ["mismatch=0.5", "slip=-0.1", "slip_period_ms=0", "grip=1"])
def test_bad_property_is_refused_naming_the_key(wheels: Wheels, word: str) -> None:
    key = word.split("=")[0]
    with pytest.raises(BenchError, match=key):
        wheels.bench.set_part(DRIVE_PART, **{key: word.split("=")[1]})


def test_pose_set_from_outside_is_where_the_robot_goes_on_from(wheels: Wheels, board: Board) -> None:
    wheels.bench.drive.set_pose(3.0, 4.0, 90.0)
    wheels.frames(full(board, 1, 0), full(board, 1, 1), FRAMES)
    x, y, th = pose_m(wheels)
    pitch = board.matrix.pitch_mm / 1000
    expected = lagged_distance(v_max(board), wheels.now() - wheels.falls[0][0], board.drive.tau_ms / 1000)
    assert x == pytest.approx(3.0 * pitch, abs=EXACT_M)
    assert y == pytest.approx(4.0 * pitch + expected, abs=EXACT_M)
    assert th == pytest.approx(math.pi / 2, abs=EXACT_RAD)
