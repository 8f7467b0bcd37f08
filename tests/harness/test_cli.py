"""The `ledloc` command (python -m ledloc.commands.cli), run as a user runs it: a subprocess, its exit status,
its stdout and stderr. Oracles: the board file, the options the CLI documents (its module docstring and
the README), and the rule that a failure exits non-zero with a one-line reason."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import can
import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib import colormaps
from matplotlib.colors import to_hex

from ledloc.board import Board
from ledloc.board.wiring import LATCH_BITS
from ledloc.build import build_firmware
from ledloc.commands.floorplot import ESTIMATE_COLOUR, TRUE_COLOUR
from ledloc.emu import radio_auth as auth
from ledloc.emu.canbus import ACK_BIT
from ledloc.emu.vcd import read_vcd
from ledloc.faults.effects import led_effect, sure_seers
from ledloc.faults.plan import LatchStuck
from ledloc.host.locate import CHECK_FRAMES
from ledloc.paths import REPO_ROOT
from ledloc.reference.geometry import Scene
from ledloc.reference.optics import Model
from ledloc.runs.bringup import BOOT_TIME_S
from ledloc.runs.oracle import Reference, accuracy_bound
from ledloc.runs.poses import default_pose

TIMEOUT_S = 120
SEMVER = re.compile(r"\d+\.\d+\.\d+")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"  # PNG specification, section 5.2
TAB10 = colormaps["tab10"]  # the per-LDR colours of ledloc.commands.floorplot


def ledloc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", *args], cwd=REPO_ROOT, capture_output=True,
                          text=True, timeout=TIMEOUT_S)


@pytest.mark.emulator_only
def test_identify_on_the_emulated_bench_reports_the_board_file(board: Board) -> None:
    done = ledloc("identify", "--board", str(board.path))
    assert done.returncode == 0, done.stderr
    rows = dict(re.fullmatch(r"(\S+)\s+(.+)", row).groups() for row in done.stdout.splitlines())
    assert SEMVER.fullmatch(rows["firmware"]), rows
    assert rows["board"] == board.revision
    assert rows["grid"] == f"{board.matrix.rows}x{board.matrix.cols}"
    assert "emulated" in rows["scanner"] and board.revision in rows["scanner"]


HELP = {
    "ledloc": ([], ["localize", "trace", "study", "check-board", "compare-boards", "bench", "identify",
                    "emulate"]),
    "compare-boards": (["compare-boards"], ["--poses", "--strategy", "--estimator", "--seed", "--jobs"]),
    "check-board": (["check-board"], ["file"]),
    "study": (["study"], ["--engine", "--grids", "--rhos", "--poses", "--device-poses", "--jobs", "--out"]),
    "bench": (["bench"], ["--board", "--runs", "--fixes", "--json", "--out"]),
    "trace": (["trace"], ["--board", "--pose", "--strategy", "--estimator", "--vcd", "--radio-log"]),
    "localize": (["localize"], ["--board", "--pose", "--random", "--strategy", "--estimator", "--json",
                                "--png", "--port", "--verify", "--faults"]),
    "identify": (["identify"], ["--board", "--port"]),
    "emulate": (["emulate"], ["--board", "--fast", "pose X,Y,HEADING"]),
}


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
@pytest.mark.parametrize(("command", "options"), HELP.values(), ids=HELP.keys())
def test_help_exits_0_and_names_the_options(command: list[str], options: list[str]) -> None:
    done = ledloc(*command, "--help")
    assert done.returncode == 0, done.stderr
    for option in options:
        assert option in done.stdout


USAGE_ERRORS = {
    "unknown-subcommand": (["frobnicate"], "frobnicate"),
    "no-subcommand": ([], "identify"),
    "unknown-option": (["identify", "--bogus"], "--bogus"),
    "unknown-top-level-option": (["--bogus", "identify"], "--bogus"),
    "option-of-another-subcommand": (["identify", "--fast"], "--fast"),
    "bad-seed": (["identify", "--seed", "x"], "--seed"),
    "unknown-strategy": (["localize", "--strategy", "bogus"], "--strategy"),
    "unknown-estimator": (["localize", "--estimator", "bogus"], "--estimator"),
    "check-board-no-file": (["check-board"], "file"),
}


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
@pytest.mark.parametrize(("args", "named"), USAGE_ERRORS.values(), ids=USAGE_ERRORS.keys())
def test_a_usage_error_exits_non_zero_and_says_why(args: list[str], named: str) -> None:
    done = ledloc(*args)
    assert done.returncode != 0
    assert named in done.stderr
    assert done.stdout == ""


# One exit-status scheme for every command (the CLI's docstring, README "Exit statuses"): 2 a usage or
# input error, 3 the environment; each with one line on stderr naming the culprit and nothing on stdout.
FAILURES = {
    "missing-port": (["identify", "--port", "/dev/does-not-exist"], "/dev/does-not-exist", 3),
    "unknown-board": (["identify", "--board", "no-such-rev"], "no-such-rev", 2),
    "missing-board-file": (["identify", "--board", "/nonexistent/rev-z.toml"], "/nonexistent/rev-z", 2),
    "localize-missing-port": (["localize", "--port", "/dev/does-not-exist"], "/dev/does-not-exist", 3),
    "malformed-pose": (["localize", "--pose", "1,2"], "--pose", 2),
    "non-finite-pose": (["localize", "--pose", "1,nan,0"], "--pose", 2),
    "pose-and-random": (["localize", "--pose", "7,7,0", "--random", "3"], "--random", 2),
    "random-on-a-real-floor": (["localize", "--random", "3", "--port", "/dev/null"], "--random", 2),
    "random-zero": (["localize", "--random", "0"], "--random", 2),
    "faults-on-a-real-floor": (["localize", "--faults", "plan.toml", "--port", "/dev/null"], "--port", 2),
    "png-to-a-missing-folder": (["localize", "--png", "no-such-folder/fix.png"], "no-such-folder", 2),
    "trace-malformed-pose": (["trace", "--pose", "x"], "--pose", 2),
    "bench-zero-runs": (["bench", "--runs", "0"], "--runs", 2),
    "bench-out-to-a-missing-folder": (["bench", "--out", "no-such-folder/b.json"], "no-such-folder", 2),
    "compare-too-few-poses": (["compare-boards", "rev-a", "rev-b", "--poses", "1"], "--poses", 2),
    "study-out-in-a-missing-folder": (["study", "--out", "no-such-folder/study"], "no-such-folder", 2),
    "sweep-out-in-a-missing-folder": (["sweep", "p.toml", "--out", "no-such-folder/s"], "no-such-folder", 2),
    "check-board-missing-file": (["check-board", "/nonexistent/rev-z.toml"], "/nonexistent/rev-z.toml", 2),
}


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
@pytest.mark.parametrize(("args", "named", "status"), FAILURES.values(), ids=FAILURES.keys())
def test_a_failure_exits_with_its_status_and_one_line_naming_the_culprit(args: list[str], named: str,
                                                                          status: int) -> None:
    done = ledloc(*args)
    assert done.returncode == status, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert named in lines[0]
    assert "Traceback" not in done.stderr and not done.stdout


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
@pytest.mark.parametrize("command", ["check-board", "identify"])
def test_a_pin_used_twice_names_the_board_file_once(tmp_path: Path, command: str) -> None:
    broken = tmp_path / "dup.toml"
    text = (REPO_ROOT / "fixtures" / "boards" / "rev-a.toml").read_text()
    assert 'decoder_e3 = "PC4"' in text
    broken.write_text(text.replace('decoder_e3 = "PC4"', 'decoder_e3 = "PC5"', 1))  # radio_ce's pin
    done = ledloc(command, *([str(broken)] if command == "check-board" else ["--board", str(broken)]))
    assert done.returncode == (1 if command == "check-board" else 2), done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].count(str(broken)) == 1 and "PC5 is already used" in lines[0], lines


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
def test_every_help_states_the_exit_statuses() -> None:
    """Every subcommand's --help, the subcommands as `ledloc --help` lists them."""
    listed = re.search(r"\{([a-z,-]+)\}", ledloc("--help").stdout)[1].split(",")
    assert {c[0] for c, _ in HELP.values() if c} <= set(listed)
    for command in [[], *([c] for c in listed)]:
        done = ledloc(*command, "--help")
        text = " ".join(done.stdout.split())
        assert "exit status: 0 ok; 1 the checked thing failed" in text, command
        assert "2 a usage or input error; 3 the environment" in text, command


