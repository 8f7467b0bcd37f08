"""Reference geometry: the LED floor, the robot's sensor ring, and which LEDs each sensor sees.

Written from the paper (sections 2 and 4) and docs/architecture.md, independently of the firmware and of the
emulator's C light model, so tests can compare device output with it.

Coordinates are in LED pitches from LED (row 0, col 0): x along columns, y along rows; LED (row r,
col c) sits at (x, y) = (c, r) and has index ``r * cols + c``. Headings are in degrees counter-clockwise
from +x. Sensor k of N sits on a ring of radius R around the robot's centre, at angle
``sensor0 + k * 360 / N + heading``.

"Seeing" an LED is decided per LED: a sensor sees an LED if that LED *alone* would trip it. Two models:

- :class:`DiskSensing`: the paper's sensing range, distance <= rho (in pitches);
- :class:`IlluminanceSensing`: any callable giving the illuminance each LED alone produces at each
  sensor (``optics.py`` or a test's own model), and a threshold in lux.

A real LDR sums the light of every lit LED, so a frame that lights many LEDs can trip it where no single
one of them would; the per-LED sets computed here are the ideal (thresholded-OR) model that
:mod:`ledloc.reference.strategies` uses by default.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from ledloc.board.description import Board

__all__ = [
    "DiskSensing",
    "Grid",
    "IlluminanceSensing",
    "LuxModel",
    "Pose",
    "Robot",
    "Scene",
    "Sensing",
    "heading_error_deg",
    "random_poses",
    "rotation",
]

# Illuminance of each LED alone at each sensor: (sensor_xy (N, 2), led_xy (M, 2)) in pitches -> (N, M) lux.
LuxModel = Callable[[np.ndarray, np.ndarray], np.ndarray]


def heading_error_deg(a: float, b: float) -> float:
    """The absolute difference of two headings, wrapped to [0, 180] degrees."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


