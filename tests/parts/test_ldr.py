"""The ldr part (emulator/parts/ldr.c) against its oracles: the GL5528's time constants and levels in the
board file, docs/parts.md's LED figures, and the independent reference (ledloc.reference.optics).

Bench: two boards running the idle image (they only sleep), named as on the rig — "scanner" with the
LED matrix part, wired from the board file's matrix map, and "robot" with the ldr part and the light
link, both added by ``Light.attach(bench, board)`` as the rig does. LEDs are lit by driving the matrix's
anode and sink nets directly (no latches, no firmware in the way); the light link delivers every
change to the robot one lockstep quantum later, so each test runs a little past it before reading.

Step responses are stated in conductance, as the model defines the lag: after a step at t0 the
conductance has covered 1 - 1/e (63 %) of its way from G(t0) to G(E) at t0 + tau_rise when
brightening, and 1/e (37 %) of its way remains at t0 + tau_decay when darkening.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from ledloc.board.description import Board
from ledloc.board.wiring import matrix_map
from ledloc.build import test_image as built_test_image
from ledloc.emu.bench import Bench, BenchError
from ledloc.emu.light import LDR_PART, Light, ldr_config
from ledloc.emu.wiring import MATRIX
from ledloc.host.client import ScannerClient, pattern_hex
from ledloc.reference.optics import Model, device_adc_count
from tests.conftest import has_parts_notes_parts

from .conftest import host_image

pytestmark = pytest.mark.emulator_only

SCANNER, ROBOT = "scanner", "robot"
NS_PER_S = 1_000_000_000
STEP_TOLERANCE = 0.02           # the brief: 63 % / 37 % reached at tau within 2 %
EXACT = 1e-9                    # relative: the same closed form, evaluated at the same instants
# Relative. The bench hands an event to the robot one cycle after the first cycle at or after its time
# (seen here: a simavr cycle timer fires on the next cycle), 62.5 ns late against tau = 20 ms: ~2e-6.
WAVEFORM_TOLERANCE = 1e-5
E2E_PROBES = 12                 # resistance probes on the rig, ...
E2E_PROBE_S = 0.005             # ... this far apart (60 ms: the LDR is most of the way up)
SETTLE_TAUS = 25                # exp(-25) ~ 1e-11: settled for any comparison here
LUX_10 = 10.0                   # GL5528: R10 is specified at 10 lx
LED = (8, 8)                    # an LED well inside the floor
# docs/geometry.md, "Optics and LDR model": one LED at h = 5 mm.
PARTS_NOTES_LUX = {0.0: 2e5, 10.0: 370.0, 20.0: 3.0}
PARTS_NOTES_TOLERANCE = 0.04    # the notes round to one or two figures (3.095 lx is "3 lx")
HAND_COUNTS_DS = {0.0: 1013, LUX_10: 610}  # docs/parts.md, LDR to GND, 10 kOhm to 5 V (data sheet scale)

# simavr 1.6 avr_adc.h: enum ADC_MUX_*; avr_adc_mux_t is {kind:3, gain:8, diff:8, src:13}, which GCC
# packs from bit 0, and simavr raises ADC_IRQ_OUT_TRIGGER with the low 32 bits of it.
ADC_MUX_SINGLE, ADC_MUX_DIFF = 2, 3
MUX_GAIN_SHIFT, MUX_DIFF_SHIFT, MUX_SRC_SHIFT = 3, 11, 19


def mux(kind: int, src: int, diff: int = 0) -> int:
    return kind | (diff << MUX_DIFF_SHIFT) | (src << MUX_SRC_SHIFT)


# ------------------------------------------------------------------------------------ the bench


def add_matrix(bench: Bench, board: Board) -> None:
    """The LED matrix part on the scanner, its nets as the board file wires them (ledloc.emu.wiring)."""
    led_map = ",".join(f"{a}:{s}" for a, s in matrix_map(board))
    size = f"rows={board.matrix.rows} cols={board.matrix.cols}"
    bench.add_part(SCANNER, "matrix", MATRIX, f"{size} map={led_map}")


def two_board_bench(board: Board, elf: Path, seed: int = 0) -> Bench:
    """Scanner and robot boards (idle image), the matrix on the scanner, light wired as on the rig."""
    image = host_image(board, elf)
    scanner = dataclasses.replace(image, name=SCANNER)
    robot = dataclasses.replace(image, name=ROBOT, vcc_mv=board.robot.vcc_mv, avcc_mv=board.robot.avcc_mv,
                                aref_mv=board.robot.aref_mv)
    bench = Bench([scanner, robot], seed=seed)
    add_matrix(bench, board)
    Light.attach(bench, board)
    return bench


@pytest.fixture
def pair(board: Board, firmware: dict[str, Path]) -> Iterator[Bench]:
    """Two idle boards, the matrix and the light wired (see the module docstring)."""
    with two_board_bench(board, built_test_image(board, "idle")) as b:
        yield b


@pytest.fixture(scope="module")
def model(board: Board) -> Model:
    return Model.from_board(board)


class Floor:
    """Light LEDs by driving the matrix part's nets: one LED = its anode net HIGH and its sink net LOW."""

    def __init__(self, bench: Bench, board: Board):
        self.bench = bench
        self.cols = board.matrix.cols
        self.nets = matrix_map(board)

    def show(self, led: tuple[int, int] | None) -> None:
        """Light exactly one LED (row, col), or none."""
        anodes = {a for a, _ in self.nets}
        sinks = {s for _, s in self.nets}
        lit = self.nets[led[0] * self.cols + led[1]] if led else None
        for s in sinks:
            self.bench.irq_raise(f"{MATRIX}.SINK{s}", 0 if lit and s == lit[1] else 1)
        for a in anodes:
            self.bench.irq_raise(f"{MATRIX}.ANODE{a}", 1 if lit and a == lit[0] else 0)


