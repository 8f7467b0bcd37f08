"""The floor while the scanner is held in reset: its pins are tri-stated (ATmega328P §14.2.1), and
the decoder's E3 reads what the board file's pull resistor gives it. With rev-a's pull-down the floor
goes dark; without one E3 keeps the level it had, and a decoder output's columns stay lit through the
hold (the hazard `ledloc check-board` flags)."""

from __future__ import annotations

import dataclasses

import pytest

from ledloc.build import build_firmware
from ledloc.runs.bringup import emulated_scanner

pytestmark = pytest.mark.emulator_only

HOLD_S = 0.002
STEP_S = 2e-6
MAX_STEPS = 2000  # 4 ms: several refresh phases, E3 is high in most of each


def lit_while_held(board, images) -> int:  # noqa: ANN001
    """LEDs lit at the end of a reset hold that started while E3 was high."""
    e3 = board.scanner.pins["decoder_e3"]
    with emulated_scanner(board, images) as (bench, client):
        client.require("SHOW ALL")
        for _ in range(MAX_STEPS):
            if bench.pin("scanner", e3):
                break
            bench.run_for(STEP_S)
        assert bench.pin("scanner", e3), f"E3 never went high within {MAX_STEPS * STEP_S * 1e3:.0f} ms"
        bench.reset_board("scanner", "external", HOLD_S)
        bench.run_for(HOLD_S * 0.9)
        _, bitmaps = bench.matrix_timeline()
        return sum(bin(b).count("1") for b in bitmaps[-1])


def test_with_the_pull_down_the_floor_is_dark_in_reset(board):  # noqa: ANN001
    assert board.scanner.pulls.get("decoder_e3") == "down"
    assert lit_while_held(board, build_firmware(board)) == 0


def test_without_a_pull_a_column_stays_lit_in_reset(board):  # noqa: ANN001
    floating = dataclasses.replace(board, scanner=dataclasses.replace(board.scanner, pulls={}))
    # SHOW ALL: every row of the columns the decoder output selected when the reset came
    columns = len(board.matrix.column_offsets)
    assert lit_while_held(floating, build_firmware(board)) == board.matrix.rows * columns
