"""The `ledloc` command.

::

  ledloc localize [--board REV] [--pose X,Y,HEADING | --random N] [--strategy S] [--estimator E]
                  [--verify] [--faults PLAN] [--json] [--png FILE] [--port DEVICE]
                                                  the main job: fix the robot's pose, report it
  ledloc track    --path square|circle|FILE --speed S [--board REV] [--json] [--png FILE] [--port DEVICE]
                                                  drive a path and track it (TRACK), beside the true pose
  ledloc trace    [--board REV] [--pose X,Y,HEADING] [--strategy S] [--estimator E] [--vcd FILE]
                  [--radio-log FILE] [--from S] [--to S]   one fix recorded to VCD and a python-can log
  ledloc run      IMAGE [--role R] [--timeout T] [--expect-text T] [--fail-text T] [--input T]
                                                  one image judged by its UART output
  ledloc study    [--engine reference|device|both] [--grids ...] [--rhos ...] [--out DIR]
                  [--jobs N | --scheduler tcp://HOST:PORT]  the paper's simulation study: CSV and plots
  ledloc sweep    PLAN.toml [--out DIR] [--jobs N | --scheduler ...]
                                                  a grid of board parameters x poses x fault plans
  ledloc check-board FILE [--json]                static and emulated checks of a board revision
  ledloc tag IMAGE --role R [--board REV] [--output FILE]
                                                  add the bench's .mmcu tags to an ELF built elsewhere
  ledloc compare-boards A B [--poses N] [--strategy S] [--json] [--jobs N | --scheduler ...]
                                                  two revisions side by side, with a verdict
  ledloc bench    [--board REV] [--runs N] [--fixes N] [--json] [--out FILE]
                                                  the benchmarks (emulator MHz, fixes per second)
  ledloc identify [--board REV] [--port DEVICE]   ask the scanner who it is (emulated unless --port)
  ledloc pair     [--board REV] [--port DEVICE --robot-port DEVICE]
                                                  a fresh radio key to both boards, over their host ports
  ledloc emulate  [--board REV] [--fast] [--link PATH] [--rfc2217 PORT]
                                                  serve the emulated scanner's UART on a pty
  ledloc view     [--board REV] [--seed S] [--host H] [--http-port N] [--port DEVICE]
                                                  the live view in a browser (prints its URL)

Every command that builds an emulated bench (localize, trace, run, identify, pair, emulate, view, bench,
study --engine device, compare-boards, sweep) takes --image ROLE=FILE (repeatable): any ELF or Intel
HEX file for the board's MCU in the scanner or robot slot instead of the project's build, on every
bench the command builds (compare-boards: both boards'); ROLE=none leaves that slot empty where the
command can do without the board (trace, run, identify, emulate: a fix needs both). A tag-less image is
said once on stderr; an image for another board is an input error (docs/own-firmware.md).

The multi-fix commands (study, compare-boards, sweep) run on Dask (ledloc.runs.sweep): a LocalCluster
of --jobs worker processes (default: every core), or the cluster of --scheduler (docs/sweeps.md).

Exit statuses, the same for every command (a failure prints one line naming its reason on stderr)::

  0  ok;
  1  the checked thing failed: no fix (the report says why), a board-file violation, a regression,
     a run's fail text or timeout, a crashed board or a scanner that does not answer;
  2  a usage or input error: a bad option, a malformed pose, fault plan or board file, an image for
     another board, an output folder that does not exist (before any work is done);
  3  the environment: a serial port that is missing, busy or not permitted, a missing tool or
     emulator library, a file that cannot be written.

The emulated bench's seed, by one rule: --seed, else the fault plan's (--faults), else 0; a --seed
other than the plan's is refused, since the plan replays only with its own seed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import select
import signal
import stat
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from importlib.metadata import version as package_version
from pathlib import Path
from typing import TYPE_CHECKING

from ledloc.board.description import Board, BoardError, board_names, load_board
from ledloc.build import BuildError
from ledloc.emu.bench import Bench, BenchError, FirmwareMismatch
from ledloc.emu.capi import EmulatorLibraryError
from ledloc.host.client import ProtocolError, ReplyTimeout, ScannerClient
from ledloc.host.locate import DEFAULT_STRATEGY, ESTIMATORS, ROBOT_RECOVERIES_MAX, STRATEGIES, locate
from ledloc.host.ports import PortUnavailable, open_real_port
from ledloc.runs.bringup import (
    BOOT_TIME_S,
    FIX_ROLES,
    NO_IMAGE,
    bench_images,
    check_overrides,
    emulated_bench,
    scanner_client,
)

if TYPE_CHECKING:
    from ledloc.faults.plan import FaultPlan
    from ledloc.runs.sweep import Sweep

OK = 0
FAILED = 1           # the checked thing failed (no fix, a violation, a regression)
USAGE = 2            # a bad option or input (argparse's own status)
ENVIRONMENT = 3      # the machine lacks something: a port, a tool, a permission
EXIT_STATUSES = ("exit status: 0 ok; 1 the checked thing failed (no fix, a violation, a regression, a "
                 "timeout); 2 a usage or input error; 3 the environment (a missing port, tool or permission)")
DEFAULT_SEED = 0     # the emulated bench's seed without --seed or a fault plan
SERVE_STEP_S = 0.05  # a paced run returns to Python this often, so Ctrl-C is handled promptly
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)  # Ctrl-C, kill, its terminal closing
STDIN_FD = 0
CONTROL_CHUNK = 4096  # bytes of stdin read at a time
TRACE_VCD, TRACE_RADIO_LOG = Path("build/trace/locate.vcd"), Path("build/trace/locate.asc")
STUDY_OUT, SWEEP_OUT = Path("build/study"), Path("build/sweep")  # output folders (made, with their parents)


class CliError(RuntimeError):
    """A failure to report as one line and a non-zero exit (status)."""

    def __init__(self, reason: str, status: int = USAGE):
        super().__init__(reason)
        self.status = status


def bench_seed(args: argparse.Namespace, plan_seed: int | None = None) -> int:
    """The emulated bench's seed: --seed, else the fault plan's, else DEFAULT_SEED. A plan replays only
    with its own seed (the losses, the noise and the latches' power-up contents draw from it), so a
    --seed that differs from it is refused."""
    if plan_seed is None:
        return DEFAULT_SEED if args.seed is None else args.seed
    if args.seed is not None and args.seed != plan_seed:
        raise CliError(f"--seed {args.seed} differs from the fault plan's seed {plan_seed}: the plan "
                       "replays only with its own seed (drop --seed)")
    return plan_seed


def on_a_real_port(args: argparse.Namespace) -> bool:
    """--port: the command talks to real boards, so the emulated bench's --image means nothing."""
    if args.port and args.image:
        raise CliError("--image chooses the emulated bench's firmware; a real board (--port) runs what "
                       "was flashed into it: drop one of them")
    return bool(args.port)


@contextmanager
def scanner_session(args: argparse.Namespace, board: Board,
                    needs: tuple[str, ...] = ("scanner",)) -> Iterator[tuple[ScannerClient, Bench | None]]:
    """A client on the real scanner (--port; no bench) or on an emulated bench (and the bench), which
    has at least the boards `needs` names."""
    timeout = board.timing.host_reply_budget_ms / 1000
    if on_a_real_port(args):
        try:
            port = open_real_port(args.port, board.scanner.uart_baud)
        except PortUnavailable as exc:
            raise CliError(str(exc), ENVIRONMENT) from None
        with port:
            yield ScannerClient(port, reply_timeout=timeout), None
        return
    tolerance = getattr(args, "part_tolerance", False)  # localize's option
    images = bench_images_of(args, board, needs)
    with emulated_bench(board, images, seed=args.seed, part_tolerance=tolerance) as bench:
        yield scanner_client(bench, board), bench


def image_overrides(args: argparse.Namespace, board: Board,
                    needs: tuple[str, ...] = ()) -> dict[str, Path | None]:
    """The --image options as role -> file (None: ROLE=none, the slot left empty), checked against the
    board before any work: the form, one per role, the file there, a slot the board has, and none of
    `needs` (the slots the command cannot do without: a fix needs both boards) emptied."""
    overrides: dict[str, Path | None] = {}
    for item in args.image or []:
        role, sep, file = item.partition("=")
        if not sep or not role or not file:
            raise CliError(f"--image {item}: expected ROLE=FILE (an ELF or Intel HEX file) or "
                           f"ROLE={NO_IMAGE}")
        if role in overrides:
            raise CliError(f"--image {role}=... given twice")
        if file != NO_IMAGE and not Path(file).is_file():
            raise CliError(f"--image {item}: no such file")
        overrides[role] = None if file == NO_IMAGE else Path(file)
    try:
        check_overrides(board, overrides)
    except BenchError as exc:  # a slot the board has not, or every slot emptied: the options are wrong
        raise CliError(str(exc)) from None
    empty = [role for role in needs if role in overrides and overrides[role] is None]
    if empty:
        raise CliError(f"--image {empty[0]}={NO_IMAGE}: ledloc {args.command} needs the "
                       f"{' and the '.join(needs)} on the bench")
    return overrides


def bench_images_of(args: argparse.Namespace, board: Board, needs: tuple[str, ...] = ()) -> dict[str, Path]:
    """The bench's images: the board's own build, but each --image ROLE=FILE (ROLE=none: no board)."""
    return bench_images(board, image_overrides(args, board, needs))


def shipped_images(args: argparse.Namespace, *boards: Board) -> dict[str, Path]:
    """--image for a multi-fix command, whose tasks fix poses on each of `boards`: checked against every
    board before any cluster starts; what Sweep.ship takes (role -> file)."""
    for board in boards:
        overrides = image_overrides(args, board, needs=FIX_ROLES)
    return {role: path for role, path in overrides.items() if path is not None}


@contextmanager
def sweep_session(args: argparse.Namespace, label: str) -> Iterator[Sweep]:
    """The sweep engine the multi-fix commands run on: --scheduler's cluster, else a LocalCluster of
    --jobs workers; its failures (no scheduler, a refused worker) as one line."""
    from distributed import KilledWorker

    from ledloc.runs.kit import KitError
    from ledloc.runs.sweep import Sweep, SweepError

    try:
        with Sweep(args.scheduler, args.jobs or None, label,
                   progress=False if getattr(args, "quiet", False) else None) as sweep:
            yield sweep
    except (SweepError, KitError) as exc:  # no scheduler, or a worker that cannot run this ledloc
        raise CliError(str(exc), ENVIRONMENT) from None
    except KilledWorker as exc:
        raise CliError(f"every worker that ran a task died ({exc}): see the workers' logs", FAILED) from None


def where(args: argparse.Namespace, board: Board) -> str:
    """Which scanner a command talks to, as its report names it."""
    return args.port or f"emulated bench ({board.revision}, seed {args.seed})"


def cmd_identify(args: argparse.Namespace) -> int:
    args.seed = bench_seed(args)
    board = load_board(args.board)
    with scanner_session(args, board) as (client, _):
        ident = client.wait_ready()
    rows = [("scanner", where(args, board)), ("firmware", ident.firmware), ("board", ident.board),
            ("grid", f"{ident.rows}x{ident.cols}")]
    rows += sorted(ident.extra.items())
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value}")
    if ident.board != board.revision:
        raise CliError(f"the scanner runs firmware for {ident.board}, the board file is {board.revision}",
                       FAILED)
    return 0


