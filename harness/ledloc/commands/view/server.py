"""The web side of ``ledloc view``: an aiohttp application serving the page (static files of this
package: no build step, nothing from outside) and one websocket per page for the live stream.

Safe by default: the caller binds loopback unless told otherwise; a request whose Host is not this
server's (DNS rebinding) is refused, and so is a websocket whose Origin is another site's. A page's
malformed message gets an ``error`` reply and changes nothing. Every page gets the same messages in
the same order (one sender task per page, fed from the session's thread); a page that cannot keep
up skips frames, never state, fixes or errors.
"""

from __future__ import annotations

import asyncio
import ipaddress
import json
from collections import deque
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import WSCloseCode, WSMsgType, web

from ledloc.commands.view.messages import MAX_MESSAGE_BYTES, BadMessage, parse
from ledloc.commands.view.session import Session

STATIC = Path(__file__).with_name("static")
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "[::1]")
SESSION: web.AppKey[Session] = web.AppKey("session", Session)
PAGES: web.AppKey[set] = web.AppKey("pages", set)
HOSTS: web.AppKey[set] = web.AppKey("hosts", set)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class Page:
    """One connected page: its websocket and what is still to be sent to it, in order."""

    def __init__(self, ws: web.WebSocketResponse):
        self.ws = ws
        self._queue: deque[str] = deque()
        self._frame: str | None = None  # only the newest frame waits
        self._wake = asyncio.Event()
        self.sender = asyncio.create_task(self._send())

    def put(self, message: dict) -> None:
        text = json.dumps(message)
        if message["type"] == "frame":
            self._frame = text
        else:
            if self._frame is not None:  # a frame before a result goes before it
                self._queue.append(self._frame)
                self._frame = None
            self._queue.append(text)
        self._wake.set()

    async def _send(self) -> None:
        while not self.ws.closed:
            await self._wake.wait()
            self._wake.clear()
            while self._queue or self._frame is not None:
                text = self._queue.popleft() if self._queue else self._frame
                if not self._queue and text is self._frame:
                    self._frame = None
                try:
                    await self.ws.send_str(text)  # type: ignore[arg-type]
                except (ConnectionError, RuntimeError):
                    return


ANY_HOST = "*"


def allowed_hosts(host: str, port: int) -> set[str]:
    """The Host headers this server answers: its own names on loopback; any (ANY_HOST) when told to
    bind elsewhere (a page's websocket Origin must still match its Host)."""
    if not is_loopback(host):
        return {ANY_HOST}
    names = set(LOOPBACK_NAMES) | {f"[{host}]" if ":" in host else host}
    return {f"{name}:{port}" for name in names}


@web.middleware
async def check_host(request: web.Request, handler):  # noqa: ANN001, ANN201 - aiohttp's signature
    hosts = request.app[HOSTS]
    if ANY_HOST not in hosts and request.host not in hosts:
        raise web.HTTPForbidden(text=f"ledloc view answers on {', '.join(sorted(hosts))}, not {request.host}")
    return await handler(request)


async def index(request: web.Request) -> web.FileResponse:
    return web.FileResponse(STATIC / "index.html")


def origin_ok(request: web.Request) -> bool:
    """A browser's websocket carries its page's Origin: it must be this server. A client that is no
    browser sends none."""
    origin = request.headers.get("Origin")
    if origin is None:
        return True
    parts = urlsplit(origin)
    return parts.scheme in ("http", "https") and parts.netloc == request.host


async def websocket(request: web.Request) -> web.WebSocketResponse:
    if not origin_ok(request):
        origin = request.headers.get("Origin")
        raise web.HTTPForbidden(text=f"a websocket from another origin ({origin}) is refused")
    app = request.app
    session = app[SESSION]
    ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE_BYTES * 4, heartbeat=None)
    await ws.prepare(request)
    page = Page(ws)
    for message in session.snapshot():
        page.put(message)
    app[PAGES].add(page)
    try:
        async for msg in ws:
            if msg.type == WSMsgType.TEXT:
                try:
                    session.request(parse(msg.data, session.board))
                except BadMessage as exc:
                    page.put({"type": "error", "request": None, "message": str(exc)})
            elif msg.type == WSMsgType.BINARY:
                page.put({"type": "error", "request": None, "message": "binary messages are not taken: "
                          "send one JSON object as text"})
    finally:
        app[PAGES].discard(page)
        page.sender.cancel()
    return ws


def make_app(session: Session) -> web.Application:
    """The application; it answers no Host until :func:`listen_at` says where it listens."""
    app = web.Application(middlewares=[check_host])
    app[SESSION] = session
    app[PAGES] = set()
    app[HOSTS] = set()
    app.router.add_get("/", index)
    app.router.add_get("/ws", websocket)
    app.router.add_static("/static/", STATIC, show_index=False, follow_symlinks=False)
    return app


def listen_at(app: web.Application, host: str, port: int) -> None:
    """The address the server is bound to, for the Host check (the set is the app's, filled in)."""
    app[HOSTS].update(allowed_hosts(host, port))


def broadcaster(app: web.Application, loop: asyncio.AbstractEventLoop):  # noqa: ANN201 - the publish callable
    """The session's publish: from its thread, a message to every page, in the loop's thread."""
    def deliver(message: dict) -> None:
        for page in list(app[PAGES]):
            page.put(message)

    def publish(message: dict) -> None:
        if not loop.is_closed():
            loop.call_soon_threadsafe(deliver, message)
    return publish


async def close_pages(app: web.Application) -> None:
    for page in list(app[PAGES]):
        await page.ws.close(code=WSCloseCode.GOING_AWAY, message=b"ledloc view stopped")
