"""Fault plans on the emulated bench (ledloc.faults): a plan acts at its instants, replays exactly from
its seed, and under each fault of light and radio a LOC ends with one terminal reply in bounded time
and never a position outside the accuracy bound. Every failure message states the plan (its seed
included) and the pose, so ``ledloc localize --faults`` replays it."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from ledloc.board.description import Board
from ledloc.faults.plan import (
    AmbientStep,
    FaultPlan,
    Flicker,
    LdrNoise,
    RadioBurst,
    RadioLoss,
    RobotAbsent,
    RobotReset,
)
from ledloc.host.locate import (
    CHECK_FRAMES,
    Fix,
    answer_budget_s,
    locate,
    recovery_budget_s,
    worst_case_frames,
)
from ledloc.reference.geometry import Pose
from ledloc.runs.bringup import emulated_scanner
from ledloc.runs.environment import Environment
from ledloc.runs.oracle import Reference, accuracy_bound, check_detections_vs_visibility, check_estimate
from ledloc.testing.examples import examples
from ledloc.testing.poses import poses
from tests.conftest import calibrate

pytestmark = pytest.mark.emulator_only

DEFAULT_POSE = Pose(7.3, 8.6, 30.0)
AMBIENT_REPORT = "changed-since-calibration"  # ERR AMBIENT: the room's light changed and stayed changed


def scan_s(board: Board) -> float:
    """A default fix's frames and check frames, each held and shown within a refresh (board file)."""
    frames = worst_case_frames("gray", board.matrix.rows, board.matrix.cols) + CHECK_FRAMES
    return frames * (Reference.of(board).design.frame_hold_s() + 1 / board.matrix.refresh_hz)



def fix_under(board: Board, plan: FaultPlan, pose: Pose, ambient_lux: float = 0.0, calibrated: bool = False,
              images: dict[str, Path] | None = None):
    """A default LOC of the pose on a fresh bench with the plan's seed (ambient set and calibrated
    first when asked): (fix, simulated seconds it took, the air trace)."""
    with emulated_scanner(board, images, seed=plan.seed) as (bench, client):
        bench.light.ambient_lux = ambient_lux
        bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
        if calibrated:
            calibrate(client, board)
        plan.install(bench, board)
        start = bench.now
        fix = locate(client, board, recoveries=2)
        air = [(r.number, r.start_ns - round(start * 1e9), r.sender, r.fate) for r in bench.air.records()]
        return fix, bench.now - start, air


def assert_never_wrong(board: Board, plan: FaultPlan, pose: Pose, fix: Fix, env: Environment | None = None,
                       errors: tuple[str, ...] = ()) -> None:
    """A fix lies within the accuracy bound; no fix ends in one of the errors the fault may cause."""
    ref = Reference.of(board, env)
    what = f"pose {pose} under plan {plan.describe()}: {fix.terminal}"
    if fix.ok:
        error = math.hypot(fix.x - pose.x, fix.y - pose.y)
        assert error <= accuracy_bound(ref), f"error {error:.3f} pitch, {what}"
    else:
        assert fix.status in errors, f"not one of {errors}: {what}"


def test_a_timed_fault_acts_at_its_instant(board: Board, firmware: dict[str, Path]) -> None:
    plan = FaultPlan(11, (AmbientStep(at_ms=40.0, until_ms=90.0, lux=7.5),))
    with emulated_scanner(board, firmware, seed=plan.seed) as (bench, _):
        start = bench.now
        plan.install(bench, board)
        bench.run_until_ns(round(start * 1e9) + 39_999_000)
        assert bench.light.ambient_lux == 0.0
        bench.run_for(0.002)
        assert bench.light.ambient_lux == 7.5
        bench.run_until_ns(round(start * 1e9) + 90_000_000)
        assert bench.light.ambient_lux == board.optics.ambient_lux
        assert not bench.pending_actions()


def test_a_plan_replays_exactly_from_its_seed(board: Board, firmware: dict[str, Path]) -> None:
    """Random loss, bursts, sensor noise and a robot reset mid-scan: the same seed gives the same
    packets with the same fates at the same instants and the same reply; another seed another trace."""
    faults = (RadioLoss(probability=0.2), RadioBurst(p_enter=0.05, p_leave=0.4, loss=1.0), LdrNoise(mv=10.0),
              RobotReset(at_ms=1200.0, cause="brown-out", hold_ms=5.0))
    plan = FaultPlan(20261218, faults)
    first, _, air_first = fix_under(board, plan, DEFAULT_POSE, images=firmware)
    again, _, air_again = fix_under(board, plan, DEFAULT_POSE, images=firmware)
    assert air_first == air_again, f"plan {plan.describe()} did not replay"
    assert (first.terminal, first.sensors) == (again.terminal, again.sensors)
    assert any(fate for *_, fate in air_first), "the plan dropped no packet: it tested nothing"
    _, _, air_other = fix_under(board, FaultPlan(plan.seed + 1, faults), DEFAULT_POSE, images=firmware)
    assert air_other != air_first