def cmd_pair(args: argparse.Namespace) -> int:
    from ledloc.commands.pair import run
    from ledloc.host.pairing import PairingFailed

    if (args.port is None) != (args.robot_port is None):
        raise CliError("--port and --robot-port go together: both boards get the key")
    board = load_board(args.board)
    images = None if on_a_real_port(args) else bench_images_of(args, board, FIX_ROLES)
    try:
        rows = run(board, args.port, args.robot_port, bench_seed(args), images)
    except PairingFailed as exc:
        raise CliError(str(exc)) from None
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value}")
    return 0


def _localize_poses(args: argparse.Namespace, board: Board) -> list:
    """The true poses to fix: --pose, --random N (seeded), or the default; on a real floor (--port)
    the pose the user states, or unknown (None)."""
    from ledloc.runs.poses import default_pose, parse_pose, seeded_poses

    if args.pose and args.random:
        raise CliError("--pose and --random exclude each other")
    try:
        pose = parse_pose(args.pose) if args.pose else None
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.port:
        if args.random:
            raise CliError("--random places the robot, which only the emulated bench can do: drop --port")
        return [pose]
    if args.random is not None:
        if args.random < 1:
            raise CliError(f"--random wants a count >= 1, got {args.random}")
        return seeded_poses(board, args.random, args.seed)
    return [pose or default_pose(board)]


