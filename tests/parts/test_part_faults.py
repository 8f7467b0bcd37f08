"""Faults injected into the display chips through lle_part_set (Bench.set_part), against what the fault
is physically:

- a 74HC574 output stuck at LOW or HIGH (shorted to a rail, a dead output stage) drives that level
  whatever D, CP and OE do — it is no longer a 3-state output; the flip-flop behind it still loads
  (function table: the register is loaded on CP rising edges independently of OE), so clearing the
  fault shows the stored data;
- an open LED never conducts; a dead column transistor (sink net) conducts for no LED on it; the
  LEDs that conduct are otherwise those whose anode net is HIGH and sink net LOW (the matrix rule).

The matrix tests use the board file's wiring (ledloc.emu.wiring.wire_display: latches, DECODER, MATRIX) on
an idle scanner board and drive the latches and the decoder through their IRQs, so the expected lit set
follows from matrix_map (which LED hangs on which anode and sink net) and nothing else.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path

import pytest

from ledloc.board.description import Board
from ledloc.board.wiring import LATCH_BITS, matrix_map
from ledloc.build import test_image as built_test_image
from ledloc.emu.bench import Bench, BenchError
from ledloc.emu.light import LDR_PART, Light, ldr_config
from ledloc.emu.wiring import DECODER, MATRIX, latch_name, wire_display

from .conftest import LATCH, Decoder, Latch, host_image
from .test_hc574 import register, start

pytestmark = pytest.mark.emulator_only

SCANNER = "scanner"
STUCK_BIT = 3
DEAD_LED = (5, 9)   # (row, col): any LED; its nets follow from the board file
DEAD_SINK = 2


# ------------------------------------------------------------------------------------ 74HC574


def q_bit(latch: Latch, bit: int) -> tuple[int, bool]:
    return latch.level(f"Q{bit}"), latch.floating(f"Q{bit}")


@pytest.mark.parametrize("level", [0, 1], ids=["stuck-low", "stuck-high"])
def test_stuck_output_drives_its_level_whatever_d_cp_and_oe_do(latch: Latch, level: int) -> None:
    start(latch)
    other = 1 - level
    latch.load(other << STUCK_BIT)
    latch.bench.set_part(LATCH, stuck=[(STUCK_BIT, level)])
    assert q_bit(latch, STUCK_BIT) == (level, False), "the fault shows at once"
    for byte in (0x00, 0xFF, 0xA5, 0x5A):
        latch.load(byte)
        expected = byte & ~(1 << STUCK_BIT) | level << STUCK_BIT
        assert latch.q() == expected, f"loaded {byte:#04x}: the other outputs follow the register"
        latch.put(byte ^ 0xFF)  # D changes without a clock edge change nothing
        latch.settle()
        assert latch.q() == expected
    latch.drive("OE", 1)
    latch.settle()
    floating = latch.q_floating()
    assert floating == [bit != STUCK_BIT for bit in range(LATCH_BITS)], "OE HIGH floats all but the stuck pin"
    assert q_bit(latch, STUCK_BIT) == (level, False)


def test_the_register_still_loads_and_clearing_shows_it(latch: Latch) -> None:
    start(latch)
    latch.bench.set_part(LATCH, stuck=[(STUCK_BIT, 1), (0, 0)])
    latch.load(0x01)  # bit 3 LOW and bit 0 HIGH in the register, the opposite of the faults
    assert latch.q() == 0x08
    latch.bench.set_part(LATCH, stuck=None)
    assert latch.q() == 0x01 and latch.q_floating() == [False] * LATCH_BITS
    assert register(latch) == 0x01


def test_clearing_under_oe_high_floats_the_pin_again(latch: Latch) -> None:
    start(latch)
    latch.load(0x00)
    latch.bench.set_part(LATCH, stuck=f"{STUCK_BIT}:1")
    latch.drive("OE", 1)
    latch.settle()
    latch.bench.set_part(LATCH, stuck="none")
    assert latch.q_floating() == [True] * LATCH_BITS


def test_setting_a_fault_raises_only_the_outputs_that_change(latch: Latch) -> None:
    start(latch)
    latch.load(1 << STUCK_BIT)
    bench = latch.bench
    watches = [bench.watch(latch.pin(f"Q{bit}")) for bit in range(LATCH_BITS)]
    bench.set_part(LATCH, stuck=[(STUCK_BIT, 1)])  # the level it already shows: nothing to raise
    assert [len(bench.watch_trace(w)) for w in watches] == [0] * LATCH_BITS
    bench.set_part(LATCH, stuck=[(STUCK_BIT, 0)])
    counts = [len(bench.watch_trace(w)) for w in watches]
    assert counts == [int(bit == STUCK_BIT) for bit in range(LATCH_BITS)]
    assert bench.watch_trace(watches[STUCK_BIT])[0] == (bench.board_now_ns("host"), 0), "at the present"


def test_a_refused_value_leaves_the_faults_as_they_were(latch: Latch) -> None:
    start(latch)
    latch.load(0x00)
    latch.bench.set_part(LATCH, stuck=[(STUCK_BIT, 1)])
    with pytest.raises(BenchError):
        latch.bench.set_part(LATCH, stuck=[(1, 1), (9, 1)])
    assert latch.q() == 1 << STUCK_BIT


# ------------------------------------------------------------------------------------ matrix


@pytest.fixture
def display(board: Board, firmware: dict[str, Path]) -> Iterator[Bench]:
    """An idle scanner board with the display chips wired from the board file."""
    image = dataclasses.replace(host_image(board, built_test_image(board, "idle")), name=SCANNER)
    with Bench([image]) as bench:
        wire_display(bench, board, SCANNER)
        yield bench


def drive_phase(bench: Bench, board: Board, phase: int, anodes: int = 0xFF) -> None:
    """Every latch loaded with `anodes` (bit b -> Q b HIGH), the decoder selecting `phase` (Y phase LOW)."""
    for k in range(len(board.matrix.latches)):
        Latch(bench, latch_name(k)).load(anodes)
    decoder = Decoder(bench, DECODER)
    decoder.drive("E3", 0)  # the address changes with the decoder off, as firmware must (no race)
    decoder.settle()
    decoder.address(phase)
    decoder.settle()
    decoder.drive("E3", 1)
    decoder.settle()


def lit_now(bench: Bench) -> set[int]:
    _, bitmaps = bench.matrix_timeline(MATRIX)
    return lit_of(bitmaps[-1])


def lit_of(bitmap: bytes) -> set[int]:
    return {i for i in range(8 * len(bitmap)) if bitmap[i // 8] >> (i % 8) & 1}


def conducting(board: Board, phase: int) -> set[int]:
    """The matrix rule with every anode HIGH: the LEDs on the sink net the decoder pulls LOW."""
    return {i for i, (_, sink) in enumerate(matrix_map(board)) if sink == phase}


def nets_conduct(bench: Bench, board: Board, led: int) -> bool:
    """The LED's anode net (a latch output) is HIGH and its sink net (a decoder output) LOW now."""
    anode, sink = matrix_map(board)[led]
    latch, bit = divmod(anode, LATCH_BITS)
    return bench.irq_value(f"{latch_name(latch)}.Q{bit}") == 1 and bench.irq_value(f"{DECODER}.Y{sink}") == 0


