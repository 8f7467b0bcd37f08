"""``ledloc study``: the paper's simulation study (section 4, Figs. 19-22) reproduced, with the
paper's pipeline beside the better one.

Quantities, for a robot of the board's ring radius with N LDRs on grids of G x G LEDs, LDRs that see
every LED within the sensing range rho (pitches: the paper's "pixels" are undefined, see
docs/geometry.md), poses with the ring inside the LED span and uniform heading:

- full detection (Fig. 19): the fraction of poses in which every LDR sees at least one LED, against N
  for several rho;
- detected neighbour LEDs (Figs. 20-21): the mean number of LEDs an LDR sees, against rho;
- localization error (Fig. 22): the mean distance of the estimate from the true centre, against rho,
  for the paper's pipeline (its search, one LED per LDR, eqs. 2-4 on the first three, 2-point
  otherwise) and the better one (Gray codes with complements decoded per LDR, rigid fit of the ring).
  A pose without a fix does not enter the mean; the fraction localized is reported beside it.

Two engines:
- ``reference``: the ideal disk model (ledloc.reference), fast, every grid;
- ``device``: the real firmware under the emulator on the board (16 x 16), for a sample of poses;
  its sensing range is set by the LDRs' height (ledloc.emu.light), found so that the board's optics give
  the wanted rho. Each device figure comes with a 95 % confidence interval and is compared with the
  reference engine's value on the same grid at the same rho.

Outputs (in --out): ``study.csv`` (one row per engine, grid, rho, LDRs, pipeline and quantity: value,
sample size, 95 % interval) and ``fig19_full_detection.png``, ``fig21_neighbours.png``,
``fig22_error.png``, and with the device engine ``device_vs_reference.png``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ledloc.board.description import Board, load_board
from ledloc.reference.estimators import (
    FIRST,
    FIRST_FOUND,
    LARGEST_AREA,
    LOWEST_INDEX,
    paper_fix,
    rigid_fit,
    sensor_points,
)
from ledloc.reference.geometry import DiskSensing, Grid, Pose, Robot, Scene, random_poses
from ledloc.reference.strategies import run
from ledloc.runs.environment import Environment
from ledloc.runs.kit import BoardRef

if TYPE_CHECKING:
    from ledloc.runs.sweep import Sweep

GRIDS = (16, 32, 42, 64)
SENSOR_COUNTS = tuple(range(1, 17))
RHOS = (0.35, 0.5, 0.71, 1.0, 1.41, 2.0)
DEVICE_RHOS = (0.5, 0.75, 1.0)
# paper-literal: the paper's search and estimator as printed (the first three points, the first LED
# its search finds); paper: the same search with the firmware's estimator choices (the largest-area
# triple, the LED of lowest index: LOC paper circle3); better: Gray + complements, rigid fit.
PIPELINES = ("paper-literal", "paper", "better")
DEVICE_PIPELINES = (("paper", "paper", "circle3"), ("better", "gray", "rigid-fit"))
Z95 = 1.959964  # two-sided 95 % normal quantile
HEIGHT_SEARCH_MM = (0.5, 50.0)
BISECTIONS = 60

FULL, NEIGHBOURS, ERROR, LOCALIZED = "full_detection", "neighbours_per_ldr", "error_pitch", "localized"


@dataclass(frozen=True)
class Row:
    engine: str
    grid: int
    rho: float
    sensors: int
    pipeline: str  # "" for quantities of the sensing alone
    quantity: str
    value: float
    n: int
    ci_low: float
    ci_high: float


def wilson(successes: int, n: int) -> tuple[float, float, float]:
    """A proportion and its 95 % Wilson score interval."""
    if n == 0:
        return math.nan, math.nan, math.nan
    p = successes / n
    centre = (p + Z95**2 / (2 * n)) / (1 + Z95**2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / (1 + Z95**2 / n)
    # The interval holds p in exact arithmetic; rounding can put p = 0 or 1 a hair outside it.
    return p, min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half))


def mean_ci(values: Sequence[float]) -> tuple[float, float, float]:
    """A mean and its 95 % normal interval."""
    if not values:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(values))
    half = Z95 * float(np.std(values, ddof=1)) / math.sqrt(len(values)) if len(values) > 1 else math.inf
    return mean, mean - half, mean + half


# ------------------------------------------------------------------------------------ reference engine


@dataclass(frozen=True)
class Cell:
    grid: int
    rho: float
    radius: float
    sensor0_deg: float
    poses: int
    seed: int
    pipelines: bool  # also the estimates (only for the board's sensor count: the slow part)
    sensor_counts: tuple[int, ...]
    board_sensors: int


def reference_cell(cell: Cell) -> list[Row]:
    """Every quantity of one grid and rho on the disk model."""
    grid = Grid(cell.grid, cell.grid)
    sensing = DiskSensing(cell.rho)
    led_xy = grid.led_positions()
    rows = []
    for n in cell.sensor_counts:
        robot = Robot(n, cell.radius, cell.sensor0_deg)
        scene = Scene(grid, robot)
        poses = random_poses(np.random.default_rng([cell.seed, cell.grid, n, int(cell.rho * 1000)]),
                             cell.poses, scene)
        full, seen = 0, []
        errors: dict[str, list[float]] = {p: [] for p in PIPELINES}
        for pose in poses:
            visible = sensing.visible(robot.sensor_positions(pose), led_xy)
            counts = visible.sum(axis=1)
            full += bool((counts > 0).all())
            seen.extend(counts.tolist())
            if cell.pipelines and n == cell.board_sensors:
                per_sensor = [frozenset(np.flatnonzero(v).tolist()) for v in visible]
                gray = run("gray", grid, per_sensor).per_sensor
                literal = paper_fix(*sensor_points(per_sensor, grid, FIRST_FOUND), robot, FIRST)
                paper = paper_fix(*sensor_points(per_sensor, grid, LOWEST_INDEX), robot, LARGEST_AREA)
                better = rigid_fit(*sensor_points(gray, grid), robot)
                for name, fix in (("paper-literal", literal), ("paper", paper), ("better", better)):
                    if fix.ok:
                        errors[name].append(fix.error(pose))
        rows.append(Row("reference", cell.grid, cell.rho, n, "", FULL, *_prop(full, len(poses))))
        rows.append(Row("reference", cell.grid, cell.rho, n, "", NEIGHBOURS, *_mean(seen)))
        if cell.pipelines and n == cell.board_sensors:
            for name in PIPELINES:
                rows.append(Row("reference", cell.grid, cell.rho, n, name, ERROR, *_mean(errors[name])))
                rows.append(Row("reference", cell.grid, cell.rho, n, name, LOCALIZED,
                                *_prop(len(errors[name]), len(poses))))
    return rows


def _prop(successes: int, n: int) -> tuple[float, int, float, float]:
    p, lo, hi = wilson(successes, n)
    return p, n, lo, hi


def _mean(values: Sequence[float]) -> tuple[float, int, float, float]:
    m, lo, hi = mean_ci(values)
    return m, len(values), lo, hi


# ------------------------------------------------------------------------------------ device engine


def height_for_range(board: Board, rho: float) -> float:
    """The LDR height (mm) at which the board's optics give sensing range rho (pitches); the range
    grows with the height over HEIGHT_SEARCH_MM (the LED beam is narrower than the LDR's field)."""
    from ledloc.reference.optics import Model

    model = Model.from_board(board)
    low, high = HEIGHT_SEARCH_MM

    def range_at(h: float) -> float:
        return model.with_environment(height_mm=h).sensing_range_pitch()

    if not range_at(low) <= rho <= range_at(high):
        raise ValueError(f"rho {rho} is outside what LDR heights {low}..{high} mm give on {board.revision}")
    for _ in range(BISECTIONS):
        mid = (low + high) / 2
        low, high = (mid, high) if range_at(mid) < rho else (low, mid)
    return (low + high) / 2


@dataclass(frozen=True)
class DevicePose:
    """What the device did at one pose: per pipeline, the position error (None without a fix); and
    the paper pipeline's detection (its rows phase attributes every LED an LDR sees, geometry-notes)."""

    errors: dict[str, float | None]
    every_ldr_detected: bool
    seen: tuple[int, ...]  # LEDs each LDR saw


def device_pose(ref: BoardRef, height_mm: float, pose: Pose) -> DevicePose:
    """Both pipelines at one pose on a fresh bench with the LDRs at height_mm: a sweep's task."""
    from ledloc.host.locate import locate
    from ledloc.runs.bringup import emulated_scanner

    errors: dict[str, float | None] = {}
    with ref.bench_images() as (board, images), emulated_scanner(board, images) as (bench, client):
        Environment(board.optics.ambient_lux, height_mm, 0.0).apply(bench.light)
        bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
        for name, strategy, estimator in DEVICE_PIPELINES:
            fix = locate(client, board, strategy, estimator)
            errors[name] = math.hypot(fix.x - pose.x, fix.y - pose.y) if fix.ok else None
            if name == "paper":
                detected = all(s.detected for s in fix.sensors)
                seen = tuple(s.count if s.detected else 0 for s in fix.sensors)
    return DevicePose(errors, detected, seen)


def device_poses(board: Board, rho: float, count: int, seed: int) -> list[Pose]:
    scene = Scene(Grid.from_board(board), Robot.from_board(board))
    return random_poses(np.random.default_rng([seed, int(rho * 1000)]), count, scene)


def device_rows(board: Board, rho: float, results: Sequence[DevicePose]) -> list[Row]:
    """The device's figures at one rho from its poses' results."""
    grid, n, count = board.matrix.cols, board.robot.sensor_count, len(results)
    full = sum(r.every_ldr_detected for r in results)
    seen = [c for r in results for c in r.seen]
    rows = [Row("device", grid, rho, n, "", FULL, *_prop(full, count)),
            Row("device", grid, rho, n, "", NEIGHBOURS, *_mean(seen))]
    for name, _, _ in DEVICE_PIPELINES:
        errors = [r.errors[name] for r in results if r.errors[name] is not None]
        rows.append(Row("device", grid, rho, n, name, ERROR, *_mean(errors)))
        rows.append(Row("device", grid, rho, n, name, LOCALIZED, *_prop(len(errors), count)))
    return rows


# ------------------------------------------------------------------------------------ running


@dataclass(frozen=True)
class Plan:
    board: str = "rev-a"
    engines: tuple[str, ...] = ("reference",)
    grids: tuple[int, ...] = GRIDS
    rhos: tuple[float, ...] = RHOS
    poses: int = 400
    device_rhos: tuple[float, ...] = DEVICE_RHOS
    device_poses: int = 50
    seed: int = 1


def _cells(plan: Plan, board: Board) -> list[Cell]:
    robot = Robot.from_board(board)
    engines = set(plan.engines)
    # The device comparison needs the reference at the device's rho on its grid too.
    rhos_by_grid = {g: set(plan.rhos) if "reference" in engines else set() for g in plan.grids}
    if "device" in engines:
        rhos_by_grid.setdefault(board.matrix.cols, set()).update(plan.device_rhos)
    return [Cell(g, rho, robot.radius, robot.sensor0_deg, plan.poses, plan.seed, True,
                 SENSOR_COUNTS if "reference" in engines else (robot.sensor_count,), robot.sensor_count)
            for g, rhos in rhos_by_grid.items() for rho in sorted(rhos)]


def run_study(plan: Plan, sweep: Sweep) -> list[Row]:
    """The plan's reference cells and device poses as one sweep's tasks; the rows in a fixed order."""
    board = load_board(plan.board)
    if "device" in plan.engines and board.matrix.rows != board.matrix.cols:
        raise ValueError("the device engine needs a square floor")
    calls: list[tuple[Callable, tuple]] = [(reference_cell, (cell,)) for cell in _cells(plan, board)]
    device: list[tuple[float, int]] = []  # (rho, poses) in the order their tasks follow the cells
    if "device" in plan.engines:
        heights = {rho: height_for_range(board, rho) for rho in plan.device_rhos}
        (ref,) = sweep.ship([board])
        for rho in plan.device_rhos:
            poses = device_poses(board, rho, plan.device_poses, plan.seed)
            calls += [(device_pose, (ref, heights[rho], pose)) for pose in poses]
            device.append((rho, len(poses)))
    results = sweep.run(calls, label="study")
    cells = len(calls) - sum(n for _, n in device)
    rows = [row for cell_rows in results[:cells] for row in cell_rows]
    at = cells
    for rho, n in device:
        rows += device_rows(board, rho, results[at:at + n])
        at += n
    return sorted(rows, key=lambda r: (r.engine, r.grid, r.rho, r.sensors, r.pipeline, r.quantity))


def write_csv(rows: Iterable[Row], path: Path) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow([f.name for f in fields(Row)])
        for r in rows:
            writer.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in asdict(r).values()])


