"""The scanner's search strategies and estimators (firmware/scanner/search.c, estimate.c), compiled
with the host gcc and run as C test programs (tests/device/*.c), plus the same sources compiled for the
scanner's MCU with the firmware's flags.

The C programs check the device code against the ideal sensing model and exact geometry (see their
headers); this module builds them (tests/device/Makefile), runs each one and requires its summary line
"<name>: N checks passed, 0 failed". They run for the board's generated header (rev-a) and for a
made-up 12 x 10 floor (odd/), which exercises the odd-size split rule.

Oracles for the AVR build: it compiles warning-free, and the code and state sizes stay within the
budget this module states (the scanner has 32 KB of flash and 2 KB of RAM for everything).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

# names its revision, or needs none: once per CI run
pytestmark = [pytest.mark.board_independent, pytest.mark.heavy]

HERE = Path(__file__).resolve().parent
BOARD = "rev-a"
PROGRAMS = ("test_search_host", "test_estimate_host", "test_check_host")
VARIANTS = ("", "odd")  # "" = the board's generated header, "odd" = shim_odd/ (12 x 10)
SUMMARY = re.compile(r"^(?P<name>\w+): (?P<passed>\d+) checks passed, (?P<failed>\d+) failed$", re.MULTILINE)
# avr-size (Berkeley format): text data bss dec hex filename
AVR_SIZE_ROW = re.compile(r"^\s*(?P<text>\d+)\s+\d+\s+\d+\s+\d+\s+[0-9a-f]+\s+(?P<path>\S+\.o)$",
                          re.MULTILINE)
SEED = os.environ.get("LEDLOC_DEVICE_SEED", "")
MAKE_TIMEOUT_S = 300
RUN_TIMEOUT_S = 300

# Device budgets (bytes). Flash: .text of each object, excluding the float runtime and libm that the
# link adds (about 2 KB). RAM: the state types a LOC command holds at once.
FLASH_BUDGET = {"search.o": 4096, "estimators.o": 10240, "frame.o": 512}
SEARCH_STATE_BUDGET = 256
ESTIMATE_STATE_BUDGET = 128


def _need(tool: str) -> None:
    if shutil.which(tool) is None:
        pytest.skip(f"{tool} is not installed: cannot build the device unit tests")


def _make(build_dir: Path, *targets: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["make", "-C", str(HERE), f"BOARD={BOARD}", f"BUILD_DIR={build_dir}", f"PYTHON={sys.executable}",
         *targets],
        capture_output=True, text=True, timeout=MAKE_TIMEOUT_S)


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    _need("gcc")
    _need("make")
    out = tmp_path_factory.mktemp("device-units")
    proc = _make(out)
    assert proc.returncode == 0, f"make -C tests/device failed:\n{proc.stdout}\n{proc.stderr}"
    return out


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: v or BOARD)
@pytest.mark.parametrize("program", PROGRAMS)
def test_host_program(build_dir: Path, program: str, variant: str) -> None:
    exe = build_dir / variant / program if variant else build_dir / program
    env = dict(os.environ)
    if SEED:
        env["SEED"] = SEED
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=RUN_TIMEOUT_S, env=env)
    print(proc.stdout)
    summary = SUMMARY.search(proc.stdout)
    assert summary is not None, f"{program} printed no summary line:\n{proc.stdout}\n{proc.stderr}"
    assert summary["name"] == program
    assert int(summary["passed"]) > 0, f"{program} ran no check"
    assert int(summary["failed"]) == 0 and proc.returncode == 0, f"{program} failed:\n{proc.stdout}"


def test_avr_build_and_sizes(tmp_path: Path) -> None:
    _need("make")
    _need("avr-gcc")
    _need("avr-size")
    _need("avr-nm")
    proc = _make(tmp_path, "avr")
    assert proc.returncode == 0, f"make -C tests/device avr failed:\n{proc.stdout}\n{proc.stderr}"
    print(proc.stdout)
    text = {Path(m["path"]).name: int(m["text"]) for m in AVR_SIZE_ROW.finditer(proc.stdout)}
    assert set(text) == set(FLASH_BUDGET), f"avr-size rows: {sorted(text)}"
    for obj, budget in FLASH_BUDGET.items():
        assert text[obj] <= budget, f"{obj}: {text[obj]} B of flash, budget {budget} B"
    types = {m[1]: int(m[2]) for m in re.finditer(r"^(\w+_t)\s+(\d+) bytes$", proc.stdout, re.MULTILINE)}
    assert {"search_t", "est_input_t", "est_result_t"} <= set(types), f"type sizes: {types}"
    assert types["search_t"] <= SEARCH_STATE_BUDGET, f"search_t is {types['search_t']} B"
    assert types["est_input_t"] + types["est_result_t"] <= ESTIMATE_STATE_BUDGET, f"estimator state {types}"
