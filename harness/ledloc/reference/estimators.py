"""Reference estimators: the robot's position (and heading) from the LEDs its sensors saw.

Pure functions of points in LED pitches (see :mod:`ledloc.reference.geometry` for the frame). Each
returns a :class:`Fix` whose ``status`` is ``"ok"`` or the reason there is no fix (``STATUSES``); a
failed fix carries no position, never a made-up one. :meth:`Fix.require` turns a failure into an
:class:`EstimateError` for callers that prefer exceptions.

- :func:`circle3` — the paper's circle through three detected points (section 2.4, eqs. 2-4, with
  eq. 1 read as the circle A(x^2 + y^2) + Bx + Cy + D = 0);
- :func:`two_points_radius` — two sensors and the known ring radius (section 2.5, eqs. 5-13), with
  the correct centres and the disambiguation of steps 4-5;
- :func:`paper_printed_two_points` — eqs. 14-15 exactly as printed, which are wrong unless the chord is
  axis-aligned (kept so a test can show it);
- :func:`rigid_fit` — least-squares rigid fit of the whole sensor ring (position and heading);
- :func:`paper_fix` — the paper's method end to end: three points if there are, else two.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from .geometry import Grid, Pose, Robot, heading_error_deg, rotation

__all__ = [
    "CENTROID",
    "CLOSE",
    "FIRST",
    "FIRST_FOUND",
    "LOWEST_INDEX",
    "LARGEST_AREA",
    "COINCIDENT",
    "COLLINEAR",
    "DEGENERATE",
    "OK",
    "SAME_SENSOR",
    "STATUSES",
    "TOO_FAR_APART",
    "TOO_FEW_POINTS",
    "TOO_FEW_SENSORS",
    "VERTICAL_CHORD",
    "EstimateError",
    "Fix",
    "circle3",
    "largest_triangle",
    "paper_fix",
    "sensor_points",
    "paper_printed_two_points",
    "rigid_fit",
    "two_points_radius",
]

OK = "ok"
TOO_FEW_POINTS = "too-few-points"  # circle3: fewer than three points
COLLINEAR = "collinear"  # circle3: every triple is collinear (eq. 2-3 denominator 0)
COINCIDENT = "coincident"  # two points: both at the same place, the chord has no direction
TOO_FAR_APART = "too-far-apart"  # two points further apart than 2R (eq. 9: square root of a negative)
VERTICAL_CHORD = "vertical-chord"  # printed eq. 13: y1 = y2 divides by zero (line d is vertical)
SAME_SENSOR = "same-sensor"  # two points: both from the same sensor index (mod N), no angular separation
TOO_FEW_SENSORS = "too-few-sensors"  # rigid fit: fewer than two detected sensors
DEGENERATE = "degenerate"  # rigid fit: every detected sensor at one point, the heading is undefined
STATUSES = (
    OK,
    TOO_FEW_POINTS,
    COLLINEAR,
    COINCIDENT,
    TOO_FAR_APART,
    VERTICAL_CHORD,
    SAME_SENSOR,
    TOO_FEW_SENSORS,
    DEGENERATE,
)

CENTROID = "centroid"  # sensor_points: the mean position of the LEDs a sensor saw
FIRST_FOUND = "first-found"  # sensor_points: the first LED the paper's search finds (lowest column, row)
LOWEST_INDEX = "lowest-index"  # sensor_points: the LED of lowest index (row, column), as LOC reports it
FIRST = "first"  # circle3: the first three points, as the paper does
LARGEST_AREA = "largest-area"  # circle3: the triple spanning the largest triangle

# Relative size below which an area or a spread counts as zero (the inputs are LED positions, small
# integers, so exact degeneracies are exact zeros; this only absorbs rounding).
CLOSE = 1e-9

Point = tuple[float, float]


class EstimateError(ValueError):
    """No fix: ``status`` says why."""

    def __init__(self, status: str, detail: str = "") -> None:
        super().__init__(f"{status}: {detail}" if detail else status)
        self.status = status


@dataclass(frozen=True)
class Fix:
    """An estimate, or the reason there is none (``status`` != "ok": every other field is empty).

    ``position`` is the robot centre, ``heading_deg`` its heading where the method gives one. Extras:
    ``radius`` (circle3: the fitted circle's radius), ``candidates`` (two-point methods: both centres),
    ``mismatch`` / ``rejected_mismatch`` (two points: how far the rotated sensor lands from the other
    sensor's LED for the chosen / the other candidate), ``residual_rms`` (rigid fit), ``used`` (which
    input points the estimate used, by position in the input).
    """

    status: str
    position: Point | None = None
    heading_deg: float | None = None
    radius: float | None = None
    candidates: tuple[Point, ...] = ()
    mismatch: float | None = None
    rejected_mismatch: float | None = None
    residual_rms: float | None = None
    used: tuple[int, ...] = ()
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.status == OK

    def require(self) -> Fix:
        if not self.ok:
            raise EstimateError(self.status, self.detail)
        return self

    def error(self, pose: Pose) -> float:
        """Distance from the true centre, in pitches."""
        if self.require().position is None:
            raise EstimateError(self.status, "this result has candidates, no position")
        x, y = self.position
        return math.hypot(x - pose.x, y - pose.y)

    def heading_error_deg(self, pose: Pose) -> float:
        """Absolute heading error, wrapped to [0, 180]."""
        heading = self.require().heading_deg
        if heading is None:
            raise EstimateError(self.status, "this estimate has no heading")
        return heading_error_deg(heading, pose.heading_deg)


def _failed(status: str, detail: str) -> Fix:
    return Fix(status, detail=detail)


def _points(points: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    array = np.asarray(points, dtype=float)
    if array.size == 0:
        return array.reshape(0, 2)
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"expected (x, y) points, got an array of shape {array.shape}")
    return array


def _as_point(xy: np.ndarray) -> Point:
    return float(xy[0]), float(xy[1])


# ------------------------------------------------------------------------------------ three points


def _doubled_area(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Twice the area of the triangle(s) (a, b, c): points, or arrays of points."""
    u, v = b - a, c - a
    return np.abs(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])


