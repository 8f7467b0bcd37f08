"""The robot followed while it moves: ``TRACK n`` through the host protocol (firmware/scanner/track.h).

``TRACK n`` shows n frames of the tracking patterns and answers one ``TRK`` line per frame, then
``OK TRACK n=<n>`` (docs/host-protocol.md "TRACK"). The robot must hold a track — any fix with a heading
(LOC, GOTO) starts one —: without one the reply is ``ERR TRACK no-track`` before any frame; a ``lost``
line ends the command with ``ERR TRACK lost``, and the host fixes again (LOC). :func:`track` works on any
:class:`~ledloc.host.client.ScannerClient`, bounds the wait by the board's worst case
(:func:`track_budget_s`) and returns a :class:`Track` with every line, whether the command ended OK or
not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ledloc.board import firmware
from ledloc.board.description import Board
from ledloc.host.client import ProtocolError, Reply, ScannerClient
from ledloc.host.locate import MS_PER_S, OK

TRACK_H = "firmware/scanner/track.h"
RADIO_PROTO_H = "firmware/common/radio_proto.h"
LINES_MAX: int = firmware.define(TRACK_H, "TRACK_LINES_MAX")  # the most TRK lines one TRACK takes
PLANES: int = firmware.define(RADIO_PROTO_H, "RADIO_TRACK_PLANES")  # the patterns a frame may show
#: What a TRK line's ``st`` may say (docs/host-protocol.md "TRACK").
STATUSES = ("fix", "check", "warm", "lost")
FIX, CHECK, WARM, LOST = STATUSES
TRK_KEYS = ("st", "x", "y", "th", "used", "lit", "plane", "age_us")
LOST_ERR, NO_TRACK_ERR = "TRACK lost", "TRACK no-track"
FULL_TURN_DEG = 360.0
U32_MAX = 0xFFFF_FFFF
HEX8_DIGITS = 2  # used, lit: bit k = LDR k of the eight


@dataclass(frozen=True)
class TrackLine:
    """One ``TRK`` line: the robot's pose in LED pitches (x along the columns from LED (0, 0), y along
    the rows) and degrees [0, 360) counter-clockwise from +x, as LOC's, true `age_us` before the line's
    first byte was written (the robot sampled its LDRs then)."""

    #: ``fix`` (a new estimate from the code frames), ``check`` (the pose moved on by the odometry and
    #: a check frame agreeing with it), ``warm`` (moved on by the odometry alone: not a measurement),
    #: ``lost`` (the track is dropped; the prediction, never a measurement; the command ends).
    status: str
    x: float
    y: float
    heading_deg: float
    #: The LDRs in the fit (``fix``), the LDRs decided (``lost``), else 0; bit k = LDR k.
    used: int
    #: The LDRs that saw light in the frame: the device's decisions, bit k = LDR k.
    lit: int
    #: The pattern the frame showed (0 .. RADIO_TRACK_PLANES - 1).
    plane: int
    #: Microseconds from the TRACK_STEP request's send (the robot's sample) to the line's first byte.
    age_us: int
    #: The line's index in the reply (Reply.lines), to find when it was sent.
    line_index: int

    @property
    def measured(self) -> bool:
        """Whether the pose is a measurement (``fix`` or ``check``), not a prediction."""
        return self.status in (FIX, CHECK)


@dataclass(frozen=True)
class Track:
    """A whole TRACK reply: every TRK line and the terminal line."""

    #: ``"ok"``, or the ERR line's code and reason (``TRACK lost``, ``TRACK no-track``, ``RADIO
    #: no-reply``, ...).
    status: str
    lines: tuple[TrackLine, ...]
    terminal: str

    @property
    def ok(self) -> bool:
        return self.status == OK

    @property
    def needs_fix(self) -> bool:
        """The robot holds no track now (lost, or none to begin with): the host fixes again (LOC)."""
        return self.status in (LOST_ERR, NO_TRACK_ERR)


def _trk(line: str, index: int) -> TrackLine:
    words = line.split()[1:]
    fields = dict(word.split("=", 1) for word in words if "=" in word)
    if len(fields) != len(words) or set(fields) != set(TRK_KEYS):
        raise ProtocolError(f"malformed TRK line (want exactly {', '.join(TRK_KEYS)}): {line!r}")
    try:
        parsed = TrackLine(fields["st"], float(fields["x"]), float(fields["y"]), float(fields["th"]),
                           int(fields["used"], 16), int(fields["lit"], 16), int(fields["plane"]),
                           int(fields["age_us"]), index)
    except ValueError as exc:
        raise ProtocolError(f"malformed TRK line ({exc}): {line!r}") from None
    problems = [what for what, bad in (
        (f"st not one of {', '.join(STATUSES)}", parsed.status not in STATUSES),
        ("x or y not finite", not (math.isfinite(parsed.x) and math.isfinite(parsed.y))),
        ("th outside [0, 360)", not 0.0 <= parsed.heading_deg < FULL_TURN_DEG),
        ("used not two hex digits", len(fields["used"]) != HEX8_DIGITS),
        ("lit not two hex digits", len(fields["lit"]) != HEX8_DIGITS),
        (f"plane outside 0 .. {PLANES - 1}", not 0 <= parsed.plane < PLANES),
        ("age_us outside 0 .. 2^32 - 1", not 0 <= parsed.age_us <= U32_MAX),
    ) if bad]
    if problems:
        raise ProtocolError(f"malformed TRK line ({'; '.join(problems)}): {line!r}")
    return parsed


def parse_track(reply: Reply, requested: int | None = None) -> Track:
    """The Track of a TRACK reply; ProtocolError if a line is not what track.h promises: a line other
    than TRK before the terminal one, a line after a lost one, an ``ERR TRACK lost`` whose last line is
    not lost or an ``ERR TRACK no-track`` after lines, an OK line whose n is not the lines' count (nor,
    with `requested`, the count asked for)."""
    lines: list[TrackLine] = []
    for index, line in enumerate(reply.lines[:-1]):
        if not line.startswith("TRK "):
            raise ProtocolError(f"unexpected line in a TRACK reply (not TRK): {line!r}")
        if lines and lines[-1].status == LOST:
            raise ProtocolError(f"a line after a lost one (lost ends TRACK): {line!r}")
        lines.append(_trk(line, index))
    lost = bool(lines) and lines[-1].status == LOST
    if not reply.ok:
        status = " ".join(reply.words[1:])
        if (status == LOST_ERR) != lost:
            last = lines[-1].status if lines else "none"
            raise ProtocolError(f"{reply.terminal!r} after {len(lines)} lines, the last {last}: a lost line "
                                "and ERR TRACK lost go together")
        if status == NO_TRACK_ERR and lines:
            raise ProtocolError(f"{reply.terminal!r} after {len(lines)} TRK lines (it comes before any "
                                "frame)")
        return Track(status, tuple(lines), reply.terminal)
    try:
        if reply.words[:2] != ["OK", "TRACK"] or len(reply.words) != 3:
            raise ValueError("not OK TRACK n=...")
        n = int(reply.fields["n"])
    except (KeyError, ValueError):
        raise ProtocolError(f"malformed OK TRACK line (want OK TRACK n=<lines>): {reply.terminal!r}") \
            from None
    if lost:
        raise ProtocolError(f"{reply.terminal!r} after a lost line (lost ends TRACK with ERR TRACK lost)")
    if n != len(lines):
        raise ProtocolError(f"{reply.terminal!r} disagrees with the reply's {len(lines)} TRK lines")
    if requested is not None and n != requested:
        raise ProtocolError(f"TRACK {requested} answered {n} TRK lines")
    return Track(OK, tuple(lines), reply.terminal)


def exchange_s(board: Board) -> float:
    """One radio exchange at the full retry budget (board file [radio])."""
    return board.radio.request_attempts * board.radio.reply_timeout_ms / MS_PER_S


def line_budget_s(board: Board, frame_hold_s: float) -> float:
    """The longest one TRK line may take: a refresh to show its frame, the hold with a SAMPLE at the
    radio's full budget every keepalive period of it (half the robot's silence timeout,
    firmware/scanner/radio_commands.c), and its TRACK_STEP exchange."""
    keepalives = math.ceil(frame_hold_s / (board.drive.silence_timeout_ms / 2 / MS_PER_S))
    return 1 / board.matrix.refresh_hz + frame_hold_s + (keepalives + 1) * exchange_s(board)


def track_budget_s(board: Board, n: int, frame_hold_s: float) -> float:
    """The longest a TRACK n may take: the first TRACK_STEP (which pattern to show first), n lines
    (:func:`line_budget_s`), and the host reply budget for the rest."""
    return (exchange_s(board) + n * line_budget_s(board, frame_hold_s)
            + board.timing.host_reply_budget_ms / MS_PER_S)


def track(client: ScannerClient, board: Board, n: int, frame_hold_s: float | None = None) -> Track:
    """n TRK lines (0 .. TRACK_LINES_MAX; ValueError otherwise, nothing sent), the wait bounded by
    :func:`track_budget_s` (frame_hold_s: the scanner's, default the board model's)."""
    if not 0 <= n <= LINES_MAX:
        raise ValueError(f"TRACK takes 0 .. {LINES_MAX} lines (TRACK_LINES_MAX), not {n}")
    if frame_hold_s is None:
        from ledloc.reference.optics import Model

        frame_hold_s = Model.from_board(board).frame_hold_s()
    reply = client.command(f"TRACK {n}", timeout=track_budget_s(board, n, frame_hold_s))
    return parse_track(reply, n)