@settings(max_examples=examples(20), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_an_ambient_step_mid_scan_recovers_or_reports(board: Board, firmware: dict[str, Path],
                                                      data: st.DataObject) -> None:
    """The room's light steps up or down during a scan of a calibrated robot: LOC re-calibrates when
    the check frames see the dark floor lit and fixes again (recovered: a fix within the bound, inside the
    budget of its re-calibrations), or reports the change (ERR AMBIENT), or, in a room darker than at
    calibration, too few LDRs for a fix; never a position outside the bound."""
    pose = data.draw(poses(board), label="pose")
    before = data.draw(st.sampled_from((0.0, 5.0, 15.0)), label="ambient before")
    after = data.draw(st.floats(0.0, 20.0), label="ambient after")
    at_ms = data.draw(st.floats(0.0, scan_s(board) * 1000), label="step at ms")
    seed = data.draw(st.integers(0, 2**32 - 1), label="seed")
    plan = FaultPlan(seed, (AmbientStep(at_ms=at_ms, lux=after),))
    note(f"plan {plan.describe()}")
    fix, took, _ = fix_under(board, plan, pose, ambient_lux=before, calibrated=True, images=firmware)
    # A room darker than at calibration raises the LDRs' thresholds and shows nothing in the dark check
    # frame: they may see the floor short of the threshold and are left out (weak, check.h); near the
    # floor's edge too few may be left for a fix (the held firmware ends the same, e.g. rev-b at (2.5,
    # 2.5, 21) from 15 lx to 0).
    errors = (AMBIENT_REPORT, "too-few-sensors") if after < before else (AMBIENT_REPORT,)
    assert_never_wrong(board, plan, pose, fix, Environment(after, board.robot.sensor_height_mm, 0.0),
                       errors=errors)
    hold_s = Reference.of(board).design.frame_hold_s()
    assert took <= recovery_budget_s(board, "gray", hold_s, max(fix.recal, 1)), (
        f"{took:.2f} s for {fix.recal} re-calibrations, plan {plan.describe()}")


@pytest.mark.parametrize("mains_hz", [50, 60])
@pytest.mark.parametrize("depth", [0.3, 1.0])
def test_mains_flicker_does_not_break_detection(board: Board, firmware: dict[str, Path], mains_hz: int,
                                                depth: float) -> None:
    """Lamps on 50/60 Hz mains flicker at 100/120 Hz: the LDRs' lag (tens of ms) averages it away,
    so every LDR sees what it sees for sure under steady light, and the fix agrees with the reference."""
    ambient = 5.0
    env = Environment(ambient, board.robot.sensor_height_mm, 0.0)
    ref = Reference.of(board, env)
    plan = FaultPlan(mains_hz * 10 + round(depth * 10), (Flicker(mains_hz=mains_hz, depth=depth),))
    fix, _, _ = fix_under(board, plan, DEFAULT_POSE, ambient_lux=ambient, calibrated=True, images=firmware)
    assert fix.ok and fix.faults == 0, f"plan {plan.describe()}: {fix.terminal}"
    check_detections_vs_visibility(ref, DEFAULT_POSE, fix)
    check_estimate(ref, DEFAULT_POSE, fix)
    assert_never_wrong(board, plan, DEFAULT_POSE, fix, env)


def test_an_absent_robot_ends_the_fix_in_one_bounded_error_and_the_next_works(
        board: Board, firmware: dict[str, Path]) -> None:
    plan = FaultPlan(5, (RobotAbsent(at_ms=800.0, until_ms=1400.0),))
    with emulated_scanner(board, firmware, seed=plan.seed) as (bench, client):
        bench.light.set_pose(DEFAULT_POSE.x, DEFAULT_POSE.y, DEFAULT_POSE.heading_deg)
        plan.install(bench, board)
        start = bench.now
        fix = locate(client, board)
        took = bench.now - start
        assert fix.status == "no-reply", f"plan {plan.describe()}: {fix.terminal}"
        assert took <= answer_budget_s(board, "gray", Reference.of(board).design.frame_hold_s())
        bench.run_for(0.6)  # the robot is back
        again = locate(client, board)
        assert_never_wrong(board, plan, DEFAULT_POSE, again)
        assert again.ok, again.terminal


@settings(max_examples=examples(20), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), p_enter=st.floats(0.02, 0.2), p_leave=st.floats(0.2, 0.8))
def test_bursty_loss_ends_in_a_fix_within_bound_or_one_bounded_error(board: Board, firmware: dict[str, Path],
                                                                     seed: int, p_enter: float,
                                                                     p_leave: float) -> None:
    plan = FaultPlan(seed, (RadioBurst(p_enter=p_enter, p_leave=p_leave, loss=1.0),))
    note(f"plan {plan.describe()}")
    fix, took, air = fix_under(board, plan, DEFAULT_POSE, images=firmware)
    assert_never_wrong(board, plan, DEFAULT_POSE, fix, errors=("no-reply",))
    assert took <= answer_budget_s(board, "gray", Reference.of(board).design.frame_hold_s())
