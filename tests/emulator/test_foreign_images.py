"""Firmware this project did not write, as a user brings it: bare avr-gcc ELFs without tags, Intel
HEX files, tags from examples/ledloc_tags.c (and the mistakes made with them), and a USART set up
in avr-libc's documented order at rates the host port may not share."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from ledloc.emu.bench import Bench, FirmwareMismatch, UartMismatch, UntaggedImage
from ledloc.emu.serial import EmulatedSerial
from ledloc.paths import REPO_ROOT

from .conftest import image_for

FOREIGN = Path(__file__).parent / "foreign"
TAGS_C = REPO_ROOT / "examples" / "ledloc_tags.c"
TAGS_LD = "-Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000"
NS_PER_US = 1000


def avr_build(out: Path, sources: list[Path], *flags: str, board=None) -> Path:
    """avr-gcc as a user's own Makefile would run it (-Os, --gc-sections), for the board's MCU."""
    mcu = board.scanner.mcu if board else "atmega328p"
    f_cpu = board.scanner.f_cpu_hz if board else 16_000_000
    cmd = ["avr-gcc", f"-mmcu={mcu}", f"-DF_CPU={f_cpu}UL", "-Os", "-ffunction-sections", "-fdata-sections",
           "-Wl,--gc-sections", "-o", str(out), *map(str, sources), *flags]
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)
    return out


def echo_elf(tmp: Path, board, baud: int = 115_200, *flags: str) -> Path:
    return avr_build(tmp / f"echo_{baud}_{len(flags)}.elf", [FOREIGN / "uart_echo.c"], f"-DBAUD={baud}UL",
                     *flags, board=board)


def load(board, path: Path) -> tuple[Bench, list[str]]:
    """A one-board bench with the image in the scanner slot, and the warnings loading it gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bench = Bench([image_for(board, "scanner", path)], uart_baud=board.scanner.uart_baud)
    return bench, [str(w.message) for w in caught if issubclass(w.category, UntaggedImage)]


def echo_works(bench: Bench) -> bool:
    """The image said hello and echoes what the host sends."""
    bench.run_for(0.005)
    hello = bench.uart_read("scanner")
    bench.uart_write("scanner", b"ping\n")
    bench.run_for(0.005)
    return hello == b"hello\n" and bench.uart_read("scanner") == b"ping\n"


def test_an_elf_without_tags_loads_with_one_warning_and_runs(board, tmp_path):
    elf = echo_elf(tmp_path, board)
    bench, said = load(board, elf)
    with bench:
        assert len(said) == 1, said
        assert "no .mmcu section" in said[0] and "MCU, F_CPU, board revision, role" in said[0]
        assert f"{board.scanner.mcu} at {board.scanner.f_cpu_hz} Hz for role 'scanner'" in said[0]
        assert bench.frequency("scanner") == board.scanner.f_cpu_hz
        assert echo_works(bench)


def test_an_intel_hex_file_loads_with_one_warning_and_runs(board, tmp_path):
    elf = echo_elf(tmp_path, board)
    hex_file = tmp_path / "echo.hex"
    subprocess.run(["avr-objcopy", "-O", "ihex", "-j", ".text", "-j", ".data", str(elf), str(hex_file)],
                   check=True, timeout=60)
    bench, said = load(board, hex_file)
    with bench:
        assert len(said) == 1 and "is an Intel HEX file" in said[0], said
        assert echo_works(bench)


def test_a_hex_file_larger_than_the_flash_is_refused(board, tmp_path):
    big = tmp_path / "big.hex"
    # one data record at 0x8000 (the first byte past the ATmega328P's 32 KiB) via an extended address
    record = bytes([0x01, 0x00, 0x00, 0x00, 0xFF])
    line = ":" + record.hex().upper() + f"{(-sum(record)) & 0xFF:02X}"
    ext = bytes([0x02, 0x00, 0x00, 0x04, 0x00, 0x00])
    ext_line = ":" + ext.hex().upper() + f"{(-sum(ext)) & 0xFF:02X}"
    big.write_text(f":020000020800F4\n{line}\n{ext_line}\n:00000001FF\n")
    with pytest.raises(FirmwareMismatch, match="more than the atmega328p's 32768"):
        load(board, big)