def largest_triangle(points: np.ndarray) -> tuple[tuple[int, int, int], float]:
    """The triple of points spanning the largest triangle, and twice its area."""
    triples = np.array(list(combinations(range(len(points)), 3)))
    doubled = _doubled_area(*(points[triples[:, i]] for i in range(3)))
    best = int(np.argmax(doubled))
    i, j, k = (int(v) for v in triples[best])
    return (i, j, k), float(doubled[best])


def circle3(points: Sequence[Sequence[float]] | np.ndarray, triple: str = LARGEST_AREA) -> Fix:
    """Section 2.4: the centre of the circle through three points (eqs. 2-3) and its radius (eq. 4).

    Eq. 1 as printed (A x^2 + B y^2 + B x + C y + D = 0) has a typo: the circle is
    A (x^2 + y^2) + B x + C y + D = 0, from which eqs. 2-3 follow (they are right as printed). With more
    than three points it uses, by default, the triple spanning the largest triangle (``LARGEST_AREA``):
    near-collinear triples put the centre far off for a small error in a point and cause most of the
    paper estimator's large errors (docs/geometry.md); ``triple=FIRST`` takes the first three, as the
    paper does. No heading: a circle does not say which sensor is which.
    """
    pts = _points(points)
    if len(pts) < 3:
        return _failed(TOO_FEW_POINTS, f"{len(pts)} point(s); a circle needs three")
    if triple == LARGEST_AREA:
        (i, j, k), doubled_area = largest_triangle(pts)
    elif triple == FIRST:
        (i, j, k), doubled_area = (0, 1, 2), float(_doubled_area(pts[0], pts[1], pts[2]))
    else:
        raise ValueError(f"unknown triple choice {triple!r} (known: {LARGEST_AREA}, {FIRST})")
    extent = float(np.ptp(pts[[i, j, k]], axis=0).max())
    if doubled_area <= CLOSE * max(extent, 1.0) ** 2:
        which = "the three points lie" if triple == FIRST or len(pts) == 3 else f"all {len(pts)} points lie"
        return _failed(COLLINEAR, f"{which} on one line (eqs. 2-3 divide by zero)")
    (x1, y1), (x2, y2), (x3, y3) = pts[i], pts[j], pts[k]
    s1, s2, s3 = x1**2 + y1**2, x2**2 + y2**2, x3**2 + y3**2
    denominator = 2 * (x1 * (y2 - y3) - y1 * (x2 - x3) + x2 * y3 - x3 * y2)
    x = (s1 * (y2 - y3) + s2 * (y3 - y1) + s3 * (y1 - y2)) / denominator  # eq. 2
    y = (s1 * (x3 - x2) + s2 * (x1 - x3) + s3 * (x2 - x1)) / denominator  # eq. 3
    r = math.hypot(x - x1, y - y1)  # eq. 4
    return Fix(OK, position=(float(x), float(y)), radius=float(r), used=(i, j, k))


# ------------------------------------------------------------------------------------ two points


