"""74HC574 (octal D-type flip-flop, positive-edge trigger, 3-state) against its datasheet.

Function table (Nexperia 74HC574 table "Function table"; TI CD74HC574 "Device Functional Modes"):

    OE  CP  Dn | internal  Qn
    L   ↑   l  |    L      L     load and read register
    L   ↑   h  |    H      H
    H   ↑   l  |    L      Z     load register and disable outputs
    H   ↑   h  |    H      Z
    L   not ↑  |  no change      (CP LOW, HIGH or falling)
    H   not ↑  |  no change  Z

l/h: the level one set-up time before the LOW→HIGH CP transition. The register is undefined at
power-up. Set-up (≈12–20 ns) and hold (≈5 ns) are far below one AVR cycle (62.5 ns at 16 MHz), so
they can only be broken by a D change in the very cycle of a CP rising edge: the model counts and logs
that, and nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ledloc.emu.bench import BenchError, StrictModeViolation

pytestmark = pytest.mark.emulator_only

WALKING = [1 << bit for bit in range(8)] + [0xFF ^ (1 << bit) for bit in range(8)]
BYTES = [0x00, 0xFF, *WALKING, 0xA5, 0x5A]
PAIRS = [(0x00, 0xFF), (0xFF, 0x00), (0xA5, 0x5A), (0x01, 0x80)]
SEEDS = [0, 1, 7, 2024, 2**32 + 5]
OTHER_SEEDS = [1, 2, 3, 4, 5]
# At least this many CPU cycles between a D change and the CP rising edge. (The idle host, asleep, moves
# on 2 cycles per simavr step, so "1" runs as 2: no smaller gap can be made on it.)
GAPS = [1, 3, 16]
EXAMPLES = 25
byte_id = "{:#04x}".format


def start(latch) -> None:
    """OE LOW (outputs on), CP LOW; register contents untouched."""
    latch.drive("OE", 0)
    latch.drive("CP", 0)
    latch.settle()


def assert_shows(latch, byte: int) -> None:
    assert latch.q_floating() == [False] * 8, "OE is LOW: every Q must be driven"
    assert latch.q() == byte, f"Q = {latch.q():#04x}, the register holds {byte:#04x}"


def assert_floats(latch) -> None:
    assert latch.q_floating() == [True] * 8, "OE is HIGH: every Q must be high-impedance"


def register(latch) -> int:
    """The stored byte, read the datasheet's other way: OE HIGH then LOW again shows it on Q."""
    latch.drive("OE", 1)
    latch.settle()
    latch.drive("OE", 0)
    latch.settle()
    assert latch.q_floating() == [False] * 8
    return latch.q()


# -- loading: only a LOW→HIGH CP transition loads D --------------------------------------------------
@pytest.mark.parametrize("byte", BYTES, ids=byte_id)
def test_rising_edge_loads_d_into_the_register(latch, byte):
    start(latch)
    latch.load(0xFF ^ byte)  # every bit must change
    latch.load(byte)
    assert register(latch) == byte
    assert latch.violations() == 0


@pytest.mark.parametrize("byte", BYTES, ids=byte_id)
def test_q_shows_the_loaded_byte_right_after_the_edge_while_oe_low(latch, byte):
    """Rows "L ↑ l → L" and "L ↑ h → H": Q follows the register with OE held LOW throughout."""
    start(latch)
    latch.load(0xFF ^ byte)  # every bit must change
    latch.load(byte)
    assert_shows(latch, byte)


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.lists(st.integers(0, 255), min_size=1, max_size=12))
def test_each_rising_edge_loads_the_byte_then_on_d(new_latch, values):
    with new_latch() as latch:
        start(latch)
        for byte in values:
            latch.load(byte)
            assert register(latch) == byte
        assert latch.violations() == 0


@pytest.mark.parametrize(("held", "offered"), PAIRS, ids=lambda b: f"{b:#04x}")
def test_falling_edge_does_not_load(latch, held, offered):
    start(latch)
    latch.load(held)
    before = latch.q()
    latch.put(offered)
    latch.settle()
    latch.drive("CP", 0)
    latch.settle()
    assert latch.q() == before, "Q changed without a CP rising edge"
    assert register(latch) == held


