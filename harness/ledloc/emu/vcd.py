"""Value Change Dump (IEEE 1364 §18) files of bench signals, readable by GTKWave, and a reader for
checking them back. A signal is one or more watched IRQs (LSB first) shown as one wire or vector.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from pathlib import Path

from ledloc.emu.bench import Bench

TIMESCALE = "1ns"
_ID_CHARS = "".join(chr(c) for c in range(33, 127))  # VCD identifier codes: printable ASCII


@dataclass(frozen=True)
class Signal:
    name: str
    refs: tuple[str, ...]  # IRQs, least significant first
    value_bits: int = 1    # bits each IRQ carries (8: an IRQ raised with a byte, like SPI_OUTPUT)

    @property
    def width(self) -> int:
        return len(self.refs) * self.value_bits

    @property
    def mask(self) -> int:
        return (1 << self.value_bits) - 1


def _code(i: int) -> str:
    code = ""
    while True:
        code += _ID_CHARS[i % len(_ID_CHARS)]
        i //= len(_ID_CHARS)
        if not i:
            return code


class VcdRecorder:
    """Watch the signals' IRQs from now on; write() dumps everything seen so far."""

    def __init__(self, bench: Bench, signals: list[Signal]):
        self.bench = bench
        self.signals = signals
        self.start_ns = bench.now_ns
        self._initial = [[bench.irq_value(ref) & s.mask for ref in s.refs] for s in signals]
        self._watches = [[bench.watch(ref) for ref in s.refs] for s in signals]

    def _changes(self) -> list[tuple[int, int, int, int]]:
        """(t_ns, signal, IRQ index, value) of every change, in time order."""
        streams = []
        for si, watches in enumerate(self._watches):
            mask = self.signals[si].mask
            for i, w in enumerate(watches):
                streams.append([(t, si, i, v & mask) for t, v in self.bench.watch_trace(w)])
        return list(heapq.merge(*streams))

    def write(self, path: Path, comment: str = "ledloc bench") -> Path:
        codes = [_code(i) for i in range(len(self.signals))]
        values = [list(bits) for bits in self._initial]
        lines = [f"$comment {comment} $end", f"$timescale {TIMESCALE} $end", "$scope module bench $end"]
        lines += [f"$var wire {s.width} {c} {s.name} $end" for s, c in zip(self.signals, codes, strict=True)]
        lines += ["$upscope $end", "$enddefinitions $end", f"#{self.start_ns}", "$dumpvars"]
        lines += [_value(v, s, c) for v, s, c in zip(values, self.signals, codes, strict=True)]
        lines.append("$end")
        last_t = self.start_ns
        for t, si, i, value in self._changes():
            if values[si][i] == value:
                continue
            values[si][i] = value
            if t != last_t:
                lines.append(f"#{t}")
                last_t = t
            lines.append(_value(values[si], self.signals[si], codes[si]))
        path.write_text("\n".join(lines) + "\n")
        return path


def _value(parts: list[int], signal: Signal, code: str) -> str:
    if signal.width == 1:
        return f"{parts[0]}{code}"
    value = sum(v << (i * signal.value_bits) for i, v in enumerate(parts))
    return f"b{value:0{signal.width}b} {code}"


def read_vcd(path: Path) -> tuple[dict[str, int], dict[str, list[tuple[int, int]]]]:
    """Signal widths and, per signal, (t, value) changes, as a waveform viewer would read them."""
    header, _, body = Path(path).read_text().partition("$enddefinitions $end")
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