def _png_paths(path: Path, count: int) -> list[Path]:
    return [path] if count == 1 else [path.with_name(f"{path.stem}-{i}{path.suffix}") for i in range(count)]


def _fault_plan(args: argparse.Namespace, board: Board) -> FaultPlan | None:
    """The --faults plan, checked against the board; None without --faults."""
    if args.faults is None:
        return None
    if args.port:
        raise CliError("--faults injects faults into the emulated bench's parts, radio air and light, "
                       "which a real scanner's bench does not have: drop --port")
    from ledloc.faults.plan import FaultPlan, FaultPlanError

    try:
        return FaultPlan.load(args.faults, board)
    except FaultPlanError as exc:
        raise CliError(str(exc), USAGE) from None


def _install(plan: FaultPlan, bench: Bench, board: Board, args: argparse.Namespace) -> None:
    """Install the plan; one that cannot act on this bench is refused like a malformed one."""
    from ledloc.faults.plan import FaultPlanError

    try:
        plan.install(bench, board)
    except FaultPlanError as exc:
        raise CliError(f"{args.faults}: {exc}", USAGE) from None


def cmd_localize(args: argparse.Namespace) -> int:
    from ledloc.commands.localize import Report, check_against_reference, legend, summary, table

    board = load_board(args.board)
    plan = _fault_plan(args, board)
    args.seed = bench_seed(args, None if plan is None else plan.seed)
    poses = _localize_poses(args, board)
    if args.png:
        output_files((args.png, None))
    reports = []
    with scanner_session(args, board, FIX_ROLES) as (client, bench):
        client.wait_ready()
        # TRACE feeds the reference check, which a plan skips: a plan runs as the fault tests run it
        trace = bench is not None and plan is None
        for i, pose in enumerate(poses):
            if bench is not None:
                bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
                if plan is not None and i == 0:  # its times count from the first fix (as CI runs it)
                    plan_start = bench.now
                    _install(plan, bench, board, args)
                start = bench.now
            # the wait allows every re-calibration the scanner may do (a robot reset, risen light)
            fix = locate(client, board, args.strategy, args.estimator, trace=trace,
                         recoveries=ROBOT_RECOVERIES_MAX, verify=args.verify)
            # the reference models a sound floor: under a fault plan there is nothing to compare with
            reference = check_against_reference(board, pose, fix, bench.now - start) if trace else None
            reports.append(Report(board, fix, pose, reference, plan=plan, verify=args.verify))
        if plan is not None and bench is not None:  # a fault past the run's end tested nothing: say so
            ran_ms = (bench.now - plan_start) * 1e3
            for late in plan.never_acted(ran_ms):
                print(f"ledloc localize: warning: {args.faults}: {late} never acted: the run ended "
                      f"{ran_ms:.0f} ms after the plan started", file=sys.stderr)
    if args.json:
        body = reports[0].as_dict() if len(reports) == 1 else {
            "fixes": [r.as_dict() for r in reports], "summary": summary(reports)}
        print(json.dumps({"board": board.revision, "scanner": where(args, board), **body}, indent=2))
    else:
        print(f"scanner  {where(args, board)}\n")
        for i, report in enumerate(reports):
            if len(reports) > 1:
                print(f"--- fix {i + 1} of {len(reports)}")
            print(table(report) + "\n")
        print(legend(board.matrix.pitch_mm) + "\n")
        if len(reports) > 1:
            for key, value in summary(reports).items():
                print(f"{key:<22} {'-' if value is None else f'{value:.4g}'}")
    if args.png:
        from ledloc.commands.floorplot import draw

        for report, path in zip(reports, _png_paths(args.png, len(reports)), strict=True):
            draw(report, path)
    return OK if all(r.fix.ok for r in reports) else FAILED


def cmd_track(args: argparse.Namespace) -> int:
    from ledloc.commands.track import LEGEND, as_dict, draw, table
    from ledloc.host.route import RouteError, route
    from ledloc.reference.optics import Model
    from ledloc.runs.tracking import LineTimes, TrackingError, run_route

    args.seed = bench_seed(args)
    board = load_board(args.board)
    try:
        planned = route(board, args.path, args.speed)
    except RouteError as exc:
        raise CliError(str(exc), USAGE) from None
    if args.png:
        output_files((args.png, None))
    with scanner_session(args, board, FIX_ROLES) as (client, bench):
        client.wait_ready()
        times = LineTimes(client.port, bench)
        try:
            run = run_route(ScannerClient(times, client.reply_timeout), times, board, planned,
                            Model.from_board(board).frame_hold_s(), bench)
        except TrackingError as exc:
            raise CliError(str(exc), FAILED) from None
    if args.json:
        print_json({"board": board.revision, "scanner": where(args, board), **as_dict(run)})
    else:
        print(f"scanner  {where(args, board)}")
        start = planned.start
        print(f"path     {planned.name} at {planned.speed:g} pitch/s: {len(planned.steps)} segments from "
              f"{start.x:.3f}, {start.y:.3f}, {start.heading_deg:.2f} deg\n")
        print(table(run) + "\n")
        print(LEGEND)
    if args.png:
        draw(run, board, args.png)
    if run.status != "ok":
        print(f"ledloc track: the run ended with {run.terminal}", file=sys.stderr)
        return FAILED
    return OK


def output_files(*paths: tuple[Path, Path | None]) -> None:
    """Output files' folders, each (path, its default): a default one is made; one the user named
    must exist (a typo would otherwise leave the output where nobody looks). All are checked before
    any is made."""
    for path, default in paths:
        if path != default and not path.parent.is_dir():
            raise CliError(f"{path}: the folder {path.parent} does not exist (make it first)", USAGE)
    for path, _ in paths:
        path.parent.mkdir(parents=True, exist_ok=True)


