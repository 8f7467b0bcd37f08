"""``ledloc track`` run as a user runs it (a subprocess): its JSON beside the route's geometry, its
table and picture, and its input errors. Oracles: the documented keys (README, docs/tracking.md), the
path's own geometry (where a straight line ends), the exit-status scheme, and the colours the picture
documents."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ledloc.board import Board
from ledloc.commands.track import STATUS_COLOURS, TRUE_COLOUR
from tests.harness.test_cli import PNG_SIGNATURE, colour_pixels, ledloc, png_colours

FIX_KEYS = {"t_s", "true", "estimate", "error_pitch", "heading_error_deg", "status"}
SUMMARY_KEYS = {"fixes_per_s", "error_p95_pitch", "heading_p95_deg", "lost"}
LINE = "start 4 7 0   # facing +x\nline 3\nstop 0.5\n"


@pytest.mark.emulator_only
def test_track_json_follows_the_line_and_the_png_draws_it(board: Board, tmp_path: Path) -> None:
    """A 3-pitch line: every line's true pose is on it (y 7, heading 0), the last ones at its end,
    each error the distance between the two poses reported; the picture has the true path and the fixes."""
    path, png = tmp_path / "line.path", tmp_path / "track.png"
    path.write_text(LINE)
    done = ledloc("track", "--board", str(board.path), "--path", str(path), "--speed", "2.5", "--json",
                  "--png", str(png))
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert SUMMARY_KEYS <= set(out["summary"]) and out["status"] == "ok"
    fixes = out["fixes"]
    assert fixes and all(FIX_KEYS <= set(f) for f in fixes)
    for f in fixes:
        true, est = f["true"], f["estimate"]
        assert true["y"] == pytest.approx(7.0, abs=0.02) and min(true["heading"], 360 - true["heading"]) < 0.5
        assert 4.0 - 0.02 <= true["x"] <= 7.0 + 0.02
        assert f["error_pitch"] == pytest.approx(math.hypot(est["x"] - true["x"], est["y"] - true["y"]),
                                                 abs=1e-9)
    assert fixes[-1]["true"]["x"] == pytest.approx(7.0, abs=0.03), "it stood at the end of the line"
    times = [f["t_s"] for f in fixes]
    assert times == sorted(times)
    assert out["summary"]["lost"] == sum(f["status"] == "lost" for f in fixes)
    measured = [f for f in fixes if f["status"] in ("fix", "check")]  # docs/tracking.md: the measurements
    assert len(measured) < len(fixes), "every TRACK begins warm"
    assert out["summary"]["error_p95_pitch"] == pytest.approx(
        np.percentile([f["error_pitch"] for f in measured], 95))
    assert out["summary"]["heading_p95_deg"] == pytest.approx(
        np.percentile([f["heading_error_deg"] for f in measured], 95))
    assert png.read_bytes().startswith(PNG_SIGNATURE)
    colours = png_colours(png)
    assert colour_pixels(colours, TRUE_COLOUR) > 0, "the true path"
    assert colour_pixels(colours, STATUS_COLOURS["fix"]) > 0, "the fixes"


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
@pytest.mark.parametrize("args, named", [
    (["--path", "{bad}", "--speed", "1"], "bad.path:2: unknown segment 'fly'"),
    (["--path", "square", "--speed", "50"], "above the servos' full speed"),
], ids=["bad-path-file", "too-fast"])
def test_a_bad_route_exits_2_naming_it(tmp_path: Path, args: list[str], named: str) -> None:
    bad = tmp_path / "bad.path"
    bad.write_text("line 2\nfly 3\n")
    done = ledloc("track", *(a.format(bad=bad) for a in args))
    assert done.returncode == 2, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and named in lines[0] and not done.stdout