def read_csv(path: Path) -> list[Row]:
    with path.open() as f:
        reader = csv.DictReader(f)
        return [Row(d["engine"], int(d["grid"]), float(d["rho"]), int(d["sensors"]), d["pipeline"],
                    d["quantity"], float(d["value"]), int(d["n"]), float(d["ci_low"]), float(d["ci_high"]))
                for d in reader]


def comparisons(rows: Sequence[Row]) -> list[tuple[Row, Row, bool]]:
    """Each device figure with the reference's at the same grid, rho, LDRs, pipeline and quantity, and
    whether the reference value lies in the device's 95 % interval."""
    ref = {(r.grid, r.rho, r.sensors, r.pipeline, r.quantity): r for r in rows if r.engine == "reference"}
    out = []
    for d in rows:
        if d.engine != "device":
            continue
        r = ref.get((d.grid, d.rho, d.sensors, d.pipeline, d.quantity))
        if r is not None:
            out.append((d, r, d.ci_low <= r.value <= d.ci_high))
    return out


def summary(rows: Sequence[Row], sensors: int) -> str:
    """A table of the board's sensor count's figures per engine, grid and rho, and the device's
    agreement with the reference."""
    lines = [f"{'engine':<10} {'grid':>5} {'rho':>5}  {'full det.':>9}  {'LEDs/LDR':>8}  "
             f"{'err literal':>11}  {'err paper':>9}  {'err better':>10}   ({sensors} LDRs, errors in pitch)"]
    table: dict[tuple, dict[tuple, float]] = {}
    for r in rows:
        if r.sensors == sensors:
            table.setdefault((r.engine, r.grid, r.rho), {})[(r.quantity, r.pipeline)] = r.value
    for (engine, grid, rho), v in sorted(table.items()):
        cells = [v.get((FULL, ""), math.nan), v.get((NEIGHBOURS, ""), math.nan),
                 *(v.get((ERROR, p), math.nan) for p in PIPELINES)]
        lines.append(f"{engine:<10} {grid:>5} {rho:>5.2f}  {cells[0]:>9.3f}  {cells[1]:>8.2f}  "
                     f"{cells[2]:>11.3f}  {cells[3]:>9.3f}  {cells[4]:>10.3f}")
    pairs = comparisons(rows)
    if pairs:
        agree = sum(ok for _, _, ok in pairs)
        lines.append(f"\ndevice vs reference: {agree} of {len(pairs)} reference values inside the device's "
                     "95 % interval")
        for d, r, ok in pairs:
            if not ok:
                lines.append(f"  outside: rho {d.rho:g} {d.quantity} {d.pipeline}: device {d.value:.3f} "
                             f"[{d.ci_low:.3f}, {d.ci_high:.3f}], reference {r.value:.3f}")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------ plots