def cmd_trace(args: argparse.Namespace) -> int:
    from ledloc.commands.localize import Report, check_against_reference, legend, table
    from ledloc.commands.trace import TraceOutputError, check_suffixes, recording
    from ledloc.runs.poses import default_pose, parse_pose

    args.seed = bench_seed(args)
    board = load_board(args.board)
    try:
        pose = parse_pose(args.pose) if args.pose else default_pose(board)
        check_suffixes(args.vcd, args.radio_log)
    except (ValueError, TraceOutputError) as exc:
        raise CliError(str(exc), USAGE) from None
    window = (args.start, args.end)
    if any(t is not None and t < 0 for t in window) or None not in window and args.start >= args.end:
        raise CliError(f"--from {args.start} --to {args.end}: a window of simulated time wants "
                       "0 <= --from < --to", USAGE)
    output_files((args.vcd, TRACE_VCD), (args.radio_log, TRACE_RADIO_LOG))
    with emulated_bench(board, bench_images_of(args, board, ("scanner",)), seed=args.seed,
                        boot=False) as bench:
        try:
            # recorded from power-up on, so that the drivers' set-up (the radio's registers) is in it
            with recording(bench, board, args.vcd, args.radio_log, window) as rec:
                bench.run_for(BOOT_TIME_S)
                client = scanner_client(bench, board)
                client.wait_ready()
                if "robot" in bench.boards:
                    bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
                start = bench.now
                fix = locate(client, board, args.strategy, args.estimator, trace=True)
                elapsed = bench.now - start
        except TraceOutputError as exc:
            raise CliError(str(exc), USAGE) from None
    report = Report(board, fix, pose, check_against_reference(board, pose, fix, elapsed))
    print(table(report) + "\n")
    print(legend(board.matrix.pitch_mm) + "\n")
    print(f"fix        {elapsed:.3f} s simulated, from {start:.6f} to {start + elapsed:.6f} s since the "
          "bench started")
    print(f"vcd        {rec.vcd} ({rec.signals} signals, {rec.start_s:.6f} to {rec.end_s:.6f} s)")
    print(f"radio log  {rec.radio_log} ({rec.packets} packets, same time base)")
    return OK if fix.ok else FAILED


def _numbers(text: str, kind: type, option: str) -> tuple:
    try:
        values = tuple(kind(v) for v in text.split(","))
    except ValueError:
        raise CliError(f"{option} wants comma-separated numbers, got {text!r}") from None
    if not values or any(not v > 0 for v in values):
        raise CliError(f"{option} values must be > 0, got {text!r}")
    return values


def cmd_run(args: argparse.Namespace) -> int:
    from ledloc.commands.run import parse_duration, run_image, unescape

    args.seed = bench_seed(args)
    board = load_board(args.board)
    try:
        timeout = parse_duration(args.timeout)
    except ValueError as exc:
        raise CliError(str(exc), USAGE) from None
    if not args.program.is_file():
        raise CliError(f"{args.program}: no such image", USAGE)
    overrides = image_overrides(args, board)
    if args.role in overrides:
        raise CliError(f"--image {args.role}=...: IMAGE runs as the {args.role} (--role); --image names the "
                       "other slots' images")
    images = bench_images(board, {**overrides, args.role: args.program})
    try:
        outcome = run_image(board, args.role, images, timeout, args.expect_text, args.fail_text,
                            unescape(args.input or ""), args.seed, echo=sys.stdout)
    except FirmwareMismatch as exc:
        raise CliError(str(exc).splitlines()[0], USAGE) from None
    if outcome.output and not outcome.output.endswith(b"\n"):
        print(flush=True)  # the verdict on a line of its own
    print(f"ledloc run: {outcome.reason} (t={outcome.t_s:.6f} s simulated)", file=sys.stderr)
    return 0 if outcome.ok else FAILED


def print_json(obj: object) -> None:
    """One JSON object on stdout; a NaN (a figure with no sample) is null, as JSON has no NaN."""
    def clean(o: object) -> object:
        if isinstance(o, float) and math.isnan(o):
            return None
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o
    print(json.dumps(clean(obj), indent=2, allow_nan=False))


def cmd_study(args: argparse.Namespace) -> int:
    from ledloc.commands.study import Plan, plot, run_study, summary, write_csv

    engines = ("reference", "device") if args.engine == "both" else (args.engine,)
    output_files((args.out, STUDY_OUT))  # the folder is made in its parent, which the user named
    if args.poses < 2 or args.device_poses < 2:
        raise CliError(f"--poses and --device-poses want at least 2, got {args.poses}, {args.device_poses}")
    plan = Plan(board=args.board, engines=engines, grids=_numbers(args.grids, int, "--grids"),
                rhos=_numbers(args.rhos, float, "--rhos"), poses=args.poses,
                device_rhos=_numbers(args.device_rhos, float, "--device-rhos"),
                device_poses=args.device_poses, seed=args.seed)
    board = load_board(args.board)
    if args.image and "device" not in engines:
        raise CliError("--image runs on the device engine's bench: add --engine device (or both)")
    images = shipped_images(args, board)
    try:
        with sweep_session(args, "study") as sweep:
            rows = run_study(plan, sweep, images)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, args.out / "study.csv")
    pictures = plot(rows, args.out, board)
    if args.json:
        from dataclasses import asdict

        from ledloc.commands.study import comparisons

        print_json({"board": board.revision, "rows": [asdict(r) for r in rows],
                    "device_vs_reference": [{"device": asdict(d), "reference_value": r.value, "inside": ok}
                                            for d, r, ok in comparisons(rows)],
                    "files": [str(args.out / "study.csv"), *map(str, pictures)]})
        return OK
    print(summary(rows, board.robot.sensor_count))
    print(f"\nwrote {args.out / 'study.csv'}" + "".join(f", {p}" for p in pictures))
    return OK


def cmd_tag(args: argparse.Namespace) -> int:
    from ledloc.emu.tags import TagError, tag

    board = load_board(args.board)
    try:
        out = tag(args.image, board, args.role, args.output)
    except (TagError, OSError) as exc:
        raise CliError(str(exc)) from None
    print(f"{out}: tagged for {args.role} on {board.revision}")
    return 0


def cmd_check_board(args: argparse.Namespace) -> int:
    from ledloc.commands.check_board import check, report

    if not Path(args.file).is_file() and args.file not in board_names():
        raise CliError(f"{args.file}: no such board file or revision (revisions: {', '.join(board_names())})")
    findings = check(args.file)
    failed = [f for f in findings if not f.ok]
    if args.json:
        print_json({"file": str(args.file), "ok": not failed,
                    "findings": [{"check": f.check, "ok": f.ok, "detail": f.detail} for f in findings]})
    else:
        print(report(findings))
    if failed:
        detail = failed[0].detail.removeprefix(f"{args.file}: ")  # the loader's reasons name the file
        raise CliError(f"{args.file}: {failed[0].check}: {detail}", FAILED)
    return 0


