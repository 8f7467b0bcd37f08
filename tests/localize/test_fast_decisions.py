"""The robot decides the search's frames itself (firmware/robot/decide.h), seen on the air: each
DECIDE_REQUEST's SAMPLE_REPLY comes by the frame hold at the latest (its fallback sample and the air
within two reply timeouts after it), and a frame in which no LDR sees anything, as in the frame before,
is proven in a few samples: the reference's model of the rule decides that case in 4 % of the hold on
rev-a (docs/fast-decisions.md, the class table, dark -> dark); a quarter of the hold is allowed here.
Whether the decisions are right is checked frame by frame in every LOC test
(ledloc.runs.oracle.check_frame_decisions: every LDR whose light is outside the band)."""

from __future__ import annotations

import pytest

from ledloc.emu import radio_auth as auth
from ledloc.host.locate import locate
from ledloc.runs.oracle import Reference, check_whole_fix
from ledloc.runs.poses import seeded_poses

pytestmark = [pytest.mark.emulator_only, pytest.mark.kill_subset]

POSES = 3
SEED = 11
OFF_THE_FLOOR = -30.0  # pitches: no LED's light reaches an LDR


def decision_times_s(bench, since: int) -> list[float]:  # noqa: ANN001
    """From each DECIDE_REQUEST on the air (after record `since`) to the next SAMPLE_REPLY, seconds."""
    times, asked = [], None
    for record in bench.air.records()[since:]:
        payload = record.packet.payload
        if len(payload) <= auth.OFF_TYPE:
            continue
        if payload[auth.OFF_TYPE] == auth.DECIDE_REQUEST:
            asked = record.start_ns
        elif payload[auth.OFF_TYPE] == auth.SAMPLE_REPLY and asked is not None:
            times.append((record.start_ns - asked) / 1e9)
            asked = None
    return times


def test_every_frame_is_decided_by_its_hold(rig, board) -> None:  # noqa: ANN001
    bench, client = rig
    ref = Reference.of(board)
    hold_s = ref.design.frame_hold_s()
    latest_s = hold_s + 2 * board.radio.reply_timeout_ms / 1000
    for pose in seeded_poses(board, POSES, SEED):
        bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
        since, start = len(bench.air.records()), bench.now
        fix = locate(client, board, trace=True)
        check_whole_fix(ref, pose, fix, bench.now - start)
        times = decision_times_s(bench, since)
        assert len(times) == fix.frame_count, f"{len(times)} decisions for {fix.frame_count} search frames"
        assert max(times) <= latest_s, f"{pose}: a decision after {max(times):.3f} s (hold {hold_s:.3f} s)"


def test_frames_that_change_nothing_are_decided_in_a_fraction_of_the_hold(rig, board) -> None:  # noqa: ANN001
    bench, client = rig
    hold_s = Reference.of(board).design.frame_hold_s()
    bench.light.set_pose(OFF_THE_FLOOR, OFF_THE_FLOOR, 0.0)
    since = len(bench.air.records())
    fix = locate(client, board, trace=True)
    assert fix.status == "too-few-sensors", fix.terminal  # nothing seen: no fix
    times = decision_times_s(bench, since)
    assert len(times) == len(fix.frames) > 0
    assert max(times) <= hold_s / 4, (
        f"decisions {[round(t * 1000) for t in times]} ms, hold {hold_s * 1000:.0f} ms")
