"""``ledloc check-board FILE``: a board revision checked before it is fabricated.

Static (from the file and the chips' datasheets): the loader's rules (pin conflicts, pin capabilities
such as ADC6/7 analog-only and the fixed SPI/UART pins); drive limits (each 74HC574 output and
package, each column sink); a pull-down on the decoder's E3 (the floor dark while the scanner is in
reset); the frame hold the LDR constants need against the scan budget.
Emulated (the revision's own firmware, built from its file and run): each image keeps the board's
headroom (flash below the bootloader less flash_headroom_bytes; RAM less ram_headroom_bytes); the
refresh ISR's measured cost against the phase period at the board's refresh rate.

Each check gives a Finding; the report lists them all and a violation makes the exit status 1.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

from ledloc.board.chip_limits import HC574_OUTPUT_MAX_MA, HC574_OUTPUTS, HC574_PACKAGE_MAX_MA
from ledloc.board.description import Board, BoardError, load_board
from ledloc.build import BuildError, build_firmware
from ledloc.host.locate import DEFAULT_STRATEGY, worst_case_frames

ISR_MAX_SHARE = 0.5      # the refresh ISR may take at most half of each phase: the rest is the main loop's
ISR_MEASURE_S = 0.2      # simulated time the ISR cost is averaged over
FLASH_SECTIONS = (".text", ".data")
RAM_SECTIONS = (".data", ".bss", ".noinit")


@dataclass(frozen=True)
class Finding:
    check: str
    ok: bool
    detail: str


def drive_findings(board: Board) -> list[Finding]:
    m = board.matrix
    # In a phase each latch output lights the one LED of its row in that phase's column (wiring).
    per_output = m.led_current_ma
    per_package = HC574_OUTPUTS * m.led_current_ma
    per_column = m.rows * m.led_current_ma  # a column's sink carries every row's LED
    return [
        Finding("latch output current", per_output <= HC574_OUTPUT_MAX_MA,
                f"{per_output:g} mA per 74HC574 output (limit {HC574_OUTPUT_MAX_MA:g} mA)"),
        Finding("latch package current", per_package <= HC574_PACKAGE_MAX_MA,
                f"{HC574_OUTPUTS} outputs x {m.led_current_ma:g} mA = {per_package:g} mA per 74HC574 "
                f"(limit {HC574_PACKAGE_MAX_MA:g} mA)"),
        Finding("column sink current", per_column <= m.column_sink_max_ma,
                f"{m.rows} LEDs x {m.led_current_ma:g} mA = {per_column:g} mA per column sink "
                f"(column_sink_max_ma {m.column_sink_max_ma:g})"),
    ]


def reset_findings(board: Board) -> list[Finding]:
    """While the scanner is in reset its pins are tri-stated (ATmega328P §14.2.1, §10.2): a CMOS input
    with no pull keeps its last level, so E3 left high keeps one column lit at 100 % duty through the
    reset hold and the firmware's start-up. A pull-down on E3 switches the decoder off instead."""
    pull = board.scanner.pulls.get("decoder_e3")
    if pull == "down":
        detail = '[scanner.pulls] decoder_e3 = "down": the floor goes dark while the scanner is in reset'
    else:
        detail = (f"[scanner.pulls] names {'a pull-up' if pull else 'no pull-down'} on decoder_e3: a scanner "
                  "reset while E3 is high keeps one column lit at 100 % duty until the firmware drives E3")
    return [Finding("decoder E3 pull-down", pull == "down", detail)]


def timing_findings(board: Board) -> list[Finding]:
    from ledloc.reference.optics import Model

    hold_s = Model.from_board(board).frame_hold_s()
    frames = worst_case_frames(DEFAULT_STRATEGY, board.matrix.rows, board.matrix.cols)
    refresh_s = 1 / board.matrix.refresh_hz
    radio_s = board.radio.reply_timeout_ms / 1000  # a frame's exchange within one reply timeout
    need_s = frames * (hold_s + refresh_s + radio_s)
    budget_s = board.timing.scan_budget_ms / 1000
    return [Finding("frame hold vs scan budget", need_s <= budget_s,
                    f"{frames} frames x (hold {hold_s * 1e3:.0f} ms the LDR constants need + refresh "
                    f"{refresh_s * 1e3:.1f} ms + radio {radio_s * 1e3:.0f} ms) = {need_s:.2f} s "
                    f"(scan_budget_ms {board.timing.scan_budget_ms})")]


