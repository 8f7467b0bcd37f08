"""The LDR part's light along the robot's motion (emulator/parts/ldr.c "Motion") against a fine-step
reference, within the bound ldr.c states.

The robot drives (servo and drive parts, ledloc.emu.drive, fed pulses by tests.parts.conftest.Wheels) over
one lit LED: straight across it, and spinning in place with the LED on the LDRs' ring. The reference is
independent of the part: the pose is the drive's closed form (tests/parts/test_drive.py checks the drive
against it), the light at each LDR the reference optics (ledloc.reference.optics.Optics.lux_at, one LED),
the conductance ledloc.reference.optics.Ldr.response on a 20 us grid with the light at each cell's
midpoint — 8x finer in time than the part's finest sub-step, so its own error is ~1/64 of the bound.

Bound (ldr.c): B = gamma p / 3072 + (2 gamma p + (gamma p)^2) / 24576 relative, p = (m + 3) / 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from ledloc.board.description import Board
from ledloc.build import test_image as built_test_image
from ledloc.emu.bench import Bench
from ledloc.emu.drive import Drive
from ledloc.reference.optics import Ldr, Optics, sensor_positions_mm

from .conftest import Wheels
from .test_ldr import LED, ROBOT, Floor, two_board_bench

pytestmark = pytest.mark.emulator_only

REFERENCE_STEP_S = 20e-6
SETTLE_S = 1.0           # > 25 tau of the slowest LDR: settled at the start pose
FRAMES = 30              # 0.6 s of driving
SATURATED_US = 550       # past full speed (tests/parts/test_drive.py)


@pytest.fixture
def moving(board: Board, firmware: dict[str, Path]) -> Iterator[tuple[Bench, Wheels]]:
    with two_board_bench(board, built_test_image(board, "idle")) as bench:
        Drive.attach(bench, board, robot=ROBOT, pins=False, ldr="ldr")
        yield bench, Wheels(bench, ROBOT)


def bound(board: Board) -> float:
    gp = board.ldr.gamma * (Optics.from_board(board).m + 3) / 2
    return gp / 3072 + (2 * gp + gp * gp) / 24576


def lagged(speed: float, t: np.ndarray, tau: float) -> np.ndarray:
    """Distance (or angle) t after a step from rest to `speed` through a first-order lag (0 before)."""
    t = np.maximum(t, 0.0)
    return speed * (t - tau * (1 - np.exp(-t / tau)))


def run(bench: Bench, wheels: Wheels, board: Board, start: tuple[float, float, float], left: int,
        right: int) -> tuple[float, np.ndarray, np.ndarray]:
    """Light LED, put the robot at start (pitches, deg), settle, drive; (t_start, probe times, G at them)."""
    Floor(bench, board).show(LED)
    bench.light.pose = start
    bench.run_for(SETTLE_S)
    t_start = wheels.now()
    n = board.robot.sensor_count
    times, g = [], []
    for _ in range(FRAMES):
        wheels.frames(board.drive.neutral_us + left, board.drive.neutral_us + right, 1)
        times.append(wheels.now())
        g.append([1 / bench.light.resistance(k) for k in range(n)])
    return t_start, np.array(times), np.array(g)


def reference(board: Board, t_start: float, times: np.ndarray,
              pose: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
    """G at `times` for the robot at pose(t) (x mm, y mm, heading deg) from rest at t_start."""
    optics, ldr = Optics.from_board(board), Ldr.from_board(board)
    r = board.robot
    grid = np.arange(t_start, times[-1], REFERENCE_STEP_S)
    mid = grid + REFERENCE_STEP_S / 2
    x, y, heading = pose(mid)
    led = np.array([LED[1], LED[0]], dtype=float) * board.matrix.pitch_mm
    lux = np.empty((len(grid), r.sensor_count))
    for k in range(r.sensor_count):
        angle = np.radians(heading + r.sensor0_angle_deg + k * 360.0 / r.sensor_count)
        sx, sy = x + r.sensor_radius_mm * np.cos(angle), y + r.sensor_radius_mm * np.sin(angle)
        lux[:, k] = optics.lux_at(np.hypot(sx - led[0], sy - led[1]))
    sensors0 = sensor_positions_mm(*(float(v[0]) for v in pose(np.array([t_start]))), r.sensor_radius_mm,
                                   r.sensor_count, r.sensor0_angle_deg)
    g0 = ldr.conductance(optics.lux_at(np.hypot(*(sensors0 - led).T)))
    return ldr.response(grid, lux, g0, times)


def v_max(board: Board) -> float:
    return board.drive.no_load_rpm * 2 * math.pi / 60 * board.drive.wheel_diameter_mm / 2000


def test_light_along_a_straight_run_is_within_the_bound(moving: tuple[Bench, Wheels],
                                                        board: Board) -> None:
    bench, wheels = moving
    pitch = board.matrix.pitch_mm
    start = (LED[1] - 5.0, float(LED[0]) + 0.2, 0.0)  # LDR 0 (+x) crosses just beside the LED
    t_start, times, g = run(bench, wheels, board, start, SATURATED_US, -SATURATED_US)
    t0 = wheels.falls[0][0]
    tau = board.drive.tau_ms / 1000

    def pose(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = start[0] * pitch + lagged(v_max(board) * 1000, t - t0, tau)
        return x, np.full_like(t, start[1] * pitch), np.zeros_like(t)

    expected = reference(board, t_start, times, pose)
    error = np.max(np.abs(g / expected - 1))
    assert np.max(g[:, 0]) > 20 * np.min(g[:, 0]), "LDR 0 saw the LED come and go"
    assert error < bound(board)


def test_light_while_spinning_in_place_is_within_the_bound(moving: tuple[Bench, Wheels],
                                                           board: Board) -> None:
    bench, wheels = moving
    pitch = board.matrix.pitch_mm
    ring = board.robot.sensor_radius_mm / pitch
    start = (float(LED[1]), LED[0] - ring, 80.0)  # the LED on the ring, between LDRs 2 and 3 (heading 80)
    t_start, times, g = run(bench, wheels, board, start, -SATURATED_US, -SATURATED_US)
    t0 = wheels.falls[0][0]
    tau = board.drive.tau_ms / 1000
    rate = math.degrees(2 * v_max(board) / (board.drive.wheel_base_mm / 1000))

    def pose(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        heading = start[2] + lagged(rate, t - t0, tau)
        return np.full_like(t, start[0] * pitch), np.full_like(t, start[1] * pitch), heading

    expected = reference(board, t_start, times, pose)
    error = np.max(np.abs(g / expected - 1))
    assert np.ptp(g, axis=0).min() > 0, "every LDR's light changed"
    assert error < bound(board)
