"""Reference search strategies: the exact frame sequence each one shows and what it decodes.

A strategy is a small state machine: :meth:`Strategy.next_frame` gives the pattern to light,
:meth:`Strategy.feed` takes the per-sensor bits the robot reported for it (True = "saw light"), and
:attr:`Strategy.outcome` is the result once :meth:`next_frame` returns None. The same object can be
driven by device observations or, through :meth:`Strategy.run`, by the ideal response model.

Every pattern is a set of rows x a set of columns (:class:`Pattern`): that is all the matrix wiring can
show in one refresh (a row is lit in a column iff its anode latch bit and its column sink are on).

Response models (what an LDR reports for a frame):

- :func:`or_response` — ideal, thresholded OR: a sensor reports light iff the frame lights at least
  one LED of its visible set (the LEDs that would trip it alone);
- :func:`summed_response` — a real LDR sums the light of every lit LED, so it can trip on a frame
  lighting many LEDs none of which it sees alone.

Strategies (``STRATEGIES``):

- ``paper``: the modified binary search of section 2.3 (OR over all sensors);
- ``raster``: one LED at a time (rows * cols frames);
- ``line``: each row, then each column (rows + cols frames);
- ``gray``: Gray-coded column bits, each followed by its complement, then rows (4 log2 G frames),
  decoded per sensor with bits 1 / 0 / mixed;
- ``gray_min``: one all-on frame, then the column and row Gray bits without complements
  (2 log2 G + 1 frames).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Generator, Iterable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import ClassVar, NamedTuple

import numpy as np

from .geometry import Grid

__all__ = [
    "MIXED",
    "STRATEGIES",
    "GraySearch",
    "GrayMinSearch",
    "LineScan",
    "Outcome",
    "PaperSearch",
    "Pattern",
    "RasterScan",
    "Response",
    "ScanResult",
    "SensorReport",
    "SearchOrder",
    "Split",
    "Strategy",
    "as_pattern",
    "gray_code",
    "gray_decode",
    "gray_report",
    "make_strategy",
    "or_response",
    "report_of_set",
    "run",
    "summed_response",
]


# ------------------------------------------------------------------------------------ patterns


@dataclass(frozen=True)
class Pattern:
    """One frame: the LEDs in ``rows`` x ``cols`` are lit."""

    rows: frozenset[int]
    cols: frozenset[int]

    @classmethod
    def of(cls, rows: Iterable[int], cols: Iterable[int]) -> Pattern:
        return cls(frozenset(rows), frozenset(cols))

    def mask(self, grid: Grid) -> np.ndarray:
        """Lit LEDs as a bool array of shape (rows, cols)."""
        row_on = np.zeros(grid.rows, dtype=bool)
        col_on = np.zeros(grid.cols, dtype=bool)
        row_on[list(self.rows)] = True
        col_on[list(self.cols)] = True
        return np.outer(row_on, col_on)

    def bits(self, grid: Grid) -> int:
        """Lit LEDs as an integer with bit ``row * cols + col`` set (a 256-bit mask on 16 x 16)."""
        row_bits = sum(1 << col for col in self.cols)
        return sum(row_bits << (row * grid.cols) for row in self.rows)

    def leds(self, grid: Grid) -> frozenset[int]:
        return frozenset(grid.index(r, c) for r in self.rows for c in self.cols)


def as_pattern(mask: np.ndarray) -> Pattern | None:
    """The pattern a (rows, cols) bool mask shows, or None if it is no set of rows x set of columns (the
    matrix wiring cannot show it in one refresh)."""
    mask = np.asarray(mask, dtype=bool)
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    product = np.zeros_like(mask)
    product[np.ix_(rows, cols)] = True
    return Pattern.of(rows.tolist(), cols.tolist()) if np.array_equal(product, mask) else None


# ------------------------------------------------------------------------------------ responses

# A response model: the per-sensor bits (True = saw light) the robot reports for a frame.
Response = Callable[[Pattern], np.ndarray]


def or_response(visible: Sequence[Iterable[int]], grid: Grid) -> Response:
    """Ideal thresholded-OR model: sensor k reports light iff the frame lights an LED of ``visible[k]``."""
    masks = [sum(1 << led for led in leds) for leds in visible]

    def respond(pattern: Pattern) -> np.ndarray:
        lit = pattern.bits(grid)
        return np.array([(lit & mask) != 0 for mask in masks], dtype=bool)

    return respond


def summed_response(lux: np.ndarray, threshold_lux: float, grid: Grid, ambient_lux: float = 0.0) -> Response:
    """Summing model: sensor k reports light iff ambient plus the sum over lit LEDs of ``lux[k, led]``
    reaches the threshold (``lux``: (N sensors, rows * cols) lux of each LED alone)."""
    lux = np.asarray(lux, dtype=float)

    def respond(pattern: Pattern) -> np.ndarray:
        return ambient_lux + lux @ pattern.mask(grid).ravel() >= threshold_lux

    return respond


# ------------------------------------------------------------------------------------ strategies


class Outcome(NamedTuple):
    """What a strategy decoded.

    ``per_sensor[k]``: the LEDs the strategy attributes to sensor k (its visible set, or the set of
    LEDs consistent with its readings, or a single decoded LED); ``labelled``: the paper-style result,
    LEDs labelled one with no attribution to sensors.
    """

    per_sensor: tuple[frozenset[int], ...]
    labelled: frozenset[int]


class ScanResult(NamedTuple):
    frames: tuple[Pattern, ...]
    per_sensor: tuple[frozenset[int], ...]
    labelled: frozenset[int]


# A search body: yields patterns, is sent each pattern's per-sensor bits, returns the outcome.
Search = Generator[Pattern, np.ndarray, Outcome]


@dataclass
class Strategy:
    """Base of the strategies: drives the generator returned by :meth:`_search`."""

    grid: Grid
    sensor_count: int
    name: ClassVar[str] = ""
    frames: list[Pattern] = field(default_factory=list, init=False)
    _outcome: Outcome | None = field(default=None, init=False)
    _pending: Pattern | None = field(default=None, init=False)
    _body: Search | None = field(default=None, init=False, repr=False)

    def _search(self) -> Search:
        raise NotImplementedError

    def next_frame(self) -> Pattern | None:
        """The pattern to light next (the same one until :meth:`feed`), or None when the search is over."""
        if self._body is None:
            self._body = self._search()
            self._advance(None)
        return self._pending

    def feed(self, bits: Sequence[bool] | np.ndarray) -> None:
        """The per-sensor bits reported for the pattern :meth:`next_frame` returned."""
        if self.next_frame() is None:
            raise RuntimeError(f"the {self.name} search is over; it takes no more observations")
        bits = np.asarray(bits, dtype=bool)
        if bits.shape != (self.sensor_count,):
            raise ValueError(f"expected {self.sensor_count} sensor bits, got shape {bits.shape}")
        self._advance(bits)

    def _advance(self, bits: np.ndarray | None) -> None:
        assert self._body is not None
        try:
            pattern = next(self._body) if bits is None else self._body.send(bits)
        except StopIteration as stop:
            self._pending, self._outcome = None, stop.value
            return
        assert pattern.rows and pattern.cols, f"{self.name} made a dark frame"
        assert all(0 <= r < self.grid.rows for r in pattern.rows), pattern
        assert all(0 <= c < self.grid.cols for c in pattern.cols), pattern
        self._pending = pattern
        self.frames.append(pattern)

    @property
    def done(self) -> bool:
        return self.next_frame() is None

    @property
    def outcome(self) -> Outcome:
        if not self.done:
            raise RuntimeError(f"the {self.name} search is still running ({len(self.frames)} frames so far)")
        assert self._outcome is not None
        return self._outcome

    def drive(self, respond: Response) -> ScanResult:
        """Run the search to its end with ``respond`` answering every frame."""
        while (pattern := self.next_frame()) is not None:
            self.feed(respond(pattern))
        return ScanResult(tuple(self.frames), self.outcome.per_sensor, self.outcome.labelled)

    def run(self, visible: Sequence[Iterable[int]]) -> ScanResult:
        """Run the search against the ideal OR model of per-sensor visible sets."""
        if len(visible) != self.sensor_count:
            raise ValueError(f"expected {self.sensor_count} visible sets, got {len(visible)}")
        return self.drive(or_response(visible, self.grid))

    # helpers for the bodies
    @property
    def _all_rows(self) -> range:
        return range(self.grid.rows)

    @property
    def _all_cols(self) -> range:
        return range(self.grid.cols)

    def _empty(self) -> list[set[int]]:
        return [set() for _ in range(self.sensor_count)]

    def _product(self, rows: Iterable[int], cols: Iterable[int]) -> set[int]:
        return {self.grid.index(r, c) for r in rows for c in cols}


def _outcome(per_sensor: Sequence[Iterable[int]], labelled: Iterable[int] | None = None) -> Outcome:
    sets = tuple(frozenset(leds) for leds in per_sensor)
    return Outcome(sets, frozenset().union(*sets) if labelled is None else frozenset(labelled))


class Split(Enum):
    """How the paper's search divides a group of n items "into two subgroups" (section 2.3 step a). The
    paper does not say; for even n both rules halve it exactly."""

    LOWER_LARGER = "lower-larger"  # the lower-index half gets the extra item: ceil(n/2), floor(n/2)
    UPPER_LARGER = "upper-larger"  # floor(n/2), ceil(n/2)

    def __call__(self, group: Sequence[int]) -> tuple[Sequence[int], Sequence[int]]:
        half = (len(group) + 1) // 2 if self is Split.LOWER_LARGER else len(group) // 2
        return group[:half], group[half:]


class SearchOrder(Enum):
    """In which order the paper's search descends into labelled subgroups. Both light the two halves of a
    group in consecutive frames (lower first); the set of frames does not depend on the order."""

    DEPTH_FIRST = "depth-first"  # finish the lower labelled subgroup before the upper one
    BREADTH_FIRST = "breadth-first"  # level by level, lower to upper


@dataclass
class PaperSearch(Strategy):
    """The modified binary search exactly as section 2.3 describes it.

    1. Columns: divide the group of columns into two subgroups, light each (all rows) in its own frame;
       a subgroup is labelled one if *any* sensor sees light (OR over all sensors); repeat on every
       subgroup labelled one until the subgroups are single columns.
    2. Rows: for each labelled column in increasing order, halve its rows the same way (frames light a
       set of rows in that one column) down to single LEDs.
    3. The outcome is the set of labelled LEDs.

    Choices the paper leaves open, named here: a group of odd size is divided by ``split`` (default
    ``Split.LOWER_LARGER``: the lower-index half gets the extra item, 5 -> 3 + 2); the two halves of a
    group are lit in consecutive frames, lower first, and labelled halves are then searched in
    ``order`` (default depth-first, lower first). The set of frames depends on ``split`` only.

    The paper never tests the whole group, only its two halves, so on a power-of-two grid one lit LED
    alone costs 2 log2(cols) + 2 log2(rows) frames, and a search where every LED is labelled costs
    (2 cols - 2) + cols (2 rows - 2) frames (2 G^2 - 2 on G x G).

    The paper does not attribute the labelled LEDs to sensors. ``per_sensor`` is what logging the
    per-LDR bits of the deepest frames (each lights a single labelled LED) would give: sensor k's
    visible set, exactly, under the OR model.
    """

    name: ClassVar[str] = "paper"
    split: Split = Split.LOWER_LARGER
    order: SearchOrder = SearchOrder.DEPTH_FIRST

    def _search(self) -> Search:
        all_rows = self._all_rows
        columns = yield from self._halve(self._all_cols, lambda cols: Pattern.of(all_rows, cols))
        per_sensor = self._empty()
        labelled: list[int] = []
        for col, _ in columns:
            rows = yield from self._halve(all_rows, lambda rows, col=col: Pattern.of(rows, (col,)))
            for row, bits in rows:
                led = self.grid.index(row, col)
                labelled.append(led)
                for k in np.flatnonzero(bits):
                    per_sensor[k].add(led)
        return _outcome(per_sensor, labelled)

    def _halve(
        self, items: Sequence[int], pattern_of: Callable[[Sequence[int]], Pattern]
    ) -> Generator[Pattern, np.ndarray, list[tuple[int, np.ndarray]]]:
        """Labelled single items of ``items`` (sorted), each with the per-sensor bits of its own frame."""
        found: list[tuple[int, np.ndarray]] = []
        work: deque[Sequence[int]] = deque([items])
        while work:
            group = work.popleft() if self.order is SearchOrder.BREADTH_FIRST else work.pop()
            # A lone item at the top (a one-column grid) cannot be divided: it is lit on its own.
            subgroups = self.split(group) if len(group) > 1 else (group,)
            labelled = []
            for sub in subgroups:
                bits = yield pattern_of(sub)
                if not bits.any():
                    continue
                if len(sub) == 1:
                    found.append((sub[0], bits))
                else:
                    labelled.append(sub)
            # depth-first pops from the end: push the upper subgroup first so the lower one is next
            work.extend(labelled if self.order is SearchOrder.BREADTH_FIRST else reversed(labelled))
        return sorted(found, key=lambda item: item[0])


@dataclass
class RasterScan(Strategy):
    """One LED at a time, in index order: per sensor, its visible set exactly."""

    name: ClassVar[str] = "raster"

    def _search(self) -> Search:
        per_sensor = self._empty()
        for row in self._all_rows:
            for col in self._all_cols:
                bits = yield Pattern.of((row,), (col,))
                for k in np.flatnonzero(bits):
                    per_sensor[k].add(self.grid.index(row, col))
        return _outcome(per_sensor)


@dataclass
class LineScan(Strategy):
    """Each row (all columns), then each column (all rows). Per sensor: the rows it saw x the columns it
    saw, a superset of its visible set (equal when that is one LED or a rectangle)."""

    name: ClassVar[str] = "line"

    def _search(self) -> Search:
        seen_rows, seen_cols = self._empty(), self._empty()
        for row in self._all_rows:
            bits = yield Pattern.of((row,), self._all_cols)
            for k in np.flatnonzero(bits):
                seen_rows[k].add(row)
        for col in self._all_cols:
            bits = yield Pattern.of(self._all_rows, (col,))
            for k in np.flatnonzero(bits):
                seen_cols[k].add(col)
        return _outcome([self._product(r, c) for r, c in zip(seen_rows, seen_cols, strict=True)])


def gray_code(value: int) -> int:
    return value ^ (value >> 1)


def gray_decode(code: int) -> int:
    value = 0
    while code:
        value ^= code
        code >>= 1
    return value


def _bit_count(size: int) -> int:
    """Gray bits needed to number ``size`` items."""
    return (size - 1).bit_length()


# A per-sensor reading of one coded bit: 1, 0, MIXED (lit in the frame and in its complement: the sensor
# sees LEDs on both sides of an edge of that bit) or None (lit in neither: no information).
MIXED = "mixed"
Trit = int | str | None


@dataclass
class GraySearch(Strategy):
    """Gray-coded patterns with complements: for each Gray bit b of the column index (most significant
    first), light the columns whose Gray code has bit b set, then the other columns; then the same for
    rows. 2 (bits(cols) + bits(rows)) frames: 4 log2 G on G x G.

    Per sensor and bit: 1 if lit in the frame and not in its complement, 0 if the reverse, MIXED if both
    (the sensor sees LEDs on both sides of an edge of that bit), None if neither (no information; only a
    summing LDR can do that). A sensor dark in every frame sees nothing. Otherwise its decoded set is
    every LED whose column and row Gray codes agree with all its 0/1 bits (MIXED and None bits are
    free): neighbouring Gray codewords differ in one bit, so a sensor that sees two neighbouring columns
    decodes to exactly those two; one that sees three decodes to the four-column block around them.
    ``readings[k]`` keeps sensor k's (column trits, row trits), most significant bit first.
    """

    name: ClassVar[str] = "gray"
    complements: ClassVar[bool] = True
    readings: list[tuple[tuple[Trit, ...], tuple[Trit, ...]]] = field(default_factory=list, init=False)

    def _search(self) -> Search:
        all_rows, all_cols = self._all_rows, self._all_cols
        anything = None
        if not self.complements or _bit_count(len(all_rows)) + _bit_count(len(all_cols)) == 0:
            anything = yield Pattern.of(all_rows, all_cols)
        cols_lit = yield from self._axis(all_cols, lambda cols: Pattern.of(all_rows, cols))
        rows_lit = yield from self._axis(all_rows, lambda rows: Pattern.of(rows, all_cols))
        if anything is None:  # with complements every LED is lit in one frame of each pair
            anything = cols_lit.any(axis=(1, 2)) | rows_lit.any(axis=(1, 2))
        per_sensor = self._empty()
        for k in range(self.sensor_count):
            col_trits, row_trits = self._trits(cols_lit[k]), self._trits(rows_lit[k])
            self.readings.append((col_trits, row_trits))
            if anything[k]:
                rows, cols = _consistent(row_trits, all_rows), _consistent(col_trits, all_cols)
                per_sensor[k] = self._product(rows, cols)
        return _outcome(per_sensor)

    def _axis(
        self, items: range, pattern_of: Callable[[Iterable[int]], Pattern]
    ) -> Generator[Pattern, np.ndarray, np.ndarray]:
        """Per sensor, bit (most significant first) and frame (the bit's, then its complement's): lit?"""
        bits = _bit_count(len(items))
        lit = np.zeros((self.sensor_count, bits, 2 if self.complements else 1), dtype=bool)
        for position, bit in enumerate(reversed(range(bits))):
            on = [i for i in items if gray_code(i) >> bit & 1]
            sides = (on, [i for i in items if not gray_code(i) >> bit & 1]) if self.complements else (on,)
            for side, members in enumerate(sides):
                lit[:, position, side] = yield pattern_of(members)
        return lit

    def _trits(self, lit: np.ndarray) -> tuple[Trit, ...]:
        if not self.complements:  # the all-on frame said the sensor sees light: dark means 0
            return tuple(int(on) for (on,) in lit)
        return tuple(_TRITS[bool(on), bool(off)] for on, off in lit)


@dataclass
class GrayMinSearch(GraySearch):
    """Gray-coded patterns without complements: one all-on frame (tells "nothing" from "column 0 and
    row 0"), then one frame per Gray bit of the columns and of the rows: 2 log2 G + 1 frames. Decoded per
    sensor to a single LED: the OR of neighbouring Gray codewords is one of them, so this is exact while
    a sensor sees at most two neighbouring columns (rows); a code beyond the grid decodes to nothing."""

    name: ClassVar[str] = "gray_min"
    complements: ClassVar[bool] = False


# (lit in the bit's frame, lit in its complement) -> trit
_TRITS: dict[tuple[bool, bool], Trit] = {
    (True, False): 1,
    (False, True): 0,
    (True, True): MIXED,
    (False, False): None,
}


def _consistent(trits: Sequence[Trit], items: range) -> list[int]:
    """The items whose Gray code agrees with every 0/1 trit (most significant first)."""
    mask = value = 0
    for position, trit in enumerate(trits):
        bit = 1 << (len(trits) - 1 - position)
        if trit in (0, 1):
            mask |= bit
            value |= bit if trit == 1 else 0
    return [i for i in items if gray_code(i) & mask == value]


STRATEGIES: dict[str, type[Strategy]] = {
    cls.name: cls for cls in (PaperSearch, RasterScan, LineScan, GraySearch, GrayMinSearch)
}


def make_strategy(name: str, grid: Grid, sensor_count: int, **options: object) -> Strategy:
    """A fresh strategy by name (``STRATEGIES``); options go to its constructor (e.g. ``split``)."""
    if name not in STRATEGIES:
        raise ValueError(f"unknown strategy {name!r} (known: {', '.join(STRATEGIES)})")
    return STRATEGIES[name](grid, sensor_count, **options)  # type: ignore[arg-type]


def run(name: str, grid: Grid, visible: Sequence[Iterable[int]], **options: object) -> ScanResult:
    """Run strategy ``name`` against the ideal OR model of per-sensor visible sets."""
    return make_strategy(name, grid, len(visible), **options).run(visible)


# ------------------------------------------------------------------------------------ per-sensor reports


class SensorReport(NamedTuple):
    """One sensor's result as the scanner reports it (an ``SNS`` line, firmware/scanner/search.h):
    ``status`` none / found (one LED) / multiple (several, or a Gray boundary) / ambiguous; ``led`` the
    lowest-index LED, ``count`` the LEDs, ``centroid`` their mean (x, y) -- None unless found or multiple."""

    status: str
    led: int | None = None
    count: int = 0
    centroid: tuple[float, float] | None = None


def report_of_set(leds: Iterable[int], grid: Grid) -> SensorReport:
    """The report for a sensor whose LEDs are known one by one (paper, raster)."""
    leds = sorted(leds)
    if not leds:
        return SensorReport("none")
    xy = grid.led_positions()[leds].mean(axis=0)
    status = "found" if len(leds) == 1 else "multiple"
    return SensorReport(status, leds[0], len(leds), (float(xy[0]), float(xy[1])))


def _gray_axis(trits: Sequence[Trit], items: range) -> list[int] | str:
    """One axis of a Gray reading: "none" (no bit seen), "ambiguous", or the one index or the two
    neighbouring indices it decodes to. A bit seen in neither frame while others were seen cannot be
    decoded; two or more mixed bits, or one whose two candidates are not neighbours, neither."""
    if all(t is None for t in trits):
        return "none"
    if any(t is None for t in trits):
        return "ambiguous"
    candidates = _consistent(trits, items)
    mixed = sum(1 for t in trits if t == MIXED)
    if mixed == 0 and len(candidates) == 1:
        return candidates
    if mixed == 1 and len(candidates) == 2 and candidates[1] - candidates[0] == 1:
        return candidates
    return "ambiguous"


def gray_report(col_trits: Sequence[Trit], row_trits: Sequence[Trit], grid: Grid) -> SensorReport:
    """The report for a sensor of :class:`GraySearch` from its trits (``readings[k]``): the box of the
    decoded column(s) x row(s) -- a boundary between two neighbours counts both -- or none / ambiguous.
    A sensor dark in every frame saw nothing; one that saw light on one axis only is ambiguous."""
    cols, rows = _gray_axis(col_trits, range(grid.cols)), _gray_axis(row_trits, range(grid.rows))
    if cols == "none" and rows == "none":
        return SensorReport("none")
    if isinstance(cols, str) or isinstance(rows, str):
        return SensorReport("ambiguous")
    box = [grid.index(r, c) for r in rows for c in cols]
    report = report_of_set(box, grid)
    return report._replace(status="found" if len(box) == 1 else "multiple")