def _chord(p1: np.ndarray, p2: np.ndarray, radius: float) -> tuple[np.ndarray, float, float] | Fix:
    """Eqs. 6-9: the midpoint of the chord, half its length b and the distance d of both centres from
    the midpoint; or the failed fix."""
    midpoint = p1 + (p2 - p1) / 2  # eqs. 6-7
    b = math.hypot(*(midpoint - p1))  # eq. 8
    if b <= CLOSE:
        return _failed(COINCIDENT, "both points are at the same place")
    if b > radius * (1 + CLOSE):
        return _failed(TOO_FAR_APART, f"the points are {2 * b:.3g} apart, more than 2R = {2 * radius:.3g}")
    return midpoint, b, math.sqrt(max(radius**2 - b**2, 0.0))  # eq. 9 (2R apart up to rounding: d = 0)


def two_points_radius(p1: Sequence[float], k1: int, p2: Sequence[float], k2: int, robot: Robot) -> Fix:
    """Section 2.5: the centre from two sensors' points (``p1`` seen by sensor ``k1``, ``p2`` by ``k2``)
    and the ring radius.

    Both circles of radius R through the points have their centres on the perpendicular bisector of
    the chord, at d = sqrt(R^2 - b^2) from its midpoint (eqs. 6-9): midpoint -/+ d * unit normal of the
    chord (eqs. 14-15 as printed are wrong; see :func:`paper_printed_two_points`). Steps 4-5: rotating
    sensor k1 about the true centre by the angular separation of the two sensors, (k2 - k1) * alpha
    counter-clockwise with alpha = 360 / N (eq. 5; the paper's example is the 2 alpha of its figure),
    brings it onto sensor k2. So the candidate for which p1 rotated that way lands nearest p2 is chosen;
    ``mismatch`` is that distance, ``rejected_mismatch`` the other candidate's. The heading is the mean
    of what the two sensors' bearings from the chosen centre say.
    """
    a, b_point = np.asarray(p1, dtype=float), np.asarray(p2, dtype=float)
    n = robot.sensor_count
    if (k1 - k2) % n == 0:
        return _failed(SAME_SENSOR, f"sensors {k1} and {k2} are the same sensor of {n}")
    chord = _chord(a, b_point, robot.radius)
    if isinstance(chord, Fix):
        return chord
    midpoint, b, d = chord
    normal = np.array([-(b_point - a)[1], (b_point - a)[0]]) / (2 * b)
    candidates = (midpoint - d * normal, midpoint + d * normal)
    turn = rotation((k2 - k1) * robot.alpha_deg)
    mismatches = [float(np.linalg.norm(c + turn @ (a - c) - b_point)) for c in candidates]
    chosen = int(np.argmin(mismatches))
    centre = candidates[chosen]
    return Fix(
        OK,
        position=_as_point(centre),
        heading_deg=_mean_heading(robot, centre, np.array([a, b_point]), [k1, k2]),
        candidates=tuple(_as_point(c) for c in candidates),
        mismatch=mismatches[chosen],
        rejected_mismatch=mismatches[1 - chosen],
        used=(0, 1),
    )


def _mean_heading(robot: Robot, centre: np.ndarray, points: np.ndarray, sensors: Sequence[int]) -> float:
    """Circular mean of the headings that each sensor's bearing from ``centre`` implies."""
    offsets = points - centre
    bearings = np.arctan2(offsets[:, 1], offsets[:, 0])
    implied = bearings - np.radians(robot.sensor0_deg + robot.alpha_deg * np.asarray(sensors))
    return math.degrees(math.atan2(np.sin(implied).sum(), np.cos(implied).sum())) % 360.0


def paper_printed_two_points(p1: Sequence[float], p2: Sequence[float], radius: float) -> Fix:
    """Eqs. 6-15 exactly as printed: x = xa -/+ d cos(beta), y = ya +/- d sin(beta), with
    beta = atan((x1 - x2) / (y2 - y1)) (eq. 13).

    Wrong: (cos beta, sin beta) is the chord's normal, but the printed signs give (-cos beta, sin beta),
    its mirror image, which is perpendicular to the chord only when the chord is vertical (beta = 0)
    (or, in the limit, horizontal, where eq. 13 divides by zero). For p1 = (0, 0), p2 = (2, 2), R = 2
    it returns p1 and p2 themselves instead of (2, 0) and (0, 2). ``candidates`` holds (x3, y3) and
    (x4, y4); there is no ``position``: the printed method picks one only in steps 4-5.
    """
    (x1, y1), (x2, y2) = (float(v) for v in p1), (float(v) for v in p2)
    chord = _chord(np.array([x1, y1]), np.array([x2, y2]), radius)
    if isinstance(chord, Fix):
        return chord
    midpoint, _, d = chord
    xa, ya = _as_point(midpoint)
    if y2 == y1:
        return _failed(VERTICAL_CHORD, "y1 = y2: eq. 13 divides by zero")
    beta = math.atan((x1 - x2) / (y2 - y1))  # eq. 13
    c3 = (xa - d * math.cos(beta), ya + d * math.sin(beta))  # eq. 14
    c4 = (xa + d * math.cos(beta), ya - d * math.sin(beta))  # eq. 15
    return Fix(OK, candidates=(c3, c4), used=(0, 1))


