"""Fast frame decisions, simulated: how long each frame of a cold fix takes under each decision rule of
ledloc.reference.decision, for seeded poses on the floor, and how often a rule decides wrong.

    .venv/bin/python benchmarks/fast_decisions.py [--poses 200] [--seed 1] [--p-false 1e-6] [--json [FILE]]

No emulator: each LDR's light in each frame of the default search (Gray code, 16 frames on 16 x 16)
and the two check frames (floor lit, floor dark) comes from the reference optics for the pose; the LDR's
conductance is stepped exactly phase by phase under the multiplexed floor; the robot's samples carry
the board's sensor noise (noise_max_mv per conversion, Gaussian). Every LDR starts dark-settled (the
robot was calibrated on the dark floor). Per board and rule: the frame time (max over the LDRs) median
and p95 over all frames and poses, the cold fix's time, the false decisions per LDR-frame, the frames
that fell back to today's hold, and per transition class the noise-free decision times with the
information bound.

The cold fix: the frames' times plus, per frame, the radio exchange measured today, plus the rest of
the fix (the estimate's exchanges), both from the project's measurements on rev-a (docs/
radio-protocol.md "Cost": one SAMPLE exchange 13.1 ms; the default fix 3794.3 ms device-timed, seed 0);
the rest is the measured fix minus its frames at today's hold and their exchanges. The exchange includes
the robot's one sample today; a rule that decides from the samples it took while the frame was shown
replies at once, so a frame costs its decision time plus the exchange less one sample (today's hold:
195 + 13.1 ms, as measured). rev-b was not measured: the same radio and firmware, the same figures.
``--noise-mv`` replaces the board's noise_max_mv (a sensitivity: the emulated bench has none unless set).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ledloc.board.description import Board, load_board
from ledloc.board.firmware import define, facts
from ledloc.reference import decision
from ledloc.reference.geometry import Grid
from ledloc.reference.optics import MS_PER_S, Model
from ledloc.reference.strategies import make_strategy
from ledloc.runs.poses import seeded_poses

BOARDS = ("rev-a", "rev-b")
# Measured on rev-a (docs/radio-protocol.md, "Cost (rev-a, measured on the emulator)").
EXCHANGE_MS = 13.1
FIX_MS = 3794.3
ADC_H = "firmware/common/adc.h"


def sensor_of(board: Board, noise_mv: float | None = None) -> decision.Sensor:
    """The board's sensor model; the ADC conversion time from the firmware's own constants (adc.h)."""
    clock_hz = board.robot.f_cpu_hz // define(ADC_H, "ADC_PRESCALER")
    conversion_us = -(-define(ADC_H, "ADC_CONVERSION_CLOCKS") * 1_000_000 // clock_hz)
    sampling = decision.Sampling(conversion_us, board.robot.sensor_count, board.matrix.refresh_hz,
                                 board.ldr.noise_max_mv if noise_mv is None else noise_mv)
    return decision.Sensor(Model.from_board(board), sampling, board.matrix.refresh_hz)


def led_phases(board: Board) -> np.ndarray:
    """The decoder phase each LED is lit in (LED k = row * cols + col): phase j sinks columns j + offset."""
    m = board.matrix
    col_phase = np.full(m.cols, -1)
    for phase in range(m.decoder_phases):
        for offset in m.column_offsets:
            if phase + offset < m.cols:
                col_phase[phase + offset] = phase
    if (col_phase < 0).any():
        raise ValueError(f"{board.board.revision}: some columns are in no decoder phase")
    return np.tile(col_phase, m.rows)


def frame_masks(board: Board) -> np.ndarray:
    """The Gray search's frames (fixed: it does not adapt) and the check frames, lit LEDs (frames, LEDs)."""
    grid = Grid.from_board(board)
    search = make_strategy("gray", grid, board.robot.sensor_count)
    masks = []
    while (pattern := search.next_frame()) is not None:
        masks.append(pattern.mask(grid).ravel())
        search.feed(np.zeros(board.robot.sensor_count, dtype=bool))
    checks = int(facts()["check_frames"])
    if checks != 2:
        raise ValueError(f"the firmware has {checks} check frames; this benchmark models two (lit, dark)")
    masks += [np.ones(grid.size, dtype=bool), np.zeros(grid.size, dtype=bool)]
    return np.array(masks)


@dataclass(frozen=True)
class Scene:
    """Seeded poses on one board: each frame's light per phase, pose and LDR, and the truth."""

    sensor: decision.Sensor
    targets: np.ndarray
    must: np.ndarray
    g0: np.ndarray
    exchange_ms: float
    rest_ms: float