def robot_s(bench: Bench) -> float:
    """The robot board's present in seconds, exactly (its cycle count: the part's own clock)."""
    return bench.cycles(ROBOT) / bench.frequency(ROBOT)


def run_to_robot(bench: Bench, t_s: float) -> None:
    bench.run_until_ns(math.ceil(t_s * NS_PER_S))


def deliver(bench: Bench) -> None:
    """Run past the light link's latency, so the robot has seen what the floor shows now."""
    bench.run_until_ns(bench.now_ns + 2 * bench.quantum_ns)


def pose_over(board: Board, led: tuple[int, int], lateral_mm: float = 0.0) -> tuple[float, float, float]:
    """A pose (pitches, heading 0) that puts LDR 0 (on the robot's +x axis at angle0 = 0) lateral_mm from
    the LED along +y."""
    pitch = board.matrix.pitch_mm
    row, col = led
    x = col - board.robot.sensor_radius_mm / pitch
    return x, row + lateral_mm / pitch, -board.robot.sensor0_angle_deg


def lit_mask(board: Board, led: tuple[int, int] | None) -> np.ndarray:
    mask = np.zeros(board.matrix.rows * board.matrix.cols, dtype=bool)
    if led:
        mask[led[0] * board.matrix.cols + led[1]] = True
    return mask


# ------------------------------------------------------------------------------------ config


def test_config_comes_from_the_board_file(board: Board) -> None:
    words = dict(word.split("=", 1) for word in ldr_config(board).split())
    assert words["r10_ohm"] == repr(board.ldr.r10_ohm)
    assert words["divider"] == board.ldr.divider
    channels = [str(board.robot.mcu_spec.adc_channel(pin)) for pin in board.robot.pins["ldr"]]
    assert words["channels"] == ",".join(channels)
    assert words["sensors"] == str(board.robot.sensor_count)


@pytest.mark.parametrize("change, key", [
    (lambda w: {k: v for k, v in w.items() if k != "gamma"}, "gamma"),
    (lambda w: {**w, "colour": "white"}, "colour"),
    (lambda w: {**w, "divider": "ldr-to-vcc"}, "divider"),
    (lambda w: {**w, "half_angle_deg": "90"}, "half_angle_deg"),
    (lambda w: {**w, "channels": "0,1,2"}, "channels"),
    (lambda w: {**w, "channels": "0,1,2,3,4,5,6,6"}, "channels"),
    (lambda w: {**w, "tau_rise_ms": "fast"}, "tau_rise_ms"),
], ids=["missing", "unknown", "bad-divider", "beam-out-of-range", "too-few-channels", "shared-channel",
        "not-a-number"])
def test_bad_config_is_refused_naming_the_key(board: Board, firmware: dict[str, Path], change: Callable,
                                              key: str) -> None:
    words = dict(word.split("=", 1) for word in ldr_config(board).split())
    config = " ".join(f"{k}={v}" for k, v in change(words).items())
    with two_board_bench(board, built_test_image(board, "idle")) as bench:
        with pytest.raises(BenchError, match=key):
            bench.add_part(ROBOT, "ldr", "ldr2", config)


