"""The API reference (docs/api) as CI builds it: Sphinx with -W, so a docstring that is not valid
reStructuredText fails the build; every module of the package, the key objects (Bench, ScannerClient,
every field of Fix) and the plugin's options, fixtures and markers have an entry.

The expected names are the code's own (the modules on disk, the dataclass's fields, the classes'
public methods) or the plugin's documented interface as users meet it (the README's fixtures and
options), not the build's output.
"""

from __future__ import annotations

import dataclasses
import os
import pkgutil
import posixpath
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from sphinx.util.inventory import InventoryFile

import ledloc
from ledloc.emu.bench import Bench
from ledloc.host.client import ScannerClient
from ledloc.host.locate import Fix
from ledloc.paths import REPO_ROOT

pytestmark = [pytest.mark.board_independent, pytest.mark.heavy]

DOCS = REPO_ROOT / "docs" / "api"
HARNESS = REPO_ROOT / "harness"
TIMEOUT_S = 300
LAYER_PAGES = ("package", "board", "reference", "emu", "host", "faults", "runs", "testing", "commands")
FIXTURES = ("ledloc_settings", "board", "firmware", "bench", "scanner_port", "scanner", "dut", "vcd_recorder")
OPTIONS = ("--bench", "--port", "--board", "--bench-seed", "--artefacts", "--ledloc-vcd")
MARKERS = ("emulator_only",)
COMMANDS = ("localize", "trace", "run", "study", "check-board", "tag", "compare-boards", "bench", "identify",
            "emulate", "view")


def sphinx_build(source: Path, out: Path, pythonpath: Path | None = None,
                 keep_going: bool = True) -> subprocess.CompletedProcess[str]:
    """sphinx-build -W as CI runs it (keep_going: report every warning, not only the first)."""
    env = dict(os.environ)
    if pythonpath is not None:  # before the editable install's .pth entry: that copy is documented
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(pythonpath), env.get("PYTHONPATH"))))
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", *(["--keep-going"] if keep_going else []),
                           "-q", "-b", "html", str(source), str(out)], capture_output=True, text=True,
                          timeout=TIMEOUT_S, env=env, stdin=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("api-docs")
    done = sphinx_build(DOCS, out)
    assert done.returncode == 0, done.stdout + done.stderr
    return out


@pytest.fixture(scope="module")
def inventory(built: Path) -> dict[str, dict[str, tuple]]:
    with (built / "objects.inv").open("rb") as f:
        return InventoryFile.load(f, "", posixpath.join)  # type: ignore[return-value]


def test_a_page_per_layer(built: Path) -> None:
    for page in ("index", *LAYER_PAGES):
        assert (built / f"{page}.html").is_file(), page


def test_every_module_of_the_package_is_documented(inventory: dict[str, dict[str, tuple]]) -> None:
    on_disk = {"ledloc"} | {m.name for m in pkgutil.walk_packages(ledloc.__path__, "ledloc.")
                            if m.name != "ledloc.__main__"}
    assert on_disk - set(inventory["py:module"]) == set()


def test_the_key_objects_have_their_entries(inventory: dict[str, dict[str, tuple]]) -> None:
    classes = inventory["py:class"]
    for cls in (Bench, ScannerClient, Fix):
        assert f"{cls.__module__}.{cls.__qualname__}" in classes, cls
    members = {**inventory["py:attribute"], **inventory["py:method"], **inventory["py:property"]}
    fix_fields = {f"ledloc.host.locate.Fix.{f.name}" for f in dataclasses.fields(Fix)}
    assert fix_fields - set(members) == set(), "Fix fields without an entry"
    for cls in (Bench, ScannerClient):
        prefix = f"{cls.__module__}.{cls.__qualname__}."
        public = {prefix + name for name in vars(cls) if not name.startswith("_")}
        assert public - set(members) == set(), f"{cls.__name__} members without an entry"
    assert "ledloc.host.locate.locate" in inventory["py:function"]


def test_the_plugin_options_fixtures_and_markers_have_their_entries(
        inventory: dict[str, dict[str, tuple]]) -> None:
    assert set(FIXTURES) <= set(inventory["std:fixture"])
    assert set(MARKERS) <= set(inventory["std:marker"])
    assert {f"pytest.{o}" for o in OPTIONS} <= set(inventory["std:cmdoption"])


def test_every_command_has_its_help(built: Path) -> None:
    page = (built / "commands.html").read_text()
    for name in COMMANDS:
        assert f'id="command-{name}"' in page and f"usage: ledloc {name}" in page, name


def test_a_broken_docstring_fails_the_build(tmp_path: Path) -> None:
    """The same sources with one docstring broken (an emphasis never closed): the build fails
    naming the file; without -W it would pass with a warning."""
    package = tmp_path / "harness"
    shutil.copytree(HARNESS / "ledloc", package / "ledloc", ignore=shutil.ignore_patterns("__pycache__"))
    locate = package / "ledloc" / "host" / "locate.py"
    text = locate.read_text()
    good = '    """A whole LOC reply (docs/host-protocol.md "LOC"): '
    assert good in text
    locate.write_text(text.replace(good, '    """A whole *LOC reply (docs/host-protocol.md "LOC"): ', 1))
    done = sphinx_build(DOCS, tmp_path / "out", pythonpath=package, keep_going=False)
    assert done.returncode != 0
    assert str(locate) in done.stderr and "emphasis" in done.stderr, done.stderr
