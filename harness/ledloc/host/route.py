"""A path for the robot, planned as the host's ``DRIVE`` commands: a square, a circle or a file of
segments, each driven at a speed from the board's ``[robot.drive]`` figures.

The speed rule is the robot's own (firmware/robot/goto.c): a wheel's ground speed is linear in the pulse
offset from neutral beyond the dead band, up to the no-load speed (``no_load_rpm`` x pi x
``wheel_diameter_mm``) at ``full_speed_offset_us``. A DRIVE runs whole servo frames, and the servo holds
its last pulse until ``frame_max_us`` after that pulse began (docs/radio-protocol.md "DRIVE"), so a
wheel turns for (frames - 1) x ``frame_us`` + ``frame_max_us`` - the pulse width. Offsets are whole
microseconds and frames whole: each segment takes the offset near the asked speed (within
:data:`SPEED_SLACK`) whose whole number of frames comes closest to its length or angle. The servo's
first-order lag delays each wheel but keeps its travel (the lag's integral is zero from rest to rest,
and both wheels share it, so a line, a spin or an arc keeps its shape), so a segment driven from rest
to rest ends where the unicycle model (:func:`advance`) puts it.

A path file, one segment a line (``#`` starts a comment)::

    start <x> <y> <heading>     optional, first: the start pose (pitches, pitches, degrees)
    line <pitches>              straight on (negative: backwards)
    arc <radius> <degrees>      along a circle of that radius (pitches), counter-clockwise for
                                positive degrees
    spin <degrees>              turn in place, counter-clockwise for positive degrees
    stop <seconds>              stand still
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ledloc.board.description import Board
from ledloc.board.description import Drive as DriveSpec
from ledloc.reference.geometry import Pose, Scene

US_PER_S = 1e6
MS_PER_S = 1e3
SECONDS_PER_MINUTE = 60.0
FULL_TURN_DEG = 360.0
DRIVE_MS_MAX = 0xFFFF  # DRIVE's ms is a u16 (docs/host-protocol.md)
SPEED_SLACK = 0.1      # a segment's speed may be this fraction off the asked speed, to fit whole frames
SETTLE_TAUS = 5        # the wheels' lag has died away (to e^-5) this many time constants after the drive
SQUARE_SIDE = 6.0      # pitches (issue 15's closed-loop square)
CIRCLE_RADIUS = 4.0    # pitches: on a 16 x 16 floor its ring of LDRs stays a pitch inside the edge
KINDS = ("line", "arc", "spin", "stop")


class RouteError(ValueError):
    """A path that cannot be driven: a malformed file, a speed beyond the servos, a path off the floor."""


@dataclass(frozen=True)
class Step:
    """One segment: a DRIVE (pulse offsets from neutral, forward positive, for whole frames) or a
    stand (``stop``: no DRIVE, `rest_s` seconds)."""

    kind: str
    left_us: int
    right_us: int
    frames: int
    rest_s: float
    text: str  # the segment as written (a file's line, or the built-in path's)

    def command(self, drive: DriveSpec) -> str | None:
        """The host command, None for a stand."""
        if not self.frames:
            return None
        ms = self.frames * drive.frame_us // 1000
        return f"DRIVE {drive.neutral_us + self.left_us} {drive.neutral_us + self.right_us} {ms}"

    def turning_s(self, drive: DriveSpec) -> float:
        """How long the wheels are asked to turn (the servo's held last pulse included)."""
        if not self.frames:
            return 0.0
        return ((self.frames - 1) * drive.frame_us + drive.frame_max_us - drive.neutral_us) / US_PER_S

    def span_s(self, drive: DriveSpec) -> float:
        """How long the segment lasts: the wheels turning and their lag dying away, or the stand."""
        if not self.frames:
            return self.rest_s
        return self.turning_s(drive) + SETTLE_TAUS * drive.tau_ms / MS_PER_S


@dataclass(frozen=True)
class Route:
    name: str
    start: Pose
    steps: tuple[Step, ...]
    speed: float  # pitches per second, as asked


def full_speed_mm_s(drive: DriveSpec) -> float:
    """A wheel's ground speed at full_speed_offset_us (the no-load speed)."""
    return drive.no_load_rpm / SECONDS_PER_MINUTE * math.pi * drive.wheel_diameter_mm


def wheel_mm_s(drive: DriveSpec, offset_us: float) -> float:
    """A wheel's ground speed for a pulse offset (forward positive), by goto.c's linear rule."""
    span = drive.full_speed_offset_us - drive.dead_band_us
    beyond = min(max(abs(offset_us) - drive.dead_band_us, 0.0), span)
    return math.copysign(beyond / span * full_speed_mm_s(drive), offset_us)


def offset_us(drive: DriveSpec, mm_s: float) -> float:
    """The pulse offset for a ground speed (0 for none), the inverse of :func:`wheel_mm_s`."""
    if mm_s == 0:
        return 0.0
    span = drive.full_speed_offset_us - drive.dead_band_us
    return math.copysign(drive.dead_band_us + abs(mm_s) / full_speed_mm_s(drive) * span, mm_s)


def advance(pose: Pose, left_mm_s: float, right_mm_s: float, seconds: float, base_mm: float,
            pitch_mm: float) -> Pose:
    """The unicycle's pose after driving both wheels at constant speeds for `seconds`."""
    th = math.radians(pose.heading_deg)
    v = (left_mm_s + right_mm_s) / 2 / pitch_mm
    omega = (right_mm_s - left_mm_s) / base_mm
    if omega == 0:
        x, y = pose.x + v * seconds * math.cos(th), pose.y + v * seconds * math.sin(th)
    else:
        r = v / omega
        x = pose.x + r * (math.sin(th + omega * seconds) - math.sin(th))
        y = pose.y - r * (math.cos(th + omega * seconds) - math.cos(th))
    return Pose(x, y, math.degrees(th + omega * seconds) % FULL_TURN_DEG)


def step_end(board: Board, pose: Pose, step: Step, seconds: float | None = None) -> Pose:
    """Where `step` (from rest, to rest) takes the robot from `pose`; with `seconds`, where its wheels
    at their full asked speeds have taken it after that long (no lag: for the floor check)."""
    d = board.drive
    t = step.turning_s(d) if seconds is None else min(seconds, step.turning_s(d))
    return advance(pose, wheel_mm_s(d, step.left_us), wheel_mm_s(d, step.right_us), t, d.wheel_base_mm,
                   board.matrix.pitch_mm)


def end_pose(board: Board, route: Route) -> Pose:
    pose = route.start
    for step in route.steps:
        pose = step_end(board, pose, step)
    return pose


def _frames_max(drive: DriveSpec) -> int:
    return DRIVE_MS_MAX * 1000 // drive.frame_us


def _fit(board: Board, fast_mm_s: float, slow_ratio: float, target: float, rate, error,  # noqa: ANN001
         text: str) -> tuple[int, int, int]:
    """The (fast offset, slow offset, frames) whose whole frames come nearest the target: offsets for
    the faster wheel within SPEED_SLACK of fast_mm_s, the other wheel's at slow_ratio of its speed;
    rate(fast, slow) is the target's rate (per second), error(fast, slow, seconds) how far off it ends."""
    d = board.drive
    top = full_speed_mm_s(d)
    if fast_mm_s > top * (1 + 1e-9):
        raise RouteError(f"{text}: a wheel would need {fast_mm_s:.1f} mm/s, above the servos' full speed "
                         f"{top:.1f} mm/s (full_speed_offset_us {d.full_speed_offset_us}): drive slower")
    lowest = wheel_mm_s(d, d.dead_band_us + 1)
    if fast_mm_s < lowest:
        raise RouteError(f"{text}: {fast_mm_s:.2f} mm/s is below the slowest a wheel turns "
                         f"({lowest:.2f} mm/s, one us beyond the dead band): drive faster")
    nominal = offset_us(d, fast_mm_s)
    offsets = {min(max(round(nominal), d.dead_band_us + 1), d.full_speed_offset_us)}
    offsets |= {o for o in range(d.dead_band_us + 1, d.full_speed_offset_us + 1)
                if abs(wheel_mm_s(d, o) - fast_mm_s) <= SPEED_SLACK * fast_mm_s}
    hold_s = (d.frame_max_us - d.frame_us - d.neutral_us) / US_PER_S
    frame_s = d.frame_us / US_PER_S

    def candidate(fast: int) -> tuple[float, float, int, int, int]:
        slow = round(offset_us(d, slow_ratio * wheel_mm_s(d, fast)))
        speed = rate(wheel_mm_s(d, fast), wheel_mm_s(d, slow))
        frames = max(1, round((target / speed - hold_s) / frame_s))
        miss = error(wheel_mm_s(d, fast), wheel_mm_s(d, slow), frames * frame_s + hold_s)
        return miss, abs(wheel_mm_s(d, fast) - fast_mm_s), fast, slow, frames

    _, _, fast, slow, frames = min(candidate(o) for o in offsets)
    if frames > _frames_max(d):
        raise RouteError(f"{text}: {frames * frame_s:.1f} s at this speed, longer than a DRIVE's "
                         f"{DRIVE_MS_MAX / MS_PER_S:.3f} s: split it or drive faster")
    return fast, slow, frames


def line(board: Board, pitches: float, speed: float, text: str) -> Step:
    mm = abs(pitches) * board.matrix.pitch_mm
    fast, _, frames = _fit(board, speed * board.matrix.pitch_mm, 1.0, mm, lambda f, s: f,
                           lambda f, s, t: abs(f * t - mm), text)
    o = int(math.copysign(fast, pitches))
    return Step("line", o, o, frames, 0.0, text)


def spin(board: Board, degrees: float, speed: float, text: str) -> Step:
    """In place: each wheel at `speed` (pitches per second), opposite ways."""
    d, pitch = board.drive, board.matrix.pitch_mm
    arc_mm = abs(math.radians(degrees)) * d.wheel_base_mm / 2
    fast, _, frames = _fit(board, speed * pitch, 1.0, arc_mm, lambda f, s: f,
                           lambda f, s, t: abs(f * t - arc_mm), text)
    o = int(math.copysign(fast, degrees))
    return Step("spin", -o, o, frames, 0.0, text)


def arc(board: Board, radius: float, degrees: float, speed: float, text: str) -> Step:
    """Along a circle of `radius` pitches, the centre at `speed`; counter-clockwise (the right wheel
    outside) for positive degrees."""
    d, pitch = board.drive, board.matrix.pitch_mm
    if not radius > 0:
        raise RouteError(f"{text}: an arc's radius must be > 0 pitches (a spin turns in place)")
    r_mm, half = radius * pitch, d.wheel_base_mm / 2
    phi = abs(math.radians(degrees))
    outer = speed * pitch * (r_mm + half) / r_mm

    def turned(f: float, s: float, t: float) -> float:  # end-point miss: angle x radius, radius x angle
        omega = (f - s) / d.wheel_base_mm
        r = half * (f + s) / (f - s) if f != s else math.inf
        return abs(omega * t - phi) * r_mm + abs(r - r_mm) * phi

    fast, slow, frames = _fit(board, outer, (r_mm - half) / (r_mm + half), phi,
                              lambda f, s: (f - s) / d.wheel_base_mm, turned, text)
    left, right = (slow, fast) if degrees > 0 else (fast, slow)
    return Step("arc", left, right, frames, 0.0, text)


def stand(seconds: float, text: str) -> Step:
    if not seconds > 0:
        raise RouteError(f"{text}: stop wants a time > 0 seconds")
    return Step("stop", 0, 0, 0, seconds, text)


def centre(board: Board) -> tuple[float, float]:
    return (board.matrix.cols - 1) / 2, (board.matrix.rows - 1) / 2


def square(board: Board, speed: float) -> Route:
    """A square of SQUARE_SIDE pitches about the floor's centre, counter-clockwise: each side, then a
    quarter turn in place."""
    cx, cy = centre(board)
    side, turn = line(board, SQUARE_SIDE, speed, f"line {SQUARE_SIDE:g}"), spin(board, 90.0, speed, "spin 90")
    return checked(board, Route("square", Pose(cx - SQUARE_SIDE / 2, cy - SQUARE_SIDE / 2, 0.0),
                                (side, turn) * 4, speed))


def circle(board: Board, speed: float) -> Route:
    """A whole circle of CIRCLE_RADIUS pitches about the floor's centre, counter-clockwise."""
    cx, cy = centre(board)
    step = arc(board, CIRCLE_RADIUS, FULL_TURN_DEG, speed, f"arc {CIRCLE_RADIUS:g} 360")
    return checked(board, Route("circle", Pose(cx + CIRCLE_RADIUS, cy, 90.0), (step,), speed))


def _numbers(words: list[str], count: int, where: str) -> list[float]:
    if len(words) != count:
        raise RouteError(f"{where}: {words[0]} takes {count - 1} number(s), got {len(words) - 1}")
    try:
        values = [float(w) for w in words[1:]]
    except ValueError:
        raise RouteError(f"{where}: not a number in {' '.join(words)!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise RouteError(f"{where}: numbers must be finite")
    return values


def parse_route(board: Board, text: str, speed: float, name: str = "path") -> Route:
    """A path file's Route; RouteError naming the line of the first problem."""
    cx, cy = centre(board)
    start, steps = Pose(cx, cy, 0.0), []
    for number, raw in enumerate(text.splitlines(), 1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        where = f"{name}:{number}"
        verb = words[0]
        if verb == "start":
            if steps:
                raise RouteError(f"{where}: start comes before the first segment")
            start = Pose(*_numbers(words, 4, where))
        elif verb == "line":
            steps.append(line(board, *_numbers(words, 2, where), speed, where))
        elif verb == "arc":
            steps.append(arc(board, *_numbers(words, 3, where), speed, where))
        elif verb == "spin":
            steps.append(spin(board, *_numbers(words, 2, where), speed, where))
        elif verb == "stop":
            steps.append(stand(*_numbers(words, 2, where), where))
        else:
            raise RouteError(f"{where}: unknown segment {verb!r} (known: start, {', '.join(KINDS)})")
    if not steps:
        raise RouteError(f"{name}: no segment")
    return checked(board, Route(name, start, tuple(steps), speed))


FLOOR_SAMPLES = 32  # points checked along each segment


def checked(board: Board, route: Route) -> Route:
    """The route, if the robot's ring of LDRs stays over the floor all along it (RouteError naming the
    segment that leaves it)."""
    ring = Scene.from_board(board).robot.radius
    m = board.matrix
    x_range, y_range = (ring - 0.5, m.cols - 0.5 - ring), (ring - 0.5, m.rows - 0.5 - ring)
    pose = route.start
    for step in route.steps:
        span = step.turning_s(board.drive)
        for i in range(FLOOR_SAMPLES + 1):
            p = step_end(board, pose, step, span * i / FLOOR_SAMPLES)
            if not (x_range[0] <= p.x <= x_range[1] and y_range[0] <= p.y <= y_range[1]):
                raise RouteError(f"{step.text}: the robot's LDRs leave the floor at x, y {p.x:.2f}, "
                                 f"{p.y:.2f} "
                                 f"(its centre must stay within x {x_range[0]:g}..{x_range[1]:g}, "
                                 f"y {y_range[0]:g}..{y_range[1]:g})")
        pose = step_end(board, pose, step)
    return route


def route(board: Board, path: str, speed: float) -> Route:
    """``square``, ``circle``, or a path file's name."""
    if not (math.isfinite(speed) and speed > 0):
        raise RouteError(f"the speed must be > 0 pitches per second, got {speed:g}")
    if path == "square":
        return square(board, speed)
    if path == "circle":
        return circle(board, speed)
    file = Path(path)
    try:
        text = file.read_text()
    except OSError as exc:
        raise RouteError(f"{path}: not square, circle or a readable path file ({exc.strerror})") from None
    return parse_route(board, text, speed, file.name)