def test_dead_led_never_conducts_while_its_nets_do(display: Bench, board: Board) -> None:
    dead = DEAD_LED[0] * board.matrix.cols + DEAD_LED[1]
    display.set_part(MATRIX, dead_leds=[dead])
    dead_phase = matrix_map(board)[dead][1]
    for phase in range(board.matrix.decoder_phases):
        drive_phase(display, board, phase)
        assert lit_now(display) == conducting(board, phase) - {dead}
        if phase == dead_phase:
            assert nets_conduct(display, board, dead), "the test must drive the dead LED's nets"
    _, bitmaps = display.matrix_timeline(MATRIX)
    assert all(dead not in lit_of(b) for b in bitmaps), "never in the timeline"


def test_a_fault_changes_the_lit_set_at_the_present(display: Bench, board: Board) -> None:
    dead = DEAD_LED[0] * board.matrix.cols + DEAD_LED[1]
    drive_phase(display, board, matrix_map(board)[dead][1])
    assert dead in lit_now(display)
    for dead_leds, lit in (([dead], False), (None, True)):
        display.set_part(MATRIX, dead_leds=dead_leds)
        t_ns, bitmaps = display.matrix_timeline(MATRIX)
        assert t_ns[-1] == display.board_now_ns(SCANNER)
        assert (dead in lit_of(bitmaps[-1])) == lit
        display.run_for(1e-6)


def test_dead_sink_removes_every_led_on_it(display: Bench, board: Board) -> None:
    display.set_part(MATRIX, dead_sinks=[DEAD_SINK])
    on_dead_sink = conducting(board, DEAD_SINK)
    assert on_dead_sink, "the board file hangs LEDs on that sink net"
    for phase in range(board.matrix.decoder_phases):
        drive_phase(display, board, phase)
        assert lit_now(display) == (set() if phase == DEAD_SINK else conducting(board, phase))
    display.set_part(MATRIX, dead_sinks=None)
    drive_phase(display, board, DEAD_SINK)
    assert lit_now(display) == on_dead_sink


# ------------------------------------------------------------------------------------ refusals


