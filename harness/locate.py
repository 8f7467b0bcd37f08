"""One fix through the host protocol: send ``LOC``, parse its reply (firmware/scanner/locate.h).

:func:`locate` works on any :class:`~ledloc.client.ScannerClient` (emulated or a real UNO): it bounds the
wait by the strategy's worst case from the board file, and returns a :class:`Fix` whether the scanner
localized or not (``status`` says which; a failed fix has no position).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .board import Board
from .client import ProtocolError, Reply, ScannerClient

STRATEGIES = ("paper", "gray", "raster")
ESTIMATORS = ("circle3", "two-points", "rigid-fit")
DEFAULT_STRATEGY = "gray"
DEFAULT_ESTIMATOR = "rigid-fit"
PAPER_ESTIMATOR = "circle3"  # the paper's own pipeline: LOC paper without an estimator

US_PER_S = 1e6
MS_PER_S = 1e3
OK = "ok"


def default_estimator(strategy: str) -> str:
    """What LOC uses without an estimator word (firmware/scanner/locate.h)."""
    return PAPER_ESTIMATOR if strategy == "paper" else DEFAULT_ESTIMATOR


def worst_case_frames(strategy: str, rows: int, cols: int) -> int:
    """The strategy's most frames for a grid (firmware/scanner/search.h)."""
    if strategy == "paper":  # a full halving tree over every column, then over every column's rows
        return 2 * (cols - 1) + cols * 2 * (rows - 1)
    if strategy == "gray":
        return 2 * math.ceil(math.log2(cols)) + 2 * math.ceil(math.log2(rows))
    if strategy == "raster":
        return rows * cols
    raise ValueError(f"unknown strategy {strategy!r} (known: {', '.join(STRATEGIES)})")


# A LOC re-calibrates a robot that has reset at most this often (firmware/scanner/recalibrate.h
# RECAL_MAX) before it gives up with ERR ROBOT resets.
ROBOT_RECOVERIES_MAX = 2


def recovery_budget_s(board: Board, strategy: str, frame_hold_s: float, recoveries: int) -> float:
    """The longest a LOC may take with this many robot re-calibrations: a whole scan before each, and
    each recovery's dark settling (ledloc.reference.optics.Model.dark_settle_s) and CAL exchange."""
    from .reference.optics import Model

    exchange_s = board.radio.request_attempts * board.radio.reply_timeout_ms / MS_PER_S
    settle_s = Model.from_board(board).dark_settle_s() + 2 / board.matrix.refresh_hz
    scan_s = answer_budget_s(board, strategy, frame_hold_s)
    return (recoveries + 1) * scan_s + recoveries * (settle_s + exchange_s)


def answer_budget_s(board: Board, strategy: str, frame_hold_s: float) -> float:
    """The longest a LOC may take on this board: every frame held, one refresh to show it, and its
    sample exchange at the radio's full retry budget; plus the host reply budget for the rest."""
    frames = worst_case_frames(strategy, board.matrix.rows, board.matrix.cols)
    refresh_s = 1 / board.matrix.refresh_hz
    exchange_s = board.radio.request_attempts * board.radio.reply_timeout_ms / MS_PER_S
    return frames * (frame_hold_s + refresh_s + exchange_s) + board.timing.host_reply_budget_ms / MS_PER_S


@dataclass(frozen=True)
class Frame:
    """One traced frame: its number, the LDRs that saw light (bit k = LDR k), the LEDs lit."""

    number: int
    bits: int
    leds: frozenset[int]

    def lit(self, k: int) -> bool:
        return bool(self.bits >> k & 1)


@dataclass(frozen=True)
class Sensor:
    """One LDR's detection (an ``SNS`` line)."""

    index: int
    status: str  # none, found, multiple, ambiguous
    led: tuple[int, int] | None  # (row, col): the one LED, or the lowest-index one
    count: int
    point: tuple[float, float] | None  # (x, y) pitches: what the estimator was given

    @property
    def detected(self) -> bool:
        return self.status in ("found", "multiple")


