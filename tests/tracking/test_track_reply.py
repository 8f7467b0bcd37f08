"""The TRACK reply (docs/host-protocol.md "TRACK") parsed from canned lines, without an emulator: the TRK
lines, the terminal line, and every malformed reply refused by name; the wait TRACK is given.

Oracles: the host protocol's words (the spec the firmware answers to), the board file's radio, drive
and frame-hold figures for the wait, and a scripted port's own clock (tests.harness.test_client.FakePort).
"""

from __future__ import annotations

import pytest

from ledloc.board.description import Board
from ledloc.host.client import ProtocolError, Reply, ReplyTimeout, ScannerClient
from ledloc.host.track import LINES_MAX, PLANES, parse_track, track, track_budget_s
from ledloc.reference.optics import Model
from tests.harness.test_client import FakePort, line

TRK_FIX = "TRK st=fix x=7.320 y=8.570 th=31.80 used=FF lit=5A plane=0 age_us=12000"
TRK_CHECK = "TRK st=check x=7.400 y=8.600 th=32.00 used=00 lit=0F plane=8 age_us=9000"
TRK_WARM = "TRK st=warm x=7.450 y=8.610 th=32.10 used=00 lit=F0 plane=1 age_us=8000"
TRK_LOST = "TRK st=lost x=7.500 y=8.620 th=32.20 used=3C lit=00 plane=9 age_us=8000"


def reply(*lines: str) -> Reply:
    return Reply("TRACK 3", lines)


def test_three_lines_and_ok() -> None:
    result = parse_track(reply(TRK_WARM, TRK_FIX, TRK_CHECK, "OK TRACK n=3"), 3)
    assert result.ok and not result.needs_fix
    warm, fix, check = result.lines
    assert (fix.status, fix.x, fix.y, fix.heading_deg) == ("fix", 7.32, 8.57, 31.8)
    assert (fix.used, fix.plane, fix.age_us) == (0xFF, 0, 12000)
    assert (check.used, check.plane, check.age_us) == (0, 8, 9000)
    assert [ln.measured for ln in result.lines] == [False, True, True]
    assert [ln.line_index for ln in result.lines] == [0, 1, 2], "each line's place in the reply"


def test_a_lost_line_ends_the_command_and_the_host_fixes_again() -> None:
    result = parse_track(reply(TRK_WARM, TRK_LOST, "ERR TRACK lost"))
    assert not result.ok and result.status == "TRACK lost" and result.needs_fix
    assert [ln.status for ln in result.lines] == ["warm", "lost"] and result.lines[1].used == 0x3C


def test_no_track_comes_before_any_frame() -> None:
    result = parse_track(reply("ERR TRACK no-track"))
    assert result.status == "TRACK no-track" and result.needs_fix and result.lines == ()


def test_a_radio_failure_keeps_the_lines_before_it() -> None:
    result = parse_track(reply(TRK_FIX, TRK_CHECK, "ERR RADIO no-reply"))
    assert result.status == "RADIO no-reply" and len(result.lines) == 2 and not result.needs_fix


