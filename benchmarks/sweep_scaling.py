"""The sweep engine's throughput: device study tasks (ledloc.commands.study.device_pose: both device
pipelines at one pose, two whole fixes) per second on 1 and on N workers, the scaling efficiency, and
the projected wall time of a paper-scale device study on a cluster.

    .venv/bin/python benchmarks/sweep_scaling.py [--tasks 16] [--workers 2] [--runs 3]
                                                 [--scheduler ADDR] [--json FILE]

Without --scheduler each count gets a LocalCluster of that many single-threaded workers; with it, the
cluster's workers are used as they are (then only the N-worker figure is measured). Each timed run is
preceded by an untimed warm-up task per worker (process start, imports, the kit's unpacking), so the
figure is the steady rate a long sweep has. The median of --runs runs is reported.

The projections: TASKS_PAPER device tasks (PAPER_STUDY below) over 32 workers, each at the 1-worker
rate times the measured efficiency (this machine's cores, as loaded as they were); and over 32
dedicated cores, a task costing its median CPU time (what a core of its own spends on it), with no
loss to scaling (the ideal).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from ledloc.board.description import load_board
from ledloc.commands.study import device_pose, device_poses, height_for_range
from ledloc.reference.geometry import Pose
from ledloc.runs.kit import BoardRef
from ledloc.runs.sweep import Sweep

RHO = 0.75
# The study the projection assumes: 3 board revisions x 6 sensing ranges (the paper's rho values in
# Figs. 20-22) x 400 poses per point (the reference engine's default sample), one device task (both
# pipelines, 2 fixes) per pose.
PAPER_STUDY = {"revisions": 3, "rhos": 6, "poses": 400}
TASKS_PAPER = PAPER_STUDY["revisions"] * PAPER_STUDY["rhos"] * PAPER_STUDY["poses"]
CLUSTER_CORES = 32


def cpu_timed(ref: BoardRef, height: float, pose: Pose) -> float:
    """device_pose's CPU seconds on its worker (what a task costs a core of its own, whatever the
    machine's load; the worker receives this function by value, cloudpickle)."""
    start = time.process_time()
    device_pose(ref, height, pose)
    return time.process_time() - start


def rate(sweep: Sweep, board_name: str, tasks: int, workers: int, seed: int) -> tuple[float, float]:
    """Device tasks per second over ``tasks`` tasks, after a warm-up, and the tasks' median CPU s."""
    board = load_board(board_name)
    (ref,) = sweep.ship([board])
    height = height_for_range(board, RHO)
    warm = device_poses(board, RHO, workers, seed + 1)
    sweep.map(cpu_timed, [(ref, height, pose) for pose in warm], label="warm-up")
    poses = device_poses(board, RHO, tasks, seed)
    t0 = time.perf_counter()
    cpu = sweep.map(cpu_timed, [(ref, height, pose) for pose in poses], label="timed")
    return tasks / (time.perf_counter() - t0), statistics.median(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--board", default="rev-a")
    parser.add_argument("--tasks", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    counts = [args.workers] if args.scheduler else [1, args.workers]
    rates: dict[int, list[float]] = {n: [] for n in counts}
    cpu: list[float] = []
    for run in range(args.runs):
        for n in counts:  # interleaved, so machine noise hits both alike
            with Sweep(args.scheduler, None if args.scheduler else n, progress=False) as sweep:
                tasks_per_s, cpu_s = rate(sweep, args.board, args.tasks, n, seed=run)
            rates[n].append(tasks_per_s)
            cpu.append(cpu_s)
    cpu_s = statistics.median(cpu)
    result: dict = {"tasks_per_run": args.tasks, "runs": args.runs, "fixes_per_task": 2,
                    "cpu_s_per_task": cpu_s,
                    f"{CLUSTER_CORES}_dedicated_cores_ideal_min": TASKS_PAPER * cpu_s / CLUSTER_CORES / 60}
    for n in counts:
        result[f"tasks_per_s_{n}_workers"] = statistics.median(rates[n])
        result[f"fixes_per_s_{n}_workers"] = 2 * statistics.median(rates[n])
    if not args.scheduler:
        one, many = result["tasks_per_s_1_workers"], result[f"tasks_per_s_{args.workers}_workers"]
        efficiency = many / (args.workers * one)
        result["scaling_efficiency"] = efficiency
        cluster_rate = CLUSTER_CORES * one * efficiency
        result["paper_study"] = {**PAPER_STUDY, "tasks": TASKS_PAPER, "fixes": 2 * TASKS_PAPER,
                                 "one_core_h": TASKS_PAPER / one / 3600,
                                 f"{CLUSTER_CORES}_cores_min": TASKS_PAPER / cluster_rate / 60}
    print(json.dumps(result, indent=2))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
