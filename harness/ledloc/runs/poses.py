"""The poses runs are made at: the default pose, seeded random poses (every LDR over the floor) and a
pose given as text (``x,y,heading``: pitches, pitches, degrees — the host protocol's frame).
"""

from __future__ import annotations

import math

import numpy as np

from ledloc.board.description import Board
from ledloc.reference.geometry import Pose, Scene, random_poses

# The default pose: near the floor's centre, off the LED lattice and its diagonals, heading 30 degrees.
DEFAULT_OFFSET = (-0.2, 1.1)
DEFAULT_HEADING_DEG = 30.0


def default_pose(board: Board) -> Pose:
    m = board.matrix
    dx, dy = DEFAULT_OFFSET
    return Pose((m.cols - 1) / 2 + dx, (m.rows - 1) / 2 + dy, DEFAULT_HEADING_DEG)


def parse_pose(text: str) -> Pose:
    """``x,y,heading`` (pitches, pitches, degrees)."""
    parts = text.split(",")
    try:
        x, y, heading = (float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--pose wants x,y,heading (pitches, pitches, degrees), got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, heading)):
        raise ValueError(f"--pose values must be finite, got {text!r}")
    return Pose(x, y, heading)


def seeded_poses(board: Board, count: int, seed: int) -> list[Pose]:
    """``count`` poses with every LDR over the floor (centre within [R - 1/2, n - 1/2 - R])."""
    scene = Scene.from_board(board)
    return random_poses(np.random.default_rng(seed), count, scene, margin=scene.robot.radius - 0.5)
