"""The floor picture's legend and marks, on a real fix of the emulated bench: every kind of mark the
picture draws has a legend entry, the error vector is drawn in its colour, and an error below a
pitch gets an inset zoom (the vector's colour also inside the inset's corner of the picture)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from ledloc.commands.floorplot import ERROR_COLOUR, draw
from ledloc.commands.localize import Report
from ledloc.host.locate import locate
from ledloc.runs.poses import default_pose

pytestmark = pytest.mark.emulator_only
INSET = (slice(0, 300), slice(0, 300))  # the inset's corner of the 800x800 picture (upper left)


def pixels_of(path: Path, hex_colour: str) -> np.ndarray:
    rgb = np.rint(mpimg.imread(path)[:, :, :3] * 255).astype(np.int64)
    return (rgb[:, :, 0] << 16 | rgb[:, :, 1] << 8 | rgb[:, :, 2]) == int(hex_colour.lstrip("#"), 16)


def test_legend_names_every_mark_and_the_error_is_drawn_with_a_zoom(rig, board, tmp_path: Path) -> None:
    bench, client = rig
    pose = default_pose(board)
    bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
    fix = locate(client, board)
    report = Report(board, fix, pose, None)
    assert report.error_pitch is not None and report.error_pitch < 1, "the zoom is for an error below a pitch"
    labels = draw(report, tmp_path / "fix.png")
    for mark in ("LED", "LEDs an LDR saw", "LDR as the estimate placed it", "LDR's true position",
                 "true robot", "estimated robot", "error"):
        assert any(label.startswith(mark) for label in labels), (mark, labels)
    error = pixels_of(tmp_path / "fix.png", ERROR_COLOUR)
    assert error.sum() > 0 and error[INSET].sum() > 20, "the vector, large in the inset"
