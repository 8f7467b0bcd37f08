"""Hardware fault survey: for each kind of hardware fault, N poses with the fault drawn where the
pose's LDRs can notice it, one ``LOC ... VERIFY`` each on a fresh bench (ledloc.runs.survey).

    .venv/bin/python benchmarks/hardware_faults.py [--cases 100] [--seed 7] [--jobs N | --scheduler ADDR]
                                                   [--json FILE]

Per kind: the cases the fault affects (the reference's call), those the device reported, the
positions outside the accuracy bound (must be 0), how the LOCs ended, and the verification's cost
(LEDs tested, simulated seconds). Every missed case is printed with its pose and plan.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import Counter
from pathlib import Path

import numpy as np

from ledloc.board.description import load_board
from ledloc.commands.cli import sweep_options
from ledloc.runs.oracle import Reference
from ledloc.runs.poses import seeded_poses
from ledloc.runs.survey import SURVEY_KINDS, draw_case, survey_case
from ledloc.runs.sweep import Sweep


def survey(sweep: Sweep, board_name: str, cases: int, seed: int) -> list[dict]:
    """Every kind's cases (drawn here, from the seed) as one sweep; per kind, its figures."""
    board = load_board(board_name)
    ref = Reference.of(board)
    (board_ref,) = sweep.ship([board])
    drawn = {}
    for kind in SURVEY_KINDS:
        rng = np.random.default_rng([seed, SURVEY_KINDS.index(kind)])
        drawn[kind] = [draw_case(board, ref, kind, pose, rng) for pose in seeded_poses(board, cases, seed)]
    results = sweep.map(survey_case, [(board_ref, case) for kind in SURVEY_KINDS for case in drawn[kind]],
                        label="survey")
    return [figures(kind, results[i * cases:(i + 1) * cases]) for i, kind in enumerate(SURVEY_KINDS)]


def figures(kind: str, outcomes: list) -> dict:
    affected = [o for o in outcomes if o.affected]
    verified = [o.fix for o in outcomes if o.fix.verify is not None]
    return {
        "kind": kind, "cases": len(outcomes), "affected": len(affected),
        "reported": sum(o.reported for o in affected),
        "reported_unaffected": sum(o.reported for o in outcomes if not o.affected),
        "outside_bound": sum(not o.within_bound for o in outcomes),
        "endings": dict(Counter(o.fix.status for o in outcomes)),
        "tested_leds_median": statistics.median(f.verify[0] for f in verified) if verified else None,
        "verify_s_median": statistics.median(f.verify_us / 1e6 for f in verified) if verified else None,
        "missed": [o.case.describe() + " -> " + o.fix.terminal for o in affected if not o.reported],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--board", default="rev-a")
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--seed", type=int, default=7)
    sweep_options(parser)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    with Sweep(args.scheduler, args.jobs or None, "survey") as sweep:
        rows = survey(sweep, args.board, args.cases, args.seed)
    print(f"{'kind':<17} {'cases':>5} {'affected':>8} {'reported':>8} {'rate':>6} {'outside':>7} "
          f"{'tested':>6} {'verify s':>8}  endings")
    for r in rows:
        rate = r["reported"] / r["affected"] if r["affected"] else float("nan")
        print(f"{r['kind']:<17} {r['cases']:>5} {r['affected']:>8} {r['reported']:>8} {rate:>6.1%} "
              f"{r['outside_bound']:>7} {r['tested_leds_median'] or 0:>6} {r['verify_s_median'] or 0:>8.2f}  "
              f"{r['endings']}")
        for missed in r["missed"]:
            print(f"    missed: {missed}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