def test_version() -> None:
    done = ledloc("--version")
    assert done.returncode == 0 and SEMVER.search(done.stdout) and done.stdout.startswith("ledloc ")


# ------------------------------------------------------------------------------------ localize


def localize_json(*args: str) -> tuple[int, dict]:
    done = ledloc("localize", "--json", *args)
    assert "Traceback" not in done.stderr, done.stderr
    return done.returncode, json.loads(done.stdout)


@pytest.mark.emulator_only
def test_localize_json_reports_the_fix_beside_the_true_pose(board: Board) -> None:
    """The documented keys; the error is the distance between the two poses it reports; the fix is
    within the reference's accuracy bound and the reference agrees with every frame."""
    code, out = localize_json("--board", str(board.path), "--pose", "6.4,9.2,123")
    assert code == 0
    for key in ("true", "estimate", "error_pitch", "heading_error_deg", "frames", "scan_ms", "retries",
                "strategy", "estimator", "status"):
        assert key in out, key
    assert out["true"] == {"x": 6.4, "y": 9.2, "heading": 123.0}
    assert (out["status"], out["strategy"], out["estimator"]) == ("ok", "gray", "rigid-fit")
    est = out["estimate"]
    assert out["error_pitch"] == pytest.approx(math.hypot(est["x"] - 6.4, est["y"] - 9.2), abs=1e-9)
    assert out["error_mm"] == pytest.approx(out["error_pitch"] * board.matrix.pitch_mm)
    assert out["heading_error_deg"] == pytest.approx(abs((est["heading"] - 123 + 180) % 360 - 180))
    assert out["reference"] == "agrees"
    assert out["error_pitch"] <= accuracy_bound(Reference.of(board))
    assert len(out["sensors"]) == board.robot.sensor_count
    assert 0 < out["scan_ms"] <= board.timing.scan_budget_ms
    assert out["recal"] == 0 and out["verify"] is None and out["fault_plan"] is None
    assert {"floor_lit", "floor_dark"} <= set(out["checks"])
    assert set(out["faults"]) <= {f["ldr"] for f in out["findings"]}, "an LDR left out has a finding"
    assert not any(s["used"] for s in out["sensors"] if s["ldr"] in out["faults"])


