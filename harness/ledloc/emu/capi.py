"""ctypes binding of the emulator library (emulator/include/ledloc_emu.h), one declaration per call.

This module only mirrors the C API; `ledloc.emu.bench` builds the bench users see on top of it.
"""

from __future__ import annotations

import ctypes
from ctypes import (
    POINTER,
    c_char,
    c_char_p,
    c_int,
    c_int64,
    c_long,
    c_size_t,
    c_uint8,
    c_uint32,
    c_uint64,
    c_void_p,
)
from functools import cache
from pathlib import Path

from ledloc.board import firmware
from ledloc.paths import EMULATOR_LIB

API_VERSION = 1

# Status codes of enum lle_status.
LLE_OK = 0
LLE_ERR_ARG = -1
LLE_ERR_ELF = -2
LLE_ERR_CRASH = -3
LLE_ERR_HALT = -4
LLE_ERR_CAUSALITY = -5
LLE_ERR_SYS = -6
LLE_ERR_SIMAVR = -7
LLE_ERR_STRICT = -8
LLE_ERR_UART = -9

# enum lle_reset_cause by name, in the enum's order (the facts file keeps its keys sorted)
RESET_CAUSES: dict[str, int] = dict(sorted(firmware.facts()["reset_causes"].items(),
                                           key=lambda item: item[1]))

u8p = POINTER(c_uint8)
u32p = POINTER(c_uint32)
u64p = POINTER(c_uint64)

# name: (restype, argtypes)
_SIGNATURES: dict[str, tuple[object, list[object]]] = {
    "lle_api_version": (c_int, []),
    "lle_bench_new": (c_void_p, [c_uint64]),
    "lle_bench_free": (None, [c_void_p]),
    "lle_bench_error": (c_char_p, [c_void_p]),
    "lle_bench_set_quantum_ns": (c_int, [c_void_p, c_uint64]),
    "lle_bench_quantum_ns": (c_uint64, [c_void_p]),
    "lle_bench_set_strict": (None, [c_void_p, c_int]),
    "lle_bench_set_batch_cycles": (c_int, [c_void_p, c_uint64]),
    "lle_bench_add_board": (
        c_int,
        [c_void_p, c_char_p, c_char_p, c_char_p, c_uint32, c_char_p, c_char_p, c_uint32, c_uint32, c_uint32],
    ),
    "lle_bench_board_count": (c_int, [c_void_p]),
    "lle_bench_board_index": (c_int, [c_void_p, c_char_p]),
    "lle_bench_run_until": (c_int, [c_void_p, c_uint64]),
    "lle_bench_run_until_uart_byte": (c_int, [c_void_p, c_uint64, c_int, c_size_t, c_int]),
    "lle_bench_now_ns": (c_uint64, [c_void_p]),
    "lle_board_now_ns": (c_uint64, [c_void_p, c_int]),
    "lle_board_cycles": (c_uint64, [c_void_p, c_int]),
    "lle_board_frequency": (c_uint32, [c_void_p, c_int]),
    "lle_board_pc": (c_uint32, [c_void_p, c_int]),
    "lle_board_sleep_cycles": (c_uint64, [c_void_p, c_int]),
    "lle_board_slices": (c_uint64, [c_void_p, c_int]),
    "lle_board_steps": (c_uint64, [c_void_p, c_int]),
    "lle_board_pin": (c_int, [c_void_p, c_int, c_char, c_int]),
    "lle_board_reset": (c_int, [c_void_p, c_int, c_int, c_uint64]),
    "lle_board_resets": (c_int64, [c_void_p, c_int]),
    "lle_board_stack_peak": (c_int64, [c_void_p, c_int, c_uint32]),
    "lle_eeprom_read": (c_int, [c_void_p, c_int, c_uint32, c_char_p, c_size_t]),
    "lle_eeprom_write": (c_int, [c_void_p, c_int, c_uint32, c_char_p, c_size_t]),
    "lle_uart_set_baud": (c_int, [c_void_p, c_int, c_uint32]),
    "lle_uart_set_format": (c_int, [c_void_p, c_int, c_int, c_char]),
    "lle_board_warning": (c_char_p, [c_void_p, c_int]),
    "lle_uart_write": (c_int, [c_void_p, c_int, c_char_p, c_size_t]),
    "lle_uart_read": (c_size_t, [c_void_p, c_int, c_char_p, c_size_t]),
    "lle_uart_available": (c_size_t, [c_void_p, c_int]),
    "lle_uart_find": (c_long, [c_void_p, c_int, c_uint8, POINTER(c_uint64)]),
    "lle_uart_host_pending": (c_size_t, [c_void_p, c_int]),
    "lle_uart_discard_host_pending": (None, [c_void_p, c_int]),
    "lle_uart_oldest_ns": (c_uint64, [c_void_p, c_int]),
    "lle_uart_open_pty": (c_int, [c_void_p, c_int, c_char_p, c_size_t]),
    "lle_gdb_attach": (c_int, [c_void_p, c_int, c_int]),
    "lle_uart_pump_pty": (c_int, [c_void_p, c_int]),
    "lle_uart_close_pty": (None, [c_void_p, c_int]),
    "lle_bench_run_paced": (c_int, [c_void_p, c_uint64, u64p, c_uint64]),
    "lle_link_pin": (c_int, [c_void_p, c_int, c_char, c_int, c_int, c_char, c_int, c_uint64]),
    "lle_link_trace": (c_size_t, [c_void_p, u64p, u64p, c_size_t]),
    "lle_part_add": (c_int, [c_void_p, c_int, c_char_p, c_char_p, c_char_p]),
    "lle_part_set": (c_int, [c_void_p, c_char_p, c_char_p]),
    "lle_part_reports": (c_int64, [c_void_p, c_char_p]),
    "lle_irq_connect": (c_int, [c_void_p, c_char_p, c_char_p]),
    "lle_irq_raise": (c_int, [c_void_p, c_char_p, c_uint32, c_int]),
    "lle_irq_value": (c_int64, [c_void_p, c_char_p]),
    "lle_irq_floating": (c_int, [c_void_p, c_char_p]),
    "lle_matrix_timeline": (c_size_t, [c_void_p, c_char_p, u64p, u8p, c_size_t]),
    "lle_matrix_forget": (c_int, [c_void_p, c_char_p]),
    "lle_watch_irq": (c_int, [c_void_p, c_char_p]),
    "lle_watch_trace": (c_size_t, [c_void_p, c_int, u64p, u32p, c_size_t]),
    "lle_log_read": (c_size_t, [c_void_p, c_char_p, c_size_t]),
}


