"""Faults and flickering light on the ldr part (emulator/parts/ldr.c), set through lle_part_set, against
circuit physics and first-order system theory rather than the model's own output:

- dead LDR (open circuit): no current flows through R_fixed, so the ADC pin sits at the rail R_fixed goes
  to — AVCC when the LDR is the low side (ldr-to-gnd), 0 V when it is the high side (ldr-to-avcc);
- stuck LDR: the divider of the given resistance, whatever the light does;
- flicker: ambient E(t) = A (1 + d sin(2 pi f t)). For a single time constant the lag is linear in G, so
  in steady state the ripple of G is the ripple of G(E(t)) through a first-order low-pass: amplitude
  times 1 / sqrt(1 + (2 pi f tau)^2), phase lag atan(2 pi f tau); on the linearised G(E) the input ripple
  is dG/dE * A d = gamma * c * d with c = (A / 10 lx)^gamma / R10. The mean of G is the mean of G(E(t))
  (DC gain 1), below G(A) because E^gamma is concave — by Taylor's theorem with the Lagrange remainder,
  c * gamma (1 - gamma) d^2 / 4 * (1 + d)^(gamma - 2) <= G(A) - mean <= ... * (1 - d)^(gamma - 2);
- flicker with the board's own (unequal) time constants: the resistance at any instant matches the
  independent reference LDR (ledloc.reference.optics) fed the flicker as a fine staircase, and a
  conversion started then puts that instant's divider voltage on the ADC input.

The part sits alone on an idle host board (no matrix: only ambient light), configured from the board
file with the changes each test states.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from ledloc.board.description import Board
from ledloc.build import test_image as built_test_image
from ledloc.emu.bench import Bench, BenchError
from ledloc.emu.light import LDR_PART, Light, ldr_config
from ledloc.reference.optics import Model

from .conftest import HOST, host_image
from .test_ldr import LUX_10, SETTLE_TAUS, sample

pytestmark = pytest.mark.emulator_only

DIVIDERS = ["ldr-to-gnd", "ldr-to-avcc"]
FAULTY = 1                      # the LDR the faults are put on
SAMPLES_PER_PERIOD = 32         # probes of the ripple
RIPPLE_DEPTH = 0.1              # small: the linearised G(E) holds to ~0.1 % of the ripple
RIPPLE_TOLERANCE = 0.02         # relative, on the amplitude (the brief: a few %)
PHASE_TOLERANCE_RAD = 0.02
MEAN_DEPTH = 0.5                # deep: the concavity of E^gamma shows in the mean
REFERENCE_STEPS_PER_PERIOD = 512  # the reference's staircase of the flicker
REFERENCE_TOLERANCE = 2e-3      # relative: two different discretisations of the same ODE
TRACK_HZ, TRACK_DEPTH, TRACK_PROBES, TRACK_PROBE_S = 10.0, 0.5, 12, 0.023


def words_of(board: Board, **changes: object) -> str:
    words = dict(word.split("=", 1) for word in ldr_config(board).split())
    words.update({k: str(v) for k, v in changes.items()})
    return " ".join(f"{k}={v}" for k, v in words.items())


def ldr_bench(board: Board, **changes: object) -> Bench:
    """An idle host board with the ldr part, its config words from the board file with `changes`."""
    bench = Bench([host_image(board, built_test_image(board, "idle"))])
    bench.add_part(HOST, "ldr", LDR_PART, words_of(board, **changes))
    Light.attach(bench)  # the part's readings and light, no matrix
    return bench


@pytest.fixture
def lit_ldr(board: Board, firmware: dict[str, Path]) -> Iterator[Bench]:
    """The board's LDRs settled at 10 lx ambient (mid-scale on either divider)."""
    with ldr_bench(board, ambient_lux=LUX_10) as bench:
        yield bench


def host_s(bench: Bench) -> float:
    return bench.cycles(HOST) / bench.frequency(HOST)


def divider_mv(board: Board, divider: str, r_ohm: float) -> float:
    """V = AVCC * R_low / (R_ldr + R_fixed), R_low the resistor between the ADC pin and GND."""
    rf = board.ldr.r_fixed_ohm
    low = r_ohm if divider == "ldr-to-gnd" else rf
    return board.robot.avcc_mv * low / (r_ohm + rf)


def r_settled(board: Board, lux: float) -> float:
    """The board's LDR settled at lux: R10 (E / 10 lx)^-gamma in parallel with R_dark."""
    ldr = board.ldr
    return 1.0 / ((lux / LUX_10) ** ldr.gamma / ldr.r10_ohm + 1.0 / ldr.r_dark_ohm)


# ------------------------------------------------------------------------------------ dead and stuck


