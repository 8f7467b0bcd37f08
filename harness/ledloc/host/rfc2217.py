"""A serial device served over TCP with RFC 2217 (Telnet COM port control), on 127.0.0.1 only, so a
tool that wants a network port (pyserial's ``rfc2217://127.0.0.1:PORT``, a remote terminal) reaches
the emulated scanner's pty. The protocol is pyserial's ``serial.rfc2217.PortManager``; one client at
a time, the next one after it has gone. A pty has no modem lines: they are reported as CTS and DSR on,
RI and CD off (a line that is always ready), and the client's RTS, DTR and break are ignored.
"""

from __future__ import annotations

import socket
import threading

import serial
import serial.rfc2217

LOOPBACK = "127.0.0.1"
CHUNK = 4096
POLL_S = 0.05  # how often the threads look whether they should stop


class _PtyLines(serial.Serial):
    """A pty as pyserial sees it, with the modem lines a pty does not have (TIOCMGET and TIOCMBIS fail
    on it): CTS and DSR read on, RI and CD off; setting RTS, DTR or a break does nothing."""

    cts = dsr = True
    ri = cd = False

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    def _update_break_state(self) -> None:
        pass


class _Connection:
    """The socket as PortManager writes to it: write() from both threads, one at a time."""

    def __init__(self, conn: socket.socket):
        self._conn = conn
        self._lock = threading.Lock()

    def write(self, data: bytes) -> None:
        with self._lock:
            self._conn.sendall(data)


class Rfc2217Server:
    """Serve `device` on 127.0.0.1:port (0: a free one; .port says which) until close()."""

    def __init__(self, device: str, port: int = 0):
        self.device = device
        self._listener = socket.create_server((LOOPBACK, port))
        self._listener.settimeout(POLL_S)
        self.port = self._listener.getsockname()[1]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name=f"rfc2217 {device}", daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:  # closed
                return
            with conn:
                self._session(conn)

    def _session(self, conn: socket.socket) -> None:
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.settimeout(POLL_S)
        with _PtyLines(self.device, timeout=POLL_S) as port:
            network = _Connection(conn)
            manager = serial.rfc2217.PortManager(port, network)
            done = threading.Event()

            def to_network() -> None:
                while not done.is_set() and not self._stop.is_set():
                    try:
                        data = port.read(port.in_waiting or 1)
                        if data:
                            network.write(b"".join(manager.escape(data)))
                    except (OSError, serial.SerialException):
                        done.set()

            reader = threading.Thread(target=to_network, daemon=True)
            reader.start()
            try:
                while not done.is_set() and not self._stop.is_set():
                    try:
                        data = conn.recv(CHUNK)
                    except TimeoutError:
                        continue
                    if not data:  # the client has gone
                        break
                    port.write(b"".join(manager.filter(data)))
            except (OSError, serial.SerialException):
                pass
            finally:
                done.set()
                reader.join()

    def close(self) -> None:
        self._stop.set()
        self._listener.close()
        self._thread.join()