@dataclass(frozen=True)
class Fix:
    """A whole LOC reply."""

    strategy: str
    estimator: str
    status: str  # "ok", or why there is no fix (estimate.h reasons, search-*, radio no-reply/dead)
    sensors: tuple[Sensor, ...]
    frames: tuple[Frame, ...]  # only with trace
    x: float | None = None
    y: float | None = None
    heading_deg: float | None = None
    residual: float | None = None
    frame_count: int | None = None
    retries: int | None = None
    scan_us: int | None = None
    hold_us: int | None = None
    show_us: int | None = None
    radio_us: int | None = None
    used: int = 0
    point_rule: str | None = None
    recal: int = 0  # robot re-calibrations inside this LOC (scanner/recalibrate.h)
    terminal: str = ""

    @property
    def ok(self) -> bool:
        return self.status == OK


def _pattern(hex_digits: str) -> frozenset[int]:
    """SHOW BITS hex: digit i covers LEDs 4i (its MSB) .. 4i + 3."""
    leds = set()
    for i, digit in enumerate(hex_digits):
        value = int(digit, 16)
        leds.update(4 * i + j for j in range(4) if value >> (3 - j) & 1)
    return frozenset(leds)


def _fields(line: str) -> dict[str, str]:
    return dict(word.split("=", 1) for word in line.split() if "=" in word)


def _sensor(line: str) -> Sensor:
    f = _fields(line)
    led = tuple(int(v) for v in f["led"].split(",")) if "led" in f else None
    point = (float(f["x"]), float(f["y"])) if "x" in f else None
    return Sensor(int(f["i"]), f["st"], led, int(f.get("n", 0)), point)  # type: ignore[arg-type]


def parse_fix(reply: Reply, strategy: str, estimator: str) -> Fix:
    """The Fix of a LOC reply; ProtocolError if a line is not what locate.h promises."""
    try:
        frames = tuple(Frame(int(f["n"]), int(f["bits"], 16), _pattern(f["leds"]))
                       for f in (_fields(line) for line in reply.lines if line.startswith("FRM ")))
        sensors = tuple(_sensor(line) for line in reply.lines if line.startswith("SNS "))
    except (KeyError, ValueError) as exc:
        raise ProtocolError(f"malformed LOC line ({exc}): {reply.lines}") from None
    if not reply.ok:
        return Fix(strategy, estimator, reply.error_reason or "", sensors, frames, terminal=reply.terminal)
    f = reply.fields
    try:
        return Fix(
            strategy=f["strat"], estimator=f["est"], status=OK, sensors=sensors, frames=frames,
            x=float(f["x"]), y=float(f["y"]),
            heading_deg=None if f["th"] == "-" else float(f["th"]),
            residual=float(f["res"]), frame_count=int(f["frames"]), retries=int(f["retries"]),
            scan_us=int(f["t_us"]), hold_us=int(f["hold_us"]), show_us=int(f["show_us"]),
            radio_us=int(f["radio_us"]), used=int(f["used"], 16), point_rule=f["pt"], recal=int(f["recal"]),
            terminal=reply.terminal)
    except (KeyError, ValueError) as exc:
        raise ProtocolError(f"malformed OK LOC line ({exc}): {reply.terminal}") from None


def locate(client: ScannerClient, board: Board, strategy: str = DEFAULT_STRATEGY,
           estimator: str | None = None,
           trace: bool = False, frame_hold_s: float | None = None, recoveries: int = 0) -> Fix:
    """One fix. The wait is bounded by :func:`answer_budget_s` (frame_hold_s: the scanner's frame hold,
    default the board model's, :func:`ledloc.reference.optics.Model.frame_hold_s`), or with
    `recoveries` robot re-calibrations allowed, by :func:`recovery_budget_s`."""
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r} (known: {', '.join(STRATEGIES)})")
    if estimator is not None and estimator not in ESTIMATORS:
        raise ValueError(f"unknown estimator {estimator!r} (known: {', '.join(ESTIMATORS)})")
    if frame_hold_s is None:
        from .reference.optics import Model

        frame_hold_s = Model.from_board(board).frame_hold_s()
    words = ["LOC", strategy] + ([estimator] if estimator else []) + (["TRACE"] if trace else [])
    budget = recovery_budget_s(board, strategy, frame_hold_s, recoveries)
    reply = client.command(" ".join(words), timeout=budget)
    return parse_fix(reply, strategy, estimator or default_estimator(strategy))
