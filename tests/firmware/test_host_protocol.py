"""The scanner's host protocol (docs/host-protocol.md, firmware/common/hostproto.h), end to end.

Only the host's view is used: the `scanner` client and its pyserial-like `scanner_port`. So this suite
runs unchanged against the emulated bench and against a real UNO (--bench=serial --port=...).

Oracles: the protocol rules (line syntax, NMEA XOR checksum computed here, error codes, counters),
the board file (revision, matrix size) and the UART line rate (bounds on how long a reply may take).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from functools import reduce
from operator import xor

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ledloc.board import firmware
from ledloc.board.description import Board
from ledloc.host.client import Reply, ScannerClient
from ledloc.testing.examples import examples

LINE_MAX = 96            # bytes before "\n" ("\r" excluded), checksum included
PRINTABLE = (0x20, 0x7E)  # the only bytes a line may contain
COMMANDS_C = "firmware/scanner/commands.c"
COMMANDS = ("ID", "STAT")  # the argument-less commands, whose every line this suite can predict
# Every command the scanner knows (its dispatch table): the others' arguments are not modelled here.
ARGUMENT_COMMANDS = tuple(name for name in re.findall(r'\{ "([A-Z]+)", \w+ \}', firmware.source(COMMANDS_C))
                          if name not in COMMANDS)
BITS_PER_CHAR = 10       # 8N1: start bit, 8 data bits, stop bit
SEMVER = re.compile(r"\d+\.\d+\.\d+")
WIRE_LINE = re.compile(rb"(?P<text>[\x20-\x7e]*)\*(?P<hh>[0-9A-F]{2})\r\n")

pytestmark = pytest.mark.kill_subset


# ------------------------------------------------------------------------------------ helpers


def nmea(text: str | bytes) -> int:
    """The checksum as docs/architecture.md defines it: XOR of every byte before the '*'."""
    data = text.encode("latin-1") if isinstance(text, str) else text
    return reduce(xor, data, 0)


def with_sum(text: str, case: str = "X") -> str:
    """``text*HH`` with HH in the given hex case ("X" upper, "x" lower)."""
    return f"{text}*{nmea(text):02{case}}"


def reply_timeout(board: Board, sent: bytes, wire_factor: float = 1.0) -> float:
    """How long a reply may take: the input's own time on the wire (back to back at the board's baud
    rate, times wire_factor) plus the board's reply budget."""
    wire = len(sent) * BITS_PER_CHAR / board.scanner.uart_baud
    return wire * wire_factor + board.timing.host_reply_budget_ms / 1000


def send(scanner: ScannerClient, board: Board, data: bytes, wire_factor: float = 1.0) -> Reply:
    """Write raw bytes and collect the reply up to its terminal OK/ERR line."""
    scanner.port.write(data)
    return scanner.read_reply(repr(data[:40]), reply_timeout(board, data, wire_factor))


def fields_of(terminal: str) -> dict[str, str]:
    words = terminal.split(" ")[2:]
    assert all("=" in w for w in words), terminal
    return dict(w.split("=", 1) for w in words)


def assert_id_reply(reply: Reply, board: Board) -> None:
    """One line, ``OK ID fw=<semver> board=<revision> grid=<rows>x<cols>``, from the board file."""
    assert len(reply.lines) == 1, reply.lines
    assert reply.terminal.split(" ")[:2] == ["OK", "ID"], reply.terminal
    fields = fields_of(reply.terminal)
    assert SEMVER.fullmatch(fields["fw"]), fields
    assert fields["board"] == board.revision
    assert fields["grid"] == f"{board.matrix.rows}x{board.matrix.cols}"


def assert_still_answers_id(scanner: ScannerClient, board: Board) -> None:
    """The next command after anything gets the right answer and nothing left over from before."""
    assert_id_reply(scanner.command("ID"), board)


def stat(scanner: ScannerClient) -> dict[str, int]:
    reply = scanner.command("STAT")
    assert len(reply.lines) == 1 and reply.terminal.split(" ")[:2] == ["OK", "STAT"], reply.lines
    counters = {k: int(v) for k, v in fields_of(reply.terminal).items()}
    assert {"lines", "errors", "resets"} <= counters.keys(), counters
    return counters


