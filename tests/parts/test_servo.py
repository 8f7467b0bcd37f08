"""The servo part (emulator/parts/servo.c) against the FS90R's figures in the board file ([robot.drive],
cited there): the rest point and dead band, full speed at neutral +- 500 us, the no-load speed at the
servo's supply, CCW for wider pulses; and the first-order response the board file states.

Bench: the idle host board, the two servo parts on it (ledloc.emu.drive, as the rig wires them, without
the pins: the tests drive the parts' PWM inputs), pulses made by tests.parts.conftest.Wheels.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import pytest

from ledloc.board.description import Board
from ledloc.emu.bench import Bench, BenchError
from ledloc.emu.drive import SERVO_PARTS, Drive, servo_config

from .conftest import HOST, Wheels

pytestmark = pytest.mark.emulator_only

LEFT = 0
RPM_TO_RAD_S = 2 * math.pi / 60
# FS90R spec table (board file comment): 100 rpm at 4.8 V, 130 rpm at 6 V, no load.
RPM_AT_4V8, RPM_AT_6V = 100.0, 130.0
CYCLE_US = 62.5e-3             # pulse edges land on the host's cycles (16 MHz)
RESPONSE_TOLERANCE = 1e-6       # the closed form, sampled at the same instants: only rounding
FRAME_S = 0.02


@pytest.fixture
def wheels(new_bench: Callable[..., Bench], board: Board) -> Iterator[Wheels]:
    with new_bench() as bench:
        Drive.attach(bench, board, robot=HOST, pins=False, ldr=None)
        yield Wheels(bench)


def w_max(board: Board) -> float:
    return board.drive.no_load_rpm * RPM_TO_RAD_S


def width_tolerance(board: Board) -> float:
    """The speed 1.5 cycles of pulse width are worth on the linear part of the curve, rad/s (an edge raised
    from Python lands on the next cycle: a width is one cycle long or short at most)."""
    d = board.drive
    return 1.5 * w_max(board) * CYCLE_US / (d.full_speed_offset_us - d.dead_band_us)


def test_board_speed_is_the_datasheet_speed_at_the_servo_supply(board: Board) -> None:
    """no_load_rpm is the spec table's, interpolated linearly to servo_supply_mv (4.8-6 V)."""
    volts = board.drive.servo_supply_mv / 1000
    assert 4.8 <= volts <= 6.0, "the FS90R is specified for 4.8-6 V"
    expected = RPM_AT_4V8 + (volts - 4.8) / (6.0 - 4.8) * (RPM_AT_6V - RPM_AT_4V8)
    assert board.drive.no_load_rpm == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("offset_us, fraction", [
    (0, 0.0),          # the rest point
    (44, 0.0),         # inside the +-45 us dead band (V2.0)
    (-44, 0.0),
    (500, 1.0),        # 2.0 ms: full speed CCW
    (-500, -1.0),      # 1.0 ms: full speed CW
    (700, 1.0),        # beyond full speed: saturated (2.2 ms, inside the 0.7-2.3 ms range)
], ids=["neutral", "dead-band-ccw", "dead-band-cw", "full-ccw", "full-cw", "saturated"])
def test_pulse_width_sets_the_datasheet_speed(wheels: Wheels, board: Board, offset_us: float,
                                              fraction: float) -> None:
    wheels.frames(board.drive.neutral_us + offset_us, 0, 1)
    # A width lands on the host's cycles: one cycle off at the full-speed point.
    expected = fraction * w_max(board)
    assert wheels.bench.drive.shaft_target(LEFT) == pytest.approx(expected, abs=width_tolerance(board))
    measured = wheels.bench.drive.last_pulse_us(LEFT)
    assert measured == pytest.approx(board.drive.neutral_us + offset_us, abs=0.1)