@pytest.mark.emulator_only
def test_localize_table_and_png(board: Board, tmp_path: Path) -> None:
    png = tmp_path / "fix.png"
    done = ledloc("localize", "--board", str(board.path), "--png", str(png))
    assert done.returncode == 0, done.stderr
    rows = dict(re.fullmatch(r"(\S+(?: \S+)?)\s{2,}(.+)", row).groups()
                for row in done.stdout.split("\n\n")[1].splitlines())
    for key in ("status", "true pose", "estimate", "error", "heading error", "frames", "scan time",
                "radio retries", "reference"):
        assert key in rows, key
    assert rows["status"] == "ok" and rows["reference"] == "agrees"
    assert png.read_bytes().startswith(PNG_SIGNATURE)
    colours = png_colours(png)
    assert colour_pixels(colours, ESTIMATE_COLOUR) > 0, "the estimated outline is drawn"
    assert colour_pixels(colours, TRUE_COLOUR) > 0, "the true outline is drawn"
    ldr_rows = done.stdout.split("\n\n")[2].splitlines()[1:]
    detected = [int(r.split()[0]) for r in ldr_rows if r.split()[1] in ("found", "multiple")]
    for k in detected:  # each detected LDR's LEDs are ringed in its colour
        assert colour_pixels(colours, to_hex(TAB10(k % 10))) > 0, f"LDR {k}"


@pytest.mark.emulator_only
def test_localize_png_of_a_failed_fix_has_no_estimate(board: Board, tmp_path: Path) -> None:
    png = tmp_path / "none.png"
    done = ledloc("localize", "--board", str(board.path), "--pose=-50,-50,0", "--png", str(png))
    assert done.returncode == 1, done.stderr
    colours = png_colours(png)
    assert colour_pixels(colours, ESTIMATE_COLOUR) == 0
    assert colour_pixels(colours, "#d0d0d0") > board.matrix.rows * board.matrix.cols, "every LED drawn"


def table_rows(stdout: str) -> dict[str, str]:
    """The key/value rows of a localize table (its second block, after the scanner line)."""
    return dict(re.fullmatch(r"(\S+(?: \S+)?)\s{2,}(.+)", row).groups()
                for row in stdout.split("\n\n")[1].splitlines())


def findings_rows(stdout: str) -> list[list[str]]:
    """The findings block of a localize table: one row per FLT line, split on two spaces or more."""
    blocks = [b for b in stdout.split("\n\n") if b.startswith("LDR  finding")]
    assert len(blocks) <= 1, stdout
    return [re.split(r"\s{2,}", row.strip()) for row in blocks[0].splitlines()[1:]] if blocks else []


