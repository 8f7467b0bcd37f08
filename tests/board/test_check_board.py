"""``ledloc check-board`` on the two revisions (they pass) and on deliberately broken variants of
rev-a, each refused with its reason. Oracles: the board loader's rules, the 74HC574's datasheet
limits (ledloc.board.chip_limits), the LDR constants' frame hold against the scan budget, the MCU's memories,
and the phase period the refresh rate leaves the ISR."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from ledloc.paths import REPO_ROOT

pytestmark = [pytest.mark.emulator_only,  # it builds and runs the revision's firmware
              pytest.mark.board_independent]  # the revisions it checks are named here
BOARDS = REPO_ROOT / "fixtures" / "boards"
REV_A = (BOARDS / "rev-a.toml").read_text()
TIMEOUT_S = 300


def check_board(path: Path | str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", "check-board", str(path)], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=TIMEOUT_S)


@pytest.mark.parametrize("revision", ["rev-a", "rev-b"])
def test_the_revisions_pass(revision: str) -> None:
    done = check_board(BOARDS / f"{revision}.toml")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "FAIL" not in done.stdout
    for check in ("latch package current", "decoder E3 pull-down", "frame hold vs scan budget",
                  "scanner flash", "refresh ISR vs phase period"):
        assert re.search(rf"^ok\s+{check}", done.stdout, re.M), check


BROKEN = {
    # two signals on one pin
    "pin-twice": (('radio_ce = "PC5"', 'radio_ce = "PC4"'), "PC4"),
    # a digital signal on an analog-only pin (the Nano's ADC6)
    "digital-on-adc6": (('radio_ce = "PB1"', 'radio_ce = "ADC6"'), "ADC6"),
    # 8 kHz x 8 phases leaves 250 cycles a phase: the refresh ISR needs more than half
    "refresh-too-fast": (("refresh_hz = 500 ", "refresh_hz = 8000 "), "refresh ISR vs phase period"),
    # 15 mA LEDs: 8 per latch draw 120 mA, over the 74HC574's 70 mA
    "led-current": (("led_current_ma = 8.0", "led_current_ma = 15.0"), "latch package current"),
    # 40 mA: over the 35 mA an output may source
    "led-current-per-output": (("led_current_ma = 8.0", "led_current_ma = 40.0"), "latch output current"),
    # an LDR this slow needs frames held longer than the scan budget allows
    "ldr-too-slow": (("tau_decay_ms = 30.0", "tau_decay_ms = 150.0"), "frame hold vs scan budget"),
    # no pull-down on E3: a scanner reset while it is high keeps a column lit
    "e3-pulled-up": (('decoder_e3 = "down"', 'decoder_e3 = "up"'), "decoder E3 pull-down"),
    "e3-no-pull": (('decoder_e3 = "down"', '# no pull on E3'), "decoder E3 pull-down"),
    # the scanner image on an ATmega168: 28 KB of code in 16 KB of flash
    "image-too-big": (('[scanner]\nmcu = "atmega328p"', '[scanner]\nmcu = "atmega168"'), "overflowed"),
}


def refusal(tmp_path: Path, change: tuple[str, str]) -> str:
    """check-board on rev-a with one change: it exits 1 with one line on stderr, which is returned."""
    old, new = change
    assert old in REV_A, f"the reference file no longer has {old!r}"
    broken = tmp_path / "rev-a.toml"
    broken.write_text(REV_A.replace(old, new, 1))
    done = check_board(broken)
    assert done.returncode == 1, done.stdout + done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    return lines[0]


HEADROOM = {
    # 24 KB kept free below optiboot leaves 7,680 B for the scanner image: it does not keep it
    "flash": (("flash_headroom_bytes = 5120 # flash the scanner",
               "flash_headroom_bytes = 24576 # flash the scanner"),
              r"scanner\.elf: \d+ B of flash is over its limit of 7680 B"),
    # 1,900 B of RAM kept for the stack leaves 148 B for the scanner's static data
    "ram": (("ram_headroom_bytes = 768", "ram_headroom_bytes = 1900"),
            r"scanner\.elf: \d+ B of static RAM is over its limit of 148 B"),
}


@pytest.mark.parametrize(("change", "reason"), HEADROOM.values(), ids=HEADROOM.keys())
def test_an_image_that_does_not_keep_the_headroom_is_refused_by_name(tmp_path: Path, change: tuple[str, str],
                                                                     reason: str) -> None:
    """The board file's headroom, not the MCU's capacity, is the limit; the one line names the image,
    its size and the limit."""
    assert re.search(reason, refusal(tmp_path, change))


@pytest.mark.parametrize(("change", "reason"), BROKEN.values(), ids=BROKEN.keys())
def test_a_broken_revision_is_refused_with_its_reason(tmp_path: Path, change: tuple[str, str],
                                                      reason: str) -> None:
    assert reason in refusal(tmp_path, change)