def cmd_compare_boards(args: argparse.Namespace) -> int:
    from ledloc.commands.compare_boards import IncomparableBoards, compare, report

    if args.poses < 2:
        raise CliError(f"--poses wants at least 2, got {args.poses}")
    board_a, board_b = load_board(args.a), load_board(args.b)
    images = shipped_images(args, board_a, board_b)
    try:
        with sweep_session(args, "compare-boards") as sweep:
            rows = compare(args.a, args.b, args.strategy, args.estimator, args.poses, args.seed, sweep,
                           images)
    except IncomparableBoards as exc:
        raise CliError(str(exc)) from None
    a, b = board_a.revision, board_b.revision
    regressions = [r.figure for r in rows if r.regression]
    if args.json:
        from dataclasses import asdict

        print_json({"a": a, "b": b, "figures": [asdict(r) for r in rows], "regressions": regressions})
    else:
        print(report(rows, a, b))
    if regressions:
        raise CliError(f"{args.b} regresses against {args.a} on {', '.join(regressions)}", FAILED)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from ledloc.commands.sweep import VARIANTS_DIR, SweepPlan, SweepPlanError, report, run

    output_files((args.out, SWEEP_OUT))  # the folder is made in its parent, which the user named
    try:
        plan = SweepPlan.load(args.plan)
        images = shipped_images(args, *(point.board for point in plan.points(VARIANTS_DIR)))
        with sweep_session(args, "sweep") as sweep:
            points, outcomes = run(plan, sweep, args.out, images)
    except SweepPlanError as exc:
        raise CliError(str(exc), USAGE) from None
    print(report(points, outcomes))
    print(f"\nwrote {args.out / 'sweep.csv'}, {args.out / 'summary.json'}")
    return 0


def cmd_mutate(args: argparse.Namespace) -> int:
    from ledloc.board.mutants import CatalogueError
    from ledloc.commands.mutate import KILL_SUBSET, killers, mutate
    from ledloc.runs.mutation import BaselineFailed

    tests = args.tests or ["tests"]
    marker = KILL_SUBSET if args.kill_subset else (args.marker or "")
    if args.find_killers:
        if not args.tests:
            raise CliError("--find-killers wants the candidate tests (pytest node ids), cheapest first",
                           USAGE)
        if killers(args.board, args.tests, args.mutant, args.jobs, args.timeout, args.record):
            raise CliError("a mutant survived every candidate test: see the matrix", FAILED)
        return 0
    try:
        code = mutate(args.board, tests, marker, args.mutant, args.jobs, args.json, args.sample, args.count,
                      args.seed, args.timeout, args.skip_equivalent, args.gate, args.no_baseline)
    except BaselineFailed as exc:
        raise CliError(str(exc), FAILED) from None
    except (ValueError, CatalogueError) as exc:  # an unknown mutant, a killer missing, a bad catalogue
        raise CliError(str(exc), USAGE) from None
    if code:
        raise CliError("a catalogued mutant is not as the catalogue expects (survived or stale): "
                       "see the matrix", FAILED)
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from ledloc.commands.bench import measure, report, write_json

    if args.runs < 1 or args.fixes < 1:
        raise CliError(f"--runs and --fixes want counts >= 1, got {args.runs} and {args.fixes}")
    images = bench_images_of(args, load_board(args.board), FIX_ROLES)
    if args.out:
        output_files((args.out, None))
    result = measure(args.runs, args.board, args.fixes, images)
    if args.json:
        print_json(result)
    else:
        print(report(result))
    if args.out:
        write_json(result, args.out)
    return OK


CONTROL_HELP = ("commands on stdin, one per line: pose X,Y,HEADING | ambient LUX (0..120000) | height MM "
                "(0.1..the robot's diameter) | noise MV (0..AVCC) (each answered 'ok ...' or 'error ...' "
                "on stdout); when stdin is a pipe or socket, its end stops the emulator")


CONTROLS = {"ambient": "ambient_lux", "height": "height_mm", "noise": "noise_mv"}  # word -> bench.light's
SUNLIGHT_MAX_LUX = 120_000.0  # direct midday sunlight, the brightest ambient light there is (~1.2e5 lx)
HEIGHT_MIN_MM = 0.1           # an LDR face on the LED's lens, not through it


def control_limits(board: Board) -> dict[str, tuple[float, float, str]]:
    """What emulate's control channel accepts for each quantity: (low, high, why), from the board."""
    robot = board.robot
    return {
        "ambient": (0.0, SUNLIGHT_MAX_LUX, "lx, from darkness to direct sunlight"),
        "height": (HEIGHT_MIN_MM, robot.diameter_mm, "mm, the LDRs sit under the robot's chassis, no higher "
                   "than the robot is wide"),
        "noise": (0.0, float(robot.avcc_mv), "mV, at most the ADC's whole range (AVCC)"),
    }


def control(bench: Bench, line: str) -> str:
    """One line of emulate's control channel (stdin): set a physical quantity of the bench."""
    from ledloc.runs.poses import parse_pose

    word, _, value = line.strip().partition(" ")
    try:
        if word == "pose":
            pose = parse_pose(value)
            bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
            return f"ok pose {pose.x:g},{pose.y:g},{pose.heading_deg:g}"
        if word in CONTROLS:
            attribute, (low, high, why) = CONTROLS[word], control_limits(bench.light.board)[word]
            number = float(value)
            if not low <= number <= high:  # NaN too
                raise ValueError(f"{value} is outside {low:g}..{high:g} ({why})")
            setattr(bench.light, attribute, number)
            return f"ok {word} {number:g}"
    except (ValueError, BenchError) as exc:
        return f"error {word}: {str(exc).splitlines()[0]}"
    return f"error unknown command {line.strip()!r}; {CONTROL_HELP}"


class ControlChannel:
    """emulate's stdin, read without blocking the bench. A pipe or socket is a program driving the
    emulator: its end means that program is gone, and the emulator stops with it. A file is read to
    its end. A terminal (left to the shell's job control) or /dev/null is no channel."""

    def __init__(self, fd: int):
        try:
            mode = os.fstat(fd).st_mode
        except OSError:  # stdin closed
            mode = 0
        self.stops_at_end = stat.S_ISFIFO(mode) or stat.S_ISSOCK(mode)
        self._fd = fd if self.stops_at_end or stat.S_ISREG(mode) else None
        self._partial = b""
        self._ended = False

    @property
    def closed(self) -> bool:
        """The program driving the emulator has gone."""
        return self._ended and self.stops_at_end

    def lines(self) -> list[str]:
        """The lines that have arrived whole (at the end, the unterminated rest too)."""
        while self._fd is not None and not self._ended and select.select([self._fd], [], [], 0)[0]:
            chunk = os.read(self._fd, CONTROL_CHUNK)
            self._ended = not chunk
            self._partial += chunk
        *whole, self._partial = self._partial.split(b"\n")
        if self._ended and self._partial:
            whole.append(self._partial)
            self._partial = b""
        return [line.decode(errors="replace") for line in whole]