def stuck_high_near_the_default_pose(board: Board) -> tuple[LatchStuck, list[int]]:
    """A 74HC574 output stuck HIGH whose LEDs (its row in every decoder phase) an LDR at the default
    pose is sure to see, and those LDRs: on rev-a latch 1 Q0, row 8 columns 0..7, seen by LDR 4 (on a
    board where none sees that one, the first output, in wiring order, that one does)."""
    model, pose = Reference.of(board).model, default_pose(board)
    outputs = [(1, 0)] + [(k, b) for k in range(len(board.matrix.latches)) for b in range(LATCH_BITS)]
    for latch, bit in outputs:
        if latch >= len(board.matrix.latches):
            continue
        fault = LatchStuck(latch=latch, bit=bit, level=1)
        seers = [int(k) for k in np.flatnonzero(sure_seers(model, pose, led_effect(board, fault)[1]))]
        if seers:
            return fault, seers
    pytest.skip(f"no LDR at the default pose is sure to see any latch output of {board.revision}")


PLAN_SEED = 7


def write_plan(path: Path, fault: LatchStuck) -> Path:
    path.write_text(f"seed = {PLAN_SEED}\n[[fault]]\nkind = \"latch-stuck\"\nlatch = {fault.latch}\n"
                    f"bit = {fault.bit}\nlevel = {fault.level}\n")
    return path


@pytest.mark.emulator_only
def test_localize_with_a_latch_output_stuck_high_reports_stray_light(board: Board, tmp_path: Path) -> None:
    """An LED that stays on under an LDR: LOC ends in ERR FAULT stray-light (no fix: exit 1), an FLT
    line names every LDR the optics say is sure to see the stuck LEDs, where the fix put it (within
    the accuracy bound of the LDR), and the bench ran with the plan's seed."""
    fault, seers = stuck_high_near_the_default_pose(board)
    plan = write_plan(tmp_path / "stuck.toml", fault)
    done = ledloc("localize", "--board", str(board.path), "--faults", str(plan))
    assert done.returncode == 1, done.stderr
    rows = table_rows(done.stdout)
    assert rows["status"] == "stray-light  (ERR FAULT stray-light)"
    assert f"seed {PLAN_SEED}" in done.stdout.splitlines()[0] and f"seed {PLAN_SEED}," in rows["fault plan"]
    assert "reference" not in rows, "the reference models a sound floor: it is not checked under faults"
    stray = {int(r[0]) for r in findings_rows(done.stdout) if r[1] == "stray-light"}
    assert set(seers) <= stray, (seers, done.stdout)

    code, out = localize_json("--board", str(board.path), "--faults", str(plan))
    assert code == 1 and out["status"] == "stray-light" and out["estimate"] is None
    assert out["fault_plan"] == {"seed": PLAN_SEED, "fault": [fault.to_mapping()]}
    assert {f["ldr"] for f in out["findings"] if f["kind"] == "stray-light"} == stray
    truth = Scene.from_board(board).sensor_positions(default_pose(board))
    bound = accuracy_bound(Reference.of(board))
    for f in out["findings"]:
        assert f["point"] is not None and math.dist(f["point"], truth[f["ldr"]]) <= bound, f


@pytest.mark.emulator_only
def test_localize_shows_a_robot_reset_recovered(board: Board, tmp_path: Path) -> None:
    """A robot reset mid-scan through the user's path (no host CAL): the first LOC calibrates the robot
    new to the scanner (not counted), the reset loses that calibration, the LOC recovers it: recal 1,
    and an ok fix within the bound."""
    plan = tmp_path / "reset.toml"
    plan.write_text(f'seed = {PLAN_SEED}\n[[fault]]\nkind = "robot-reset"\nat_ms = 1500\n')
    code, out = localize_json("--board", str(board.path), "--faults", str(plan))
    assert code == 0 and out["status"] == "ok", out["status"]
    assert out["recal"] == 1
    est, truth = out["estimate"], default_pose(board)
    assert math.dist((est["x"], est["y"]), (truth.x, truth.y)) <= accuracy_bound(Reference.of(board))


