"""`ledloc run IMAGE`: the project's own images judged by their UART, in simulated time, with the
documented exit statuses (0 the expected text, 1 the fail text / a timeout / a crash, 2 bad input).
The scanner answers `ID` with `OK ID fw=... board=<revision>` (README, host protocol)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from ledloc.board.description import Board
from ledloc.build import build_firmware
from ledloc.build import test_image as built_test_image
from ledloc.paths import REPO_ROOT

pytestmark = pytest.mark.emulator_only("the emulator, to run an image on")
TIMEOUT_S = 120


def ledloc_run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", "run", *args], cwd=REPO_ROOT, capture_output=True,
                          text=True, timeout=TIMEOUT_S)


@pytest.fixture(scope="module")
def images(board: Board) -> dict[str, Path]:
    return build_firmware(board)


def verdict(done: subprocess.CompletedProcess[str]) -> tuple[str, float]:
    line = done.stderr.strip().splitlines()[-1]
    return line, float(re.search(r"t=([\d.]+) s simulated", line).group(1))


def test_the_expected_text_exits_0_as_soon_as_it_appears(board: Board, images) -> None:
    done = ledloc_run(str(images["scanner"]), "--board", str(board.path), "--input", r"ID\n",
                      "--expect-text", f"board={board.revision}", "--timeout", "2s")
    assert done.returncode == 0, done.stderr
    assert "OK ID" in done.stdout  # the UART echoed
    line, t = verdict(done)
    assert "expected text" in line and t < 0.1, line  # long before the timeout


def test_a_missing_text_exits_1_at_the_timeout_in_simulated_time(board: Board, images) -> None:
    done = ledloc_run(str(images["scanner"]), "--board", str(board.path), "--input", r"ID\n",
                      "--expect-text", "no such reply", "--timeout", "300ms")
    assert done.returncode == 1
    line, t = verdict(done)
    assert "timeout" in line and 0.3 <= t < 0.31, line


def test_the_fail_text_exits_1(board: Board, images) -> None:
    done = ledloc_run(str(images["scanner"]), "--board", str(board.path), "--input", r"BOGUS\n",
                      "--fail-text", "ERR", "--expect-text", "OK", "--timeout", "1s")
    assert done.returncode == 1
    assert "fail text 'ERR'" in verdict(done)[0]


def test_no_expected_text_runs_the_whole_timeout_and_exits_0(board: Board, images) -> None:
    done = ledloc_run(str(images["robot"]), "--board", str(board.path), "--role", "robot", "--timeout", "50")
    assert done.returncode == 0, done.stderr
    assert 0.05 <= verdict(done)[1] < 0.06  # a bare number is milliseconds


def test_a_crashing_image_exits_1(board: Board) -> None:
    crashing = built_test_image(board, "crash_badop")
    done = ledloc_run(str(crashing), "--board", str(board.path), "--timeout", "1s")
    assert done.returncode == 1 and "crashed" in done.stderr, done.stderr


@pytest.mark.parametrize("args, named", [
    (["--timeout", "2x"], "--timeout"),
    (["--timeout", "0s"], "--timeout"),
    (["--role", "robot"], "role"),  # the scanner's image as the robot
])
def test_bad_input_exits_2(board: Board, images, args, named) -> None:
    done = ledloc_run(str(images["scanner"]), "--board", str(board.path), *args)
    assert done.returncode == 2 and named in done.stderr and not done.stdout, done.stderr


def test_a_missing_image_exits_2() -> None:
    done = ledloc_run("no-such.elf")
    assert done.returncode == 2 and "no-such.elf" in done.stderr
