"""Where the repository's sources and build outputs are (one place, so nothing else guesses).

The firmware, the emulator's C sources and the board files are the repository's, not the Python
package's: an editable install (``pip install -e .``) finds them beside the package; any other
install (``pip install .``) finds them through ``LEDLOC_REPO`` or as the current directory or one of
its parents (a clone: it holds ``fixtures/boards`` and ``firmware/Makefile``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def _is_repo(path: Path) -> bool:
    return (path / "fixtures" / "boards").is_dir() and (path / "firmware" / "Makefile").is_file()


def _repo_root() -> Path:
    if "LEDLOC_REPO" in os.environ:
        return Path(os.environ["LEDLOC_REPO"]).resolve()
    beside = Path(__file__).resolve().parents[2]  # harness/ledloc/paths.py in a clone
    if _is_repo(beside):
        return beside
    here = Path.cwd().resolve()
    for folder in (here, *here.parents):
        if _is_repo(folder):
            return folder
    return beside  # no clone in sight: what needs one (a build) says which files it missed


REPO_ROOT = _repo_root()
BUILD_DIR = Path(os.environ.get("LEDLOC_BUILD_DIR", REPO_ROOT / "build"))
EMULATOR_LIB = BUILD_DIR / "emulator" / "libledloc_emu.so"


BOARDS_DIR = REPO_ROOT / "fixtures" / "boards"


def firmware_dir(revision: str, board_file: Path) -> Path:
    """The build folder of one board file's images: build/firmware/<revision> for the project's own
    fixtures/boards/<revision>.toml, and a folder of its own (named by the file's path) for any other
    file, so two files that claim the same revision never share generated headers."""
    path = Path(board_file).resolve()
    if path == (BOARDS_DIR / f"{revision}.toml").resolve():
        return BUILD_DIR / "firmware" / revision
    tag = hashlib.sha256(str(path).encode()).hexdigest()[:10]
    return BUILD_DIR / "firmware" / f"{revision}-{tag}"
