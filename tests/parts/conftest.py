"""Chip models on a bare bench: one host board that only sleeps (test image "idle"), the parts on it,
and their pins driven and read directly through the bench's IRQs (no firmware in the way).

Timing words the tests use: raises with no run in between happen in the same CPU cycle of the host
board (as one port write would); `settle()` runs long enough (1 µs, 16 cycles at 16 MHz) for every
datasheet delay (set-up, hold, propagation: all ≤ 36 ns at 5 V) to be long over.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path

import pytest

from ledloc.board.description import Board
from ledloc.build import test_image
from ledloc.emu.air import Air
from ledloc.emu.bench import Bench, BoardImage
from ledloc.testing.plugin import Settings

HOST = "host"          # the bench's only board, where the parts live
LATCH = "latch0"
DECODER = "decoder"
SETTLE_S = 1e-6        # ≫ any 74HC set-up, hold or propagation time
MAX_STEP_RUNS = 64     # bound on the one-cycle runs needed to move the host on by a few cycles
STEPS_PER_CYCLE = 4    # run in quarter cycles so that the host stops on the cycle asked for


def host_image(board: Board, elf: Path) -> BoardImage:
    """The idle test image as the host board (test images are built against the scanner header)."""
    mcu = board.scanner
    return BoardImage(name=HOST, elf=elf, mcu=mcu.mcu, f_cpu_hz=mcu.f_cpu_hz, revision=board.revision,
                      role="scanner", vcc_mv=mcu.vcc_mv, avcc_mv=mcu.vcc_mv, aref_mv=mcu.vcc_mv)


class Part:
    """One chip model on a bench, its pins driven and read by IRQ name."""

    def __init__(self, bench: Bench, name: str):
        self.bench = bench
        self.name = name

    def pin(self, irq: str) -> str:
        return f"{self.name}.{irq}"

    def drive(self, irq: str, level: int) -> None:
        self.bench.irq_raise(self.pin(irq), level)

    def level(self, irq: str) -> int:
        return self.bench.irq_value(self.pin(irq))

    def floating(self, irq: str) -> bool:
        return self.bench.irq_floating(self.pin(irq))

    def settle(self) -> None:
        self.bench.run_for(SETTLE_S)

    def run_cycles(self, cycles: int) -> int:
        """Run until the host board is at least `cycles` CPU cycles on; returns how many it moved."""
        start = self.bench.cycles(HOST)
        period_s = 1 / self.bench.frequency(HOST) / STEPS_PER_CYCLE
        for _ in range(MAX_STEP_RUNS * STEPS_PER_CYCLE):
            moved = self.bench.cycles(HOST) - start
            if moved >= cycles:
                return moved
            self.bench.run_for(period_s)
        raise AssertionError(f"the host board did not move on {cycles} cycles in {MAX_STEP_RUNS} runs")

    def violations(self) -> int:
        return self.bench.part_violations(self.name)

    def log_lines(self) -> list[str]:
        """The bench log lines about this part since the last read (reading drains the log)."""
        return [line for line in self.bench.log().splitlines() if self.name in line]


class Latch(Part):
    """A 74HC574: D0..D7, CP, OE (active low) in; Q0..Q7 out."""

    def put(self, byte: int) -> None:
        """D0..D7 = byte, all in the same CPU cycle."""
        for bit in range(8):
            self.drive(f"D{bit}", (byte >> bit) & 1)

    def load(self, byte: int) -> None:
        """A clean load: CP LOW with the byte on D, then a CP rising edge well after the set-up time."""
        self.drive("CP", 0)
        self.put(byte)
        self.settle()
        self.drive("CP", 1)
        self.settle()

    def q(self) -> int:
        return sum(self.level(f"Q{bit}") << bit for bit in range(8))

    def q_floating(self) -> list[bool]:
        return [self.floating(f"Q{bit}") for bit in range(8)]


class Decoder(Part):
    """A 74HC138: A0..A2, E1, E2 (active low), E3 (active high) in; Y0..Y7 (active low) out."""

    def address(self, a: int) -> None:
        """A0..A2 = a, all in the same CPU cycle."""
        for bit in range(3):
            self.drive(f"A{bit}", (a >> bit) & 1)

    def enables(self, e1: int, e2: int, e3: int) -> None:
        for irq, level in (("E1", e1), ("E2", e2), ("E3", e3)):
            self.drive(irq, level)

    def y(self) -> tuple[int, ...]:
        return tuple(self.level(f"Y{j}") for j in range(8))


@pytest.fixture(scope="session")
def new_bench(board: Board, firmware: dict[str, Path], ledloc_settings: Settings) -> Callable[..., Bench]:
    """new_bench(seed=None, strict=True): a fresh bench with only the idle host board (seed None:
    --bench-seed); the caller closes it."""
    image = host_image(board, test_image(board, "idle"))

    def make(seed: int | None = None, strict: bool = True) -> Bench:
        bench = Bench([image], seed=ledloc_settings.seed if seed is None else seed, strict=strict)
        Air.attach(bench)  # the radio parts' medium, seen from Python (packets, fault plan)
        return bench

    return make


@pytest.fixture(scope="session")
def new_latch(new_bench: Callable[..., Bench]) -> Callable[..., AbstractContextManager[Latch]]:
    """`with new_latch(seed=None, strict=True, config="") as latch:` a 74HC574 on a fresh bench (one per
    hypothesis example); strict=False to let a run go on after a set-up/hold violation."""

    @contextmanager
    def make(seed: int | None = None, strict: bool = True, config: str = "") -> Iterator[Latch]:
        with new_bench(seed, strict) as bench:
            bench.add_part(HOST, "hc574", LATCH, config)
            yield Latch(bench, LATCH)

    return make


@pytest.fixture(scope="session")
def new_decoder(new_bench: Callable[..., Bench]) -> Callable[..., AbstractContextManager[Decoder]]:
    """`with new_decoder(config="", strict=False) as decoder:` a 74HC138 on a fresh bench. Not strict by
    default: the function-table tests change the address while the decoder is enabled on purpose
    (a race the model logs); the races themselves are tested on strict benches."""

    @contextmanager
    def make(config: str = "", seed: int | None = None, strict: bool = False) -> Iterator[Decoder]:
        with new_bench(seed, strict) as bench:
            bench.add_part(HOST, "hc138", DECODER, config)
            yield Decoder(bench, DECODER)

    return make


@pytest.fixture
def host_bench(new_bench: Callable[..., Bench]) -> Iterator[Bench]:
    """A fresh bench with the idle host board and no parts."""
    with new_bench() as bench:
        yield bench


@pytest.fixture
def latch(new_latch: Callable[..., AbstractContextManager[Latch]]) -> Iterator[Latch]:
    with new_latch() as part:
        yield part


@pytest.fixture
def decoder(new_decoder: Callable[..., AbstractContextManager[Decoder]]) -> Iterator[Decoder]:
    with new_decoder() as part:
        yield part


@pytest.fixture
def tied_decoder(new_decoder: Callable[..., AbstractContextManager[Decoder]]) -> Iterator[Decoder]:
    """A 74HC138 wired as on rev-a: E1 and E2 tied to GND."""
    with new_decoder("e1=0 e2=0") as part:
        yield part


class Wheels:
    """The two servo parts' signal inputs (bench.drive attached), driven from Python as a firmware would
    drive the pins: one pulse per wheel and frame, both ending together at the frame's widest pulse (so
    both wheels' targets change at one instant); the bench runs in between, so the edges land on the host
    board's cycles."""

    PARTS = ("servo_left", "servo_right")

    def __init__(self, bench: Bench, board: str = HOST):
        self.bench = bench
        self.board = board
        # (time s, wheel 0/1, width us) of every falling edge; the width as the servo part timed it (the
        # edges land on the host's cycles: tests/parts/test_servo.py checks it within one cycle).
        self.falls: list[tuple[float, int, float]] = []

    def now(self) -> float:
        """The parts' board's present, s: its cycle count, the parts' own clock."""
        return self.bench.cycles(self.board) / self.bench.frequency(self.board)

    def frames(self, left_us: float, right_us: float, count: int, frame_s: float = 0.02) -> None:
        """count frames of pulses left_us / right_us (0: no pulse on that wheel), frame_s apart."""
        widths = {wheel: w * 1e-6 for wheel, w in enumerate((left_us, right_us)) if w > 0}
        longest = max(widths.values(), default=0.0)
        for _ in range(count):
            elapsed = 0.0
            for wheel, width in sorted(widths.items(), key=lambda item: -item[1]):
                self.bench.run_for(longest - width - elapsed)
                elapsed = longest - width
                self.bench.irq_raise(f"{self.PARTS[wheel]}.PWM", 1)
            self.bench.run_for(longest - elapsed)
            for wheel in widths:
                self.bench.irq_raise(f"{self.PARTS[wheel]}.PWM", 0)
                self.falls.append((self.now(), wheel, self.bench.drive.last_pulse_us(wheel)))
            self.bench.run_for(frame_s - longest)