def cmd_emulate(args: argparse.Namespace) -> int:
    args.seed = bench_seed(args)
    board = load_board(args.board)
    stopped_by: str | None = None

    def on_signal(signum: int, frame: object) -> None:
        nonlocal stopped_by
        stopped_by = signal.Signals(signum).name

    for signum in STOP_SIGNALS:
        signal.signal(signum, on_signal)
    if args.link is not None and (os.path.lexists(args.link) or not args.link.parent.is_dir()):
        raise CliError(f"--link {args.link}: " + ("exists already (the link is made new and removed at "
                       "exit)" if os.path.lexists(args.link) else f"the folder {args.link.parent} does not "
                       "exist"), USAGE)
    channel = ControlChannel(STDIN_FD)
    with emulated_bench(board, bench_images_of(args, board, ("scanner",)), seed=args.seed) as bench, \
            ExitStack() as serving:
        path = bench.open_pty("scanner")
        print(f"scanner UART on {path} ({board.scanner.uart_baud} 8N1); Ctrl-C stops", flush=True)
        if args.link is not None:
            os.symlink(path, args.link)
            serving.callback(args.link.unlink, missing_ok=True)
            print(f"link {args.link} -> {path} (removed at exit)", flush=True)
        if args.rfc2217 is not None:
            from ledloc.host.rfc2217 import Rfc2217Server

            try:
                server = Rfc2217Server(path, args.rfc2217)
            except OSError as exc:
                raise CliError(f"--rfc2217 {args.rfc2217}: {exc.strerror or exc}", ENVIRONMENT) from None
            serving.callback(server.close)
            print(f"RFC 2217 server on rfc2217://127.0.0.1:{server.port} (this machine only)", flush=True)
        if args.gdb:
            target, _, port = args.gdb.partition(":")
            try:
                port = bench.attach_gdb(target, int(port) if port else 0)
            except (ValueError, BenchError) as exc:
                raise CliError(f"--gdb {args.gdb}: {str(exc).splitlines()[0]}") from None
            print(f"gdb stub for {target} on 127.0.0.1:{port}: avr-gdb -ex 'target remote :{port}' "
                  f"<its ELF>; the bench waits for it", flush=True)
        try:
            while not stopped_by and (args.duration is None or bench.now < args.duration):
                if args.fast:
                    bench.run_for(SERVE_STEP_S)
                else:
                    bench.run_paced(SERVE_STEP_S)
                for line in channel.lines():
                    if line.strip():
                        print(control(bench, line), flush=True)
                if channel.closed:
                    stopped_by = "the end of stdin"
        finally:
            bench.close_pty("scanner")
        print(f"stopped at t={bench.now:.3f} s simulated" + (f" by {stopped_by}" if stopped_by else ""),
              flush=True)
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    import asyncio

    from ledloc.commands.view import Session, is_loopback, serve
    from ledloc.commands.view.rigs import EmulatedRig, SerialRig

    args.seed = bench_seed(args)
    board = load_board(args.board)
    if not is_loopback(args.host):
        print(f"ledloc view: listening on {args.host}, not loopback only: anyone who reaches it can "
              "drive the bench", file=sys.stderr)
    if on_a_real_port(args):
        try:
            rig = SerialRig(board, args.port)
        except PortUnavailable as exc:
            raise CliError(str(exc)) from None
    else:
        rig = EmulatedRig(board, args.seed, bench_images_of(args, board, FIX_ROLES))
    session = Session(rig, board)

    def announce(url: str) -> None:
        print(f"ledloc view: {url}  ({rig.where}); Ctrl-C stops", flush=True)

    stopped_by = asyncio.run(serve(session, args.host, args.http_port, announce))
    print(f"ledloc view: stopped by {stopped_by}", flush=True)
    return 0


def fix_options(p: argparse.ArgumentParser, pose: bool = True, strategy: bool = True) -> None:
    """The options that say which fix: the pose, the strategy and the estimator."""
    if pose:
        p.add_argument("--pose", help="the true pose x,y,heading (pitches, pitches, degrees); emulated: "
                                      "where to put the robot (default: near the floor's centre); real "
                                      "floor: as measured")
    if strategy:
        p.add_argument("--strategy", choices=STRATEGIES, default=DEFAULT_STRATEGY,
                       help=f"search strategy (default {DEFAULT_STRATEGY})")
        p.add_argument("--estimator", choices=ESTIMATORS,
                       help="estimator (default: rigid-fit; circle3 with --strategy paper, the paper's own)")


def sweep_options(p: argparse.ArgumentParser) -> None:
    """Where a multi-fix command's tasks run."""
    where = p.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, default=0,
                       help="worker processes of the local cluster (default: every core)")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="a Dask scheduler to run the tasks on its workers instead (docs/sweeps.md)")