def section_sizes(elf: Path) -> dict[str, int]:
    out = subprocess.run(["avr-size", "-A", str(elf)], capture_output=True, text=True, check=True).stdout
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\S+)\s+(\d+)\s+\d+", out, re.M)}


def memory_findings(board: Board, images: dict[str, Path]) -> list[Finding]:
    findings = []
    for controller in board.controllers:
        sizes = section_sizes(images[controller.role])
        flash = sum(sizes.get(s, 0) for s in FLASH_SECTIONS)
        ram = sum(sizes.get(s, 0) for s in RAM_SECTIONS)
        image, c = images[controller.role].name, controller
        findings.append(Finding(
            f"{c.role} flash", flash <= c.flash_limit_bytes,
            f"{image}: {flash} B, limit {c.flash_limit_bytes} B ({c.program_bytes} B below the "
            f"{c.bootloader_bytes} B bootloader less flash_headroom_bytes {c.flash_headroom_bytes}); "
            f"{c.program_bytes - flash} B free"))
        findings.append(Finding(
            f"{c.role} RAM (static)", ram <= c.ram_limit_bytes,
            f"{image}: {ram} B, limit {c.ram_limit_bytes} B ({c.mcu_spec.sram_bytes} B less "
            f"ram_headroom_bytes {c.ram_headroom_bytes}), the stack not counted"))
    return findings


def isr_finding(board: Board, images: dict[str, Path]) -> Finding:
    from ledloc.runs.bringup import emulated_scanner

    m = board.matrix
    with emulated_scanner(board, images) as (bench, client):
        client.require("SHOW ALL")  # every latch byte 0xFF: the refresh's longest path
        cycles, asleep = bench.cycles("scanner"), bench.sleep_cycles("scanner")
        bench.run_for(ISR_MEASURE_S)
        awake = (bench.cycles("scanner") - cycles) - (bench.sleep_cycles("scanner") - asleep)
    phases = ISR_MEASURE_S * m.refresh_hz * m.decoder_phases
    per_phase = awake / phases  # everything awake: the ISR and the wake-ups it causes
    budget = board.scanner.f_cpu_hz / (m.refresh_hz * m.decoder_phases)
    return Finding("refresh ISR vs phase period", per_phase <= ISR_MAX_SHARE * budget,
                   f"{per_phase:.0f} cycles awake per phase (measured) of {budget:.0f} "
                   f"({m.refresh_hz} Hz x {m.decoder_phases} phases; limit {ISR_MAX_SHARE:.0%})")


def check(path: str | Path) -> list[Finding]:
    """Every check of one board file; a file the loader refuses is one failed finding."""
    try:
        board = load_board(path)
    except BoardError as exc:
        return [Finding("board file", False, str(exc).splitlines()[0])]
    findings = [Finding("board file", True, f"{board.revision}: loads (pins, capabilities, wiring)")]
    findings += drive_findings(board) + reset_findings(board) + timing_findings(board)
    try:
        images = build_firmware(board)
    except BuildError as exc:
        return [*findings, Finding("firmware build", False, build_reason(str(exc)))]
    findings.append(Finding("firmware build", True, "both images build from the generated headers"))
    findings += memory_findings(board, images)
    findings.append(isr_finding(board, images))
    return findings


def build_reason(message: str) -> str:
    """The line of a failed build that says why: a static assertion, a linker overflow, an #error."""
    for pattern in (r"size-report: (.+)", r"static assertion failed: \"?([^\"\n]+)",
                    r"(region `\S+' overflowed by \d+ bytes)",
                    r"#error \"?([^\"\n]+)", r"error: (.+)"):
        found = re.search(pattern, message)
        if found:
            return found.group(1).strip()
    return message.strip().splitlines()[-1] if message.strip() else "the build failed"


def report(findings: list[Finding]) -> str:
    width = max(len(f.check) for f in findings)
    return "\n".join(f"{'ok  ' if f.ok else 'FAIL'}  {f.check:<{width}}  {f.detail}" for f in findings)
