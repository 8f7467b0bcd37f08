"""What the floor shows and what the robot's ADC reads, tick by tick, for the live view.

Each LED's brightness is its on-time over the last refresh period (ledloc.emu.display.Timeline), as a
fraction of the most an LED can conduct in one: one decoder phase of every refresh (multiplexing, so
a lit LED has duty 1 / phases; the eye and an LDR average it). The timeline the matrix part records
is dropped after every tick (bounded memory in a long session); what the next window needs of it is
kept here.
"""

from __future__ import annotations

import numpy as np

from ledloc.board.description import Board
from ledloc.emu.bench import Bench
from ledloc.emu.display import NS_PER_S, Timeline

LEVELS = 255  # a brightness is sent as one byte
ADC_STEPS = 1024  # ATmega328P datasheet §24.7: ADC = V_in * 1024 / V_ref, 10 bits
ADC_MAX = ADC_STEPS - 1


class FloorWatch:
    """The LEDs' brightness over the last refresh and the LDRs' ADC levels at the bench's present."""

    def __init__(self, bench: Bench, board: Board):
        self._bench = bench
        self._board = board
        self._leds = board.matrix.rows * board.matrix.cols
        self._refresh_ns = round(NS_PER_S / board.matrix.refresh_hz)
        self._full_ns = self._refresh_ns / board.matrix.decoder_phases  # one phase per refresh
        self._kept: tuple[list[int], list[bytes]] = ([], [])
        bench.matrix_forget()

    def brightness(self) -> bytes:
        """Per LED (index row * cols + col) 0..LEVELS: its share of the most it can conduct."""
        times, bitmaps = self._bench.matrix_timeline()
        self._bench.matrix_forget()
        kept_t, kept_b = self._kept
        if kept_t and times and times[0] == kept_t[-1]:  # forget keeps the last change: no twice
            kept_t, kept_b = kept_t[:-1], kept_b[:-1]
        times, bitmaps = kept_t + times, kept_b + bitmaps
        now = self._bench.now_ns
        start = now - self._refresh_ns
        if not times:
            return bytes(self._leds)
        timeline = Timeline.from_bitmaps(times, bitmaps, self._leds)
        share = timeline.on_time(start, now) / self._full_ns
        # keep the changes the next window (starting after `start`) can still need
        first = max(0, int(np.searchsorted(timeline.t_ns, start, side="right")) - 1)
        self._kept = (times[first:], bitmaps[first:])
        return bytes(np.rint(np.clip(share, 0.0, 1.0) * LEVELS).astype(np.uint8))

    def adc_levels(self) -> list[int]:
        """Each LDR's divider voltage now, as the robot's ADC converts it against AREF."""
        light, aref = self._bench.light, self._board.robot.aref_mv
        return [min(ADC_MAX, int(light.voltage_mv(k) * ADC_STEPS / aref)) for k in range(light.sensors)]


def blank(board: Board) -> bytes:
    """The floor with every LED dark."""
    return bytes(board.matrix.rows * board.matrix.cols)

