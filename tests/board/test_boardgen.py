"""The header generator: what the firmware's board headers contain, that they are valid C, and that the
build can tell fresh output from stale or hand-edited output."""

from __future__ import annotations

import ast
import hashlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ledloc.board.description import BOARDS_DIR, load_board
from ledloc.board.headers import generate, generated_paths

BOARD = load_board("rev-a")
RAW = BOARD.data
REV_A_TEXT = (BOARDS_DIR / "rev-a.toml").read_text()
SHARED_SECTIONS = ("matrix", "optics", "radio", "timing")
ROLES = ("scanner", "robot")


@pytest.fixture
def out(tmp_path: Path) -> Path:
    outdir = tmp_path / "gen"
    generate(BOARD, outdir)
    return outdir


def header(out: Path, role: str) -> Path:
    return out / f"board_{role}.h"


def defines(path: Path) -> dict[str, str]:
    return dict(re.findall(r"^#define (\w+) (.+)$", path.read_text(), flags=re.MULTILINE))


def c_value(text: str) -> Any:
    """A generated C literal as the Python value it stands for (the generator's output is the input)."""
    if text.startswith("{"):
        return [c_value(item) for item in text[1:-1].split(", ")]
    if text.startswith('"'):
        # The generator escapes only with \\, \" and \ooo, which a Python bytes literal reads the same.
        return ast.literal_eval("b" + text).decode()
    if re.fullmatch(r"0x[0-9A-F]+", text):
        return int(text, 16)
    if re.fullmatch(r"\d+(UL)?", text):
        return int(text.removesuffix("UL"))
    return float(text)


def toml_scalars(table: dict[str, Any]) -> dict[str, Any]:
    return {key: value for key, value in table.items() if not isinstance(value, dict) and key != "latch"}


def boardgen(*args: str | Path) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "ledloc.board.headers", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, check=False)


# ------------------------------------------------------------------------------------ content


@pytest.mark.parametrize("role", ROLES)
def test_role_and_f_cpu(out: Path, role: str) -> None:
    other = next(r for r in ROLES if r != role)
    found = defines(header(out, role))
    assert found[f"BOARD_ROLE_{role.upper()}"] == "1"
    assert f"BOARD_ROLE_{other.upper()}" not in found
    assert f"#define F_CPU {RAW[role]['f_cpu_hz']}UL\n" in header(out, role).read_text()


@pytest.mark.parametrize("role", ROLES)
def test_role_scalars_flatten_to_board_key(out: Path, role: str) -> None:
    found = defines(header(out, role))
    for key, value in toml_scalars(RAW[role]).items():
        assert c_value(found[f"BOARD_{key.upper()}"]) == value, key
    assert c_value(found["BOARD_REVISION"]) == RAW["board"]["revision"]
    assert c_value(found["BOARD_DESCRIPTION"]) == RAW["board"]["description"]


@pytest.mark.parametrize("role", ROLES)
def test_pins(out: Path, role: str) -> None:
    found = defines(header(out, role))
    for name, pins in getattr(BOARD, role).pins.items():
        if name == "ldr":
            # LDR k sits on ADC input "ADCn": channel n.
            channels = [int(pin.removeprefix("ADC")) for pin in pins]
            assert [int(found[f"BOARD_ADC_LDR_{k}"]) for k in range(len(pins))] == channels
            assert int(found["BOARD_ADC_LDR_COUNT"]) == len(pins)
            assert c_value(found["BOARD_ADC_LDR_CHANNELS"]) == channels
        elif isinstance(pins, tuple):
            macro = f"BOARD_PIN_{name.upper()}"
            assert [found[f"{macro}_{i}"] for i in range(len(pins))] == [f"GPIO_{pin}" for pin in pins]
            assert int(found[f"{macro}_COUNT"]) == len(pins)
        else:
            assert found[f"BOARD_PIN_{name.upper()}"] == f"GPIO_{pins}"