def test_speed_is_linear_between_the_dead_band_and_full_speed(wheels: Wheels, board: Board) -> None:
    """The board file's stated curve: 0 at the dead band's edge, full speed at the full-speed offset."""
    d = board.drive
    for offset in (100, 250, 400, -300):
        wheels.frames(d.neutral_us + offset, 0, 1)
        fraction = (abs(offset) - d.dead_band_us) / (d.full_speed_offset_us - d.dead_band_us)
        expected = math.copysign(fraction * w_max(board), offset)
        assert wheels.bench.drive.shaft_target(LEFT) == pytest.approx(expected, abs=width_tolerance(board))


def test_response_is_first_order_with_the_board_time_constant(wheels: Wheels, board: Board) -> None:
    """After a step to full speed the shaft has covered 1 - exp(-t / tau) of the way at every t (probed at
    the end of each frame, 0.6 tau to 4 tau after the step)."""
    tau = board.drive.tau_ms / 1000
    full = board.drive.neutral_us + board.drive.full_speed_offset_us
    bench = wheels.bench
    for _ in range(6):
        wheels.frames(full, 0, 1)
        t0 = wheels.falls[0][0]
        expected = w_max(board) * (1 - math.exp(-(wheels.now() - t0) / tau))
        assert bench.drive.shaft_speed(LEFT) == pytest.approx(expected, rel=RESPONSE_TOLERANCE)


def test_no_pulses_unpower_the_motor_after_the_longest_frame(wheels: Wheels, board: Board) -> None:
    d = board.drive
    wheels.frames(d.neutral_us + d.full_speed_offset_us, 0, 5)
    last_rise = wheels.falls[-1][0] - (d.neutral_us + d.full_speed_offset_us) * 1e-6
    bench = wheels.bench
    bench.run_for(last_rise + d.frame_max_us * 1e-6 - wheels.now() - 1e-4)
    assert bench.drive.shaft_target(LEFT) > 0, "still powered just before frame_max"
    bench.run_for(2e-4)
    assert bench.drive.shaft_target(LEFT) == 0, "no pulse within frame_max: the motor is off"
    speed, t1 = bench.drive.shaft_speed(LEFT), wheels.now()
    bench.run_for(d.tau_ms / 1000)
    expected = speed * math.exp(-(wheels.now() - t1) / (d.tau_ms / 1000))
    assert bench.drive.shaft_speed(LEFT) == pytest.approx(expected, rel=RESPONSE_TOLERANCE), "coasts with tau"


def test_a_pulse_outside_the_range_is_logged(wheels: Wheels, board: Board) -> None:
    wheels.frames(board.drive.pulse_max_us + 100, 0, 1)
    assert wheels.bench.part_violations(SERVO_PARTS[LEFT]) == 1
    assert wheels.bench.drive.shaft_target(LEFT) == pytest.approx(w_max(board)), "saturated"


def test_a_short_frame_is_logged(wheels: Wheels, board: Board) -> None:
    wheels.frames(board.drive.neutral_us, 0, 3, frame_s=board.drive.frame_min_us * 1e-6 / 2)
    assert wheels.bench.part_violations(SERVO_PARTS[LEFT]) == 1, "logged once, counted"


def test_frames_in_range_are_not_logged(wheels: Wheels, board: Board) -> None:
    wheels.frames(board.drive.neutral_us + 200, board.drive.neutral_us - 200, 10)
    assert [wheels.bench.part_violations(p) for p in SERVO_PARTS] == [0, 0]


@pytest.mark.parametrize("drop, key", [("tau_ms", "tau_ms"), ("dead_band_us", "dead_band_us")])
def test_bad_config_is_refused_naming_the_key(new_bench: Callable[..., Bench], board: Board, drop: str,
                                              key: str) -> None:
    words = [w for w in servo_config(board.drive).split() if not w.startswith(f"{drop}=")]
    with new_bench() as bench, pytest.raises(BenchError, match=key):
        bench.add_part(HOST, "servo", "s", " ".join(words))
