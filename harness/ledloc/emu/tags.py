"""``ledloc tag IMAGE``: the bench's .mmcu tags added to a linked ELF, for images built elsewhere.

The record (docs/own-firmware.md, "Tags") is built from the board file (MCU, F_CPU, revision) and the
role asked for, with the tag numbers read from where they are defined: simavr's
<simavr/avr/avr_mcu_section.h> (MCU name, F_CPU) and firmware/common/ledloc_mmcu_tags.h (ledloc's).
avr-objcopy adds it as a section that takes no memory of the MCU, at the address the bench expects,
so a HEX file made from the tagged ELF is the same as before.
"""

from __future__ import annotations

import re
import struct
import subprocess
from functools import cache
from pathlib import Path

from ledloc.board.description import Board
from ledloc.paths import REPO_ROOT

LEDLOC_TAGS_H = REPO_ROOT / "firmware" / "common" / "ledloc_mmcu_tags.h"
SIMAVR_TAGS_H = Path("/usr/include/simavr/avr/avr_mcu_section.h")  # libsimavr-dev
ELF_MAGIC = b"\x7fELF"
OBJCOPY_TIMEOUT_S = 60


class TagError(RuntimeError):
    """The image cannot be tagged (not an ELF, tagged already, avr-objcopy failed)."""


@cache
def tag_numbers() -> dict[str, int]:
    """Tag numbers and record constants: simavr's enum (its order gives the numbers) and ledloc's
    #defines."""
    simavr = SIMAVR_TAGS_H.read_text()
    enum = re.search(r"enum\s*\{([^}]*AVR_MMCU_TAG_NAME[^}]*)\}", simavr)
    if not enum:
        raise TagError(f"{SIMAVR_TAGS_H} has no AVR_MMCU_TAG enum")
    names = [item.split("=")[0].strip() for item in enum.group(1).split(",") if item.strip()]
    numbers = {name: index for index, name in enumerate(names)}
    ledloc = LEDLOC_TAGS_H.read_text()
    for name, value in re.findall(r"#define (LEDLOC_MMCU_\w+)\s+(0x[0-9A-Fa-f]+|\d+)", ledloc):
        numbers[name] = int(value, 0)
    return numbers


@cache
def section_name() -> str:
    found = re.search(r'#define LEDLOC_MMCU_SECTION_NAME\s+"([^"]+)"', LEDLOC_TAGS_H.read_text())
    if not found:
        raise TagError(f"{LEDLOC_TAGS_H} defines no LEDLOC_MMCU_SECTION_NAME")
    return found.group(1)


def _string(tag: int, text: str, length: int) -> bytes:
    data = text.encode()
    if len(data) >= length:
        raise TagError(f"{text!r} does not fit a {length}-byte tag")
    return bytes([tag, length]) + data.ljust(length, b"\0")


def record(board: Board, role: str) -> bytes:
    """The .mmcu section for an image of `role` on this board."""
    controllers = {c.role: c for c in board.controllers}
    if role not in controllers:
        raise TagError(f"no role {role!r} on {board.revision} (roles: {', '.join(controllers)})")
    mcu, n = controllers[role], tag_numbers()
    length = n["LEDLOC_MMCU_STRING_LEN"]
    return b"".join([
        _string(n["AVR_MMCU_TAG_NAME"], mcu.mcu, length),
        bytes([n["AVR_MMCU_TAG_FREQUENCY"], 4]) + struct.pack("<I", mcu.f_cpu_hz),
        _string(n["LEDLOC_MMCU_TAG_BOARD"], board.revision, length),
        _string(n["LEDLOC_MMCU_TAG_ROLE"], role, length),
    ])


def _has_section(elf: Path, name: str) -> bool:
    done = subprocess.run(["avr-objdump", "-h", str(elf)], capture_output=True, text=True,
                          timeout=OBJCOPY_TIMEOUT_S)
    return bool(re.search(rf"^\s*\d+\s+{re.escape(name)}\s", done.stdout, re.M))


def tag(image: Path, board: Board, role: str, output: Path | None = None) -> Path:
    """Write `image` with the tags to `output` (default: in place); returns the path written."""
    image = Path(image)
    with open(image, "rb") as f:
        magic = f.read(len(ELF_MAGIC))
    if magic != ELF_MAGIC:
        raise TagError(f"{image} is not an ELF (an Intel HEX file has no sections: tag the ELF it was "
                       "made from, or load the HEX as it is, with one warning)")
    n, name = tag_numbers(), section_name()
    if _has_section(image, name):
        raise TagError(f"{image} already has a {name} section: relink it without (or with it at "
                       f"0x{n['LEDLOC_MMCU_SECTION_ADDR']:x}, docs/own-firmware.md)")
    out = Path(output) if output else image
    section = out.with_name(out.name + ".mmcu")
    section.write_bytes(record(board, role))
    try:
        done = subprocess.run(
            ["avr-objcopy", "--add-section", f"{name}={section}", "--set-section-flags",
             f"{name}=contents,readonly,data", "--change-section-address",
             f"{name}=0x{n['LEDLOC_MMCU_SECTION_ADDR']:x}", str(image), str(out)],
            capture_output=True, text=True, timeout=OBJCOPY_TIMEOUT_S)
    finally:
        section.unlink(missing_ok=True)
    if done.returncode != 0:
        raise TagError(f"avr-objcopy failed on {image}: {done.stderr.strip()}")
    return out