def test_link_latency_below_the_quantum_is_refused(board: Board, firmware: dict[str, Path]) -> None:
    image = host_image(board, built_test_image(board, "idle"))
    with Bench([dataclasses.replace(image, name=SCANNER), dataclasses.replace(image, name=ROBOT)]) as bench:
        add_matrix(bench, board)
        with pytest.raises(BenchError, match="quantum"):
            Light.attach(bench, board, latency_ns=bench.quantum_ns - 1)


# ------------------------------------------------------------------------------------ dynamics


def conductance(bench: Bench, k: int = 0) -> float:
    return 1.0 / bench.light.resistance(k)


def test_step_response_reaches_63_percent_at_tau_rise_and_37_percent_at_tau_decay(
        pair: Bench, board: Board, model: Model) -> None:
    ldr = model.ldr
    g_dark, g_lit = float(ldr.conductance(0.0)), float(ldr.conductance(LUX_10))
    assert conductance(pair) == pytest.approx(g_dark, rel=EXACT)  # settled dark at start

    # Step on (ambient 0 -> 10 lx) at the robot's present.
    t0 = robot_s(pair)
    pair.light.ambient_lux = LUX_10
    way = lambda: (conductance(pair) - g_dark) / (g_lit - g_dark)  # noqa: E731
    run_to_robot(pair, t0 + (1 - STEP_TOLERANCE) * ldr.tau_rise_s)
    assert way() < 1 - math.exp(-1)
    run_to_robot(pair, t0 + ldr.tau_rise_s)
    assert way() == pytest.approx(1 - math.exp(-(robot_s(pair) - t0) / ldr.tau_rise_s), rel=EXACT)
    run_to_robot(pair, t0 + (1 + STEP_TOLERANCE) * ldr.tau_rise_s)
    assert way() > 1 - math.exp(-1)
    run_to_robot(pair, t0 + SETTLE_TAUS * ldr.tau_rise_s)
    assert pair.light.resistance(0) == pytest.approx(float(ldr.resistance(LUX_10)), rel=EXACT)

    # Step off (10 lx -> dark).
    t1 = robot_s(pair)
    g1 = conductance(pair)
    pair.light.ambient_lux = 0.0
    left = lambda: (conductance(pair) - g_dark) / (g1 - g_dark)  # noqa: E731
    run_to_robot(pair, t1 + (1 - STEP_TOLERANCE) * ldr.tau_decay_s)
    assert left() > math.exp(-1)
    run_to_robot(pair, t1 + (1 + STEP_TOLERANCE) * ldr.tau_decay_s)
    assert left() < math.exp(-1)
    run_to_robot(pair, t1 + SETTLE_TAUS * ldr.tau_decay_s)
    assert pair.light.resistance(0) == pytest.approx(board.ldr.r_dark_ohm, rel=1e-6)


def test_every_sensor_follows_the_same_ambient(pair: Bench, board: Board, model: Model) -> None:
    t0 = robot_s(pair)
    pair.light.set_ambient(LUX_10)
    run_to_robot(pair, t0 + model.ldr.tau_rise_s / 2)
    t = robot_s(pair)
    expected = model.ldr.response([t0], [LUX_10], model.ldr.conductance(0.0), [t])[0]
    for k in range(board.robot.sensor_count):
        assert pair.light.illuminance(k) == LUX_10
        assert conductance(pair, k) == pytest.approx(float(expected), rel=EXACT)


# ------------------------------------------------------------------------------------ levels and ADC


def sample(bench: Bench, board: Board, k: int) -> int:
    """Start a conversion of LDR k's channel as simavr does (ADC_IRQ_OUT_TRIGGER -> the part's TRIGGER)
    and return the millivolts the part put on the ADC input."""
    channel = board.robot.mcu_spec.adc_channel(board.robot.pins["ldr"][k])
    bench.irq_raise(f"{LDR_PART}.TRIGGER", mux(ADC_MUX_SINGLE, channel))
    return bench.irq_value(f"{LDR_PART}.OUT{k}")