@pytest.mark.parametrize("cp", [0, 1], ids=["cp-low", "cp-high"])
@pytest.mark.parametrize(("held", "offered"), PAIRS, ids=lambda b: f"{b:#04x}")
def test_steady_cp_does_not_load(latch, cp, held, offered):
    """D changes while CP stays put, and CP raised again at the level it already has, load nothing."""
    start(latch)
    latch.load(held)
    latch.drive("CP", cp)
    latch.settle()
    before = latch.q()
    latch.put(offered)
    latch.settle()
    assert latch.q() == before, "Q changed with D while CP was steady"
    latch.drive("CP", cp)  # the same level again is no transition
    latch.settle()
    assert latch.q() == before, "Q changed on a CP raise at the level CP already had"
    assert register(latch) == held
    assert latch.violations() == 0


# -- OE: 3-state outputs, independent of the register -----------------------------------------------
@pytest.mark.parametrize("byte", [0x00, 0xFF, 0xA5, 0x3C], ids=byte_id)
def test_oe_high_floats_every_output_and_keeps_the_data(latch, byte):
    start(latch)
    latch.load(byte)
    latch.drive("OE", 1)
    latch.settle()
    assert_floats(latch)
    latch.drive("OE", 0)
    latch.settle()
    assert_shows(latch, byte)


@pytest.mark.parametrize(("old", "new"), PAIRS, ids=lambda b: f"{b:#04x}")
def test_load_while_oe_high_appears_when_oe_goes_low(latch, old, new):
    start(latch)
    latch.load(old)
    latch.drive("OE", 1)
    latch.settle()
    latch.load(new)
    assert_floats(latch)
    latch.drive("OE", 0)
    latch.settle()
    assert_shows(latch, new)


@dataclass
class Reference:
    """The function table as a state machine; `stored` is None while the register is undefined."""

    cp: int = 0
    oe: int = 0
    d: int = 0
    stored: int | None = None

    def apply(self, pin: str, value: int) -> None:
        if pin == "CP" and self.cp == 0 and value == 1:
            self.stored = self.d
        setattr(self, pin.lower(), value)


OPS = st.one_of(st.tuples(st.just("D"), st.integers(0, 255)),
                st.tuples(st.sampled_from(["CP", "OE"]), st.integers(0, 1)))


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.lists(OPS, min_size=1, max_size=24))
def test_any_sequence_follows_the_function_table(new_latch, ops):
    """Each input change in its own cycles (set-up and hold met): Q is the table's after every step."""
    with new_latch() as latch:
        start(latch)
        latch.put(0)
        latch.settle()
        ref = Reference()
        for pin, value in ops:
            if pin == "D":
                latch.put(value)
            else:
                latch.drive(pin, value)
            ref.apply(pin, value)
            latch.settle()
            if ref.oe:
                assert_floats(latch)
            elif ref.stored is None:
                assert latch.q_floating() == [False] * 8
            else:
                assert_shows(latch, ref.stored)
        assert latch.violations() == 0


# -- power-up: undefined, so drawn from the bench seed — the same for the same seed -----------------
def power_up_q(new_latch, seed: int) -> int:
    with new_latch(seed) as latch:
        latch.drive("OE", 0)  # only OE: CP and D untouched
        latch.settle()
        assert latch.q_floating() == [False] * 8
        return latch.q()


@pytest.mark.parametrize("seed", SEEDS)
def test_power_up_contents_are_reproducible_for_a_seed(new_latch, seed):
    assert power_up_q(new_latch, seed) == power_up_q(new_latch, seed)


def test_power_up_contents_depend_on_the_seed(new_latch):
    first = power_up_q(new_latch, 0)
    others = {seed: power_up_q(new_latch, seed) for seed in OTHER_SEEDS}
    assert any(q != first for q in others.values()), (
        f"seed 0 and seeds {OTHER_SEEDS} all power up as {first:#04x}: not drawn from the seed")


# -- set-up/hold: broken only by a D change in the cycle of a CP rising edge ------------------------
@pytest.mark.parametrize("order", ["d-then-cp", "cp-then-d"])
@pytest.mark.parametrize("bit", range(8))
def test_d_change_in_the_cycle_of_a_cp_rising_edge_is_a_violation(new_latch, bit, order):
    with new_latch(strict=False) as latch:
        same_cycle_violation(latch, bit, order)


def same_cycle_violation(latch, bit, order):
    start(latch)
    latch.put(0x00)
    latch.settle()
    latch.log_lines()
    before = latch.violations()
    steps = [(f"D{bit}", 1), ("CP", 1)]
    for pin, level in steps if order == "d-then-cp" else reversed(steps):
        latch.drive(pin, level)  # no run in between: the same CPU cycle
    latch.settle()
    assert latch.violations() - before == 1
    assert latch.log_lines(), f"the violation must be logged under '{latch.name}'"


