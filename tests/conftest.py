"""Fixtures shared by the suites that run many scanner commands on one emulated bench."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from ledloc.board import firmware
from ledloc.board.description import Board, load_board
from ledloc.emu.bench import Bench
from ledloc.host.client import ScannerClient
from ledloc.runs.bringup import emulated_scanner


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Modules marked heavy first. A stable sort: each module's tests stay together and in their order
    (its module fixtures set up once); the workers then end on short tests, not one of them alone on a
    30 s property suite while the other has finished."""
    items.sort(key=lambda item: item.get_closest_marker("heavy") is None)


@pytest.fixture(scope="module")
def rig(board: Board, firmware: dict[str, Path]) -> Iterator[tuple[Bench, ScannerClient]]:
    """One booted bench and its scanner client for a whole module: hypothesis examples follow one
    another on it (a fresh bench per example would spend most of the run booting)."""
    with emulated_scanner(board, firmware) as (bench, client):
        yield bench, client


# devpts gives a new pty the lowest free number, so a test running beside one that closes its pty may
# get the same /dev/pts/N at once. A node's ctime is its creation, from the kernel's coarse clock.
COARSE_CLOCK_NS = 20_000_000


def pty_gone(path: str, closing_since_ns: int) -> bool:
    """Whether the pty at path, closed after closing_since_ns (time.time_ns()), is gone: its node has
    disappeared, or the node there now is a newer pty (another test's) than one made before then."""
    try:
        return os.stat(path).st_ctime_ns > closing_since_ns - COARSE_CLOCK_NS
    except FileNotFoundError:
        return True


RADIO_SLACK_S = 0.05  # the command's and the reply's time on the UART, on top of the radio's budget


def radio_timeout_s(board: Board, settle_s: float = 0.0) -> float:
    """How long a radio command (SAMPLE, CAL after settle_s) may take: every attempt of the scanner's
    bounded retries waits its reply timeout (board file [radio])."""
    r = board.radio
    return settle_s + r.request_attempts * r.reply_timeout_ms / 1000 + RADIO_SLACK_S


# CAL's default dark settling, as the firmware has it
CAL_SETTLE_S = firmware.facts()["cal_settle_ms"] / 1000


def calibrate(client: ScannerClient, board: Board) -> None:
    """Host CAL with its defaults: the robot takes its dark reference under the present light."""
    client.require("CAL", timeout=radio_timeout_s(board, CAL_SETTLE_S))


# docs/parts.md gives figures (lux at given offsets, ADC counts) for rev-a's parts: the GL5528-class
# LDR in its divider and the white LED at 5 mm. Tests whose oracle is those figures check them on
# boards with the same parts, and are skipped (saying so) on a revision with other parts.
PARTS_NOTES_REVISION = "rev-a"


def has_parts_notes_parts(board: Board) -> bool:
    reference = load_board(PARTS_NOTES_REVISION)
    return (board.ldr, board.optics.led_intensity_cd, board.optics.led_half_angle_deg,
            board.robot.sensor_height_mm, board.robot.avcc_mv) == (
        reference.ldr, reference.optics.led_intensity_cd, reference.optics.led_half_angle_deg,
        reference.robot.sensor_height_mm, reference.robot.avcc_mv)


def require_parts_notes_parts(board: Board) -> None:
    if not has_parts_notes_parts(board):
        pytest.skip(f"docs/parts.md's figures are for {PARTS_NOTES_REVISION}'s LDR, divider and LED height; "
                    f"{board.revision} has other parts")