@pytest.mark.parametrize("lux", [0.0, LUX_10], ids=["dark", "10-lux"])
def test_dark_and_10_lux_levels_match_the_board_constants(pair: Bench, board: Board, model: Model,
                                                           lux: float) -> None:
    ldr = board.ldr
    expected_r = 1.0 / (1.0 / ldr.r_dark_ohm + (1.0 / ldr.r10_ohm if lux else 0.0))  # R10 || R_dark
    if lux:
        pair.light.set_ambient(lux)
        pair.run_for(SETTLE_TAUS * ldr.tau_rise_ms / 1000)
    assert pair.light.resistance(0) == pytest.approx(expected_r, rel=1e-6)
    mv = pair.light.voltage_mv(0)
    low_side = expected_r if ldr.divider == "ldr-to-gnd" else ldr.r_fixed_ohm  # between the ADC pin and GND
    assert mv == pytest.approx(board.robot.avcc_mv * low_side / (expected_r + ldr.r_fixed_ohm), rel=1e-6)
    for k in range(board.robot.sensor_count):
        raised = sample(pair, board, k)
        assert raised == round(pair.light.voltage_mv(k))
        count = raised * 0x3FF // board.robot.aref_mv  # simavr avr_adc.c: (mV * 0x3ff) / vref
        assert count == device_adc_count(mv, board.robot.aref_mv)
        if has_parts_notes_parts(board):  # docs/parts.md's data-sheet counts, 1023 vs 1024
            assert abs(count - HAND_COUNTS_DS[lux]) <= 1


def test_ldr_to_avcc_divider_reads_higher_with_more_light(board: Board, firmware: dict[str, Path]) -> None:
    words = dict(word.split("=", 1) for word in ldr_config(board).split())
    words["divider"] = "ldr-to-avcc"
    image = host_image(board, built_test_image(board, "idle"))
    with Bench([image]) as bench:
        bench.add_part(image.name, "ldr", LDR_PART, " ".join(f"{k}={v}" for k, v in words.items()))
        light = Light(bench)  # the part's readings, without the matrix link
        r_dark = light.resistance(0)
        rf, avcc = board.ldr.r_fixed_ohm, board.robot.avcc_mv
        assert light.voltage_mv(0) == pytest.approx(avcc * rf / (r_dark + rf), rel=1e-12)


def test_conversions_of_other_inputs_are_logged_not_modelled(board: Board, firmware: dict[str, Path]) -> None:
    words = dict(word.split("=", 1) for word in ldr_config(board).split())
    words.update(sensors="1", channels="0")
    config = " ".join(f"{k}={v}" for k, v in words.items())
    image = host_image(board, built_test_image(board, "idle"))
    with Bench([image]) as bench:
        bench.add_part(image.name, "ldr", "one", config)
        bench.log()
        bench.irq_raise("one.TRIGGER", mux(ADC_MUX_DIFF, 0, diff=1))
        bench.irq_raise("one.TRIGGER", mux(ADC_MUX_DIFF, 0, diff=1))  # said once per kind
        assert bench.part_violations("one") == 1
        bench.irq_raise("one.TRIGGER", mux(ADC_MUX_SINGLE, 3))       # a channel with no LDR
        assert bench.part_violations("one") == 2
        log = bench.log()
        assert "not modelled" in log and "differential" in log and "ADC3" in log
        bench.irq_raise("one.TRIGGER", mux(ADC_MUX_SINGLE, 0))
        assert bench.part_violations("one") == 2
        assert bench.irq_value("one.OUT0") > 0


# ------------------------------------------------------------------------------------ light


@pytest.mark.parametrize("lateral_mm", sorted(PARTS_NOTES_LUX))
def test_one_led_illuminance_matches_parts_notes_and_reference(pair: Bench, board: Board, model: Model,
                                                              lateral_mm: float) -> None:
    floor = Floor(pair, board)
    pair.light.pose = pose_over(board, LED, lateral_mm)
    floor.show(LED)
    deliver(pair)
    if has_parts_notes_parts(board):
        notes = PARTS_NOTES_LUX[lateral_mm]
        assert pair.light.illuminance(0) == pytest.approx(notes, rel=PARTS_NOTES_TOLERANCE)
    expected = model.illuminance(*pair.light.pose, lit_mask(board, LED), ambient_lux=0.0)
    for k in range(board.robot.sensor_count):
        assert pair.light.illuminance(k) == pytest.approx(float(expected[k]), rel=EXACT, abs=1e-12)
    floor.show(None)
    deliver(pair)
    assert all(pair.light.illuminance(k) == 0.0 for k in range(board.robot.sensor_count))


