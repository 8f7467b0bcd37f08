"""docs/tutorial.md followed as written, in an empty folder outside the repository: its test file
(taken from the page, so the page cannot go stale) run by pytest with the installed plugin and no
conftest on the emulated bench, ending with the summary the page shows. (The page's real-UNO run
needs the hardware: not checked here.)"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ledloc.paths import REPO_ROOT

pytestmark = pytest.mark.board_independent

TUTORIAL = REPO_ROOT / "docs" / "tutorial.md"
TEST_FILE = "test_first.py"
RUN_S = 600  # the first run builds the emulator and the firmware


def fenced_blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```$", text, flags=re.S | re.M)


def tutorial_test_file() -> str:
    files = [b for b in fenced_blocks(TUTORIAL.read_text(), "python") if b.startswith(f"# {TEST_FILE}")]
    assert len(files) == 1, f"docs/tutorial.md should hold one python block starting '# {TEST_FILE}'"
    return files[0]


def shown_summaries() -> list[str]:
    """The last line of each output block the page shows, in order: the emulated run's first."""
    return [b.strip().splitlines()[-1] for b in fenced_blocks(TUTORIAL.read_text(), "text")]


def user_pytest(folder: Path, *options: str) -> subprocess.CompletedProcess[str]:
    """pytest as the reader runs it there: none of this suite's settings, LEDLOC_REPO as the page says."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LEDLOC_", "PYTEST_"))}
    env["LEDLOC_REPO"] = str(REPO_ROOT)
    return subprocess.run([sys.executable, "-m", "pytest", "-q", *options], cwd=folder, env=env,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=RUN_S)


@pytest.fixture
def reader_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "first-hil"
    folder.mkdir()
    (folder / TEST_FILE).write_text(tutorial_test_file())
    return folder


def summary(done: subprocess.CompletedProcess[str]) -> str:
    return re.sub(r" in [0-9.]+s( \(.*\))?$", "", done.stdout.strip().splitlines()[-1])


def test_the_tutorial_runs_on_the_emulated_bench(reader_folder: Path) -> None:
    done = user_pytest(reader_folder)
    assert done.returncode == 0, done.stdout + done.stderr
    assert summary(done) == shown_summaries()[0], done.stdout
