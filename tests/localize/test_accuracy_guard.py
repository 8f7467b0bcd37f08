"""The accuracy guard (ledloc.runs.accuracy): per board and pipeline, the device's localized share and
p95 position and heading errors over fixed seeded poses against the reference pipeline's on the same
poses. Deterministic: the poses come from a fixed seed (not hypothesis), the bench from its seed, so a
failure replays as it ran. Killed by a worsened estimator (firmware/mutants.toml rigid_points_shifted:
the rigid fit's points 0.05 pitch off) that every per-fix bound forgives."""

from __future__ import annotations

import pytest

from ledloc.host.locate import locate
from ledloc.runs.accuracy import check_figures, device_estimate, figures, reference_figures, replayed
from ledloc.runs.oracle import Reference
from ledloc.runs.poses import seeded_poses

pytestmark = [pytest.mark.emulator_only, pytest.mark.heavy]

GUARD_SEED = 20261219
# Poses per pipeline: a gray fix is ~0.15 s of wall time, a paper fix ~4x that.
PIPELINES = {("gray", "rigid-fit"): 60, ("paper", "circle3"): 20}


@pytest.mark.parametrize(("strategy", "estimator"), [
    pytest.param("gray", "rigid-fit", marks=pytest.mark.kill_subset),  # the default pipeline: in the gate
    ("paper", "circle3"),
])
def test_aggregate_accuracy_matches_the_reference(rig, board, strategy: str, estimator: str) -> None:  # noqa: ANN001
    bench, client = rig
    poses = seeded_poses(board, PIPELINES[(strategy, estimator)], GUARD_SEED)
    ref = Reference.of(board)
    device, replay = [], []
    for pose in poses:
        bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
        fix = locate(client, board, strategy, estimator, trace=True)
        device.append((pose, device_estimate(fix)))
        replay.append((pose, replayed(ref, fix)))
    check_figures(board.revision, strategy, estimator, figures(device), figures(replay),
                  reference_figures(ref, poses, strategy, estimator))
