"""A route driven and tracked (ledloc.runs.tracking.run_route) against a scripted scanner, without an
emulator: the commands it sends (a LOC at rest that starts the track, each segment's DRIVE, TRACKs that
cover the segment; after a lost track STOP, LOC and the segment's undriven frames), the instant each
line applies to, the summary's figures, and a run that ends at an ERR.

Oracles: the route's own steps and the board's frame hold (each frame is held at least that long), the
host protocol's words, and the scripted port's clock.
"""

from __future__ import annotations

import math

import pytest

from ledloc.board.description import Board
from ledloc.host.client import ScannerClient, checksum
from ledloc.host.route import Route, route
from ledloc.host.track import LINES_MAX
from ledloc.reference.optics import Model
from ledloc.runs.tracking import LineTimes, TrackRun, run_route

FRAME_EXTRA_S = 0.005  # the scripted scanner sends a TRK line every frame hold + this (a frame is longer)
LOC_S = 3.0        # and answers LOC after 3 s
AGE_US = 15000
SNS = [f"SNS i={k} st=found led=8,{k + 4} n=1 x={k + 4}.000 y=8.000" for k in range(8)]
LOC_OK = ("OK LOC x=7.313 y=8.563 th=31.74 est=rigid-fit res=0.208 frames=16 checks=FF,00 faults=00 "
          "retries=0 t_us=3805600 strat=gray pt=centroid used=FF hold_us=195000 show_us=3553232 "
          "radio_us=235600 recal=0")


class ScriptedScanner:
    """Answers LOC with a fix after LOC_S, DRIVE and STOP with OK, TRACK n with n TRK lines one every
    line_s of its own clock (the board's frame hold and a little); the TRACK numbered `lose_at`
    (0-based) loses the track at its third line, the one numbered `fail_at` ends ERR RADIO no-reply at
    its first."""

    def __init__(self, line_s: float, lose_at: int | None = None, fail_at: int | None = None):
        self.line_s = line_s
        self.timeout: float | None = 1.0
        self.now = self.started = 100.0  # the port's clock is not the run's: t_s counts from the run
        self.sent: list[str] = []
        self.queue: list[tuple[float, str]] = []
        self.lose_at, self.fail_at = lose_at, fail_at
        self.tracks = 0
        self.trk_sent: list[tuple[float, int]] = []  # each TRK line: when it was sent, its age_us

    def clock(self) -> float:
        return self.now

    def answer(self, lines: list[tuple[float, str]]) -> None:
        t = self.now
        for delay, text in lines:
            t += delay
            self.queue.append((t, text))
            if text.startswith("TRK"):
                self.trk_sent.append((t, int(text.rsplit("=", 1)[1])))

    def write(self, data: bytes) -> int:
        text = data.decode().split("*")[0]
        self.sent.append(text)
        verb, *args = text.split()
        if verb == "LOC":  # locate's: LOC gray
            self.answer([(LOC_S, SNS[0])] + [(0.001, line) for line in SNS[1:]] + [(0.001, LOC_OK)])
        elif verb in ("DRIVE", "STOP"):
            self.answer([(0.01, f"OK {verb} retries=0 t_us=9000")])
        elif verb == "TRACK":
            n = int(args[0])
            status = ["fix" if i % 2 == 0 else "check" for i in range(n)]
            end = f"OK TRACK n={n}"
            if self.tracks == self.lose_at:
                status, end = status[:2] + ["lost"], "ERR TRACK lost"
            elif self.tracks == self.fail_at:
                status, end = [], "ERR RADIO no-reply"
            self.answer([(self.line_s, f"TRK st={s} x=5.000 y=5.000 th=10.00 used=FF lit=A5 plane={i % 10} "
                                  f"age_us={AGE_US + 1000 * i}") for i, s in enumerate(status)]
                        + [(0.001, end)])
            self.tracks += 1
        return len(data)

    def read_until(self, expected: bytes = b"\n", size: int | None = None) -> bytes:
        t, text = self.queue.pop(0)
        self.now = max(self.now, t)
        return f"{text}*{checksum(text):02X}\r\n".encode()

    def reset_input_buffer(self) -> None:
        pass


