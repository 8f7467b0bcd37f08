"""`ledloc view` as a command: loopback by default, Ctrl-C and SIGTERM stop it within a second even
mid-fix with nothing left behind, and with --port it shows a real scanner's fixes (here the emulated
scanner served on a pty by `ledloc emulate`, which a serial client cannot tell from a UNO)."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import subprocess
from urllib.parse import urlsplit

import aiohttp
import pytest

from ledloc.board.description import Board
from ledloc.paths import REPO_ROOT
from ledloc.runs.poses import default_pose

from .conftest import LEDLOC, SEED, STOP_S, ViewProcess, board_arg, localize_json

pytestmark = [pytest.mark.emulator_only, pytest.mark.board_independent]

WAIT_S = 30.0


async def talk(ws_url: str, requests: list[dict], until: str, where=lambda m: True) -> list[dict]:  # noqa: ANN001
    """Send the requests, then collect every message up to the first `until` one that satisfies `where`."""
    async def run() -> list[dict]:
        seen = []
        async with aiohttp.ClientSession() as http, http.ws_connect(ws_url) as ws:
            for request in requests:
                await ws.send_json(request)
            async for msg in ws:
                seen.append(json.loads(msg.data))
                if seen[-1]["type"] == until and where(seen[-1]):
                    return seen
        raise AssertionError(f"the websocket closed before a {until} message")
    return await asyncio.wait_for(run(), WAIT_S)


def group_gone(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    return False


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_a_signal_mid_fix_stops_the_view_within_a_second(board: Board, firmware, signum: int) -> None:  # noqa: ANN001
    view = ViewProcess(*board_arg(board), "--seed", str(SEED))
    assert urlsplit(view.url).hostname == "127.0.0.1", "loopback only unless told otherwise"
    lit = lambda m: m["t"] is not None and any(bytes.fromhex(m["leds"]))  # noqa: E731
    asyncio.run(talk(view.ws_url, [{"type": "rate", "rate": 0.25}, {"type": "fix"}], "frame", lit))
    took = view.stop(signum)
    out = view.proc.stdout.read()
    assert view.proc.returncode == 0, out
    assert f"stopped by {signal.Signals(signum).name}" in out
    assert took <= STOP_S
    assert group_gone(view.proc.pid), "a process of the view's is left"


def test_with_a_port_the_page_shows_a_real_scanners_fixes(board: Board, firmware) -> None:  # noqa: ANN001
    emulate = subprocess.Popen([*LEDLOC, "emulate", *board_arg(board), "--seed", str(SEED)],
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=REPO_ROOT)
    try:
        pty = emulate.stdout.readline().split()[3]
        pose = default_pose(board)
        emulate.stdin.write(f"pose {pose.x},{pose.y},{pose.heading_deg}\n")
        emulate.stdin.flush()
        assert emulate.stdout.readline().startswith("ok pose")
        view = ViewProcess(*board_arg(board), "--port", pty)
        try:
            seen = asyncio.run(talk(view.ws_url, [{"type": "pose", "x": 1, "y": 1, "heading": 0},
                                                  {"type": "faults", "kinds": ["led-dead"]},
                                                  {"type": "fix"}], "fix"))
        finally:
            view.stop()
    finally:
        emulate.stdin.close()  # its end stops the emulator
        emulate.wait(10)
    hello = next(m for m in seen if m["type"] == "hello")
    assert (hello["mode"], hello["scanner"]) == ("serial", pty)
    errors = [m["message"] for m in seen if m["type"] == "error"]
    assert len(errors) == 2 and all("needs the emulated bench" in e for e in errors), errors
    assert all(m["pose"] is None and m["faults"] == [] for m in seen if m["type"] == "state")
    fix = seen[-1]
    assert fix["report"]["true"] is None and fix["ldrs"][0]["actual"] is None
    expected = localize_json(board)
    assert fix["report"]["estimate"] == expected["estimate"]
    assert len(fix["trace"]) == expected["frames"], "the real scanner's frames, traced"
