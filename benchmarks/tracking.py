"""Tracking a moving robot on the emulated bench: fixes per second, position and heading error p95 against
the true pose at each line's instant, and lost lines, vs speed, on a straight line and on the circle;
the cold fix's device time; and the emulator's wall seconds per simulated second while tracking, beside
a static fix's (LOC).

    .venv/bin/python benchmarks/tracking.py [--board rev-a] [--seed 0] [--speeds 0.5,1,2.5,5]
                                            [--paths line,circle] [--static 3] [--json]

Each (path, speed) is one run on a fresh bench (ledloc.runs.tracking.run_route: the cold fix at rest,
then each segment's DRIVE and the TRK lines that cover it). ``line`` is 10 pitches straight along the
floor's middle row (``start 2.5 <middle> 0``, ``line 10``), ``circle`` the built-in one (radius 4 about
the floor's centre). fixes/s counts ``st=fix`` lines per second of the TRACK commands' device time; the
p95 errors are over the measured lines (fix and check). The static figure: ``--static`` LOCs (default
pipeline) at the default pose on one bench, their wall time over their simulated time. One run per
figure (the bench is deterministic for a seed; the wall figures are of this machine, one sample each);
the line at the first speed once more without the true-pose recorder (its 2 ms stops cost wall time).
"""

from __future__ import annotations

import argparse
import json
import time

from ledloc.board.description import Board, load_board
from ledloc.host.client import ScannerClient
from ledloc.host.locate import locate
from ledloc.host.route import Route, centre, parse_route, route
from ledloc.reference.optics import Model
from ledloc.runs.bringup import emulated_scanner
from ledloc.runs.poses import default_pose
from ledloc.runs.tracking import LineTimes, run_route

LINE_PITCHES = 10.0
LINE_START_X = 2.5


def straight(board: Board, speed: float) -> Route:
    _, cy = centre(board)
    return parse_route(board, f"start {LINE_START_X} {cy} 0\nline {LINE_PITCHES}\n", speed, "line")


def planned(board: Board, path: str, speed: float) -> Route:
    return straight(board, speed) if path == "line" else route(board, path, speed)


def tracked(board: Board, path: str, speed: float, seed: int, record: bool = True, slip: float = 0.0,
            mismatch: float = 0.0) -> dict:
    with emulated_scanner(board, seed=seed) as (bench, client):
        bench.drive.set_slip(slip)
        bench.drive.set_mismatch(mismatch)
        times = LineTimes(client.port, bench)
        sim0, wall0 = bench.now, time.perf_counter()
        run = run_route(ScannerClient(times, client.reply_timeout), times, board, planned(board, path, speed),
                        Model.from_board(board).frame_hold_s(), bench, record)
        wall, sim = time.perf_counter() - wall0, bench.now - sim0
    return {"path": path, "speed": speed, "status": run.status, **run.summary(), "wall_per_sim_s": wall / sim}


def static(board: Board, seed: int, fixes: int) -> dict:
    with emulated_scanner(board, seed=seed) as (bench, client):
        pose = default_pose(board)
        bench.drive.set_pose(pose.x, pose.y, pose.heading_deg)
        sim0, wall0 = bench.now, time.perf_counter()
        ok = sum(locate(client, board).ok for _ in range(fixes))
        wall, sim = time.perf_counter() - wall0, bench.now - sim0
    return {"fixes": fixes, "localized": ok, "fix_s": sim / fixes, "wall_per_sim_s": wall / sim}


def fmt(value: object, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--board", default="rev-a")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--speeds", default="0.5,1,2.5,5", help="pitches per second, comma-separated")
    parser.add_argument("--paths", default="line,circle", help="line, circle (comma-separated)")
    parser.add_argument("--static", type=int, default=3, help="static LOCs for the wall-time comparison")
    parser.add_argument("--slip", type=float, default=0.0,
                        help="each wheel's slip (ground = (1 - slip) x rim speed), unknown to the robot")
    parser.add_argument("--mismatch", type=float, default=0.0,
                        help="the wheels' radii differ by this fraction (right larger), unknown to the robot")
    parser.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    args = parser.parse_args()
    board = load_board(args.board)
    rows = [tracked(board, path, float(speed), args.seed, slip=args.slip, mismatch=args.mismatch)
            for path in args.paths.split(",") for speed in args.speeds.split(",")]
    still = static(board, args.seed, args.static)
    bare = tracked(board, "line", float(args.speeds.split(",")[0]), args.seed, record=False)
    if args.json:
        print(json.dumps({"board": board.revision, "seed": args.seed, "tracking": rows, "static": still,
                          "unrecorded_wall_per_sim_s": bare["wall_per_sim_s"]}, indent=2))
        return
    print(f"tracking on the emulated bench: {board.revision}, seed {args.seed}, slip {args.slip:g}, "
          f"mismatch {args.mismatch:g}\n")
    print(f"{'path':<7} {'pitch/s':>7} {'status':<14} {'fixes/s':>7} {'err p95':>7} {'hdg p95':>7} "
          f"{'lost':>4} {'refix':>5} {'lines':>5} {'cold fix s':>10} {'wall/sim':>8}")
    for r in rows:
        print(f"{r['path']:<7} {r['speed']:>7g} {r['status']:<14} {fmt(r['fixes_per_s'], '7.2f')} "
              f"{fmt(r['error_p95_pitch'], '7.3f')} {fmt(r['heading_p95_deg'], '7.2f')} {r['lost']:>4} "
              f"{r['refixes']:>5} {r['lines']:>5} {fmt(r['cold_fix_s'], '10.3f')} {r['wall_per_sim_s']:8.3f}")
    print(f"line at {bare['speed']:g} pitch/s without the true-pose recorder: "
          f"{bare['wall_per_sim_s']:.3f} wall s per simulated s")
    print(f"static  LOC x {still['fixes']} ({still['localized']} localized): {still['fix_s']:.3f} s a fix "
          f"simulated, {still['wall_per_sim_s']:.3f} wall s per simulated s")
    print("\nerr p95: pitches, hdg p95: degrees, over the fix and check lines, against the true pose at each "
          "line's instant; wall/sim: wall seconds per simulated second on this machine (one run).")


if __name__ == "__main__":
    main()
