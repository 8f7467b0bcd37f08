"""Host-input fuzz: at least 10 000 generated lines per CI run (100 examples x 100 lines, the ci
profile; the dev profile draws 3x as many) against the emulated scanner — printable commands and
near misses, correctly and wrongly checksummed lines, valid commands with random arguments, overlong
lines and raw binary. Every non-blank line gets exactly one terminal reply, the modelled ones the
right one (test_host_protocol.expected_error); the line counter shows no reset; a fix afterwards is
still right."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ledloc.host.locate import locate
from ledloc.runs.oracle import Reference, accuracy_bound
from ledloc.testing.examples import examples

from .test_host_protocol import LINE_MAX, NOT_A_COMMAND, expected_error, send, stat, with_sum

# the module's bench is shared by many examples (tests/conftest.py)
pytestmark = [pytest.mark.emulator_only, pytest.mark.heavy]

LINES_PER_EXAMPLE = 100
EXAMPLES = 100  # x LINES_PER_EXAMPLE = the 10 000 lines a CI run must send at least
BINARY = st.binary(min_size=1, max_size=LINE_MAX + 20).map(lambda b: bytes(c for c in b if c not in b"\r\n"))
SHOW_ARGS = st.lists(st.one_of(st.integers(-3, 20).map(str), st.sampled_from(["ALL", "NONE", "ROW", "COL",
                                                                               "RECT", "BITS", "x"])),
                     max_size=6).map(lambda words: " ".join(["SHOW", *words]))
VALID = st.sampled_from(["ID", "STAT", "REFRESH", "SHOW NONE", "SHOW ALL", "RADIO"])
LINE = st.one_of(
    NOT_A_COMMAND.map(lambda s: ("printable", s.encode("latin-1"))),
    VALID.map(lambda s: ("valid", s.encode())),
    VALID.map(lambda s: ("valid", with_sum(s).encode())),
    SHOW_ARGS.map(lambda s: ("show", s.encode())),
    st.text(st.sampled_from("ABCDEFGHIJKLMNOPQRSTUVWXYZ *0123456789"), min_size=LINE_MAX + 1,
            max_size=LINE_MAX + 60).map(lambda s: ("overlong", s.encode())),
    BINARY.filter(lambda b: any(c < 0x20 or c > 0x7E for c in b)).map(lambda b: ("binary", b)),
)


def expected(kind: str, data: bytes) -> str | None:
    """The terminal line's start a line must get (None: any single terminal line)."""
    if kind == "binary":
        return "ERR BIN" if len(data) <= LINE_MAX else None  # an overlong binary line may be either
    if kind == "overlong":
        return "ERR LEN"
    if kind == "valid":
        return "OK"
    if kind == "printable":
        code, reason = expected_error(data.decode("latin-1"))
        return f"ERR {code} {reason}"
    return None  # SHOW with random words: OK or ERR ARG, one line either way


def test_every_fuzzed_line_gets_one_terminal_reply_and_nothing_resets(rig, board) -> None:  # noqa: ANN001
    """Then the line counter counts on from before the fuzz (a reset would have zeroed it) and a fix
    is still right. (One test: under pytest-xdist its parts must share the bench.)"""
    bench, scanner = rig
    start = stat(scanner)["lines"]
    answered = 0

    @settings(max_examples=examples(EXAMPLES), deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(batch=st.lists(LINE, min_size=LINES_PER_EXAMPLE, max_size=LINES_PER_EXAMPLE))
    def fuzz(batch: list[tuple[str, bytes]]) -> None:
        nonlocal answered
        for kind, data in batch:
            reply = send(scanner, board, data + b"\n", wire_factor=2.0)
            want = expected(kind, data)
            assert len(reply.lines) == 1, (kind, data[:60], reply.lines)
            assert reply.terminal.startswith(("OK", "ERR")), reply.terminal
            if want is not None:
                assert reply.terminal.startswith(want), (kind, data[:60], reply.terminal, want)
            answered += 1

    fuzz()
    assert answered >= LINES_PER_EXAMPLE * EXAMPLES
    assert stat(scanner)["lines"] - start == answered + 1  # + this STAT
    bench.light.set_pose(6.4, 9.2, 123.0)
    fix = locate(scanner, board)
    assert fix.ok, fix.terminal
    assert math.hypot(fix.x - 6.4, fix.y - 9.2) <= accuracy_bound(Reference.of(board))
