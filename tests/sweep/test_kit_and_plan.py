"""What a sweep's workers are given and what a sweep plan says, without a cluster: a worker that
cannot load the emulator library is refused naming the missing library; another ledloc is refused;
a plan's board-file key lands in the variant board file (read back by tomllib); a malformed plan exits
2 naming the key before any cluster starts; the progress bar draws only on a terminal."""

from __future__ import annotations

import io
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from ledloc.board.description import load_board
from ledloc.commands.sweep import set_key
from ledloc.paths import REPO_ROOT
from ledloc.runs.kit import BoardRef, Kit, KitError, fingerprint
from ledloc.runs.sweep import Progress

pytestmark = pytest.mark.board_independent


def _library_needing(tmp_path: Path, soname: str) -> bytes:
    """A shared library linked against ``soname``, which is then removed: dlopen must fail on it."""
    (tmp_path / "dep.c").write_text("int dep(void) { return 1; }\n")
    (tmp_path / "lib.c").write_text("int dep(void);\nint lle_api_version(void) { return dep(); }\n")
    subprocess.run(["gcc", "-shared", "-fPIC", f"-Wl,-soname,{soname}", "-o", tmp_path / soname,
                    tmp_path / "dep.c"], check=True)
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", tmp_path / "emu.so", tmp_path / "lib.c",
                    f"-L{tmp_path}", f"-l:{soname}"], check=True)
    (tmp_path / soname).unlink()
    return (tmp_path / "emu.so").read_bytes()


def _kit(emulator: bytes, client: str) -> Kit:
    return Kit(emulator, {}, (BoardRef("0123456789abcdef", "k", "rev-a"),), client)


def test_a_worker_that_cannot_load_the_emulator_is_refused_naming_what_is_missing(tmp_path: Path) -> None:
    kit = _kit(_library_needing(tmp_path, "libsimavr-missing.so.2"), fingerprint())
    with pytest.raises(KitError, match=r"cannot load the emulator library .*libsimavr-missing\.so\.2.*"
                                       r"apt-get install libsimavr2"):
        kit.unpack(tmp_path / "cache")
    with pytest.raises(KitError, match="libsimavr-missing"):  # a task there says the same
        kit.refs[0].open()


def test_another_ledloc_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    kit = _kit(b"not read", "ledloc 0.0.9 (000000000000)")
    with pytest.raises(KitError, match=r"runs ledloc .* the sweep's client ledloc 0\.0\.9"):
        kit.unpack(tmp_path / "cache")
    assert not (tmp_path / "cache").exists()


def test_a_board_key_lands_in_the_variant_and_nothing_else_changes() -> None:
    board = load_board("rev-a")
    text = set_key(board.source_bytes.decode(), "robot.ldr.gamma", 0.61)
    before, after = tomllib.loads(board.source_bytes.decode()), tomllib.loads(text)
    assert after["robot"]["ldr"]["gamma"] == 0.61 != before["robot"]["ldr"]["gamma"]
    after["robot"]["ldr"]["gamma"] = before["robot"]["ldr"]["gamma"]
    assert after == before


def test_a_key_in_another_section_is_not_taken_for_it() -> None:
    text = "[a]\nx = 1\n[b]\nx = 2  # kept\n"
    assert set_key(text, "b.x", 5) == "[a]\nx = 1\n[b]\nx = 5  # kept\n"
    with pytest.raises(KeyError):
        set_key(text, "c.x", 5)


@pytest.mark.parametrize(("plan", "named"), [
    ('poses = 2\n[grid]\n"robot.no_such_key" = [1]\n', "grid.robot.no_such_key: no such key in rev-a.toml"),
    ("poses = 0\n", "poses: wants an integer >= 1"),
    ('strategy = "spiral"\n', "strategy: 'spiral' is not one of"),
    ('poses = 2\n[grid]\nfaults = ["missing.toml"]\n', "grid.faults:"),
    ('poses = 2\n[grid]\n"robot.sensor_count" = [0]\n', "robot.sensor_count"),
])
def test_a_malformed_plan_exits_2_naming_the_key(tmp_path: Path, plan: str, named: str) -> None:
    (tmp_path / "plan.toml").write_text(plan)
    done = subprocess.run([sys.executable, "-m", "ledloc", "sweep", str(tmp_path / "plan.toml"), "--out",
                           str(tmp_path / "out")], cwd=REPO_ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and named in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize(("stream", "drawn"), [(Terminal(), True), (io.StringIO(), False)])
def test_the_progress_bar_draws_only_on_a_terminal(stream: io.StringIO, drawn: bool) -> None:
    bar = Progress("sweep", 2, stream)
    bar.step()
    bar.step()
    assert (stream.getvalue().endswith("2/2  ") or "] 2/2" in stream.getvalue()) is drawn


def test_an_unreachable_scheduler_is_one_line_naming_it(tmp_path: Path) -> None:
    (tmp_path / "plan.toml").write_text("poses = 2\n")
    done = subprocess.run([sys.executable, "-m", "ledloc", "sweep", str(tmp_path / "plan.toml"),
                           "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path / "out")], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 3 and "Traceback" not in done.stderr
    assert done.stderr.startswith("ledloc sweep: cannot reach the Dask scheduler at tcp://127.0.0.1:1")
