"""`ledloc trace`'s files read back by independent readers: pyvcd's tokenizer for the VCD (plain and
gzip), python-can's ASC and BLF readers for the radio log, with every warning and log record they
give counted as a failure. Oracles: IEEE 1364 §18 (a value change per signal per timestamp), the
ATmega328P datasheet's SPI (§19.4 mode 0: MOSI valid at each rising SCK edge, MSB first; SCK =
F_CPU / SPI_CLOCK_DIVIDER, the divider parsed from the firmware's spi.h), the nRF24L01+ timing (a
packet goes on the air after CE rises: Tstby2a 130 µs plus its air time), and CAN FD's data lengths.
"""

from __future__ import annotations

import gzip
import logging
import re
import subprocess
import sys
import warnings
from bisect import bisect_right
from collections import defaultdict
from pathlib import Path

import can
import pytest
from can.util import dlc2len, len2dlc
from vcd.reader import TokenKind, tokenize

from ledloc.board.description import Board
from ledloc.emu import radio_auth as auth
from ledloc.emu.canbus import ACK_BIT, payload_of
from ledloc.paths import REPO_ROOT

pytestmark = pytest.mark.heavy

TIMEOUT_S = 120
SPI_H = REPO_ROOT / "firmware" / "common" / "spi.h"
NRF24_W_TX_PAYLOAD = 0xA0  # nRF24L01+ Product Specification §8.3.1 Table 20
# nRF24L01+ §6.1.7 Table 16: Tstby2a = 130 µs from CE high to the air; then at most a 32-byte payload
# with preamble, 5 address bytes, PCF and CRC at 1 Mbps (§7.3): 1 + 5 + 32 + 2 bytes + 9 bits < 330 µs.
# With the driver's CE pulse (>= 10 µs) and UART/firmware slack, a packet ends within 1 ms of CE rising.
CE_TO_PACKET_END_NS = 1_000_000
NS_PER_S = 1_000_000_000


def ledloc(*args: str, cwd: Path = REPO_ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=TIMEOUT_S)


def spi_divider() -> int:
    return int(re.search(r"#define SPI_CLOCK_DIVIDER (\d+)", SPI_H.read_text()).group(1))


def read_vcd_independently(path: Path) -> tuple[dict[str, int], dict[str, list[tuple[int, int]]], list[int]]:
    """Widths, per signal the (t, value) changes, and the timestamps, by pyvcd's tokenizer; each
    signal changing twice at one timestamp is a failure."""
    opener = gzip.open if path.name.endswith(".gz") else open
    codes: dict[str, str] = {}
    widths: dict[str, int] = {}
    changes: dict[str, list[tuple[int, int]]] = defaultdict(list)
    times: list[int] = []
    seen: set[str] = set()
    with warnings.catch_warnings(), opener(path, "rb") as f:
        warnings.simplefilter("error")
        for tok in tokenize(f):
            if tok.kind is TokenKind.VAR:
                codes[tok.data.id_code] = tok.data.reference
                widths[tok.data.reference] = tok.data.size
            elif tok.kind is TokenKind.CHANGE_TIME:
                assert not times or tok.data > times[-1], f"time goes back: {times[-1]}, {tok.data}"
                times.append(tok.data)
                seen = set()
            elif tok.kind in (TokenKind.CHANGE_SCALAR, TokenKind.CHANGE_VECTOR):
                name = codes[tok.data.id_code]
                assert name not in seen, f"{name} has two values at #{times[-1]} (a zero-width glitch)"
                seen.add(name)
                value = tok.data.value
                changes[name].append((times[-1], int(value) if isinstance(value, int) else int(value, 2)))
    return widths, changes, times


def read_log(path: Path, caplog: pytest.LogCaptureFixture) -> list[can.Message]:
    """python-can's reader for the log's suffix; any warning or log record from it fails."""
    caplog.clear()
    with warnings.catch_warnings(), caplog.at_level(logging.DEBUG, logger="can"):
        warnings.simplefilter("error")
        with can.LogReader(str(path)) as reader:
            messages = list(reader)
    assert not caplog.records, [r.getMessage() for r in caplog.records]
    return messages


def decode_spi(changes: dict[str, list[tuple[int, int]]],
               role: str) -> tuple[list[int], list[int], list[int]]:
    """Mode 0, MSB first: MOSI and MISO sampled at each rising SCK edge, eight bits a byte; also the
    rising edges' times."""
    rises = [t for t, v in changes[f"{role}_spi_sck"] if v == 1]

    def sampled(name: str) -> list[int]:
        trace = changes[name]
        times = [t for t, _ in trace]
        bits = [trace[bisect_right(times, t) - 1][1] if bisect_right(times, t) else 0 for t in rises]
        return [int("".join(map(str, bits[i:i + 8])), 2) for i in range(0, len(bits) - 7, 8)]

    return sampled(f"{role}_spi_mosi"), sampled(f"{role}_spi_miso"), rises


def collapsed(values: list[int]) -> list[int]:
    """Consecutive repeats as one: what a VCD of the byte vector shows."""
    return [v for i, v in enumerate(values) if i == 0 or values[i - 1] != v]


@pytest.fixture(scope="module")
def whole_trace(board: Board, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, str]:
    out = tmp_path_factory.mktemp("trace")
    vcd, log = out / "fix.vcd", out / "fix.asc"
    done = ledloc("trace", "--board", str(board.path), "--vcd", str(vcd), "--radio-log", str(log))
    assert done.returncode == 0, done.stderr
    return vcd, log, done.stdout