class EmulatorLibraryError(RuntimeError):
    """The emulator library is missing, stale or of another API version."""


def declare(signatures: dict[str, tuple[object, list[object]]]) -> None:
    """Add a subsystem's functions (ledloc.emu.light, ledloc.emu.air ...) to the binding."""
    _SIGNATURES.update(signatures)
    if library.cache_info().currsize:
        _apply(library(), signatures)


def _apply(lib: ctypes.CDLL, signatures: dict[str, tuple[object, list[object]]]) -> None:
    for name, (restype, argtypes) in signatures.items():
        fn = getattr(lib, name)
        fn.restype = restype
        fn.argtypes = argtypes


_library_path = EMULATOR_LIB  # use_library() points a process at another copy (a sweep worker's)


def use_library(path: Path) -> None:
    """Load the emulator library from ``path`` from now on (a sweep worker's copy, shipped by content:
    ledloc.runs.sweep). Benches opened before keep working only if they are closed first."""
    global _library_path
    if Path(path) != _library_path:
        _library_path = Path(path)
        library.cache_clear()


@cache
def library() -> ctypes.CDLL:
    """Load the library once per process and declare every function's types."""
    path = _library_path
    if not path.exists():
        raise EmulatorLibraryError(f"{path} is missing: build it with `make -C emulator`")
    lib = ctypes.CDLL(str(path))
    _apply(lib, _SIGNATURES)
    if lib.lle_api_version() != API_VERSION:
        raise EmulatorLibraryError(
            f"{path} has API version {lib.lle_api_version()}, the harness needs {API_VERSION}: rebuild it"
        )
    return lib