@pytest.mark.parametrize("height_mm", [3.0, 7.5, 12.0])
def test_height_change_gives_the_optics_of_that_height(pair: Bench, board: Board, model: Model,
                                                       height_mm: float) -> None:
    """A settable physical quantity: at another LDR height every LDR's illuminance is the reference's
    for that height (E = I0 (h/d)^(m+1) / d^2), from the present on."""
    floor = Floor(pair, board)
    pair.light.pose = pose_over(board, LED, 10.0)
    floor.show(LED)
    deliver(pair)
    pair.light.height_mm = height_mm
    expected = model.with_environment(height_mm=height_mm).illuminance(*pair.light.pose, lit_mask(board, LED),
                                                                       ambient_lux=0.0)
    for k in range(board.robot.sensor_count):
        assert pair.light.illuminance(k) == pytest.approx(float(expected[k]), rel=EXACT, abs=1e-12)


NOISE_MV = 20.0
NOISE_SAMPLES = 4000


def test_noise_is_gaussian_with_the_set_deviation_and_seeded(board: Board, firmware: dict[str, Path]) -> None:
    """Each conversion's voltage gets independent N(0, sigma) noise (rounded to mV as the ADC input
    carries it); the same bench seed gives the same noise, another seed other noise."""
    draws = []
    for seed in (3, 3, 4):
        with two_board_bench(board, built_test_image(board, "idle"), seed=seed) as bench:
            bench.light.set_ambient(LUX_10)  # mid-scale on either divider: the noise is not clipped
            bench.run_for(SETTLE_TAUS * board.ldr.tau_rise_ms / 1000)
            bench.light.noise_mv = NOISE_MV
            clean = bench.light.voltage_mv(0)
            draws.append(np.array([sample(bench, board, 0) for _ in range(NOISE_SAMPLES)]) - clean)
    noise = draws[0]
    # mean within 4 standard errors; the deviation within 5 % (its standard error is ~1.1 % here)
    assert abs(noise.mean()) < 4 * NOISE_MV / math.sqrt(NOISE_SAMPLES)
    assert noise.std() == pytest.approx(math.sqrt(NOISE_MV**2 + 1 / 12), rel=0.05)  # + mV rounding
    assert np.array_equal(draws[0], draws[1]) and not np.array_equal(draws[0], draws[2])


@pytest.mark.parametrize(("setting", "value"), [("height_mm", 0.0), ("height_mm", math.nan),
                                                ("noise_mv", -1.0), ("noise_mv", math.inf)])
def test_impossible_physics_is_refused(pair: Bench, setting: str, value: float) -> None:
    with pytest.raises(BenchError, match=setting.split("_")[0]):
        setattr(pair.light, setting, value)


def test_pose_change_takes_effect_at_the_present_and_g_is_continuous(pair: Bench, board: Board,
                                                                     model: Model) -> None:
    floor = Floor(pair, board)
    floor.show(LED)
    deliver(pair)
    far = model.illuminance(*pair.light.pose, lit_mask(board, LED), ambient_lux=0.0)[0]
    assert pair.light.illuminance(0) == pytest.approx(float(far), rel=EXACT, abs=1e-12)
    r_before = pair.light.resistance(0)
    pair.light.pose = pose_over(board, LED, 10.0)
    assert pair.light.resistance(0) == r_before  # the same instant: G has not moved yet
    near = model.illuminance(*pair.light.pose, lit_mask(board, LED), ambient_lux=0.0)[0]
    assert pair.light.illuminance(0) == pytest.approx(float(near), rel=EXACT)
    assert near > far
    pair.run_for(model.ldr.tau_rise_s / 4)
    assert pair.light.resistance(0) < r_before


