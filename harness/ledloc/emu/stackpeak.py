"""The stack's high-water mark of every emulated board, over a whole test session.

The emulator paints the SRAM when it loads a board (emulator/src/board.c); the lowest address above
the static data that the stack has overwritten is how deep it ever reached (lle_board_stack_peak).
Every bench reads its boards' marks when it closes (Bench.close -> record); the worst per board
revision and role is kept here, checked against the free RAM the firmware must keep, and written per
process so the pytest plugin can report the session's worst (xdist workers each write their own).

The rule: at the worst point (static data + the deepest stack) at least STACK_FREE_MIN_SHARE of the
MCU's RAM is still free, for the next features' state and the interrupts that land on the deepest call.
"""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

STACK_FREE_MIN_SHARE = 0.25
AVR_DATA_OFFSET = 0x800000  # avr-gcc's data addresses: SRAM address + 0x800000


class StackError(RuntimeError):
    """A board's stack left less RAM free than the rule asks."""


@dataclass(frozen=True)
class Peak:
    revision: str
    role: str
    elf: str
    sram_bytes: int
    static_bytes: int  # .data + .bss + .noinit: __data_start to _end
    stack_bytes: int   # the deepest stack since the board was loaded

    @property
    def free_bytes(self) -> int:
        return self.sram_bytes - self.static_bytes - self.stack_bytes

    @property
    def free_share(self) -> float:
        return self.free_bytes / self.sram_bytes

    @property
    def ok(self) -> bool:
        return self.free_share >= STACK_FREE_MIN_SHARE

    def describe(self) -> str:
        return (f"{self.revision} {self.role}: stack {self.stack_bytes} B + static {self.static_bytes} B of "
                f"{self.sram_bytes} B, {self.free_bytes} B ({self.free_share:.1%}) free at the worst point "
                f"(rule: >= {STACK_FREE_MIN_SHARE:.0%})")


@lru_cache(maxsize=64)
def static_data(elf: str, mtime_ns: int) -> tuple[int, int] | None:
    """(start, end) SRAM addresses of the image's static data (__data_start, _end; the firmware has no
    heap, so above _end is the stack's); None for an image without avr-libc's start-up (a test image
    built -nostartfiles has no such symbols and no stack of its own to measure)."""
    del mtime_ns  # part of the cache key only: a rebuilt image is read again
    out = subprocess.run(["avr-nm", elf], capture_output=True, text=True, check=True).stdout
    symbols = {parts[2]: int(parts[0], 16) - AVR_DATA_OFFSET for parts in map(str.split, out.splitlines())
               if len(parts) == 3}
    if "__data_start" not in symbols or "_end" not in symbols:
        return None
    return symbols["__data_start"], symbols["_end"]


_worst: dict[tuple[str, str], Peak] = {}
_since_mark: list[Peak] = []


def measure(read_peak, revision: str, role: str, elf: Path, sram_bytes: int) -> Peak | None:
    """One board's mark; read_peak(static end address) -> stack bytes (the emulator's reading); None
    for an image without static-data symbols (see static_data)."""
    static = static_data(str(elf), elf.stat().st_mtime_ns)
    if static is None:
        return None
    start, end = static
    return Peak(revision, role, str(elf), sram_bytes, end - start, read_peak(end))


def record(peak: Peak) -> None:
    key = (peak.revision, peak.role)
    if key not in _worst or peak.stack_bytes > _worst[key].stack_bytes:
        _worst[key] = peak
    _since_mark.append(peak)


def take_recent() -> list[Peak]:
    """The marks recorded since the last call (the plugin checks them after each test)."""
    recent = list(_since_mark)
    _since_mark.clear()
    return recent


def worst() -> list[Peak]:
    return [p for _, p in sorted(_worst.items())]


def write(directory: Path) -> None:
    """This process's worst marks, to directory/<pid>.json."""
    if not _worst:
        return
    directory.mkdir(parents=True, exist_ok=True)
    (directory / f"{os.getpid()}.json").write_text(json.dumps([asdict(p) for p in worst()]))


def merge(directory: Path) -> list[Peak]:
    """The worst mark per (revision, role) over every process's file in directory."""
    best: dict[tuple[str, str], Peak] = {}
    for path in sorted(directory.glob("*.json")):
        for raw in json.loads(path.read_text()):
            p = Peak(**raw)
            key = (p.revision, p.role)
            if key not in best or p.stack_bytes > best[key].stack_bytes:
                best[key] = p
    return [p for _, p in sorted(best.items())]
