"""Helpers for tests that run emulator test images (firmware/testimages/) on a bare bench."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest

from ledloc.board.description import Board
from ledloc.build import test_image
from ledloc.emu.bench import Bench, BoardImage
from ledloc.paths import REPO_ROOT

TESTIMAGE_PINS = REPO_ROOT / "firmware" / "testimages" / "testimage_pins.h"

pytestmark = pytest.mark.emulator_only


@pytest.fixture(scope="session")
def test_pins() -> dict[str, str]:
    """TEST_PIN_<NAME> -> pin ('PB0'), read from the header the test images are built with."""
    defines = re.finditer(r"#define TEST_PIN_(\w+)\s+GPIO_P([A-Z])(\d)", TESTIMAGE_PINS.read_text())
    return {m[1].lower(): f"P{m[2]}{m[3]}" for m in defines}


def image_for(board: Board, role: str, elf: Path, name: str | None = None) -> BoardImage:
    """A test image as a board on the bench, checked like the real ones (test images are built
    against the scanner header, so they carry the scanner role)."""
    mcu_board = board.scanner
    return BoardImage(name=name or role, elf=elf, mcu=mcu_board.mcu, f_cpu_hz=mcu_board.f_cpu_hz,
                      revision=board.revision, role="scanner", vcc_mv=mcu_board.vcc_mv,
                      avcc_mv=mcu_board.vcc_mv, aref_mv=mcu_board.vcc_mv)


@pytest.fixture
def image_bench(board: Board, firmware: dict[str, Path]) -> Callable[..., Bench]:
    """Make a bench from test image names: image_bench(tx="lockstep_tx", rx="lockstep_rx")."""
    benches: list[Bench] = []

    def make(quantum_ns: int | None = None, **names: str) -> Bench:
        images = [image_for(board, role, test_image(board, image), role) for role, image in names.items()]
        bench = Bench(images, quantum_ns=quantum_ns)
        benches.append(bench)
        return bench

    yield make
    for bench in benches:
        bench.close()
