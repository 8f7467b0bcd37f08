"""A picture of one fix on the floor (``ledloc localize --png``): every LED, the LEDs each LDR detected
(coloured per LDR), the true LDR positions, the true and the estimated robot outline with heading,
and the error vector from the true centre to the estimate (in an inset zoom when it is shorter than
a pitch). A legend names every kind of mark.

Drawn in the host protocol's frame (LED pitches, LED (row 0, col 0) at the origin, y up), with a mm
scale on the top and right axes.
"""

from __future__ import annotations

import math
from pathlib import Path

from ledloc.commands.localize import Report, detected_leds
from ledloc.reference.geometry import Robot

ARROW_FRACTION = 0.8  # heading arrow length, in robot radii
TRUE_COLOUR = "#000000"
ESTIMATE_COLOUR = "#ff00ff"  # apart from the per-LDR colours (matplotlib's tab10)
ERROR_COLOUR = "#d62728"
ZOOM_PITCHES = 1.0  # an error shorter than this gets an inset zoom
LABEL_SIZE = 11


def draw(report: Report, path: Path) -> list[str]:
    """Write the picture of report to path (PNG); returns the legend's entries."""
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    board, fix = report.board, report.fix
    rows, cols, pitch = board.matrix.rows, board.matrix.cols, board.matrix.pitch_mm
    body_r = board.robot.diameter_mm / 2 / pitch
    ring = Robot.from_board(board)
    colours = plt.get_cmap("tab10")

    fig, ax = plt.subplots(figsize=(8, 8))
    ax.scatter([c for _ in range(rows) for c in range(cols)],
               [r for r in range(rows) for _ in range(cols)],
               s=18, c="#d0d0d0", edgecolors="#a0a0a0", linewidths=0.5, zorder=1, label="LED")
    for s in fix.sensors:
        if s.led is None or not s.detected:
            continue
        leds = detected_leds(s)
        ax.scatter([c for _, c in leds], [r for r, _ in leds], s=90, facecolors="none",
                   edgecolors=[colours(s.index % 10)], linewidths=2, zorder=3)
        if s.point is not None:
            ax.plot(*s.point, marker="x", color=colours(s.index % 10), zorder=4)
            ax.annotate(str(s.index), s.point, textcoords="offset points", xytext=(6, 6), fontsize=LABEL_SIZE,
                        fontweight="bold", color=colours(s.index % 10), zorder=6,
                        bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none",
                              "alpha": 0.8})

    def outline(x: float, y: float, heading: float | None, style: str, colour: str, label: str) -> None:
        ax.add_patch(Circle((x, y), body_r, fill=False, linestyle=style, edgecolor=colour, linewidth=1.5,
                            label=label, zorder=2))
        if heading is not None:
            dx, dy = math.cos(math.radians(heading)), math.sin(math.radians(heading))
            ax.annotate("", (x + ARROW_FRACTION * body_r * dx, y + ARROW_FRACTION * body_r * dy), (x, y),
                        arrowprops={"arrowstyle": "->", "color": colour, "linestyle": style}, zorder=5)

    true = report.true
    if true is not None:
        outline(true.x, true.y, true.heading_deg, "-", TRUE_COLOUR, "true robot")
        sensors = ring.sensor_positions(true)
        ax.scatter(sensors[:, 0], sensors[:, 1], marker="o", s=25, zorder=4, label="true LDRs",
                   c=[colours(k % 10) for k in range(len(sensors))])
    if fix.ok:
        outline(fix.x, fix.y, fix.heading_deg, "--", ESTIMATE_COLOUR, "estimate")
    error = report.error_pitch
    if error is not None and true is not None:
        vector = {"arrowstyle": "-|>", "color": ERROR_COLOUR, "linewidth": 1.5, "shrinkA": 0, "shrinkB": 0}
        ax.annotate("", (fix.x, fix.y), (true.x, true.y), arrowprops=vector, zorder=7)
        if error < ZOOM_PITCHES:
            half = max(error, 0.02) * 1.5
            inset = ax.inset_axes([0.02, 0.66, 0.3, 0.3])
            inset.annotate("", (fix.x, fix.y), (true.x, true.y), arrowprops=vector)
            inset.plot([true.x], [true.y], "o", color=TRUE_COLOUR, markersize=4)
            inset.plot([fix.x], [fix.y], "o", color=ESTIMATE_COLOUR, markersize=4)
            cx, cy = (true.x + fix.x) / 2, (true.y + fix.y) / 2
            inset.set_xlim(cx - half, cx + half)
            inset.set_ylim(cy - half, cy + half)
            inset.set_aspect("equal")
            inset.tick_params(labelsize=6)
            inset.set_title(f"zoom: error {error * pitch:.2f} mm", fontsize=7)
    title = f"{board.revision}: {fix.strategy} + {fix.estimator}, {fix.status}"
    if error is not None:
        title += f", error {error * pitch:.1f} mm"
    if fix.frame_count:
        title += f", {fix.frame_count} frames"
    ax.set_title(title)
    ax.set_xlim(-1.5, cols + 0.5)
    ax.set_ylim(-1.5, rows + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (LED pitch, columns)")
    ax.set_ylabel("y (LED pitch, rows)")
    to_mm = (lambda v: v * pitch, lambda v: v / pitch)
    ax.secondary_xaxis("top", functions=to_mm).set_xlabel("x (mm)")
    ax.secondary_yaxis("right", functions=to_mm).set_ylabel("y (mm)")
    marks = [Line2D([], [], ls="", marker="o", color="#d0d0d0", markeredgecolor="#a0a0a0", label="LED"),
             Line2D([], [], ls="", marker="o", markersize=10, markerfacecolor="none", markeredgewidth=2,
                    color=colours(0), label="LEDs an LDR saw (ring in its colour)"),
             Line2D([], [], ls="", marker="x", color=colours(0),
                    label="LDR as the estimate placed it (number)")]
    if true is not None:
        marks += [Line2D([], [], ls="", marker="o", markersize=5, color=colours(0),
                         label="LDR's true position"),
                  Line2D([], [], color=TRUE_COLOUR, label="true robot, heading arrow")]
    if fix.ok:
        marks.append(Line2D([], [], color=ESTIMATE_COLOUR, ls="--", label="estimated robot, heading arrow"))
    if error is not None and true is not None:
        marks.append(Line2D([], [], color=ERROR_COLOUR, marker=">", label="error: true centre to estimate"))
    ax.legend(handles=marks, loc="upper right", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return [m.get_label() for m in marks]