@pytest.mark.parametrize("role", ROLES)
def test_other_roles_data_is_left_out(out: Path, role: str) -> None:
    other = next(r for r in ROLES if r != role)
    found = defines(header(out, role))
    own_names = {name.upper() for name in RAW[role]["pins"]}
    for name in RAW[other]["pins"]:
        if name.upper() not in own_names:
            macros = {f"BOARD_{kind}_{name.upper()}" for kind in ("PIN", "ADC")}
            assert not [key for key in found if key in macros or key.rsplit("_", 1)[0] in macros], name
    for key in toml_scalars(RAW[other]):
        if key not in RAW[role]:
            assert f"BOARD_{key.upper()}" not in found
    # The LDR part is in both: the robot decides light with it, the scanner derives its frame hold.
    assert any(key.startswith("BOARD_LDR_") for key in found)


@pytest.mark.parametrize("role", ROLES)
def test_shared_sections_in_both_headers(out: Path, role: str) -> None:
    found = defines(header(out, role))
    for section in SHARED_SECTIONS:
        for key, value in toml_scalars(RAW[section]).items():
            name = f"BOARD_{section.upper()}_{key.upper()}"
            assert c_value(found[name]) == value, name
            if isinstance(value, list):
                assert int(found[f"{name}_COUNT"]) == len(value)
    latches = RAW["matrix"]["latch"]
    assert int(found["BOARD_MATRIX_LATCH_COUNT"]) == len(latches)
    for index, latch in enumerate(latches):
        for key, value in latch.items():
            assert c_value(found[f"BOARD_MATRIX_LATCH_{index}_{key.upper()}"]) == value


@pytest.mark.parametrize("role", ROLES)
def test_radio_addresses_lsbyte_first(out: Path, role: str) -> None:
    found = defines(header(out, role))
    for key in ("scanner_address", "robot_address"):
        on_air = list(reversed(bytes.fromhex(RAW["radio"][key])))
        assert c_value(found[f"BOARD_RADIO_{key.upper()}_BYTES"]) == on_air


def test_ldr_section_and_divider_flag(out: Path) -> None:
    found = defines(header(out, "robot"))
    for key, value in RAW["robot"]["ldr"].items():
        assert c_value(found[f"BOARD_LDR_{key.upper()}"]) == value
    divider = RAW["robot"]["ldr"]["divider"]
    flags = {name for name in found if name.startswith("BOARD_LDR_DIVIDER_")}
    assert flags == {f"BOARD_LDR_DIVIDER_{divider.upper().replace('-', '_')}"}
    assert found[flags.pop()] == "1"


@pytest.mark.parametrize("role", ROLES)
def test_integers_above_16_bit_int_carry_ul(out: Path, role: str) -> None:
    # avr-gcc's int is 16 bits, so an integer literal > 32767 needs the UL suffix.
    for name, value in defines(header(out, role)).items():
        for number in re.findall(r"(?<![\w.])\d+(?:UL)?(?![\w.])", value):
            assert number.endswith("UL") == (int(number.removesuffix("UL")) > 32767), (name, number)


def test_board_mk_read_by_make(out: Path, tmp_path: Path) -> None:
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    names = ["BOARD_REVISION", "SCANNER_MCU", "ROBOT_MCU", "SCANNER_F_CPU", "ROBOT_F_CPU"]
    makefile = tmp_path / "Makefile"
    makefile.write_text(f"include {out / 'board.mk'}\nshow:\n\t@echo {' '.join(f'$({n})' for n in names)}\n")
    result = subprocess.run(
        ["make", "-s", "-f", str(makefile), "show"], capture_output=True, text=True, check=True
    )
    expected = [RAW["board"]["revision"], RAW["scanner"]["mcu"], RAW["robot"]["mcu"]]
    expected += [str(RAW["scanner"]["f_cpu_hz"]), str(RAW["robot"]["f_cpu_hz"])]
    assert result.stdout.split() == expected


@pytest.mark.parametrize("name", ["board_scanner.h", "board_robot.h", "board.mk"])
def test_banner_and_digests(out: Path, name: str) -> None:
    note, digest, body = (out / name).read_bytes().split(b"\n", 2)
    comment = "# {}" if name.endswith(".mk") else "/* {} */"
    banner = (
        "Generated by ledloc.board.headers from fixtures/boards/rev-a.toml. "
        "Do not edit: the build verifies it."
    )
    assert note.decode() == comment.format(banner)
    source = hashlib.sha256((BOARDS_DIR / "rev-a.toml").read_bytes()).hexdigest()
    expected = f"ledloc-board-digest source={source} body={hashlib.sha256(body).hexdigest()}"
    assert digest.decode() == comment.format(expected)
    if name.endswith(".h"):
        assert body.startswith(b"#ifndef LEDLOC_BOARD_H\n#define LEDLOC_BOARD_H\n")
        assert body.rstrip().endswith(b"#endif /* LEDLOC_BOARD_H */")


