"""``ledloc trace``: one fix on the emulated bench recorded as a VCD (GTKWave) of the display and
radio signals and as a python-can log (ASC or BLF by the file's suffix) of every packet on the air.

The VCD holds the scanner's bus, latch clocks, decoder enable and address, the eight column lines
(ledloc.emu.wiring.display_signals) and, per board, the radio's pins and the SPI bytes each way
(ledloc.emu.wiring.radio_signals); the SPI pins' edges are derived from the bytes (ledloc.emu.spi).
Both files share one time base: simulated time since the bench started (nanoseconds in the VCD,
seconds in the log, whose measurement starts at 0 with an event naming the recorded interval). A
window (start_s, end_s) keeps only that interval of both.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ledloc.board.description import Board
from ledloc.emu.bench import NS_PER_S, Bench, to_ns
from ledloc.emu.canbus import AirBus, write_log
from ledloc.emu.vcd import VcdRecorder
from ledloc.emu.wiring import display_signals, radio_signals

RADIO_LOG_SUFFIXES = (".asc", ".blf")  # python-can writers whose readers give the timestamps back
VCD_SUFFIXES = (".vcd", ".vcd.gz")


class TraceOutputError(ValueError):
    """An output the trace cannot write: an unknown suffix, or a window outside the recording."""


def check_suffixes(vcd: Path, radio_log: Path) -> None:
    if not vcd.name.endswith(VCD_SUFFIXES):
        raise TraceOutputError(f"{vcd}: a VCD is written as {' or '.join(VCD_SUFFIXES)}")
    if radio_log.suffix.lower() not in RADIO_LOG_SUFFIXES:
        raise TraceOutputError(f"{radio_log}: the radio log is written as "
                               f"{' or '.join(RADIO_LOG_SUFFIXES)} (python-can's ASC or BLF)")


@dataclass
class Recording:
    vcd: Path
    radio_log: Path
    signals: int = 0
    packets: int = 0
    start_s: float = 0.0  # the interval written, simulated seconds since the bench started
    end_s: float = 0.0


def _window(start_ns: int, end_ns: int, window: tuple[float | None, float | None]) -> tuple[int, int]:
    """The recording [start_ns, end_ns] cut to the window (simulated s; None: that end open)."""
    lo, hi = window
    start = start_ns if lo is None else max(start_ns, to_ns(lo))
    end = end_ns if hi is None else min(end_ns, to_ns(hi))
    if start >= end:
        raise TraceOutputError(f"the window {lo}..{hi} s misses the recording, which ran from "
                               f"{start_ns / NS_PER_S:.6f} to {end_ns / NS_PER_S:.6f} s simulated")
    return start, end


@contextmanager
def recording(bench: Bench, board: Board, vcd: Path, radio_log: Path,
              window: tuple[float | None, float | None] = (None, None)) -> Iterator[Recording]:
    """Record everything from now until the block ends, then write both files (the window of it)."""
    check_suffixes(vcd, radio_log)
    roles = tuple(bench.boards)
    signals = (display_signals(board) if "scanner" in roles else []) + radio_signals(board, roles)
    recorder = VcdRecorder(bench, signals)
    bus = AirBus(bench)
    result = Recording(vcd, radio_log, signals=len(signals))
    try:
        yield result
    finally:  # a fix that failed is recorded too: that is when the trace is wanted
        _write(recorder, bus, result, board, window)


def _write(recorder: VcdRecorder, bus: AirBus, result: Recording, board: Board,
           window: tuple[float | None, float | None]) -> None:
    messages = []
    while (msg := bus.recv(timeout=0)) is not None:
        messages.append(msg)
    bus.shutdown()
    start, end = _window(recorder.start_ns, recorder.bench.now_ns, window)
    result.start_s, result.end_s = start / NS_PER_S, end / NS_PER_S
    note = (f"ledloc trace, board {board.revision}: simulated seconds since the bench started; "
            f"recorded {result.start_s:.9f} to {result.end_s:.9f}")
    result.packets = write_log(result.radio_log, [m for m in messages if start <= to_ns(m.timestamp) <= end],
                               note)
    recorder.write(result.vcd, comment=f"ledloc trace, board {board.revision}", start_ns=start, end_ns=end)
