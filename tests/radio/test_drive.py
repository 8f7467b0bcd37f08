"""The robot drives from radio commands: the scanner's DRIVE / STOP host commands, the DRIVE radio
message, the robot's servo pulse train (robot/servo.c) and its stop rules, on the emulated bench.

Oracles: the board file's [robot.drive] (pulse convention, frame, silence timeout), the host protocol's
words (scanner/radio_commands.h), and, for the pose, the unicycle reference of tests/parts/test_drive.py
fed with the pulses the robot actually made (watched on its servo pins) — what the firmware sends is
checked on its own (widths, frame, count) against what the command asked for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

from ledloc.board.description import Board
from ledloc.emu.bench import Bench
from ledloc.host.client import ScannerClient
from tests.conftest import radio_timeout_s
from tests.parts.test_drive import reference_pose

pytestmark = pytest.mark.emulator_only

ROBOT = "robot"
NS = 1e-9
EDGE_US = 2.0          # a pulse edge's jitter: the compare interrupt's latency varies by a few cycles
POSE_M = 5e-6          # the pose against the reference fed with the watched edges (drive.c: < 1 um/change)
START = (8.0, 8.0, 30.0)


@dataclass
class Pins:
    """The robot's servo pins, watched from the start of a test."""

    bench: Bench
    board: Board
    watches: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        pins = self.board.robot.pins
        self.watches = [self.bench.watch_pin(ROBOT, pins[p]) for p in ("servo_left", "servo_right")]

    def pulses(self, wheel: int) -> list[tuple[float, float]]:
        """(rise s, width us) of every whole pulse on the wheel's pin so far."""
        trace = self.bench.watch_trace(self.watches[wheel])
        out, rise = [], None
        for t, level in trace:
            if level and rise is None:
                rise = t * NS
            elif not level and rise is not None:
                out.append((rise, (t * NS - rise) * 1e6))
                rise = None
        return out


@dataclass
class Falls:
    """The wheels' target changes as tests.parts.test_drive.reference_pose takes them: each pulse's fall
    with its width, and the motor unpowered (a neutral 'pulse') frame_max after the last pulse."""

    falls: list[tuple[float, int, float]]


def falls_of(pins: Pins, board: Board) -> Falls:
    d = board.drive
    falls = []
    for wheel in (0, 1):
        pulses = pins.pulses(wheel)
        falls += [(rise + width * 1e-6, wheel, width) for rise, width in pulses]
        if pulses:
            falls.append((pulses[-1][0] + d.frame_max_us * 1e-6, wheel, float(d.neutral_us)))
    return Falls(sorted(falls))


def drive(scanner: ScannerClient, board: Board, left: int, right: int, ms: int) -> None:
    scanner.require(f"DRIVE {left} {right} {ms}", timeout=radio_timeout_s(board))


def test_drive_sends_the_pulses_asked_for(scanner: ScannerClient, bench: Bench, board: Board) -> None:
    d = board.drive
    pins = Pins(bench, board)
    drive(scanner, board, d.neutral_us + 300, d.neutral_us + 120, 200)
    bench.run_for(0.3)
    left, right = pins.pulses(0), pins.pulses(1)
    frames = math.ceil(200_000 / d.frame_us)
    assert len(left) == len(right) == frames
    assert all(abs(w - (d.neutral_us + 300)) < EDGE_US for _, w in left)
    assert all(abs(w - (d.neutral_us - 120)) < EDGE_US for _, w in right), "the right servo is mirrored"
    periods = [(b[0] - a[0]) * 1e6 for a, b in zip(left, left[1:], strict=False)]
    assert all(abs(p - d.frame_us) < EDGE_US for p in periods)
    assert bench.part_violations("servo_left") == bench.part_violations("servo_right") == 0


