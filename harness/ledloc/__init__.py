"""ledloc: firmware, emulator and hardware-in-the-loop harness for an LED-floor robot positioning system.

The package is in layers; each imports only the layers below it (checked by the suite:
tests/harness/test_layers.py, the import-linter contract in pyproject.toml):

- ``ledloc.commands`` — the ``ledloc`` command, one module per subcommand;
- ``ledloc.testing`` — the pytest plugin and hypothesis strategies (the only layer that imports
  pytest or hypothesis);
- ``ledloc.runs`` — fixes run and judged: the emulated rig's bring-up, the oracle against the
  reference, the sweep engine (Dask), many seeded fixes, the hardware-fault survey;
- ``ledloc.faults`` — fault plans as data, installed on a bench, and what the reference says a fault
  does to a scan;
- ``ledloc.emu`` (the emulated bench: ctypes bindings, parts' Python faces, VCD, python-can),
  ``ledloc.host`` (serial ports, the scanner client, the LOC reply) and ``ledloc.build`` (make);
- ``ledloc.board`` (board files, MCU data, header generator, firmware facts, wiring maps) and
  ``ledloc.reference`` (the independent geometry: numpy only, nothing else of ledloc);
- ``ledloc.paths`` — where the repository's sources and build outputs are.

The names most users need are re-exported here, loaded on first use so that importing a lower layer
(``import ledloc.reference``) loads nothing above it.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Bench": "ledloc.emu.bench", "BenchError": "ledloc.emu.bench", "BoardCrashed": "ledloc.emu.bench",
    "BoardImage": "ledloc.emu.bench", "FirmwareMismatch": "ledloc.emu.bench",
    "SimTimeout": "ledloc.emu.bench",
    "Board": "ledloc.board", "BoardError": "ledloc.board", "board_names": "ledloc.board",
    "load_board": "ledloc.board",
    "BuildError": "ledloc.build", "build_emulator": "ledloc.build", "build_firmware": "ledloc.build",
    "CommandFailed": "ledloc.host.client", "Identity": "ledloc.host.client",
    "ProtocolError": "ledloc.host.client", "Reply": "ledloc.host.client",
    "ReplyTimeout": "ledloc.host.client", "ScannerClient": "ledloc.host.client",
    "EmulatedSerial": "ledloc.emu.serial", "port_url": "ledloc.emu.serial",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'ledloc' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
