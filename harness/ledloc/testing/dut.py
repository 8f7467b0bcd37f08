"""The `dut` fixture's objects (pytest-embedded's convention): each board's UART with
expect(pattern, timeout), in simulated time.

    def test_id(dut):
        dut.scanner.write("ID\\n")
        m = dut.scanner.expect(rb"board=(\\S+)", timeout=0.1)

expect() takes a regular expression (str or bytes, or compiled), expect_exact() a literal; both
return the match (on bytes) and drop the output up to its end, so the next expect looks further on.
"""

from __future__ import annotations

import re

from ledloc.emu.bench import Bench, SimTimeout

DEFAULT_TIMEOUT_S = 1.0
TAIL_BYTES = 200  # of the output shown when an expect times out


class ExpectTimeout(SimTimeout):
    """A pattern did not appear on a board's UART within the simulated timeout."""


class BoardUart:
    def __init__(self, bench: Bench, board: str):
        self.bench = bench
        self.board = board
        self.buffer = b""  # output not yet consumed by an expect

    def write(self, data: str | bytes) -> None:
        self.bench.uart_write(self.board, data.encode() if isinstance(data, str) else data)

    def expect(self, pattern: str | bytes | re.Pattern[bytes],
               timeout: float = DEFAULT_TIMEOUT_S) -> re.Match[bytes]:
        if isinstance(pattern, str):
            pattern = pattern.encode()
        regex = pattern if isinstance(pattern, re.Pattern) else re.compile(pattern)
        deadline = self.bench.now_ns + round(timeout * 1e9)
        while (m := regex.search(self.buffer)) is None:
            remaining = (deadline - self.bench.now_ns) / 1e9
            if remaining <= 0 or not self.bench.run_until_uart(self.board, 1, remaining):
                raise ExpectTimeout(f"{self.board} UART: {regex.pattern!r} did not appear within "
                                    f"{timeout:g} s simulated (until t={self.bench.now:.6f} s); the output "
                                    f"not yet matched ends with {self.buffer[-TAIL_BYTES:]!r}")
            self.buffer += self.bench.uart_read(self.board)
        self.buffer = self.buffer[m.end():]
        return m

    def expect_exact(self, text: str | bytes, timeout: float = DEFAULT_TIMEOUT_S) -> re.Match[bytes]:
        return self.expect(re.escape(text.encode() if isinstance(text, str) else text), timeout)


class Dut:
    """Every board of a bench: dut.scanner, dut.robot (dut["scanner"] alike)."""

    def __init__(self, bench: Bench):
        self.bench = bench
        self.boards = {name: BoardUart(bench, name) for name in bench.boards}

    def __getitem__(self, board: str) -> BoardUart:
        return self.boards[board]

    def __getattr__(self, board: str) -> BoardUart:
        try:
            return self.__dict__["boards"][board]
        except KeyError:
            raise AttributeError(f"no board {board!r} on the bench (boards: "
                                 f"{', '.join(self.__dict__.get('boards', {}))})") from None