def plot(rows: Sequence[Row], out: Path, board_sensors: int) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    ref = [r for r in rows if r.engine == "reference"]
    grids = sorted({r.grid for r in ref})
    if ref:
        fig, axes = plt.subplots(1, len(grids), figsize=(4.5 * len(grids), 4), squeeze=False)
        for ax, g in zip(axes[0], grids, strict=True):
            for rho in sorted({r.rho for r in ref if r.grid == g}):
                pts = sorted((r.sensors, r.value) for r in ref
                             if r.grid == g and r.rho == rho and r.quantity == FULL)
                if len(pts) > 1:
                    ax.plot(*zip(*pts, strict=True), marker="o", markersize=3, label=f"rho {rho:g}")
            ax.set_title(f"{g}x{g}")
            ax.set_xlabel("LDRs on the robot")
            ax.set_ylabel("poses with every LDR detecting")
            ax.set_ylim(-0.02, 1.02)
            ax.legend(fontsize=7)
        written.append(_save(fig, out / "fig19_full_detection.png"))

        fig, ax = plt.subplots(figsize=(6, 4))
        for g in grids:
            pts = sorted((r.rho, r.value) for r in ref
                         if r.grid == g and r.sensors == board_sensors and r.quantity == NEIGHBOURS)
            ax.plot(*zip(*pts, strict=True), marker="o", label=f"{g}x{g}")
        ax.set_xlabel("sensing range rho (pitch)")
        ax.set_ylabel("mean LEDs detected per LDR")
        ax.legend()
        written.append(_save(fig, out / "fig21_neighbours.png"))

        fig, ax = plt.subplots(figsize=(6, 4))
        for g in grids:
            for pipeline, style in (("paper-literal", ":"), ("paper", "--"), ("better", "-")):
                pts = sorted((r.rho, r.value) for r in ref
                             if r.grid == g and r.pipeline == pipeline and r.quantity == ERROR)
                ax.plot(*zip(*pts, strict=True), style, marker="o", label=f"{g}x{g} {pipeline}")
        ax.set_xlabel("sensing range rho (pitch)")
        ax.set_ylabel("mean position error (pitch)")
        ax.legend(fontsize=7, ncol=2)
        written.append(_save(fig, out / "fig22_error.png"))

    pairs = comparisons(rows)
    if pairs:
        quantities = sorted({(d.quantity, d.pipeline) for d, _, _ in pairs})
        fig, axes = plt.subplots(1, len(quantities), figsize=(4 * len(quantities), 3.6), squeeze=False)
        for ax, (quantity, pipeline) in zip(axes[0], quantities, strict=True):
            sel = sorted((p for p in pairs if (p[0].quantity, p[0].pipeline) == (quantity, pipeline)),
                         key=lambda p: p[0].rho)
            rho = [d.rho for d, _, _ in sel]
            ax.errorbar(rho, [d.value for d, _, _ in sel],
                        yerr=[[max(0.0, d.value - d.ci_low) for d, _, _ in sel],
                              [max(0.0, d.ci_high - d.value) for d, _, _ in sel]],
                        fmt="o", capsize=3, label="device (95 % CI)")
            ax.plot(rho, [r.value for _, r, _ in sel], "s--", label="reference")
            ax.set_title(f"{quantity} {pipeline}".strip(), fontsize=9)
            ax.set_xlabel("rho (pitch)")
            ax.legend(fontsize=7)
        written.append(_save(fig, out / "device_vs_reference.png"))
    return written


def _save(fig, path: Path) -> Path:  # noqa: ANN001
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
