"""Simulated time against the wall clock for ``ledloc view``: the page's rate, pause and single step.

The bench thread calls :meth:`Pacer.wait` at every view tick (a timed action on the bench, so it runs
between two stretches of simulated time); the server's thread sets the rate, pauses, steps and stops.
A step runs, unpaced, until the floor shows another pattern and holds it for a tick: one search frame.
"""

from __future__ import annotations

import threading
import time

DEFAULT_RATE = 1.0  # simulated seconds per wall second: a fix takes as long as on the real rig
RATES = (0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0, None)  # None: as fast as the machine runs
LAG_S = 0.25  # behind the wall clock by more than this (a slow machine), pacing starts again from now
WAKE_S = 0.25  # a paused bench thread looks at the stop flag at least this often


class Stopped(Exception):  # noqa: N818 - a request to end, not an error
    """The server is stopping: the fix in progress is abandoned."""


class Pacer:
    """Rate, pause and step, shared by the bench thread and the server (thread-safe)."""

    def __init__(self, rate: float | None = DEFAULT_RATE):
        self._cond = threading.Condition()
        self._rate = rate
        self._paused = False
        self._stepping: bytes | None = None  # the pattern shown when the step started
        self._last: bytes | None = None  # the pattern of the previous tick
        self._stopped = False
        self._origin: tuple[float, float] | None = None  # (wall s, simulated s) paced from

    # -- the server's side ---------------------------------------------------------------------
    @property
    def rate(self) -> float | None:
        return self._rate

    @property
    def paused(self) -> bool:
        return self._paused

    def set_rate(self, rate: float | None) -> None:
        with self._cond:
            self._rate, self._origin = rate, None
            self._cond.notify_all()

    def set_paused(self, paused: bool) -> None:
        with self._cond:
            self._paused, self._stepping, self._origin = paused, None, None
            self._cond.notify_all()

    def step(self) -> None:
        """Run on to the next pattern on the floor, then stay paused (pauses if running)."""
        with self._cond:
            self._paused = True
            self._stepping = self._last if self._last is not None else b""
            self._cond.notify_all()

    def stop(self) -> None:
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    # -- the bench thread's side ---------------------------------------------------------------
    @property
    def holding(self) -> bool:
        """Paused and not stepping: the next wait holds the bench."""
        return self._paused and self._stepping is None

    def tick_s(self, fastest_s: float, unpaced_s: float, step_s: float, per_second: float) -> float:
        """Simulated time to the next tick: per_second ticks a wall second when paced, never less
        than fastest_s (a refresh: the shortest window a frame is averaged over); unpaced_s at the
        max rate; step_s in a step (its end is found to that resolution)."""
        rate = self._rate
        if self._stepping is not None:
            return max(fastest_s, step_s)
        if rate is None:
            return unpaced_s
        return max(fastest_s, rate / per_second)

    def shown(self, pattern: bytes) -> None:
        """The floor's pattern at this tick; a step ends once another one is shown steadily."""
        with self._cond:
            if self._stepping is not None and pattern != self._stepping and pattern == self._last:
                self._stepping = None
            self._last = pattern

    def wait(self, sim_s: float) -> None:
        """Hold the bench thread until simulated time sim_s is due; Stopped when the server stops."""
        with self._cond:
            while True:
                if self._stopped:
                    raise Stopped
                if self._paused and self._stepping is None:
                    self._origin = None
                    self._cond.wait(WAKE_S)
                    continue
                if self._rate is None or self._stepping is not None:
                    self._origin = None
                    return
                now = time.monotonic()
                if self._origin is None:
                    self._origin = (now, sim_s)
                    return
                delay = self._origin[0] + (sim_s - self._origin[1]) / self._rate - now
                if delay <= 0:
                    if delay < -LAG_S:
                        self._origin = (now, sim_s)
                    return
                self._cond.wait(min(delay, WAKE_S))

    def idle(self) -> None:
        """Between fixes simulated time stands still: pacing starts again at the next fix."""
        with self._cond:
            self._origin, self._stepping, self._last = None, None, None