def expected_error(line: str) -> tuple[str, str] | None:
    """A model of the rules for one printable line: the (code, reason) it must get, or None if it is a
    valid command, ignored, or a command with arguments (not modelled). Checked in the protocol's
    order: length, checksum, command, arguments."""
    if len(line) > LINE_MAX:
        return "LEN", "line-too-long"
    text, mark, digits = line.partition("*")
    if mark:
        if not re.fullmatch(r"[0-9A-Fa-f]{2}", digits):
            return "CHK", "malformed-checksum"
        if int(digits, 16) != nmea(text):
            return "CHK", "bad-checksum"
    tokens = [t for t in text.split(" ") if t]
    if not tokens:
        return None if not mark else ("CMD", "unknown-command")  # a checksummed empty line is a command
    if tokens[0] in ARGUMENT_COMMANDS:
        return None
    if tokens[0] not in COMMANDS:
        return "CMD", "unknown-command"
    if len(tokens) > 1:
        return "ARG", "too-many-arguments"
    return None


# ------------------------------------------------------------------------------------ replies


def test_id_reports_the_board_file(scanner: ScannerClient, board: Board) -> None:
    assert_id_reply(scanner.command("ID"), board)


@pytest.mark.parametrize("command", ["ID", "STAT", "NOSUCH"])
def test_reply_lines_carry_an_upper_case_xor_checksum_and_crlf(scanner_port, scanner: ScannerClient,
                                                               board: Board, command: str) -> None:
    sent = f"{command}\n".encode()
    scanner_port.write(sent)
    scanner_port.timeout = reply_timeout(board, sent)
    raw = scanner_port.read_until(b"\n")
    match = WIRE_LINE.fullmatch(raw)
    assert match, raw
    assert int(match["hh"], 16) == nmea(match["text"])
    assert match["text"].split(b" ")[0] in (b"OK", b"ERR")


# ------------------------------------------------------------------------------------ accepted lines

