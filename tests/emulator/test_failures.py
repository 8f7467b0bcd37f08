"""A firmware that crashes or halts is reported with the board's name and PC, and the bench refuses
ELFs that are missing, not AVR or built for another board (images without tags:
test_foreign_images)."""

from __future__ import annotations

import dataclasses

import pytest

from ledloc.emu.bench import Bench, BoardCrashed, FirmwareMismatch

from .conftest import image_for


def test_crash_is_reported_with_board_and_pc(image_bench):
    bench = image_bench(scanner="crash_badop")
    with pytest.raises(BoardCrashed, match=r"board 'scanner' crashed at PC 0x[0-9a-f]{4}") as err:
        bench.run_for(0.01)
    assert bench.now < 0.01, "the bench must stop where the board crashed"
    with pytest.raises(BoardCrashed):  # and stay stopped
        bench.run_for(0.001)
    assert str(err.value)


def test_sleep_with_interrupts_off_is_reported_as_a_halt(image_bench):
    bench = image_bench(scanner="halt_cli_sleep")
    with pytest.raises(BoardCrashed, match="halted .* slept with interrupts disabled"):
        bench.run_for(0.01)


def test_a_crash_on_one_board_stops_the_lockstep_of_both(image_bench):
    bench = image_bench(rx="lockstep_rx", scanner="crash_badop")
    with pytest.raises(BoardCrashed, match="'scanner'"):
        bench.run_for(0.01)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"revision": "rev-x"}, "board revision '{revision}', the board file says 'rev-x'"),
        ({"role": "robot"}, "role 'scanner', the board file says 'robot'"),
        ({"mcu": "atmega2560"}, "MCU 'atmega328p', the board file says 'atmega2560'"),
        ({"f_cpu_hz": 8_000_000}, "F_CPU 16000000 Hz, the board file says 8000000 Hz"),
    ],
)
def test_mismatched_elf_is_refused(board, firmware, change, message):
    image = dataclasses.replace(image_for(board, "scanner", firmware["scanner"]), **change)
    with pytest.raises(FirmwareMismatch, match=message.format(revision=board.revision)):
        Bench([image])


def test_missing_elf_is_refused(board, tmp_path):
    image = image_for(board, "scanner", tmp_path / "nope.elf")
    with pytest.raises(FirmwareMismatch, match="does not exist"):
        Bench([image])


def test_non_elf_file_is_refused(board, tmp_path):
    junk = tmp_path / "junk.elf"
    junk.write_bytes(b"\x7fELF" + bytes(60))
    with pytest.raises(FirmwareMismatch, match="not an ELF file|not an AVR ELF"):
        Bench([image_for(board, "scanner", junk)])


def test_host_elf_is_refused(board):
    with pytest.raises(FirmwareMismatch, match="not an AVR ELF"):
        Bench([image_for(board, "scanner", __import__("pathlib").Path("/bin/true"))])
