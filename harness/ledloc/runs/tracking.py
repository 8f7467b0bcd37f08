"""A route driven and tracked: each segment's ``DRIVE``, then ``TRACK`` for as long as it lasts, and
every TRK line beside the robot's true pose at the instant it applies to (on the emulated bench).

A TRK line applies to the instant the robot sampled its LDRs: ``age_us`` before the line's first byte
was written (docs/host-protocol.md "TRACK"). :class:`LineTimes` wraps the client's port and notes when
each line's first byte was written: on the emulated bench the instant the firmware wrote it to UDR0,
on a real port the port's clock when the line was read less the line's time on the wire.
:class:`PoseRecorder` samples the emulator's true pose (``bench.drive``) every few simulated
milliseconds while the bench runs, and interpolates it at any instant it covers.
"""

from __future__ import annotations

import bisect
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ledloc.board.description import Board
from ledloc.emu.bench import NS_PER_S, Bench, to_ns
from ledloc.host.client import BITS_PER_CHAR, LINE_END, ScannerClient
from ledloc.host.locate import DEFAULT_STRATEGY, MS_PER_S, locate, recovery_budget_s
from ledloc.host.route import FULL_TURN_DEG, Route
from ledloc.host.track import FIX, LINES_MAX, LOST, TrackLine, exchange_s, track, track_budget_s
from ledloc.reference.geometry import Pose, heading_error_deg

RECORD_STEP_NS = 2_000_000  # the true pose sampled every 2 ms simulated: 0.01 pitch apart at 5 pitch/s
US_PER_S = 1e6
P95 = 95
ROBOT = "robot"


class TrackingError(RuntimeError):
    """A tracked run cannot give what it promises: no true pose recorded at a line's instant."""


class LineTimes:
    """A pyserial-like port that notes, for each line it returns, when its first byte was written
    (seconds in the port's own clock: simulated on the bench, else ``time.monotonic``)."""

    def __init__(self, port, bench: Bench | None = None, board: str = "scanner"):  # noqa: ANN001
        self._port, self._bench, self._board = port, bench, board
        self.first_byte_s: list[float] = []  # one per line read since the last clear()
        self.baudrate = getattr(port, "baudrate", None)
        self.link_latency_s = getattr(port, "link_latency_s", 0.0)
        if hasattr(port, "clock"):
            self.clock: Callable[[], float] = port.clock

    @property
    def timeout(self) -> float | None:
        return self._port.timeout

    @timeout.setter
    def timeout(self, value: float | None) -> None:
        self._port.timeout = value

    def write(self, data: bytes) -> int | None:
        return self._port.write(data)

    def reset_input_buffer(self) -> None:
        self._port.reset_input_buffer()

    def clear(self) -> None:
        self.first_byte_s.clear()

    def read_until(self, expected: bytes = LINE_END, size: int | None = None) -> bytes:
        bench = self._bench
        if bench is None:
            raw = self._port.read_until(expected, size)
            wire = len(raw) * BITS_PER_CHAR / self.baudrate if self.baudrate else 0.0
            self.first_byte_s.append(getattr(self, "clock", _monotonic)() - wire)
            return raw
        # the line's end there first (within the read's timeout), so its first byte is the oldest waiting
        timeout = self._port.timeout
        if bench.uart_find(self._board, expected[0])[0] < 0 and timeout:
            bench.run_until_uart_byte(self._board, expected[0], sys.maxsize, timeout)
        first_ns = bench.uart_oldest_ns(self._board) if bench.uart_available(self._board) else bench.now_ns
        if bench.uart_find(self._board, expected[0])[0] < 0:
            self._port.timeout = 0.0  # the wait is over: what has come, without waiting twice
        try:
            raw = self._port.read_until(expected, size)
        finally:
            self._port.timeout = timeout
        self.first_byte_s.append(first_ns / NS_PER_S)
        return raw


def _monotonic() -> float:
    import time

    return time.monotonic()


