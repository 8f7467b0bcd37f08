"""``ledloc compare-boards``: the same revision against itself has no regression (the runs are
deterministic); rev-b against rev-a regresses on fix time, as its slower LDR's frame hold says it
must (board models: 304 ms vs 195 ms a frame, over the 25 % tolerance); boards with different floors
are refused."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from ledloc.board.description import load_board
from ledloc.commands.compare_boards import TOLERANCES
from ledloc.paths import REPO_ROOT
from ledloc.reference.optics import Model

pytestmark = [pytest.mark.emulator_only, pytest.mark.board_independent, pytest.mark.heavy]
BOARDS = REPO_ROOT / "fixtures" / "boards"
POSES = "4"


def compare(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", "compare-boards", *args, "--poses", POSES,
                           "--jobs", "2"], cwd=REPO_ROOT, capture_output=True, text=True, timeout=300)


def rows(stdout: str) -> dict[str, tuple[float, float, str]]:
    found = {}
    for line in stdout.splitlines()[1:]:
        figure, a, b, _allowed, verdict = line.split()
        found[figure] = (float(a), float(b), verdict)
    return found


def test_a_revision_against_itself_has_no_regression() -> None:
    done = compare("rev-a", str(BOARDS / "rev-a.toml"))
    assert done.returncode == 0, done.stderr
    table = rows(done.stdout)
    assert set(table) == {t.figure for t in TOLERANCES}
    assert all(a == b and verdict == "ok" for a, b, verdict in table.values())


def test_rev_b_regresses_on_fix_time_as_its_ldr_predicts() -> None:
    """rev-b's LDR is slower: its fix takes longer by at least its slower time constant's ratio (every
    decision the robot takes early waits on the lag) and at most by its frame hold's (the worst case,
    which the check frames keep)."""
    boards = [load_board(r) for r in ("rev-a", "rev-b")]
    hold_a, hold_b = (Model.from_board(b).frame_hold_s() for b in boards)
    tau_a, tau_b = (max(b.ldr.tau_rise_ms, b.ldr.tau_decay_ms) for b in boards)
    assert hold_b / hold_a > 1.25 and tau_b / tau_a > 1.25, "the oracle: rev-b's LDR must be over 25 % slower"
    done = compare("rev-a", "rev-b")
    assert done.returncode == 1
    a, b, verdict = rows(done.stdout)["fix_sim_median_s"]
    assert verdict == "REGRESSION" and tau_b / tau_a <= b / a <= hold_b / hold_a * 1.05, (a, b)
    assert re.search(r"rev-b regresses against rev-a on .*fix_sim_median_s", done.stderr)


def test_boards_with_different_floors_are_refused(tmp_path: Path) -> None:
    other = tmp_path / "rev-z.toml"
    other.write_text((BOARDS / "rev-a.toml").read_text().replace("pitch_mm = 20.0", "pitch_mm = 25.0"))
    done = compare("rev-a", str(other))
    assert done.returncode == 2 and "differ in floor" in done.stderr  # an input error
