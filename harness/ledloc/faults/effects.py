"""Reference for broken hardware: which LEDs a hardware fault (ledloc.faults) darkens or keeps lit,
and whether it affects the scan of a pose — computed from the board's wiring and the reference
optics, independently of the firmware's checks (firmware/scanner/check.h, verify.h).

"Affects the scan": the fault changes, for sure, what some LDR reports in some frame of a scan —
an LDR is sure (outside the decision band, ``Model.visibility``) to see an LED the fault darkens or
keeps lit, or the broken LDR is sure to see some LED. A fault no LDR can notice changes nothing the
device could report.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ledloc.board.wiring import anode_net, matrix_map
from ledloc.faults.plan import ColumnDead, Fault, LatchStuck, LdrDead, LdrStuck, LedDead

if TYPE_CHECKING:
    from ledloc.board.description import Board
    from ledloc.reference.geometry import Pose
    from ledloc.reference.optics import Model


def led_effect(board: Board, fault: Fault) -> tuple[frozenset[int], frozenset[int]]:
    """(dark, always_on): the LED indices (row * cols + col) the fault keeps dark and keeps lit, from
    the board's wiring (ledloc.board.wiring.matrix_map: each LED's anode net, a latch output, and its sink,
    a decoder output)."""
    nets = matrix_map(board)
    if isinstance(fault, LedDead):
        return frozenset({fault.row * board.matrix.cols + fault.col}), frozenset()
    if isinstance(fault, ColumnDead):
        return frozenset(i for i, (_, sink) in enumerate(nets) if sink == fault.output), frozenset()
    if isinstance(fault, LatchStuck):
        net = anode_net(fault.latch, fault.bit)
        leds = frozenset(i for i, (anode, _) in enumerate(nets) if anode == net)
        return (leds, frozenset()) if fault.level == 0 else (frozenset(), leds)
    return frozenset(), frozenset()


def broken_sensor(fault: Fault) -> int | None:
    return fault.sensor if isinstance(fault, LdrDead | LdrStuck) else None


def affects_scan(model: Model, board: Board, pose: Pose, fault: Fault) -> bool:
    """Whether the fault changes, for sure, what some LDR reports in a scan of this pose."""
    sure, _ = model.visibility(pose.x, pose.y, pose.heading_deg)
    sensor = broken_sensor(fault)
    if sensor is not None:
        return bool(sure[sensor].any())
    dark, on = led_effect(board, fault)
    leds = sorted(dark | on)
    return bool(leds) and bool(sure[:, leds].any())


def sure_seers(model: Model, pose: Pose, leds: frozenset[int]) -> np.ndarray:
    """Per LDR: whether it is sure to see one of these LEDs alone."""
    sure, _ = model.visibility(pose.x, pose.y, pose.heading_deg)
    return sure[:, sorted(leds)].any(axis=1) if leds else np.zeros(len(sure), dtype=bool)
