"""The true pose a tracked line is judged against (ledloc.runs.tracking): the recorder's interpolated
pose against the unicycle reference fed with the pulses the robot made, and each line's first-byte
time against the line's own bytes on the wire, on the emulated bench.

Oracles: tests.parts.test_drive.reference_pose (the closed-form wheel speeds with their lag, integrated
on a 2 us grid) fed with the robot's servo pins as watched, and the UART's character time (8N1 at the
board's baud rate).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ledloc.board.description import Board
from ledloc.emu.bench import NS_PER_S, Bench, to_ns
from ledloc.emu.serial import EmulatedSerial
from ledloc.host.client import ScannerClient, frame
from ledloc.runs.tracking import RECORD_STEP_NS, LineTimes, PoseRecorder, TrackingError
from tests.conftest import radio_timeout_s
from tests.parts.test_drive import reference_pose
from tests.radio.test_drive import Falls, Pins, falls_of

pytestmark = pytest.mark.emulator_only

START = (6.0, 6.0, 20.0)
POSE_PITCH = 1e-3  # interpolation over 2 ms at < 0.1 m/s: well under a micrometre; the reference's own grid


@pytest.mark.parametrize("offsets", [(200, 200), (250, 90)], ids=["line", "arc"])
def test_the_recorded_pose_is_the_reference_at_any_instant(scanner: ScannerClient, bench: Bench,
                                                           board: Board, offsets: tuple[int, int]) -> None:
    d, pitch = board.drive, board.matrix.pitch_mm
    bench.drive.set_pose(*START)
    pins = Pins(bench, board)
    t_start = bench.now
    recorder = PoseRecorder(bench, bench.now_ns + to_ns(1.2))
    recorder.start()
    scanner.require(f"DRIVE {d.neutral_us + offsets[0]} {d.neutral_us + offsets[1]} 600",
                    timeout=radio_timeout_s(board))
    bench.run_for(0.6 + 20 * d.tau_ms / 1000)
    falls = Falls([(t - t_start, wheel, w) for t, wheel, w in falls_of(pins, board).falls])
    start_m = (START[0] * pitch / 1000, START[1] * pitch / 1000, math.radians(START[2]))
    # instants off the recorder's 2 ms grid, from before the first pulse to after the stop
    for t in t_start + np.linspace(0.0013, 0.6 + 10 * d.tau_ms / 1000, 9):
        x, y, th = reference_pose(board, falls, t - t_start, start=start_m)  # type: ignore[arg-type]
        got = recorder.pose_at(to_ns(t))
        assert math.hypot(got.x - x * 1000 / pitch, got.y - y * 1000 / pitch) < POSE_PITCH, f"at {t:.4f} s"
        assert abs((got.heading_deg - math.degrees(th) + 180) % 360 - 180) < 0.01
    moved = recorder.pose_at(to_ns(t_start + 0.6))
    assert math.hypot(moved.x - START[0], moved.y - START[1]) > 0.5, "it drove"


def test_the_recorder_is_bounded_and_says_what_it_holds(bench: Bench) -> None:
    recorder = PoseRecorder(bench, bench.now_ns + to_ns(0.01))
    recorder.start()
    bench.run_for(0.05)
    assert len(recorder.times_ns) <= to_ns(0.01) // RECORD_STEP_NS + 2, "it stopped at its bound"
    with pytest.raises(TrackingError, match=r"no true pose at .* the recorder holds"):
        recorder.pose_at(bench.now_ns)


def test_a_lines_first_byte_time_is_its_end_less_its_time_on_the_wire(bench: Bench, board: Board) -> None:
    port = EmulatedSerial(bench=bench, board="scanner", baudrate=board.scanner.uart_baud)
    times = LineTimes(port, bench)
    client = ScannerClient(times, reply_timeout=board.timing.host_reply_budget_ms / 1000)
    client.wait_ready()
    port.write(frame("ID"))
    bench.run_until_uart_byte("scanner", ord("\n"), 1 << 16, 0.05)
    end_at, end_ns = bench.uart_find("scanner", ord("\n"))
    times.clear()
    raw = times.read_until(b"\n")
    char_s = bench.uart_char_time()
    assert len(raw) == end_at + 1
    # the firmware writes a byte whenever UDR0 is empty: the first two at once (UDR0 and the transmit
    # shift register buffer two, ATmega328P section 20.6), then one per character time
    assert times.first_byte_s[0] == pytest.approx(end_ns / NS_PER_S - (end_at - 1) * char_s, abs=char_s / 2)
