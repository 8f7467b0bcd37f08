"""A board's SPI pins as the wire would show them, rebuilt from the bytes its SPI master shifted.

simavr's SPI master moves whole bytes (SPI_IRQ_OUTPUT with the byte sent, raised when its last bit
has been shifted; the slave's answer on SPI_IRQ_INPUT at the same instant) and never toggles the
SCK, MOSI and MISO pins. The edges are derived here from each byte and the SPI configuration the
firmware set (ATmega328P datasheet §19.5.1 SPCR: DORD, CPOL, CPHA; SCK = f_osc / divider from
SPR1:0 and SPI2X, Table 19-5), as §19.4 (Figures 19-3 and 19-4, "SPI Transfer Format") draws them:
eight SCK periods per byte ending at the byte's completion; with CPHA = 0 each bit is on the data
lines from the start of its period (sampled at the leading SCK edge), with CPHA = 1 from the leading
edge (sampled at the trailing one).
"""

from __future__ import annotations

import ctypes
from ctypes import c_int, c_uint8, c_uint32, c_void_p
from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import capi as emu

if TYPE_CHECKING:
    from ledloc.emu.bench import Bench

emu.declare({"lle_spi_config": (c_int, [c_void_p, c_int, ctypes.POINTER(c_uint8), ctypes.POINTER(c_uint32)])})

# §19.5.1 SPCR bits
SPCR_DORD, SPCR_CPOL, SPCR_CPHA = 5, 3, 2
BITS_PER_BYTE = 8
NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class SpiConfig:
    """How a board's SPI master shifts: SCK = f_cpu_hz / divider, the mode, the bit order."""

    f_cpu_hz: int
    divider: int
    cpol: int = 0
    cpha: int = 0
    lsb_first: bool = False

    @classmethod
    def of(cls, bench: Bench, board: str) -> SpiConfig:
        """The configuration the board's firmware has set now."""
        spcr, divider = c_uint8(), c_uint32()
        bench._check(bench._lib.lle_spi_config(bench._h, bench.index(board), ctypes.byref(spcr),
                                               ctypes.byref(divider)))
        bits = spcr.value
        return cls(bench.frequency(board), divider.value, cpol=bits >> SPCR_CPOL & 1,
                   cpha=bits >> SPCR_CPHA & 1, lsb_first=bool(bits >> SPCR_DORD & 1))

    @property
    def sck_hz(self) -> float:
        return self.f_cpu_hz / self.divider

    def _ns(self, half_periods: int) -> int:
        """Half SCK periods as nanoseconds (a half period is divider / 2 CPU cycles)."""
        return round(half_periods * self.divider * NS_PER_S / (2 * self.f_cpu_hz))

    def _bits(self, byte: int) -> list[int]:
        order = range(BITS_PER_BYTE) if self.lsb_first else range(BITS_PER_BYTE - 1, -1, -1)
        return [byte >> b & 1 for b in order]

    def edges(self, end_ns: int, mosi: int, miso: int | None) -> dict[str, list[tuple[int, int]]]:
        """(t_ns, level) of SCK, MOSI and (when the slave answered) MISO for one byte that completed
        at end_ns; SCK returns to its idle level (CPOL) at the end."""
        start = end_ns - self._ns(2 * BITS_PER_BYTE)
        leading, trailing = 1 - self.cpol, self.cpol
        sck, data_at = [], []
        for i in range(BITS_PER_BYTE):
            sck += [(start + self._ns(2 * i + 1), leading), (start + self._ns(2 * i + 2), trailing)]
            data_at.append(start + self._ns(2 * i + self.cpha))
        out = {"sck": sck, "mosi": list(zip(data_at, self._bits(mosi), strict=True))}
        if miso is not None:
            out["miso"] = list(zip(data_at, self._bits(miso), strict=True))
        return out


def pin_edges(config: SpiConfig, sent: list[tuple[int, int]],
              answers: list[tuple[int, int]]) -> dict[str, list[tuple[int, int]]]:
    """The SCK, MOSI and MISO edges of every byte: `sent` the (t_ns, byte) of SPI_OUTPUT, `answers`
    those of SPI_INPUT (the slave's byte, raised at the same instant when a slave answered)."""
    answer_at = dict(answers)
    pins: dict[str, list[tuple[int, int]]] = {"sck": [], "mosi": [], "miso": []}
    for t, byte in sent:
        for pin, edges in config.edges(t, byte & 0xFF, answer_at.get(t)).items():
            pins[pin] += edges
    return {pin: sorted(edges) for pin, edges in pins.items()}  # bytes do not overlap: sorted already
