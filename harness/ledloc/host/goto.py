"""The robot driven to a point of the floor: ``GOTO`` through the host protocol (firmware/scanner/goto.h).

:func:`goto` works on any :class:`~ledloc.host.client.ScannerClient`. It bounds the wait by the
firmware's leg limit and each round's worst case (a fix as :func:`ledloc.host.locate.answer_budget_s`
bounds it, the GOTO_STEP exchange, the longest leg a GOTO_REPLY can state and its keepalive exchanges),
and returns a :class:`Goto` with every leg's fix (the ``FIX`` lines) whether the robot got there or not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ledloc.board import firmware
from ledloc.board.description import Board
from ledloc.host.client import Reply, ScannerClient
from ledloc.host.locate import DEFAULT_ESTIMATOR, DEFAULT_STRATEGY, MS_PER_S, Fix, answer_budget_s, parse_fix

GOTO_H = "firmware/scanner/goto.h"
LEGS_MAX: int = firmware.define(GOTO_H, "GOTO_LEGS_MAX")  # legs driven before ERR GOTO legs-exhausted
TOLERANCE_MILLI: int = firmware.define(GOTO_H, "GOTO_TOLERANCE_MILLI")  # the default tolerance
TOLERANCE_MAX_MILLI: int = firmware.define(GOTO_H, "GOTO_TOLERANCE_MAX_MILLI")
LEG_MS_MAX = 0xFFFF  # GOTO_REPLY's ms is a u16 (docs/radio-protocol.md "GOTO_STEP")
MILLI = 1000


@dataclass(frozen=True)
class Goto:
    """A whole GOTO reply: the fix of every round (the last one is where the robot stopped), the legs
    driven (``legs`` of the OK line), and the terminal line."""

    #: ``"ok"``, or the ERR line's code and reason (``GOTO legs-exhausted``, ``RADIO no-reply``, ...).
    status: str
    #: One `Fix` per ``FIX`` line, in order: before each leg, and the last.
    fixes: tuple[Fix, ...]
    #: Legs driven (the OK line's ``legs``); None without an OK line.
    legs: int | None
    terminal: str

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def position(self) -> tuple[float, float] | None:
        """The last fix's (x, y), pitches: within the tolerance of the target when `ok`."""
        last = self.fixes[-1] if self.fixes else None
        return None if last is None or last.x is None or last.y is None else (last.x, last.y)


def milli(value: float) -> int:
    """A position or tolerance in pitches as GOTO takes it: thousandths of a pitch."""
    return round(value * MILLI)


def round_budget_s(board: Board, frame_hold_s: float) -> float:
    """The longest one round of a GOTO may take: a fix, the GOTO_STEP exchange, the longest leg a
    GOTO_REPLY can state, and a SAMPLE exchange at the radio's full budget every keepalive period of it
    (firmware/scanner/goto.c: half the robot's silence timeout)."""
    exchange_s = board.radio.request_attempts * board.radio.reply_timeout_ms / MS_PER_S
    leg_s = LEG_MS_MAX / MS_PER_S
    keepalives = math.ceil(leg_s / (board.drive.silence_timeout_ms / 2 / MS_PER_S))
    fix_s = answer_budget_s(board, DEFAULT_STRATEGY, frame_hold_s)
    return fix_s + exchange_s + leg_s + keepalives * exchange_s


def parse_goto(reply: Reply) -> Goto:
    """The Goto of a GOTO reply: each FIX line with the SNS and FLT lines before it is one fix."""
    fixes, pending = [], []
    for line in reply.lines[:-1]:
        if line.startswith("FIX "):
            fixes.append(parse_fix(Reply(reply.command, (*pending, "OK LOC " + line[len("FIX "):])),
                                   DEFAULT_STRATEGY, DEFAULT_ESTIMATOR))
            pending = []
        else:
            pending.append(line)
    if reply.ok:
        return Goto("ok", tuple(fixes), int(reply.fields["legs"]), reply.terminal)
    return Goto(" ".join(reply.words[1:]), tuple(fixes), None, reply.terminal)


def goto(client: ScannerClient, board: Board, x: float, y: float, tolerance: float | None = None,
         frame_hold_s: float | None = None) -> Goto:
    """Drive the robot to (x, y) pitches, within `tolerance` pitches of it by the fixes (default the
    firmware's, GOTO_TOLERANCE_MILLI). The wait is bounded by GOTO_LEGS_MAX + 1 rounds of
    :func:`round_budget_s`."""
    if frame_hold_s is None:
        from ledloc.reference.optics import Model

        frame_hold_s = Model.from_board(board).frame_hold_s()
    words = ["GOTO", str(milli(x)), str(milli(y))] + ([] if tolerance is None else [str(milli(tolerance))])
    reply = client.command(" ".join(words), timeout=(LEGS_MAX + 1) * round_budget_s(board, frame_hold_s))
    return parse_goto(reply)
