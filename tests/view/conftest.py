"""Fixtures of the live view's tests: `ledloc view` as a process, `ledloc localize --json` as the
oracle of a fix (the same pose, seed and plan give the same fix), a headless Chromium."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from ledloc.board.description import Board
from ledloc.paths import BUILD_DIR, REPO_ROOT

LEDLOC = [sys.executable, "-m", "ledloc"]
SEED = 0
START_S = 60.0  # `ledloc view` builds stale firmware before it listens
STOP_S = 1.0  # Ctrl-C / SIGTERM stop it within this (the figure)
URL = re.compile(r"(http://\S+/) ")
SCREENSHOTS = BUILD_DIR / "view"
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")


def board_arg(board: Board) -> list[str]:
    return ["--board", str(board.path)]


def localize_json(board: Board, *args: str) -> dict:
    """What `ledloc localize --json` reports on a fresh emulated bench with the view's seed."""
    run = subprocess.run([*LEDLOC, "localize", "--json", "--seed", str(SEED), *board_arg(board), *args],
                         capture_output=True, text=True, timeout=120, cwd=REPO_ROOT)
    assert run.returncode in (0, 2), f"ledloc localize failed: {run.stderr}"
    return json.loads(run.stdout)


class ViewProcess:
    """A running `ledloc view`: its process and the URL it printed."""

    def __init__(self, *args: str):
        self.stderr = tempfile.TemporaryFile("w+")
        self.proc = subprocess.Popen([*LEDLOC, "view", *args], stdout=subprocess.PIPE, stderr=self.stderr,
                                     text=True, cwd=REPO_ROOT, start_new_session=True)
        line = self._first_line()
        match = URL.search(line)
        if match is None:
            self.proc.kill()
            self.stderr.seek(0)
            raise AssertionError(f"ledloc view printed no URL: {line!r} {self.stderr.read()}")
        self.url = match.group(1)
        self.ws_url = self.url.replace("http://", "ws://") + "ws"

    def _first_line(self) -> str:
        line: list[str] = []
        reader = threading.Thread(target=lambda: line.append(self.proc.stdout.readline()), daemon=True)
        reader.start()
        reader.join(START_S)
        return line[0] if line else ""

    def stop(self, signum: int = signal.SIGTERM) -> float:
        """Send the signal; the seconds it took to exit (AssertionError past STOP_S, then killed)."""
        start = time.monotonic()
        self.proc.send_signal(signum)
        try:
            self.proc.wait(STOP_S)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            name = signal.Signals(signum).name
            raise AssertionError(f"ledloc view did not stop within {STOP_S} s of {name}") from None
        return time.monotonic() - start


@pytest.fixture(scope="module")
def view(board: Board, firmware: dict[str, Path]) -> Iterator[ViewProcess]:
    process = ViewProcess(*board_arg(board), "--seed", str(SEED))
    try:
        yield process
    finally:
        if process.proc.poll() is None:
            process.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    """Headless Chromium (Debian's chromium and chromium-driver, installed by ci/setup)."""
    if CHROMIUM is None or CHROMEDRIVER is None:
        pytest.skip("the browser tests need Debian's chromium and chromium-driver (ci/setup installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    profile = SCREENSHOTS / f"chromium-profile-{os.getpid()}"
    shutil.rmtree(profile, ignore_errors=True)
    # as root Chromium needs --no-sandbox; the rest keep it from reaching out (the machine may be offline)
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--window-size=1500,1000"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service(executable_path=CHROMEDRIVER))
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
