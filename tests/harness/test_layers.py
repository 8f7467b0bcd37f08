"""The package's layers (harness/ledloc/__init__.py) as a checked contract: each layer imports only the
layers below it, the reference nothing else of ledloc, only ledloc.testing imports pytest or
hypothesis, there are no import cycles, and the package is the real one whatever the clone's folder
is called."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import grimp
import pytest

from ledloc.paths import REPO_ROOT

pytestmark = pytest.mark.board_independent

PACKAGE = REPO_ROOT / "harness" / "ledloc"
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")


def lint_imports(cwd: Path, pythonpath: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(pythonpath)) if pythonpath else None
    return subprocess.run([str(LINT_IMPORTS), "--no-cache"], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def test_the_layers_contract_is_kept() -> None:
    done = lint_imports(REPO_ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "3 kept, 0 broken" in done.stdout


@pytest.mark.parametrize(("module", "line", "broken"), [
    ("board/mcu.py", "import ledloc.emu.bench", "ledloc.board is not allowed to import ledloc.emu"),
    ("reference/geometry.py", "import ledloc.board", "the reference is independent"),
    ("runs/fixes.py", "import hypothesis", "ledloc.runs is not allowed to import hypothesis"),
])
def test_a_lower_layer_importing_a_higher_one_breaks_the_contract(tmp_path: Path, module: str, line: str,
                                                                   broken: str) -> None:
    """The same contract on a copy of the package with one deliberate violation."""
    shutil.copytree(PACKAGE, tmp_path / "ledloc", ignore=shutil.ignore_patterns("__pycache__"))
    with (tmp_path / "ledloc" / module).open("a") as f:
        f.write(f"\n{line}  # the violation\n")
    shutil.copy(REPO_ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    done = lint_imports(tmp_path, pythonpath=tmp_path)
    assert done.returncode != 0, done.stdout
    assert broken in done.stdout, done.stdout


def test_the_contract_names_every_layer_of_the_package() -> None:
    """A new subpackage is placed in the layers, not left outside the contract."""
    config = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = config["contracts"][0]["layers"]
    named = {name.strip() for layer in layers for name in layer.split("|")} | {"ledloc.reference"}
    present = {f"ledloc.{p.stem}" for p in PACKAGE.iterdir()
               if (p.is_dir() and (p / "__init__.py").exists())
               or (p.suffix == ".py" and not p.stem.startswith("_"))}
    assert present <= named, f"not in the layers contract: {sorted(present - named)}"


def test_no_import_cycles() -> None:
    graph = grimp.build_graph("ledloc", exclude_type_checking_imports=True)
    modules = sorted(graph.modules)
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(m: str) -> None:  # Tarjan's strongly connected components
        index[m] = low[m] = len(index)
        stack.append(m)
        on_stack.add(m)
        for n in sorted(graph.find_modules_directly_imported_by(m)):
            if n not in index:
                visit(n)
                low[m] = min(low[m], low[n])
            elif n in on_stack:
                low[m] = min(low[m], index[n])
        if low[m] == index[m]:
            component = []
            while True:
                n = stack.pop()
                on_stack.discard(n)
                component.append(n)
                if n == m:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for m in modules:
        if m not in index:
            visit(m)
    # a package's __init__ re-exporting its own module is not a cycle of layers
    cycles = [c for c in cycles if not all(x == c[0].rsplit(".", 1)[0] or x.startswith(c[0]) for x in c)]
    assert not cycles, f"import cycles: {cycles}"


def _loaded_by(statement: str, *blocked: str) -> set[str]:
    block = "".join(f"sys.modules[{m!r}] = None; " for m in blocked)
    code = f"import sys; {block}{statement}; print('\\n'.join(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          check=False)
    assert done.returncode == 0, done.stderr
    return set(done.stdout.split())


def test_the_reference_loads_no_emulator_serial_port_or_ctypes() -> None:
    """Nothing but what numpy loads itself (numpy imports ctypes for its own use): no emulator
    binding, no serial port, no other layer of ledloc."""
    numpy_alone = _loaded_by("import numpy")
    loaded = _loaded_by("import ledloc.reference, ledloc.reference.geometry, ledloc.reference.estimators, "
                        "ledloc.reference.optics, ledloc.reference.strategies")
    unwanted = {m for m in loaded - numpy_alone
                if m in ("ctypes", "serial") or m.startswith(("serial.", "_ctypes", "ctypes."))
                or m.startswith("ledloc.") and not m.startswith("ledloc.reference")}
    assert not unwanted, f"import ledloc.reference loaded {sorted(unwanted)}"
    assert "ledloc.emu.capi" not in loaded and "ledloc.host.client" not in loaded


def test_the_library_and_the_commands_import_without_pytest_or_hypothesis() -> None:
    modules = sorted(f"ledloc.{p.relative_to(PACKAGE).with_suffix('').as_posix().replace('/', '.')}"
                     for p in PACKAGE.rglob("*.py") if "testing" not in p.parts and p.name != "__main__.py")
    modules = [m.removesuffix(".__init__") for m in modules]
    _loaded_by("import " + ", ".join(modules), "pytest", "hypothesis", "_pytest")


def test_a_clone_in_a_folder_named_ledloc_imports_the_real_package(tmp_path: Path) -> None:
    """A clone's folder on sys.path (the current directory, say) is not taken for the package."""
    clone = tmp_path / "ledloc"
    for top in ("harness", "firmware", "emulator", "fixtures", "tests", "docs"):
        (clone / top).mkdir(parents=True)
    code = "import ledloc, ledloc.emu.bench; print(ledloc.__file__); print(ledloc.emu.bench.Bench.__name__)"
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    where, name = done.stdout.split()
    assert Path(where) == PACKAGE / "__init__.py" and name == "Bench"
