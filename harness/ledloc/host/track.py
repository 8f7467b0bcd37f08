"""The robot followed while it moves: ``TRACK n`` through the host protocol (firmware/scanner/track.h).

``TRACK n`` shows n tracking frames and answers one ``TRK`` line per frame (docs/host-protocol.md
"TRACK"). A robot without a track (the first TRACK after boot, or after a ``lost`` line) is first fixed
cold, as a GOTO round fixes it: its ``SNS``/``FLT`` lines, then a ``FIX`` line with the OK LOC line's
fields, none of which count in n. :func:`track` works on any :class:`~ledloc.host.client.ScannerClient`,
bounds the wait by the board's worst case (:func:`track_budget_s`) and returns a :class:`Track` with
every line, whether the command ended OK or not.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from ledloc.board import firmware
from ledloc.board.description import Board
from ledloc.host.client import ProtocolError, Reply, ScannerClient
from ledloc.host.locate import (
    DEFAULT_ESTIMATOR,
    DEFAULT_STRATEGY,
    FIX_EXCHANGES_MAX,
    MS_PER_S,
    OK,
    Fix,
    answer_budget_s,
    parse_fix,
)

TRACK_H = "firmware/scanner/track.h"
#: What a TRK line's ``st`` may say (docs/host-protocol.md "TRACK").
STATUSES = ("fix", "check", "warm", "lost")
FIX, CHECK, WARM, LOST = STATUSES
TRK_KEYS = ("st", "x", "y", "th", "used", "plane", "age_us")
FULL_TURN_DEG = 360.0
U32_MAX = 0xFFFF_FFFF
USED_HEX_DIGITS = 2  # used: bit k = LDR k of the eight


@functools.cache
def lines_max() -> int:
    """The most TRK lines one TRACK takes (track.h's TRACK_LINES_MAX)."""
    return firmware.define(TRACK_H, "TRACK_LINES_MAX")


@dataclass(frozen=True)
class TrackLine:
    """One ``TRK`` line: the robot's pose in LED pitches (x along the columns from LED (0, 0), y along
    the rows) and degrees [0, 360) counter-clockwise from +x, as LOC's, for the instant its LDRs were
    sampled: `age_us` before the line's first byte was written."""

    #: ``fix`` (a new estimate from the tracking frames), ``check`` (the previous one moved on by the
    #: odometry and confirmed by a check frame), ``warm`` (moved on by the odometry only: not a
    #: measurement), ``lost`` (the last prediction; a cold fix follows before the next line).
    status: str
    x: float
    y: float
    heading_deg: float
    #: Bit k set: LDR k's point was used by the fit.
    used: int
    #: Which tracking pattern the frame showed.
    plane: int
    #: Microseconds from the LDRs' sample to the line's first byte.
    age_us: int
    #: The line's index in the reply (Reply.lines), to find when it was sent.
    line_index: int
    #: The cold fix right before this line (the first line of a track), else None.
    cold_fix: Fix | None = None

    @property
    def measured(self) -> bool:
        """Whether the pose is a measurement (``fix`` or ``check``), not a prediction."""
        return self.status in (FIX, CHECK)


@dataclass(frozen=True)
class Track:
    """A whole TRACK reply: every TRK line, the cold fixes among them, and the terminal line."""

    #: ``"ok"``, or the ERR line's code and reason (``RADIO no-reply``, ``NOFIX collinear``, ...).
    status: str
    lines: tuple[TrackLine, ...]
    #: Every cold fix of the reply, in order; a failed one (its ERR ended the command) is the last.
    cold_fixes: tuple[Fix, ...]
    #: The OK line's ``n`` and ``lost``; None without an OK line.
    n: int | None
    lost: int | None
    terminal: str

    @property
    def ok(self) -> bool:
        return self.status == OK


def _trk(line: str, index: int, cold_fix: Fix | None) -> TrackLine:
    words = line.split()[1:]
    fields = dict(word.split("=", 1) for word in words if "=" in word)
    if len(fields) != len(words) or set(fields) != set(TRK_KEYS):
        raise ProtocolError(f"malformed TRK line (want exactly {', '.join(TRK_KEYS)}): {line!r}")
    try:
        parsed = TrackLine(fields["st"], float(fields["x"]), float(fields["y"]), float(fields["th"]),
                           int(fields["used"], 16), int(fields["plane"]), int(fields["age_us"]), index,
                           cold_fix)
    except ValueError as exc:
        raise ProtocolError(f"malformed TRK line ({exc}): {line!r}") from None
    problems = [what for what, bad in (
        (f"st not one of {', '.join(STATUSES)}", parsed.status not in STATUSES),
        ("x or y not finite", not (math.isfinite(parsed.x) and math.isfinite(parsed.y))),
        ("th outside [0, 360)", not 0.0 <= parsed.heading_deg < FULL_TURN_DEG),
        ("used not two hex digits", len(fields["used"]) != USED_HEX_DIGITS),
        ("plane negative", parsed.plane < 0),
        ("age_us outside 0 .. 2^32 - 1", not 0 <= parsed.age_us <= U32_MAX),
    ) if bad]
    if problems:
        raise ProtocolError(f"malformed TRK line ({'; '.join(problems)}): {line!r}")
    return parsed


def _cold_fix(reply: Reply, pending: list[str], terminal: str) -> Fix:
    return parse_fix(Reply(reply.command, (*pending, terminal)), DEFAULT_STRATEGY, DEFAULT_ESTIMATOR)


def parse_track(reply: Reply, requested: int | None = None) -> Track:
    """The Track of a TRACK reply; ProtocolError if a line is not what track.h promises, the OK line's
    counts disagree with the lines, a track goes on after ``lost`` without a cold fix, or (with
    `requested`) an OK reply has another number of TRK lines than was asked for."""
    lines: list[TrackLine] = []
    cold: list[Fix] = []
    pending: list[str] = []
    fix_before: Fix | None = None
    for index, line in enumerate(reply.lines[:-1]):
        if line.startswith("FIX "):
            fix_before = _cold_fix(reply, pending, "OK LOC " + line[len("FIX "):])
            if not fix_before.ok:
                raise ProtocolError(f"a FIX line without a position: {line!r}")
            cold.append(fix_before)
            pending = []
        elif line.startswith("TRK "):
            if pending:
                raise ProtocolError(f"SNS/FLT lines without their FIX line before {line!r}")
            if lines and lines[-1].status == LOST and fix_before is None:
                raise ProtocolError(f"a TRK line after a lost one without a cold fix between: {line!r}")
            lines.append(_trk(line, index, fix_before))
            fix_before = None
        elif line.startswith(("SNS ", "FLT ")):
            pending.append(line)
        else:
            raise ProtocolError(f"unexpected line in a TRACK reply (not SNS, FLT, FIX or TRK): {line!r}")
    if not reply.ok:
        if pending:  # the cold fix that failed: its lines, its ERR
            cold.append(_cold_fix(reply, pending, reply.terminal))
        return Track(" ".join(reply.words[1:]), tuple(lines), tuple(cold), None, None, reply.terminal)
    if pending:
        raise ProtocolError(f"SNS/FLT lines without their FIX line before {reply.terminal!r}")
    fields = reply.fields
    try:
        if reply.words[:2] != ["OK", "TRACK"]:
            raise ValueError("not OK TRACK")
        n, lost = int(fields["n"]), int(fields["lost"])
    except (KeyError, ValueError):
        raise ProtocolError(f"malformed OK TRACK line (want OK TRACK n=<lines> lost=<lines>): "
                            f"{reply.terminal!r}") from None
    counted = sum(line.status == LOST for line in lines)
    if (n, lost) != (len(lines), counted):
        raise ProtocolError(f"{reply.terminal!r} disagrees with the reply's {len(lines)} TRK lines "
                            f"({counted} lost)")
    if requested is not None and n != requested:
        raise ProtocolError(f"TRACK {requested} answered {n} TRK lines")
    return Track(OK, tuple(lines), tuple(cold), n, lost, reply.terminal)


def line_budget_s(board: Board, frame_hold_s: float) -> float:
    """The longest one TRK line may take: its frame held, one refresh to show it, its sample exchange
    and the estimate's exchanges (POINTS, ESTIMATE), each at the radio's full retry budget."""
    exchange_s = board.radio.request_attempts * board.radio.reply_timeout_ms / MS_PER_S
    return frame_hold_s + 1 / board.matrix.refresh_hz + (1 + FIX_EXCHANGES_MAX) * exchange_s


def track_budget_s(board: Board, n: int, frame_hold_s: float) -> float:
    """The longest a TRACK n may take: n lines (:func:`line_budget_s`) and a cold fix before the first
    and after each of them (each may be lost), each as :func:`ledloc.host.locate.answer_budget_s`
    bounds a fix (the host reply budget included)."""
    return n * line_budget_s(board, frame_hold_s) + (n + 1) * answer_budget_s(board, DEFAULT_STRATEGY,
                                                                               frame_hold_s)


def track(client: ScannerClient, board: Board, n: int, frame_hold_s: float | None = None) -> Track:
    """n TRK lines (1 .. TRACK_LINES_MAX; ValueError otherwise, nothing sent), the wait bounded by
    :func:`track_budget_s`."""
    if not 1 <= n <= lines_max():
        raise ValueError(f"TRACK takes 1 .. {lines_max()} lines (TRACK_LINES_MAX), not {n}")
    if frame_hold_s is None:
        from ledloc.reference.optics import Model

        frame_hold_s = Model.from_board(board).frame_hold_s()
    reply = client.command(f"TRACK {n}", timeout=track_budget_s(board, n, frame_hold_s))
    return parse_track(reply, n)