def test_drive_moves_the_robot_by_the_reference_arc(scanner: ScannerClient, bench: Bench,
                                                    board: Board) -> None:
    d = board.drive
    bench.light.pose = START
    pins = Pins(bench, board)
    t_start = bench.now
    drive(scanner, board, d.neutral_us + d.full_speed_offset_us, d.neutral_us + 200, 240)
    bench.run_for(0.24 + 40 * d.tau_ms / 1000)  # the drive and the lag after it
    pitch = board.matrix.pitch_mm / 1000
    start = (START[0] * pitch, START[1] * pitch, math.radians(START[2]))
    falls = falls_of(pins, board)
    # The reference starts at 0 s: shift the watched times onto the drive's start.
    shifted = Falls([(t - t_start, wheel, w) for t, wheel, w in falls.falls])
    rx, ry, rth = reference_pose(board, shifted, bench.now - t_start, start=start)  # type: ignore[arg-type]
    x, y, heading = bench.drive.pose_mm()
    moved = math.hypot(rx - start[0], ry - start[1])
    assert moved > 0.02, "it drove tens of mm"
    assert math.hypot(x / 1000 - rx, y / 1000 - ry) < POSE_M
    assert math.radians(heading) == pytest.approx(rth, abs=1e-6)
    assert rth < start[2], "the left wheel faster: it turned clockwise"


def test_stop_ends_the_pulses_at_the_next_frame(scanner: ScannerClient, bench: Bench, board: Board) -> None:
    d = board.drive
    pins = Pins(bench, board)
    drive(scanner, board, d.neutral_us + 300, d.neutral_us + 300, 5000)
    bench.run_for(0.1)
    scanner.require("STOP", timeout=radio_timeout_s(board))
    stopped = bench.now
    bench.run_for(0.2)
    last_rise = pins.pulses(0)[-1][0]
    assert last_rise < stopped, "no pulse after the STOP was answered"
    assert bench.drive.shaft_target(0) == 0 and bench.drive.shaft_target(1) == 0


def test_silence_stops_the_robot_within_the_timeout(scanner: ScannerClient, bench: Bench,
                                                    board: Board) -> None:
    """A DRIVE of 10 s and then nothing from the scanner: the pulses end within (timeout - one frame,
    timeout] of the DRIVE, and the wheels come to rest."""
    d = board.drive
    pins = Pins(bench, board)
    drive(scanner, board, d.neutral_us + 300, d.neutral_us + 300, 10_000)
    bench.run_for(1.0)
    pulses = pins.pulses(0)
    first, last = pulses[0][0], pulses[-1][0]
    timeout = d.silence_timeout_ms / 1000
    assert timeout - 2 * d.frame_us * 1e-6 < last - first + d.frame_us * 1e-6 <= timeout + EDGE_US * 1e-6
    assert abs(bench.drive.wheel_speed(0)) < 1e-9 and abs(bench.drive.wheel_speed(1)) < 1e-9


def test_radio_traffic_keeps_a_long_drive_going(scanner: ScannerClient, bench: Bench, board: Board) -> None:
    """Any exchange with the scanner counts as hearing it: SAMPLEs every 150 ms keep a 1 s drive alive."""
    d = board.drive
    pins = Pins(bench, board)
    drive(scanner, board, d.neutral_us + 300, d.neutral_us + 300, 1000)
    first = pins.pulses(0)[0][0]
    for _ in range(4):
        bench.run_for(0.15)
        scanner.require("SAMPLE", timeout=radio_timeout_s(board))
    assert pins.pulses(0)[-1][0] - first > d.silence_timeout_ms / 1000 + 0.2


@pytest.mark.parametrize("command, reason", [
    ("DRIVE 1600 1600", "missing-argument"),
    ("DRIVE 4000 1500 100", "out-of-range"),
    ("DRIVE -20 1500 100", "bad-number"),
    ("DRIVE 1500 1500 70000", "out-of-range"),
    ("STOP now", "too-many-arguments"),
])
def test_bad_arguments_are_refused(scanner: ScannerClient, command: str, reason: str) -> None:
    assert scanner.command(command).terminal == f"ERR ARG {reason}"
