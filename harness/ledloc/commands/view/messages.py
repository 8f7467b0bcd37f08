"""What a page may send to ``ledloc view`` over its websocket: one JSON object a message, checked here
before anything reaches the bench. A message that is not one of these gets an error reply naming what
is wrong; the server and the bench go on as before.

  {"type": "fix"}                                         run one fix with the current settings
  {"type": "pose", "x": X, "y": Y, "heading": DEG}        the robot's true pose (pitches, degrees)
  {"type": "settings", "strategy": S, "estimator": E|null} the pipeline of the next fixes
  {"type": "environment", "ambient_lux": L, "height_mm": H, "noise_mv": N}
  {"type": "faults", "kinds": [KIND, ...]}                the fault toggles that are on (FAULT_TOGGLES)
  {"type": "rate", "rate": R|null}                        simulated s per wall s (null: unpaced)
  {"type": "pause", "paused": true|false}
  {"type": "step"}                                        run to the next pattern on the floor, pause
"""

from __future__ import annotations

import json
import math
from typing import Any

from ledloc.board.description import Board
from ledloc.host.locate import ESTIMATORS, STRATEGIES

MAX_MESSAGE_BYTES = 4096
RATE_MIN, RATE_MAX = 0.01, 100.0
AMBIENT_MAX_LUX = 100_000.0  # the ldr part's and the ambient-step fault's limit
HEIGHT_MAX_MM = 50.0
NOISE_MAX_MV = 1000.0  # the ldr-noise fault's limit

# One toggle per fault plan kind (ledloc.faults.plan.KINDS): the fault it installs, chosen to show
# on rev-a's default pose (the latch-stuck row is within LDR 4's reach, the dead LED under LDR 0).
FAULT_TOGGLES: dict[str, dict[str, Any]] = {
    "radio-loss": {"probability": 0.3},
    "radio-corrupt": {"probability": 0.3},
    "radio-delay": {"delay_us": 2000.0},
    "radio-burst": {"p_enter": 0.05, "p_leave": 0.3, "loss": 1.0},
    "robot-absent": {},
    "robot-reset": {"at_ms": 500.0, "cause": "brown-out", "hold_ms": 20.0},
    "ambient-step": {"lux": 2000.0},
    "flicker": {"mains_hz": 50, "depth": 0.3},
    "ldr-noise": {"mv": 30.0},
    "ldr-dead": {"sensor": 2},
    "ldr-stuck": {"sensor": 3, "ohm": 1000.0},
    "latch-stuck": {"latch": 1, "bit": 0, "level": 1},
    "column-dead": {"output": 3},
    "led-dead": {"row": 10, "col": 9},
}


class BadMessage(ValueError):
    """A page's message that is not a request ledloc view takes; the text is the reply."""


def _number(msg: dict, key: str, low: float, high: float) -> float:
    value = msg.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise BadMessage(f"{msg['type']}: {key} must be a finite number, got {value!r}")
    if not low <= value <= high:
        raise BadMessage(f"{msg['type']}: {key} must be in [{low:g}, {high:g}], got {value!r}")
    return float(value)


def _keys(msg: dict, *allowed: str) -> None:
    unknown = sorted(set(msg) - {"type", *allowed})
    if unknown:
        raise BadMessage(f"{msg['type']}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")


def parse(text: str | bytes, board: Board) -> dict[str, Any]:
    """The request in a page's message, every value checked (BadMessage says what is wrong)."""
    if len(text) > MAX_MESSAGE_BYTES:
        raise BadMessage(f"a message is at most {MAX_MESSAGE_BYTES} bytes, got {len(text)}")
    try:
        msg = json.loads(text)
    except (ValueError, UnicodeDecodeError) as exc:
        raise BadMessage(f"not JSON: {exc}") from None
    if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
        raise BadMessage('a message is a JSON object with a "type" string')
    kind = msg["type"]
    m = board.matrix
    if kind in ("fix", "step"):
        _keys(msg)
        return {"type": kind}
    if kind == "pose":
        _keys(msg, "x", "y", "heading")
        return {"type": kind, "x": _number(msg, "x", -0.5, m.cols - 0.5),
                "y": _number(msg, "y", -0.5, m.rows - 0.5), "heading": _number(msg, "heading", -360, 360)}
    if kind == "settings":
        _keys(msg, "strategy", "estimator")
        if msg.get("strategy") not in STRATEGIES:
            raise BadMessage(f"settings: strategy must be one of {', '.join(STRATEGIES)}, "
                             f"got {msg.get('strategy')!r}")
        if msg.get("estimator") is not None and msg["estimator"] not in ESTIMATORS:
            raise BadMessage(f"settings: estimator must be null or one of {', '.join(ESTIMATORS)}, "
                             f"got {msg['estimator']!r}")
        return {"type": kind, "strategy": msg["strategy"], "estimator": msg.get("estimator")}
    if kind == "environment":
        _keys(msg, "ambient_lux", "height_mm", "noise_mv")
        return {"type": kind, "ambient_lux": _number(msg, "ambient_lux", 0.0, AMBIENT_MAX_LUX),
                "height_mm": _number(msg, "height_mm", 0.1, HEIGHT_MAX_MM),
                "noise_mv": _number(msg, "noise_mv", 0.0, NOISE_MAX_MV)}
    if kind == "faults":
        _keys(msg, "kinds")
        kinds = msg.get("kinds")
        if not isinstance(kinds, list) or not all(isinstance(k, str) and k in FAULT_TOGGLES for k in kinds):
            raise BadMessage(f"faults: kinds must be a list of {', '.join(FAULT_TOGGLES)}, got {kinds!r}")
        return {"type": kind, "kinds": sorted(set(kinds))}
    if kind == "rate":
        _keys(msg, "rate")
        rate = None if msg.get("rate") is None else _number(msg, "rate", RATE_MIN, RATE_MAX)
        return {"type": kind, "rate": rate}
    if kind == "pause":
        _keys(msg, "paused")
        if not isinstance(msg.get("paused"), bool):
            raise BadMessage(f"pause: paused must be true or false, got {msg.get('paused')!r}")
        return {"type": kind, "paused": msg["paused"]}
    raise BadMessage(f"unknown message type {kind!r} (known: fix, pose, settings, environment, faults, "
                     "rate, pause, step)")
