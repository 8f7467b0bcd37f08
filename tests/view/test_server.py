"""The view's server without a browser (aiohttp's test client): what it serves, what it refuses, what
a malformed message does, what two pages see, pause and step in simulated time."""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import AsyncIterator
from pathlib import Path

import aiohttp
import pytest
import pytest_asyncio

from ledloc.board.description import Board
from ledloc.commands.view.rigs import EmulatedRig
from ledloc.commands.view.server import STATIC, broadcaster, listen_at, make_app
from ledloc.commands.view.session import Session
from ledloc.runs.poses import default_pose

from .conftest import SEED

pytestmark = [pytest.mark.asyncio, pytest.mark.emulator_only, pytest.mark.board_independent]

STEP_END_S = 0.05  # simulated seconds a step may run on after the floor's pattern changed
BACK_TO_BACK = 4  # fixes asked for the moment the previous one's result is out
WAIT_S = 30.0  # wall seconds any one awaited message may take (a fix at the max rate takes < 2 s)


@pytest_asyncio.fixture
async def served(board: Board, firmware: dict[str, Path], aiohttp_client) -> AsyncIterator:  # noqa: ANN001
    """An in-process view of a fresh emulated bench and a test client on it."""
    session = Session(EmulatedRig(board, SEED, firmware), board)
    app = make_app(session)
    client = await aiohttp_client(app)
    listen_at(app, "127.0.0.1", client.port)
    session.start(broadcaster(app, asyncio.get_running_loop()))
    try:
        yield client
    finally:
        session.stop()


async def receive(ws: aiohttp.ClientWebSocketResponse, kind: str, where=lambda m: True) -> dict:  # noqa: ANN001
    """The next message of this type (that satisfies `where`), skipping others."""
    async def wait() -> dict:
        while True:
            msg = await ws.receive()
            if msg.type != aiohttp.WSMsgType.TEXT:
                raise AssertionError(f"the websocket ended ({msg.type.name}) while waiting for {kind}")
            data = json.loads(msg.data)
            if data["type"] == kind and where(data):
                return data
    return await asyncio.wait_for(wait(), WAIT_S)


async def test_the_page_is_served_from_the_package_and_loads_nothing_from_outside(served) -> None:  # noqa: ANN001
    page = await served.get("/")
    assert page.status == 200
    html = await page.text()
    assert '<script src="/static/view.js">' in html
    for name in ("view.js", "view.css"):
        reply = await served.get(f"/static/{name}")
        assert reply.status == 200, name
    for path in STATIC.iterdir():
        text = path.read_text()
        # the SVG namespace is a name, not a download; any other absolute URL would be one
        outside = [u for u in re.findall(r"(?:https?:)?//[\w.-]+\.\w+[^\s\"'`]*", text)
                   if u != "http://www.w3.org/2000/svg"]
        assert not outside, f"{path.name} refers to {outside}"


async def test_a_request_for_another_host_is_refused(served) -> None:  # noqa: ANN001
    """A page of another site whose name resolves to 127.0.0.1 (DNS rebinding) has its own Host."""
    reply = await served.get("/", headers={"Host": f"attacker.example:{served.port}"})
    assert reply.status == 403
    reply = await served.get("/", headers={"Host": f"localhost:{served.port}"})
    assert reply.status == 200


async def test_a_websocket_from_another_origin_is_refused(served) -> None:  # noqa: ANN001
    with pytest.raises(aiohttp.WSServerHandshakeError) as refused:
        await served.ws_connect("/ws", headers={"Origin": "http://attacker.example"})
    assert refused.value.status == 403
    ws = await served.ws_connect("/ws", headers={"Origin": f"http://127.0.0.1:{served.port}"})
    assert (await receive(ws, "hello"))["mode"] == "emulated"
    await ws.close()


MALFORMED = [
    "{not json",
    "[1, 2]",
    '{"x": 1}',
    '{"type": "teleport"}',
    '{"type": "pose", "x": "7", "y": 8, "heading": 0}',
    '{"type": "pose", "x": NaN, "y": 8, "heading": 0}',
    '{"type": "pose", "x": 99, "y": 8, "heading": 0}',
    '{"type": "pose", "x": 7, "y": 8}',
    '{"type": "pose", "x": 7, "y": 8, "heading": 0, "z": 1}',
    '{"type": "settings", "strategy": "quantum", "estimator": null}',
    '{"type": "faults", "kinds": ["gremlins"]}',
    '{"type": "faults", "kinds": "latch-stuck"}',
    '{"type": "rate", "rate": 0}',
    '{"type": "pause", "paused": "yes"}',
    '{"type": "environment", "ambient_lux": -1, "height_mm": 5, "noise_mv": 0}',
    '"' + "x" * 5000 + '"',
]


