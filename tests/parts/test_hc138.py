"""74HC138 (3-to-8 line decoder, inverting) against its datasheet.

Function table (Nexperia 74HC138 table "Function table"; TI CD74HC138 "Device Functional Modes"):

    E1  E2  E3 | A2 A1 A0 | Y0..Y7
    H   X   X  |  X  X  X | all H
    X   H   X  |  X  X  X | all H
    X   X   L  |  X  X  X | all H
    L   L   H  |  address | Y[address] L, the other seven H

It is combinational (no clock; A/E→Y ≈ 12–14 ns at 5 V, below one AVR cycle). On rev-a E1 and E2 are
tied to GND: the model takes that as config "e1=0 e2=0", and a raise on a tied input changes nothing
and is logged.
"""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ledloc.emu.bench import BenchError, StrictModeViolation

pytestmark = pytest.mark.emulator_only

ENABLES = list(itertools.product((0, 1), repeat=3))  # (E1, E2, E3)
ENABLE_ROWS = [pytest.param(*e, id="E1={}-E2={}-E3={}".format(*e)) for e in ENABLES]
ADDRESSES = range(8)
ALL_HIGH = (1,) * 8
GRAY = [0, 1, 3, 2, 6, 7, 5, 4, 0]  # one address line changes per step
WALKS = {"up": [*range(8), 0], "down": [*range(7, -1, -1)], "gray": GRAY, "jumps": [0, 7, 1, 6, 2, 5, 3, 4]}
EXAMPLES = 25


def expected_y(e1: int, e2: int, e3: int, a: int) -> tuple[int, ...]:
    """The datasheet's function table."""
    if not (e1 == 0 and e2 == 0 and e3 == 1):
        return ALL_HIGH
    return tuple(0 if j == a else 1 for j in range(8))


def show(y: tuple[int, ...]) -> str:
    return " ".join(f"Y{j}={v}" for j, v in enumerate(y))


@pytest.mark.parametrize("a", ADDRESSES, ids=lambda a: f"A={a}")
@pytest.mark.parametrize(("e1", "e2", "e3"), ENABLE_ROWS)
def test_function_table(decoder, e1, e2, e3, a):
    decoder.enables(e1, e2, e3)
    decoder.address(a)
    decoder.settle()
    want = expected_y(e1, e2, e3, a)
    assert decoder.y() == want, f"E1={e1} E2={e2} E3={e3} A={a}: got {show(decoder.y())}, want {show(want)}"
    assert not any(decoder.floating(f"Y{j}") for j in range(8)), "the 74HC138 has no 3-state outputs"


@pytest.mark.parametrize("walk", WALKS.values(), ids=WALKS.keys())
def test_outputs_follow_an_address_change_at_once(decoder, walk):
    """No clock and no run: the new address shows in the same cycle it is put on A0..A2."""
    decoder.enables(0, 0, 1)
    decoder.address(walk[0])
    decoder.settle()
    for a in walk[1:]:
        decoder.address(a)
        assert decoder.y() == expected_y(0, 0, 1, a), f"A={a}: got {show(decoder.y())}"
    decoder.settle()
    assert decoder.y() == expected_y(0, 0, 1, walk[-1]), "the outputs moved on with no input change"


INPUTS = st.tuples(st.sampled_from(["A0", "A1", "A2", "E1", "E2", "E3"]), st.integers(0, 1))


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.lists(INPUTS, min_size=1, max_size=30))
def test_any_sequence_of_input_changes_follows_the_function_table(new_decoder, changes):
    """Only the present inputs count: no input history, in whatever order the lines change."""
    with new_decoder() as decoder:
        levels = dict.fromkeys(["A0", "A1", "A2", "E1", "E2", "E3"], 0)
        for pin, level in levels.items():
            decoder.drive(pin, level)
        decoder.settle()
        for pin, level in changes:
            decoder.drive(pin, level)
            levels[pin] = level
            decoder.settle()
            a = levels["A0"] | levels["A1"] << 1 | levels["A2"] << 2
            assert decoder.y() == expected_y(levels["E1"], levels["E2"], levels["E3"], a), levels


# -- E1, E2 tied to GND ("e1=0 e2=0") ---------------------------------------------------------------
@pytest.mark.parametrize("a", ADDRESSES, ids=lambda a: f"A={a}")
@pytest.mark.parametrize("e3", [0, 1], ids=["E3=0", "E3=1"])
def test_tied_enables_follow_the_table_rows_with_e1_e2_low(tied_decoder, e3, a):
    tied_decoder.drive("E3", e3)
    tied_decoder.address(a)
    tied_decoder.settle()
    assert tied_decoder.y() == expected_y(0, 0, e3, a)


