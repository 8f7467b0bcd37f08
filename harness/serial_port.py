"""The scanner's UART as a pyserial port: a real one (`open_real_port`) or the emulated one.

A real port whose device goes away while it is open (the USB adapter is unplugged; `ledloc emulate`
serving the pty exits or is killed) fails its next read, write or setting with one `PortGone`
naming it, however the kernel put it.

`EmulatedSerial` has pyserial's `Serial` interface; its timeouts are *simulated* seconds: a read
runs the bench until the bytes are there or the timeout has passed in simulated time, so a slow
machine never turns a pass into a fail. It also answers `serial.serial_for_url("ledloc://<bench
id>/<board>")`. An infinite timeout (None) is refused: every wait on the bench is bounded.
"""

from __future__ import annotations

import errno
import re
import select
import termios
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import serial

from .bench import NS_PER_S, Bench

URL_SCHEME = "ledloc"
_URL = re.compile(rf"^{URL_SCHEME}://(?P<bench>\d+)/(?P<board>[\w-]+)$")

# Let serial.serial_for_url find ledloc.urlhandler.protocol_ledloc.
if "ledloc.urlhandler" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("ledloc.urlhandler")


class PortUnavailable(OSError):
    """A real serial port that cannot be opened (absent, busy or not a serial device) or used."""


class PortGone(PortUnavailable):
    """An open serial port whose device went away: unplugged, or the emulator serving its pty is gone."""


REAL_PORT_READ_TIMEOUT_S = 1.0

# What Linux does when an open tty's device goes (a pty's master is closed, by exit or SIGKILL alike;
# a USB adapter is unplugged): it hangs the open file up. From then on poll reports POLLHUP, read
# returns b"" at once (pyserial: "device reports readiness to read but returned no data"), or EIO
# if it raced the hang-up; write and every ioctl (tcflush, tcsetattr, TIOCINQ) fail with EIO
# (pyserial's SerialException, termios.error, OSError); and the device file is removed.
_HUNG_UP = select.POLLHUP | select.POLLERR


def went_away(port: Any) -> bool:
    """Whether an open pyserial port's device has gone (its file is hung up)."""
    try:
        fd = port.fileno()
    except (OSError, ValueError, AttributeError):  # closed, or not a file (the emulated port)
        return False
    poller = select.poll()
    poller.register(fd, select.POLLIN)
    return any(events & _HUNG_UP for _, events in poller.poll(0))


@contextmanager
def port_errors(port: Any) -> Iterator[None]:
    """Turn whatever a port call raised into one PortGone if the port's device has gone."""
    try:
        yield
    except PortGone:
        raise
    except (OSError, termios.error) as exc:  # serial.SerialException is an OSError
        if went_away(port):
            raise PortGone(f"serial port {port.port} went away (the emulator or device is gone)") \
                from exc
        raise


class RealSerial(serial.Serial):
    """pyserial's Serial whose calls fail with PortGone once the device has gone."""

    def read(self, size: int = 1) -> bytes:  # read_until reads through this
        with port_errors(self):
            return super().read(size)

    def write(self, data: Any) -> int | None:
        with port_errors(self):
            return super().write(data)

    def flush(self) -> None:
        with port_errors(self):
            super().flush()

    @property
    def in_waiting(self) -> int:
        with port_errors(self):
            return super().in_waiting

    def reset_input_buffer(self) -> None:
        with port_errors(self):
            super().reset_input_buffer()

    def reset_output_buffer(self) -> None:
        with port_errors(self):
            super().reset_output_buffer()

    def _reconfigure_port(self, force_update: bool = False) -> None:  # every setting: timeout, baud
        with port_errors(self):
            super()._reconfigure_port(force_update)


def open_real_port(path: str, baudrate: int) -> RealSerial:
    """The real scanner's port, opened exclusively: one another program holds is refused as busy
    rather than shared (two hosts on one UART garble each other's lines)."""
    try:
        return RealSerial(path, baudrate, timeout=REAL_PORT_READ_TIMEOUT_S, exclusive=True)
    except serial.SerialException as exc:
        if exc.errno == errno.EAGAIN:  # pyserial's exclusive lock is taken
            raise PortUnavailable(f"cannot open serial port {path}: busy (another program holds it)") \
                from None
        if exc.errno == errno.ENOENT:
            raise PortUnavailable(f"cannot open serial port {path}: no such device (absent, or the "
                                  "emulator or device serving it is gone)") from None
        raise PortUnavailable(f"cannot open serial port {path}: {exc}") from None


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
