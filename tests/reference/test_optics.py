"""The reference light/LDR/ADC model (ledloc.reference.optics) against hand-checked figures and its own
physics: docs/parts.md's LED illuminances and ADC counts, symmetry and monotonicity properties, and
the closed-form first-order response against an independent numerical integration of the ODE.
No emulator here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ledloc.board.description import Board, load_board
from ledloc.reference.optics import (
    ADC_MAX,
    Divider,
    Ldr,
    Model,
    Optics,
    adc_count,
    beam_exponent,
    device_adc_count,
    led_positions_mm,
    sensor_positions_mm,
)
from tests.conftest import require_parts_notes_parts

# docs/geometry.md, "Optics and LDR model".
WHITE_LED_HALF_ANGLE_DEG = 30.0
WHITE_LED_BEAM_M = 4.8              # "m = -ln 2 / ln cos 30 deg ~ 4.8"
PARTS_NOTES_LUX = {0.0: 2e5, 10.0: 370.0, 20.0: 3.0}   # one LED at h = 5 mm, lateral offset in mm
PARTS_NOTES_TOLERANCE = 0.04        # the notes give one or two figures (3.095 lx is "3 lx")
# "With the LDR to GND and 10 kOhm to 5 V: ~1013 counts dark, 610 at 10 lux, 279 at 100 lux, 88 at 1000".
HAND_COUNTS = {0.0: 1013, 10.0: 610, 100.0: 279, 1000.0: 88}
REV_A_SENSING_RANGE_PITCH = 0.75    # duty 1/8 (see test_sensing_range_for_rev_a)
REV_A_CONTINUOUS_RANGE_PITCH = 1.00  # the same LED lit all the time

EXAMPLES = 50
lux_values = st.floats(min_value=0.0, max_value=1e6, allow_nan=False)
offsets_mm = st.floats(min_value=0.0, max_value=400.0, allow_nan=False)


@pytest.fixture(scope="module")
def model(board: Board) -> Model:
    return Model.from_board(board)


# ------------------------------------------------------------------------------------ geometry


def test_led_positions_follow_the_index_convention() -> None:
    xy = led_positions_mm(3, 4, 20.0)
    assert xy.shape == (12, 2)
    np.testing.assert_array_equal(xy[1 * 4 + 2], [2 * 20.0, 1 * 20.0])  # LED (row 1, col 2)


def test_sensor_ring_is_counter_clockwise_from_the_heading() -> None:
    ring = sensor_positions_mm(100.0, 50.0, 90.0, 45.0, 8, angle0_deg=0.0)
    np.testing.assert_allclose(ring[0], [100.0, 95.0], atol=1e-12)   # heading 90: LDR 0 on +y
    np.testing.assert_allclose(ring[2], [55.0, 50.0], atol=1e-12)    # +90 more: on -x
    np.testing.assert_allclose(np.linalg.norm(ring - [100.0, 50.0], axis=1), 45.0)


# ------------------------------------------------------------------------------------ light


def test_white_led_beam_exponent() -> None:
    m = beam_exponent(WHITE_LED_HALF_ANGLE_DEG)
    assert m == pytest.approx(WHITE_LED_BEAM_M, abs=0.05)
    assert math.cos(math.radians(WHITE_LED_HALF_ANGLE_DEG)) ** m == pytest.approx(0.5)


@pytest.mark.parametrize("lateral_mm", sorted(PARTS_NOTES_LUX))
def test_one_led_matches_parts_notes(board: Board, model: Model, lateral_mm: float) -> None:
    require_parts_notes_parts(board)
    assert model.optics.height_mm == 5.0  # the notes' figures are for h = 5 mm
    lux = float(model.optics.lux_at(lateral_mm))
    assert lux == pytest.approx(PARTS_NOTES_LUX[lateral_mm], rel=PARTS_NOTES_TOLERANCE)


def test_on_axis_is_the_inverse_square_law(model: Model) -> None:
    h_m = model.optics.height_mm / 1000
    assert float(model.optics.lux_at(0.0)) == pytest.approx(model.optics.intensity_cd / h_m**2)


@settings(max_examples=EXAMPLES, deadline=None)
@given(offsets_mm, offsets_mm)
def test_light_falls_with_the_offset(r1: float, r2: float) -> None:
    optics = Optics(5.0, WHITE_LED_HALF_ANGLE_DEG, 5.0)
    e1, e2 = optics.lux_at([r1, r2])
    assert e1 > 0 and e2 > 0
    if r1 < r2:
        assert e1 >= e2


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.floats(min_value=2.0, max_value=13.0), st.floats(min_value=2.0, max_value=13.0),
       st.floats(min_value=0.0, max_value=360.0), st.integers(min_value=-2, max_value=2),
       st.integers(min_value=-2, max_value=2), st.lists(st.integers(0, 255), max_size=12))
def test_a_rigid_shift_of_robot_and_pattern_changes_nothing(model: Model, x: float, y: float, heading: float,
                                                            dc: int, dr: int, leds: list[int]) -> None:
    """Illuminance depends only on where the lit LEDs are relative to the sensors."""
    cols = model.cols
    lit = np.zeros(model.rows * cols, dtype=bool)
    shifted = lit.copy()
    for led in leds:
        row, col = divmod(led, cols)
        if 0 <= row + dr < model.rows and 0 <= col + dc < cols:
            lit[led] = True
            shifted[(row + dr) * cols + col + dc] = True
    here = model.illuminance(x, y, heading, lit)
    there = model.illuminance(x + dc, y + dr, heading, shifted)
    np.testing.assert_allclose(there, here, rtol=1e-9, atol=1e-12)


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.floats(min_value=0.0, max_value=15.0), st.floats(min_value=0.0, max_value=15.0),
       st.floats(min_value=0.0, max_value=360.0))
def test_one_led_lights_sensors_at_equal_distance_equally(model: Model, x: float, y: float,
                                                          heading: float) -> None:
    """The robot centred on an LED: every LDR of the ring is the same distance away."""
    row, col = round(y), round(x)
    lit = np.zeros(model.rows * model.cols, dtype=bool)
    lit[row * model.cols + col] = True
    lux = model.illuminance(col, row, heading, lit, ambient_lux=0.0)
    np.testing.assert_allclose(lux, lux[0], rtol=1e-12)
    assert float(lux[0]) == pytest.approx(float(model.optics.lux_at(model.radius_mm)))


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.floats(min_value=0.0, max_value=15.0), st.floats(min_value=0.0, max_value=15.0),
       st.floats(min_value=0.0, max_value=360.0), st.lists(st.integers(0, 255), max_size=20),
       st.integers(0, 255), st.floats(min_value=0.0, max_value=500.0))
def test_more_light_never_reads_darker(model: Model, x: float, y: float, heading: float, leds: list[int],
                                       extra: int, ambient: float) -> None:
    lit = np.zeros(model.rows * model.cols, dtype=bool)
    lit[leds] = True
    more = lit.copy()
    more[extra] = True
    e = model.illuminance(x, y, heading, lit, ambient)
    e_more = model.illuminance(x, y, heading, more, ambient)
    assert np.all(e_more >= e) and np.all(e >= ambient)
    # ... and the chain to the ADC keeps the order (LDR to GND: more light, fewer counts; LDR to
    # AVCC: more counts).
    assert np.all(model.ldr.conductance(e_more) >= model.ldr.conductance(e))
    toward_light = -1 if model.divider.kind == "ldr-to-gnd" else 1
    for device in (True, False):
        assert np.all(toward_light * (model.counts(e_more, device) - model.counts(e, device)) >= 0)


# ------------------------------------------------------------------------------------ LDR, divider, ADC


def test_hand_checked_counts(board: Board, model: Model) -> None:
    """docs/parts.md's counts (data-sheet conversion) for the board's GL5528 constants and divider."""
    require_parts_notes_parts(board)
    assert (board.ldr.divider, board.ldr.r_fixed_ohm, board.robot.avcc_mv) == ("ldr-to-gnd", 10_000.0, 5000)
    for lux, count in HAND_COUNTS.items():
        assert int(model.counts(lux, device=False)) == count, f"{lux} lx"


def test_steady_state_levels(model: Model, board: Board) -> None:
    ldr = board.ldr
    assert float(model.ldr.resistance(0.0)) == pytest.approx(ldr.r_dark_ohm)
    r10 = ldr.r10_ohm * ldr.r_dark_ohm / (ldr.r10_ohm + ldr.r_dark_ohm)  # R10 || R_dark
    assert float(model.ldr.resistance(10.0)) == pytest.approx(r10)
    # gamma: each decade of light divides the light resistance by 10^gamma.
    g100, g1000 = model.ldr.conductance([100.0, 1000.0]) - 1 / ldr.r_dark_ohm
    assert g1000 / g100 == pytest.approx(10**ldr.gamma)


def test_divider_orientations() -> None:
    gnd, avcc = Divider("ldr-to-gnd", 10_000.0, 5000.0), Divider("ldr-to-avcc", 10_000.0, 5000.0)
    assert float(gnd.voltage_mv(10_000.0)) == pytest.approx(2500.0)
    assert float(gnd.voltage_mv(30_000.0)) == pytest.approx(3750.0)
    assert float(avcc.voltage_mv(30_000.0)) == pytest.approx(1250.0)
    with pytest.raises(ValueError, match="divider"):
        Divider("ldr-to-vcc", 10_000.0, 5000.0)


def test_adc_scales_and_clamps() -> None:
    assert int(adc_count(5000.0, 5000.0)) == ADC_MAX          # V_in = V_ref: 1024 clamps to 1023
    assert int(adc_count(2500.0, 5000.0)) == 512              # §24.7: V_in * 1024 / V_ref
    assert int(device_adc_count(2500.0, 5000.0)) == 511       # simavr: 2500 * 1023 / 5000 = 511.5
    assert int(device_adc_count(6000.0, 5000.0)) == ADC_MAX   # clipped like simavr
    assert int(adc_count(-5.0, 5000.0)) == 0


@settings(max_examples=EXAMPLES * 4, deadline=None)
@given(st.floats(min_value=0.0, max_value=5000.0))
def test_device_and_data_sheet_counts_differ_by_at_most_two(v_mv: float) -> None:
    """Why an oracle must know which one it compares against: 1023 vs 1024 and whole-mV rounding."""
    difference = int(adc_count(v_mv, 5000.0)) - int(device_adc_count(v_mv, 5000.0))
    assert -1 <= difference <= 2


# ------------------------------------------------------------------------------------ dynamics


def integrate(ldr: Ldr, t_s: list[float], lux: list[float], g0: float, at_s: list[float],
              steps_per_tau: int = 400) -> np.ndarray:
    """dG/dt = (G(E) - G) / tau(G(E) > G), by classical Runge-Kutta in small fixed steps: an oracle
    that knows nothing of the closed form."""
    def slope(g: float, target: float) -> float:
        tau = ldr.tau_rise_s if target > g else ldr.tau_decay_s
        return (target - g) / tau

    dt_max = min(ldr.tau_rise_s, ldr.tau_decay_s) / steps_per_tau
    out, g, t = [], g0, t_s[0]
    edges = [*t_s[1:], math.inf]
    segment = 0
    for instant in sorted(at_s):
        while t < instant:
            while edges[segment] <= t:
                segment += 1
            stop = min(instant, edges[segment])
            target = float(ldr.conductance(lux[segment]))
            n = max(1, math.ceil((stop - t) / dt_max))
            h = (stop - t) / n
            for _ in range(n):
                k1 = slope(g, target)
                k2 = slope(g + h / 2 * k1, target)
                k3 = slope(g + h / 2 * k2, target)
                k4 = slope(g + h * k3, target)
                g += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t = stop
        out.append(g)
    order = np.argsort(at_s)
    result = np.empty(len(at_s))
    result[order] = out
    return result


@settings(max_examples=15, deadline=None)
@given(st.lists(st.tuples(st.floats(min_value=1e-4, max_value=0.02), lux_values.filter(lambda e: e < 1e4)),
                min_size=1, max_size=6),
       st.floats(min_value=0.0, max_value=1e3), st.lists(st.floats(min_value=0.0, max_value=1.0), min_size=1,
                                                          max_size=5))
def test_exact_response_matches_numerical_integration(model: Model, segments: list[tuple[float, float]],
                                                      start_lux: float, fractions: list[float]) -> None:
    ldr = model.ldr
    t = list(np.cumsum([0.0] + [d for d, _ in segments[:-1]]))
    lux = [e for _, e in segments]
    end = t[-1] + segments[-1][0]
    at = [f * end for f in fractions]
    g0 = float(ldr.conductance(start_lux))
    exact = ldr.response(t, lux, g0, at)
    numeric = integrate(ldr, t, lux, g0, at)
    np.testing.assert_allclose(exact, numeric, rtol=1e-7)


def test_response_per_sensor_and_step_time_constants(model: Model) -> None:
    ldr = model.ldr
    g_dark, g_lit = ldr.conductance([0.0, 10.0])
    g = ldr.response([0.0, 1.0], np.array([[10.0, 0.0], [0.0, 10.0]]), [g_dark, g_lit],
                     [ldr.tau_rise_s, 1.0 + ldr.tau_decay_s])
    assert (g[0, 0] - g_dark) / (g_lit - g_dark) == pytest.approx(1 - math.exp(-1))  # 63 % at tau_rise
    # sensor 1: dark after 1 s of decay, then rising with tau_rise for tau_decay seconds
    risen = 1 - math.exp(-ldr.tau_decay_s / ldr.tau_rise_s)
    assert (g[1, 1] - g_dark) / (g_lit - g_dark) == pytest.approx(risen)
    assert g.shape == (2, 2)
    with pytest.raises(ValueError, match="instant"):
        ldr.response([1.0], [0.0], g_dark, [0.5])


# ------------------------------------------------------------------------------------ sensing range


def test_sensing_range_is_where_one_led_meets_the_threshold(model: Model, board: Board) -> None:
    """One LED at the display's duty (1/phases) against detect_threshold_lux, found by bisection on
    the illuminance (not the closed form the reference uses)."""
    duty = 1.0 / board.matrix.decoder_phases

    def seen(r_mm: float) -> bool:
        return duty * float(model.optics.lux_at(r_mm)) >= board.optics.detect_threshold_lux

    low, high = 0.0, board.matrix.pitch_mm * 4
    assert seen(low) and not seen(high)
    for _ in range(60):
        mid = (low + high) / 2
        low, high = (mid, high) if seen(mid) else (low, mid)
    assert model.sensing_range_mm() == pytest.approx(low, rel=1e-9)


def test_rev_a_sensing_range() -> None:
    """The reference revision's file puts the sensing range at 0.75 pitch (1.00 lit continuously),
    computed by hand from docs/parts.md's LED model: 24 lx while on at d = 15.9 mm, h = 5 mm."""
    rev_a = Model.from_board(load_board("rev-a"))
    assert rev_a.sensing_range_pitch() == pytest.approx(REV_A_SENSING_RANGE_PITCH, abs=0.01)
    assert rev_a.sensing_range_pitch(duty=1.0) == pytest.approx(REV_A_CONTINUOUS_RANGE_PITCH, abs=0.01)


def test_sensing_range_is_zero_when_even_on_axis_is_too_dim() -> None:
    optics = Optics(intensity_cd=1e-6, half_angle_deg=WHITE_LED_HALF_ANGLE_DEG, height_mm=5.0)
    assert optics.lateral_for_lux(25.0) == 0.0