def test_multiplexed_led_is_integrated_exactly_not_averaged(pair: Bench, board: Board, model: Model) -> None:
    """One LED under LDR 0 (10 mm off) shown at the display's duty, 1/phases of each refresh, for a
    while: the LDR's resistance is the exact response to the real on/off waveform (the reference, fed
    the matrix's own timeline shifted by the link latency), and far from the response to the average."""
    floor = Floor(pair, board)
    pair.light.pose = pose_over(board, LED, 10.0)
    period_s = 1.0 / board.matrix.refresh_hz
    duty = 1.0 / board.matrix.decoder_phases
    refreshes = 25
    t_start = pair.now_ns
    probes: list[tuple[float, float]] = []
    for _ in range(refreshes):
        floor.show(LED)
        pair.run_for(duty * period_s)
        floor.show(None)
        pair.run_for((1 - duty) * period_s / 2)
        probes.append((robot_s(pair), pair.light.resistance(0)))
        pair.run_for((1 - duty) * period_s / 2)
    deliver(pair)
    probes.append((robot_s(pair), pair.light.resistance(0)))

    t_ns, bitmaps = pair.matrix_timeline(MATRIX)
    lit = np.array([b != bytes(len(b)) for b in bitmaps])  # LED is the only one ever lit here
    frequency = pair.frequency(ROBOT)
    # The robot takes each change at the first of its cycles at or after the scanner's time + latency.
    arrive = [math.ceil((t + pair.quantum_ns) * frequency / NS_PER_S) / frequency for t in t_ns]
    e_on = float(model.illuminance(*pair.light.pose, lit_mask(board, LED), ambient_lux=0.0)[0])
    lux = np.where(lit, e_on, 0.0)
    keep = np.array(arrive) >= t_start / NS_PER_S  # from the first change of this test on
    times = [t_start / NS_PER_S, *np.array(arrive)[keep]]
    segments = [0.0, *lux[keep]]
    g0 = model.ldr.conductance(0.0)
    at = [t for t, _ in probes]
    expected_r = 1.0 / model.ldr.response(times, segments, g0, at)
    measured_r = np.array([r for _, r in probes])
    np.testing.assert_allclose(measured_r, expected_r, rtol=WAVEFORM_TOLERANCE)

    # The average-light model (E * duty all the time) is a different answer: the LDR integrates
    # conductance, which is not linear in light (G ~ E^gamma).
    if has_parts_notes_parts(board):  # how far off the average is depends on the part and the light
        averaged_r = 1.0 / model.ldr.response([times[0]], [e_on * duty], g0, at)
        assert np.all(np.abs(measured_r[-5:] / averaged_r[-5:] - 1) > 0.2)


# ------------------------------------------------------------------------------------ end to end


def test_the_scanners_display_reaches_every_ldr_exactly(bench: Bench, scanner: ScannerClient, board: Board,
                                                        model: Model) -> None:
    """On the rig (both real firmware images, display chips and light wired from the board file): the
    scanner multiplexes one LED near LDR 0 (SHOW BITS); every LDR's resistance is the exact response
    to the illuminance the matrix's own timeline gives at its position (all LEDs, every change)."""
    bench.light.pose = pose_over(board, LED, 10.0)
    scanner.require("SHOW NONE")
    bench.run_for(SETTLE_TAUS * model.ldr.tau_decay_s)  # settled dark: G = G(0) to e^-25
    bench.matrix_forget()
    t_start = robot_s(bench)
    scanner.require(f"SHOW BITS {pattern_hex(list(lit_mask(board, LED)))}")
    probes = []
    for _ in range(E2E_PROBES):
        bench.run_for(E2E_PROBE_S)
        probes.append((robot_s(bench), [bench.light.resistance(k) for k in range(board.robot.sensor_count)]))

    t_ns, bitmaps = bench.matrix_timeline(MATRIX)
    leds = board.matrix.rows * board.matrix.cols
    raw = np.frombuffer(b"".join(bitmaps), dtype=np.uint8).reshape(len(bitmaps), -1)
    lit = np.unpackbits(raw, axis=1, bitorder="little")[:, :leds].astype(bool)
    assert lit[:, LED[0] * board.matrix.cols + LED[1]].any() and lit.sum(axis=1).max() == 1
    frequency = bench.frequency(ROBOT)
    arrive = np.array([math.ceil((t + bench.quantum_ns) * frequency / NS_PER_S) / frequency for t in t_ns])
    lux = model.illuminance(*bench.light.pose, lit, ambient_lux=0.0)   # (changes, sensors)
    before = arrive < t_start
    times = [t_start, *arrive[~before]]
    segments = np.vstack([lux[before][-1:] if before.any() else np.zeros((1, lux.shape[1])), lux[~before]])
    expected = 1.0 / model.ldr.response(times, segments, model.ldr.conductance(0.0), [t for t, _ in probes])
    np.testing.assert_allclose(np.array([r for _, r in probes]), expected, rtol=WAVEFORM_TOLERANCE)