# ------------------------------------------------------------------------------------ generation


def test_generation_is_deterministic(tmp_path: Path) -> None:
    first, second = tmp_path / "a", tmp_path / "b"
    generate(BOARD, first)
    generate(load_board(BOARDS_DIR / "rev-a.toml"), second)
    for a, b in zip(generated_paths(first), generated_paths(second), strict=True):
        assert a.read_bytes() == b.read_bytes()


def test_unchanged_files_are_not_rewritten(out: Path) -> None:
    past = 1_000_000_000
    for path in generated_paths(out):
        os.utime(path, ns=(past, past))
    assert generate(BOARD, out) == []
    assert [path.stat().st_mtime_ns for path in generated_paths(out)] == [past] * 3


def test_changed_board_rewrites_the_files(out: Path, tmp_path: Path) -> None:
    changed = tmp_path / "rev-a.toml"
    changed.write_text(REV_A_TEXT.replace("channel = 76", "channel = 77"))
    assert generate(load_board(changed), out) == list(generated_paths(out))
    assert defines(header(out, "scanner"))["BOARD_RADIO_CHANNEL"] == "77"


# ------------------------------------------------------------------------------------ verify


def test_cli_generate_then_verify_passes(tmp_path: Path) -> None:
    outdir = tmp_path / "gen"
    assert boardgen("generate", "rev-a", outdir).returncode == 0
    assert sorted(path.name for path in outdir.iterdir()) == sorted(
        path.name for path in generated_paths(outdir)
    )
    result = boardgen("verify", BOARDS_DIR / "rev-a.toml", outdir)
    assert (result.returncode, result.stdout, result.stderr) == (0, "", "")


def test_verify_reports_a_hand_edited_header(out: Path) -> None:
    path = header(out, "scanner")
    path.write_text(path.read_text().replace("GPIO_PD0", "GPIO_PD1"))
    result = boardgen("verify", "rev-a", out)
    assert result.returncode == 1
    assert result.stderr.splitlines() == [f"{path}: hand-edited"]


def test_verify_reports_a_removed_digest_line_as_hand_edited(out: Path) -> None:
    path = out / "board.mk"
    note, _, body = path.read_text().split("\n", 2)
    path.write_text(f"{note}\n{body}")
    result = boardgen("verify", "rev-a", out)
    assert (result.returncode, result.stderr.splitlines()) == (1, [f"{path}: hand-edited"])


def test_verify_reports_stale_output_after_the_board_changes(out: Path, tmp_path: Path) -> None:
    changed = tmp_path / "rev-a.toml"
    changed.write_text(REV_A_TEXT.replace("channel = 76", "channel = 77"))
    result = boardgen("verify", changed, out)
    assert result.returncode == 1
    expected = [f"{path}: stale: generated from another board file" for path in generated_paths(out)]
    assert result.stderr.splitlines() == expected


def test_verify_reports_output_of_another_generator_version(out: Path) -> None:
    # Consistent digests but a body this generator would not write: an older or newer boardgen made it.
    path = header(out, "robot")
    note, digest, body = path.read_text().split("\n", 2)
    body = body.replace("#endif /* LEDLOC_BOARD_H */", "#define BOARD_FROM_ANOTHER_VERSION 1\n#endif")
    digest = re.sub(r"body=[0-9a-f]{64}", f"body={hashlib.sha256(body.encode()).hexdigest()}", digest)
    path.write_text(f"{note}\n{digest}\n{body}")
    result = boardgen("verify", "rev-a", out)
    stale = f"{path}: stale: generated by another version of ledloc.board.headers"
    assert result.stderr.splitlines() == [stale]


def test_verify_reports_missing_files(out: Path) -> None:
    (out / "board.mk").unlink()
    result = boardgen("verify", "rev-a", out)
    assert (result.returncode, result.stderr.splitlines()) == (1, [f"{out / 'board.mk'}: missing"])


