"""Value Change Dump (IEEE 1364 §18) files of bench signals, readable by GTKWave, and a reader for
checking them back. A signal is one or more watched IRQs (LSB first) shown as one wire or vector.

Times are simulated nanoseconds since the bench started (the time base of the python-can log too,
ledloc.commands.trace). A signal has one value per timestamp: several changes at one instant (a
vector's bits set one by one) are written as the last of them. A board's SPI pins are derived from
its SPI bytes (ledloc.emu.spi), since simavr's SPI master does not toggle them; the file's comment
says so. A file whose name ends in .gz is written gzip-compressed.
"""

from __future__ import annotations

import gzip
import heapq
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from ledloc.emu.bench import Bench
from ledloc.emu.spi import SpiConfig, pin_edges

TIMESCALE = "1ns"
_ID_CHARS = "".join(chr(c) for c in range(33, 127))  # VCD identifier codes: printable ASCII
SPI_PINS = ("sck", "mosi", "miso")
SPI_OUTPUT, SPI_INPUT = "SPI_OUTPUT", "SPI_INPUT"  # simavr's SPI IRQs: the byte sent, the answer


class VcdWindowError(ValueError):
    """A VCD window that does not lie inside what was recorded."""


@dataclass(frozen=True)
class Signal:
    name: str
    refs: tuple[str, ...]  # IRQs, least significant first
    value_bits: int = 1    # bits each IRQ carries (8: an IRQ raised with a byte, like SPI_OUTPUT)
    spi: str = ""          # "sck", "mosi" or "miso": the pin's edges are derived from its board's SPI bytes

    @property
    def width(self) -> int:
        return len(self.refs) * self.value_bits

    @property
    def mask(self) -> int:
        return (1 << self.value_bits) - 1

    @property
    def board(self) -> str:
        return self.refs[0].partition(".")[0]


def _code(i: int) -> str:
    code = ""
    while True:
        code += _ID_CHARS[i % len(_ID_CHARS)]
        i //= len(_ID_CHARS)
        if not i:
            return code


def _open(path: Path, mode: str) -> IO[str]:
    return gzip.open(path, mode + "t") if path.name.endswith(".gz") else path.open(mode)