@dataclass
class PoseRecorder:
    """The emulator's true pose every `step_ns` of simulated time from start() until `until_ns` (a
    timed action on the bench: each run stops there to sample it)."""

    bench: Bench
    until_ns: int
    step_ns: int = RECORD_STEP_NS
    times_ns: list[int] = field(default_factory=list)
    poses: list[tuple[float, float, float]] = field(default_factory=list)

    def start(self) -> None:
        self._sample()

    def _sample(self) -> None:
        self.times_ns.append(self.bench.board_now_ns(ROBOT))
        x, y, heading = self.bench.drive.pose
        if self.poses:  # unwrapped, so that interpolation never goes the long way round
            last = self.poses[-1][2]
            heading = last + (heading - last + FULL_TURN_DEG / 2) % FULL_TURN_DEG - FULL_TURN_DEG / 2
        self.poses.append((x, y, heading))
        if self.bench.now_ns < self.until_ns:
            self.bench.at(self.bench.now_ns + self.step_ns, self._sample, "true pose recorder")

    def pose_at(self, t_ns: int) -> Pose:
        """The true pose at t_ns, interpolated between the samples around it."""
        times = self.times_ns
        if not times or not times[0] <= t_ns <= times[-1]:
            span = f"{times[0] / NS_PER_S:.6f} .. {times[-1] / NS_PER_S:.6f} s" if times else "nothing"
            raise TrackingError(f"no true pose at {t_ns / NS_PER_S:.6f} s: the recorder holds {span}")
        i = max(1, bisect.bisect_left(times, t_ns))
        t0, t1 = times[i - 1], times[i]
        w = 0.0 if t1 == t0 else (t_ns - t0) / (t1 - t0)
        a, b = self.poses[i - 1], self.poses[i]
        x, y, heading = (a[k] + w * (b[k] - a[k]) for k in range(3))
        return Pose(x, y, heading % FULL_TURN_DEG)


@dataclass(frozen=True)
class Tracked:
    """One TRK line with the instant it applies to and, on the emulated bench, the true pose then."""

    line: TrackLine
    t_s: float  # the line's instant, seconds from the route's start (the port's clock)
    true: Pose | None

    @property
    def estimate(self) -> Pose:
        return Pose(self.line.x, self.line.y, self.line.heading_deg)

    @property
    def error_pitch(self) -> float | None:
        if self.true is None:
            return None
        return math.hypot(self.line.x - self.true.x, self.line.y - self.true.y)

    @property
    def heading_error_deg(self) -> float | None:
        if self.true is None:
            return None
        return heading_error_deg(self.line.heading_deg, self.true.heading_deg)


@dataclass
class TrackRun:
    """A route's whole run: every tracked line, the cold fix's device time, the device time the
    TRACK commands took, the refixes, and the status (``ok`` or why it ended early)."""

    route: Route
    tracked: list[Tracked] = field(default_factory=list)
    #: The LOC that started the track, at rest before the route: its device time (``t_us``).
    cold_fix_s: float | None = None
    #: The robot fixed again (stopped, LOC) after it held no track.
    refixes: int = 0
    tracking_s: float = 0.0
    status: str = "ok"
    terminal: str = ""
    #: The port's clock at the route's start: a line's instant is ``origin_s + t_s`` on that clock.
    origin_s: float = 0.0
    #: On the emulated bench, the true poses recorded along the run (None on a real rig).
    recorder: PoseRecorder | None = None

    def summary(self) -> dict[str, float | int | None]:
        """fixes_per_s: ``fix`` lines per second of the TRACK commands' device time (not the LOCs');
        the p95 errors over the measured lines (``fix`` and ``check``) against the true pose; the lost
        lines."""
        lines = self.tracked
        measured = [t for t in lines if t.line.measured and t.true is not None]
        errors = [t.error_pitch for t in measured]
        headings = [t.heading_error_deg for t in measured]
        fixes = sum(t.line.status == FIX for t in lines)
        return {
            "fixes_per_s": fixes / self.tracking_s if self.tracking_s else None,
            "error_p95_pitch": float(np.percentile(errors, P95)) if errors else None,
            "heading_p95_deg": float(np.percentile(headings, P95)) if headings else None,
            "lost": sum(t.line.status == LOST for t in lines),
            "lines": len(lines),
            "measured": sum(t.line.measured for t in lines),
            "refixes": self.refixes,
            "cold_fix_s": self.cold_fix_s,
            "tracking_s": self.tracking_s,
        }


