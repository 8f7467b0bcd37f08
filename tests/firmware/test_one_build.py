"""One build per board and flag set: the firmware built by the harness (build_firmware: an absolute
board path and BUILD_DIR) is up to date for `make -C firmware BOARD=<rev>` as ci/setup runs it, and
the other way round, so switching between ci/setup and the `ledloc` commands rebuilds nothing."""

from __future__ import annotations

import subprocess

import pytest

from ledloc.board.description import Board
from ledloc.build import build_firmware, build_lock
from ledloc.paths import BOARDS_DIR, REPO_ROOT

pytestmark = pytest.mark.emulator_only("the firmware build the harness makes")
MAKE_S = 600


def ci_setup_make(revision: str) -> str:
    """ci/setup's make line (its BOARD is a revision name; BUILD_DIR its default)."""
    with build_lock():  # not beside another test's build
        done = subprocess.run(["make", "--no-print-directory", "-C", "firmware", f"BOARD={revision}",
                               f"PYTHON={REPO_ROOT / '.venv' / 'bin' / 'python'}", "V=1"], cwd=REPO_ROOT,
                              capture_output=True, text=True, timeout=MAKE_S)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_switching_between_ci_setup_and_the_harness_rebuilds_nothing(board: Board) -> None:
    if board.path.resolve() != (BOARDS_DIR / f"{board.revision}.toml").resolve():
        pytest.skip("ci/setup builds the project's own board files only")
    ci_setup_make(board.revision)
    images = build_firmware(board)
    built = {role: elf.stat().st_mtime_ns for role, elf in images.items()}
    out = ci_setup_make(board.revision)
    assert "avr-gcc" not in out, "ci/setup's make recompiled what the harness had built"
    assert {role: elf.stat().st_mtime_ns for role, elf in build_firmware(board).items()} == built
