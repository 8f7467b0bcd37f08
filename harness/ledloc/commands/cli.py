"""The `ledloc` command.

  ledloc localize [--board REV] [--pose X,Y,HEADING | --random N] [--strategy S] [--estimator E]
                  [--verify] [--faults PLAN] [--json] [--png FILE] [--port DEVICE]
                                                  the main job: fix the robot's pose, report it
  ledloc trace    [--board REV] [--pose X,Y,HEADING] [--strategy S] [--estimator E] [--vcd FILE]
                  [--radio-log FILE]            one fix recorded to VCD and a python-can log
  ledloc study    [--engine reference|device|both] [--grids ...] [--rhos ...] [--out DIR] [--jobs N]
                                                  the paper's simulation study: CSV and plots
  ledloc check-board FILE                         static and emulated checks of a board revision
  ledloc compare-boards A B [--poses N] [--strategy S]  two revisions side by side, with a verdict
  ledloc bench    [--board REV] [--runs N] [--fixes N] [--json FILE]
                                                  the benchmarks (emulator MHz, fixes per second)
  ledloc identify [--board REV] [--port DEVICE]   ask the scanner who it is (emulated unless --port)
  ledloc pair     [--board REV] [--port DEVICE --robot-port DEVICE]
                                                  a fresh radio key to both boards, over their host ports
  ledloc emulate  [--board REV] [--fast]          serve the emulated scanner's UART on a pty

Exits non-zero with a one-line reason on bad options, a missing serial port, a firmware that does
not match the board file, or a scanner that does not answer; `localize` exits 2 when a fix ran but
did not localize the robot (the report says why), and 2 on a malformed fault plan file (the reason
names the fault and the key; nothing is printed on stdout).

The emulated bench's seed, by one rule: --seed, else the fault plan's (--faults), else 0; a --seed
other than the plan's is refused, since the plan replays only with its own seed.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import signal
import stat
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from ledloc.board.description import Board, BoardError, load_board
from ledloc.build import BuildError
from ledloc.emu.bench import Bench, BenchError
from ledloc.host.client import ProtocolError, ReplyTimeout, ScannerClient
from ledloc.host.locate import DEFAULT_STRATEGY, ESTIMATORS, ROBOT_RECOVERIES_MAX, STRATEGIES, locate
from ledloc.host.ports import PortUnavailable, open_real_port
from ledloc.runs.bringup import emulated_bench, emulated_scanner, scanner_client

if TYPE_CHECKING:
    from ledloc.faults.plan import FaultPlan

FAILED = 1           # a failure, reported in one line
NOT_LOCALIZED = 2    # localize: the fix ran, the robot was not localized
BAD_PLAN = 2         # localize: the fault plan file is malformed (argparse's status for a bad option)
DEFAULT_SEED = 0     # the emulated bench's seed without --seed or a fault plan
SERVE_STEP_S = 0.05  # a paced run returns to Python this often, so Ctrl-C is handled promptly
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)  # Ctrl-C, kill, its terminal closing
STDIN_FD = 0
CONTROL_CHUNK = 4096  # bytes of stdin read at a time


class CliError(RuntimeError):
    """A failure to report as one line and a non-zero exit (status)."""

    def __init__(self, reason: str, status: int = FAILED):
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


@contextmanager
def scanner_session(args: argparse.Namespace,
                    board: Board) -> Iterator[tuple[ScannerClient, Bench | None]]:
    """A client on the real scanner (--port; no bench) or on an emulated bench (and the bench)."""
    timeout = board.timing.host_reply_budget_ms / 1000
    if args.port:
        try:
            port = open_real_port(args.port, board.scanner.uart_baud)
        except PortUnavailable as exc:
            raise CliError(str(exc)) from None
        with port:
            yield ScannerClient(port, reply_timeout=timeout), None
        return
    with emulated_bench(board, seed=args.seed) as bench:
        yield scanner_client(bench, board), bench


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
        raise CliError(f"the scanner runs firmware for {ident.board}, the board file is {board.revision}")
    return 0


def cmd_pair(args: argparse.Namespace) -> int:
    from ledloc.commands.pair import run
    from ledloc.host.pairing import PairingFailed

    if (args.port is None) != (args.robot_port is None):
        raise CliError("--port and --robot-port go together: both boards get the key")
    board = load_board(args.board)
    try:
        rows = run(board, args.port, args.robot_port, bench_seed(args))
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
        raise CliError(str(exc), BAD_PLAN) from None


def cmd_localize(args: argparse.Namespace) -> int:
    from ledloc.commands.localize import Report, check_against_reference, summary, table

    board = load_board(args.board)
    plan = _fault_plan(args, board)
    args.seed = bench_seed(args, None if plan is None else plan.seed)
    poses = _localize_poses(args, board)
    reports = []
    with scanner_session(args, board) as (client, bench):
        client.wait_ready()
        # TRACE feeds the reference check, which a plan skips: a plan runs as the fault tests run it
        trace = bench is not None and plan is None
        for i, pose in enumerate(poses):
            if bench is not None:
                bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
                if plan is not None and i == 0:  # its times count from the first fix (as CI runs it)
                    plan.install(bench, board)
                start = bench.now
            # the wait allows every re-calibration the scanner may do (a robot reset, risen light)
            fix = locate(client, board, args.strategy, args.estimator, trace=trace,
                         recoveries=ROBOT_RECOVERIES_MAX, verify=args.verify)
            # the reference models a sound floor: under a fault plan there is nothing to compare with
            reference = check_against_reference(board, pose, fix, bench.now - start) if trace else None
            reports.append(Report(board, fix, pose, reference, plan=plan, verify=args.verify))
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
        if len(reports) > 1:
            for key, value in summary(reports).items():
                print(f"{key:<22} {'-' if value is None else f'{value:.4g}'}")
    if args.png:
        from ledloc.commands.floorplot import draw

        for report, path in zip(reports, _png_paths(args.png, len(reports)), strict=True):
            draw(report, path)
    return 0 if all(r.fix.ok for r in reports) else NOT_LOCALIZED


def cmd_trace(args: argparse.Namespace) -> int:
    from ledloc.commands.localize import Report, check_against_reference, table
    from ledloc.commands.trace import recording
    from ledloc.runs.poses import default_pose, parse_pose

    args.seed = bench_seed(args)
    board = load_board(args.board)
    try:
        pose = parse_pose(args.pose) if args.pose else default_pose(board)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    with emulated_scanner(board, seed=args.seed) as (bench, client):
        bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
        with recording(bench, board, args.vcd, args.radio_log) as rec:
            start = bench.now
            fix = locate(client, board, args.strategy, args.estimator, trace=True)
            elapsed = bench.now - start
    report = Report(board, fix, pose, check_against_reference(board, pose, fix, elapsed))
    print(table(report) + "\n")
    print(f"vcd        {rec.vcd} ({rec.signals} signals, {elapsed:.3f} s simulated)")
    print(f"radio log  {rec.radio_log} ({rec.packets} packets)")
    return 0 if fix.ok else NOT_LOCALIZED


def _numbers(text: str, kind: type, option: str) -> tuple:
    try:
        values = tuple(kind(v) for v in text.split(","))
    except ValueError:
        raise CliError(f"{option} wants comma-separated numbers, got {text!r}") from None
    if not values or any(not v > 0 for v in values):
        raise CliError(f"{option} values must be > 0, got {text!r}")
    return values


def cmd_study(args: argparse.Namespace) -> int:
    from ledloc.commands.study import Plan, plot, run_study, summary, write_csv

    engines = ("reference", "device") if args.engine == "both" else (args.engine,)
    if args.poses < 2 or args.device_poses < 2:
        raise CliError(f"--poses and --device-poses want at least 2, got {args.poses}, {args.device_poses}")
    plan = Plan(board=args.board, engines=engines, grids=_numbers(args.grids, int, "--grids"),
                rhos=_numbers(args.rhos, float, "--rhos"), poses=args.poses,
                device_rhos=_numbers(args.device_rhos, float, "--device-rhos"),
                device_poses=args.device_poses, jobs=args.jobs or os.cpu_count() or 1, seed=args.seed)
    board = load_board(args.board)
    try:
        rows = run_study(plan, show_progress=not args.quiet)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, args.out / "study.csv")
    pictures = plot(rows, args.out, board.robot.sensor_count)
    print(summary(rows, board.robot.sensor_count))
    print(f"\nwrote {args.out / 'study.csv'}" + "".join(f", {p}" for p in pictures))
    return 0


def cmd_check_board(args: argparse.Namespace) -> int:
    from ledloc.commands.check_board import check, report

    findings = check(args.file)
    print(report(findings))
    failed = [f for f in findings if not f.ok]
    if failed:
        raise CliError(f"{args.file}: {failed[0].check}: {failed[0].detail}")
    return 0


def cmd_compare_boards(args: argparse.Namespace) -> int:
    from ledloc.commands.compare_boards import IncomparableBoards, compare, report

    if args.poses < 2:
        raise CliError(f"--poses wants at least 2, got {args.poses}")
    try:
        rows = compare(args.a, args.b, args.strategy, args.estimator, args.poses, args.seed,
                       args.jobs or os.cpu_count() or 1)
    except IncomparableBoards as exc:
        raise CliError(str(exc)) from None
    print(report(rows, load_board(args.a).revision, load_board(args.b).revision))
    regressions = [r.figure for r in rows if r.regression]
    if regressions:
        raise CliError(f"{args.b} regresses against {args.a} on {', '.join(regressions)}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from ledloc.commands.bench import measure, report, write_json

    if args.runs < 1 or args.fixes < 1:
        raise CliError(f"--runs and --fixes want counts >= 1, got {args.runs} and {args.fixes}")
    result = measure(args.runs, args.board, args.fixes)
    print(report(result))
    if args.json:
        write_json(result, args.json)
    return 0


CONTROL_HELP = ("commands on stdin, one per line: pose X,Y,HEADING | ambient LUX | height MM | noise MV "
                "(each answered 'ok ...' or 'error ...' on stdout); when stdin is a pipe or socket, its "
                "end stops the emulator")


def control(bench: Bench, line: str) -> str:
    """One line of emulate's control channel (stdin): set a physical quantity of the bench."""
    from ledloc.runs.poses import parse_pose

    word, _, value = line.strip().partition(" ")
    try:
        if word == "pose":
            pose = parse_pose(value)
            bench.light.set_pose(pose.x, pose.y, pose.heading_deg)
            return f"ok pose {pose.x:g},{pose.y:g},{pose.heading_deg:g}"
        setters = {"ambient": "ambient_lux", "height": "height_mm", "noise": "noise_mv"}
        if word in setters:
            setattr(bench.light, setters[word], float(value))
            return f"ok {word} {float(value):g}"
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
    channel = ControlChannel(STDIN_FD)
    with emulated_bench(board, seed=args.seed) as bench:
        path = bench.open_pty("scanner")
        print(f"scanner UART on {path} ({board.scanner.uart_baud} 8N1); Ctrl-C stops", flush=True)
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


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ledloc", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    def common(p: argparse.ArgumentParser, plan: bool = False) -> None:
        p.add_argument("--board", default="rev-a", help="board revision or board file (default rev-a)")
        p.add_argument("--seed", type=int, help=f"seed of the emulated bench (default {DEFAULT_SEED}"
                       + ("; with --faults, the plan's, and no other)" if plan else ")"))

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
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument("--png", type=Path, metavar="FILE",
                   help="draw the floor and the fix (FILE-<i>.png for N > 1)")
    p.add_argument("--port", help="a real scanner's serial device instead of the emulated bench")
    p.set_defaults(func=cmd_localize)

    p = sub.add_parser("trace", help="record one fix to a VCD and a python-can log of the radio traffic")
    common(p)
    fix_options(p)
    p.add_argument("--vcd", type=Path, default=Path("build/trace/locate.vcd"),
                   help="the VCD to write (default build/trace/locate.vcd)")
    p.add_argument("--radio-log", type=Path, default=Path("build/trace/locate.asc"),
                   help="the python-can log to write, .asc or .blf (default build/trace/locate.asc)")
    p.set_defaults(func=cmd_trace)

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
    p.add_argument("--jobs", type=int, default=0, help="worker processes (default: every core)")
    p.add_argument("--seed", type=int, default=1, help="pose seed (default 1)")
    p.add_argument("--out", type=Path, default=Path("build/study"),
                   help="output folder (default build/study)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("check-board", help="check a board revision before it is fabricated")
    p.add_argument("file", help="the board file (or a revision name)")
    p.set_defaults(func=cmd_check_board)

    p = sub.add_parser("compare-boards", help="the same seeded poses on two revisions, side by side")
    p.add_argument("a", help="the baseline board file or revision")
    p.add_argument("b", help="the board file or revision compared with it")
    fix_options(p, pose=False)
    p.add_argument("--poses", type=int, default=50, help="seeded poses (default 50)")
    p.add_argument("--seed", type=int, default=1, help="pose seed (default 1)")
    p.add_argument("--jobs", type=int, default=0, help="worker processes (default: every core)")
    p.set_defaults(func=cmd_compare_boards)

    p = sub.add_parser("bench", help="the benchmarks: emulator MHz vs plain simavr, fixes per second")
    p.add_argument("--board", default="rev-a", help="board revision or board file (default rev-a)")
    p.add_argument("--runs", type=int, default=5, help="runs per figure, the median is reported (default 5)")
    p.add_argument("--fixes", type=int, default=10, help="fixes per run for the fix figures (default 10)")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the figures to FILE")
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
    p.add_argument("--gdb", metavar="BOARD[:PORT]",
                   help="a GDB remote stub on 127.0.0.1 for BOARD (scanner or robot); the bench waits for "
                        "avr-gdb, and simulated time stops while it holds the board")
    p.set_defaults(func=cmd_emulate)
    return parser


_FAILURES: tuple[type[Exception], ...] = (CliError, BoardError, BuildError, BenchError, ReplyTimeout,
                                          ProtocolError, OSError)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except _FAILURES as exc:
        print(f"ledloc {args.command}: {exc}".splitlines()[0], file=sys.stderr)
        return exc.status if isinstance(exc, CliError) else FAILED
