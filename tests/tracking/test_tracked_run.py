"""A route driven and tracked (ledloc.runs.tracking.run_route) against a scripted scanner, without an
emulator: the commands it sends (the cold fix at rest, each segment's DRIVE, TRACKs covering the
segment), the instant each line applies to, the summary's figures, and a run that ends at an ERR.

Oracles: the route's own steps and the board's frame hold (each frame is held at least that long), the
host protocol's words, and the scripted port's clock.
"""

from __future__ import annotations

import math

import pytest

from ledloc.board.description import Board
from ledloc.host.client import ScannerClient, checksum
from ledloc.host.route import route
from ledloc.host.track import lines_max
from ledloc.reference.optics import Model
from ledloc.runs.tracking import LineTimes, run_route
from tests.tracking.test_track_reply import FIX_LINE, SNS

LINE_S = 0.2       # the scripted scanner sends a TRK line every 0.2 s
AGE_US = 15000


class ScriptedScanner:
    """Answers DRIVE with OK and TRACK n with n TRK lines (the first TRACK after a cold fix), one every
    LINE_S of its own clock; the TRACK numbered `fail_at` (0-based) ends ERR RADIO no-reply instead."""

    def __init__(self, fail_at: int | None = None):
        self.timeout: float | None = 1.0
        self.now = self.started = 100.0  # the port's clock is not the run's: t_s counts from the run
        self.sent: list[str] = []
        self.queue: list[tuple[float, str]] = []
        self.fail_at = fail_at
        self.tracks = 0
        self.trk_sent: list[tuple[float, int]] = []  # each TRK line: when it was sent, its age_us

    def clock(self) -> float:
        return self.now

    def write(self, data: bytes) -> int:
        text = data.decode().split("*")[0]
        self.sent.append(text)
        verb, *args = text.split()
        if verb == "DRIVE":
            self.queue.append((self.now + 0.01, "OK DRIVE retries=0 t_us=9000"))
        elif verb == "TRACK":
            n, t = int(args[0]), self.now
            lines = [*SNS, FIX_LINE] if self.tracks == 0 else []
            for i in range(n):
                status = "fix" if i % 2 == 0 else "check"
                lines.append(f"TRK st={status} x=5.000 y=5.000 th=10.00 used=FF plane={i % 6} "
                             f"age_us={AGE_US + 1000 * i}")
            lines.append("ERR RADIO no-reply" if self.tracks == self.fail_at else f"OK TRACK n={n} lost=0")
            for line in lines:
                t += LINE_S if line.startswith("TRK") else 0.001
                self.queue.append((t, line))
                if line.startswith("TRK"):
                    self.trk_sent.append((t, int(line.rsplit("=", 1)[1])))
            self.tracks += 1
        return len(data)

    def read_until(self, expected: bytes = b"\n", size: int | None = None) -> bytes:
        t, text = self.queue.pop(0)
        self.now = max(self.now, t)
        return f"{text}*{checksum(text):02X}\r\n".encode()

    def reset_input_buffer(self) -> None:
        pass


def run(board: Board, fail_at: int | None = None):  # noqa: ANN201
    port = ScriptedScanner(fail_at)
    times = LineTimes(port)
    hold = Model.from_board(board).frame_hold_s()
    planned = route(board, "square", 2.5)
    return port, planned, hold, run_route(ScannerClient(times), times, board, planned, hold)


def test_the_route_is_driven_segment_by_segment_each_covered_by_its_lines(board: Board) -> None:
    port, planned, hold, result = run(board)
    assert result.status == "ok"
    assert port.sent[0] == "TRACK 1", "the cold fix with the robot at rest, before anything moves"
    expected = ["TRACK 1"]
    for step in planned.steps:
        expected.append(step.command(board.drive))
        left = math.ceil(step.span_s(board.drive) / hold)
        while left:
            expected.append(f"TRACK {min(left, lines_max())}")
            left -= min(left, lines_max())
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


def test_the_summary_counts_the_routes_fix_lines_per_second_of_tracking(board: Board) -> None:
    port, _, _, result = run(board)
    summary = result.summary()
    route_lines = result.tracked[1:]
    assert result.acquisition_lines == 1
    assert summary["lines"] == len(route_lines) and summary["lost"] == 0
    assert summary["measured"] == len(route_lines), "fix and check lines only"
    assert summary["error_p95_pitch"] is None, "no true pose, no error"
    counts = [int(c.split()[1]) for c in port.sent[1:] if c.startswith("TRACK")]
    tracking_s = sum(n * LINE_S + 0.001 for n in counts)  # each line, and the OK line's 1 ms
    fixes = sum(t.line.status == "fix" for t in route_lines)
    assert summary["fixes_per_s"] == pytest.approx(fixes / tracking_s, rel=1e-9)


def test_a_track_that_ends_in_err_ends_the_run_with_it(board: Board) -> None:
    port, _, _, result = run(board, fail_at=2)
    assert result.status == "RADIO no-reply" and result.terminal == "ERR RADIO no-reply"
    assert port.sent[-1].startswith("TRACK") and port.tracks == 3, "nothing sent after the failed TRACK"
