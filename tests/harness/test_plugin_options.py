"""The plugin's bench options as a user's suite meets them (an inner pytest session): a serial bench
without a port is one usage error at start-up (pytest's exit status 4), not an error per test; on a
serial bench an emulator-only test is skipped saying what it needs that a real scanner cannot give."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from ledloc.paths import REPO_ROOT

TIMEOUT_S = 120
PYTEST_USAGE_ERROR = 4  # pytest.ExitCode.USAGE_ERROR

TESTS = '''
import pytest

@pytest.mark.emulator_only
def test_on_the_bench(bench):
    pass

@pytest.mark.emulator_only("the robot's LDR voltages")
def test_marked_with_a_need():
    pass

@pytest.mark.emulator_only
def test_a_second(bench):
    pass
'''


def inner_pytest(tmp_path: Path, *options: str) -> subprocess.CompletedProcess[str]:
    (tmp_path / "test_inner.py").write_text(TESTS)
    command = [sys.executable, "-m", "pytest", "-q", "-rs", "-o", "addopts=", "-p", "no:cacheprovider",
               "--rootdir", str(tmp_path), *options, str(tmp_path / "test_inner.py")]
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT), "LEDLOC_PORT": ""}
    return subprocess.run(command, cwd=tmp_path, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=TIMEOUT_S, env=env)


def test_a_serial_bench_without_a_port_is_one_usage_error(tmp_path: Path) -> None:
    done = inner_pytest(tmp_path, "--bench=serial")
    assert done.returncode == PYTEST_USAGE_ERROR
    errors = [line for line in (done.stdout + done.stderr).splitlines() if "--port" in line]
    assert len(errors) == 1 and "--bench=serial needs --port" in errors[0], done.stdout + done.stderr
    assert "Traceback" not in done.stdout + done.stderr


def test_serial_bench_skips_say_what_a_real_scanner_cannot_give(tmp_path: Path) -> None:
    done = inner_pytest(tmp_path, "--bench=serial", "--port=/dev/null")
    assert "3 skipped" in done.stdout, done.stdout
    assert "simulated time, pins and parts" in done.stdout
    assert "the robot's LDR voltages" in done.stdout