class VcdRecorder:
    """Watch the signals' IRQs from now on; write() dumps what was seen, or a window of it."""

    def __init__(self, bench: Bench, signals: list[Signal]):
        self.bench = bench
        self.signals = signals
        self.start_ns = bench.now_ns
        self._initial = [[bench.irq_value(ref) & s.mask for ref in s.refs] for s in signals]
        self._watches = [[bench.watch(ref) for ref in s.refs] for s in signals]
        spi_boards = sorted({s.board for s in signals if s.spi})
        if any(s.spi not in SPI_PINS or len(s.refs) != 1 for s in signals if s.spi):
            raise ValueError(f"an SPI pin signal is one IRQ and one of {', '.join(SPI_PINS)}")
        self._spi_watches = {b: (bench.watch(f"{b}.{SPI_OUTPUT}"), bench.watch(f"{b}.{SPI_INPUT}"))
                             for b in spi_boards}

    @property
    def derived(self) -> list[str]:
        """The signals whose edges are derived, not watched."""
        return [s.name for s in self.signals if s.spi]

    def _streams(self) -> list[list[tuple[int, int, int, int]]]:
        """(t_ns, signal, IRQ index, value) of every change, one time-ordered stream per source."""
        streams = []
        for si, watches in enumerate(self._watches):
            mask = self.signals[si].mask
            for i, w in enumerate(watches):
                streams.append([(t, si, i, v & mask) for t, v in self.bench.watch_trace(w)])
        for board, (sent, answers) in self._spi_watches.items():
            config = SpiConfig.of(self.bench, board)
            pins = pin_edges(config, self.bench.watch_trace(sent), self.bench.watch_trace(answers))
            for si, s in enumerate(self.signals):
                if s.spi and s.board == board:
                    streams.append([(t, si, 0, v) for t, v in pins[s.spi]])
        return streams

    def _instants(self) -> Iterator[tuple[int, list[tuple[int, int, int]]]]:
        """Each instant with a change, in order, and its changes (signal, IRQ index, value)."""
        merged = heapq.merge(*self._streams())
        for t, group in itertools.groupby(merged, key=lambda change: change[0]):
            yield t, [(si, i, v) for _, si, i, v in group]

    def write(self, path: Path, comment: str = "ledloc bench", start_ns: int | None = None,
              end_ns: int | None = None) -> Path:
        """Dump [start_ns, end_ns] (default: from the recorder's start to the bench's present): the
        values at start_ns, then each signal's last value at every instant it changed."""
        path = Path(path)
        now = self.bench.now_ns
        start = self.start_ns if start_ns is None else start_ns
        end = now if end_ns is None else end_ns
        if not self.start_ns <= start <= end <= now:
            raise VcdWindowError(f"the window {start}..{end} ns is not inside the recording "
                                 f"({self.start_ns}..{now} ns simulated)")
        codes = [_code(i) for i in range(len(self.signals))]
        values = [list(bits) for bits in self._initial]
        if self.derived:
            comment += ("; derived from each SPI byte at the SPI clock the firmware configured (simavr "
                        "does not toggle these pins): " + ", ".join(self.derived))
        with _open(path, "w") as out:
            out.write(f"$comment {comment} $end\n$timescale {TIMESCALE} $end\n$scope module bench $end\n")
            for s, c in zip(self.signals, codes, strict=True):
                out.write(f"$var wire {s.width} {c} {s.name} $end\n")
            out.write("$upscope $end\n$enddefinitions $end\n")
            instants = self._instants()
            shown: list[tuple[int, ...]] | None = None
            last = start
            for t, changes in itertools.chain(instants, [(end + 1, [])]):
                if shown is None and t > start:  # the state at the window's start
                    out.write(f"#{start}\n$dumpvars\n")
                    out.writelines(_value(v, s, c) + "\n" for v, s, c in zip(values, self.signals, codes,
                                                                            strict=True))
                    out.write("$end\n")
                    shown = [tuple(v) for v in values]
                if t > end:
                    break
                touched = set()
                for si, i, v in changes:
                    values[si][i] = v
                    touched.add(si)
                if shown is None:
                    continue
                lines = []
                for si in sorted(touched):
                    if tuple(values[si]) != shown[si]:
                        shown[si] = tuple(values[si])
                        lines.append(_value(values[si], self.signals[si], codes[si]))
                if lines:
                    out.write(f"#{t}\n" + "\n".join(lines) + "\n")
                    last = t
            if end > last:  # the window's end, so a viewer shows all of it
                out.write(f"#{end}\n")
        return path


def _value(parts: list[int], signal: Signal, code: str) -> str:
    if signal.width == 1:
        return f"{parts[0]}{code}"
    value = sum(v << (i * signal.value_bits) for i, v in enumerate(parts))
    return f"b{value:0{signal.width}b} {code}"


def read_vcd(path: Path) -> tuple[dict[str, int], dict[str, list[tuple[int, int]]]]:
    """Signal widths and, per signal, (t, value) changes, as a waveform viewer would read them."""
    with _open(Path(path), "r") as f:
        header, _, body = f.read().partition("$enddefinitions $end")
    widths: dict[str, int] = {}
    names: dict[str, str] = {}
    for decl in header.split("$var")[1:]:
        _kind, width, code, name = decl.split()[:4]
        widths[name], names[code] = int(width), name
    changes: dict[str, list[tuple[int, int]]] = {name: [] for name in widths}
    t = 0
    tokens = iter(body.split())
    for tok in tokens:
        if tok.startswith("#"):
            t = int(tok[1:])
        elif tok.startswith("b"):
            changes[names[next(tokens)]].append((t, int(tok[1:], 2)))
        elif tok[0] in "01" and tok[1:] in names:
            changes[names[tok[1:]]].append((t, int(tok[0])))
    return widths, changes
