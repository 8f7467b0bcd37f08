"""A picture of one fix on the floor (``ledloc localize --png``): every LED, the LEDs each LDR detected
(coloured per LDR), the true LDR positions, the true and the estimated robot outline with heading.

Drawn in the host protocol's frame (LED pitches, LED (row 0, col 0) at the origin, y up).
"""

from __future__ import annotations

import math
from pathlib import Path

from ledloc.commands.localize import Report
from ledloc.host.locate import Sensor
from ledloc.reference.geometry import Robot

ARROW_FRACTION = 0.8  # heading arrow length, in robot radii
TRUE_COLOUR = "#000000"
ESTIMATE_COLOUR = "#ff00ff"  # apart from the per-LDR colours (matplotlib's tab10)


def detected_leds(sensor: Sensor) -> list[tuple[int, int]]:
    """The LEDs an SNS line stands for: a Gray box is its lowest LED to the LED mirrored through the
    centroid; otherwise (one LED, or a set that is not that box) the LED it names."""
    r, c = sensor.led
    if sensor.count > 1 and sensor.point is not None:
        r2, c2 = round(2 * sensor.point[1] - r), round(2 * sensor.point[0] - c)
        if r2 >= r and c2 >= c and (r2 - r + 1) * (c2 - c + 1) == sensor.count:
            return [(i, j) for i in range(r, r2 + 1) for j in range(c, c2 + 1)]
    return [(r, c)]


def draw(report: Report, path: Path) -> None:
    """Write the picture of report to path (PNG)."""
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt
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
            ax.annotate(str(s.index), s.point, textcoords="offset points", xytext=(5, 5), fontsize=8,
                        color=colours(s.index % 10))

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
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
