"""``ledloc trace``: one fix on the emulated bench recorded as a VCD (GTKWave) of the display and
radio signals and as a python-can log (ASC or BLF by the file's suffix) of every packet on the air.

The VCD holds the scanner's bus, latch clocks, decoder enable and address, the eight column lines
(ledloc.emu.wiring.display_signals) and, per board, the radio's pins and the SPI bytes each way
(ledloc.emu.wiring.radio_signals); times are simulated nanoseconds.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import can

from ledloc.board.description import Board
from ledloc.emu.bench import Bench
from ledloc.emu.canbus import AirBus
from ledloc.emu.vcd import VcdRecorder
from ledloc.emu.wiring import display_signals, radio_signals


@dataclass
class Recording:
    vcd: Path
    radio_log: Path
    signals: int = 0
    packets: int = 0


@contextmanager
def recording(bench: Bench, board: Board, vcd: Path, radio_log: Path) -> Iterator[Recording]:
    """Record everything from now until the block ends, then write both files."""
    for path in (vcd, radio_log):
        path.parent.mkdir(parents=True, exist_ok=True)
    roles = tuple(bench.boards)
    signals = (display_signals(board) if "scanner" in roles else []) + radio_signals(board, roles)
    recorder = VcdRecorder(bench, signals)
    bus = AirBus(bench)
    result = Recording(vcd, radio_log, signals=len(signals))
    try:
        yield result
    finally:
        logger = can.Logger(str(radio_log))
        try:
            while (msg := bus.recv(timeout=0)) is not None:
                logger(msg)
                result.packets += 1
        finally:
            logger.stop()
            bus.shutdown()
        recorder.write(vcd, comment=f"ledloc trace, board {board.revision}")