def rotation(angle_deg: float) -> np.ndarray:
    """The 2x2 matrix that rotates a column vector counter-clockwise by ``angle_deg``."""
    a = math.radians(angle_deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


@dataclass(frozen=True)
class Grid:
    """The LED floor: ``rows`` x ``cols`` LEDs, one pitch apart."""

    rows: int
    cols: int

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise ValueError(f"a grid needs at least one row and one column, got {self.rows}x{self.cols}")

    @classmethod
    def from_board(cls, board: Board) -> Grid:
        return cls(board.matrix.rows, board.matrix.cols)

    @property
    def size(self) -> int:
        return self.rows * self.cols

    def index(self, row: int, col: int) -> int:
        if not (0 <= row < self.rows and 0 <= col < self.cols):
            raise ValueError(f"LED (row {row}, col {col}) is outside the {self.rows}x{self.cols} grid")
        return row * self.cols + col

    def row_col(self, index: int) -> tuple[int, int]:
        if not 0 <= index < self.size:
            raise ValueError(f"LED index {index} is outside 0..{self.size - 1}")
        return divmod(index, self.cols)

    def led_positions(self) -> np.ndarray:
        """(x, y) of every LED, shape (rows * cols, 2), in index order."""
        rows, cols = np.divmod(np.arange(self.size), self.cols)
        return np.column_stack([cols, rows]).astype(float)

    def position(self, index: int) -> np.ndarray:
        row, col = self.row_col(index)
        return np.array([float(col), float(row)])

    def over_floor(self, xy: np.ndarray) -> np.ndarray:
        """Which points lie over the floor: within half a pitch of the outermost LEDs (each LED owns the
        pitch-sized square around it)."""
        xy = np.atleast_2d(xy)
        high = np.array([self.cols, self.rows]) - 0.5
        return np.all((xy >= -0.5) & (xy <= high), axis=1)

    def nearest_led(self, xy: np.ndarray) -> np.ndarray:
        """Index of the LED nearest each point (clamped to the grid), shape (N,)."""
        xy = np.atleast_2d(xy)
        cols = np.clip(np.rint(xy[:, 0]), 0, self.cols - 1).astype(int)
        rows = np.clip(np.rint(xy[:, 1]), 0, self.rows - 1).astype(int)
        return rows * self.cols + cols


@dataclass(frozen=True)
class Pose:
    """Robot centre (x, y) in pitches and heading in degrees counter-clockwise from +x."""

    x: float
    y: float
    heading_deg: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class Robot:
    """The sensor ring: ``sensor_count`` LDRs on a circle of ``radius`` pitches, LDR 0 at
    ``sensor0_deg`` in the robot's frame, the others counter-clockwise every 360 / N degrees."""

    sensor_count: int
    radius: float
    sensor0_deg: float = 0.0

    def __post_init__(self) -> None:
        if self.sensor_count < 1 or not self.radius > 0:
            raise ValueError(f"a robot needs >= 1 sensor and a positive radius, got {self}")

    @classmethod
    def from_board(cls, board: Board) -> Robot:
        robot = board.robot
        radius = robot.sensor_radius_mm / board.matrix.pitch_mm
        return cls(robot.sensor_count, radius, robot.sensor0_angle_deg)

    @property
    def alpha_deg(self) -> float:
        """Eq. 5: the angle between neighbouring sensors."""
        return 360.0 / self.sensor_count

    def sensor_angles_deg(self, heading_deg: float = 0.0) -> np.ndarray:
        return self.sensor0_deg + self.alpha_deg * np.arange(self.sensor_count) + heading_deg

    def ring(self) -> np.ndarray:
        """Sensor positions in the robot's own frame (centre at the origin, heading 0), shape (N, 2)."""
        return self._on_ring(np.zeros(2), 0.0)

    def sensor_positions(self, pose: Pose) -> np.ndarray:
        """Sensor positions on the floor for ``pose``, shape (N, 2)."""
        return self._on_ring(pose.xy, pose.heading_deg)

    def _on_ring(self, centre: np.ndarray, heading_deg: float) -> np.ndarray:
        angles = np.radians(self.sensor_angles_deg(heading_deg))
        return centre + self.radius * np.column_stack([np.cos(angles), np.sin(angles)])


class Sensing(Protocol):
    """Decides, per sensor and per LED, whether that LED alone makes the sensor see light."""

    def visible(self, sensor_xy: np.ndarray, led_xy: np.ndarray) -> np.ndarray:
        """Shape (N sensors, M LEDs), bool."""
        ...


def _distances(sensor_xy: np.ndarray, led_xy: np.ndarray) -> np.ndarray:
    return np.linalg.norm(sensor_xy[:, None, :] - led_xy[None, :, :], axis=-1)


@dataclass(frozen=True)
class DiskSensing:
    """The paper's sensing range: a sensor sees every LED within ``rho`` pitches."""

    rho: float

    def visible(self, sensor_xy: np.ndarray, led_xy: np.ndarray) -> np.ndarray:
        return _distances(sensor_xy, led_xy) <= self.rho


@dataclass(frozen=True)
class IlluminanceSensing:
    """A sensor sees an LED when that LED alone gives it at least ``threshold_lux``.

    ``lux`` is any :data:`LuxModel`: ``(sensor_xy (N, 2), led_xy (M, 2))`` in pitches -> (N, M) lux of
    each LED alone (no ambient light), e.g. a function from ``ledloc.reference.optics``.
    """

    lux: LuxModel
    threshold_lux: float

    def illuminance(self, sensor_xy: np.ndarray, led_xy: np.ndarray) -> np.ndarray:
        lux = np.asarray(self.lux(sensor_xy, led_xy), dtype=float)
        expected = (len(sensor_xy), len(led_xy))
        if lux.shape != expected:
            raise ValueError(f"the lux model returned shape {lux.shape}, expected {expected}")
        return lux

    def visible(self, sensor_xy: np.ndarray, led_xy: np.ndarray) -> np.ndarray:
        return self.illuminance(sensor_xy, led_xy) >= self.threshold_lux


@dataclass(frozen=True)
class Scene:
    """A grid and a robot: what each sensor sees for a pose."""

    grid: Grid
    robot: Robot

    @classmethod
    def from_board(cls, board: Board) -> Scene:
        return cls(Grid.from_board(board), Robot.from_board(board))

    def sensor_positions(self, pose: Pose) -> np.ndarray:
        return self.robot.sensor_positions(pose)

    def over_floor(self, pose: Pose) -> np.ndarray:
        """Which sensors are over the floor, shape (N,) bool."""
        return self.grid.over_floor(self.sensor_positions(pose))

    def visibility(self, pose: Pose, sensing: Sensing) -> np.ndarray:
        """Shape (N sensors, rows * cols LEDs), bool: the LEDs each sensor sees (index order)."""
        return np.asarray(sensing.visible(self.sensor_positions(pose), self.grid.led_positions()), dtype=bool)

    def ideal_detections(self, pose: Pose, sensing: Sensing) -> tuple[frozenset[int], ...]:
        """Per sensor, the indices of the LEDs it sees."""
        return tuple(frozenset(np.flatnonzero(row).tolist()) for row in self.visibility(pose, sensing))

    def nearest_leds(self, pose: Pose) -> np.ndarray:
        """The LED nearest each sensor (the best a single-LED decode can do), shape (N,)."""
        return self.grid.nearest_led(self.sensor_positions(pose))


def random_poses(
    rng: np.random.Generator, count: int, scene: Scene, margin: float | None = None
) -> list[Pose]:
    """``count`` poses with uniform heading and the centre uniform over the floor shrunk by ``margin``
    pitches on every side. The default margin is the ring radius: the centre ranges over
    [R, cols - 1 - R] x [R, rows - 1 - R], so every sensor sits within the LED span."""
    margin = scene.robot.radius if margin is None else margin
    high = np.array([scene.grid.cols - 1, scene.grid.rows - 1], dtype=float) - margin
    if np.any(high < margin):
        raise ValueError(f"a margin of {margin} pitches leaves no room on a {scene.grid} floor")
    xy = rng.uniform(margin, high, size=(count, 2))
    headings = rng.uniform(0.0, 360.0, size=count)
    return [Pose(float(x), float(y), float(h)) for (x, y), h in zip(xy, headings, strict=True)]
