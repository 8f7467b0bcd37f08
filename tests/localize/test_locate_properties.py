"""The property suite: the scanner firmware runs whole fixes under the emulator for generated robot
poses, and every step is checked against the reference (ledloc.runs.oracle): each frame's
per-LDR decisions against the optics, the frame sequence against the reference strategy fed the same
readings, the per-sensor reports against the reference decode and visibility, the estimate against
the reference estimator and its accuracy bound, the device-timed scan against the frame hold and the
simulated clock; and the outcome: where the reference pipeline localizes the device's own readings the
device gives a fix, else exactly the reference's reason (ledloc.runs.oracle.check_outcome). A pose that
fails is written to build/found-poses/<worker>.toml; kept in
fixtures/regression-poses.toml it is replayed on every run.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ledloc.host.locate import locate
from ledloc.reference.geometry import Pose
from ledloc.runs.oracle import Disagreement, Reference, check_whole_fix
from ledloc.testing.examples import examples
from ledloc.testing.poses import off_floor_poses, poses

pytestmark = [pytest.mark.emulator_only, pytest.mark.heavy]

REGRESSION_FILE = Path(__file__).resolve().parents[2] / "fixtures" / "regression-poses.toml"
FOUND_DIR = Path(__file__).resolve().parents[2] / "build" / "found-poses"  # per worker: no shared file
# Examples per strategy: a Gray fix is ~0.2 s of wall time, a paper fix ~4x that, a raster fix ~15x.
EXAMPLES = {"gray": 100, "paper": 20, "raster": 10}
SUITE = settings(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                       HealthCheck.too_slow])


def regression_poses() -> list[tuple[str, Pose, str]]:
    """(strategy, pose, why it is kept) of every stored regression pose."""
    data = tomllib.loads(REGRESSION_FILE.read_text())
    return [(p["strategy"], Pose(p["x"], p["y"], p["heading"]), p["why"]) for p in data["pose"]]


@pytest.fixture(scope="module")
def ref(board) -> Reference:  # noqa: ANN001
    return Reference.of(board)


def run_fix(rig, board, pose: Pose, strategy: str, estimator: str | None = None):  # noqa: ANN001, ANN201
    bench, client = rig
    bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
    start = bench.now
    fix = locate(client, board, strategy, estimator, trace=True)
    return fix, bench.now - start


def check_gray_rigid_fix(rig, board, ref: Reference, pose: Pose) -> None:  # noqa: ANN001
    fix, elapsed = run_fix(rig, board, pose, "gray", "rigid-fit")
    check_whole_fix(ref, pose, fix, elapsed)


def kept_if_failing(check, rig, board, ref: Reference, strategy: str, pose: Pose) -> None:  # noqa: ANN001
    """Run a check; a pose that fails it is appended to FOUND_DIR/<worker>.toml in the regression file's
    format (Hypothesis shrinks: the last entry is the minimal pose; move it to fixtures/ to keep it)."""
    try:
        check(rig, board, ref, pose)
    except (AssertionError, Disagreement) as failure:
        FOUND_DIR.mkdir(parents=True, exist_ok=True)
        worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        why = str(failure).splitlines()[0].replace('"', "'") if str(failure) else "assertion failed"
        with (FOUND_DIR / f"{worker}.toml").open("a") as found:
            found.write(f'\n[[pose]]\nstrategy = "{strategy}"\nx = {pose.x!r}\ny = {pose.y!r}\n'
                        f'heading = {pose.heading_deg!r}\nwhy = "{board.revision}: {why}"\n')
        raise


@settings(SUITE, max_examples=examples(EXAMPLES["gray"]))
@given(data=st.data())
def test_gray_fix_matches_the_reference(rig, board, ref, data) -> None:  # noqa: ANN001
    kept_if_failing(check_gray_rigid_fix, rig, board, ref, "gray", data.draw(poses(board), label="pose"))


def check_paper_fix(rig, board, ref: Reference, pose: Pose) -> None:  # noqa: ANN001
    fix, elapsed = run_fix(rig, board, pose, "paper")
    check_whole_fix(ref, pose, fix, elapsed)


@settings(SUITE, max_examples=examples(EXAMPLES["paper"]))
@given(data=st.data())
def test_paper_fix_matches_the_reference(rig, board, ref, data) -> None:  # noqa: ANN001
    kept_if_failing(check_paper_fix, rig, board, ref, "paper", data.draw(poses(board), label="pose"))


CHECKS = {"gray": check_gray_rigid_fix, "paper": check_paper_fix}


@pytest.mark.parametrize(("strategy", "pose", "why"), regression_poses())
def test_regression_pose(rig, board, ref, strategy: str, pose: Pose, why: str) -> None:  # noqa: ANN001
    CHECKS[strategy](rig, board, ref, pose)


@settings(SUITE, max_examples=examples(EXAMPLES["raster"]))
@given(data=st.data())
def test_raster_fix_matches_the_reference(rig, board, ref, data) -> None:  # noqa: ANN001
    pose = data.draw(poses(board), label="pose")
    fix, elapsed = run_fix(rig, board, pose, "raster", "two-points")
    check_whole_fix(ref, pose, fix, elapsed)


@settings(SUITE, max_examples=examples(15))
@given(data=st.data())
def test_off_floor_poses_never_give_a_wrong_position(rig, board, ref, data) -> None:  # noqa: ANN001
    """Sensors beyond the floor see nothing: the fix uses the others (within the bound) or says why it
    has none, the reason the reference pipeline gives for the same readings."""
    pose = data.draw(off_floor_poses(board), label="pose")
    fix, elapsed = run_fix(rig, board, pose, "gray")
    check_whole_fix(ref, pose, fix, elapsed)


def test_nothing_on_the_floor_is_too_few_sensors(rig, board) -> None:  # noqa: ANN001
    bench, client = rig
    bench.light.set_pose(-50.0, -50.0, 0.0)  # far off the floor: no LDR sees any LED
    fix = locate(client, board, "gray")
    assert fix.terminal == "ERR NOFIX too-few-sensors"
    assert all(s.status == "none" for s in fix.sensors)
