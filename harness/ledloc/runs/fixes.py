"""Many device fixes on one emulated bench, each checked against the reference, and their figures:
the engine of benchmarks/localization.py and ``ledloc compare-boards``.

Poses are dealt to worker processes round-robin (each worker its own bench), so the figures do not
depend on the number of workers.
"""

from __future__ import annotations

import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from ledloc.board.description import load_board
from ledloc.build import build_firmware
from ledloc.host.locate import locate
from ledloc.reference.geometry import Pose, heading_error_deg
from ledloc.runs.bringup import emulated_scanner
from ledloc.runs.oracle import Reference, check_whole_fix

ROBOT = "robot"


@dataclass(frozen=True)
class Outcome:
    pose: tuple[float, float, float]
    status: str
    estimate: tuple[float, float, float | None] | None
    frames: int
    scan_s: float
    retries: int
    wall_s: float
    sim_s: float
    agrees: bool
    disagreement: str


def run_pipeline(board_name: str, strategy: str, estimator: str,
                 poses: list[Pose]) -> tuple[list[Outcome], float]:
    """Fix every pose on one bench; the outcomes and the robot's awake fraction over them."""
    board = load_board(board_name)
    ref = Reference.of(board)
    outcomes = []
    with emulated_scanner(board, build_firmware(board)) as (bench, client):
        cycles0, asleep0 = bench.cycles(ROBOT), bench.sleep_cycles(ROBOT)
        for pose in poses:
            bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
            start, wall0 = bench.now, time.perf_counter()
            fix = locate(client, board, strategy, estimator, trace=True)
            wall, sim = time.perf_counter() - wall0, bench.now - start
            try:
                check_whole_fix(ref, pose, fix, sim)
                agrees, why = True, ""
            except AssertionError as failure:
                agrees, why = False, str(failure).splitlines()[0]
            estimate = (fix.x, fix.y, fix.heading_deg) if fix.ok else None
            outcomes.append(Outcome((pose.x, pose.y, pose.heading_deg), fix.status, estimate,
                                    fix.frame_count or 0, (fix.scan_us or 0) / 1e6, fix.retries or 0,
                                    wall, sim, agrees, why))
        awake = 1 - (bench.sleep_cycles(ROBOT) - asleep0) / (bench.cycles(ROBOT) - cycles0)
    return outcomes, awake


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def summarize(outcomes: list[Outcome], awake: float, pitch_mm: float) -> dict[str, float]:
    fixed = [o for o in outcomes if o.estimate is not None]
    errors = [math.hypot(o.estimate[0] - o.pose[0], o.estimate[1] - o.pose[1]) for o in fixed]
    headings = [heading_error_deg(o.estimate[2], o.pose[2]) for o in fixed if o.estimate[2] is not None]
    frames = [o.frames for o in outcomes if o.frames]
    scans = [o.scan_s for o in fixed]
    return {
        "poses": len(outcomes),
        "localized_pct": 100 * len(fixed) / len(outcomes),
        "agree_pct": 100 * sum(o.agrees for o in outcomes) / len(outcomes),
        "error_mean_pitch": statistics.fmean(errors) if errors else math.nan,
        "error_median_pitch": percentile(errors, 50),
        "error_p95_pitch": percentile(errors, 95),
        "error_p95_mm": percentile(errors, 95) * pitch_mm,
        "error_max_pitch": max(errors, default=math.nan),
        "heading_p95_deg": percentile(headings, 95),
        "frames_median": percentile(frames, 50),
        "frames_p95": percentile(frames, 95),
        "fix_sim_median_s": percentile(scans, 50),
        "fix_sim_p95_s": percentile(scans, 95),
        "wall_per_fix_median_s": percentile([o.wall_s for o in outcomes], 50),
        "sim_per_wall": sum(o.sim_s for o in outcomes) / sum(o.wall_s for o in outcomes),
        "robot_awake_pct": 100 * awake,
        "retries": sum(o.retries for o in outcomes),
    }




def run_parallel(board_name: str, strategy: str, estimator: str, poses: list[Pose],
                 workers: int) -> tuple[list[Outcome], float]:
    """run_pipeline over ``workers`` processes; the outcomes in pose order and the mean awake fraction."""
    chunks = [poses[w::workers] for w in range(workers) if poses[w::workers]]
    with ProcessPoolExecutor(max_workers=len(chunks)) as pool:
        parts = list(pool.map(run_pipeline, [board_name] * len(chunks), [strategy] * len(chunks),
                              [estimator] * len(chunks), chunks))
    outcomes: list[Outcome | None] = [None] * len(poses)
    for w, (part, _) in enumerate(parts):
        for i, outcome in enumerate(part):
            outcomes[w + i * len(chunks)] = outcome
    return [o for o in outcomes if o is not None], statistics.fmean(a for _, a in parts)
