"""``ledloc study`` as a user runs it, its CSV against closed-form geometry and its plots for content.

Oracles (ideal disk model, LDRs within the LED span): a point sees the lattice points within rho, so
for rho <= 1/2 (no edge effects: nothing outside the span is that close) one LDR sees on average
pi rho^2 LEDs and sees at least one with probability pi rho^2 (the disks around LEDs do not overlap);
every point is within sqrt(2)/2 of an LED, so for rho >= 0.71 every LDR always sees one.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
from PIL import Image

from ledloc.board.description import load_board
from ledloc.commands.study import ERROR, FULL, NEIGHBOURS, PIPELINES, figures, read_csv
from ledloc.paths import REPO_ROOT

pytestmark = pytest.mark.heavy

TIMEOUT_S = 300
SIGMAS = 4  # deterministic seeds, but the figures are sampled: allow 4 standard errors
GRIDS = (16, 32)
# The paper's section 4 figures: file, figure number (Fig. 20 is on the largest floor run)
PAPER_FIGURES = (("fig19_full_detection.png", 19), (f"fig20_neighbours_{max(GRIDS)}.png", 20),
                 ("fig21_neighbours.png", 21), ("fig22_error.png", 22))


def study(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", "study", "--quiet", *args], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=TIMEOUT_S)


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("study")
    done = study("--grids", ",".join(map(str, GRIDS)), "--rhos", "0.35,0.5,1.0", "--poses", "300",
                 "--jobs", "2", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out


def test_sensing_figures_match_the_disk_geometry(reference_run: Path) -> None:
    rows = read_csv(reference_run / "study.csv")
    for r in rows:
        if r.quantity == FULL and r.rho >= 1 / math.sqrt(2):
            assert r.value == 1.0, r
        if r.rho <= 0.5 and r.quantity == NEIGHBOURS:
            se = (r.ci_high - r.ci_low) / (2 * 1.96)
            assert abs(r.value - math.pi * r.rho**2) <= SIGMAS * se, r
        if r.rho <= 0.5 and r.quantity == FULL and r.sensors == 1:
            p = math.pi * r.rho**2
            assert abs(r.value - p) <= SIGMAS * math.sqrt(p * (1 - p) / r.n), r
    assert {r.grid for r in rows} == set(GRIDS) and {r.sensors for r in rows} == set(range(1, 17))


def test_better_beats_paper_and_the_largest_triangle_beats_the_first_three(reference_run: Path) -> None:
    errors = {(r.grid, r.rho, r.pipeline): r.value for r in read_csv(reference_run / "study.csv")
              if r.quantity == ERROR}
    for (grid, rho, pipeline), value in errors.items():
        if pipeline == "better":
            assert value < errors[(grid, rho, "paper")] < errors[(grid, rho, "paper-literal")], (grid, rho)


# matplotlib's first line colours (tab10 C0, C1): one per curve, in the order drawn
LINE_COLOURS = ((0x1F, 0x77, 0xB4), (0xFF, 0x7F, 0x0E))


@pytest.mark.parametrize(("name", "curves"), [("fig19_full_detection.png", 2), ("fig21_neighbours.png", 1),
                                              ("fig22_error.png", 2)])
def test_plots_have_their_curves(reference_run: Path, name: str, curves: int) -> None:
    """Each curve's colour is on the picture (fig21's grids coincide: the count per LDR does not depend
    on the grid, so the last curve hides the first)."""
    pixels = np.rint(mpimg.imread(reference_run / name)[:, :, :3] * 255).astype(int)
    drawn = [(np.abs(pixels - colour).sum(axis=2) == 0).sum() for colour in LINE_COLOURS]
    assert sum(count > 20 for count in drawn) >= curves, drawn


@pytest.mark.parametrize(("name", "number"), PAPER_FIGURES)
def test_each_figure_says_which_of_the_papers_it_is(reference_run: Path, name: str, number: int) -> None:
    """Title and caption are in the PNG's text chunks: the figure number, pitches related to mm and the
    paper's "pixels", and on Fig. 22 every pipeline named and defined."""
    text = Image.open(reference_run / name).text
    assert text["Title"].startswith(f"Fig. {number}: "), text
    caption = text["Description"]
    assert "1 pitch = 20 mm" in caption and '"pixels"' in caption, caption  # rev-a's pitch (board file)
    if number == 22:
        assert all(f"{p}: " in caption for p in PIPELINES), caption


def _overlaps(a, b) -> bool:  # noqa: ANN001 - two matplotlib Bbox
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_figures_have_units_distinct_series_and_legends_outside_the_data(reference_run: Path) -> None:
    board = load_board("rev-a")
    pictures = figures(read_csv(reference_run / "study.csv"), board)
    assert [p.name for p in pictures] == [name for name, _ in PAPER_FIGURES]
    for picture in pictures:
        fig = picture.figure
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        assert fig.get_suptitle() == picture.title
        for ax in fig.axes:
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert label.endswith(")") and "(" in label, (picture.name, label)  # "quantity (unit)"
            styles = [(line.get_color(), line.get_marker(), line.get_linestyle()) for line in ax.get_lines()]
            assert styles and len(set(styles)) == len(styles), (picture.name, styles)
        legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
        assert len(legends) == 1, picture.name
        box = legends[0].get_window_extent(renderer)
        assert not any(_overlaps(box, ax.get_window_extent(renderer)) for ax in fig.axes), picture.name
        labels = [t.get_text() for t in legends[0].get_texts()]
        drawn = {line.get_label() for ax in fig.axes for line in ax.get_lines()}
        assert set(labels) == drawn and len(labels) == len(drawn), picture.name  # every series, once


@pytest.mark.emulator_only
def test_device_engine_reports_beside_the_reference(tmp_path: Path) -> None:
    done = study("--engine", "device", "--device-rhos", "0.75", "--device-poses", "3", "--poses", "100",
                 "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    rows = read_csv(tmp_path / "study.csv")
    device = [r for r in rows if r.engine == "device"]
    assert device and all(r.rho == 0.75 and r.grid == 16 for r in device)
    assert {r.n for r in device if r.quantity == FULL} == {3}
    assert "device vs reference" in done.stdout
    title = Image.open(tmp_path / "device_vs_reference.png").text["Title"]
    assert title.startswith("Device against reference"), title


@pytest.mark.parametrize(("args", "named"), [(["--grids", "16,x"], "--grids"), (["--rhos", "0,1"], "--rhos"),
                                             (["--poses", "1"], "--poses")])
def test_bad_options_exit_2_naming_them(args: list[str], named: str) -> None:
    done = study(*args)
    assert done.returncode == 2 and named in done.stderr and "Traceback" not in done.stderr