@pytest.mark.parametrize("divider", DIVIDERS)
def test_dead_ldr_reads_the_open_circuit_divider(board: Board, firmware: dict[str, Path],
                                                 divider: str) -> None:
    # Open LDR: no current, so no drop across R_fixed; the pin sits at R_fixed's far rail.
    open_mv = board.robot.avcc_mv if divider == "ldr-to-gnd" else 0.0
    with ldr_bench(board, divider=divider, ambient_lux=LUX_10) as bench:
        bench.set_part(LDR_PART, dead=[FAULTY])
        assert bench.light.resistance(FAULTY) == math.inf
        assert bench.light.voltage_mv(FAULTY) == open_mv
        assert sample(bench, board, FAULTY) == round(open_mv)
        lit_mv = divider_mv(board, divider, r_settled(board, LUX_10))
        for k in set(range(board.robot.sensor_count)) - {FAULTY}:
            assert bench.light.voltage_mv(k) == pytest.approx(lit_mv, rel=1e-9), "others untouched"
        bench.set_part(LDR_PART, stuck=[(FAULTY, 1000.0)])
        assert bench.light.voltage_mv(FAULTY) == open_mv, "an open LDR is not made stuck"


def test_the_cell_follows_the_light_under_a_fault_and_reads_so_once_cleared(lit_ldr: Bench,
                                                                           board: Board) -> None:
    lit_ldr.set_part(LDR_PART, dead=[FAULTY])
    lit_ldr.light.set_ambient(0.0)
    lit_ldr.run_for(SETTLE_TAUS * board.ldr.tau_decay_ms / 1000)
    lit_ldr.set_part(LDR_PART, dead=None)
    assert lit_ldr.light.resistance(FAULTY) == pytest.approx(board.ldr.r_dark_ohm, rel=1e-6)


@pytest.mark.parametrize("divider", DIVIDERS)
@pytest.mark.parametrize("r_ohm", [0.0, 4700.0, 2.2e6], ids=["shorted", "4k7", "2M2"])
def test_stuck_ldr_reads_the_divider_of_its_resistance(board: Board, firmware: dict[str, Path], divider: str,
                                                       r_ohm: float) -> None:
    with ldr_bench(board, divider=divider) as bench:
        bench.set_part(LDR_PART, stuck=[(FAULTY, r_ohm)])
        expected = divider_mv(board, divider, r_ohm)
        for lux in (0.0, LUX_10, 1000.0):  # whatever the light does
            bench.light.set_ambient(lux)
            bench.run_for(board.ldr.tau_rise_ms / 1000)
            assert bench.light.resistance(FAULTY) == r_ohm
            assert bench.light.voltage_mv(FAULTY) == pytest.approx(expected, rel=1e-12, abs=1e-12)
            assert sample(bench, board, FAULTY) == round(expected)


# ------------------------------------------------------------------------------------ flicker


def light_part(board: Board, lux: float) -> float:
    """c = (E / 10 lx)^gamma / R10: the light's share of G(E) (S)."""
    return (lux / LUX_10) ** board.ldr.gamma / board.ldr.r10_ohm


def probe_ripple(bench: Bench, hz: float, periods: int) -> tuple[np.ndarray, np.ndarray]:
    """G of LDR 0 at SAMPLES_PER_PERIOD instants per period over `periods` periods, with their times."""
    t, g = [], []
    for _ in range(periods * SAMPLES_PER_PERIOD):
        bench.run_for(1.0 / hz / SAMPLES_PER_PERIOD)
        t.append(host_s(bench))
        g.append(1.0 / bench.light.resistance(0))
    return np.array(t), np.array(g)


def fit_sine(t: np.ndarray, g: np.ndarray, hz: float) -> tuple[float, float, float]:
    """Least squares g = mean + amp sin(w t - lag): (mean, amp, lag)."""
    w = 2 * math.pi * hz
    basis = np.column_stack([np.ones_like(t), np.sin(w * t), np.cos(w * t)])
    (mean, a, b), *_ = np.linalg.lstsq(basis, g, rcond=None)
    return float(mean), math.hypot(a, b), math.atan2(-b, a)


def one_tau_bench(board: Board, lux: float) -> Bench:
    """The board's LDR with tau_decay = tau_rise (a linear first-order lag), settled at lux."""
    return ldr_bench(board, ambient_lux=lux, tau_decay_ms=board.ldr.tau_rise_ms)


@pytest.mark.parametrize("hz", [5.0, 100.0, 120.0], ids=["5Hz", "100Hz-50Hz-mains", "120Hz-60Hz-mains"])
def test_flicker_ripple_is_the_first_order_low_pass_of_the_modulated_conductance(
        board: Board, firmware: dict[str, Path], hz: float) -> None:
    tau_s = board.ldr.tau_rise_ms / 1000
    with one_tau_bench(board, LUX_10) as bench:
        bench.light.flicker(hz, RIPPLE_DEPTH)
        assert (bench.light.flicker_hz, bench.light.flicker_depth) == (hz, RIPPLE_DEPTH)
        bench.run_for(SETTLE_TAUS * tau_s)  # the start-up transient is gone (e^-25)
        t, g = probe_ripple(bench, hz, periods=max(2, round(hz / 12)))
    mean, amp, lag = fit_sine(t, g, hz)
    wt = 2 * math.pi * hz * tau_s
    ripple_in = board.ldr.gamma * light_part(board, LUX_10) * RIPPLE_DEPTH  # dG/dE * A d
    assert amp == pytest.approx(ripple_in / math.sqrt(1 + wt**2), rel=RIPPLE_TOLERANCE)
    assert lag == pytest.approx(math.atan(wt), abs=PHASE_TOLERANCE_RAD)


