"""Simulated time: runs are deterministic, idle is skipped, and waits are bounded."""

from __future__ import annotations

import hashlib
import time

import pytest

from ledloc.emu.serial import EmulatedSerial
from ledloc.host.client import ReplyTimeout, ScannerClient, frame
from ledloc.runs.bringup import BOOT_TIME_S, emulated_bench

pytestmark = pytest.mark.emulator_only

RUN_S = 2.0
COMMAND_EVERY_S = 0.1


def _scripted_run(board, firmware, seed):
    """Both boards for RUN_S with the host sending ID at fixed simulated times."""
    with emulated_bench(board, firmware, seed=seed) as bench:  # booted: earlier bytes would be lost
        out = bytearray()
        while bench.now < RUN_S:
            bench.uart_write("scanner", frame("ID"))
            bench.run_for(COMMAND_EVERY_S)
            out += bench.uart_read("scanner")
        return bytes(out), bench.cycles("scanner"), bench.cycles("robot")


def test_same_seed_gives_identical_runs(board, firmware):
    first = _scripted_run(board, firmware, seed=7)
    second = _scripted_run(board, firmware, seed=7)
    assert first[0].count(b"OK ID") == round((RUN_S - BOOT_TIME_S) / COMMAND_EVERY_S)
    assert hashlib.sha256(first[0]).hexdigest() == hashlib.sha256(second[0]).hexdigest()
    assert first[1:] == second[1:]


def test_idle_boards_cost_no_wall_time(bench):
    """10 s of both boards idle: simavr would pace their sleep in wall time; the bench skips it. The
    robot sleeps throughout; the scanner wakes only for its display refresh interrupt.
    (The wall bound is far above the measured cost; the benchmark reports the real figure.)"""
    t0 = time.perf_counter()
    bench.run_for(10.0)
    wall = time.perf_counter() - t0
    assert bench.sleep_cycles("robot") > 0.99 * bench.cycles("robot"), "the robot did not sleep"
    assert bench.sleep_cycles("scanner") > 0.9 * bench.cycles("scanner"), "the scanner did not sleep"
    assert wall < 1.0


def test_waiting_for_a_reply_that_never_comes_times_out_in_simulated_time(bench):
    # The robot held in reset: nothing will answer on its host port meanwhile.
    bench.reset_board("robot", "external", hold=1.0)
    client = ScannerClient(EmulatedSerial(bench=bench, board="robot"), reply_timeout=0.25)
    start = bench.now
    t0 = time.perf_counter()
    with pytest.raises(ReplyTimeout, match=r"no terminal OK/ERR reply to 'ID' within 0.25 s"):
        client.command("ID")
    wire = len(frame("ID")) * 10 / bench.uart_baud  # the command's own time on the line (8N1)
    assert bench.now - start == pytest.approx(0.25 + wire, abs=1e-5)
    assert time.perf_counter() - t0 < 5.0, "a bounded wait must not spin in wall time"



LINES = ("ID", "STAT", "ID")
LINE_RUN_S = 0.02  # far longer than any of these replies takes on the line
# A board stops at the first instruction boundary at or after an instant: at most one instruction late
# (5 cycles of the 16 MHz boards: an interrupt's entry; AVR instruction set manual, "Reset and Interrupt").
OVERSHOOT_NS = 5 * 62.5


def _newline_written_ns(board, firmware, writes: list[tuple[int, str]]) -> tuple[bytes, int]:
    """A twin bench (the same seed) given the same lines at the same instants, run past the last reply
    and read with each byte's time: the last reply and when the scanner wrote its newline to UDR0."""
    with emulated_bench(board, firmware, seed=3) as twin:
        for t_ns, line in writes:
            twin.run_until_ns(t_ns)
            twin.uart_read("scanner")
            twin.uart_write("scanner", frame(line))
        twin.run_until_ns(twin.now_ns + round(LINE_RUN_S * 1e9))
        timed = twin.uart_read_timed("scanner")
        return bytes(b for _, b in timed), timed[-1][0]


def test_a_line_read_returns_when_the_firmware_wrote_the_lines_end(board, firmware):
    """read_until runs the bench until the terminator is sent (one run a line, not one a character)
    and returns with every board at that instant."""
    writes, returned = [], []
    with emulated_bench(board, firmware, seed=3) as bench:
        port = EmulatedSerial(bench=bench)
        for line in LINES:
            writes.append((bench.now_ns, line))
            port.write(frame(line))
            returned.append((port.read_until(b"\n"), bench.now_ns))
    for i, (reply, now_ns) in enumerate(returned):
        twin_reply, newline_ns = _newline_written_ns(board, firmware, writes[:i + 1])
        assert reply == twin_reply and reply.startswith(b"OK "), (reply, twin_reply)
        assert newline_ns <= now_ns <= newline_ns + OVERSHOOT_NS, (LINES[i], newline_ns, now_ns)