@pytest.fixture(scope="module")
def whole_vcd(whole_trace) -> tuple[dict[str, int], dict[str, list[tuple[int, int]]], list[int]]:
    """The whole trace's VCD as read_vcd_independently reads it, once for the module (a read is ~10 s)."""
    return read_vcd_independently(whole_trace[0])


@pytest.mark.emulator_only
def test_vcd_has_one_value_per_signal_per_timestamp(whole_vcd) -> None:
    widths, changes, times = whole_vcd
    assert widths["bus"] == 8 and len(times) > 1000 and changes["bus"]


@pytest.mark.emulator_only
@pytest.mark.parametrize("role", ["scanner", "robot"])
def test_spi_pins_carry_every_byte_at_the_configured_clock(whole_vcd, board: Board, role: str) -> None:
    """Decoding the pins gives the byte vectors' values (collapsed: the vectors show changes), the
    SCK period within a byte is F_CPU / SPI_CLOCK_DIVIDER, and the scanner sent W_TX_PAYLOAD."""
    _, changes, _ = whole_vcd
    mosi, miso, rises = decode_spi(changes, role)
    assert len(mosi) > 100, f"{role}: {len(mosi)} SPI bytes on the pins"
    assert collapsed(mosi) == [v for _, v in changes[f"{role}_spi_out"]][-len(collapsed(mosi)):]
    assert collapsed(miso) == [v for _, v in changes[f"{role}_spi_in"]][-len(collapsed(miso)):]
    f_cpu = next(c.f_cpu_hz for c in board.controllers if c.role == role)
    period_ns = spi_divider() * NS_PER_S / f_cpu
    periods = [b - a for i in range(0, len(rises) - 8, 8)
               for a, b in zip(rises[i:i + 7], rises[i + 1:i + 8], strict=True)]
    assert periods and all(abs(p - period_ns) <= 1 for p in periods), sorted(set(periods))[:5]
    if role == "scanner":
        assert mosi.count(NRF24_W_TX_PAYLOAD) >= 2, "the scanner loads payloads over SPI"


@pytest.mark.emulator_only
def test_radio_log_reads_back_without_warnings_on_the_vcd_time_base(whole_trace, whole_vcd, caplog) -> None:
    """Every message has a CAN FD data length holding the payload's true length; ACKs are data frames;
    each packet that is not an ACK ends within CE_TO_PACKET_END_NS of a CE rising edge in the VCD (the
    old log started at 0 where the VCD was 0.209 s on)."""
    messages = read_log(whole_trace[1], caplog)
    _, changes, times = whole_vcd
    assert messages and not any(m.is_remote_frame for m in messages)
    lengths = {len(payload_of(m)) for m in messages}
    # an ACK (no payload), a sample request and its reply (docs/radio-protocol.md "Types")
    assert {0, auth.LENGTHS[auth.SAMPLE_REQUEST], auth.LENGTHS[auth.SAMPLE_REPLY]} <= lengths, lengths
    assert all(len(m.data) == dlc2len(len2dlc(len(m.data))) for m in messages)
    ce_rises = sorted(t for name in ("scanner_radio_ce", "robot_radio_ce")
                      for t, v in changes[name] if v == 1)
    for m in messages:
        end_ns = round(m.timestamp * NS_PER_S)
        assert times[0] <= end_ns <= times[-1]
        if not m.arbitration_id >> ACK_BIT & 1:
            before = [t for t in ce_rises if t <= end_ns]
            assert before and end_ns - before[-1] <= CE_TO_PACKET_END_NS, (m, before[-1:])


@pytest.mark.emulator_only
def test_a_window_of_both_files_compressed(board: Board, tmp_path: Path, caplog) -> None:
    vcd, log = tmp_path / "w.vcd.gz", tmp_path / "w.blf"
    done = ledloc("trace", "--board", str(board.path), "--vcd", str(vcd), "--radio-log", str(log),
                  "--from", "1", "--to", "1.5")
    assert done.returncode == 0, done.stderr
    with gzip.open(vcd, "rt") as f:
        assert f.readline().startswith("$comment")
    _, changes, times = read_vcd_independently(vcd)
    assert times[0] == NS_PER_S and times[-1] == 1.5 * NS_PER_S
    assert any(changes["E3"]), "the display refreshes inside the window"
    messages = read_log(log, caplog)
    assert messages and all(1.0 <= m.timestamp <= 1.5 for m in messages)


@pytest.mark.parametrize("args, reason", [
    (["--radio-log", "x.log"], ".asc or .blf"),
    (["--vcd", "x.txt"], ".vcd or .vcd.gz"),
    (["--vcd", "no-such-folder/x.vcd"], "does not exist"),
    (["--radio-log", "no-such-folder/x.asc"], "does not exist"),
    (["--from", "2", "--to", "1"], "--from < --to"),
])
def test_outputs_it_cannot_write_are_usage_errors_before_any_work(tmp_path: Path, args, reason) -> None:
    done = ledloc("trace", *args, cwd=tmp_path)
    assert done.returncode == 2 and reason in done.stderr and not done.stdout, done.stderr
    assert not list(tmp_path.iterdir()), "nothing written"
