"""Broken hardware under the robot (ledloc.fault_survey): each kind of hardware fault, injected where
a pose's LDRs can notice it, is reported by ``LOC ... VERIFY`` in at least 95 % of the poses it
affects (the reference's call, ledloc.reference.faults), and no fault makes the device give a
position outside the accuracy bound. The cases are drawn from a stated seed; a failure lists the
missed cases, each with its pose and plan, so ``ledloc localize --faults --verify`` replays it."""

from __future__ import annotations

import numpy as np
import pytest

from ledloc.board import Board
from ledloc.fault_survey import SURVEY_KINDS, draw_case, run_case
from ledloc.localize import seeded_poses
from ledloc.oracle import Reference

pytestmark = pytest.mark.emulator_only

CASES = 20  # per kind: one miss is 95 %
REPORTED_AT_LEAST = 0.95
SEED = 7


@pytest.mark.parametrize("kind", SURVEY_KINDS)
def test_a_hardware_fault_is_reported_where_it_affects_the_scan(board: Board, kind: str) -> None:
    ref = Reference.of(board)
    rng = np.random.default_rng([SEED, SURVEY_KINDS.index(kind)])
    outcomes = [run_case(board, ref, draw_case(board, ref, kind, pose, rng))
                for pose in seeded_poses(board, CASES, SEED)]
    wrong = [o.case.describe() + f" -> {o.fix.terminal}" for o in outcomes if not o.within_bound]
    assert not wrong, f"positions outside the accuracy bound (seed {SEED}): {wrong}"
    affected = [o for o in outcomes if o.affected]
    missed = [o.case.describe() + f" -> {o.fix.terminal}" for o in affected if not o.reported]
    assert affected, f"no drawn {kind} fault affected its pose (seed {SEED}): the test tests nothing"
    assert len(affected) - len(missed) >= REPORTED_AT_LEAST * len(affected), (
        f"{kind}: reported {len(affected) - len(missed)} of {len(affected)} affected poses "
        f"(seed {SEED}); missed: {missed}")
