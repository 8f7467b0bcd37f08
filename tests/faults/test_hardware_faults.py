"""Broken hardware under the robot (ledloc.runs.survey): each kind of hardware fault, injected where
a pose's LDRs can notice it, is reported by ``LOC ... VERIFY`` in at least 95 % of the poses it
affects (the reference's call, ledloc.faults.effects), and no fault makes the device give a
position outside the accuracy bound. The cases are drawn from a stated seed; a failure lists the
missed cases, each with its pose and plan, so ``ledloc localize --faults --verify`` replays it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ledloc.board.description import Board
from ledloc.faults.effects import broken_sensor
from ledloc.host.locate import locate
from ledloc.runs.bringup import emulated_scanner
from ledloc.runs.oracle import Reference, check_estimate
from ledloc.runs.poses import seeded_poses
from ledloc.runs.survey import SURVEY_KINDS, draw_case, run_case

pytestmark = [pytest.mark.emulator_only, pytest.mark.heavy]

CASES = 20  # per kind: one miss is 95 %
REPORTED_AT_LEAST = 0.95
SEED = 7
SOUND_POSES = 10


@pytest.mark.parametrize("kind", SURVEY_KINDS)
def test_a_hardware_fault_is_reported_where_it_affects_the_scan(board: Board, firmware: dict[str, Path],
                                                                kind: str) -> None:
    ref = Reference.of(board)
    rng = np.random.default_rng([SEED, SURVEY_KINDS.index(kind)])
    outcomes = [run_case(board, ref, draw_case(board, ref, kind, pose, rng), firmware)
                for pose in seeded_poses(board, CASES, SEED)]
    wrong = [o.case.describe() + f" -> {o.fix.terminal}" for o in outcomes if not o.within_bound]
    assert not wrong, f"positions outside the accuracy bound (seed {SEED}): {wrong}"
    affected = [o for o in outcomes if o.affected]
    missed = [o.case.describe() + f" -> {o.fix.terminal}" for o in affected if not o.reported]
    assert affected, f"no drawn {kind} fault affected its pose (seed {SEED}): the test tests nothing"
    # At most one miss in the CASES drawn (95 %), however many of them the fault affects: with fewer
    # affected poses the share alone would allow none.
    assert len(missed) <= (1 - REPORTED_AT_LEAST) * CASES, (
        f"{kind}: reported {len(affected) - len(missed)} of {len(affected)} affected poses "
        f"(seed {SEED}); missed: {missed}")


LDR_FINDINGS = {"blind", "stuck"}
FAST_AFFECTED = 2  # per kind, in the mutation gate: the first affected cases of the same draw
FAST_DRAWS = 8


@pytest.mark.kill_subset
@pytest.mark.parametrize("kind", SURVEY_KINDS)
def test_the_first_affected_faults_of_each_kind_are_reported(board: Board, firmware: dict[str, Path],
                                                             kind: str) -> None:
    """The survey's draw, cut short for the mutation gate: its first FAST_AFFECTED affecting cases are
    each reported, and every fix of the way is within the bound."""
    ref = Reference.of(board)
    rng = np.random.default_rng([SEED, SURVEY_KINDS.index(kind)])
    affected = 0
    for pose in seeded_poses(board, FAST_DRAWS, SEED):
        outcome = run_case(board, ref, draw_case(board, ref, kind, pose, rng), firmware)
        what = f"{outcome.case.describe()} -> {outcome.fix.terminal}"
        assert outcome.within_bound, f"a position outside the accuracy bound: {what}"
        if outcome.affected:
            assert outcome.reported, f"{kind} not reported: {what}"
            sensor = broken_sensor(outcome.case.fault)
            if sensor is not None:  # check.h: a broken LDR is blind or stuck, never an LED left on
                kinds = {f.kind for f in outcome.fix.findings if f.index == sensor}
                assert kinds <= LDR_FINDINGS and outcome.fix.status != "stray-light", f"{kinds}: {what}"
            affected += 1
            if affected == FAST_AFFECTED:
                return
    pytest.fail(f"only {affected} of {FAST_DRAWS} drawn {kind} faults affected their pose (seed {SEED})")


@pytest.mark.kill_subset
def test_a_sound_floor_verifies_clean(board: Board, firmware: dict[str, Path]) -> None:
    """No finding on a sound floor: every LED VERIFY tests is seen, the fix agrees with the reference."""
    ref = Reference.of(board)
    with emulated_scanner(board, firmware) as (bench, client):
        for pose in seeded_poses(board, SOUND_POSES, SEED):
            bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
            fix = locate(client, board, verify=True)
            assert fix.ok and fix.verify is not None, f"pose {pose} (seed {SEED}): {fix.terminal}"
            assert not fix.findings and fix.verify[1] == 0, f"pose {pose} (seed {SEED}): {fix.findings}"
            check_estimate(ref, pose, fix)