@pytest.mark.parametrize("lines, named", [
    ((TRK_FIX.replace(" plane=0", ""), "OK TRACK n=1"), "want exactly"),
    ((TRK_FIX + " extra=1", "OK TRACK n=1"), "want exactly"),
    ((TRK_FIX + " stray", "OK TRACK n=1"), "want exactly"),
    ((TRK_FIX.replace("st=fix", "st=good"), "OK TRACK n=1"), "st not one of"),
    ((TRK_FIX.replace("th=31.80", "th=360.00"), "OK TRACK n=1"), "th outside"),
    ((TRK_FIX.replace("th=31.80", "th=-0.50"), "OK TRACK n=1"), "th outside"),
    ((TRK_FIX.replace("used=FF", "used=F"), "OK TRACK n=1"), "used not two hex digits"),
    ((TRK_FIX.replace("used=FF", "used=GG"), "OK TRACK n=1"), "malformed TRK line"),
    ((TRK_FIX.replace("lit=5A", "lit=5"), "OK TRACK n=1"), "lit not two hex digits"),
    ((TRK_FIX.replace(" lit=5A", ""), "OK TRACK n=1"), "malformed TRK line"),
    ((TRK_FIX.replace("age_us=12000", "age_us=-1"), "OK TRACK n=1"), "age_us outside"),
    ((TRK_FIX.replace("age_us=12000", "age_us=4294967296"), "OK TRACK n=1"), "age_us outside"),
    ((TRK_FIX.replace("plane=0", f"plane={PLANES}"), "OK TRACK n=1"), "plane outside"),
    ((TRK_FIX.replace("x=7.320", "x=nan"), "OK TRACK n=1"), "not finite"),
    ((TRK_FIX.replace("x=7.320", "x=seven"), "OK TRACK n=1"), "malformed TRK line"),
    (("SNS i=0 st=none", TRK_FIX, "OK TRACK n=1"), "not TRK"),
    ((TRK_FIX, "OK TRACK n=2"), "disagrees"),
    ((TRK_FIX, "OK TRACK"), "malformed OK TRACK"),
    ((TRK_FIX, "OK TRACK n=1 lost=0"), "malformed OK TRACK"),
    ((TRK_FIX, "OK LOC n=1"), "malformed OK TRACK"),
    ((TRK_LOST, "OK TRACK n=1"), "after a lost line"),
    ((TRK_LOST, TRK_FIX, "ERR TRACK lost"), "a line after a lost one"),
    ((TRK_FIX, "ERR TRACK lost"), "go together"),
    ((TRK_LOST, "ERR RADIO no-reply"), "go together"),
    ((TRK_WARM, "ERR TRACK no-track"), "before any frame"),
])
def test_a_malformed_reply_is_refused_naming_the_line(lines: tuple[str, ...], named: str) -> None:
    with pytest.raises(ProtocolError, match=named):
        parse_track(reply(*lines))


def test_an_ok_reply_with_other_than_the_lines_asked_for_is_refused() -> None:
    with pytest.raises(ProtocolError, match="TRACK 2 answered 1"):
        parse_track(reply(TRK_FIX, "OK TRACK n=1"), requested=2)


def test_each_line_more_allows_a_hold_its_keepalives_and_its_exchange(board: Board) -> None:
    """A line: a refresh, the hold, a SAMPLE every half silence timeout of the hold and the TRACK_STEP,
    each exchange at the radio's full budget (board file [radio], [robot.drive])."""
    hold = Model.from_board(board).frame_hold_s()
    exchange = board.radio.request_attempts * board.radio.reply_timeout_ms / 1000
    keepalive = board.drive.silence_timeout_ms / 2 / 1000
    per_line = 1 / board.matrix.refresh_hz + hold + (int(hold // keepalive) + 1) * exchange
    for n in (1, 5, 100):
        assert track_budget_s(board, n, hold) - track_budget_s(board, n - 1, hold) >= per_line
    assert track_budget_s(board, 0, hold) >= exchange, "TRACK 0 still asks which plane comes first"


@pytest.mark.parametrize("late", [False, True], ids=["within", "after"])
def test_track_waits_its_budget_and_no_longer(board: Board, late: bool) -> None:
    """A scripted scanner whose terminal line comes just within the budget, or just after it (plus the
    lines' time on the wire: none on this port): taken, or ReplyTimeout."""
    hold = Model.from_board(board).frame_hold_s()
    at = track_budget_s(board, 2, hold) + (1e-3 if late else -1e-3)
    port = FakePort([(0.1, line(TRK_FIX)), (0.2, line(TRK_CHECK)), (at, line("OK TRACK n=2"))])
    client = ScannerClient(port)
    if late:
        with pytest.raises(ReplyTimeout):
            track(client, board, 2, hold)
    else:
        assert len(track(client, board, 2, hold).lines) == 2
    assert port.writes[0].startswith(b"TRACK 2*")


@pytest.mark.parametrize("n", [-1, LINES_MAX + 1])
def test_track_refuses_a_count_outside_the_firmwares_range_before_sending(board: Board, n: int) -> None:
    port = FakePort()
    with pytest.raises(ValueError, match="TRACK_LINES_MAX"):
        track(ScannerClient(port), board, n)
    assert port.writes == []