@pytest.mark.parametrize("bad", MALFORMED, ids=range(len(MALFORMED)))
async def test_a_malformed_message_gets_an_error_and_changes_nothing(served, board: Board, bad: str) -> None:  # noqa: ANN001
    ws = await served.ws_connect("/ws")
    before = await receive(ws, "state")
    await ws.send_str(bad)
    error = await receive(ws, "error")
    assert error["message"], "the error says what is wrong"
    await ws.send_bytes(b"\x00\x01")
    assert "binary" in (await receive(ws, "error"))["message"]
    # the server goes on, and the bad message changed nothing: the next good one is the only change
    await ws.send_json({"type": "pose", "x": 3.5, "y": 4.25, "heading": 10.0})
    after = await receive(ws, "state")
    assert before["pose"] == {"x": default_pose(board).x, "y": default_pose(board).y, "heading": 30.0}
    assert after["pose"] == {"x": 3.5, "y": 4.25, "heading": 10.0}
    assert {k: v for k, v in after.items() if k != "pose"} == {k: v for k, v in before.items() if k != "pose"}
    await ws.close()


async def test_two_pages_see_the_same_bench(served) -> None:  # noqa: ANN001
    a = await served.ws_connect("/ws")
    b = await served.ws_connect("/ws")
    for ws in (a, b):
        await receive(ws, "state")
    await a.send_json({"type": "pose", "x": 6.0, "y": 9.0, "heading": 45.0})
    moved = lambda m: m["pose"]["x"] == 6.0  # noqa: E731
    seen_a, seen_b = await receive(a, "state", moved), await receive(b, "state", moved)
    assert seen_a == seen_b
    await b.send_json({"type": "rate", "rate": None})
    await b.send_json({"type": "fix"})
    fix_a, fix_b = await receive(a, "fix"), await receive(b, "fix")
    assert fix_a == fix_b
    assert fix_a["report"]["true"] == {"x": 6.0, "y": 9.0, "heading": 45.0}
    late = await served.ws_connect("/ws")  # a page opened later is shown the same bench
    assert (await receive(late, "state"))["pose"] == seen_a["pose"]
    assert (await receive(late, "fix")) == fix_a
    for ws in (a, b, late):
        await ws.close()


async def test_a_second_fix_while_one_runs_is_refused_and_taken_once_the_result_is_out(served) -> None:  # noqa: ANN001
    ws = await served.ws_connect("/ws")
    await ws.send_json({"type": "fix"})
    await ws.send_json({"type": "fix"})
    assert "running" in (await receive(ws, "error"))["message"]
    await ws.send_json({"type": "rate", "rate": None})
    assert (await receive(ws, "fix"))["n"] == 1
    for n in range(2, 2 + BACK_TO_BACK):
        await ws.send_json({"type": "fix"})  # at once: a page that has the result may ask again
        while (message := json.loads((await asyncio.wait_for(ws.receive(), WAIT_S)).data))["type"] != "fix":
            assert message["type"] != "error", f"fix {n}: {message['message']}"
        assert message["n"] == n
    await ws.close()


def lit(frame: dict) -> frozenset[int]:
    data = bytes.fromhex(frame["leds"])
    return frozenset(i for i, b in enumerate(data) if b)


async def drain(ws: aiohttp.ClientWebSocketResponse, quiet_s: float) -> list[dict]:
    """The frames that arrive until none has for quiet_s."""
    frames = []
    while True:
        try:
            frames.append(await asyncio.wait_for(receive(ws, "frame"), quiet_s))
        except TimeoutError:
            return frames


async def test_pause_stops_simulated_time_and_step_runs_to_the_next_frame(served) -> None:  # noqa: ANN001
    ws = await served.ws_connect("/ws")
    await receive(ws, "state")
    await ws.send_json({"type": "rate", "rate": 0.5})
    await ws.send_json({"type": "fix"})
    await receive(ws, "frame", lambda m: m["t"] is not None and lit(m))  # the search has begun
    await ws.send_json({"type": "pause", "paused": True})
    await receive(ws, "state", lambda m: m["paused"])
    held = (await drain(ws, 0.4))[-1]
    assert await drain(ws, 0.6) == [], "simulated time ran on while paused"
    await ws.send_json({"type": "step"})
    stepped = await receive(ws, "frame", lambda m: m["t"] > held["t"] and lit(m) != lit(held))
    after = await drain(ws, 0.6)  # the step ends once the next pattern holds; time stands again
    ticks = [f["t"] for f in after]
    # a frame is held for its LDRs to settle (~0.2 s); the step stops within a few of its ticks
    assert not ticks or max(ticks) - stepped["t"] <= STEP_END_S, f"the step ran past the next frame: {ticks}"
    assert lit(after[-1] if after else stepped) != lit(held), "the step stops on the next pattern"
    assert await drain(ws, 0.4) == [], "simulated time ran on after the step"
    await ws.send_json({"type": "rate", "rate": None})
    await ws.send_json({"type": "pause", "paused": False})
    assert (await receive(ws, "fix"))["report"]["status"] == "ok"
    await ws.close()
