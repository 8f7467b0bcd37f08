"""The emulated bench: both boards' firmware under simavr in one simulated clock.

Every call that runs the emulator is bounded in simulated time, and fails with an exception that
says which board, where and why. Times are simulated seconds (float) or nanoseconds (int, `_ns`).
"""

from __future__ import annotations

import ctypes
import heapq
import itertools
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol
from weakref import WeakValueDictionary

from ledloc.board import firmware
from ledloc.board.mcu import load_mcu

from . import capi as emu
from . import stackpeak

if TYPE_CHECKING:
    from ledloc.board.description import Board
    from ledloc.emu.air import Air
    from ledloc.emu.light import Light

NS_PER_S = 1_000_000_000


class RunHooks(Protocol):
    """A subsystem called around every run of the emulator (ledloc.emu.air.Air)."""

    def before_run(self) -> None: ...
    def after_run(self) -> None: ...

MATRIX_BITMAP_BYTES: int = firmware.facts()["matrix_bitmap_bytes"]  # a bit per LED (matrix.h)
DEFAULT_UART_BAUD: int = firmware.facts()["uart_default_baud"]  # the host line's (uart_bridge.c)


class BenchError(RuntimeError):
    """The bench cannot go on: a board crashed or halted, an ELF was refused, a bench rule was broken."""


class FirmwareMismatch(BenchError):
    """An ELF was built for another MCU, clock, board revision or role than the board file states."""


class BoardCrashed(BenchError):
    """A board crashed (invalid opcode or PC) or halted for good (sleep with interrupts disabled)."""


class StrictModeViolation(BenchError):
    """Strict mode: a chip model was used in a way it does not model (the message says how)."""


class UartMismatch(BenchError):
    """A character crossed a UART line whose ends disagree on the rate or the frame format: a real port
    would read garbage and framing errors (the message gives both ends' settings)."""


class UntaggedImage(UserWarning):
    """An image without (some of) its .mmcu tags was loaded with what the board file and the slot say."""


class SimTimeout(TimeoutError):
    """A bounded wait ran out of simulated time; the message says what was awaited."""


_STATUS_EXCEPTIONS = {
    emu.LLE_ERR_ELF: FirmwareMismatch,
    emu.LLE_ERR_CRASH: BoardCrashed,
    emu.LLE_ERR_HALT: BoardCrashed,
    emu.LLE_ERR_STRICT: StrictModeViolation,
    emu.LLE_ERR_UART: UartMismatch,
}


def to_ns(seconds: float) -> int:
    return round(seconds * NS_PER_S)


@dataclass(frozen=True)
class BoardImage:
    """One board to put on the bench: its ELF and what the board file says it must have been built for."""

    name: str
    elf: Path
    mcu: str
    f_cpu_hz: int
    revision: str | None
    role: str | None
    vcc_mv: int
    avcc_mv: int
    aref_mv: int


@dataclass(order=True)
class TimedAction:
    """Something to do to the bench at a simulated instant (a fault plan's step, ledloc.faults)."""

    t_ns: int
    order: int  # actions due at the same instant run in the order they were scheduled
    what: str = field(compare=False)
    action: Callable[[], None] = field(compare=False)


# Benches alive in this process, by id, so a pyserial URL (ledloc://<id>/<board>) can name one.
_BENCHES: WeakValueDictionary[int, Bench] = WeakValueDictionary()


