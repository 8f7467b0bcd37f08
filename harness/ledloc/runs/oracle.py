"""The oracles of a device fix: one traced ``LOC`` (ledloc.host.locate) against the reference geometry,
optics, strategies and estimators of ``ledloc.reference``, written independently of the firmware.
The property suite (tests/localize), the localization benchmark and ``ledloc localize`` use them.

Each check raises :class:`Disagreement` (never a bare ``assert``: the checks hold under ``python -O``
too) naming the frame, sensor or quantity that disagrees; a caller reads agreement from it alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ledloc.board.description import Board
from ledloc.host.locate import DEFAULT_STRATEGY, Fix
from ledloc.reference import estimators as ref_est
from ledloc.reference.geometry import Grid, Pose, Robot, heading_error_deg
from ledloc.reference.optics import Model
from ledloc.reference.strategies import GraySearch, Split, gray_report, make_strategy, report_of_set
from ledloc.runs.environment import Environment

# The device prints coordinates with three decimals and headings with two, computes in IEEE float:
POSITION_TOLERANCE = 2e-3  # pitches
HEADING_TOLERANCE_DEG = 0.02
# Per frame, show_and_sample first fills the back buffer (display_show_held: under one refresh period)
# and then display_sync waits for the swap at the next refresh's start: at most one refresh period and
# the fill. Measured on rev-a: ~2 refreshes a frame when the frames' ends lock to the refresh (a frame
# the robot decides ends a whole number of refresh periods after its request, robot/decide.h, so the
# next fill ends just after a refresh began); one more as margin for the stopwatch reads and the ISR.
REFRESH_ALLOWANCE = 3
BOUND_SEARCH_PITCHES = 8.0  # the reach of one LED is looked for within this lateral offset
BISECTIONS = 60


class Disagreement(Exception):
    """A device fix disagrees with the reference; the message says where."""


def require(condition: object, message: object = "") -> None:
    """Raise Disagreement(message) unless condition holds (an ``assert`` that -O cannot remove)."""
    if not condition:
        raise Disagreement(str(message))


@dataclass(frozen=True)
class Reference:
    """The reference for a board: ``model`` the physics the bench runs (the board's, or an
    environment's), ``design`` the board file's model the firmware was built from (its frame hold)."""

    board: Board
    model: Model
    design: Model
    grid: Grid
    robot: Robot

    @classmethod
    def of(cls, board: Board, environment: Environment | None = None) -> Reference:
        design = Model.from_board(board)
        model = design if environment is None else \
            design.with_environment(ambient_lux=environment.ambient_lux, height_mm=environment.height_mm)
        return cls(board, model, design, Grid.from_board(board), Robot.from_board(board))


def check_frame_decisions(ref: Reference, pose: Pose, fix: Fix) -> None:
    """Every LDR's bit in every frame agrees with the optics wherever its light is outside the
    decision band (the frame hold is derived so that it must)."""
    require(fix.frames, "a traced fix has FRM lines")
    for frame in fix.frames:
        lit = np.zeros(ref.grid.size, dtype=bool)
        lit[list(frame.leds)] = True
        want = ref.model.decisions(pose.x, pose.y, pose.heading_deg, lit)
        for k, w in enumerate(want):
            if w >= 0:
                require(frame.lit(k) == bool(w), (
                    f"frame {frame.number} ({len(frame.leds)} LEDs): LDR {k} reported "
                    f"{'lit' if frame.lit(k) else 'dark'}, the optics say {'lit' if w else 'dark'}"))


def reference_strategy(ref: Reference, name: str):  # noqa: ANN201 - a reference Strategy
    options = {"split": Split.UPPER_LARGER} if name == "paper" else {}  # search.h's split rule
    return make_strategy(name, ref.grid, ref.robot.sensor_count, **options)


def check_frame_sequence(ref: Reference, fix: Fix) -> list:
    """The reference strategy, fed the device's own bits, shows the same frames in the same order and
    stops at the same point; returns its per-sensor reports (search.h's semantics)."""
    strategy = reference_strategy(ref, fix.strategy)
    n = ref.robot.sensor_count
    for i, frame in enumerate(fix.frames):
        pattern = strategy.next_frame()
        require(pattern is not None, f"the device showed frame {i} after the reference search had ended")
        require(pattern.leds(ref.grid) == frame.leds, f"frame {i}: the device lit another pattern")
        strategy.feed([frame.lit(k) for k in range(n)])
    require(strategy.next_frame() is None, (
        f"the device stopped after {len(fix.frames)} frames; the reference goes on"))
    require(fix.frame_count == len(fix.frames) or fix.frame_count is None,
            f"the device counts {fix.frame_count} frames, traced {len(fix.frames)}")
    if isinstance(strategy, GraySearch):
        return [gray_report(cols, rows, ref.grid) for cols, rows in strategy.readings]
    return [report_of_set(leds, ref.grid) for leds in strategy.outcome.per_sensor]


def check_sensor_reports(ref: Reference, fix: Fix, expected: list) -> None:
    """The device's SNS lines are the reference decode of the same readings."""
    require(len(fix.sensors) == ref.robot.sensor_count,
            f"{len(fix.sensors)} SNS lines for {ref.robot.sensor_count} LDRs")
    for sensor, want in zip(fix.sensors, expected, strict=True):
        k = sensor.index
        require(sensor.status == want.status, f"LDR {k}: {sensor.status}, reference {want.status}")
        if want.led is None:
            continue
        require(sensor.led == ref.grid.row_col(want.led), f"LDR {k}: LED {sensor.led}, reference {want.led}")
        require(sensor.count == want.count, f"LDR {k}: {sensor.count} LEDs, reference {want.count}")
        if fix.point_rule == "centroid":
            require(sensor.point == want.centroid or np.allclose(sensor.point, want.centroid, atol=1e-3),
                    f"LDR {k}: point {sensor.point}, reference centroid {want.centroid}")


def check_detections_vs_visibility(ref: Reference, pose: Pose, fix: Fix) -> None:
    """Per LDR: an LED it sees for sure is never missed, and nothing is reported by an LDR that stays
    dark for sure even with the whole floor lit (many LEDs each too dim alone may add up to light)."""
    sure, maybe = ref.model.visibility(pose.x, pose.y, pose.heading_deg)
    whole_floor = ref.model.decisions(pose.x, pose.y, pose.heading_deg, np.ones(ref.grid.size, dtype=bool))
    for sensor in fix.sensors:
        k = sensor.index
        sure_k, maybe_k = set(np.flatnonzero(sure[k])), set(np.flatnonzero(maybe[k]))
        if sure_k:
            require(sensor.status != "none", f"LDR {k} sees LEDs {sorted(sure_k)} for sure, reported none")
        if whole_floor[k] == 0:
            require(sensor.status == "none",
                    f"LDR {k} can see nothing, reported {sensor.status} {sensor.led}")
        if sensor.detected and fix.strategy != "gray":  # paper/raster attribute single LEDs
            r, c = sensor.led
            require(ref.grid.index(r, c) in maybe_k, f"LDR {k}: LED {sensor.led} is out of its reach")


def _points(fix: Fix) -> tuple[list[int], np.ndarray]:
    used = [s.index for s in fix.sensors if fix.used >> s.index & 1]
    points = np.array([fix.sensors[k].point for k in used], dtype=float).reshape(-1, 2)
    return used, points


def check_estimate(ref: Reference, pose: Pose, fix: Fix) -> ref_est.Fix:
    """The device's estimate is the reference estimator's on the points the device used, and the
    points used are every detected LDR's (rigid fit) or a subset of them (circle3, two points)."""
    detected = {s.index for s in fix.sensors if s.detected}
    used, points = _points(fix)
    require(set(used) <= detected, f"used LDRs {used} not all detected ({sorted(detected)})")
    if fix.estimator == "rigid-fit":
        require(set(used) == detected, f"the rigid fit used LDRs {used}, detected {sorted(detected)}")
        want = ref_est.rigid_fit(used, points, ref.robot)
    elif fix.estimator == "circle3":
        require(len(used) == 3, f"circle3 used {len(used)} LDRs ({used})")
        want = ref_est.circle3(points)
        given = _given_points(fix)
        _, largest = ref_est.largest_triangle(given)
        area = float(ref_est.largest_triangle(points)[1])
        require(area >= largest * (1 - AREA_TIE_REL), (
            f"circle3 used LDRs {used} (twice the area {area:.4f}); the largest triangle of the "
            f"{len(given)} points it had spans {largest:.4f}"))
    else:
        require(len(used) == 2, f"two points used {len(used)} LDRs ({used})")
        want = ref_est.two_points_radius(points[0], used[0], points[1], used[1], ref.robot)
    require(want.ok, (
        f"the reference estimator fails ({want.status}: {want.detail}) where the device gave a fix"))
    require(math.hypot(fix.x - want.position[0], fix.y - want.position[1]) <= POSITION_TOLERANCE, (
        f"device ({fix.x}, {fix.y}), reference {want.position}"))
    if want.heading_deg is not None:
        require(fix.heading_deg is not None, "the device gave no heading; the reference has one")
        require(heading_error_deg(fix.heading_deg, want.heading_deg) <= HEADING_TOLERANCE_DEG,
                f"device heading {fix.heading_deg}, reference {want.heading_deg:.3f}")
    residual = _reference_residual(fix, want)
    require(fix.residual is not None and abs(fix.residual - residual) <= POSITION_TOLERANCE,
            f"device residual {fix.residual}, reference {residual:.4f} (estimate.h's definition)")
    return want


AREA_TIE_REL = 1e-6  # circle3: triangles this close in area are a tie (either is the largest)


def _given_points(fix: Fix) -> np.ndarray:
    """Every point the estimator was given (an SNS line with x, y: estimate.h's valid inputs)."""
    return np.array([s.point for s in fix.sensors if s.point is not None], dtype=float).reshape(-1, 2)


def _reference_residual(fix: Fix, want: ref_est.Fix) -> float:
    """estimate.h's residual: rigid fit, the RMS distance of each fitted LDR from its point; circle3,
    the RMS of |p - centre| - r over every given point; two points, the chosen candidate's miss."""
    if fix.estimator == "rigid-fit":
        return float(want.residual_rms)
    if fix.estimator == "circle3":
        given = _given_points(fix)
        gaps = np.hypot(given[:, 0] - want.position[0], given[:, 1] - want.position[1]) - want.radius
        return math.sqrt(float(np.mean(gaps**2)))
    return float(want.mismatch)


# Twice the largest triangle's area over its longest side squared: the device (estimate.h) and the
# reference put the collinear line at different tolerances; inside this band either answer is right.
NEAR_COLLINEAR_BAND = (1e-4, 1e-2)
# Two points: candidates whose misses differ by less than this x R may be taken for a tie (estimate.h
# EST_TIE_REL is 1e-4) or not.
NEAR_TIE_REL = 1e-3


@dataclass(frozen=True)
class Outcome:
    """What the reference pipeline makes of the device's own readings: the statuses the device may
    give (``{"ok"}``, or the NOFIX reason, two where the case lies in a tolerance band), and the
    LDRs and points the estimator is given (LED positions or centroids: firmware/scanner/locate.h)."""

    reasons: frozenset[str]
    sensors: tuple[int, ...]
    points: np.ndarray
    rule: str


def point_rule(strategy: str) -> str:
    return "led" if strategy == "paper" else "centroid"  # locate.c: the paper's pipeline uses LEDs


def _inputs(ref: Reference, fix: Fix, expected: list,
            excluded: set[int]) -> tuple[tuple[int, ...], np.ndarray]:
    positions = ref.grid.led_positions()
    sensors, points = [], []
    for k, want in enumerate(expected):
        if want.status in ("found", "multiple") and k not in excluded:
            sensors.append(k)
            points.append(positions[want.led] if point_rule(fix.strategy) == "led" else want.centroid)
    return tuple(sensors), np.array(points, dtype=float).reshape(-1, 2)


def _rigid_reasons(ref: Reference, sensors: tuple[int, ...], points: np.ndarray) -> set[str]:
    want = ref_est.rigid_fit(sensors, points, ref.robot)
    if want.status == ref_est.DEGENERATE and len(points) and np.ptp(points, axis=0).max() <= ref_est.CLOSE:
        return {"coincident"}  # estimate.h: every point at one place
    return {want.status}


def _circle3_reasons(points: np.ndarray) -> set[str]:
    if len(points) < 3:
        return {"too-few-sensors"}
    (i, j, k), doubled = ref_est.largest_triangle(points)
    tri = points[[i, j, k]]
    longest2 = max(float(np.sum((tri[a] - tri[b]) ** 2)) for a, b in ((0, 1), (1, 2), (0, 2)))
    ratio = doubled / longest2 if longest2 > 0 else 0.0
    status = ref_est.circle3(points).status
    lo, hi = NEAR_COLLINEAR_BAND
    return {ref_est.OK, ref_est.COLLINEAR} if lo < ratio < hi else {status}


def _two_points_reasons(ref: Reference, sensors: tuple[int, ...], points: np.ndarray) -> set[str]:
    """estimate.h: pairs by separation nearest count / 4, then lowest indices; the first pair with a
    centre wins (OK before AMBIGUOUS), else the most preferred pair's failure."""
    if len(points) < 2:
        return {"too-few-sensors"}
    n = ref.robot.sensor_count

    def rank(ab: tuple[int, int]) -> tuple[int, int, int]:
        d = (sensors[ab[1]] - sensors[ab[0]]) % n
        return abs(4 * min(d, n - d) - n), ab[0], ab[1]

    ambiguous, failures = False, []
    for a, b in sorted(combinations(range(len(sensors)), 2), key=rank):
        want = ref_est.two_points_radius(points[a], sensors[a], points[b], sensors[b], ref.robot)
        if not want.ok:
            failures.append(want.status)
            continue
        if abs(want.mismatch - want.rejected_mismatch) > NEAR_TIE_REL * ref.robot.radius:
            return {ref_est.OK}
        ambiguous = True  # a near tie: the device may take it for a tie (AMBIGUOUS) or not (OK)
    return {ref_est.OK, "ambiguous"} if ambiguous else {failures[0]}


def reference_outcome(ref: Reference, fix: Fix, expected: list) -> Outcome:
    """The reference pipeline on the reference decode of the device's bits, without the LDRs the
    check frames left out (on a sound floor, blind ones; the device leaves a blind LDR out only if the
    first fit used it, so both are tried)."""
    reasons: set[str] = set()
    variants = [{f.index for f in fix.findings}, set()] if fix.findings else [set()]
    for excluded in variants:
        sensors, points = _inputs(ref, fix, expected, excluded)
        if fix.estimator == "rigid-fit":
            reasons |= _rigid_reasons(ref, sensors, points)
        elif fix.estimator == "circle3":
            reasons |= _circle3_reasons(points)
        else:
            reasons |= _two_points_reasons(ref, sensors, points)
    sensors, points = _inputs(ref, fix, expected, variants[0])
    reasons = {"too-few-sensors" if r == ref_est.TOO_FEW_SENSORS else r for r in reasons}
    return Outcome(frozenset(reasons), sensors, points, point_rule(fix.strategy))


def check_outcome(ref: Reference, fix: Fix, expected: list) -> Outcome:
    """Localizable means localized: where the reference pipeline localizes the device's own readings
    the device gives a fix, and a NOFIX reason only where the reference gives the same one; a fix's
    points are the reference's (LED positions or centroids of the reference decode)."""
    want = reference_outcome(ref, fix, expected)
    require(fix.status in want.reasons, (
        f"the device says {fix.terminal!r}; on the same readings the reference pipeline gives "
        f"{' or '.join(sorted(want.reasons))}"))
    if fix.ok:
        require(fix.point_rule == want.rule, f"points by {fix.point_rule}, locate.h says {want.rule}")
        points = dict(zip(want.sensors, want.points, strict=True))
        for k, point in zip(*_points(fix), strict=True):
            require(k in points and np.allclose(point, points[k], atol=POSITION_TOLERANCE),
                    f"LDR {k}: the device used point {tuple(point)}, the reference {points.get(k)}")
    return want


def check_accuracy(ref: Reference, pose: Pose, fix: Fix) -> None:
    """A rigid fit lies within the accuracy bound of the true pose (a circle or two points can be far
    off from near-degenerate points: those are judged against the reference estimator only); a fix
    with the default strategy inside the board's scan budget (the budget is that strategy's)."""
    if fix.strategy == DEFAULT_STRATEGY:
        require(fix.scan_us <= ref.board.timing.scan_budget_ms * 1000,
                f"scan {fix.scan_us} us, over the board's budget of {ref.board.timing.scan_budget_ms} ms")
    if fix.estimator == "rigid-fit":
        error = math.hypot(fix.x - pose.x, fix.y - pose.y)
        bound = accuracy_bound(ref)
        require(error <= bound, f"error {error:.3f} pitch for {pose}, bound {bound:.3f}")


def check_timing(ref: Reference, fix: Fix, sim_elapsed_s: float) -> None:
    """The device-timed scan is the check frames' holds + at most a refresh or two per frame to show
    it + the radio exchanges (the search's frames are decided by the robot inside theirs, by the hold
    at the latest: robot/decide.h), and fits inside the simulated time the command took."""
    hold_us = ref.design.frame_hold_s() * 1e6
    require(fix.hold_us == round(hold_us),
            f"device hold {fix.hold_us} us, the LDR model says {hold_us:.0f} us")
    refresh_us = 1e6 / ref.board.matrix.refresh_hz
    held = len(fix.checks or ())
    frames = fix.frame_count + held
    longest_us = held * hold_us + frames * REFRESH_ALLOWANCE * refresh_us
    require(held * hold_us <= fix.show_us <= longest_us, (
        f"{fix.terminal}: shown {fix.show_us} us, want {held} check frames' holds "
        f"({held * hold_us:.0f} us) + up to {REFRESH_ALLOWANCE} refreshes a frame"))
    overhead_us = fix.scan_us - fix.show_us - fix.radio_us
    # the rest is the search's and the estimate's arithmetic: a few ms per fix, never negative
    require(0 <= overhead_us <= frames * refresh_us + ref.board.timing.host_reply_budget_ms * 1e3,
            fix.terminal)
    require(fix.scan_us <= sim_elapsed_s * 1e6, "the device cannot have scanned longer than the command took")


def check_check_frames(ref: Reference, pose: Pose, fix: Fix) -> None:
    """On a sound floor the check frames (firmware/scanner/check.h) agree with the optics outside the
    decision band — the whole floor lit, then dark — and find nothing wrong but, at most, LDRs blind
    to the lit floor where the optics say they may be (an LDR mounted lower than the board file says
    can be blind over the floor: the check says so, and the fix does not use it)."""
    require(fix.checks is not None, "an OK LOC reports its check frames")
    patterns = (np.ones(ref.grid.size, dtype=bool), np.zeros(ref.grid.size, dtype=bool))
    decided = []
    for name, lit, bits in zip(("floor lit", "floor dark"), patterns, fix.checks, strict=True):
        want = ref.model.decisions(pose.x, pose.y, pose.heading_deg, lit)
        decided.append(want)
        for k, w in enumerate(want):
            if w >= 0:
                require(bool(bits >> k & 1) == bool(w), (
                    f"check frame '{name}': LDR {k} reported {bits >> k & 1}, the optics say {w}"))
    for finding in fix.findings:
        require(finding.kind == "blind" and decided[0][finding.index] != 1, (
            f"a sound floor reported {finding} (LDR {finding.index} sees the lit floor: "
            f"{decided[0][finding.index]})"))
    require(fix.faults == sum(1 << f.index for f in fix.findings),
            f"faults {fix.faults:02x}, findings {fix.findings}")


def check_whole_fix(ref: Reference, pose: Pose, fix: Fix, elapsed_s: float) -> None:
    """Every check of one traced fix: frames, sequence, reports, visibility, the outcome (a fix exactly
    where the reference pipeline localizes on the same readings, else its reason) and, if it localized,
    timing, check frames, the estimate against the reference estimator and the accuracy bound."""
    check_frame_decisions(ref, pose, fix)
    expected = check_frame_sequence(ref, fix)
    check_sensor_reports(ref, fix, expected)
    check_detections_vs_visibility(ref, pose, fix)
    check_outcome(ref, fix, expected)
    if fix.ok:
        check_timing(ref, fix, elapsed_s)
        check_check_frames(ref, pose, fix)
        check_estimate(ref, pose, fix)
        check_accuracy(ref, pose, fix)


def accuracy_bound(ref: Reference) -> float:
    """The furthest (pitches) an LDR's point can be from the LDR: the reach of the decision band, plus
    half a pitch for a Gray box's centroid between LEDs it may not all see. A rigid fit's centre error
    is at most its points' largest error (the fit's translation is the mean of the point residuals
    after the best rotation)."""
    model = ref.model
    lo = model.step_edges()[0]
    near, far = 0.0, BOUND_SEARCH_PITCHES * model.pitch_mm  # the reach: where one LED adds the lower edge
    for _ in range(BISECTIONS):
        mid = (near + far) / 2
        near, far = (mid, far) if float(model.increment(model.optics.lux_at(mid))) > lo else (near, mid)
    return far / model.pitch_mm + 0.5