@pytest.mark.parametrize("raised", [["E1"], ["E2"], ["E1", "E2"]], ids="+".join)
@pytest.mark.parametrize("a", [0, 5, 7], ids=lambda a: f"A={a}")
def test_raising_a_tied_enable_changes_nothing_and_is_logged(tied_decoder, a, raised):
    tied_decoder.drive("E3", 1)
    tied_decoder.address(a)
    tied_decoder.settle()
    tied_decoder.log_lines()
    for pin in raised:
        tied_decoder.drive(pin, 1)
        assert tied_decoder.y() == expected_y(0, 0, 1, a), f"{pin} is tied to GND, yet the outputs moved"
    tied_decoder.settle()
    assert tied_decoder.y() == expected_y(0, 0, 1, a)
    logged = tied_decoder.log_lines()
    assert logged, f"raising a tied input must be logged under '{tied_decoder.name}'"


@pytest.mark.parametrize(("config", "key"), [
    ("e4=0", "e4"),
    ("bogus=1", "bogus"),
    ("e1=0 tied_y3=1", "tied_y3"),
])
def test_a_bad_config_key_is_refused_by_name(host_bench, config, key):
    with pytest.raises(BenchError, match=rf"\b{key}\b"):
        host_bench.add_part("host", "hc138", "decoder", config)


# -- races: an address change while enabled, or in the cycle the decoder is enabled or disabled ------
RACES = {
    "address while enabled": [("E3", 1), "run", ("A0", 1)],
    "address then enable, one cycle": [("A1", 1), ("E3", 1)],
    "disable then address, one cycle": [("E3", 1), "run", ("E3", 0), ("A2", 1)],
}


@pytest.mark.parametrize("steps", RACES.values(), ids=RACES.keys())
def test_strict_mode_stops_on_an_address_race(new_decoder, steps):
    """A wrong output glitches LOW on the chip (t_pd from An and En differ): a wrong column lights.
    On a strict bench the run stops naming the decoder and the address line."""
    with new_decoder("e1=0 e2=0", strict=True) as decoder:
        decoder.settle()
        with pytest.raises(StrictModeViolation, match=r"part 'decoder' .*A\d changed in cycle"):
            for step in steps:
                if step == "run":
                    decoder.settle()
                else:
                    decoder.drive(*step)
            decoder.settle()


def test_changing_the_address_with_the_decoder_off_passes_strict_mode(new_decoder):
    with new_decoder("e1=0 e2=0", strict=True) as decoder:
        for a in GRAY:
            decoder.address(a)
            decoder.settle()
            decoder.drive("E3", 1)
            decoder.settle()
            assert decoder.y() == expected_y(0, 0, 1, a)
            decoder.drive("E3", 0)
            decoder.settle()


def test_a_floating_e3_with_a_pull_down_disables_the_decoder(new_decoder):
    """E3 let go while HIGH (the scanner in reset) reads its pull-down: every output HIGH."""
    with new_decoder("e1=0 e2=0 pull_e3=0") as decoder:
        decoder.address(5)
        decoder.settle()
        decoder.drive("E3", 1)
        decoder.settle()
        assert decoder.y() == expected_y(0, 0, 1, 5)
        decoder.bench.irq_raise_floating(decoder.pin("E3"))
        decoder.settle()
        assert decoder.y() == ALL_HIGH


def test_a_floating_e3_without_a_pull_keeps_the_column_on(new_decoder):
    """Without a pull resistor E3 keeps its last level: the column stays sunk through the reset."""
    with new_decoder("e1=0 e2=0") as decoder:
        decoder.address(5)
        decoder.settle()
        decoder.drive("E3", 1)
        decoder.settle()
        decoder.bench.irq_raise_floating(decoder.pin("E3"))
        decoder.settle()
        assert decoder.y() == expected_y(0, 0, 1, 5)
        assert any("without a pull resistor" in line for line in decoder.log_lines())


def test_a_pulled_up_e3_enables_the_decoder_from_power_up(new_decoder):
    with new_decoder("e1=0 e2=0 pull_e3=1") as decoder:
        assert decoder.y() == expected_y(0, 0, 1, 0)


@pytest.mark.parametrize("config", ["pull_e3=x", "pull_y0=1", "pull_e3=0 pull_e3=1"])
def test_a_bad_pull_is_refused_by_key(host_bench, config):
    key = config.split(" ")[-1].split("=")[0]
    with pytest.raises(BenchError, match=rf"\b{key}\b"):
        host_bench.add_part("host", "hc138", "decoder", config)