def test_tags_from_ledloc_tags_c_load_without_a_warning(board, tmp_path):
    elf = echo_elf(tmp_path, board, 115_200, str(TAGS_C), f'-DLEDLOC_REVISION="{board.revision}"',
                   '-DLEDLOC_ROLE="scanner"', TAGS_LD)
    bench, said = load(board, elf)
    with bench:
        assert said == []
        assert echo_works(bench)


def test_a_mmcu_section_at_the_default_address_is_refused_naming_the_fix(board, tmp_path):
    """Without --section-start the linker puts .mmcu among .data: the image would run with its data
    corrupted (the hello string among it), so it is refused, not loaded."""
    elf = echo_elf(tmp_path, board, 115_200, str(TAGS_C), '-DLEDLOC_ROLE="scanner"', "-Wl,--undefined=_mmcu")
    with pytest.raises(FirmwareMismatch, match=r"\.mmcu section at 0x8.*--section-start=\.mmcu=0x910000"):
        load(board, elf)


def test_every_wrong_tag_is_reported_at_once(board, tmp_path):
    elf = echo_elf(tmp_path, board, 115_200, str(TAGS_C), '-DLEDLOC_REVISION="rev-q"',
                   '-DLEDLOC_ROLE="robot"', TAGS_LD)
    image = dataclasses.replace(image_for(board, "scanner", elf), f_cpu_hz=8_000_000)
    with pytest.raises(FirmwareMismatch) as err:
        Bench([image])
    message = str(err.value)
    for part in (f"F_CPU {board.scanner.f_cpu_hz} Hz, the board file says 8000000 Hz",
                 f"board revision 'rev-q', the board file says '{board.revision}'",
                 "role 'robot', the board file says 'scanner'"):
        assert part in message


def test_a_missing_tag_is_assumed_and_said_once(board, tmp_path):
    """ledloc_tags.c without LEDLOC_REVISION: only the revision is missing, and only it is named."""
    elf = echo_elf(tmp_path, board, 115_200, str(TAGS_C), '-DLEDLOC_ROLE="scanner"', TAGS_LD)
    bench, said = load(board, elf)
    with bench:
        assert len(said) == 1 and "has no .mmcu tag for board revision;" in said[0], said


def char_spacing_us(bench: Bench, count: int) -> list[float]:
    """Gaps between the first `count` bytes the firmware sent back to back."""
    times = [t for t, _ in bench.uart_read_timed("scanner")][:count]
    return [(b - a) / NS_PER_US for a, b in zip(times, times[1:], strict=False)]


def test_setbaud_order_gives_the_datasheet_character_time(board, tmp_path):
    """setbaud.h at 115200 from 16 MHz: U2X0 = 1, UBRR0 = 16, so 8 * 17 clocks a bit and 10 bits a
    character = 85 us (ATmega328P Table 20-1), though U2X0 is written after UBRR0L."""
    bench, _ = load(board, echo_elf(tmp_path, board))
    with bench:
        bench.run_for(0.002)
        clocks = 8 * (16 + 1) * 10
        want_us = clocks / board.scanner.f_cpu_hz * 1e6
        assert want_us == pytest.approx(85.0)
        gaps = char_spacing_us(bench, 6)
        # simavr frees UDR0 one character time after the write; the polling loop then takes a few
        # cycles (< 1 us) to write the next byte. U2X0 lost would give 170 us.
        assert len(gaps) == 5 and all(want_us <= g < want_us + 1.0 for g in gaps), gaps


def test_a_host_port_at_another_rate_is_reported_not_read_cleanly(board, tmp_path):
    """Firmware at 9600 baud read through a port opened at 115200: a real port reads garbage, so the
    bench stops and names both rates."""
    bench, _ = load(board, echo_elf(tmp_path, board, 9600))
    with bench:
        EmulatedSerial(bench=bench, board="scanner", baudrate=115_200)
        with pytest.raises(UartMismatch, match=r"at 9615 baud 8N1 .*host line at 115200 baud 8N1"):
            bench.run_for(0.01)


