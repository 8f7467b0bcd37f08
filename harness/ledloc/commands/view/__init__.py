"""``ledloc view``: the rig's live view in a browser (the paper's real-time GUI, section 3.3, Fig. 14).

A local web server (aiohttp) serves one page and streams the bench to it over a websocket: the floor
as it is lit, frame by frame during a fix, the robot and its LDRs, each fix's Fig. 14 table and the
history. Modules: ``messages`` (what a page may send), ``pacing`` (simulated time against the wall
clock), ``floor`` (LED brightness and ADC levels at a tick), ``rigs`` (the emulated bench and a real
scanner), ``session`` (the bench's thread, shared by every page), ``server`` (the aiohttp app),
``static/`` (the page: plain HTML, CSS and JavaScript).
"""

from __future__ import annotations

import asyncio
import signal
from collections.abc import Callable

from aiohttp import web

from ledloc.commands.view.server import broadcaster, close_pages, is_loopback, listen_at, make_app
from ledloc.commands.view.session import Session

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
SHUTDOWN_S = 0.1  # open requests get this long when the server stops


def url_of(host: str, port: int) -> str:
    return f"http://{f'[{host}]' if ':' in host else host}:{port}/"


async def serve(session: Session, host: str, port: int, announce: Callable[[str], None]) -> str:
    """Serve the session at host:port (0: a free port) until Ctrl-C, SIGTERM or SIGHUP; returns the
    signal's name. `announce` gets the URL once the server listens."""
    loop = asyncio.get_running_loop()
    app = make_app(session)
    runner = web.AppRunner(app, handle_signals=False, shutdown_timeout=SHUTDOWN_S, access_log=None)
    await runner.setup()
    stopped = asyncio.Event()
    stopped_by: list[str] = []

    def on_signal(signum: signal.Signals) -> None:
        stopped_by.append(signum.name)
        stopped.set()

    for signum in STOP_SIGNALS:
        loop.add_signal_handler(signum, on_signal, signum)
    try:
        site = web.TCPSite(runner, host, port)
        await site.start()
        bound = runner.addresses[0][1]
        listen_at(app, host, bound)
        session.start(broadcaster(app, loop))
        announce(url_of(host, bound))
        await stopped.wait()
    finally:
        for signum in STOP_SIGNALS:
            loop.remove_signal_handler(signum)
        session.stop()
        await close_pages(app)
        await runner.cleanup()
    return stopped_by[0] if stopped_by else "the server's end"


__all__ = ["Session", "is_loopback", "serve", "url_of"]