@pytest.fixture
def every_kind(board: Board, firmware: dict[str, Path]) -> Iterator[Bench]:
    """One idle board with a latch, a decoder, the matrix and the LDR part (configured from the board
    file)."""
    image = host_image(board, built_test_image(board, "idle"))
    with Bench([image]) as bench:
        bench.add_part(image.name, "hc574", LATCH)
        bench.add_part(image.name, "hc138", DECODER)
        led_map = ",".join(f"{a}:{s}" for a, s in matrix_map(board))
        bench.add_part(image.name, "matrix", MATRIX,
                       f"rows={board.matrix.rows} cols={board.matrix.cols} map={led_map}")
        bench.add_part(image.name, "ldr", LDR_PART, ldr_config(board))
        Light.attach(bench)
        yield bench


BAD_VALUES = [
    # part, key, value, what the reason must say the key allows
    (LATCH, "stuck", "8:1", r"bit 0\.\.7"),
    (LATCH, "stuck", "3:2", r"level in \[0, 1\]"),
    (LATCH, "stuck", "3:0.5", r"level in \[0, 1\]"),
    (LATCH, "stuck", "3", r"needs ':<value>'.*stuck=<bit 0\.\.7>"),
    (LATCH, "stuck", "3:1,3:0", r"given twice"),
    (LATCH, "stuck", "3:1,", r"bit 0\.\.7"),
    (MATRIX, "dead_leds", "256", r"LED 0\.\.255"),
    (MATRIX, "dead_leds", "-1", r"LED 0\.\.255"),
    (MATRIX, "dead_leds", "4:1", r"takes no ':<value>'"),
    (MATRIX, "dead_sinks", "16", r"sink net 0\.\.15"),
    (MATRIX, "dead_sinks", "one", r"sink net 0\.\.15"),
    (LDR_PART, "dead", "8", r"LDR 0\.\.7"),
    (LDR_PART, "stuck", "0:-1", r"ohm >= 0"),
    (LDR_PART, "stuck", "0", r"needs ':<value>'"),
    (LDR_PART, "flicker_hz", "-1", r"\[0, 10000\]"),
    (LDR_PART, "flicker_hz", "nan", r"\[0, 10000\]"),
    (LDR_PART, "flicker_hz", "20000", r"\[0, 10000\]"),
    (LDR_PART, "flicker_depth", "1.5", r"\[0, 1\]"),
    (LDR_PART, "flicker_depth", "-0.1", r"\[0, 1\]"),
]


@pytest.mark.parametrize(("part", "key", "value", "allowed"), BAD_VALUES,
                         ids=[f"{p}-{k}={v}" for p, k, v, _ in BAD_VALUES])
def test_every_property_refuses_a_bad_value_naming_part_key_and_range(every_kind: Bench, part: str, key: str,
                                                                       value: str, allowed: str) -> None:
    with pytest.raises(BenchError, match=rf"part '{part}'.*{key}.*{allowed}"):
        every_kind.set_part(part, **{key: value})


@pytest.mark.parametrize(("part", "known"), [(LATCH, "stuck"), (MATRIX, "dead_leds, dead_sinks"),
                                             (LDR_PART, "dead, stuck, flicker_hz, flicker_depth")])
def test_an_unknown_key_is_refused_with_the_keys_the_kind_has(every_kind: Bench, part: str,
                                                              known: str) -> None:
    with pytest.raises(BenchError, match=rf"part '{part}'.*unknown property 'colour'.*{known}"):
        every_kind.set_part(part, colour="red")


def test_unknown_parts_and_kinds_without_properties_are_refused(every_kind: Bench) -> None:
    with pytest.raises(BenchError, match="no part 'latch9'"):
        every_kind.set_part("latch9", stuck=None)
    with pytest.raises(BenchError, match=r"'decoder' \(hc138\) has no settable properties"):
        every_kind.set_part(DECODER, stuck=None)


def test_a_word_without_a_value_is_refused(every_kind: Bench) -> None:
    with pytest.raises(BenchError, match="'stuck' is not key=value"):
        every_kind._check(every_kind._lib.lle_part_set(every_kind._h, LATCH.encode(), b"stuck"))


def test_set_part_formats_values_as_words(every_kind: Bench) -> None:
    """Lists and tuples join with commas, pairs inside with ':', dicts as pairs, None as none; a word
    cannot hold whitespace."""
    every_kind.set_part(LATCH, stuck={1: 1, 2: 0})
    every_kind.irq_raise(f"{LATCH}.OE", 0)
    assert [every_kind.irq_value(f"{LATCH}.Q{b}") for b in (1, 2)] == [1, 0]
    every_kind.set_part(LDR_PART, stuck=[(0, 1234.5)])
    assert every_kind.light.resistance(0) == 1234.5
    every_kind.set_part(LDR_PART, stuck=[])
    assert every_kind.light.resistance(0) != 1234.5
    with pytest.raises(ValueError, match="one non-empty word"):
        every_kind.set_part(LATCH, stuck="1:1 2:0")
