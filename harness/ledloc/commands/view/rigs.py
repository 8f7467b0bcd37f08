"""The two rigs ``ledloc view`` shows: the emulated bench (a true pose the page moves, the light, fault
toggles) and a real scanner on a serial port (its fixes only: no true pose, nothing to move).

A fix runs exactly as ``ledloc localize`` runs it (ledloc.commands.cli.cmd_localize): the pose set,
the fault plan installed as the first fix after a change starts (on a fresh bench with the plan's
seed), LOC with TRACE unless a plan is on, the reference check on a sound floor in the board's own
physics. So a fix on the page is the fix the command reports for the same pose, seed and plan.
"""

from __future__ import annotations

from pathlib import Path

from ledloc.board.description import Board
from ledloc.commands.localize import Report, check_against_reference
from ledloc.commands.view.messages import FAULT_TOGGLES
from ledloc.emu.bench import Bench, BenchError
from ledloc.faults.plan import FaultPlan, fault_from_mapping
from ledloc.host.client import ScannerClient
from ledloc.host.locate import ROBOT_RECOVERIES_MAX, locate
from ledloc.host.ports import open_real_port
from ledloc.reference.geometry import Pose
from ledloc.runs.bringup import make_bench, scanner_client
from ledloc.runs.environment import Environment, nominal_environment
from ledloc.runs.poses import default_pose


class EmulatedRig:
    """Both boards under the emulator; the page sets the pose, the physics and the faults."""

    live = True

    def __init__(self, board: Board, seed: int, images: dict[str, Path]):
        self.board = board
        self.seed = seed
        self.images = images
        self.pose: Pose = default_pose(board)
        self.environment = nominal_environment(board)
        self.kinds: tuple[str, ...] = ()
        self.plan: FaultPlan | None = None
        self._plan_due = False
        self.bench: Bench = self._open()

    @property
    def where(self) -> str:
        return f"emulated bench ({self.board.revision}, seed {self.seed})"

    def _open(self) -> Bench:
        bench = make_bench(self.board, self.images, self.seed)
        try:
            self.client = scanner_client(bench, self.board)
            self.client.wait_ready()
        except BaseException:
            bench.close()
            raise
        return bench

    def close(self) -> None:
        self.bench.close()

    def set_pose(self, pose: Pose) -> None:
        self.pose = pose

    def set_environment(self, environment: Environment) -> None:
        self.environment = environment

    def set_faults(self, kinds: list[str]) -> None:
        """The fault toggles that are on, as one plan with the bench's seed; like `localize --faults`
        it acts on a fresh bench from the next fix on (a fault's end cannot be undone in place)."""
        faults = tuple(fault_from_mapping({"kind": k, **FAULT_TOGGLES[k]}, f"toggle {k}") for k in kinds)
        plan = FaultPlan(self.seed, faults).check(self.board) if faults else None
        self.close()
        self.bench = self._open()
        self.kinds, self.plan, self._plan_due = tuple(kinds), plan, plan is not None

    def fix(self, strategy: str, estimator: str | None) -> Report:
        bench, pose = self.bench, self.pose
        bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
        nominal = self.environment == nominal_environment(self.board)
        if not nominal:
            self.environment.apply(bench.light)
        if self._plan_due:
            self.plan.install(bench, self.board)  # type: ignore[union-attr]
            self._plan_due = False
        trace = self.plan is None
        start = bench.now
        try:
            fix = locate(self.client, self.board, strategy, estimator, trace=trace,
                         recoveries=ROBOT_RECOVERIES_MAX)
        except BenchError:  # a board crashed or halted: the page says why, the next fix gets a fresh bench
            self.close()
            self.bench, self._plan_due = self._open(), self.plan is not None
            raise
        # the reference models a sound floor in the board's physics: nothing to compare with otherwise
        reference = check_against_reference(self.board, pose, fix, bench.now - start) \
            if trace and nominal else None
        return Report(self.board, fix, pose, reference, plan=self.plan)


class RigRefused(RuntimeError):
    """A request the rig cannot carry out (a real scanner's pose cannot be set from the page)."""


class SerialRig:
    """A real scanner on a serial port: its fixes, traced; the true pose is unknown."""

    live = False
    bench = None
    pose = None
    kinds: tuple[str, ...] = ()

    def __init__(self, board: Board, device: str):
        self.board = board
        self.device = device
        self.environment = nominal_environment(board)
        self._port = open_real_port(device, board.scanner.uart_baud)
        self.client = ScannerClient(self._port, reply_timeout=board.timing.host_reply_budget_ms / 1000)
        try:
            self.client.wait_ready()
        except BaseException:
            self._port.close()
            raise

    @property
    def where(self) -> str:
        return self.device

    def close(self) -> None:
        self._port.close()

    def _refuse(self, what: str) -> None:
        raise RigRefused(f"{what} needs the emulated bench: {self.device} is a real scanner")

    def set_pose(self, pose: Pose) -> None:
        self._refuse("moving the robot")

    def set_environment(self, environment: Environment) -> None:
        self._refuse("setting the light and the LDRs")

    def set_faults(self, kinds: list[str]) -> None:
        self._refuse("injecting faults")

    def fix(self, strategy: str, estimator: str | None) -> Report:
        fix = locate(self.client, self.board, strategy, estimator, trace=True,
                     recoveries=ROBOT_RECOVERIES_MAX)
        return Report(self.board, fix, None, None)
