"""A board's UART on the emulated bench as a pyserial port (`EmulatedSerial`).

It has pyserial's `Serial` interface; its timeouts are *simulated* seconds: a read runs the bench
until the bytes are there or the timeout has passed in simulated time, so a slow machine never turns
a pass into a fail. It also answers `serial.serial_for_url("ledloc://<bench id>/<board>")`. An
infinite timeout (None) is refused: every wait on the bench is bounded.
"""

from __future__ import annotations

import re
import sys
from typing import Any

import serial

from ledloc.emu.bench import NS_PER_S, Bench

URL_SCHEME = "ledloc"
_URL = re.compile(rf"^{URL_SCHEME}://(?P<bench>\d+)/(?P<board>[\w-]+)$")

# Let serial.serial_for_url find ledloc.emu.urlhandler.protocol_ledloc.
if "ledloc.emu.urlhandler" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("ledloc.emu.urlhandler")


def port_url(bench: Bench, board: str = "scanner") -> str:
    """The pyserial URL of a board's UART on a bench in this process."""
    bench.index(board)
    return f"{URL_SCHEME}://{bench.id}/{board}"


class EmulatedSerial(serial.SerialBase):
    """A board's UART0 on the emulated bench, with pyserial's Serial interface."""

    def __init__(self, port: str | None = None, *args: Any, bench: Bench | None = None,
                 board: str = "scanner", **kwargs: Any):
        self._bench = bench
        self._board = board
        kwargs.setdefault("timeout", 1.0)
        if bench is not None:
            kwargs.setdefault("baudrate", bench.uart_baud)  # the board file's line rate
        super().__init__(port, *args, **kwargs)
        if bench is not None and port is None:
            self.open()

    # -- pyserial's hooks --------------------------------------------------------------------------
    def open(self) -> None:
        if self._port is not None:
            match = _URL.match(str(self._port))
            if not match:
                raise serial.SerialException(f"not a ledloc URL: {self._port!r} (want ledloc://<bench>/<board>)")
            self._bench = Bench.by_id(int(match["bench"]))
            self._board = match["board"]
        if self._bench is None:
            raise serial.SerialException("EmulatedSerial needs a bench or a ledloc:// URL")
        self._bench.index(self._board)
        self.is_open = True
        self._reconfigure_port()

    def close(self) -> None:
        self.is_open = False

    def _reconfigure_port(self) -> None:
        if self.is_open and self._bench is not None:  # the host end of the line, as a real port sets it
            self._bench.set_uart_line(self._board, self._baudrate, self._bytesize, self._parity)
        if self._timeout is None:
            raise ValueError("an emulated port needs a finite timeout (simulated seconds), not None")

    # -- I/O ---------------------------------------------------------------------------------------
    @property
    def bench(self) -> Bench:
        if not self.is_open or self._bench is None:
            raise serial.PortNotOpenError()
        return self._bench

    def clock(self) -> float:
        """The port's time domain (simulated seconds), for clients that keep their own deadlines."""
        return self.bench.now

    @property
    def in_waiting(self) -> int:
        return self.bench.uart_available(self._board)

    def read(self, size: int = 1) -> bytes:
        bench = self.bench
        if size <= 0:
            return b""
        if bench.uart_available(self._board) < size and self._timeout:
            bench.run_until_uart(self._board, size, self._timeout)
        return bench.uart_read(self._board, size)

    def read_until(self, expected: bytes = serial.LF, size: int | None = None) -> bytes:
        """As pyserial's, but the timeout runs in simulated time for the whole call."""
        bench = self.bench
        deadline_ns = bench.now_ns + round((self._timeout or 0) * NS_PER_S)
        if len(expected) == 1:
            return self._read_through(expected[0], size, deadline_ns)
        line = bytearray()
        while size is None or len(line) < size:
            if not bench.uart_available(self._board):
                remaining = (deadline_ns - bench.now_ns) / NS_PER_S
                if remaining <= 0 or not bench.run_until_uart(self._board, 1, remaining):
                    break
            line += bench.uart_read(self._board, 1)
            if line.endswith(expected):
                break
        return bytes(line)

    def _read_through(self, byte: int, size: int | None, deadline_ns: int) -> bytes:
        """read_until for a one-byte terminator: the bench runs until the terminator is sent (one run a
        line, not one a character); the read returns with every board at the instant the firmware
        wrote it (a board that ran ahead in lockstep stays where it is)."""
        bench, board = self.bench, self._board
        line = bytearray()
        while size is None or len(line) < size:
            room = (size - len(line)) if size is not None else sys.maxsize  # no size: the byte alone
            remaining = (deadline_ns - bench.now_ns) / NS_PER_S
            if bench.uart_find(board, byte)[0] < 0 and bench.uart_available(board) < room and remaining > 0:
                bench.run_until_uart_byte(board, byte, room, remaining)
            at, sent_ns = bench.uart_find(board, byte)
            take = min(room, at + 1 if at >= 0 else bench.uart_available(board))
            if not take:
                break
            line += bench.uart_read(board, take)
            if line[-1] == byte:
                if bench.now_ns < sent_ns:
                    bench.run_until_ns(sent_ns)
                break
        return bytes(line)

    def write(self, data: bytes) -> int:
        data = bytes(data)
        self.bench.uart_write(self._board, data)
        return len(data)

    def flush(self) -> None:
        """Wait until the board has taken every byte written, bounded by four times their line time."""
        bench = self.bench
        pending = bench.uart_host_pending(self._board)
        deadline_ns = bench.now_ns + round((4 * pending * bench.uart_char_time() + 0.001) * NS_PER_S)
        while bench.uart_host_pending(self._board) and bench.now_ns < deadline_ns:
            bench.run_until_ns(min(deadline_ns, bench.now_ns + round(bench.uart_char_time() * NS_PER_S)))
        if bench.uart_host_pending(self._board):
            raise serial.SerialTimeoutException(
                f"board '{self._board}' did not take {bench.uart_host_pending(self._board)} pending bytes "
                "(its receiver is off or its firmware stopped reading)")

    def reset_input_buffer(self) -> None:
        while self.bench.uart_read(self._board):
            pass

    def reset_output_buffer(self) -> None:
        self.bench.uart_discard_host_pending(self._board)

    @property
    def out_waiting(self) -> int:
        return self.bench.uart_host_pending(self._board)