ENCODINGS: dict[str, Callable[[str], str]] = {
    "plain": lambda t: f"{t}\n",
    "checksum": lambda t: f"{with_sum(t)}\n",
    "lower-case-checksum": lambda t: f"{with_sum(t, 'x')}\n",
    "crlf": lambda t: f"{t}\r\n",
    "checksum-crlf": lambda t: f"{with_sum(t)}\r\n",
    "leading-space": lambda t: f" {t}\n",
    "trailing-space": lambda t: f"{t} \n",
    "many-spaces": lambda t: f"    {t}     \n",
    "spaces-checksum": lambda t: f"{with_sum(f'  {t}   ')}\n",
    "longest-line": lambda t: f"{t.ljust(LINE_MAX)}\n",
    "longest-line-checksum-crlf": lambda t: f"{with_sum(t.ljust(LINE_MAX - 3))}\r\n",
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("encoding", ENCODINGS.values(), ids=ENCODINGS.keys())
def test_well_formed_lines_are_accepted(scanner: ScannerClient, board: Board, command: str,
                                        encoding: Callable[[str], str]) -> None:
    line = encoding(command)
    assert len(line.rstrip("\r\n")) <= LINE_MAX
    reply = send(scanner, board, line.encode())
    assert len(reply.lines) == 1 and reply.terminal.split(" ")[:2] == ["OK", command], reply.lines
    if command == "ID":
        assert_id_reply(reply, board)


@pytest.mark.parametrize("checksummed", [True, False])
def test_the_client_command_path_is_accepted(scanner: ScannerClient, board: Board, checksummed: bool) -> None:
    assert_id_reply(scanner.command("ID", checksummed=checksummed), board)


# ------------------------------------------------------------------------------------ refused lines

ID_SUM = nmea("ID")
BAD_LINES: dict[str, tuple[bytes, str, str]] = {
    # wrong checksum
    "checksum-off-by-one": (f"ID*{ID_SUM ^ 1:02X}\n".encode(), "CHK", "bad-checksum"),
    "checksum-of-another-command": (f"ID*{nmea('STAT'):02X}\n".encode(), "CHK", "bad-checksum"),
    "checksum-without-the-space": (f"ID *{ID_SUM:02X}\n".encode(), "CHK", "bad-checksum"),
    # malformed checksum
    "checksum-non-hex": (b"ID*G1\n", "CHK", "malformed-checksum"),
    "checksum-one-digit": (b"ID*1\n", "CHK", "malformed-checksum"),
    "checksum-three-digits": (b"ID*123\n", "CHK", "malformed-checksum"),
    "checksum-empty": (b"ID*\n", "CHK", "malformed-checksum"),
    "checksum-then-space": (f"ID*{ID_SUM:02X} \n".encode(), "CHK", "malformed-checksum"),
    # unknown commands (commands are case-sensitive upper-case tokens)
    "unknown": (b"FROB\n", "CMD", "unknown-command"),
    "lower-case-id": (b"id\n", "CMD", "unknown-command"),
    "mixed-case-id": (b"Id\n", "CMD", "unknown-command"),
    "lower-case-id-checksummed": (f"{with_sum('id')}\n".encode(), "CMD", "unknown-command"),
    "prefix-of-a-command": (b"STA\n", "CMD", "unknown-command"),
    "command-with-suffix": (b"IDX\n", "CMD", "unknown-command"),
    "checksum-only": (f"{with_sum('')}\n".encode(), "CMD", "unknown-command"),
    # arguments
    "id-with-argument": (b"ID X\n", "ARG", "too-many-arguments"),
    "stat-with-argument": (f"{with_sum('STAT 1')}\n".encode(), "ARG", "too-many-arguments"),
    # too long: more than LINE_MAX bytes before "\n", whatever they are
    "one-byte-too-long": (f"{'ID'.ljust(LINE_MAX + 1)}\n".encode(), "LEN", "line-too-long"),
    "too-long-with-valid-checksum": (f"{with_sum('ID'.ljust(LINE_MAX - 2))}\n".encode(), "LEN",
                                     "line-too-long"),
    "2000-bytes": (b"A" * 2000 + b"\n", "LEN", "line-too-long"),
    "2000-bytes-crlf": (b"ID " * 666 + b"ID\r\n", "LEN", "line-too-long"),
    "too-long-binary": (b"\x00\xff" * LINE_MAX + b"\n", "LEN", "line-too-long"),
    # binary bytes
    "nul": (b"I\x00D\n", "BIN", "binary-input"),
    "del": (b"ID\x7f\n", "BIN", "binary-input"),
    "0xff": (b"\xffID\n", "BIN", "binary-input"),
    "0x80": (b"ID\x80\n", "BIN", "binary-input"),
    "tab": (b"ID\tX\n", "BIN", "binary-input"),
    "escape-sequence": (b"\x1b[A\n", "BIN", "binary-input"),
    "ctrl-c": (b"\x03\n", "BIN", "binary-input"),
    "lone-cr-inside": (b"I\rD\n", "BIN", "binary-input"),
    "cr-cr-lf": (b"ID\r\r\n", "BIN", "binary-input"),
    "binary-with-valid-checksum": (b"ID\x01*%02X\n" % nmea(b"ID\x01"), "BIN", "binary-input"),
}


@pytest.mark.parametrize(("data", "code", "reason"), BAD_LINES.values(), ids=BAD_LINES.keys())
def test_bad_lines_get_one_error_and_the_scanner_keeps_working(scanner: ScannerClient, board: Board,
                                                               data: bytes, code: str, reason: str) -> None:
    # The timing of long lines is test_a_long_line_is_refused_within_its_wire_time_and_the_budget's.
    reply = send(scanner, board, data, wire_factor=2)
    assert reply.lines == (f"ERR {code} {reason}",)
    # The next reply is ID's own: nothing else was queued after the error line.
    assert_still_answers_id(scanner, board)


@pytest.mark.parametrize("length", [LINE_MAX + 1, 500, 2000])
def test_a_long_line_is_refused_within_its_wire_time_and_the_budget(scanner: ScannerClient, board: Board,
                                                                    length: int) -> None:
    """The scanner can only know a line is over when its "\n" has arrived: at the host's line rate that
    is the line's wire time, and the reply budget runs from there. A board that reads its UART slower
    than the line delivers falls behind by the difference."""
    reply = send(scanner, board, b"A" * length + b"\n")
    assert reply.lines == ("ERR LEN line-too-long",)
    assert_still_answers_id(scanner, board)


IGNORED_LINES = {
    "empty": b"\n",
    "empty-crlf": b"\r\n",
    "spaces": b"   \n",
    "spaces-crlf": b" \r\n",
    "several-empty": b"\n\r\n  \n\n",
}


@pytest.mark.parametrize("data", IGNORED_LINES.values(), ids=IGNORED_LINES.keys())
def test_empty_and_blank_lines_get_no_reply(scanner: ScannerClient, board: Board, data: bytes) -> None:
    """No reply can only be shown by what comes next: the first line after them is ID's reply."""
    assert_id_reply(send(scanner, board, data + b"ID\n"), board)


# ------------------------------------------------------------------------------------ counters

# (line, verdict): "ok" and "err" lines are counted in `lines`, "err" also in `errors`; "ignored"
# lines are in neither.
MIXES: dict[str, list[tuple[bytes, str]]] = {
    "nothing": [],
    "good": [(b"ID\n", "ok"), (f"{with_sum('ID')}\r\n".encode(), "ok"), (b"STAT\n", "ok")],
    "bad": [(b"FROB\n", "err"), (b"ID*00\n", "err"), (b"I\x00D\n", "err"), (b"A" * 200 + b"\n", "err")],
    "ignored": [(b"\n", "ignored"), (b"   \r\n", "ignored")],
    "mixed": [(b"ID\n", "ok"), (b"\n", "ignored"), (b"id\n", "err"), (b"ID*G1\n", "err"),
              (b"  ID  \n", "ok"), (b"ID X\n", "err"), (b"  \n", "ignored"), (b"STAT\r\n", "ok")],
}


@pytest.mark.parametrize("mix", MIXES.values(), ids=MIXES.keys())
def test_stat_counts_lines_and_errors(scanner: ScannerClient, board: Board,
                                      mix: list[tuple[bytes, str]]) -> None:
    before = stat(scanner)
    for data, verdict in mix:
        if verdict == "ignored":
            scanner.port.write(data)
            continue
        reply = send(scanner, board, data)
        assert reply.ok == (verdict == "ok"), (data, reply.lines)
    after = stat(scanner)
    counted = sum(verdict != "ignored" for _, verdict in mix)
    errors = sum(verdict == "err" for _, verdict in mix)
    assert after["lines"] - before["lines"] == counted + 1  # + the second STAT itself
    assert after["errors"] - before["errors"] == errors
    assert after["resets"] == before["resets"]


# ------------------------------------------------------------------------------------ property

PRINTABLE_TEXT = st.text(st.characters(min_codepoint=PRINTABLE[0], max_codepoint=PRINTABLE[1]),
                         max_size=LINE_MAX + 20)
NEAR_MISSES = st.lists(st.sampled_from(["ID", "STAT", "id", "I", "S", "*", "0D", "12", " ", "  ", "X"]),
                       max_size=8).map("".join)
NOT_A_COMMAND = st.one_of(
    PRINTABLE_TEXT,
    NEAR_MISSES,
    PRINTABLE_TEXT.map(with_sum),  # correctly checksummed, so the error is in the command itself
    NEAR_MISSES.map(with_sum),
).filter(lambda line: expected_error(line) is not None)


@settings(max_examples=examples(40), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(line=NOT_A_COMMAND)
def test_any_printable_line_that_is_not_a_command_gets_one_error(scanner: ScannerClient, board: Board,
                                                                 line: str) -> None:
    expected = expected_error(line)
    assert expected is not None
    reply = send(scanner, board, f"{line}\n".encode())
    assert reply.lines == ("ERR {} {}".format(*expected),)
    assert_still_answers_id(scanner, board)
