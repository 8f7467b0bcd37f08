"""One fix through the host protocol: send ``LOC``, parse its reply (firmware/scanner/locate.h).

:func:`locate` works on any :class:`~ledloc.host.client.ScannerClient` (emulated or a real UNO): it bounds the
wait by the strategy's worst case from the board file, and returns a :class:`Fix` whether the scanner
localized or not (``status`` says which; a failed fix has no position).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ledloc.board import firmware
from ledloc.board.description import Board
from ledloc.host.client import ProtocolError, Reply, ScannerClient

# What LOC takes and does, generated from the firmware (ledloc.board.firmware), never restated here.
_FACTS = firmware.facts()
STRATEGIES: tuple[str, ...] = tuple(_FACTS["strategies"])
ESTIMATORS: tuple[str, ...] = tuple(_FACTS["estimators"])
DEFAULT_STRATEGY: str = _FACTS["default_strategy"]
DEFAULT_ESTIMATOR: str = _FACTS["default_estimator"]
PAPER_ESTIMATOR: str = _FACTS["paper_estimator"]  # the paper's own pipeline: LOC paper, no estimator
# After every search the whole floor lit, then dark; the column sinks off, then dark again, only when
# an LDR saw the dark floor lit (check.h's enum).
CHECK_FRAMES: int = _FACTS["check_frames"]
CHECK_MAX_FRAMES: int = _FACTS["check_max_frames"]
VERIFY_MAX_ITEMS: int = _FACTS["verify_max_items"]  # LEDs LOC VERIFY tests at most
FIX_EXCHANGES_MAX: int = _FACTS["fix_exchanges_max"]  # radio exchanges of the estimate (POINTS, ESTIMATE)
US_PER_S = 1e6
MS_PER_S = 1e3
OK = "ok"


def default_estimator(strategy: str) -> str:
    """What LOC uses without an estimator word (firmware/scanner/locate.h)."""
    return PAPER_ESTIMATOR if strategy == "paper" else DEFAULT_ESTIMATOR


def worst_case_frames(strategy: str, rows: int, cols: int) -> int:
    """The strategy's most frames for a grid: search.h's SEARCH_*_FRAMES (the device's hard caps;
    tests/board/test_firmware_facts.py checks these against the header's own formulas)."""
    if strategy == "paper":  # a full halving tree over every column, then over every column's rows
        return 2 * (cols - 1) + cols * 2 * (rows - 1)
    if strategy == "gray":  # two planes (a pattern and its complement) per bit of each axis
        return 2 * math.ceil(math.log2(cols)) + 2 * math.ceil(math.log2(rows))
    if strategy == "raster":
        return rows * cols
    raise ValueError(f"unknown strategy {strategy!r} (known: {', '.join(STRATEGIES)})")


# A LOC re-calibrates a robot that has reset at most this often before it gives up with ERR ROBOT resets.
ROBOT_RECOVERIES_MAX: int = _FACTS["recal_max"]


def recovery_budget_s(board: Board, strategy: str, frame_hold_s: float, recoveries: int,
                      verify: bool = False) -> float:
    """The longest a LOC may take with this many robot re-calibrations: a whole scan before each, and
    each recovery's dark settling (ledloc.reference.optics.Model.dark_settle_s) and CAL exchange;
    with VERIFY, its frames once (answer_budget_s)."""
    from ledloc.reference.optics import Model

    exchange_s = board.radio.request_attempts * board.radio.reply_timeout_ms / MS_PER_S
    settle_s = Model.from_board(board).dark_settle_s() + 2 / board.matrix.refresh_hz
    scan_s = answer_budget_s(board, strategy, frame_hold_s)
    verify_s = answer_budget_s(board, strategy, frame_hold_s, verify) - scan_s
    return (recoveries + 1) * scan_s + recoveries * (settle_s + exchange_s) + verify_s


def answer_budget_s(board: Board, strategy: str, frame_hold_s: float, verify: bool = False) -> float:
    """The longest a LOC may take on this board: every frame held (or decided by the robot, by the hold
    at the latest), one refresh to show it, and its sample exchange at the radio's full retry budget,
    plus one reply timeout (a decided frame's first attempt listens the hold and two reply timeouts,
    its retries sample: firmware/scanner/radio.c); the estimate's exchanges with the robot at the
    radio's budget; plus the host reply budget for the rest. With VERIFY, its frames (held longer: at
    most twice the frame hold, verify.h) and the settling after."""
    frames = worst_case_frames(strategy, board.matrix.rows, board.matrix.cols) + CHECK_MAX_FRAMES
    refresh_s = 1 / board.matrix.refresh_hz
    timeout_s = board.radio.reply_timeout_ms / MS_PER_S
    exchange_s = board.radio.request_attempts * timeout_s
    verify_s = (VERIFY_MAX_ITEMS + 1) * (2 * frame_hold_s + refresh_s + exchange_s) if verify else 0.0
    return (frames * (frame_hold_s + refresh_s + exchange_s + timeout_s) + FIX_EXCHANGES_MAX * exchange_s
            + verify_s + board.timing.host_reply_budget_ms / MS_PER_S)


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
class Finding:
    """What the check frames revealed about one LDR (an ``FLT`` line, firmware/scanner/check.h):
    ``blind`` (over the floor, it did not see the floor lit), ``stray-light`` (it saw light with the
    floor dark that went with the sinks off and came back: an LED that stays on); with VERIFY,
    ``dark-led`` (an LED near the LDR did not light, firmware/scanner/verify.h)."""

    index: int
    kind: str
    point: tuple[float, float] | None  # where the fix puts the LDR (pitches), when there is a fix
    led: tuple[int, int] | None = None  # dark-led: (row, col)


@dataclass(frozen=True)
class Fix:
    """A whole LOC reply (docs/host-protocol.md "LOC"): the position in LED pitches (x along the
    columns from LED (0, 0), y along the rows), each LDR's detection, the check frames' findings and
    the device's timing. Without a fix (`ok` false) only `status`, `sensors`, `frames`, `findings`
    and `terminal` are set."""

    #: The search strategy the scanner ran (``paper``, ``gray``, ``raster``: the reply's ``strat``).
    strategy: str
    #: The estimator (``circle3``, ``two-points``, ``rigid-fit``: ``est``).
    estimator: str
    #: ``"ok"``, or why there is no fix: an ``ERR NOFIX`` reason (``collinear``, ``too-few-sensors``,
    #: ...), ``search-error``/``search-capped``, ``no-reply``/``dead`` (radio), ``stray-light`` ...
    status: str
    #: One `Sensor` per LDR (the ``SNS`` lines), in LDR order.
    sensors: tuple[Sensor, ...]
    #: The search's frames (``FRM`` lines): only when LOC was asked to TRACE.
    frames: tuple[Frame, ...]
    #: The robot's centre, pitches.
    x: float | None = None
    #: The robot's centre, pitches.
    y: float | None = None
    #: The heading in degrees [0, 360), counter-clockwise from +x; None for an estimator without
    #: one (circle3).
    heading_deg: float | None = None
    #: The estimator's residual, pitches (``res``).
    residual: float | None = None
    #: The search's frames (not the check frames, not VERIFY's): ``frames``.
    frame_count: int | None = None
    #: Radio retries over the whole LOC.
    retries: int | None = None
    #: The fix's device time, µs (``t_us`` = `show_us` + `radio_us` + the arithmetic).
    scan_us: int | None = None
    #: The frame hold, µs: how long each frame is shown before the LDRs are sampled.
    hold_us: int | None = None
    #: The sum over frames of the wait for the refresh boundary plus the hold, µs.
    show_us: int | None = None
    #: The sum of the sample exchanges over the radio, µs.
    radio_us: int | None = None
    #: Bit k set: LDR k's point entered the estimate.
    used: int = 0
    #: ``led`` (each LDR's point is its LED: the paper's pipeline) or ``centroid`` (of the LEDs it saw).
    point_rule: str | None = None
    #: The LDRs' bits in the check frames: the floor lit, the floor dark[, the sinks off,
    #: dark again].
    checks: tuple[int, ...] | None = None
    #: Bit k set: the check frames found LDR k untrustworthy (its point was not used).
    faults: int = 0
    #: What the check frames (and VERIFY) found, one `Finding` per ``FLT`` line.
    findings: tuple[Finding, ...] = ()
    #: VERIFY only: LEDs tested, found dark, left untested.
    verify: tuple[int, int, int] | None = None
    #: VERIFY only: its device time, µs (not in `scan_us`).
    verify_us: int | None = None
    #: Robot re-calibrations inside this LOC (after a robot reset or risen light; at most 2).
    recal: int = 0
    #: The reply's terminal line (``OK LOC ...`` or ``ERR ...``) as received.
    terminal: str = ""

    @property
    def ok(self) -> bool:
        """Whether the scanner gave a position."""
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


def _finding(line: str) -> Finding:
    f = _fields(line)
    point = (float(f["x"]), float(f["y"])) if "x" in f else None
    led = tuple(int(v) for v in f["led"].split(",")) if "led" in f else None
    return Finding(int(f["i"]), f["kind"], point, led)  # type: ignore[arg-type]


def parse_fix(reply: Reply, strategy: str, estimator: str) -> Fix:
    """The Fix of a LOC reply; ProtocolError if a line is not what locate.h promises."""
    try:
        frames = tuple(Frame(int(f["n"]), int(f["bits"], 16), _pattern(f["leds"]))
                       for f in (_fields(line) for line in reply.lines if line.startswith("FRM ")))
        sensors = tuple(_sensor(line) for line in reply.lines if line.startswith("SNS "))
        findings = tuple(_finding(line) for line in reply.lines if line.startswith("FLT "))
    except (KeyError, ValueError) as exc:
        raise ProtocolError(f"malformed LOC line ({exc}): {reply.lines}") from None
    if not reply.ok:
        return Fix(strategy, estimator, reply.error_reason or "", sensors, frames, findings=findings,
                   terminal=reply.terminal)
    f = reply.fields
    try:
        return Fix(
            strategy=f["strat"], estimator=f["est"], status=OK, sensors=sensors, frames=frames,
            x=float(f["x"]), y=float(f["y"]),
            heading_deg=None if f["th"] == "-" else float(f["th"]),
            residual=float(f["res"]), frame_count=int(f["frames"]), retries=int(f["retries"]),
            scan_us=int(f["t_us"]), hold_us=int(f["hold_us"]), show_us=int(f["show_us"]),
            radio_us=int(f["radio_us"]), used=int(f["used"], 16), point_rule=f["pt"],
            checks=tuple(int(v, 16) for v in f["checks"].split(",")),
            faults=int(f["faults"], 16), findings=findings, recal=int(f["recal"]),
            verify=tuple(int(v) for v in f["verify"].split(",")) if "verify" in f else None,  # type: ignore[arg-type]
            verify_us=int(f["verify_us"]) if "verify_us" in f else None, terminal=reply.terminal)
    except (KeyError, ValueError) as exc:
        raise ProtocolError(f"malformed OK LOC line ({exc}): {reply.terminal}") from None


def locate(client: ScannerClient, board: Board, strategy: str = DEFAULT_STRATEGY,
           estimator: str | None = None,
           trace: bool = False, frame_hold_s: float | None = None, recoveries: int = 0,
           verify: bool = False) -> Fix:
    """One fix. The wait is bounded by :func:`answer_budget_s` (frame_hold_s: the scanner's frame hold,
    default the board model's, :func:`ledloc.reference.optics.Model.frame_hold_s`), or with
    `recoveries` robot re-calibrations allowed, by :func:`recovery_budget_s`."""
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r} (known: {', '.join(STRATEGIES)})")
    if estimator is not None and estimator not in ESTIMATORS:
        raise ValueError(f"unknown estimator {estimator!r} (known: {', '.join(ESTIMATORS)})")
    if frame_hold_s is None:
        from ledloc.reference.optics import Model

        frame_hold_s = Model.from_board(board).frame_hold_s()
    words = (["LOC", strategy] + ([estimator] if estimator else []) + (["TRACE"] if trace else [])
             + (["VERIFY"] if verify else []))
    budget = recovery_budget_s(board, strategy, frame_hold_s, recoveries, verify)
    reply = client.command(" ".join(words), timeout=budget)
    return parse_fix(reply, strategy, estimator or default_estimator(strategy))