@pytest.mark.emulator_only
def test_localize_refuses_a_plan_that_cannot_act_and_warns_of_one_too_late(board: Board,
                                                                           tmp_path: Path) -> None:
    idle = tmp_path / "idle.toml"
    idle.write_text(f'seed = {PLAN_SEED}\n[[fault]]\nkind = "flicker"\nmains_hz = 50\ndepth = 0.5\n')
    done = ledloc("localize", "--board", str(board.path), "--faults", str(idle))
    assert done.returncode == 2 and not done.stdout, done.stderr
    assert "fault 0: flicker: no effect: the room's light is 0 lx" in done.stderr
    late = tmp_path / "late.toml"
    late.write_text(f'seed = {PLAN_SEED}\n[[fault]]\nkind = "led-dead"\nrow = 0\ncol = 0\nat_ms = 600000\n')
    done = ledloc("localize", "--board", str(board.path), "--faults", str(late))
    assert done.returncode == 0, done.stderr
    warnings = [line for line in done.stderr.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "fault 0 (led-dead at 600000 ms) never acted" in warnings[0], done.stderr


BAD_PLANS = {
    "unknown-fault-key": ('seed = 7\n[[fault]]\nkind = "latch-stuck"\nlatch = 1\nbitt = 0\n', "bitt"),
    "unknown-plan-key": ('sede = 7\n[[fault]]\nkind = "latch-stuck"\n', "sede"),
    "out-of-range-value": ('seed = 7\n[[fault]]\nkind = "latch-stuck"\nlevel = 2\n', "level"),
    "unknown-kind": ('[[fault]]\nkind = "gremlins"\n', "gremlins"),
    "not-toml": ("seed = \n", "not valid TOML"),
}


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
@pytest.mark.parametrize(("text", "named"), BAD_PLANS.values(), ids=BAD_PLANS.keys())
def test_a_malformed_fault_plan_exits_2_naming_the_bad_key(tmp_path: Path, text: str, named: str) -> None:
    plan = tmp_path / "bad.toml"
    plan.write_text(text)
    done = ledloc("localize", "--faults", str(plan))
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and named in lines[0] and str(plan) in lines[0], done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""


def test_a_seed_other_than_the_plans_is_refused(tmp_path: Path) -> None:
    plan = write_plan(tmp_path / "plan.toml", LatchStuck())
    done = ledloc("localize", "--faults", str(plan), "--seed", str(PLAN_SEED + 1))
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and "--seed" in lines[0] and str(PLAN_SEED) in lines[0], done.stderr
    assert done.stdout == ""


VERIFY_ROW = re.compile(r"(\d+) LEDs tested in [\d.]+ ms: (\d+) dark, (\d+) left untested")


@pytest.mark.emulator_only
def test_localize_verify_reports_the_leds_it_tested(board: Board) -> None:
    """On a sound floor at the default pose LOC VERIFY tests some LEDs and finds none dark; the fix
    still agrees with the reference; the JSON says the same as the table (same seed, same run)."""
    done = ledloc("localize", "--board", str(board.path), "--verify")
    assert done.returncode == 0, done.stderr
    rows = table_rows(done.stdout)
    assert rows["status"] == "ok" and rows["reference"] == "agrees"
    tested, dark, untested = (int(v) for v in VERIFY_ROW.fullmatch(rows["verify"]).groups())
    assert tested >= 1 and dark == 0
    assert not [r for r in findings_rows(done.stdout) if r[1] == "dark-led"]
    code, out = localize_json("--board", str(board.path), "--verify")
    assert code == 0
    verify = out["verify"]
    assert (verify["tested"], verify["dark"], verify["untested"]) == (tested, dark, untested)
    assert verify["ms"] > 0


def png_colours(path: Path) -> np.ndarray:
    """The PNG's pixels as 0xRRGGBB integers."""
    rgb = np.rint(mpimg.imread(path)[:, :, :3] * 255).astype(np.int64)
    return rgb[:, :, 0] << 16 | rgb[:, :, 1] << 8 | rgb[:, :, 2]


def colour_pixels(colours: np.ndarray, hex_colour: str) -> int:
    return int((colours == int(hex_colour.lstrip("#"), 16)).sum())


@pytest.mark.emulator_only
def test_localize_off_the_floor_exits_1_and_says_why(board: Board) -> None:
    # "--pose=": argparse would read a bare -50 as an option
    code, out = localize_json("--board", str(board.path), "--pose=-50,-50,0")
    assert code == 1
    assert out["status"] == "too-few-sensors" and out["estimate"] is None and out["error_pitch"] is None
    assert out["reference"] == "agrees"


@pytest.mark.emulator_only
def test_localize_random_poses_are_seeded(board: Board) -> None:
    runs = [localize_json("--board", str(board.path), "--random", "2", "--seed", str(seed))[1]
            for seed in (5, 5, 6)]
    assert runs[0] == runs[1], "the same seed places the robot alike and gives the same fixes"
    assert [f["true"] for f in runs[0]["fixes"]] != [f["true"] for f in runs[2]["fixes"]]
    assert runs[0]["summary"]["fixes"] == 2


# ------------------------------------------------------------------------------------ trace

NRF24_W_TX_PAYLOAD = 0xA0  # nRF24L01+ Product Specification §8.3.1 Table 20: W_TX_PAYLOAD 1010 0000
REFRESH_COUNT_TOLERANCE = 0.02


@pytest.mark.emulator_only
def test_trace_writes_a_vcd_and_a_radio_log_of_the_fix(board: Board, tmp_path: Path) -> None:
    """The VCD has every display and radio signal with the activity a fix must have; the radio log
    reads back with python-can: per frame one sample request and one reply, each auto-ACKed."""
    vcd, log = tmp_path / "fix.vcd", tmp_path / "fix.asc"
    done = ledloc("trace", "--board", str(board.path), "--vcd", str(vcd), "--radio-log", str(log))
    assert done.returncode == 0, done.stderr
    rows = dict(re.fullmatch(r"(\S+(?: \S+)?)\s{2,}(.+)", row).groups()
                for row in done.stdout.split("\n\n")[0].splitlines())
    frames, retries = int(rows["frames"]), int(rows["radio retries"])
    simulated = float(re.search(r"([\d.]+) s simulated", done.stdout).group(1))

    widths, changes = read_vcd(vcd)
    m = board.matrix
    assert widths["bus"] == 8 and widths["scanner_spi_out"] == 8
    assert {f"Y{j}" for j in range(m.decoder_phases)} <= set(widths)
    enables = [t for t, v in changes["E3"] if v == 1]
    # The robot, new to the scanner, is calibrated first with the column sinks off (E3 held low, the
    # floor dark and settled): the refresh runs on, but enables none of the decoder's outputs then.
    phase_ns = 1e9 / (m.refresh_hz * m.decoder_phases)
    off_s = sum(b - a for a, b in zip(enables, enables[1:], strict=False) if b - a > 2 * phase_ns) / 1e9
    assert off_s >= Model.from_board(board).dark_settle_s(), "one calibration, the LDRs settled dark"
    expected = (simulated - off_s) * m.refresh_hz * m.decoder_phases
    assert abs(len(enables) - expected) <= REFRESH_COUNT_TOLERANCE * expected + m.decoder_phases
    assert sum(v == NRF24_W_TX_PAYLOAD for _, v in changes["scanner_spi_out"]) >= frames
    assert sum(v == 0 for _, v in changes["scanner_radio_csn"]) >= 2 * frames
    assert any(v == 0 for _, v in changes["robot_radio_irq"]), "the robot's radio IRQ fired"

    packets = list(can.LogReader(str(log)))
    acks = [p for p in packets if p.arbitration_id >> ACK_BIT & 1]
    # A fresh bench: the robot's epoch moved on at its boot, so the scanner's first request is for an
    # older one and gets an EPOCH_REPLY, then goes again at once (one more request and reply, no retry).
    # A frame is its length byte, then the payload: the type is the payload's second byte.
    epoch_replies = [p for p in packets if p not in acks and p.data[1 + auth.OFF_TYPE] == auth.EPOCH_REPLY]
    # The calibration, the search's frames and the check frames, each sampled once, then the fix: the
    # points to the robot (POINTS_LOW and POINTS_HIGH) and one ESTIMATE, each a request and its reply.
    fix_exchanges = sum(p.data[1 + auth.OFF_TYPE] in (auth.POINTS_LOW, auth.POINTS_HIGH, auth.ESTIMATE)
                        for p in packets if p not in acks)
    assert fix_exchanges == 3
    exchanges = 1 + frames + CHECK_FRAMES + fix_exchanges + len(epoch_replies)
    assert len(epoch_replies) == 1
    assert retries == 0 and len(packets) == 4 * exchanges and len(acks) == 2 * exchanges


# ------------------------------------------------------------------------------------ bench


@pytest.mark.emulator_only
def test_bench_writes_the_figures_and_they_are_consistent(board: Board, tmp_path: Path) -> None:
    """The documented keys; a default fix takes, in simulated time, at least its check frames' holds
    (the search's frames the robot decides sooner) and at most the board's scan budget (plus the host
    exchange), so sim-per-wall / fixes-per-s lies there."""
    out = tmp_path / "bench.json"
    done = ledloc("bench", "--board", str(board.path), "--runs", "1", "--fixes", "2", "--json",
                  "--out", str(out))
    assert done.returncode == 0, done.stderr
    figures = json.loads(out.read_text())
    assert json.loads(done.stdout) == figures, "--json prints the figures --out writes"
    for key in ("mhz_per_core_lockstep", "mhz_plain_simavr", "sim_per_wall_fix", "fixes_per_s",
                "suite_poses_per_s"):
        assert figures[key] > 0, key
    sim_per_fix = figures["sim_per_wall_fix"] / figures["fixes_per_s"]
    hold_s = Reference.of(board).design.frame_hold_s()
    assert CHECK_FRAMES * hold_s <= sim_per_fix <= board.timing.scan_budget_ms / 1000 + 0.1


def test_a_busy_serial_port_is_refused_as_busy() -> None:
    """A port another program holds (here: a pty opened exclusively by this test) is one clear error."""
    import os

    import serial

    master, slave = os.openpty()
    path = os.ttyname(slave)
    try:
        with serial.Serial(path, exclusive=True):
            done = ledloc("identify", "--port", path)
        assert done.returncode == 3
        lines = done.stderr.splitlines()
        assert len(lines) == 1 and path in lines[0] and "busy" in lines[0].lower(), done.stderr
    finally:
        os.close(master)
        os.close(slave)


# ------------------------------------------------------------------------------------ --image


@pytest.mark.emulator_only
def test_identify_runs_a_foreign_image_with_one_warning_line(board: Board) -> None:
    """The scanner's build as Intel HEX in the scanner slot, no robot: it answers, and the missing
    tags are said in one line on stderr."""
    hex_file = build_firmware(board)["scanner"].with_suffix(".hex")
    done = ledloc("identify", "--board", str(board.path), "--image", f"scanner={hex_file}",
                  "--image", "robot=none")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("ledloc identify: warning: board 'scanner'") and "Intel HEX" in lines[0]


@pytest.mark.emulator_only
@pytest.mark.board_independent  # the trace's start (before the first instruction), not the board's wiring
def test_trace_records_from_power_up(board: Board, tmp_path: Path) -> None:
    """The VCD starts before the first instruction: the scanner driver's radio set-up is in it."""
    vcd, log = tmp_path / "fix.vcd", tmp_path / "fix.asc"
    done = ledloc("trace", "--board", str(board.path), "--vcd", str(vcd), "--radio-log", str(log))
    assert done.returncode == 0, done.stderr
    _, changes = read_vcd(vcd)
    first_csn = changes["scanner_radio_csn"][0][0]
    assert first_csn < BOOT_TIME_S * 1e9, first_csn


@pytest.mark.parametrize(("image", "named"), [
    ("scanner", "expected ROLE=FILE"),
    ("scanner=/no/such.elf", "no such file"),
    ("printer=none", "no slot 'printer'"),
])
@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
def test_a_bad_image_option_is_refused_in_one_line(image: str, named: str) -> None:
    done = ledloc("identify", "--image", image)
    assert done.returncode == 2  # a usage or input error
    assert len(done.stderr.splitlines()) == 1 and named in done.stderr, done.stderr


# The commands that build their benches from --image beyond the ones above, each cheaply: the one
# option (image_option) and the one parser (image_overrides) on every command that builds a bench.
MULTI_BENCH = {
    "bench": ["bench", "--runs", "1", "--fixes", "1", "--json", "--board", "{board}"],
    "study": ["study", "--engine", "device", "--device-rhos", "1.0", "--device-poses", "2", "--jobs", "1",
              "--json", "--board", "{board}", "--out", "{tmp}"],
    "compare-boards": ["compare-boards", "{board}", "{board}", "--poses", "2", "--jobs", "1", "--json"],
}


def _filled(args: list[str], board: Board, tmp_path: Path) -> list[str]:
    return [a.format(board=board.path, tmp=tmp_path) for a in args]


DASK_DEFAULT_PORT = 8787  # a Dask scheduler's HTTP port unless told otherwise


@pytest.fixture
def dask_port_taken() -> Iterator[None]:
    """Dask's default scheduler port held (by this fixture, or already by another cluster), as it is
    when someone else runs a cluster: a sweep must not say so on stderr."""
    import socket

    with socket.socket() as holder:
        try:
            holder.bind(("127.0.0.1", DASK_DEFAULT_PORT))
            holder.listen()
        except OSError:  # held already
            pass
        yield


@pytest.mark.emulator_only
@pytest.mark.board_independent  # the --image option's mechanics on each command: once per CI run
@pytest.mark.parametrize("command", MULTI_BENCH.values(), ids=MULTI_BENCH.keys())
def test_a_tag_less_image_runs_on_every_bench_of_the_command_with_one_warning(board: Board, tmp_path: Path,
                                                                               command: list[str],
                                                                               dask_port_taken: None) -> None:
    """The scanner's build as Intel HEX (no tags) in the scanner slot: accepted, said once on stderr
    however many benches (and workers) the command uses, and every fix is made with it; nothing else
    on stderr (the sweep's cluster quiet with Dask's default port taken)."""
    hex_file = build_firmware(board)["scanner"].with_suffix(".hex")
    done = ledloc(*_filled(command, board, tmp_path), "--image", f"scanner={hex_file}")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"ledloc {command[0]}: warning: board 'scanner': {hex_file}"), lines
    assert "Intel HEX" in lines[0]
    out = json.loads(done.stdout)
    if command[0] == "bench":
        assert out["fixes_per_s"] > 0 and out["suite_poses_per_s"] > 0
    elif command[0] == "compare-boards":
        figures = {f["figure"]: f for f in out["figures"]}
        assert figures["localized_pct"]["a"] == figures["localized_pct"]["b"] == 100.0
        assert figures["agree_pct"]["a"] == figures["agree_pct"]["b"] == 100.0
    else:
        (full,) = [r for r in out["rows"] if r["engine"] == "device" and r["quantity"] == "full_detection"]
        assert full["n"] == 2  # both device poses ran


