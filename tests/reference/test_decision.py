"""The fast-decision model (ledloc.reference.decision) against closed forms, and its Monte-Carlo against
a rule known to be unsound. Pure Python, no emulator.

- One exponential: light the same in every phase (no multiplex), G(t) = g1 + (g0 - g1) exp(-t / tau),
  so the time to cross a level is tau ln((g0 - g1) / (L - g1)), tau_rise rising, tau_decay falling.
- The multiplexed steady state: one LED in one phase; the fixed point is optics.Model.average_conductance
  (the same balance, exactly), and the mean of G over a period of the settled, phase-stepped lag is it
  to the ripple's order (refresh period << tau).
- The noise-free reading inverts the divider; a sample's sigma is the divider's slope times the noise.
- The Monte-Carlo over seeded poses: deciding on the sign of the slope alone (no level, no margin) must
  show false decisions, and the sound rules none on the same frames and noise.
"""

from __future__ import annotations

import importlib.util
import math
import sys

import numpy as np
import pytest

from ledloc.board.description import load_board
from ledloc.paths import REPO_ROOT
from ledloc.reference import decision


def _bench():
    path = REPO_ROOT / "benchmarks" / "fast_decisions.py"
    spec = importlib.util.spec_from_file_location("fast_decisions", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


BENCH = _bench()


@pytest.fixture(scope="module", params=["rev-a", "rev-b"])
def sensor(request) -> decision.Sensor:
    return BENCH.sensor_of(load_board(request.param))


def _crossing_s(sensor: decision.Sensor, g0: float, lux: float, level: float) -> float:
    """First phase end at which G, from g0 under ``lux`` in every phase, is past ``level``."""
    targets = sensor.targets(np.full((sensor.phases, 1), lux))
    g = np.array([g0])
    rising = float(targets[0, 0]) > g0
    for n in range(1, 200_000):
        g = sensor.model.ldr.step(g, targets[0], sensor.phase_s)
        if (g[0] >= level) if rising else (g[0] <= level):
            return n * sensor.phase_s
    raise AssertionError("never crossed")


@pytest.mark.parametrize("direction", ["rise", "decay"])
def test_single_exponential_crossing_time(sensor: decision.Sensor, direction: str) -> None:
    ldr = sensor.model.ldr
    dark, bright = 0.0, 200.0
    g_dark, g_bright = (float(ldr.conductance(x)) for x in (dark, bright))
    g0, lux, g1 = (g_dark, bright, g_bright) if direction == "rise" else (g_bright, dark, g_dark)
    level = g1 + (g0 - g1) * 0.05  # 5 % of the step left: ln 20 time constants
    tau = ldr.tau_rise_s if direction == "rise" else ldr.tau_decay_s
    expected = tau * math.log((g0 - g1) / (level - g1))
    got = _crossing_s(sensor, g0, lux, level)
    assert expected <= got < expected + sensor.phase_s


def test_multiplexed_steady_state(sensor: decision.Sensor) -> None:
    model = sensor.model
    for on_lux in (model.threshold_on_lux, 10 * model.threshold_on_lux, float(model.optics.lux_at(0.0))):
        lux = np.zeros((sensor.phases, 1))
        lux[0] = on_lux
        targets = sensor.targets(lux)
        expected = float(model.average_conductance(on_lux))
        assert float(decision.steady_conductance(sensor, targets)[0]) == pytest.approx(expected, rel=1e-9)
        g = decision.settle(sensor, targets, np.array([float(model.ldr.conductance(model.ambient_lux))]))
        _, mean = sensor.advance(g, targets, 0, sensor.phases)
        assert float(mean[0]) == pytest.approx(expected, rel=0.01)


def test_reading_inverts_the_divider(sensor: decision.Sensor) -> None:
    lim = sensor.limits
    g = np.array([lim.off, lim.lo, lim.thr, lim.hi, 100 * lim.thr])
    value, sigma = sensor.read(g, None)
    assert value == pytest.approx(g, rel=1e-12)
    # dG / dshade numerically, times the per-sample count noise
    shade = sensor.shade(g)
    slope = (sensor.conductance_of_shade(shade - 0.01) - sensor.conductance_of_shade(shade + 0.01)) / 0.02
    assert sigma == pytest.approx(slope * sensor.mean_sigma, rel=1e-4)
    assert sensor.mean_sigma == pytest.approx(
        math.hypot(sensor.sampling.noise_mv * 1024 / sensor.model.vref_mv, math.sqrt(1 / 12))
        / math.sqrt(sensor.sampling.rounds))


def test_hold_is_todays_frame_hold_then_one_sample(sensor: decision.Sensor) -> None:
    hold = sensor.model.frame_hold_s()  # firmware/common/frame_hold.h's derivation
    held = sensor.hold_samples() * sensor.sample_s
    assert hold + sensor.sample_s <= held + 1e-12 < hold + 2 * sensor.sample_s


def _evidence(n: int, first: np.ndarray, last: np.ndarray) -> decision.Evidence:
    nan = np.full(first.shape, np.nan)
    zero = np.zeros(first.shape)
    return decision.Evidence(np.full(first.shape, n), first, zero, last, zero, nan, nan, nan, nan,
                             np.full(first.shape, -1), np.zeros(first.shape, dtype=bool))


def test_prediction_brackets_the_target(sensor: decision.Sensor) -> None:
    """Noise-free and with no margin (z = 0), the two-sample prediction over the tau range contains the
    samples' steady value at every sample, for every transition between the classes' light levels: the period-
    averaged pull's rate lies between 1 / tau_decay and 1 / tau_rise whatever the phases' lights."""
    model = sensor.model
    t = model.threshold_on_lux
    levels = [0.0, t / 2, t, 2 * t, 20 * t, float(model.optics.lux_at(0.0))]

    def light(lux: float, second: float) -> np.ndarray:
        one = np.zeros((sensor.phases, 1))
        one[0], one[3] = lux, second  # a second phase: rise and decay phases both pull
        return sensor.targets(one)

    starts = {lux: decision.settle(sensor, light(lux, 0.0)) for lux in levels}
    for after in levels:
        end = light(after, after / 3)
        # the steady value of the samples: the period mean of the settled lag
        target = sensor.advance(decision.settle(sensor, end), end, 0, sensor.window)[1]
        for before in levels:
            g, first = starts[before], None
            for n in range(1, 30):
                g, mean = sensor.advance(g, end, (n - 1) * sensor.window, sensor.window)
                x = sensor.read(mean, None)[0]
                first = x if first is None else first
                if n >= 2:
                    low, high = decision.predict_interval(sensor, _evidence(n, first, x), 0.0)
                    span = 1e-9 * abs(float(first[0]) - float(target[0])) + 1e-15
                    inside = float(low[0]) - span <= float(target[0]) <= float(high[0]) + span
                    assert inside, (before, after, n)


def slope_sign(sensor: decision.Sensor, ev: decision.Evidence, z: float) -> np.ndarray:
    """Deliberately unsound: lit when the last sample is above the first, dark when below."""
    out = np.full(ev.last.shape, -1)
    two = ev.n >= 2
    out[two & (ev.last > ev.first)] = 1
    out[two & (ev.last <= ev.first)] = 0
    return out


def test_monte_carlo_catches_a_wrong_rule() -> None:
    sc = BENCH.scene("rev-a", poses=4, seed=3)
    _, wrong = BENCH.evaluate(sc, slope_sign, seed=3, p_false=1e-6)
    assert wrong.false.sum() > 0
    for name in ("monotone", "predict", "differential"):
        run, verdict = BENCH.evaluate(sc, decision.RULES[name], seed=3, p_false=1e-6)
        assert verdict.false.sum() == 0, name
        assert (run.frame_s > 0).all()