def test_a_host_port_at_the_firmware_rate_reads_it(board, tmp_path):
    bench, _ = load(board, echo_elf(tmp_path, board, 9600))
    with bench:
        port = EmulatedSerial(bench=bench, board="scanner", baudrate=9600)
        assert port.read_until(b"\n") == b"hello\n"
        port.write(b"x")
        assert port.read(1) == b"x"


def test_host_bytes_at_another_rate_are_reported(board, tmp_path):
    """The other direction: the host sends at 19200 to a receiver at 9600."""
    bench, _ = load(board, echo_elf(tmp_path, board, 9600))
    with bench:
        bench.set_uart_line("scanner", 9600)
        bench.run_for(0.01)
        bench.uart_read("scanner")
        bench.set_uart_line("scanner", 19_200)
        bench.uart_write("scanner", b"x")
        with pytest.raises(UartMismatch, match="host -> board"):
            bench.run_for(0.01)


def test_a_rate_inside_the_receivers_tolerance_is_read(board, tmp_path):
    """setbaud.h at 57600 from 16 MHz: U2X0 = 1, UBRR0 = 34, 57143 baud (0.8 % slow): inside the 8N1
    range of §20.8.3 both ways (Arduino's Serial.begin(57600), U2X0 = 0 at 58824 baud, 2.1 % fast,
    is read in tests/examples)."""
    bench, _ = load(board, echo_elf(tmp_path, board, 57_600))
    with bench:
        bench.set_uart_line("scanner", 57_600)
        assert echo_works(bench)


def test_a_frame_format_mismatch_is_reported(board, tmp_path):
    bench, _ = load(board, echo_elf(tmp_path, board))
    with bench:
        bench.set_uart_line("scanner", 115_200, 8, "E")
        with pytest.raises(UartMismatch, match="8N1 .*host line at 115200 baud 8E1"):
            bench.run_for(0.01)


# -- ledloc tag: the tags added after linking ------------------------------------------------------------
def ledloc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ledloc", *args], capture_output=True, text=True,
                          timeout=120, cwd=REPO_ROOT)


def test_ledloc_tag_adds_tags_that_load_without_a_warning(board, tmp_path):
    elf = echo_elf(tmp_path, board)
    tagged = tmp_path / "tagged.elf"
    done = ledloc("tag", str(elf), "--role", "scanner", "--board", str(board.path), "--output", str(tagged))
    assert done.returncode == 0, done.stderr
    bench, said = load(board, tagged)
    with bench:
        assert said == []
        assert echo_works(bench)
    for f in (elf, tagged):  # the flash image, as avr-objcopy -O ihex would write it
        subprocess.run(["avr-objcopy", "-O", "ihex", str(f), f"{f}.hex"], check=True, timeout=60)
    assert Path(f"{elf}.hex").read_text() == Path(f"{tagged}.hex").read_text(), "tagging changed the flash"


def test_ledloc_tag_for_another_role_is_refused_by_the_bench(board, tmp_path):
    elf = echo_elf(tmp_path, board)
    assert ledloc("tag", str(elf), "--role", "robot", "--board", str(board.path)).returncode == 0
    with pytest.raises(FirmwareMismatch, match="role 'robot', the board file says 'scanner'"):
        load(board, elf)


@pytest.mark.parametrize("kind", ["hex", "tagged"])
def test_ledloc_tag_refuses_what_it_cannot_tag(board, tmp_path, kind):
    elf = echo_elf(tmp_path, board, 115_200, *((str(TAGS_C), '-DLEDLOC_ROLE="scanner"', TAGS_LD)
                                                if kind == "tagged" else ()))
    target = elf
    if kind == "hex":
        target = tmp_path / "echo.hex"
        subprocess.run(["avr-objcopy", "-O", "ihex", str(elf), str(target)], check=True, timeout=60)
    done = ledloc("tag", str(target), "--role", "scanner", "--board", str(board.path))
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1, done.stderr
    assert ("not an ELF" if kind == "hex" else "already has a .mmcu section") in done.stderr
