"""What the floor actually showed: analysis of the matrix part's exact timeline.

The timeline is a list of instants at which the set of conducting LEDs changed, each with the set
from then on. From it: the LEDs lit at a time, each LED's on-time over a window, the displayed
frame (the LEDs lit at least once in every refresh period of a window), duty, and ghosts (LEDs lit
that the requested pattern does not contain). Refresh timing comes from the decoder's enable
edges, one per phase. Everything is exact: no sampling.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class Timeline:
    """Lit-set changes: from t_ns[i] (until t_ns[i+1]) the LEDs lit[i] conduct."""

    t_ns: np.ndarray   # (n,) int64, increasing
    lit: np.ndarray    # (n, leds) bool

    @classmethod
    def from_bitmaps(cls, t_ns: Sequence[int], bitmaps: Sequence[bytes], leds: int) -> Timeline:
        raw = np.frombuffer(b"".join(bitmaps), dtype=np.uint8).reshape(len(bitmaps), -1)
        lit = np.unpackbits(raw, axis=1, bitorder="little")[:, :leds].astype(bool)
        return cls(np.asarray(t_ns, dtype=np.int64), lit)

    def lit_at(self, t_ns: int) -> np.ndarray:
        i = int(np.searchsorted(self.t_ns, t_ns, side="right")) - 1
        return self.lit[i] if i >= 0 else np.zeros(self.lit.shape[1], dtype=bool)

    def on_time(self, t0: int, t1: int) -> np.ndarray:
        """Nanoseconds each LED conducted within [t0, t1)."""
        starts = np.clip(self.t_ns, t0, t1)
        ends = np.clip(np.append(self.t_ns[1:], t1), t0, t1)
        return ((ends - starts)[:, None] * self.lit).sum(axis=0)

    def lit_ever(self, t0: int, t1: int) -> np.ndarray:
        """LEDs that conducted for a non-zero time within [t0, t1)."""
        return self.on_time(t0, t1) > 0


@dataclass(frozen=True)
class Ghost:
    led: int
    t_ns: int
    duration_ns: int


def ghosts(timeline: Timeline, requested: np.ndarray, t0: int, t1: int) -> list[Ghost]:
    """Every interval within [t0, t1) in which an LED outside the requested pattern conducted."""
    found = []
    ends = np.append(timeline.t_ns[1:], t1)
    for i in np.nonzero((timeline.t_ns < t1) & (ends > t0))[0]:
        start, end = max(int(timeline.t_ns[i]), t0), min(int(ends[i]), t1)
        for led in np.nonzero(timeline.lit[i] & ~requested)[0]:
            found.append(Ghost(int(led), start, end - start))
    return found


@dataclass(frozen=True)
class RefreshTiming:
    phase_starts_ns: np.ndarray   # every decoder enable (E3 rising edge)
    phase_period_ns: float        # median
    refresh_period_ns: float      # median time between starts of the same phase
    phase_jitter_ns: float        # max |period - median| over phases

    @property
    def refresh_hz(self) -> float:
        return NS_PER_S / self.refresh_period_ns


def refresh_timing(enable_edges: Sequence[tuple[int, int]], phases: int) -> RefreshTiming:
    """From the (t_ns, level) trace of the decoder's E3 input: each rising edge starts a phase."""
    starts = np.array([t for t, level in enable_edges if level], dtype=np.int64)
    if len(starts) < phases + 2:
        raise ValueError(f"only {len(starts)} phase starts: run at least two refreshes")
    periods = np.diff(starts)
    median = float(np.median(periods))
    refresh = float(np.median(starts[phases:] - starts[:-phases]))
    return RefreshTiming(starts, median, refresh, float(np.max(np.abs(periods - median))))


def displayed_frame(timeline: Timeline, refresh_starts_ns: Sequence[int]) -> np.ndarray:
    """LEDs lit at least once in every refresh period [start_i, start_{i+1})."""
    shown = np.ones(timeline.lit.shape[1], dtype=bool)
    for t0, t1 in zip(refresh_starts_ns[:-1], refresh_starts_ns[1:], strict=True):
        shown &= timeline.lit_ever(int(t0), int(t1))
    return shown