class Bench:
    """N boards in lockstep. Use as a context manager or call close()."""

    def __init__(self, images: Sequence[BoardImage], seed: int = 0, quantum_ns: int | None = None,
                 strict: bool = True, uart_baud: int | None = None):
        self._lib = emu.library()
        self._handle = self._lib.lle_bench_new(seed)
        if not self._handle:
            raise BenchError("cannot allocate a bench")
        self.seed = seed
        self._lib.lle_bench_set_strict(self._handle, int(strict))
        if quantum_ns is not None:
            self.set_quantum_ns(quantum_ns)
        self.boards: dict[str, int] = {}
        self._images: dict[str, BoardImage] = {}
        self.image_warnings: dict[str, str] = {}  # board -> what was assumed loading its image
        self.uart_baud = uart_baud or DEFAULT_UART_BAUD
        for image in images:
            self._add(image)
            self._check(self._lib.lle_uart_set_baud(self._handle, self.boards[image.name], self.uart_baud))
        self._pace_origin: tuple[ctypes.c_uint64, int] | None = None
        self._actions: list[TimedAction] = []
        self._action_order = itertools.count()
        self._run_hooks: list[RunHooks] = []
        # called with (board, "to-board" | "from-board", bytes) on every host write and read of a UART
        self.uart_taps: list[Callable[[str, str, bytes], None]] = []
        self.id = id(self)
        _BENCHES[self.id] = self

    @classmethod
    def for_board(cls, board: Board, images: dict[str, Path], **kwargs: object) -> Bench:
        """A bench with the given role -> ELF images, checked against the board description."""
        roles = {c.role: c for c in board.controllers}
        specs = []
        for role, elf in images.items():
            if role not in roles:
                raise BenchError(f"no slot '{role}' on a {board.revision} bench (slots: {', '.join(roles)})")
            mcu_board = roles[role]
            vcc = mcu_board.vcc_mv
            specs.append(BoardImage(
                name=role, elf=Path(elf), mcu=mcu_board.mcu, f_cpu_hz=mcu_board.f_cpu_hz,
                revision=board.revision, role=role, vcc_mv=vcc,
                avcc_mv=getattr(mcu_board, "avcc_mv", vcc), aref_mv=getattr(mcu_board, "aref_mv", vcc),
            ))
        return cls(specs, uart_baud=board.scanner.uart_baud, **kwargs)  # type: ignore[arg-type]

    # -- lifecycle -------------------------------------------------------------------------------
    def close(self) -> None:
        """Free the bench (its boards, parts and ptys), first recording the stacks' high-water marks.
        Closing twice is harmless."""
        if self._handle:
            self._record_stack_peaks()
            self._lib.lle_bench_free(self._handle)
            self._handle = None

    @property
    def _h(self) -> int:
        """The C bench; using a closed bench is an error, not a crash."""
        if not self._handle:
            raise BenchError("the bench is closed")
        return self._handle

    def __enter__(self) -> Bench:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    @staticmethod
    def by_id(bench_id: int) -> Bench:
        """The live bench of this process with this id (``bench.id``, the channel of
        ``can.Bus(interface="ledloc")``)."""
        try:
            return _BENCHES[bench_id]
        except KeyError:
            raise BenchError(f"no bench {bench_id} in this process") from None

    # -- helpers ---------------------------------------------------------------------------------
    def _error(self) -> str:
        return self._lib.lle_bench_error(self._h).decode(errors="replace")

    def _check(self, rc: int) -> int:
        if rc < 0:
            exc = _STATUS_EXCEPTIONS.get(rc, BenchError)
            raise exc(self._error())
        return rc

    def _add(self, image: BoardImage) -> None:
        if not image.elf.is_file():
            raise FirmwareMismatch(
                f"board '{image.name}': ELF {image.elf} does not exist (build the firmware)")
        enc = lambda s: s.encode() if s is not None else None  # noqa: E731
        index = self._check(self._lib.lle_bench_add_board(
            self._h, image.name.encode(), str(image.elf).encode(), image.mcu.encode(), image.f_cpu_hz,
            enc(image.revision), enc(image.role), image.vcc_mv, image.avcc_mv, image.aref_mv,
        ))
        self.boards[image.name] = index
        self._images[image.name] = image
        warning = self._lib.lle_board_warning(self._h, index).decode(errors="replace")
        if warning:
            self.image_warnings[image.name] = warning
            warnings.warn(UntaggedImage(warning), stacklevel=4)

    def _record_stack_peaks(self) -> None:
        """Every board's stack high-water mark into the session's record (ledloc.emu.stackpeak)."""
        for name, image in self._images.items():
            peak = stackpeak.measure(lambda end, name=name: self.stack_peak(name, end),
                                     image.revision or "?", image.role or name, image.elf,
                                     load_mcu(image.mcu).sram_bytes)
            if peak is not None:
                stackpeak.record(peak)

    def stack_peak(self, board: str, static_end: int) -> int:
        """The most stack the board has used since it was loaded, bytes: the lowest SRAM address at or
        above static_end (where its static data ends) that no longer holds the emulator's paint."""
        return self._check(self._lib.lle_board_stack_peak(self._h, self.index(board), static_end))

    def index(self, board: str) -> int:
        """The board's index on the bench ("scanner", "robot"); BenchError naming the boards there."""
        try:
            return self.boards[board]
        except KeyError:
            raise BenchError(f"no board '{board}' on the bench (boards: {', '.join(self.boards)})") from None

    # -- subsystems: modules above this one attach to a bench (Light.attach, Air.attach) -----------
    light: Light  # LED light and the robot's LDRs (ledloc.emu.light), once attached
    air: Air  # the radio medium: packets, fault plan, injection (ledloc.emu.air), once attached

    def attach(self, name: str, subsystem: object) -> None:
        """Make `subsystem` reachable as bench.<name>; one with before_run()/after_run() methods is
        called around every run of the emulator (the air's injections and observers)."""
        if name in self.__dict__ or hasattr(type(self), name):
            raise BenchError(f"bench.{name} exists already: a subsystem is attached once")
        setattr(self, name, subsystem)
        if hasattr(subsystem, "before_run") and hasattr(subsystem, "after_run"):
            self._run_hooks.append(subsystem)  # type: ignore[arg-type]

    def __getattr__(self, name: str) -> object:  # only reached for attributes that are not set
        if name in ("light", "air"):
            raise AttributeError(f"no {name} subsystem is attached to this bench: ledloc.emu.{name}"
                                 f".{name.capitalize()}.attach(bench) attaches it (the rig's wiring does)")
        raise AttributeError(f"'Bench' object has no attribute {name!r}")

    # -- time ------------------------------------------------------------------------------------
    @property
    def now_ns(self) -> int:
        """Simulated time since the bench started, ns (the bench's one clock)."""
        return self._lib.lle_bench_now_ns(self._h)

    @property
    def now(self) -> float:
        """Simulated time since the bench started, s."""
        return self.now_ns / NS_PER_S

    @property
    def quantum_ns(self) -> int:
        """The most any board may run ahead of another, ns."""
        return self._lib.lle_bench_quantum_ns(self._h)

    def set_quantum_ns(self, quantum_ns: int) -> None:
        """The most any board may run ahead of another; at most the smallest link latency."""
        self._check(self._lib.lle_bench_set_quantum_ns(self._h, quantum_ns))

    def set_batch_cycles(self, cycles: int) -> None:
        """simavr's instruction batching (run_cycle_limit) for every board; 1 turns it off."""
        self._check(self._lib.lle_bench_set_batch_cycles(self._h, cycles))

    # -- timed actions: every run stops at each one's instant, which then runs ------------------
    def at(self, t_ns: int, action: Callable[[], None], what: str) -> None:
        """Run ``action`` when simulated time reaches t_ns (at the next run, if that has passed);
        ``what`` names it in errors. Every kind of run stops at the instant to let it act."""
        due = TimedAction(max(t_ns, self.now_ns), next(self._action_order), what, action)
        heapq.heappush(self._actions, due)

    def pending_actions(self) -> list[str]:
        """What is still scheduled, soonest first: "<t_ns> <what>"."""
        return [f"{a.t_ns} {a.what}" for a in sorted(self._actions)]

    def _act_due(self) -> None:
        while self._actions and self._actions[0].t_ns <= self.now_ns:
            due = heapq.heappop(self._actions)
            try:
                due.action()
            except BenchError as exc:
                raise BenchError(f"timed action '{due.what}' at {due.t_ns} ns failed: {exc}") from exc

    def _segments(self, t_ns: int) -> Callable[[], int | None]:
        """The end of the next run segment towards t_ns: the sooner of t_ns and the next action."""
        def next_end() -> int | None:
            self._act_due()
            if self.now_ns >= t_ns:
                return None
            return min(t_ns, self._actions[0].t_ns) if self._actions else t_ns
        return next_end

    def _around_run(self, run: Callable[[], int]) -> int:
        """Every run: queued injections go in first, and air observers hear of new packets after."""
        for hooks in self._run_hooks:
            hooks.before_run()
        try:
            return self._check(run())
        finally:
            for hooks in self._run_hooks:
                hooks.after_run()

    def run_until_ns(self, t_ns: int) -> None:
        """Run every board until simulated time t_ns (timed actions act at their instants on the way)."""
        next_end = self._segments(t_ns)
        while (end := next_end()) is not None:
            self._around_run(lambda end=end: self._lib.lle_bench_run_until(self._h, end))

    def run_for(self, seconds: float) -> None:
        """Run every board for this much simulated time."""
        self.run_until_ns(self.now_ns + to_ns(seconds))

    def board_now_ns(self, board: str) -> int:
        """The board's own simulated time, ns (within a quantum of `now_ns`)."""
        return self._lib.lle_board_now_ns(self._h, self.index(board))

    def cycles(self, board: str) -> int:
        """CPU cycles the board has run, sleep included."""
        return self._lib.lle_board_cycles(self._h, self.index(board))

    def sleep_cycles(self, board: str) -> int:
        """CPU cycles the board has spent asleep (SLEEP)."""
        return self._lib.lle_board_sleep_cycles(self._h, self.index(board))

    def slices(self, board: str) -> int:
        """Lockstep slices the board has run (scheduling cost)."""
        return self._lib.lle_board_slices(self._h, self.index(board))

    def steps(self, board: str) -> int:
        """simavr steps the board has taken: instruction batches plus sleep skips."""
        return self._lib.lle_board_steps(self._h, self.index(board))

    def frequency(self, board: str) -> int:
        """The board's CPU clock, Hz (its image's F_CPU)."""
        return self._lib.lle_board_frequency(self._h, self.index(board))

    def pc(self, board: str) -> int:
        """The board's program counter, a byte address."""
        return self._lib.lle_board_pc(self._h, self.index(board))

    def pin(self, board: str, pin: str) -> int:
        """The level a board drives on a pin named like 'PB2'."""
        port, bit = _split_pin(pin)
        return self._check(self._lib.lle_board_pin(self._h, self.index(board), port, bit))

    def reset_board(self, board: str, cause: str = "external", hold: float = 0.0) -> None:
        """Reset the board's MCU now (its own present): held in reset for `hold` simulated seconds
        (nothing executes, its pins float), then it starts from the reset vector with MCUSR showing
        the cause: "power-on" (PORF), "external" (EXTRF), "brown-out" (BORF) or "watchdog" (WDRF).
        The parts on the board keep their state."""
        if cause not in emu.RESET_CAUSES:
            raise ValueError(f"unknown reset cause {cause!r} (known: {', '.join(emu.RESET_CAUSES)})")
        if not hold >= 0.0:
            raise ValueError(f"hold must be a duration >= 0 s, not {hold!r}")
        cause_id = emu.RESET_CAUSES[cause]
        self._check(self._lib.lle_board_reset(self._h, self.index(board), cause_id, to_ns(hold)))

    def resets(self, board: str) -> int:
        """MCU resets of the board since the bench was made (requested ones and the watchdog's)."""
        return self._check(self._lib.lle_board_resets(self._h, self.index(board)))

    # -- UART ------------------------------------------------------------------------------------
    def eeprom(self, board: str, offset: int, length: int) -> bytes:
        """length bytes of the board's EEPROM from offset. It keeps its contents over every reset and
        power cycle (emulator/src/eeprom.c); a new bench starts erased (0xFF) but for its image's
        .eeprom section and what write_eeprom provisions."""
        buf = ctypes.create_string_buffer(length)
        self._check(self._lib.lle_eeprom_read(self._h, self.index(board), offset, buf, length))
        return buf.raw

    def write_eeprom(self, board: str, offset: int, data: bytes) -> None:
        """Program bytes into the board's EEPROM, as a programmer would (not while the bench runs)."""
        self._check(self._lib.lle_eeprom_write(self._h, self.index(board), offset, data, len(data)))

    def uart_write(self, board: str, data: bytes) -> None:
        """Queue bytes from the host; they enter the board's receiver as the bench runs."""
        self._check(self._lib.lle_uart_write(self._h, self.index(board), data, len(data)))
        for tap in self.uart_taps:
            tap(board, "to-board", data)

    def uart_read(self, board: str, max_bytes: int = 1 << 16) -> bytes:
        """The bytes (at most max_bytes) the board has sent and the host has not read; it does not run."""
        buf = ctypes.create_string_buffer(max_bytes)
        n = self._lib.lle_uart_read(self._h, self.index(board), buf, max_bytes)
        if n:
            for tap in self.uart_taps:
                tap(board, "from-board", buf.raw[:n])
        return buf.raw[:n]

    def uart_read_timed(self, board: str) -> list[tuple[int, int]]:
        """Every byte the board has sent and the host has not read, with the simulated time (ns) the
        firmware wrote it to UDR0."""
        out = []
        while self.uart_available(board):
            t_ns = self.uart_oldest_ns(board)
            out.append((t_ns, self.uart_read(board, 1)[0]))
        return out

    def uart_oldest_ns(self, board: str) -> int:
        """The simulated time (ns) the firmware wrote the oldest byte waiting for the host to UDR0
        (meaningless when none waits: see uart_available)."""
        return self._lib.lle_uart_oldest_ns(self._h, self.index(board))

    def uart_available(self, board: str) -> int:
        """How many bytes from the board wait for the host."""
        return self._lib.lle_uart_available(self._h, self.index(board))

    def uart_host_pending(self, board: str) -> int:
        """How many host bytes the board's receiver has not yet accepted."""
        return self._lib.lle_uart_host_pending(self._h, self.index(board))

    def uart_discard_host_pending(self, board: str) -> None:
        """Drop the host bytes the board's receiver has not yet accepted."""
        self._lib.lle_uart_discard_host_pending(self._h, self.index(board))

    def set_uart_line(self, board: str, baud: int, bytesize: int = 8, parity: str = "N") -> None:
        """The host end of the board's UART line (what a port opened at these settings would be): a
        character crossing it while the firmware's USART0 disagrees stops the bench (UartMismatch)."""
        index = self.index(board)
        self._check(self._lib.lle_uart_set_baud(self._h, index, baud))
        self._check(self._lib.lle_uart_set_format(self._h, index, bytesize, parity.encode()))

    def uart_char_time(self) -> float:
        """Simulated seconds one 8N1 character takes on the host line."""
        return 10 / self.uart_baud

    def run_until_uart(self, board: str, min_bytes: int, timeout: float) -> bool:
        """Run until the board has sent at least min_bytes for the host, or timeout (simulated s) passes.
        Returns whether the bytes are there."""
        self._run_until_output(board, min_bytes, -1, timeout)
        return self.uart_available(board) >= min_bytes

    def run_until_uart_byte(self, board: str, byte: int, max_bytes: int, timeout: float) -> bool:
        """Run until one of the board's bytes for the host is `byte` (a line's end), or max_bytes wait,
        or timeout (simulated s) passes: one run per line, not per character. Returns whether the byte
        is there."""
        self._run_until_output(board, max_bytes, byte, timeout)
        return self.uart_find(board, byte)[0] >= 0

    def _run_until_output(self, board: str, max_bytes: int, byte: int, timeout: float) -> None:
        """Run until max_bytes wait for the host, or (byte >= 0) one of them is byte, or timeout passes."""
        next_end = self._segments(self.now_ns + to_ns(timeout))
        index = self.index(board)

        def waiting() -> bool:
            return self.uart_available(board) < max_bytes and (byte < 0 or self.uart_find(board, byte)[0] < 0)

        while waiting() and (end := next_end()) is not None:
            self._around_run(lambda end=end: self._lib.lle_bench_run_until_uart_byte(
                self._h, end, index, max_bytes, byte))

    def uart_find(self, board: str, byte: int) -> tuple[int, int]:
        """The offset of the first byte from the board waiting for the host that equals byte (or -1),
        and the simulated time (ns) the firmware wrote it (0 if none)."""
        t_ns = ctypes.c_uint64(0)
        return self._lib.lle_uart_find(self._h, self.index(board), byte, ctypes.byref(t_ns)), t_ns.value

    def open_pty(self, board: str) -> str:
        """Serve the board's UART on a new pseudo-terminal too; returns its path."""
        buf = ctypes.create_string_buffer(128)
        self._check(self._lib.lle_uart_open_pty(self._h, self.index(board), buf, len(buf)))
        return buf.value.decode()

    def attach_gdb(self, board: str, port: int = 0) -> int:
        """A GDB remote stub for the board on 127.0.0.1:port (0: a free one); returns the port. The
        board waits for the debugger (60 s at most) at its next run; while the debugger holds it,
        simulated time stands still for every board."""
        return self._check(self._lib.lle_gdb_attach(self._h, self.index(board), port))

    def pump_pty(self, board: str) -> int:
        """Move bytes between the board's pty and its UART now; returns how many moved."""
        return self._lib.lle_uart_pump_pty(self._h, self.index(board))

    def run_paced(self, seconds: float) -> None:
        """Run for this much simulated time, no faster than the wall clock (for `ledloc emulate`)."""
        if self._pace_origin is None:
            self._pace_origin = (ctypes.c_uint64(0), self.now_ns)
        wall, sim = self._pace_origin
        next_end = self._segments(self.now_ns + to_ns(seconds))
        while (end := next_end()) is not None:
            self._around_run(lambda d=end - self.now_ns: self._lib.lle_bench_run_paced(
                self._h, d, ctypes.byref(wall), sim))

    def close_pty(self, board: str) -> None:
        """Close the board's pty (a client attached to it sees it go)."""
        self._lib.lle_uart_close_pty(self._h, self.index(board))

    # -- links, watches, log ---------------------------------------------------------------------
    def link_pin(self, src: str, src_pin: str, dst: str, dst_pin: str, latency_ns: int) -> None:
        """Wire a pin of one board to a pin of another with a propagation latency."""
        sp, sb = _split_pin(src_pin)
        dp, db = _split_pin(dst_pin)
        self._check(self._lib.lle_link_pin(self._h, self.index(src), sp, sb, self.index(dst), dp, db,
                                           latency_ns))

    def link_trace(self, max_records: int = 1 << 16) -> list[tuple[int, int]]:
        """(sent_ns, delivered_ns) of every link delivery so far."""
        sent = (ctypes.c_uint64 * max_records)()
        got = (ctypes.c_uint64 * max_records)()
        n = self._lib.lle_link_trace(self._h, sent, got, max_records)
        return list(zip(sent[:n], got[:n], strict=True))

    def watch(self, ref: str) -> int:
        """Record every change of an IRQ ("scanner.PB0", "latch0.Q3"); returns the watch id."""
        return self._check(self._lib.lle_watch_irq(self._h, ref.encode()))

    def watch_pin(self, board: str, pin: str) -> int:
        """`watch` a board's pin by name ("PB0"); returns the watch id."""
        _split_pin(pin)
        return self.watch(f"{board}.{pin}")

    def watch_trace(self, watch: int, max_records: int = 1 << 20) -> list[tuple[int, int]]:
        """(t_ns, value) of every change of a watched IRQ so far."""
        t = (ctypes.c_uint64 * max_records)()
        value = (ctypes.c_uint32 * max_records)()
        n = self._lib.lle_watch_trace(self._h, watch, t, value, max_records)
        return list(zip(t[:n], value[:n], strict=True))

    # -- parts -----------------------------------------------------------------------------------
    def add_part(self, board: str, kind: str, name: str, config: str = "") -> None:
        """Put a chip model (hc574, hc138, matrix) on a board; its IRQs are then "<name>.<IRQ>"."""
        self._check(self._lib.lle_part_add(self._h, self.index(board), kind.encode(), name.encode(),
                                           config.encode()))

    def set_part(self, part: str, **props: object) -> None:
        """Set runtime properties of a part (faults, physical quantities), effective at its board's
        present: ``bench.set_part("latch0", stuck=["3:1", (5, 0)])``, ``set_part("matrix", dead_leds=None)``.
        Each keyword becomes one key=value word (emulator/include/ledloc_emu.h, lle_part_set, lists
        what each kind takes): a list or tuple is joined with commas, a pair inside it with ':' (a dict
        gives its items as pairs), None or an empty list is "none" (clears), a float keeps every digit."""
        words = " ".join(f"{key}={_prop_value(key, value)}" for key, value in props.items())
        self._check(self._lib.lle_part_set(self._h, part.encode(), words.encode()))

    def connect(self, src: str, dst: str) -> None:
        """Wire one IRQ to another on the same board ("scanner.PC0" -> "latch0.CP")."""
        self._check(self._lib.lle_irq_connect(self._h, src.encode(), dst.encode()))

    def irq_raise(self, ref: str, value: int) -> None:
        """Drive an IRQ ("latch0.OE", "scanner.PB0") to value now, as simavr's avr_raise_irq."""
        self._check(self._lib.lle_irq_raise(self._h, ref.encode(), value, 0))

    def irq_raise_floating(self, ref: str) -> None:
        """Let an IRQ float (high impedance) now."""
        self._check(self._lib.lle_irq_raise(self._h, ref.encode(), 0, 1))

    def irq_value(self, ref: str) -> int:
        """An IRQ's present value."""
        return self._check(self._lib.lle_irq_value(self._h, ref.encode()))

    def irq_floating(self, ref: str) -> bool:
        """Whether an IRQ is floating (high impedance) now."""
        return bool(self._check(self._lib.lle_irq_floating(self._h, ref.encode())))

    def part_violations(self, part: str) -> int:
        """Timing violations and unmodelled use the part has reported (each is also in log())."""
        return self._check(self._lib.lle_part_reports(self._h, part.encode()))

    def matrix_timeline(self, part: str = "matrix") -> tuple[list[int], list[bytes]]:
        """The matrix part's exact timeline: times (ns) and, from each on, the lit LEDs as a bitmap
        (bit k of byte k // 8 is LED k = row * cols + col)."""
        n = self._lib.lle_matrix_timeline(self._h, part.encode(), None, None, 0)
        if n == 0:
            self._check(emu.LLE_ERR_ARG)
        t = (ctypes.c_uint64 * n)()
        bitmaps = (ctypes.c_uint8 * (n * MATRIX_BITMAP_BYTES))()
        n = self._lib.lle_matrix_timeline(self._h, part.encode(), t, bitmaps, n)
        raw = bytes(bitmaps)
        return list(t[:n]), [raw[i * MATRIX_BITMAP_BYTES:(i + 1) * MATRIX_BITMAP_BYTES] for i in range(n)]

    def matrix_forget(self, part: str = "matrix") -> None:
        """Drop the matrix timeline but its current state (bounded memory in long runs)."""
        self._check(self._lib.lle_matrix_forget(self._h, part.encode()))

    def log(self) -> str:
        """simavr's messages since the last call, one per line, each prefixed with its board."""
        buf = ctypes.create_string_buffer(1 << 16)
        n = self._lib.lle_log_read(self._h, buf, len(buf))
        return buf.raw[:n].decode(errors="replace")


def _prop_scalar(value: object) -> str:
    if isinstance(value, bool):  # before int: True is an int
        return str(int(value))
    if isinstance(value, float):
        return repr(value)  # every digit, so the part sees the value exactly
    return str(value)


def _prop_value(key: str, value: object) -> str:
    """One property value as lle_part_set's word syntax takes it (see Bench.set_part)."""
    if isinstance(value, dict):
        value = list(value.items())
    if isinstance(value, (list, tuple)):
        items = [":".join(map(_prop_scalar, item)) if isinstance(item, (list, tuple)) else _prop_scalar(item)
                 for item in value]
        text = ",".join(items) if items else "none"
    else:
        text = "none" if value is None else _prop_scalar(value)
    if not text or any(c.isspace() for c in text):
        raise ValueError(f"property {key}={text!r}: a value must be one non-empty word")
    return text


def _split_pin(pin: str) -> tuple[bytes, int]:
    if len(pin) != 3 or pin[0] != "P" or not pin[1].isalpha() or not pin[2].isdigit():
        raise ValueError(f"pin '{pin}' is not of the form P<port><bit>, e.g. PB2")
    return pin[1].encode(), int(pin[2])
