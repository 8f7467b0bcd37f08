"""Localization on the device, measured: the scanner firmware runs whole fixes under the emulator for
seeded random poses (every LDR over the floor), per pipeline (strategy + estimator), and each fix is
checked against the reference (ledloc.runs.oracle) as the property suite checks it.

    .venv/bin/python benchmarks/localization.py [--poses 300] [--paper-poses 300] [--raster-poses 10]
                                                [--jobs N | --scheduler ADDR] [--seed 1] [--json FILE]

Reported per pipeline: poses localized, position error (pitch and mm: mean, median, p95, max) and
heading error (p95) against the true pose, device-vs-reference agreement (frames, reports, estimate),
frames per fix (median, p95), simulated fix time (median, p95), wall time per fix, simulated seconds
per wall second, and the robot's awake fraction (its cycles not asleep) over the fixes. Every fix is a
task of the sweep engine (ledloc.runs.sweep) on a fresh bench, so the figures (wall times aside) do not
depend on --jobs or the cluster.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path

from ledloc.board.description import load_board
from ledloc.commands.cli import sweep_options
from ledloc.runs.fixes import run_fixes, summarize
from ledloc.runs.poses import seeded_poses
from ledloc.runs.sweep import Sweep


def measure(sweep: Sweep, board_name: str, plan: dict[tuple[str, str], int], seed: int) -> dict:
    board = load_board(board_name)
    (ref,) = sweep.ship([board])
    results, failures = {}, {}
    for (strategy, estimator), count in plan.items():
        (outcomes,) = run_fixes(sweep, [ref], strategy, estimator, seeded_poses(board, count, seed))
        name = f"{strategy}+{estimator}"
        results[name] = summarize(outcomes, board.matrix.pitch_mm)
        failures[name] = [asdict(o) for o in outcomes if not o.agrees or o.estimate is None]
    return {"board": board_name, "seed": seed, "pipelines": results, "not_localized_or_disagreeing": failures}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--board", default="rev-a")
    parser.add_argument("--poses", type=int, default=300, help="gray + rigid-fit poses")
    parser.add_argument("--paper-poses", type=int, default=300, help="paper + circle3 and paper + two-points")
    parser.add_argument("--raster-poses", type=int, default=10, help="raster + rigid-fit (slow)")
    sweep_options(parser)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", type=Path, help="also write the figures (and every failure) here")
    args = parser.parse_args()
    plan = {("gray", "rigid-fit"): args.poses, ("paper", "circle3"): args.paper_poses,
            ("paper", "two-points"): args.paper_poses, ("raster", "rigid-fit"): args.raster_poses}
    plan = {k: v for k, v in plan.items() if v > 0}
    t0 = time.perf_counter()
    with Sweep(args.scheduler, args.jobs or None, "localization") as sweep:
        result = measure(sweep, args.board, plan, args.seed)
    result["wall_s"] = time.perf_counter() - t0
    names = list(result["pipelines"])
    print(f"{'':<24}" + "".join(f"{n:>20}" for n in names))
    for key in next(iter(result["pipelines"].values())):
        print(f"{key:<24}" + "".join(f"{result['pipelines'][n][key]:>20.4g}" for n in names))
    for name, bad in result["not_localized_or_disagreeing"].items():
        for o in bad[:5]:
            print(f"{name}: pose {o['pose']} {o['status']} {o['disagreement']}")
    print(f"wall {result['wall_s']:.1f} s on {sweep.where}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
