"""The property suite under other physics (ledloc.testing.poses.environments): ambient light, the LDRs'
height (so the sensing range) and sensor noise drawn with the pose. The firmware is the board file's;
the reference is the same board under the drawn physics (ledloc.runs.oracle.Reference.of(board, env)).
After ambient light changes the scanner recalibrates (host CAL), as a user must
(docs/radio-protocol.md "Calibration")."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ledloc.host.locate import locate
from ledloc.runs.environment import nominal_environment
from ledloc.runs.oracle import Reference, accuracy_bound, check_whole_fix
from ledloc.testing.examples import examples
from ledloc.testing.poses import environments, poses
from tests.conftest import calibrate

pytestmark = pytest.mark.emulator_only

EXAMPLES = 30



@pytest.fixture
def restore_nominal(rig, board):  # noqa: ANN001, ANN201 - leaves the module's bench as the board file says
    yield
    bench, client = rig
    nominal_environment(board).apply(bench.light)
    calibrate(client, board)


@settings(max_examples=examples(EXAMPLES), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_gray_fix_under_drawn_physics_matches_the_reference(rig, board, restore_nominal, data) -> None:  # noqa: ANN001
    bench, client = rig
    env = data.draw(environments(board), label="environment")
    pose = data.draw(poses(board), label="pose")
    env.apply(bench.light)
    calibrate(client, board)
    ref = Reference.of(board, env)
    bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
    start = bench.now
    fix = locate(client, board, "gray", "rigid-fit", trace=True)
    check_whole_fix(ref, pose, fix, bench.now - start)
    detected = sum(s.detected for s in fix.sensors)
    if fix.ok:
        error = math.hypot(fix.x - pose.x, fix.y - pose.y)
        assert error <= accuracy_bound(ref), f"error {error:.3f} pitch under {env}"
    else:
        assert detected < 2 or fix.status in ("degenerate", "coincident"), fix.terminal
