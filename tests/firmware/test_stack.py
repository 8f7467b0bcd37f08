"""The stack's high-water mark on the emulator (ledloc.emu.stackpeak; the emulator paints the SRAM at load).

Oracles: the rule's arithmetic on the MCU's RAM (at least a quarter free at the worst point: static data
+ the deepest stack), and that the mark only grows: a LOC fix (the deepest path: search, estimators,
reply) reaches at least as deep as the boot and idle before it, and deeper than nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from ledloc.board.description import Board
from ledloc.board.mcu import load_mcu
from ledloc.emu import stackpeak
from ledloc.runs.bringup import emulated_scanner

pytestmark = pytest.mark.emulator_only


def mark(bench, board: Board, role: str, elf: Path) -> stackpeak.Peak:
    controller = getattr(board, role)
    return stackpeak.measure(lambda end: bench.stack_peak(role, end), board.revision, role, elf,
                             load_mcu(controller.mcu).sram_bytes)


def test_a_fix_deepens_the_mark_and_keeps_a_quarter_of_the_ram_free(board: Board,
                                                                    firmware: dict[str, Path]) -> None:
    with emulated_scanner(board, firmware) as (bench, client):
        booted = {role: mark(bench, board, role, firmware[role]) for role in ("scanner", "robot")}
        client.require("LOC", timeout=2 * board.timing.scan_budget_ms / 1000)
        fixed = {role: mark(bench, board, role, firmware[role]) for role in ("scanner", "robot")}
    for role in ("scanner", "robot"):
        assert 0 < booted[role].stack_bytes <= fixed[role].stack_bytes, role
        assert fixed[role].static_bytes > 0
        assert fixed[role].ok, fixed[role].describe()
    assert fixed["scanner"].stack_bytes > booted["scanner"].stack_bytes  # LOC goes deeper than the idle loop


@pytest.mark.parametrize(("stack", "ok"), [(509, True), (510, True), (511, False)])
def test_the_rule_is_a_quarter_of_the_ram_at_the_worst_point(stack: int, ok: bool) -> None:
    """2048 B of RAM, 1026 B static: 512 B (25 %) must stay free, so at most 510 B of stack."""
    peak = stackpeak.Peak("rev-x", "scanner", "x.elf", 2048, 1026, stack)
    assert peak.free_bytes == 2048 - 1026 - stack
    assert peak.ok is ok