def test_invalid_board_is_refused_with_its_error(tmp_path: Path) -> None:
    broken = tmp_path / "rev-a.toml"
    broken.write_text(REV_A_TEXT.replace('radio_ce = "PC5"', 'radio_ce = "PC4"'))
    result = boardgen("generate", broken, tmp_path / "gen")
    assert result.returncode == 1
    assert "scanner.pins.radio_ce: PC4 is already used by scanner.pins.decoder_e3" in result.stderr
    assert not (tmp_path / "gen").exists()


# ------------------------------------------------------------------------------------ C


def _prelude() -> str:
    # Any distinct integer constants will do: the compile checks the header's C, not the encoding.
    return "".join(
        f"#define GPIO_P{port}{bit} {10 * index + bit}\n"
        for index, port in enumerate("BCD")
        for bit in range(8)
    )


def _uses(path: Path, extra_lines: list[str]) -> str:
    """A C file that includes the header and uses every define, so the compiler checks every value."""
    lines = ['#include "prelude.h"', f'#include "{path.name}"', *extra_lines]
    for name, value in defines(path).items():
        kind = (
            "const long {0}_use[] = {0};" if value.startswith("{") else "const __typeof__({0}) {0}_use = {0};"
        )
        lines.append(kind.format(name))
    return "\n".join(lines) + "\n"


# (compiler command, lines after the includes). On the AVR, avr-libc's delay loop must find F_CPU.
Compiler = tuple[list[str], list[str]]
COMPILERS = [
    pytest.param((["gcc"], []), id="gcc"),
    pytest.param(
        (["avr-gcc", "-mmcu=atmega328p"], ["#include <util/delay.h>", "void wait(void) { _delay_ms(1); }"]),
        id="avr-gcc",
    ),
]


def _compile(compiler: Compiler, out: Path, role: str, *extra: str) -> subprocess.CompletedProcess[str]:
    command, extra_lines = compiler
    if shutil.which(command[0]) is None:
        pytest.skip(f"{command[0]} is not on PATH")
    work = out / command[0]
    work.mkdir(exist_ok=True)
    shutil.copy(header(out, role), work)
    (work / "prelude.h").write_text(_prelude())
    source = work / f"use_{role}.c"
    source.write_text(_uses(work / f"board_{role}.h", extra_lines))
    flags = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Os", "-fsyntax-only", *extra]
    return subprocess.run([*command, *flags, str(source)], capture_output=True, text=True, check=False)


@pytest.mark.parametrize("compiler", COMPILERS)
@pytest.mark.parametrize("role", ROLES)
def test_headers_are_valid_c(out: Path, compiler: Compiler, role: str) -> None:
    result = _compile(compiler, out, role)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("compiler", COMPILERS)
def test_a_different_command_line_f_cpu_is_refused(out: Path, compiler: Compiler) -> None:
    result = _compile(compiler, out, "scanner", "-DF_CPU=8000000UL")
    assert result.returncode != 0
    assert "F_CPU differs from the board file" in result.stderr


def test_strings_survive_the_c_compiler(tmp_path: Path) -> None:
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not on PATH")
    # Quotes, backslashes, a trigraph (live in -std=c11), a comment end, a tab, a digit after an
    # escape and non-ASCII: the C string must hold exactly these bytes.
    description = 'say "hi" \\ ??= */ \t \u00fc1 \u00b0C'
    board_file = tmp_path / "rev-a.toml"
    quoted = description.replace("\\", "\\\\").replace('"', '\\"').replace("\t", "\\t")
    board_file.write_text(
        re.sub(r'(?m)^description = ".*"$', lambda _: f'description = "{quoted}"', REV_A_TEXT)
    )
    board = load_board(board_file)
    assert board.description == description
    generate(board, tmp_path)
    program = tmp_path / "show.c"
    lines = [
        "#include <stdio.h>",
        '#include "board_scanner.h"',
        "int main(void) { fputs(BOARD_DESCRIPTION, stdout); }",
    ]
    program.write_text("\n".join(lines) + "\n")
    exe = tmp_path / "show"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Werror", str(program), "-o", str(exe)], check=True)
    shown = subprocess.run([str(exe)], capture_output=True, check=True).stdout
    assert shown == description.encode()