def test_the_kit_carries_the_image_given_to_every_worker(board: Board) -> None:
    """What the workers run is the kit's bytes: the image given in its slot, the board's build in the
    other; the tag-less image is warned of once, by the client."""
    from ledloc.emu.bench import UntaggedImage
    from ledloc.runs.kit import Kit

    built = build_firmware(board)
    hex_file = built["scanner"].with_suffix(".hex")
    with pytest.warns(UntaggedImage, match="Intel HEX") as said:
        kit = Kit.build([board], {"scanner": hex_file})
    assert len(said) == 1
    (_, images), = kit.boards.values()
    assert images["scanner"] == hex_file.read_bytes() != built["scanner"].read_bytes()
    assert images["robot"] == built["robot"].read_bytes()


BAD_IMAGES = {
    "no-equals": ("scanner", 2, "--image scanner: expected ROLE=FILE"),
    "missing-file": ("scanner=/no/such.hex", 2, "--image scanner=/no/such.hex: no such file"),
    "unknown-slot": ("printer=none", 2, "no slot 'printer'"),
    "no-robot-for-a-fix": ("robot=none", 2, "needs the scanner and the robot on the bench"),
}
FIX_COMMANDS = {
    "bench": ["bench"],
    "study": ["study", "--engine", "device"],
    "compare-boards": ["compare-boards", "rev-a", "rev-a"],
    "sweep": ["sweep", "{plan}"],
    "pair": ["pair"],
    "view": ["view"],
    "localize": ["localize"],
}


