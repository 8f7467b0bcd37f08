"""Hypothesis strategies for robot poses on a board's floor (LED pitches and degrees, the host
protocol's frame: x along columns from LED (0, 0), y along rows, heading counter-clockwise from +x).

- :func:`poses`: every sensor over the floor (within half a pitch of the outermost LEDs), drawn
  uniformly or from the edge cases: the ring touching the floor's edge, centres on an LED or midway
  between LEDs, headings that put sensors on the grid's axes;
- :func:`off_floor_poses`: at least one sensor beyond the floor's edge (the robot half off the floor);
- :func:`environments`: the physics around the board: ambient light, the LDRs' height above the LEDs
  (so the sensing range) and sensor noise, each at the board file's value or drawn from a range the
  firmware is designed to cope with (below).
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from ledloc.board.description import Board
from ledloc.reference.geometry import Pose, Scene
from ledloc.runs.environment import (
    AMBIENT_MAX_LUX,
    HEIGHT_RANGE,
    Environment,
    nominal_environment,
)

EDGE_HEADINGS = (0.0, 22.5, 45.0, 90.0, 180.0, 270.0, 359.9)


def _limits(scene: Scene) -> tuple[float, float, float, float]:
    """Centre limits (x_lo, x_hi, y_lo, y_hi) that keep the whole ring over the floor."""
    r = scene.robot.radius
    return -0.5 + r, scene.grid.cols - 0.5 - r, -0.5 + r, scene.grid.rows - 0.5 - r


def scene_of(board: Board) -> Scene:
    return Scene.from_board(board)


def poses(board: Board) -> st.SearchStrategy[Pose]:
    """Poses with every sensor over the floor, with the edge cases weighted in."""
    scene = scene_of(board)
    x_lo, x_hi, y_lo, y_hi = _limits(scene)
    if x_lo > x_hi or y_lo > y_hi:
        raise ValueError(f"the robot (ring radius {scene.robot.radius} pitches) does not fit on the floor")
    heading = st.floats(0.0, 360.0, exclude_max=True, allow_nan=False)
    uniform = st.builds(Pose, st.floats(x_lo, x_hi), st.floats(y_lo, y_hi), heading)
    on_grid = st.builds(Pose,
                        st.integers(int(np.ceil(x_lo)), int(np.floor(x_hi))).map(float),
                        st.integers(int(np.ceil(y_lo)), int(np.floor(y_hi))).map(float),
                        st.sampled_from(EDGE_HEADINGS))
    midway = on_grid.map(lambda p: Pose(min(p.x + 0.5, x_hi), min(p.y + 0.5, y_hi), p.heading_deg))
    at_edge = st.builds(Pose, st.sampled_from((x_lo, x_hi)), st.floats(y_lo, y_hi), heading) | \
        st.builds(Pose, st.floats(x_lo, x_hi), st.sampled_from((y_lo, y_hi)), heading)
    return st.one_of(uniform, uniform, uniform, on_grid, midway, at_edge)


def off_floor_poses(board: Board) -> st.SearchStrategy[Pose]:
    """Poses with the centre over the floor but at least one sensor beyond its edge."""
    scene = scene_of(board)
    heading = st.floats(0.0, 360.0, exclude_max=True, allow_nan=False)
    x, y = st.floats(-0.5, scene.grid.cols - 0.5), st.floats(-0.5, scene.grid.rows - 0.5)
    pose = st.builds(Pose, x, y, heading)
    return pose.filter(lambda p: not bool(scene.over_floor(p).all()))


def environments(board: Board) -> st.SearchStrategy[Environment]:
    nominal = nominal_environment(board)
    h = nominal.height_mm
    ambient = st.just(nominal.ambient_lux) | st.floats(0.0, AMBIENT_MAX_LUX)
    height = st.just(h) | st.floats(HEIGHT_RANGE[0] * h, HEIGHT_RANGE[1] * h)
    noise = st.just(0.0) | st.floats(0.0, board.ldr.noise_max_mv)
    return st.builds(Environment, ambient, height, noise)
