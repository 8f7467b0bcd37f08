"""Build what a bench needs — the emulator library and one board revision's images — with make.

make is incremental, so calling this before every session costs a fraction of a second when
nothing changed, and a firmware edit is always what runs. A file lock serialises concurrent
builds (pytest-xdist workers, parallel CI jobs) of the same tree.
"""

from __future__ import annotations

import fcntl
import os
import re
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

from ledloc.board.description import Board
from ledloc.paths import BUILD_DIR, EMULATOR_LIB, REPO_ROOT, firmware_dir

IMAGES = ("scanner", "robot")


class BuildError(RuntimeError):
    """make failed; the message carries its output."""


@contextmanager
def build_lock():
    """Held while make runs: one build at a time across processes (pytest-xdist workers, the commands)."""
    BUILD_DIR.mkdir(parents=True, exist_ok=True)
    with open(BUILD_DIR / ".build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


def _make(*args: str) -> None:
    cmd = ["make", "--no-print-directory", *args]
    done = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        output = done.stdout + done.stderr
        lines = output.splitlines()
        # The compiler's "file:line: error:" (or "fatal error:") first, else make's own last word.
        errors = [ln for ln in lines if re.search(r"(^|\s)(fatal )?error:", ln)]
        first = (errors or lines or [""])[0 if errors else -1]
        raise BuildError(f"make {' '.join(args)} failed: {first.strip()}\n{output[-8000:]}")


def build_emulator() -> Path:
    with build_lock():
        _make("-C", "emulator", f"BUILD_DIR={EMULATOR_LIB.parent}")
    return EMULATOR_LIB


# A process (a pytest run of ``ledloc mutate``, and its xdist workers) whose every firmware build is one
# mutant's: build_firmware without a mutation builds this one, so any bench the tests make runs it.
MUTATION_ENV = "LEDLOC_FIRMWARE_MUTATION"
MUTANTS_FILE_ENV = "LEDLOC_MUTANTS_FILE"  # the catalogue it comes from (default firmware/mutants.toml)


def build_firmware(board: Board, mutation: str | None = None,
                   catalogue: Path | None = None) -> dict[str, Path]:
    """Build (if needed) the board revision's images; returns role -> ELF path. With a mutation
    (test-only: an entry of the catalogue, default firmware/mutants.toml, see "mutants" in
    firmware/Makefile) the mutated role's image is that deliberately broken build
    (<role>-mutant-<mutation>.elf). Without one, the mutation and catalogue named by MUTATION_ENV and
    MUTANTS_FILE_ENV, if set."""
    out = firmware_dir(board.revision, board.path)
    mutation = mutation or os.environ.get(MUTATION_ENV) or None
    if catalogue is None and os.environ.get(MUTANTS_FILE_ENV):
        catalogue = Path(os.environ[MUTANTS_FILE_ENV])
    extra = [f"MUTATION={mutation}"] if mutation else []
    if mutation and catalogue:
        extra.append(f"MUTANTS_FILE={Path(catalogue).resolve()}")
    with build_lock():
        _make("-C", "firmware", f"BOARD={board.path}", f"BUILD_DIR={out}", f"PYTHON={sys.executable}", *extra)
    images = {role: out / f"{role}.elf" for role in IMAGES}
    if mutation:
        mutated = [role for role in IMAGES if (out / f"{role}-mutant-{mutation}.elf").is_file()]
        if len(mutated) != 1:
            raise BuildError(f"make MUTATION={mutation} left {len(mutated)} mutant images in {out}, not one")
        images[mutated[0]] = out / f"{mutated[0]}-mutant-{mutation}.elf"
    return images


def build_mutants(board: Board, mutations: list[str], catalogue: Path | None = None, jobs: int = 2) -> None:
    """Build (if needed) every named mutant's image in one make run, ``jobs`` compiles at a time (the
    CI gate builds its whole catalogue so, before it runs any test). A stale entry fails it, named."""
    out = firmware_dir(board.revision, board.path)
    extra = [f"MUTANTS_FILE={Path(catalogue).resolve()}"] if catalogue else []
    with build_lock():
        _make("-C", "firmware", f"-j{max(1, jobs)}", f"BOARD={board.path}", f"BUILD_DIR={out}",
              f"PYTHON={sys.executable}", f"MUTATION={' '.join(mutations)}", *extra, "images")


ARDUINO_EXAMPLES = REPO_ROOT / "examples" / "arduino"
ARDUINO_MK = Path("/usr/share/arduino/Arduino.mk")  # Debian's arduino-mk


def build_arduino_example(sketch: str) -> Path:
    """Build examples/arduino/<sketch> with Debian's arduino-core-avr and arduino-mk (ci/setup installs
    them) into build/arduino/<sketch>; returns its ELF."""
    if not (ARDUINO_EXAMPLES / sketch).is_dir():
        raise BuildError(f"no example sketch {sketch!r} in {ARDUINO_EXAMPLES}")
    if not ARDUINO_MK.is_file():
        raise BuildError(f"{ARDUINO_MK} is missing: apt-get install arduino-core-avr arduino-mk "
                         "(ci/setup does)")
    out = BUILD_DIR / "arduino" / sketch
    with build_lock():
        _make("-s", "-C", str(ARDUINO_EXAMPLES / sketch), f"OBJDIR={out}")
    return out / f"{sketch}_.elf"


def test_image(board: Board, name: str) -> Path:
    """An emulator test image from firmware/testimages/<name>.c, built for this revision."""
    path = firmware_dir(board.revision, board.path) / "test" / f"{name}.elf"
    if not path.exists():
        build_firmware(board)
    return path