@pytest.mark.board_independent  # the CLI's own mechanics: once per CI run
@pytest.mark.parametrize("command", FIX_COMMANDS.values(), ids=FIX_COMMANDS.keys())
@pytest.mark.parametrize(("image", "status", "named"), BAD_IMAGES.values(), ids=BAD_IMAGES.keys())
def test_a_bad_image_value_is_refused_before_any_work(tmp_path: Path, command: list[str], image: str,
                                                      status: int, named: str) -> None:
    plan = tmp_path / "plan.toml"
    plan.write_text("poses = 2\n")
    done = ledloc(*(a.format(plan=plan) for a in command), "--image", image)
    assert done.returncode == status, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and named in lines[0], done.stderr
    assert "Traceback" not in done.stderr and not done.stdout


def test_run_refuses_an_image_for_its_own_slot_and_takes_one_for_the_other(tmp_path: Path) -> None:
    program = tmp_path / "x.elf"
    program.write_bytes(b"\x7fELF")
    done = ledloc("run", str(program), "--image", "scanner=none")
    assert done.returncode == 2 and "IMAGE runs as the scanner" in done.stderr, done.stderr
    done = ledloc("run", str(program), "--image", "robot=/no/such.hex")  # parsed, no longer a traceback
    assert done.returncode == 2 and "--image robot=/no/such.hex: no such file" in done.stderr, done.stderr


@pytest.mark.emulator_only
def test_run_with_the_robot_slot_empty_runs_the_scanner_alone(board: Board) -> None:
    done = ledloc("run", str(build_firmware(board)["scanner"]), "--board", str(board.path), "--input",
                  r"ID\n", "--expect-text", f"board={board.revision}", "--image", "robot=none")
    assert done.returncode == 0, done.stderr


def test_image_and_a_real_port_exclude_each_other() -> None:
    done = ledloc("identify", "--port", "/dev/null", "--image", "robot=none")
    assert done.returncode == 2 and "drop one of them" in done.stderr, done.stderr


@pytest.mark.emulator_only
def test_pair_runs_a_tag_less_robot_image_with_one_warning(board: Board) -> None:
    """The robot's build as Intel HEX in the robot slot: paired, and the new key works over the radio."""
    hex_file = build_firmware(board)["robot"].with_suffix(".hex")
    done = ledloc("pair", "--board", str(board.path), "--image", f"robot={hex_file}")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"ledloc pair: warning: board 'robot': {hex_file}"), lines
    assert re.search(r"^robot\s+epoch=\d+ accepted=1$", done.stdout, re.M), done.stdout
