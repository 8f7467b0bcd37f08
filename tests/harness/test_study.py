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

from ledloc.commands.study import ERROR, FULL, NEIGHBOURS, read_csv
from ledloc.paths import REPO_ROOT

TIMEOUT_S = 300
SIGMAS = 4  # deterministic seeds, but the figures are sampled: allow 4 standard errors


def study(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", "study", "--quiet", *args], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=TIMEOUT_S)


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("study")
    done = study("--grids", "16,32", "--rhos", "0.35,0.5,1.0", "--poses", "300", "--jobs", "2",
                 "--out", str(out))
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
    assert {r.grid for r in rows} == {16, 32} and {r.sensors for r in rows} == set(range(1, 17))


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
    assert (tmp_path / "device_vs_reference.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(("args", "named"), [(["--grids", "16,x"], "--grids"), (["--rhos", "0,1"], "--rhos"),
                                             (["--poses", "1"], "--poses")])
def test_bad_options_exit_2_naming_them(args: list[str], named: str) -> None:
    done = study(*args)
    assert done.returncode == 2 and named in done.stderr and "Traceback" not in done.stderr
