"""Fixes under radio loss (the air drops each packet with probability p, seeded by the bench): the
fix stays right and its retries follow the retry model (ledloc.emu.air.expected_retransmissions); with
everything lost it ends in one bounded ERR RADIO. The whole 0-100 % sweep is benchmarks/radio_loss.py."""

from __future__ import annotations

import math
import statistics

import pytest

from ledloc.emu.air import expected_retransmissions
from ledloc.host.locate import answer_budget_s, locate
from ledloc.runs.oracle import Reference, accuracy_bound, check_estimate
from ledloc.runs.poses import seeded_poses

pytestmark = [pytest.mark.emulator_only, pytest.mark.kill_subset]

POSES = 4
MODEL_TOLERANCE = 0.2  # relative, on the mean over the fixes: seeded draws around the model


@pytest.mark.parametrize("loss", [0.3, 0.6])
def test_fixes_stay_right_and_retries_follow_the_model(rig, board, loss: float) -> None:  # noqa: ANN001
    bench, scanner = rig
    ref = Reference.of(board)
    bench.air.set_faults(drop=loss)
    try:
        retries, frames = [], []
        for pose in seeded_poses(board, POSES, seed=7):
            bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
            fix = locate(scanner, board)
            assert fix.ok, f"{loss:.0%} loss: {fix.terminal}"
            check_estimate(ref, pose, fix)
            assert math.hypot(fix.x - pose.x, fix.y - pose.y) <= accuracy_bound(ref)
            retries.append(fix.retries)
            frames.append(fix.frame_count + len(fix.checks))  # every frame is sampled once
    finally:
        bench.air.set_faults(drop=0.0)
    model = statistics.fmean(frames) * expected_retransmissions(loss, board.radio.auto_retransmit_count)
    # re-requests after whole failed exchanges only add, so the model is a floor with a margin
    assert model * (1 - MODEL_TOLERANCE) <= statistics.fmean(retries) <= model * (1 + 2 * MODEL_TOLERANCE)


def test_total_loss_ends_the_fix_in_one_bounded_error(rig, board) -> None:  # noqa: ANN001
    bench, scanner = rig
    bench.air.set_faults(drop=1.0)
    try:
        start = bench.now
        fix = locate(scanner, board)
        took = bench.now - start
    finally:
        bench.air.set_faults(drop=0.0)
    assert fix.terminal == "ERR RADIO no-reply"
    r = board.radio
    # the first frame's exchange gives up after every attempt's reply timeout: one frame, not a scan (a
    # search frame's first attempt asks the robot to decide it and listens the hold and two reply
    # timeouts; the frame is then settled, and the retries sample it: firmware/scanner/radio.c)
    one_frame = (Reference.of(board).design.frame_hold_s()
                 + (r.request_attempts + 1) * r.reply_timeout_ms / 1000)
    assert took <= one_frame + 2 / board.matrix.refresh_hz + 0.05
    # ... and only after every one of the board file's attempts has waited its whole reply timeout
    assert took >= one_frame, f"gave up after {took:.3f} s: fewer than {r.request_attempts} attempts"
    assert took <= answer_budget_s(board, "gray", Reference.of(board).design.frame_hold_s())
    assert locate(scanner, board).ok, "and the next fix works again"