def lines_for(seconds: float, frame_hold_s: float) -> int:
    """TRK lines that cover `seconds`: each frame is held at least the frame hold."""
    return max(1, math.ceil(seconds / frame_hold_s))


def drive_budget_s(board: Board) -> float:
    """A DRIVE's or a STOP's reply: its radio exchange at the full retry budget, and the host reply
    budget."""
    return exchange_s(board) + board.timing.host_reply_budget_ms / MS_PER_S


def run_route(client: ScannerClient, times: LineTimes, board: Board, route: Route, frame_hold_s: float,
              bench: Bench | None = None, record: bool = True) -> TrackRun:
    """Drive `route` and track it. `client` must read through `times`. On the emulated bench (`bench`)
    the robot is put at the route's start and every line gets its true pose (`record` False: none, to
    time the bench without the recorder). First a LOC with the robot
    at rest (the cold fix that starts the track: `cold_fix_s`), then each segment's DRIVE and TRACKs of
    as many lines as cover what is left of it (:func:`lines_for`). When the robot holds no track (a lost
    line, ``ERR TRACK lost``; or none, ``ERR TRACK no-track``) it is stopped, fixed again at rest (LOC)
    and driven on for the frames of its segment it had not driven (`refixes`). The run ends at the
    first reply that is not OK otherwise (`status`), or a LOC that does not fix."""
    run = TrackRun(route)
    d = board.drive
    recorder = None
    clock = getattr(times, "clock", _monotonic)
    if bench is not None:
        bench.drive.set_pose(route.start.x, route.start.y, route.start.heading_deg)
    if bench is not None and record:
        lines = [lines_for(step.span_s(d), frame_hold_s) for step in route.steps]
        fix_s = recovery_budget_s(board, DEFAULT_STRATEGY, frame_hold_s, 0)
        # every line may be lost, each loss a STOP, a LOC and a DRIVE
        bound_s = (fix_s + len(route.steps) * drive_budget_s(board)
                   + sum(track_budget_s(board, n, frame_hold_s) for n in lines)
                   + sum(lines) * (fix_s + 2 * drive_budget_s(board)
                                   + track_budget_s(board, 0, frame_hold_s)))
        recorder = PoseRecorder(bench, bench.now_ns + to_ns(bound_s))
        recorder.start()
    origin = clock()
    run.origin_s, run.recorder = origin, recorder

    def ended(status: str, terminal: str) -> TrackRun:
        run.status, run.terminal = status, terminal
        return run

    def drove(command: str) -> bool:
        reply = client.command(command, timeout=drive_budget_s(board))
        if not reply.ok:
            ended(" ".join(reply.words[1:]), reply.terminal)
        return reply.ok

    fix = locate(client, board, frame_hold_s=frame_hold_s)
    if not fix.ok:
        return ended(fix.status, fix.terminal)
    run.cold_fix_s = None if fix.scan_us is None else fix.scan_us / US_PER_S
    for step in route.steps:
        command = step.command(d)
        begun = clock()
        if command is not None and not drove(command):
            return run
        while (left_s := step.span_s(d) - (clock() - begun)) > 0:
            times.clear()
            started = clock()
            result = track(client, board, min(lines_for(left_s, frame_hold_s), LINES_MAX), frame_hold_s)
            run.tracking_s += clock() - started
            for line in result.lines:
                t_fix = times.first_byte_s[line.line_index] - line.age_us / US_PER_S
                true = recorder.pose_at(round(t_fix * NS_PER_S)) if recorder is not None else None
                run.tracked.append(Tracked(line, t_fix - origin, true))
            if result.needs_fix:
                run.refixes += 1
                if command is not None and not drove("STOP"):
                    return run
                driven_frames = math.floor((clock() - begun) * US_PER_S / d.frame_us)
                fix = locate(client, board, frame_hold_s=frame_hold_s)
                if not fix.ok:
                    return ended(fix.status, fix.terminal)
                step = replace(step, frames=max(0, step.frames - driven_frames),
                               rest_s=max(0.0, step.rest_s - (clock() - begun)))
                command, begun = step.command(d), clock()
                if command is not None and not drove(command):
                    return run
            elif not result.ok:
                return ended(result.status, result.terminal)
    return run