def image_option(p: argparse.ArgumentParser, every: str = "") -> None:
    """--image ROLE=FILE, the same on every command that builds a bench (read by image_overrides)."""
    p.add_argument("--image", action="append", metavar="ROLE=FILE",
                   help=f"run this ELF or Intel HEX file in slot ROLE (scanner, robot){every} instead of the "
                        f"project's build; ROLE={NO_IMAGE} leaves the slot empty where the command can do "
                        "without it (repeatable; docs/own-firmware.md)")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ledloc", description=__doc__.split("\n\n")[0],
                                     epilog=EXIT_STATUSES)
    parser.add_argument("--version", action="version", version=f"ledloc {package_version('ledloc')}")
    sub = parser.add_subparsers(dest="command", required=True)

    def common(p: argparse.ArgumentParser, plan: bool = False) -> None:
        p.add_argument("--board", default="rev-a", help="board revision or board file (default rev-a)")
        p.add_argument("--seed", type=int, help=f"seed of the emulated bench (default {DEFAULT_SEED}"
                       + ("; with --faults, the plan's, and no other)" if plan else ")"))
        image_option(p)

    p = sub.add_parser("localize", help="the main job: fix the robot's pose and report it")
    common(p, plan=True)
    fix_options(p, strategy=False)
    p.add_argument("--random", type=int, metavar="N", help="N seeded random poses (--seed) instead of one")
    fix_options(p, pose=False)
    p.add_argument("--verify", action="store_true",
                   help="LOC ... VERIFY: after a fix, light each LED around it alone at full duty and "
                        "report those its LDR does not see (dark LEDs)")
    p.add_argument("--faults", type=Path, metavar="PLAN",
                   help="a fault plan file (TOML or JSON, ledloc.faults) to inject on the emulated bench, "
                        "from the first fix on; the bench gets the plan's seed")
    p.add_argument("--part-tolerance", action="store_true",
                   help="emulated bench: each of the robot's LDRs its own cell, drawn from the seed within "
                        "the part's spread (board file [robot.ldr]), as on a real robot")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument("--png", type=Path, metavar="FILE",
                   help="draw the floor and the fix (FILE-<i>.png for N > 1)")
    p.add_argument("--port", help="a real scanner's serial device instead of the emulated bench")
    p.set_defaults(func=cmd_localize)

    p = sub.add_parser("track", help="drive a path and track it (TRACK), beside the true pose")
    common(p)
    p.add_argument("--path", required=True, metavar="square|circle|FILE",
                   help="square (6 pitches), circle (radius 4 pitches), or a path file: one segment a line, "
                        "line <pitches>, arc <radius> <degrees>, spin <degrees>, stop <seconds>, an optional "
                        "first start <x> <y> <heading>; # comments (docs/tracking.md)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="the robot's speed, pitches per second (a spin: each wheel's; default 1)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument("--png", type=Path, metavar="FILE",
                   help="draw the true and estimated paths on the floor and the error over time")
    p.add_argument("--port",
                   help="a real scanner's serial device instead of the emulated bench (no true pose)")
    p.set_defaults(func=cmd_track)

    p = sub.add_parser("trace", help="record one fix to a VCD and a python-can log of the radio traffic")
    common(p)
    fix_options(p)
    p.add_argument("--vcd", type=Path, default=TRACE_VCD,
                   help=f"the VCD to write, .vcd or .vcd.gz (default {TRACE_VCD}; another folder must exist)")
    p.add_argument("--radio-log", type=Path, default=TRACE_RADIO_LOG,
                   help=f"the python-can log to write, .asc or .blf (default {TRACE_RADIO_LOG})")
    p.add_argument("--from", dest="start", type=float, metavar="S",
                   help="write from this simulated time on (seconds since the bench started; default: "
                        "the fix's start)")
    p.add_argument("--to", dest="end", type=float, metavar="S",
                   help="write up to this simulated time (default: the fix's end)")
    p.set_defaults(func=cmd_trace)

    p = sub.add_parser("run", help="one image on the emulated bench, judged by its UART output",
                       description="Run IMAGE as ROLE on the board's rig (the other board runs the board's "
                                   "own build) and judge it by the role's UART, which is echoed on stdout. "
                                   "Exit 0: the expected text appeared (or, without --expect-text, the "
                                   "timeout passed); 1: the fail text appeared, the expected text did not "
                                   "within the timeout, or the board crashed; 2: a bad option or image; "
                                   "3: the emulator or the toolchain is missing.")
    common(p)
    p.add_argument("program", metavar="IMAGE", type=Path,
                   help="the ELF or Intel HEX file to run (built for the board and the role)")
    p.add_argument("--role", choices=("scanner", "robot"), default="scanner",
                   help="which board IMAGE is (default scanner)")
    p.add_argument("--timeout", default="1s",
                   help="simulated time to run at most: 2s, 500ms, 250us, a bare number is ms (default 1s)")
    p.add_argument("--expect-text", metavar="TEXT", help="succeed as soon as the UART output contains TEXT")
    p.add_argument("--fail-text", metavar="TEXT", help="fail as soon as the UART output contains TEXT")
    p.add_argument("--input", metavar="TEXT",
                   help="write TEXT to the board's UART at the start (\\n, \\r, \\t escapes), e.g. 'ID\\n'")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("study", help="the paper's simulation study (section 4, Figs. 19-22)")
    p.add_argument("--board", default="rev-a", help="board revision or board file (default rev-a)")
    p.add_argument("--engine", choices=("reference", "device", "both"), default="reference",
                   help="the ideal reference model (every grid), the firmware under the emulator (the "
                        "board's grid), or both (default reference)")
    p.add_argument("--grids", default="16,32,42,64", help="reference grid sizes (default 16,32,42,64)")
    p.add_argument("--rhos", default="0.35,0.5,0.71,1.0,1.41,2.0",
                   help="reference engine sensing ranges, pitches (default 0.35,0.5,0.71,1.0,1.41,2.0)")
    p.add_argument("--poses", type=int, default=400, help="reference poses per point (default 400)")
    p.add_argument("--device-rhos", default="0.5,0.75,1.0",
                   help="device sensing ranges (default 0.5,0.75,1.0)")
    p.add_argument("--device-poses", type=int, default=50, help="device poses per range (default 50)")
    image_option(p, " of the device engine's benches")
    sweep_options(p)
    p.add_argument("--seed", type=int, default=1, help="pose seed (default 1)")
    p.add_argument("--out", type=Path, default=STUDY_OUT,
                   help=f"output folder, made if its parent exists (default {STUDY_OUT})")
    p.add_argument("--quiet", action="store_true", help="no progress bar (none unless stderr is a terminal)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the table")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("tag", help="add the bench's .mmcu tags to an ELF built elsewhere")
    p.add_argument("image", type=Path, help="the linked ELF")
    p.add_argument("--role", required=True, choices=("scanner", "robot"), help="the slot it is built for")
    p.add_argument("--board", default="rev-a", help="board revision or board file (default rev-a)")
    p.add_argument("--output", type=Path, help="write the tagged ELF here (default: in place)")
    p.set_defaults(func=cmd_tag)

    p = sub.add_parser("check-board", help="check a board revision before it is fabricated")
    p.add_argument("file", help="the board file (or a revision name)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the table")
    p.set_defaults(func=cmd_check_board)

    p = sub.add_parser("compare-boards", help="the same seeded poses on two revisions, side by side")
    p.add_argument("a", help="the baseline board file or revision")
    p.add_argument("b", help="the board file or revision compared with it")
    fix_options(p, pose=False)
    p.add_argument("--poses", type=int, default=50, help="seeded poses (default 50)")
    p.add_argument("--seed", type=int, default=1, help="pose seed (default 1)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the table")
    image_option(p, " on both boards")
    sweep_options(p)
    p.set_defaults(func=cmd_compare_boards)

    p = sub.add_parser("sweep", help="a grid of board-file parameters x seeded poses x fault plans")
    p.add_argument("plan", type=Path, help="the sweep plan (TOML, docs/sweeps.md)")
    p.add_argument("--out", type=Path, default=SWEEP_OUT,
                   help=f"output folder: sweep.csv and summary.json, made if its parent exists (default "
                        f"{SWEEP_OUT})")
    image_option(p, " on every point's bench")
    sweep_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("mutate", help="the suite against firmware mutants: the kill matrix")
    p.add_argument("tests", nargs="*", help="pytest paths or node ids (default: tests)")
    p.add_argument("--board", default="rev-a", help="board revision or board file (default rev-a)")
    p.add_argument("--kill-subset", action="store_true", help="only the tests marked kill_subset")
    p.add_argument("-m", dest="marker", help="a pytest -m expression instead")
    p.add_argument("--mutant", action="append", help="only this mutant (repeatable)")
    p.add_argument("--skip-equivalent", action="store_true",
                   help="list the mutants judged equivalent without running them (CI's gate)")
    p.add_argument("--gate", action="store_true",
                   help="CI's gate: each mutant against its catalogue killer alone")
    p.add_argument("--no-baseline", action="store_true",
                   help="skip the run of the tests on the real firmware (ci/test: the suite just passed)")
    p.add_argument("--find-killers", action="store_true",
                   help="each mutant against the given tests alone, in order: the first that kills it")
    p.add_argument("--record", action="store_true", help="with --find-killers: write them to the catalogue")
    p.add_argument("--jobs", type=int, default=2, help="mutants at a time (default 2)")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the kill matrix to FILE")
    p.add_argument("--sample", metavar="FILE",
                   help="operator-level mutants of firmware/FILE instead, for a score")
    p.add_argument("--count", type=int, default=100, help="with --sample: mutants to draw (default 100)")
    p.add_argument("--seed", type=int, default=1, help="with --sample: the draw's seed (default 1)")
    p.add_argument("--timeout", type=float, default=600.0,
                   help="seconds per mutant's pytest run (default 600)")
    p.set_defaults(func=cmd_mutate)

    p = sub.add_parser("bench", help="the benchmarks: emulator MHz vs plain simavr, fixes per second")
    p.add_argument("--board", default="rev-a", help="board revision or board file (default rev-a)")
    p.add_argument("--runs", type=int, default=5, help="runs per figure, the median is reported (default 5)")
    p.add_argument("--fixes", type=int, default=10, help="fixes per run for the fix figures (default 10)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the table")
    p.add_argument("--out", type=Path, metavar="FILE", help="also write the figures to FILE (JSON)")
    image_option(p, " for the idle and fix figures")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("identify", help="ask the scanner who it is")
    common(p)
    p.add_argument("--port", help="a real scanner's serial device instead of the emulated bench")
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("pair", help="pair the scanner and the robot: a fresh radio key to both, over their "
                                    "wired host ports")
    common(p)
    p.add_argument("--port", help="the real scanner's serial device (with --robot-port)")
    p.add_argument("--robot-port", help="the real robot's serial device (with --port)")
    p.set_defaults(func=cmd_pair)

    p = sub.add_parser("emulate", help="serve the emulated scanner's UART on a pseudo-terminal",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="The robot's pose and the light, " + CONTROL_HELP.replace(": ", ":\n  ", 1)
                       .replace(" (each", "\n(each").replace("; when", ";\nwhen") + ".")
    common(p)
    p.add_argument("--fast", action="store_true", help="run as fast as possible, not paced to the wall clock")
    p.add_argument("--duration", type=float, help="stop after this many simulated seconds")
    p.add_argument("--link", type=Path, metavar="PATH",
                   help="also a symlink PATH to the pty, a fixed name for tools (made new, removed at exit)")
    p.add_argument("--rfc2217", type=int, metavar="PORT",
                   help="also serve the UART with RFC 2217 on 127.0.0.1:PORT (0: a free port; pyserial's "
                        "rfc2217://127.0.0.1:PORT)")
    p.add_argument("--gdb", metavar="BOARD[:PORT]",
                   help="a GDB remote stub on 127.0.0.1 for BOARD (scanner or robot); the bench waits for "
                        "avr-gdb, and simulated time stops while it holds the board")
    p.set_defaults(func=cmd_emulate)

    p = sub.add_parser("view", help="the live view in a browser: the floor, the robot and each fix")
    common(p)
    p.add_argument("--host", default="127.0.0.1",
                   help="the address to listen on (default 127.0.0.1: this machine only; another one "
                        "lets anyone who reaches it drive the bench)")
    p.add_argument("--http-port", type=int, default=0, metavar="N",
                   help="the TCP port of the page (default 0: a free one; the URL is printed)")
    p.add_argument("--port", help="a real scanner's serial device instead of the emulated bench")
    p.set_defaults(func=cmd_view)
    for command in sub.choices.values():
        command.epilog = f"{command.epilog}\n\n{EXIT_STATUSES}" if command.epilog else EXIT_STATUSES
    return parser


