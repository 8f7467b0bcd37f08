"""The sweep engine on a real Dask cluster on loopback: a ``dask scheduler`` and two ``dask worker``
processes started here, each in a process group of its own, all killed and checked gone at the end.

The workers run in an empty folder with LEDLOC_REPO and LEDLOC_BUILD_DIR pointing at nothing (no
board files, no build tree), so they can only run the tasks from what the sweep ships them
(ledloc.runs.kit). The oracle for a cluster run
is the same command on a LocalCluster of one worker: the seeds fix every result, so the files must
be equal byte for byte.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from ledloc.paths import REPO_ROOT

pytestmark = [pytest.mark.emulator_only, pytest.mark.board_independent, pytest.mark.heavy]

DASK = Path(sys.executable).with_name("dask")
START_TIMEOUT_S = 90
RUN_TIMEOUT_S = 300
PACKAGE = REPO_ROOT / "harness" / "ledloc"
# 2 points (a sound floor; a dead LDR) x 6 poses: enough fixes to kill a worker in the middle
PLAN = """seed = 5
poses = 6
[grid]
board = ["rev-a"]
"optics.ambient_lux" = [2.0]
faults = ["none", "dead.toml"]
"""
DEAD_LDR = "seed = 9\n[[fault]]\nkind = \"ldr-dead\"\nsensor = 3\n"


@dataclass
class Cluster:
    folder: Path
    address: str = ""
    groups: dict[str, subprocess.Popen] = field(default_factory=dict)

    def start(self, name: str, args: list[str], env: dict[str, str] | None = None) -> subprocess.Popen:
        log = (self.folder / f"{name}.log").open("w")
        proc = subprocess.Popen([str(DASK), *args], cwd=self.folder, stdout=log, stderr=subprocess.STDOUT,
                                env={**os.environ, **(env or {})}, start_new_session=True)
        self.groups[name] = proc
        return proc

    def worker(self, name: str, env: dict[str, str] | None = None) -> None:
        self.start(name, ["worker", self.address, "--name", name, "--nthreads", "1", "--nworkers", "1",
                          "--no-dashboard", "--local-directory", str(self.folder / name)],
                   {"LEDLOC_REPO": str(self.folder / "no-repo"),
                    "LEDLOC_BUILD_DIR": str(self.folder / "no-build"), **(env or {})})

    def wait_workers(self, names: set[str]) -> None:
        from distributed import Client

        with Client(self.address, timeout="30s") as client:
            deadline = time.monotonic() + START_TIMEOUT_S
            while {w["name"] for w in client.scheduler_info()["workers"].values()} != names:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"workers {names} did not join {self.address} in {START_TIMEOUT_S} s")
                time.sleep(0.2)

    def kill(self, name: str) -> None:
        """SIGKILL the process group (the nanny and its worker) and wait until none of it is left."""
        proc = self.groups.pop(name)
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=30)
        deadline = time.monotonic() + 30
        while True:
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                return
            if time.monotonic() > deadline:
                raise AssertionError(f"processes of {name} (group {proc.pid}) outlived SIGKILL")
            time.sleep(0.1)


def scheduler_address(scheduler_file: Path, log: Path) -> str:
    """The address the scheduler writes to its file, once the file holds it whole (a real process's
    start-up: waited for in wall time, bounded by START_TIMEOUT_S)."""
    deadline = time.monotonic() + START_TIMEOUT_S
    while True:
        try:
            return json.loads(scheduler_file.read_text())["address"]
        except (OSError, ValueError, KeyError):  # not there yet, or still being written
            assert time.monotonic() < deadline, \
                f"no scheduler address in {START_TIMEOUT_S} s: {log.read_text()}"
            time.sleep(0.2)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        c.start("scheduler", ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                              "--scheduler-file", str(c.folder / "scheduler.json")])
        c.address = scheduler_address(c.folder / "scheduler.json", c.folder / "scheduler.log")
        for name in ("w1", "w2"):
            c.worker(name)
        c.wait_workers({"w1", "w2"})
        yield c
    finally:
        for name in list(c.groups):
            c.kill(name)


def ledloc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", *args], cwd=REPO_ROOT, capture_output=True,
                          text=True, timeout=RUN_TIMEOUT_S)


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("plan")
    (folder / "dead.toml").write_text(DEAD_LDR)
    (folder / "plan.toml").write_text(PLAN)
    return folder / "plan.toml"


@pytest.fixture(scope="module")
def local_run(plan: Path) -> Path:
    out = plan.parent / "local"
    done = ledloc("sweep", str(plan), "--jobs", "1", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out


def same_files(a: Path, b: Path) -> None:
    for name in ("sweep.csv", "summary.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_a_sweep_on_the_cluster_equals_the_local_run(cluster: Cluster, plan: Path, local_run: Path) -> None:
    out = plan.parent / "cluster"
    done = ledloc("sweep", str(plan), "--scheduler", cluster.address, "--out", str(out))
    assert done.returncode == 0, done.stderr
    same_files(local_run, out)
    rows = (out / "sweep.csv").read_text().splitlines()
    assert len(rows) == 1 + 12 and any("blind 3" in r for r in rows)  # the dead LDR was run and found


def test_the_device_study_on_the_cluster_writes_the_same_csv(cluster: Cluster, tmp_path: Path) -> None:
    args = ["study", "--engine", "device", "--device-rhos", "0.75", "--device-poses", "2", "--poses", "10",
            "--quiet"]
    local = ledloc(*args, "--jobs", "2", "--out", str(tmp_path / "local"))
    remote = ledloc(*args, "--scheduler", cluster.address, "--out", str(tmp_path / "remote"))
    assert local.returncode == 0 and remote.returncode == 0, local.stderr + remote.stderr
    assert (tmp_path / "local" / "study.csv").read_bytes() == (tmp_path / "remote" / "study.csv").read_bytes()


def test_a_worker_running_other_code_is_refused(cluster: Cluster, plan: Path, tmp_path: Path) -> None:
    other = tmp_path / "other" / "ledloc"
    shutil.copytree(PACKAGE, other, ignore=shutil.ignore_patterns("__pycache__"))
    with (other / "runs" / "oracle.py").open("a") as f:
        f.write("# another version of the harness\n")
    cluster.worker("other", {"PYTHONPATH": str(other.parent)})
    try:
        cluster.wait_workers({"w1", "w2", "other"})
        done = ledloc("sweep", str(plan), "--scheduler", cluster.address, "--out", str(tmp_path / "out"))
        assert done.returncode == 3  # the environment: a worker that runs another ledloc
        reason = done.stderr.strip().splitlines()[-1]
        assert "worker tcp://127.0.0.1:" in reason and "runs ledloc 0.1.0 (" in reason
        assert "install the client's ledloc" in reason
        assert not (tmp_path / "out" / "sweep.csv").exists()
    finally:
        cluster.kill("other")
        cluster.wait_workers({"w1", "w2"})


def test_a_worker_killed_mid_sweep_has_its_tasks_rerun(cluster: Cluster, plan: Path, local_run: Path) -> None:
    from distributed import Client

    out = plan.parent / "killed"

    def progress(dask_scheduler) -> dict[str, tuple[int, int]]:  # noqa: ANN001 - runs on the scheduler
        """Per worker: the sweep's results it holds and its tasks running (defined here, so that it is
        pickled by value: the scheduler cannot import the tests)."""
        return {ws.name: (sum(str(t.key).startswith("sweep-") for t in ws.has_what),
                          sum(str(t.key).startswith("sweep-") for t in ws.processing))
                for ws in dask_scheduler.workers.values()}

    proc = subprocess.Popen([sys.executable, "-m", "ledloc", "sweep", str(plan), "--scheduler",
                             cluster.address, "--out", str(out)], cwd=REPO_ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        with Client(cluster.address, timeout="30s") as client:
            deadline = time.monotonic() + RUN_TIMEOUT_S
            while True:  # until w1 holds a result and is busy with another task
                done = client.run_on_scheduler(progress)
                if done.get("w1", (0, 0))[0] >= 1 and done["w1"][1] >= 1:
                    break
                assert proc.poll() is None and time.monotonic() < deadline, "the sweep ended before the kill"
                time.sleep(0.05)
        cluster.kill("w1")
        stdout, stderr = proc.communicate(timeout=RUN_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, stderr
    same_files(local_run, out)

