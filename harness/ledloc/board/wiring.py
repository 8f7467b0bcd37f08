"""The LED matrix's wiring as the board file gives it, as pure maps: which 74HC574 output feeds which
anode net, which decoder output sinks which column, and so which (anode, sink) pair lights each LED.
The emulated bench (ledloc.emu.wiring) and the fault reference (ledloc.faults.effects) both read it.
"""

from __future__ import annotations

from .description import Board

LATCH_BITS = 8  # 74HC574: eight flip-flops


def anode_net(latch: int, bit: int) -> int:
    """The matrix's anode net fed by output Q`bit` of latch `latch`."""
    return latch * LATCH_BITS + bit


def latch_output(net: int) -> tuple[int, int]:
    """(latch, output bit) that feeds anode net `net` (the inverse of anode_net)."""
    return divmod(net, LATCH_BITS)


def matrix_map(board: Board) -> list[tuple[int, int]]:
    """(anode net, sink net) of every LED, in LED index order (row * cols + col)."""
    m = board.matrix
    nets: list[tuple[int, int] | None] = [None] * (m.rows * m.cols)
    for k in range(len(m.latches)):
        for bit in range(LATCH_BITS):
            for phase in range(m.decoder_phases):
                row, col = m.led(k, bit, phase)
                nets[row * m.cols + col] = (anode_net(k, bit), phase)
    missing = [i for i, net in enumerate(nets) if net is None]
    if missing:
        raise ValueError(f"{board.path}: LEDs {missing[:8]} are driven by no latch output")
    return nets  # type: ignore[return-value]
