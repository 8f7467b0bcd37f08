"""The TRACK reply (docs/host-protocol.md "TRACK") parsed from canned lines, without an emulator: the
cold fix's lines, the TRK lines, the terminal line, and every malformed line refused by name.

Oracles: the host protocol's words (the spec the firmware answers to), the board file's radio and
frame-hold figures for the wait, and a scripted port's own clock (tests.harness.test_client.FakePort).
"""

from __future__ import annotations

import pytest

from ledloc.board.description import Board
from ledloc.host.client import ProtocolError, Reply, ReplyTimeout, ScannerClient
from ledloc.host.locate import DEFAULT_STRATEGY, answer_budget_s
from ledloc.host.track import lines_max, parse_track, track, track_budget_s
from ledloc.reference.optics import Model
from tests.harness.test_client import FakePort, line

SNS = [f"SNS i={k} st=found led=8,{k + 4} n=1 x={k + 4}.000 y=8.000" for k in range(8)]
FIX_LINE = ("FIX x=7.313 y=8.563 th=31.74 est=rigid-fit res=0.208 frames=16 checks=FF,00 faults=00 "
            "retries=0 t_us=3805600 strat=gray pt=centroid used=FF hold_us=195000 show_us=3553232 "
            "radio_us=235600 recal=0")
TRK_FIX = "TRK st=fix x=7.320 y=8.570 th=31.80 used=FF plane=0 age_us=12000"
TRK_CHECK = "TRK st=check x=7.400 y=8.600 th=32.00 used=7F plane=3 age_us=9000"
TRK_WARM = "TRK st=warm x=7.450 y=8.610 th=32.10 used=00 plane=1 age_us=8000"
TRK_LOST = "TRK st=lost x=7.500 y=8.620 th=32.20 used=00 plane=2 age_us=8000"


def reply(*lines: str) -> Reply:
    return Reply("TRACK 3", lines)


def test_a_cold_fix_then_three_lines() -> None:
    result = parse_track(reply(*SNS, FIX_LINE, TRK_FIX, TRK_CHECK, TRK_WARM, "OK TRACK n=3 lost=0"), 3)
    assert result.ok and (result.n, result.lost) == (3, 0)
    first, second, third = result.lines
    assert (first.status, first.x, first.y, first.heading_deg) == ("fix", 7.32, 8.57, 31.8)
    assert (first.used, first.plane, first.age_us) == (0xFF, 0, 12000)
    assert (second.used, second.plane, second.age_us) == (0x7F, 3, 9000)
    assert first.cold_fix is not None and first.cold_fix.x == 7.313 and first.cold_fix.scan_us == 3805600
    assert len(first.cold_fix.sensors) == 8
    assert second.cold_fix is None and third.cold_fix is None
    assert [ln.measured for ln in result.lines] == [True, True, False]
    assert [ln.line_index for ln in result.lines] == [9, 10, 11], "each line's place in the reply"
    assert result.cold_fixes == (first.cold_fix,)


def test_a_lost_line_is_followed_by_a_cold_fix() -> None:
    result = parse_track(reply(TRK_FIX, TRK_LOST, *SNS, FIX_LINE, TRK_FIX, "OK TRACK n=3 lost=1"))
    assert [ln.status for ln in result.lines] == ["fix", "lost", "fix"]
    assert result.lost == 1 and len(result.cold_fixes) == 1
    assert result.lines[0].cold_fix is None, "the robot had its track from an earlier TRACK"
    assert result.lines[2].cold_fix is result.cold_fixes[0]


def test_a_failed_cold_fix_ends_the_command_with_its_err() -> None:
    result = parse_track(reply(TRK_LOST, *SNS[:2], "ERR NOFIX too-few-sensors"))
    assert not result.ok and result.status == "NOFIX too-few-sensors"
    assert [ln.status for ln in result.lines] == ["lost"]
    assert result.cold_fixes[-1].status == "too-few-sensors" and len(result.cold_fixes[-1].sensors) == 2
    assert result.n is None


def test_a_radio_failure_keeps_the_lines_before_it() -> None:
    result = parse_track(reply(TRK_FIX, TRK_CHECK, "ERR RADIO no-reply"))
    assert result.status == "RADIO no-reply" and len(result.lines) == 2 and not result.cold_fixes


