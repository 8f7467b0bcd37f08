"""The moving robot tracked on the emulated bench, end to end (a LOC, then DRIVE and TRACK along a route,
a refix after a lost line): the issue's goals on its two paths, and hypothesis-drawn routes (lines, arcs,
spins in place, stop-and-go, drives toward the floor's edge) on which every measured line is near the
truth or the track is reported lost, and every LDR's decision in every frame is right where the light
along the path demands one.

Oracles: the emulator's true pose at each line's instant (:class:`ledloc.runs.tracking.PoseRecorder`,
the drive model integrating the servo pulses the robot made), the issue's goals (position p95 0.25 pitch,
heading p95 5 degrees at up to 2.5 pitch/s), the LEDs the matrix part lit (its timeline, not the
firmware's pattern code) and the reference optics along the true path (:meth:`Model.decisions`).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from ledloc.board.description import Board, load_board
from ledloc.emu.bench import Bench
from ledloc.emu.display import Timeline
from ledloc.host.client import ScannerClient
from ledloc.host.route import Route, parse_route, route
from ledloc.reference.optics import Model
from ledloc.runs.tracking import LineTimes, TrackRun, run_route
from ledloc.testing.examples import examples
from ledloc.testing.routes import routes

pytestmark = [pytest.mark.emulator_only, pytest.mark.heavy]

POSITION_P95_PITCH = 0.25  # issue 15's goals at up to 2.5 pitch/s (5 cm/s) on rev-a
HEADING_P95_DEG = 5.0
GOAL_SPEED = 2.5
GOAL_BOARD = "rev-a"  # the board the issue's goals are stated for
# One line may be off by more than the p95 but not by a line: an LDR's fitting offsets span at most one
# and a half lines (robot/track.h), and the fit over eight LDRs halves a shared error at most.
LINE_ERROR_MAX_PITCH = 0.6
LINE_HEADING_MAX_DEG = 12.0
FRAME_OVERHEAD_S = 0.06  # a frame's exchange, the robot's fix and the line, beside the hold (rev-a: ~50 ms)


def frame_s(board: Board) -> float:
    return Model.from_board(board).frame_hold_s() + FRAME_OVERHEAD_S


def top_speed(board: Board) -> float:
    """The issue's 2.5 pitch/s, or on a board with a longer hold the speed that moves an LDR on the
    circle as far per frame as 2.5 pitch/s does on rev-a's frames: within the robot's blur limit."""
    return min(GOAL_SPEED, GOAL_SPEED * frame_s(load_board(GOAL_BOARD)) / frame_s(board))


def tracked(scanner: ScannerClient, bench: Bench, board: Board, planned: Route) -> TrackRun:
    bench.matrix_forget()  # the LEDs' timeline from here on only (wrong_decisions reads it)
    times = LineTimes(scanner.port, bench)
    client = ScannerClient(times, scanner.reply_timeout)
    return run_route(client, times, board, planned, Model.from_board(board).frame_hold_s(), bench)


POSES_PER_HOLD = 12  # the true pose sampled this often over each frame's hold (at 2.5 pitch/s: 0.04 pitch)


def wrong_decisions(run: TrackRun, bench: Bench, board: Board) -> list[str]:
    """Each line's LDR decisions (its ``lit``) against what the light demanded. The hold guarantees (and
    the firmware derives it so, common/frame_hold.h) that an LDR whose light stayed outside the
    decision band on one side for the whole hold before its sample decides that side, whatever it saw
    before; the LDR's conductance is monotone in its light, so light that moves but stays on that side
    only decides it sooner. So for each line: the frame's LEDs, as the matrix part lit them over the
    half hold before the sample; the reference's sure decisions (lit, dark, or either) at the true pose
    every 1/POSES_PER_HOLD of the hold before it; where all agree, the device must too."""
    model = Model.from_board(board)
    hold_ns = round(model.frame_hold_s() * 1e9)
    times, bitmaps = bench.matrix_timeline()
    timeline = Timeline.from_bitmaps(times, bitmaps, board.matrix.rows * board.matrix.cols)
    wrong = []
    assert run.recorder is not None
    for t in run.tracked:
        at_ns = round((run.origin_s + t.t_s) * 1e9)
        lit = timeline.lit_ever(at_ns - hold_ns // 2, at_ns)
        sure = None
        for u in np.linspace(at_ns - hold_ns, at_ns, POSES_PER_HOLD + 1):
            p = run.recorder.pose_at(int(u))
            d = model.decisions(p.x, p.y, p.heading_deg, lit)
            sure = d if sure is None else np.where(sure == d, sure, -1)
        for k, must in enumerate(sure):
            if must >= 0 and (t.line.lit >> k) & 1 != must:
                wrong.append(f"LDR {k} saw {'no ' if must else ''}light against the light along the path "
                             f"(must be {'lit' if must else 'dark'}) at {t.t_s:.3f} s: {t.line}")
    return wrong


@pytest.mark.parametrize("path", ["square", "circle"])
def test_the_issues_paths_meet_its_goals(scanner: ScannerClient, bench: Bench, board: Board,
                                         path: str) -> None:
    """The square of 6 pitches and the circle of radius 4 at the top speed: never lost, position and
    heading p95 within the issue's goals against the true pose at each line's instant."""
    run = tracked(scanner, bench, board, route(board, path, top_speed(board)))
    s = run.summary()
    assert run.status == "ok", run.terminal
    assert s["lost"] == 0 and s["measured"] >= 10, s
    assert s["error_p95_pitch"] <= POSITION_P95_PITCH, s
    assert s["heading_p95_deg"] <= HEADING_P95_DEG, s
    assert not wrong_decisions(run, bench, board)


def test_drawn_routes_are_followed_or_lost_never_wrong(scanner: ScannerClient, bench: Bench,
                                                       board: Board) -> None:
    """Drawn routes at 0.5 .. the top speed: the run ends ok (a lost line is fixed again and the route
    driven on), and every measured line is within LINE_ERROR_MAX_PITCH and LINE_HEADING_MAX_DEG of the
    true pose — a wrong pose is never reported as a fix."""

    @settings(max_examples=examples(3), deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
    @given(planned=routes(board, (0.5, top_speed(board))))
    def check(planned: Route) -> None:
        run = tracked(scanner, bench, board, planned)
        assert run.status == "ok", (run.terminal, planned)
        for t in run.tracked:
            if not t.line.measured or t.true is None:
                continue
            assert t.error_pitch <= LINE_ERROR_MAX_PITCH, (t, planned)
            assert t.heading_error_deg <= LINE_HEADING_MAX_DEG, (t, planned)
        assert not wrong_decisions(run, bench, board), planned

    check()


def test_a_robot_faster_than_the_frames_is_lost_not_wrong(scanner: ScannerClient, bench: Bench,
                                                          board: Board) -> None:
    """A line at twice the goal speed: the LDRs cross a stripe edge within most holds; the robot says
    lost (and the run fixes it again at rest) rather than report a blurred pose: every measured line is
    still within LINE_ERROR_MAX_PITCH of the truth."""
    planned = parse_route(board, "start 2.5 7.5 0\nline 10\n", 2 * GOAL_SPEED, "fast")
    run = tracked(scanner, bench, board, planned)
    assert run.status == "ok", run.terminal
    assert run.summary()["lost"] >= 1, run.summary()
    for t in run.tracked:
        if t.line.measured and t.true is not None:
            assert t.error_pitch <= LINE_ERROR_MAX_PITCH, t
