"""The emulated bench as the board file describes it: both boards' firmware, built if stale, with
the display chips wired to the scanner, booted. One place, used by the pytest plugin, the CLI and
the benchmarks.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ledloc.board.description import Board
from ledloc.build import build_emulator, build_firmware
from ledloc.emu.bench import Bench
from ledloc.emu.light import Light
from ledloc.emu.pairing import bench_key, provision
from ledloc.emu.serial import EmulatedSerial
from ledloc.emu.wiring import wire_display, wire_radios
from ledloc.host.client import ScannerClient

BOOT_TIME_S = 0.005  # the firmware's start-up (clock, UART, pins) takes well under this


def make_bench(board: Board, images: dict[str, Path] | None = None, seed: int = 0, boot: bool = True,
               paired: bool = True, **kwargs: object) -> Bench:
    """A bench for the board; images (role -> ELF) default to the board's own build. paired: both
    boards' EEPROM holds the pairing record for the seed's key (ledloc.emu.pairing) before they boot;
    False leaves them erased, unpaired, as new chips are."""
    if images is None:
        build_emulator()
        images = build_firmware(board)
    bench = Bench.for_board(board, images, seed=seed, **kwargs)
    try:
        if paired:
            key = bench_key(seed)
            for role in bench.boards:
                provision(bench, role, key)
        wire_display(bench, board)
        wire_radios(bench, board)
        Light.attach(bench, board)  # the robot's LDRs under the scanner's matrix
        if boot:
            bench.run_for(BOOT_TIME_S)
    except BaseException:
        bench.close()
        raise
    return bench


@contextmanager
def emulated_bench(board: Board, images: dict[str, Path] | None = None, seed: int = 0,
                   **kwargs: object) -> Iterator[Bench]:
    bench = make_bench(board, images, seed, **kwargs)
    with bench:
        yield bench


def scanner_client(bench: Bench, board: Board) -> ScannerClient:
    """The host client on the bench's scanner UART, with the board's reply budget (not yet asked)."""
    port = EmulatedSerial(bench=bench, board="scanner", baudrate=board.scanner.uart_baud)
    return ScannerClient(port, reply_timeout=board.timing.host_reply_budget_ms / 1000)


@contextmanager
def emulated_scanner(board: Board, images: dict[str, Path] | None = None,
                     seed: int = 0) -> Iterator[tuple[Bench, ScannerClient]]:
    """A booted bench and its scanner client, ready: the scanner has answered ID."""
    with emulated_bench(board, images, seed) as bench:
        client = scanner_client(bench, board)
        client.wait_ready()
        yield bench, client