def scene(board_name: str, poses: int, seed: int, noise_mv: float | None = None) -> Scene:
    board = load_board(board_name)
    sensor = sensor_of(board, noise_mv)
    model = sensor.model
    masks = frame_masks(board)
    leds = model.led_positions_mm()
    tables = np.array([model.optics.table(model.sensor_positions_mm(p.x, p.y, p.heading_deg), leds)
                       for p in seeded_poses(board, poses, seed)])
    targets = decision.frame_light(sensor, tables, masks, led_phases(board))
    must = decision.truth(sensor, tables, masks)
    hold_a_ms = Model.from_board(load_board("rev-a")).frame_hold_s() * MS_PER_S
    rest_ms = FIX_MS - len(masks) * (hold_a_ms + EXCHANGE_MS)
    # Today's exchange includes the robot's one sample; deciding from samples already taken, it replies
    # at once: the exchange less one sample (and the frame stays lit meanwhile).
    exchange_ms = EXCHANGE_MS - sensor.sample_s * MS_PER_S
    return Scene(sensor, targets, must, np.full(tables.shape[:2], sensor.limits.off), exchange_ms, rest_ms)


def evaluate(sc: Scene, rule: decision.Rule, seed: int, p_false: float) -> tuple[decision.FrameRun,
                                                                                 decision.Verdict]:
    run = decision.run_frames(sc.sensor, rule, sc.targets, sc.g0, p_false, np.random.default_rng(seed),
                              sc.exchange_ms / MS_PER_S)
    return run, decision.judge(sc.sensor, run, sc.must, sc.targets)


def measure(board_name: str, poses: int, seed: int, p_false: float, noise_mv: float | None = None) -> dict:
    sc = scene(board_name, poses, seed, noise_mv)
    sensor, frames = sc.sensor, sc.targets.shape[0]
    rules = {}
    for name, rule in decision.RULES.items():
        t0 = time.perf_counter()
        run, verdict = evaluate(sc, rule, seed, p_false)
        frame_ms = run.frame_s * MS_PER_S
        fix_ms = frame_ms.sum(axis=0) + frames * sc.exchange_ms + sc.rest_ms
        rules[name] = {
            "frame_ms": {"median": float(np.median(frame_ms)), "p95": float(np.percentile(frame_ms, 95)),
                         "max": float(frame_ms.max())},
            "fix_ms": {"median": float(np.median(fix_ms)), "p95": float(np.percentile(fix_ms, 95))},
            "false": int(verdict.false.sum()),
            "collapsed": int(verdict.collapsed.sum()),
            "ldr_frames": int(verdict.false.size),
            "fallback_frames": int(run.fallback.any(axis=-1).sum()),
            "wall_s": time.perf_counter() - t0,
        }
    return {
        "board": board_name, "poses": poses, "seed": seed, "p_false": p_false,
        "noise_mv": sensor.sampling.noise_mv, "sample_ms": sensor.sample_s * MS_PER_S,
        "rounds": sensor.sampling.rounds, "hold_ms": sensor.model.frame_hold_s() * MS_PER_S,
        "exchange_ms": sc.exchange_ms, "rest_ms": sc.rest_ms,
        "rules": rules, "classes_ms": decision.class_table(sensor, p_false, sc.exchange_ms / MS_PER_S),
    }


def show(result: dict) -> None:
    print(f"{result['board']}: {result['poses']} poses, seed {result['seed']}, p_false {result['p_false']:g} "
          f"per LDR-frame; sample {result['sample_ms']:.2f} ms ({result['rounds']} rounds), "
          f"hold {result['hold_ms']:.0f} ms")
    print(f"  {'rule':13s} {'frame med':>9s} {'p95':>7s} {'max':>7s} {'fix med':>8s} {'p95':>7s} "
          f"{'false':>6s} {'coll.':>5s} {'fallback':>8s}")
    for name, r in result["rules"].items():
        f, x = r["frame_ms"], r["fix_ms"]
        print(f"  {name:13s} {f['median']:9.1f} {f['p95']:7.1f} {f['max']:7.1f} {x['median']:8.1f} "
              f"{x['p95']:7.1f} {r['false']:6d} {r['collapsed']:5d} {r['fallback_frames']:8d}"
              f"   (of {r['ldr_frames']} LDR-frames)")
    names = list(next(iter(result["classes_ms"].values())))
    print("  per class (ms, noise-free at the rules' margins): " + " ".join(names))
    for cls, row in result["classes_ms"].items():
        print(f"    {cls:24s} " + " ".join(f"{row[n]:8.1f}" for n in names))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--poses", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--p-false", type=float, default=1e-6, help="allowed false decisions per LDR-frame")
    parser.add_argument("--noise-mv", type=float, help="sensor noise per conversion (default: the board's)")
    parser.add_argument("--board", action="append", choices=BOARDS, help="default: every board")
    parser.add_argument("--json", nargs="?", const="-", help="the figures as JSON: to FILE, or stdout alone")
    args = parser.parse_args()
    results = [measure(b, args.poses, args.seed, args.p_false, args.noise_mv) for b in args.board or BOARDS]
    text = json.dumps(results, indent=1) + "\n"
    if args.json == "-":
        print(text, end="")
        return
    for result in results:
        show(result)
    if args.json:
        Path(args.json).write_text(text)


if __name__ == "__main__":
    main()
