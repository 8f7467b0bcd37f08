"""What a failed test leaves behind, per test under build/artefacts/<test id>/: each board's UART
output, the host-protocol transcript (what the host wrote to the scanner and read back, with the
simulated times), the radio log of the last packets on the air (python-can ASC, the VCD's time
base) and, when a VCD recorder was attached to the bench, a VCD of the last simulated interval.

While tests pass this costs a ring buffer of UART chunks (filled by the bench's UART taps) and
nothing else: the air's records are kept by the emulator anyway and read only when a test failed,
and the VCD's watches exist only where a test or --ledloc-vcd asked for them.
"""

from __future__ import annotations

import heapq
import re
from collections import deque
from pathlib import Path

from ledloc.emu.bench import NS_PER_S, Bench
from ledloc.emu.canbus import message_of, write_log
from ledloc.emu.vcd import VcdRecorder

RING_BYTES = 64 * 1024   # UART bytes kept per board and direction
AIR_RECORDS = 1000       # the last packets on the air written to the radio log
VCD_LAST_S = 0.2         # the simulated interval before the failure a VCD covers
DIRECTIONS = {"to-board": ">", "from-board": "<"}


class UartRing:
    """At least the last RING_BYTES each board sent and was sent, per (board, direction), as
    (t_ns, bytes); trimmed when twice that, so a tap costs an append and a sum."""

    def __init__(self, bench: Bench):
        self.bench = bench
        self._rings: dict[tuple[str, str], deque[tuple[int, bytes]]] = {}
        self._sizes: dict[tuple[str, str], int] = {}
        bench.uart_taps.append(self.tap)

    def tap(self, board: str, direction: str, data: bytes) -> None:
        key = (board, direction)
        ring = self._rings.get(key)
        if ring is None:
            ring = self._rings[key] = deque()
            self._sizes[key] = 0
        ring.append((self.bench.now_ns, data))
        self._sizes[key] += len(data)
        if self._sizes[key] > 2 * RING_BYTES:
            while self._sizes[key] - len(ring[0][1]) >= RING_BYTES:
                self._sizes[key] -= len(ring.popleft()[1])

    def output(self, board: str) -> bytes:
        return b"".join(data for _, data in self._rings.get((board, "from-board"), ()))

    def transcript(self, board: str) -> str:
        """One line per line sent each way: '<t s> > ID' (host to board), '<t s> < OK ID ...'."""
        chunks = heapq.merge(*[[(t, i, d, data) for t, data in self._rings.get((board, d), ())]
                               for i, d in enumerate(DIRECTIONS)])  # a write before a read at one instant
        lines, partial = [], {d: b"" for d in DIRECTIONS}
        for t, _, d, data in chunks:
            *whole, partial[d] = (partial[d] + data).split(b"\n")
            lines += [f"{t / NS_PER_S:.6f} {DIRECTIONS[d]} {w.decode(errors='replace').rstrip()}"
                      for w in whole]
        lines += [f"(unterminated) {DIRECTIONS[d]} {rest.decode(errors='replace')}"
                  for d, rest in partial.items() if rest]
        return "\n".join(lines) + "\n"


def folder_for(root: Path, nodeid: str) -> Path:
    """build/artefacts/<test id>: the node id with every character a file name should not have as _."""
    return root / re.sub(r"[^A-Za-z0-9_.\-\[\]]+", "_", nodeid).strip("_")


def write_artefacts(folder: Path, bench: Bench, ring: UartRing | None,
                    recorder: VcdRecorder | None) -> list[Path]:
    """Everything the bench can tell about the failure; returns the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for board in bench.boards:
        unread = bench.uart_read(board) if bench.uart_available(board) else b""  # after the taps: logged
        said = ring.output(board) if ring else unread
        path = folder / f"{board}-uart.log"
        path.write_bytes(said)
        written.append(path)
    if ring is not None:
        path = folder / "host-transcript.txt"
        path.write_text(ring.transcript("scanner"))
        written.append(path)
    if hasattr(bench, "air"):  # the bench has radios
        records = bench.air.records()[-AIR_RECORDS:]
        path = folder / "radio.asc"
        write_log(path, [message_of(r) for r in records], f"ledloc test artefacts: the last {len(records)} "
                  "packets; simulated seconds since the bench started")
        written.append(path)
    if recorder is not None:
        path = folder / "last.vcd"
        start = max(recorder.start_ns, bench.now_ns - round(VCD_LAST_S * NS_PER_S))
        recorder.write(path, comment="ledloc test artefacts: the last simulated interval", start_ns=start)
        written.append(path)
    return written