def run(board: Board, **kwargs: int) -> tuple[ScriptedScanner, Route, float, TrackRun]:
    hold = Model.from_board(board).frame_hold_s()
    port = ScriptedScanner(hold + FRAME_EXTRA_S, **kwargs)
    times = LineTimes(port)
    planned = route(board, "square", 2.5)
    return port, planned, hold, run_route(ScannerClient(times), times, board, planned, hold)


def track_commands(sent: list[str]) -> list[int]:
    return [int(c.split()[1]) for c in sent if c.startswith("TRACK")]


def test_the_route_is_driven_segment_by_segment_each_covered_by_its_lines(board: Board) -> None:
    port, planned, hold, result = run(board)
    assert result.status == "ok" and result.refixes == 0
    assert port.sent[0] == "LOC gray", "the cold fix with the robot at rest, before anything moves"
    expected = ["LOC gray"]
    for step in planned.steps:
        expected.append(step.command(board.drive))
        left = math.ceil(step.span_s(board.drive) / hold)
        expected += [f"TRACK {min(left, LINES_MAX)}"]
    assert port.sent == expected
    assert result.cold_fix_s == pytest.approx(3.8056)
    assert all(t.true is None for t in result.tracked), "no bench: no true pose"


def test_each_line_applies_age_us_before_its_first_byte(board: Board) -> None:
    """The scripted lines' bytes arrive whole at their instant (no baud rate: no time on the wire)."""
    port, _, _, result = run(board)
    assert len(result.tracked) == len(port.trk_sent)
    for t, (sent, age_us) in zip(result.tracked, port.trk_sent, strict=True):
        assert t.line.age_us == age_us
        assert t.t_s == pytest.approx(sent - port.started - age_us / 1e6, abs=1e-9)


def test_the_summary_counts_fix_lines_per_second_of_tracking(board: Board) -> None:
    port, _, _, result = run(board)
    summary = result.summary()
    assert summary["lines"] == len(result.tracked) and summary["lost"] == 0
    assert summary["measured"] == len(result.tracked), "fix and check lines only"
    assert summary["error_p95_pitch"] is None, "no true pose, no error"
    tracking_s = sum(n * port.line_s + 0.001 for n in track_commands(port.sent))  # the lines and the OK line
    fixes = sum(t.line.status == "fix" for t in result.tracked)
    assert summary["fixes_per_s"] == pytest.approx(fixes / tracking_s, rel=1e-9)


def test_a_lost_track_is_stopped_fixed_at_rest_and_driven_on(board: Board) -> None:
    """Lost in the first side's TRACK: STOP, LOC, then a DRIVE of the side's frames not yet driven (its
    pulses and its time so far), and TRACK on for the rest of the side."""
    port, planned, hold, result = run(board, lose_at=0)
    assert result.status == "ok" and result.refixes == 1 and result.summary()["lost"] == 1
    side = planned.steps[0]
    d = board.drive
    assert port.sent[:5] == ["LOC gray", side.command(d), f"TRACK {math.ceil(side.span_s(d) / hold)}",
                             "STOP", "LOC gray"]
    resumed = port.sent[5].split()
    driven_s = 0.01 + 3 * port.line_s + 0.001 + 0.01  # the DRIVE, three lines, the ERR line, the STOP
    assert resumed[:3] == side.command(d).split()[:3], "the same pulses"
    assert int(resumed[3]) * 1000 == (side.frames - math.floor(driven_s * 1e6 / d.frame_us)) * d.frame_us
    assert port.sent[6].startswith("TRACK ")


def test_a_track_that_ends_in_err_ends_the_run_with_it(board: Board) -> None:
    port, _, _, result = run(board, fail_at=2)
    assert result.status == "RADIO no-reply" and result.terminal == "ERR RADIO no-reply"
    assert port.sent[-1].startswith("TRACK") and port.tracks == 3, "nothing sent after the failed TRACK"