# ------------------------------------------------------------------------------------ rigid fit


def rigid_fit(sensors: Sequence[int], points: Sequence[Sequence[float]] | np.ndarray, robot: Robot) -> Fix:
    """Least-squares rigid fit of the sensor ring to the detected points: the pose (centre t, heading
    theta) minimising ``sum_k |rot(theta) q_k + t - p_k|^2``, where q_k is sensor ``sensors[k]`` on the ring
    in the robot's frame and p_k = ``points[k]`` (its LED, or the centroid of the LEDs it saw).

    Kabsch / Umeyama in 2-D with the correspondences known by sensor index (no scale):
    theta = atan2(sum Q x P, sum Q . P) over the centred point sets, t = mean(p) - rot(theta) mean(q).
    ``residual_rms`` is the root mean square distance from each fitted sensor to its point.
    """
    pts = _points(points)
    index = np.asarray(sensors, dtype=int)
    if len(index) != len(pts):
        raise ValueError(f"{len(index)} sensor indices for {len(pts)} points")
    if len(set((index % robot.sensor_count).tolist())) != len(index):
        raise ValueError(f"a sensor is listed twice: {index.tolist()}")
    if len(pts) < 2:
        return _failed(TOO_FEW_SENSORS, f"{len(pts)} detected sensor(s); a rigid fit needs two")
    ring = robot.ring()[index % robot.sensor_count]
    q, p = ring - ring.mean(axis=0), pts - pts.mean(axis=0)
    dot = float(np.sum(q * p))
    cross = float(np.sum(q[:, 0] * p[:, 1] - q[:, 1] * p[:, 0]))
    if math.hypot(dot, cross) <= CLOSE * robot.radius**2:
        return _failed(DEGENERATE, "every detected sensor is at one point: the heading is undefined")
    heading = math.degrees(math.atan2(cross, dot))
    turn = rotation(heading)
    centre = pts.mean(axis=0) - turn @ ring.mean(axis=0)
    fitted = ring @ turn.T + centre
    residual = math.sqrt(float(np.mean(np.sum((fitted - pts) ** 2, axis=1))))
    return Fix(
        OK,
        position=_as_point(centre),
        heading_deg=heading % 360.0,
        residual_rms=residual,
        used=tuple(range(len(pts))),
    )


# ------------------------------------------------------------------------------------ inputs, pipelines


def sensor_points(
    per_sensor: Sequence[Iterable[int]], grid: Grid, pick: str = CENTROID
) -> tuple[list[int], np.ndarray]:
    """The sensors that saw something, in index order, and one point for each: the centroid of the LEDs
    it saw (or decoded), the first of them the paper's search finds (lowest column, then row: the
    column phase runs first, lower subgroups first), or the one of lowest index (what LOC reports)."""
    positions = grid.led_positions()
    sensors = [k for k, leds in enumerate(per_sensor) if leds]
    if pick == CENTROID:
        points = [positions[sorted(per_sensor[k])].mean(axis=0) for k in sensors]
    elif pick == FIRST_FOUND:
        points = [positions[min(per_sensor[k], key=lambda led: grid.row_col(led)[::-1])] for k in sensors]
    elif pick == LOWEST_INDEX:
        points = [positions[min(per_sensor[k])] for k in sensors]
    else:
        raise ValueError(f"unknown pick {pick!r} (known: {CENTROID}, {FIRST_FOUND}, {LOWEST_INDEX})")
    return sensors, np.array(points, dtype=float).reshape(-1, 2)


def paper_fix(
    sensors: Sequence[int], points: Sequence[Sequence[float]] | np.ndarray, robot: Robot, triple: str = FIRST
) -> Fix:
    """The paper's estimator (sections 2.4-2.5): sensor ``sensors[i]`` saw ``points[i]``.

    Three or more: :func:`circle3` on the first three (``triple=FIRST``, as the paper does) or on the
    largest-area triple. Exactly two: :func:`two_points_radius` (the correct centres). Fewer:
    ``too-few-points``.
    """
    pts = _points(points)
    if len(pts) >= 3:
        return circle3(pts, triple)
    if len(pts) == 2:
        return two_points_radius(pts[0], sensors[0], pts[1], sensors[1], robot)
    return _failed(TOO_FEW_POINTS, f"{len(pts)} detected sensor(s); the paper needs two or three")