@pytest.mark.parametrize("order", ["d-then-cp", "cp-then-d"])
def test_strict_mode_stops_the_bench_on_a_set_up_hold_violation(latch, order):
    """The latched value is undefined on the chip: on the default, strict bench the run stops there,
    naming the latch and the D pin, instead of going on with the model's choice."""
    with pytest.raises(StrictModeViolation, match=r"part 'latch0' .*set-up/hold violation: D3 changed"):
        same_cycle_violation(latch, 3, order)


def test_a_clean_load_passes_strict_mode(latch):
    start(latch)
    latch.load(0x3C)
    assert register(latch) == 0x3C and latch.violations() == 0


# -- floating inputs: the pull resistor's level, else the last level ----------------------------------
def test_a_floating_input_with_a_pull_resistor_reads_the_pull(new_latch):
    """CP pulled HIGH (pull_cp=1) that floats while LOW is a rising edge: it loads D."""
    with new_latch(config="pull_cp=1") as latch:
        latch.drive("CP", 0)
        latch.put(0xA5)
        latch.settle()
        latch.bench.irq_raise_floating(latch.pin("CP"))
        latch.settle()
        assert register(latch) == 0xA5
        assert latch.log_lines() == [], "a pulled input floating is a defined level, nothing to report"


def test_a_floating_input_without_a_pull_keeps_its_last_level(latch):
    latch.drive("CP", 0)
    latch.put(0x5A)
    latch.settle()
    latch.drive("CP", 1)
    latch.settle()
    latch.put(0xFF)
    latch.drive("CP", 0)
    latch.settle()
    latch.bench.irq_raise_floating(latch.pin("CP"))
    latch.settle()
    assert register(latch) == 0x5A, "CP floating kept LOW: no edge, no load"
    assert any("without a pull resistor" in line for line in latch.log_lines())


def test_a_pulled_up_oe_floats_the_outputs_from_power_up(new_latch):
    """OE pulled HIGH and never driven: the outputs are off from power-up on (the same rule)."""
    with new_latch(config="pull_oe=1") as latch:
        assert all(latch.q_floating())


@pytest.mark.parametrize("config", ["pull_cp=2", "pull_cp=1 pull_cp=0", "pull_q0=1"])
def test_a_bad_pull_is_refused_by_key(host_bench, config):
    key = config.split(" ")[-1].split("=")[0]
    with pytest.raises(BenchError, match=rf"\b{key}\b"):
        host_bench.add_part("host", "hc574", "latch0", config)


@pytest.mark.parametrize("side", ["before", "after"])
@pytest.mark.parametrize("cycles", GAPS)
def test_d_change_cycles_away_from_the_edge_is_clean(latch, side, cycles):
    """One cycle (62.5 ns) exceeds both set-up and hold: before the edge D is loaded, after it not."""
    old, new = 0x5A, 0xA5
    start(latch)
    latch.put(old)
    latch.settle()
    latch.log_lines()
    if side == "before":
        latch.put(new)
        assert latch.run_cycles(cycles) >= cycles
        latch.drive("CP", 1)
    else:
        latch.drive("CP", 1)
        assert latch.run_cycles(cycles) >= cycles
        latch.put(new)
    latch.settle()
    assert latch.violations() == 0
    assert latch.log_lines() == []
    assert register(latch) == (new if side == "before" else old)


def test_d_change_in_the_cycle_of_a_cp_falling_edge_is_clean(latch):
    """Set-up and hold are referred to the rising edge only."""
    start(latch)
    latch.load(0x0F)
    latch.log_lines()
    latch.put(0xF0)
    latch.drive("CP", 0)
    latch.settle()
    assert latch.violations() == 0
    assert latch.log_lines() == []
    assert register(latch) == 0x0F


def test_d_raised_unchanged_in_the_cycle_of_a_cp_rising_edge_is_clean(latch):
    """A port write that rewrites D with the level it already has is no D transition."""
    start(latch)
    latch.put(0xC3)
    latch.settle()
    latch.log_lines()
    latch.put(0xC3)
    latch.drive("CP", 1)
    latch.settle()
    assert latch.violations() == 0
    assert latch.log_lines() == []
    assert register(latch) == 0xC3


# -- configuration: the 74HC574 takes none ----------------------------------------------------------
@pytest.mark.parametrize("config", ["bogus=1", "e1=0"])  # an hc138 key is no hc574 key
def test_a_config_key_is_refused_by_name(host_bench, config):
    key = config.split("=")[0]
    with pytest.raises(BenchError, match=rf"\b{key}\b"):
        host_bench.add_part("host", "hc574", "latch0", config)