# The exit status of each kind of failure (the first that matches; EXIT_STATUSES).
_STATUS_OF: tuple[tuple[type[Exception], int], ...] = (
    (BoardError, USAGE), (FirmwareMismatch, USAGE),                    # the input is wrong
    (PortUnavailable, ENVIRONMENT), (BuildError, ENVIRONMENT), (EmulatorLibraryError, ENVIRONMENT),
    (BenchError, FAILED), (ReplyTimeout, FAILED), (ProtocolError, FAILED),  # the device failed
    (OSError, ENVIRONMENT),                                            # a file, a permission
)


def exit_status(exc: Exception) -> int | None:
    """The exit status of a failure, None for an exception that is a bug (it propagates)."""
    if isinstance(exc, CliError):
        return exc.status
    return next((status for kind, status in _STATUS_OF if isinstance(exc, kind)), None)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func

    said: set[str] = set()

    def one_line(message: Warning | str, *_: object, **__: object) -> None:  # e.g. an image without tags
        if str(message) not in said:  # once, however many benches load the image
            said.add(str(message))
            print(f"ledloc {args.command}: warning: {message}", file=sys.stderr)

    warnings.showwarning = one_line  # type: ignore[assignment]
    try:
        return func(args)
    except Exception as exc:
        status = exit_status(exc)
        if status is None:
            raise
        print(f"ledloc {args.command}: {exc}".splitlines()[0], file=sys.stderr)
        return status