@pytest.mark.parametrize("lines, named", [
    ((TRK_FIX.replace(" plane=0", ""), "OK TRACK n=1 lost=0"), "want exactly"),
    ((TRK_FIX + " extra=1", "OK TRACK n=1 lost=0"), "want exactly"),
    ((TRK_FIX + " stray", "OK TRACK n=1 lost=0"), "want exactly"),
    ((TRK_FIX.replace("st=fix", "st=good"), "OK TRACK n=1 lost=0"), "st not one of"),
    ((TRK_FIX.replace("th=31.80", "th=360.00"), "OK TRACK n=1 lost=0"), "th outside"),
    ((TRK_FIX.replace("th=31.80", "th=-0.50"), "OK TRACK n=1 lost=0"), "th outside"),
    ((TRK_FIX.replace("used=FF", "used=F"), "OK TRACK n=1 lost=0"), "used not two hex digits"),
    ((TRK_FIX.replace("used=FF", "used=GG"), "OK TRACK n=1 lost=0"), "malformed TRK line"),
    ((TRK_FIX.replace("age_us=12000", "age_us=-1"), "OK TRACK n=1 lost=0"), "age_us outside"),
    ((TRK_FIX.replace("age_us=12000", "age_us=4294967296"), "OK TRACK n=1 lost=0"), "age_us outside"),
    ((TRK_FIX.replace("plane=0", "plane=-1"), "OK TRACK n=1 lost=0"), "plane negative"),
    ((TRK_FIX.replace("x=7.320", "x=nan"), "OK TRACK n=1 lost=0"), "not finite"),
    ((TRK_FIX.replace("x=7.320", "x=seven"), "OK TRACK n=1 lost=0"), "malformed TRK line"),
    (("HELLO there", TRK_FIX, "OK TRACK n=1 lost=0"), "HELLO"),
    ((*SNS, TRK_FIX, "OK TRACK n=1 lost=0"), "without their FIX line"),
    ((TRK_FIX, *SNS, "OK TRACK n=1 lost=0"), "without their FIX line"),
    ((TRK_FIX, "OK TRACK n=2 lost=0"), "disagrees"),
    ((TRK_LOST, *SNS, FIX_LINE, TRK_FIX, "OK TRACK n=2 lost=0"), "disagrees"),
    ((TRK_LOST, TRK_FIX, "OK TRACK n=2 lost=1"), "without a cold fix"),
    ((TRK_FIX, "OK TRACK n=1"), "malformed OK TRACK"),
    ((TRK_FIX, "OK LOC n=1 lost=0"), "malformed OK TRACK"),
    ((*SNS, FIX_LINE.replace(" t_us=3805600", ""), TRK_FIX, "OK TRACK n=1 lost=0"), "t_us"),
])
def test_a_malformed_reply_is_refused_naming_the_line(lines: tuple[str, ...], named: str) -> None:
    with pytest.raises(ProtocolError, match=named.replace("(", r"\(")):
        parse_track(reply(*lines))


def test_an_ok_reply_with_other_than_the_lines_asked_for_is_refused() -> None:
    with pytest.raises(ProtocolError, match="TRACK 2 answered 1"):
        parse_track(reply(TRK_FIX, "OK TRACK n=1 lost=0"), requested=2)


def test_the_budget_allows_a_cold_fix_before_every_line_and_after_the_last(board: Board) -> None:
    """Each line more adds at least a frame hold and a whole cold fix's bound; one line's budget holds
    two cold fixes (one before it, one after it if it is lost)."""
    hold = Model.from_board(board).frame_hold_s()
    fix_s = answer_budget_s(board, DEFAULT_STRATEGY, hold)
    assert track_budget_s(board, 1, hold) >= 2 * fix_s + hold
    for n in (2, 5, 20):
        step = track_budget_s(board, n, hold) - track_budget_s(board, n - 1, hold)
        assert step >= fix_s + hold + board.radio.request_attempts * board.radio.reply_timeout_ms / 1000


@pytest.mark.parametrize("late", [False, True], ids=["within", "after"])
def test_track_waits_its_budget_and_no_longer(board: Board, late: bool) -> None:
    """A scripted scanner whose terminal line comes just within the budget, or just after it (plus
    the lines' time on the wire, none on this port): taken, or ReplyTimeout."""
    hold = Model.from_board(board).frame_hold_s()
    budget = track_budget_s(board, 2, hold)
    at = budget + (1e-3 if late else -1e-3)
    port = FakePort([(0.1, line(TRK_FIX)), (0.2, line(TRK_CHECK)), (at, line("OK TRACK n=2 lost=0"))])
    client = ScannerClient(port)
    if late:
        with pytest.raises(ReplyTimeout):
            track(client, board, 2, hold)
    else:
        assert track(client, board, 2, hold).n == 2
    assert port.writes[0].startswith(b"TRACK 2*")


@pytest.mark.parametrize("n", [0, -1, "max+1"])
def test_track_refuses_a_count_outside_the_firmwares_range_before_sending(board: Board, n: int | str) -> None:
    port = FakePort()
    count = lines_max() + 1 if n == "max+1" else n
    with pytest.raises(ValueError, match="TRACK_LINES_MAX"):
        track(ScannerClient(port), board, count)  # type: ignore[arg-type]
    assert port.writes == []