def test_flicker_mean_sits_below_g_of_the_mean_light_within_the_concavity_bound(
        board: Board, firmware: dict[str, Path]) -> None:
    hz, d, gamma = 100.0, MEAN_DEPTH, board.ldr.gamma
    with one_tau_bench(board, LUX_10) as bench:
        bench.light.flicker(hz, d)
        bench.run_for(SETTLE_TAUS * board.ldr.tau_rise_ms / 1000)
        t, g = probe_ripple(bench, hz, periods=4)
    mean, _, _ = fit_sine(t, g, hz)
    g_mean_light = 1.0 / r_settled(board, LUX_10)
    curvature = light_part(board, LUX_10) * gamma * (1 - gamma) * d**2 / 4
    below = g_mean_light - mean
    assert curvature * (1 + d) ** (gamma - 2) <= below <= curvature * (1 - d) ** (gamma - 2)


def test_flicker_is_followed_with_both_time_constants_and_sampled_by_conversions(
        lit_ldr: Bench, board: Board, model: Model) -> None:
    """The board's own LDR (rise and decay differ: a non-linear lag) against the reference LDR fed the
    flicker as a staircase of REFERENCE_STEPS_PER_PERIOD steps per period (midpoint values)."""
    a, w = LUX_10, 2 * math.pi * TRACK_HZ
    t0 = host_s(lit_ldr)
    lit_ldr.light.flicker(TRACK_HZ, TRACK_DEPTH)
    probes = []
    for _ in range(TRACK_PROBES):
        lit_ldr.run_for(TRACK_PROBE_S)
        t = host_s(lit_ldr)
        flickered = a * (1 + TRACK_DEPTH * math.sin(w * t))
        assert lit_ldr.light.illuminance(0) == pytest.approx(flickered, rel=1e-12)
        probes.append((t, lit_ldr.light.resistance(0), sample(lit_ldr, board, 0)))
    step = 1.0 / TRACK_HZ / REFERENCE_STEPS_PER_PERIOD
    starts = np.arange(t0, probes[-1][0], step)
    lux = a * (1 + TRACK_DEPTH * np.sin(w * (starts + step / 2)))
    at = [t for t, _, _ in probes]
    r_ref = 1.0 / model.ldr.response(starts, lux, model.ldr.conductance(a), at)
    r_got = np.array([r for _, r, _ in probes])
    np.testing.assert_allclose(r_got, r_ref, rtol=REFERENCE_TOLERANCE)
    assert np.ptp(r_got) > 0.1 * np.mean(r_got), "the probes see the flicker"
    for (_, _, mv), r in zip(probes, r_ref, strict=True):
        v_ref = divider_mv(board, board.ldr.divider, float(r))
        # the ADC input carries whole mV (0.5), and R may be REFERENCE_TOLERANCE off the reference's
        slack = 0.5 + abs(divider_mv(board, board.ldr.divider, float(r) * (1 + REFERENCE_TOLERANCE)) - v_ref)
        assert abs(mv - v_ref) <= slack


@pytest.fixture(scope="module")
def model(board: Board) -> Model:
    return Model.from_board(board)


def test_steady_light_is_the_exact_closed_form_again_after_flicker_stops(lit_ldr: Bench,
                                                                         board: Board) -> None:
    lit_ldr.light.flicker(100.0, 0.5)
    lit_ldr.run_for(0.05)
    lit_ldr.light.flicker(0.0, 0.0)
    lit_ldr.run_for(SETTLE_TAUS * board.ldr.tau_decay_ms / 1000)
    assert lit_ldr.light.resistance(0) == pytest.approx(r_settled(board, LUX_10), rel=1e-9)
    assert lit_ldr.light.illuminance(0) == LUX_10


def test_a_refused_flicker_leaves_the_flicker_as_it_was(lit_ldr: Bench) -> None:
    lit_ldr.light.flicker(100.0, 0.2)
    with pytest.raises(BenchError, match="flicker_depth"):
        lit_ldr.light.flicker(120.0, 2.0)
    assert (lit_ldr.light.flicker_hz, lit_ldr.light.flicker_depth) == (100.0, 0.2)
    lit_ldr.run_for(0.0013)  # an instant where the two flickers differ
    t = host_s(lit_ldr)
    old = LUX_10 * (1 + 0.2 * math.sin(2 * math.pi * 100.0 * t))
    assert lit_ldr.light.illuminance(0) == pytest.approx(old, rel=1e-12), "the part has the old flicker back"
    with pytest.raises(BenchError, match="flicker_hz"):
        lit_ldr.light.flicker_hz = -5.0
    assert lit_ldr.light.flicker_hz == 100.0
