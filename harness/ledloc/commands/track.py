"""``ledloc track``: a route driven and tracked (ledloc.runs.tracking), reported as a table of the TRK
lines beside the true pose at each line's instant, one JSON object, or a picture of the true and the
estimated paths with the error over time.

Units as ``ledloc localize``'s: LED pitches (x along the columns from LED (0, 0), y along the rows),
headings in degrees counter-clockwise from +x, times in seconds from the run's start (the port's clock:
simulated on the emulated bench).
"""

from __future__ import annotations

from pathlib import Path

from ledloc.board.description import Board
from ledloc.reference.geometry import Pose
from ledloc.runs.tracking import Tracked, TrackRun

STATUS_COLOURS = {"fix": "#1f77b4", "check": "#2ca02c", "warm": "#ff7f0e", "lost": "#d62728"}
TRUE_COLOUR = "#000000"


def _pose(pose: Pose | None) -> dict[str, float] | None:
    return None if pose is None else {"x": pose.x, "y": pose.y, "heading": pose.heading_deg}


def fix_dict(t: Tracked) -> dict:
    return {"t_s": t.t_s, "true": _pose(t.true), "estimate": _pose(t.estimate), "error_pitch": t.error_pitch,
            "heading_error_deg": t.heading_error_deg, "status": t.line.status, "used": t.line.used,
            "lit": t.line.lit, "plane": t.line.plane, "age_us": t.line.age_us}


def as_dict(run: TrackRun) -> dict:
    """``fixes`` (one per TRK line) and ``summary`` (ledloc.runs.tracking.TrackRun.summary)."""
    return {"path": run.route.name, "speed": run.route.speed, "status": run.status,
            "fixes": [fix_dict(t) for t in run.tracked], "summary": run.summary()}


def _number(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def table(run: TrackRun) -> str:
    """One row per TRK line, then the summary."""
    head = (f"{'t_s':>8}  {'status':<6}  {'true x':>7} {'y':>7} {'heading':>8}  {'est. x':>7} {'y':>7} "
            f"{'heading':>8}  {'error':>6}  {'heading_err':>11}")
    rows = [head]
    for t in run.tracked:
        true = t.true
        rows.append(
            f"{t.t_s:8.3f}  {t.line.status:<6}  {_number(true and true.x, '7.3f'):>7} "
            f"{_number(true and true.y, '7.3f'):>7} {_number(true and true.heading_deg, '8.2f'):>8}  "
            f"{t.line.x:7.3f} {t.line.y:7.3f} {t.line.heading_deg:8.2f}  "
            f"{_number(t.error_pitch, '6.3f'):>6}  "
            f"{_number(t.heading_error_deg, '11.2f'):>11}")
    rows.append("")
    for key, value in run.summary().items():
        rows.append(f"{key:<16} {_number(value, '.4g') if not isinstance(value, int) else value}")
    rows.append(f"{'status':<16} {run.status}" + (f" ({run.terminal})" if run.terminal else ""))
    return "\n".join(rows)


LEGEND = ("x, y: LED pitches; heading, heading_err: degrees; error: pitches, estimate to true; t_s: the "
          "instant the line's LDRs were sampled, from the run's start. status: fix (a new estimate), check "
          "(the prediction confirmed by a check frame), warm (the odometry's prediction only), lost "
          "(the last prediction; a cold fix followed). The p95 errors are over fix and check lines.")


def draw(run: TrackRun, board: Board, path: Path) -> None:
    """The floor with the true path and the TRK lines' estimates (coloured by status), and each line's
    position error over time."""
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt

    rows, cols = board.matrix.rows, board.matrix.cols
    fig, (floor, errors) = plt.subplots(1, 2, figsize=(14, 7), gridspec_kw={"width_ratios": [1, 1.2]})
    floor.scatter([c for _ in range(rows) for c in range(cols)],
                  [r for r in range(rows) for _ in range(cols)], s=10, c="#d0d0d0", zorder=1, label="LED")
    known = [t for t in run.tracked if t.true is not None]
    if known:
        floor.plot([t.true.x for t in known], [t.true.y for t in known], "-", color=TRUE_COLOUR,  # type: ignore[union-attr]
                   linewidth=1.5, zorder=2, label="true path (at each line's instant)")
    for status, colour in STATUS_COLOURS.items():
        mine = [t for t in run.tracked if t.line.status == status]
        if mine:
            floor.scatter([t.line.x for t in mine], [t.line.y for t in mine], s=14, color=colour, zorder=3,
                          label=f"estimate: {status}")
            timed = [t for t in mine if t.error_pitch is not None]
            if timed:
                errors.plot([t.t_s for t in timed], [t.error_pitch for t in timed], "o", markersize=3,
                            color=colour, label=status)
    floor.set_xlim(-1, cols)
    floor.set_ylim(-1, rows)
    floor.set_aspect("equal")
    floor.set_xlabel("x (LED pitch, columns)")
    floor.set_ylabel("y (LED pitch, rows)")
    floor.legend(loc="upper right", fontsize=8, framealpha=0.9)
    floor.set_title(f"{board.revision}: {run.route.name} at {run.route.speed:g} pitch/s")
    errors.set_ylim(bottom=0)
    errors.set_xlabel("t (s, the line's instant)")
    errors.set_ylabel("position error (pitch)")
    if known:
        errors.legend(fontsize=8)
    else:
        errors.text(0.5, 0.5, "no true pose (a real rig)", ha="center", transform=errors.transAxes)
    summary = run.summary()
    errors.set_title(f"p95 {_number(summary['error_p95_pitch'], '.3f')} pitch, "
                     f"{_number(summary['fixes_per_s'], '.2f')} fixes/s, lost {summary['lost']}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
