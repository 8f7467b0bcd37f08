"""One bench shared by every page of ``ledloc view``, driven from one thread.

The bench is single-threaded, so one thread owns the rig: it takes the pages' requests from a queue
and runs the fixes. During a fix on the emulated bench a view tick is scheduled on the bench in
simulated time (Bench.at): at each one the floor's brightness and the LDRs' ADC levels are published
and the thread waits for the wall clock (the page's rate, pause and step: pacing.Pacer). Rate, pause
and step act at once, also mid-fix; every other request waits for the fix in progress to end.

What is published (``publish`` gets JSON-ready dicts; the server sends them to every page): ``state``
after every change, ``frame`` at the ticks (at most MAX_UPDATES_HZ a wall second), ``fix`` after each
fix, ``error`` when the rig refuses a request. A page that connects gets :meth:`Session.snapshot`,
so two pages always show the same bench.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable

import numpy as np

from ledloc.board.description import Board
from ledloc.commands.localize import Report
from ledloc.commands.view.floor import ADC_MAX, FloorWatch, blank
from ledloc.commands.view.messages import FAULT_TOGGLES, BadMessage
from ledloc.commands.view.pacing import RATES, Pacer, Stopped
from ledloc.commands.view.rigs import EmulatedRig, RigRefused, SerialRig
from ledloc.emu.bench import BenchError, to_ns
from ledloc.faults.plan import FaultPlanError
from ledloc.host.client import ProtocolError, ReplyTimeout
from ledloc.host.locate import DEFAULT_STRATEGY, ESTIMATORS, STRATEGIES
from ledloc.reference.geometry import Pose, Robot
from ledloc.runs.environment import Environment

MAX_UPDATES_HZ = 90  # frames published per wall second at most (ticks come at TICKS_PER_S when paced)
TICKS_PER_S = 60  # paced: view ticks per wall second
UNPACED_TICK_S = 0.05  # unpaced (max rate): simulated seconds between ticks
STEP_TICK_S = 0.005  # in a step: a frame's end is found to this (frames are held ~0.2 s)
HISTORY = 200  # fixes kept in the history
JOIN_S = 0.8  # the bench thread ends within this when the server stops
IMMEDIATE = ("rate", "pause", "step")  # requests that act at once, also during a fix

Rig = EmulatedRig | SerialRig
FAILURES = (BenchError, ReplyTimeout, ProtocolError, FaultPlanError, RigRefused, OSError)


class Busy(BadMessage):
    """A fix was asked for while one runs or waits."""


def pose_dict(pose: Pose | None) -> dict | None:
    return None if pose is None else {"x": pose.x, "y": pose.y, "heading": pose.heading_deg}


def ldr_table(board: Board, report: Report) -> list[dict]:
    """Fig. 14's rows: each LDR's actual position (the reference ring at the true pose), the position
    the search gave it (its SNS point) and the distance between them."""
    actual = Robot.from_board(board).sensor_positions(report.true) if report.true is not None else None
    rows = []
    for s in report.fix.sensors:
        here = None if actual is None else [float(v) for v in actual[s.index]]
        error = None if here is None or s.point is None else float(np.hypot(*(np.array(s.point) - here)))
        mm = None if error is None else error * board.matrix.pitch_mm
        rows.append({"ldr": s.index, "actual": here, "estimated": list(s.point) if s.point else None,
                     "error_pitch": error, "error_mm": mm})
    return rows


class Session:
    """The rig, its thread and what every page is shown."""

    def __init__(self, rig: Rig, board: Board, publish: Callable[[dict], None] = lambda message: None):
        self.rig = rig
        self.board = board
        self.pacer = Pacer()
        self._publish = publish
        self._queue: queue.Queue[dict | None] = queue.Queue()
        self._lock = threading.Lock()
        self.strategy = DEFAULT_STRATEGY
        self.estimator: str | None = None
        self._running = False
        self._fix_waiting = False
        self._history: list[dict] = []
        self._last_fix: dict | None = None
        self._last_frame: dict = self._frame(blank(board), [], None)
        self._tick_generation = 0
        self._last_publish = 0.0
        self._thread = threading.Thread(target=self._serve, name="ledloc-view-bench", daemon=True)

    # -- the server's side -----------------------------------------------------------------------
    def start(self, publish: Callable[[dict], None]) -> None:
        """Start the bench thread; `publish` sends a message to every page (from that thread)."""
        self._publish = publish
        self._thread.start()

    def stop(self) -> None:
        """End the fix in progress and the thread; the rig is closed by the thread."""
        self.pacer.stop()
        if self._thread.ident is None:  # never started: the rig is closed here
            self.rig.close()
            return
        self._queue.put(None)
        self._thread.join(JOIN_S)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def request(self, msg: dict) -> None:
        """A checked request from a page (ledloc.commands.view.messages.parse)."""
        kind = msg["type"]
        if kind == "rate":
            self.pacer.set_rate(msg["rate"])
        elif kind == "pause":
            self.pacer.set_paused(msg["paused"])
        elif kind == "step":
            self.pacer.step()
        if kind in IMMEDIATE:
            self._publish(self.state())
            with self._lock:
                frame = self._last_frame
            self._publish(frame)  # where the bench stands (the pages' floors match when paused)
            return
        with self._lock:
            if kind == "fix":
                if self._running or self._fix_waiting:
                    raise Busy("fix: a fix is running already; wait for its result")
                self._fix_waiting = True
        self._queue.put(msg)

    def hello(self) -> dict:
        board, m, robot = self.board, self.board.matrix, self.board.robot
        return {
            "type": "hello", "mode": "emulated" if self.rig.live else "serial", "scanner": self.rig.where,
            "board": {"revision": board.revision, "rows": m.rows, "cols": m.cols, "pitch_mm": m.pitch_mm,
                      "robot_radius": robot.diameter_mm / 2 / m.pitch_mm,
                      "sensor_radius": robot.sensor_radius_mm / m.pitch_mm, "sensors": robot.sensor_count,
                      "sensor0_angle_deg": robot.sensor0_angle_deg, "adc_max": ADC_MAX,
                      "divider": board.ldr.divider, "refresh_hz": m.refresh_hz},
            "strategies": list(STRATEGIES), "estimators": list(ESTIMATORS),
            "fault_toggles": FAULT_TOGGLES, "rates": list(RATES),
        }

    def state(self) -> dict:
        env = self.rig.environment
        with self._lock:
            running = self._running or self._fix_waiting
            fixes = len(self._history)
        return {"type": "state", "pose": pose_dict(self.rig.pose), "strategy": self.strategy,
                "estimator": self.estimator,
                "environment": {"ambient_lux": env.ambient_lux, "height_mm": env.height_mm,
                                "noise_mv": env.noise_mv},
                "faults": list(self.rig.kinds), "rate": self.pacer.rate, "paused": self.pacer.paused,
                "running": running, "fixes": fixes}

    def snapshot(self) -> list[dict]:
        """What a page that connects now is sent, in order."""
        with self._lock:
            history = list(self._history)
            last_fix, last_frame = self._last_fix, self._last_frame
        out = [self.hello(), self.state(), {"type": "history", "fixes": history}, last_frame]
        return out + ([last_fix] if last_fix else [])

    # -- the bench thread ------------------------------------------------------------------------
    def _serve(self) -> None:
        try:
            while (msg := self._queue.get()) is not None:
                try:
                    self._handle(msg)
                except FAILURES as exc:
                    reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                    self._publish({"type": "error", "request": msg["type"], "message": reason})
                finally:
                    if msg["type"] == "fix":
                        with self._lock:
                            self._running = self._fix_waiting = False
                self._publish(self.state())
        except Stopped:
            pass
        finally:
            self.rig.close()

    def _handle(self, msg: dict) -> None:
        kind = msg["type"]
        if kind == "pose":
            self.rig.set_pose(Pose(msg["x"], msg["y"], msg["heading"]))
        elif kind == "settings":
            self.strategy, self.estimator = msg["strategy"], msg["estimator"]
        elif kind == "environment":
            self.rig.set_environment(Environment(msg["ambient_lux"], msg["height_mm"], msg["noise_mv"]))
        elif kind == "faults":
            self.rig.set_faults(msg["kinds"])
        elif kind == "fix":
            self._fix()

    def _fix(self) -> None:
        with self._lock:
            self._running, self._fix_waiting = True, False
        self._publish(self.state())
        bench = self.rig.bench
        watch = None
        if bench is not None:
            watch = FloorWatch(bench, self.board)
            self._tick_generation += 1
            generation = self._tick_generation
            bench.at(bench.now_ns, lambda: self._tick(watch, generation), "view tick")
        try:
            report = self.rig.fix(self.strategy, self.estimator)
        finally:
            self._tick_generation += 1  # the tick still scheduled does nothing
            self.pacer.idle()
            with self._lock:  # a page that has the result may ask for the next fix at once
                self._running = False
        if watch is not None:
            self._show(self._frame(watch.brightness(), watch.adc_levels(), bench.now), force=True)
        self._result(report)

    def _frame(self, brightness: bytes, adc: list[int], t: float | None) -> dict:
        return {"type": "frame", "t": t, "leds": brightness.hex(), "adc": adc}

    def _show(self, frame: dict, force: bool = False) -> None:
        now = time.monotonic()
        with self._lock:
            self._last_frame = frame
        if force or now - self._last_publish >= 1 / MAX_UPDATES_HZ:
            self._last_publish = now
            self._publish(frame)

    def _tick(self, watch: FloorWatch, generation: int) -> None:
        """A view tick, on the bench thread at a simulated instant during a fix."""
        if generation != self._tick_generation:
            return
        bench = self.rig.bench
        brightness = watch.brightness()
        self.pacer.shown(np.packbits(np.frombuffer(brightness, dtype=np.uint8) > 0).tobytes())
        self._show(self._frame(brightness, watch.adc_levels(), bench.now), force=self.pacer.holding)
        self.pacer.wait(bench.now)
        step = self.pacer.tick_s(1 / self.board.matrix.refresh_hz, UNPACED_TICK_S, STEP_TICK_S, TICKS_PER_S)
        bench.at(bench.now_ns + to_ns(step), lambda: self._tick(watch, generation), "view tick")

    def _result(self, report: Report) -> None:
        data = report.as_dict()
        number = len(self._history) + 1
        entry = {"n": number, "status": data["status"], "true": data["true"], "estimate": data["estimate"],
                 "error_mm": data["error_mm"], "heading_error_deg": data["heading_error_deg"],
                 "frames": data["frames"], "scan_ms": data["scan_ms"], "strategy": data["strategy"],
                 "estimator": data["estimator"], "faults": list(self.rig.kinds),
                 "findings": [f["kind"] for f in data["findings"]]}
        trace = [{"n": f.number, "bits": f.bits, "leds": sorted(f.leds)} for f in report.fix.frames]
        message = {"type": "fix", "n": number, "report": data, "ldrs": ldr_table(self.board, report),
                   "trace": trace, "faults": list(self.rig.kinds)}
        with self._lock:
            self._history = (self._history + [entry])[-HISTORY:]
            self._last_fix = message
        self._publish(message)
        self._publish({"type": "history", "fixes": self._history})
