"""Radio loss sweep: whole default fixes (gray + rigid fit) on the emulated bench with every packet on
the air dropped with probability p (the air's seeded fault plan), for p from 0 to 60 % and 100 %.

    .venv/bin/python benchmarks/radio_loss.py [--poses 20] [--json FILE]

Per loss rate: fixes localized, device = reference on the fixes that localized (ledloc.runs.oracle), p95
error, median device-timed fix time and its radio share, retries per fix (the scanner's and the
chips' retransmissions, as LOC counts them), and the failures (ERR RADIO) with their simulated
duration — at 100 % loss every fix must end in a bounded ERR.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

import numpy as np

from ledloc.board.description import load_board
from ledloc.build import build_firmware
from ledloc.emu.air import expected_retransmissions
from ledloc.host.locate import answer_budget_s, locate
from ledloc.runs.bringup import emulated_scanner
from ledloc.runs.oracle import Reference, accuracy_bound, check_estimate
from ledloc.runs.poses import seeded_poses

LOSSES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 1.0)


def sweep(board_name: str, poses: int, seed: int) -> list[dict]:
    board = load_board(board_name)
    ref = Reference.of(board)
    bound = accuracy_bound(ref)
    rows = []
    with emulated_scanner(board, build_firmware(board), seed=seed) as (bench, client):
        for loss in LOSSES:
            bench.air.set_faults(drop=loss)
            errors, scans, radio, retries, frames, failures, agree = [], [], [], [], [], [], 0
            for pose in seeded_poses(board, poses, seed):
                bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
                start = bench.now
                fix = locate(client, board)
                took = bench.now - start
                if not fix.ok:
                    failures.append((fix.terminal, took))
                    continue
                try:
                    check_estimate(ref, pose, fix)
                    agree += 1
                except AssertionError:
                    pass
                errors.append(math.hypot(fix.x - pose.x, fix.y - pose.y))
                scans.append(fix.scan_us / 1e6)
                radio.append(fix.radio_us / 1e6)
                retries.append(fix.retries)
                frames.append(fix.frame_count + len(fix.checks))  # search and check frames
            rows.append({
                "loss": loss, "poses": poses, "localized": len(errors), "agree": agree,
                "within_bound": sum(e <= bound for e in errors),
                "error_p95_pitch": float(np.percentile(errors, 95)) if errors else None,
                "fix_median_s": statistics.median(scans) if scans else None,
                "radio_median_s": statistics.median(radio) if radio else None,
                "retries_per_fix": statistics.fmean(retries) if retries else None,
                "model_retries_per_fix": statistics.median(frames) * expected_retransmissions(
                    loss, board.radio.auto_retransmit_count) if frames else None,
                "failures": len(failures),
                "failure_kinds": sorted({t for t, _ in failures}),
                "failure_max_s": max((d for _, d in failures), default=None),
                "answer_budget_s": answer_budget_s(board, "gray", ref.design.frame_hold_s()),
            })
        bench.air.set_faults(drop=0.0)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--board", default="rev-a")
    parser.add_argument("--poses", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    rows = sweep(args.board, args.poses, args.seed)
    print(f"{'loss':>5} {'localized':>9} {'agree':>5} {'in bound':>8} {'p95 err':>8} {'fix s':>7} "
          f"{'radio s':>8} {'retries':>8} {'model':>6} {'fail':>5} {'fail max s':>10}  kinds")

    def f(v: float | None, spec: str) -> str:
        return "-" if v is None else format(v, spec)

    for r in rows:
        print(f"{r['loss']:>5.0%} {r['localized']:>9} {r['agree']:>5} {r['within_bound']:>8} "
              f"{f(r['error_p95_pitch'], '.3f'):>8} {f(r['fix_median_s'], '.3f'):>7} "
              f"{f(r['radio_median_s'], '.3f'):>8} {f(r['retries_per_fix'], '.1f'):>8} "
              f"{f(r['model_retries_per_fix'], '.1f'):>6} {r['failures']:>5} "
              f"{f(r['failure_max_s'], '.3f'):>10}  {', '.join(r['failure_kinds'])}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
