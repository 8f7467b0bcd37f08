"""The board description loader: rev-a loads as written, and malformed variants are refused clearly."""

from __future__ import annotations

import re
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from ledloc.board.description import BOARDS_DIR, BoardError, board_names, load_board

REV_A_PATH = BOARDS_DIR / "rev-a.toml"
REV_A = REV_A_PATH.read_text()
RAW = tomllib.loads(REV_A)

Edit = Callable[[str], str]


def replace(old: str, new: str) -> Edit:
    def edit(text: str) -> str:
        assert text.count(old) == 1, f"{old!r} is not unique in rev-a.toml"
        return text.replace(old, new)

    return edit


def _edit_key(table: str, key: str, new_line: str | None, occurrence: int) -> Edit:
    def edit(text: str) -> str:
        lines = text.splitlines(keepends=True)
        headers = [i for i, line in enumerate(lines) if line.strip() in (f"[{table}]", f"[[{table}]]")]
        for index in range(headers[occurrence] + 1, len(lines)):
            if lines[index].startswith("["):
                break
            if re.match(rf"{re.escape(key)}\s*=", lines[index]):
                lines[index : index + 1] = [] if new_line is None else [new_line + "\n"]
                return "".join(lines)
        raise AssertionError(f"rev-a.toml has no {key} in table {table} #{occurrence}")

    return edit


def set_key(table: str, key: str, value: str, occurrence: int = 0) -> Edit:
    """Set ``key`` of table ``table`` (its ``occurrence``-th instance for an array of tables) to ``value``."""
    return _edit_key(table, key, f"{key} = {value}", occurrence)


def drop_key(table: str, key: str, occurrence: int = 0) -> Edit:
    return _edit_key(table, key, None, occurrence)


def edits(*steps: Edit) -> Edit:
    def edit(text: str) -> str:
        for step in steps:
            text = step(text)
        return text

    return edit


ROWS_LINE = REV_A.splitlines().index("rows = 16") + 1

# (edit of rev-a.toml, dotted key the message must name (None: no key applies), reason substring)
MALFORMED = [
    pytest.param(
        replace("rows = 16", "rows = = 16"), None, f"TOML syntax error at line {ROWS_LINE}", id="syntax"
    ),
    pytest.param(
        drop_key("scanner", "uart_baud"), "scanner.uart_baud", "missing required key", id="missing-key"
    ),
    pytest.param(lambda t: t[: t.index("[timing]")], "timing", "missing required table", id="missing-table"),
    pytest.param(
        drop_key("robot.pins", "radio_irq"), "robot.pins.radio_irq", "missing required", id="missing-pin"
    ),
    pytest.param(
        drop_key("matrix.latch", "col_base", 1),
        "matrix.latch[1].col_base",
        "missing required",
        id="missing-latch-key",
    ),
    pytest.param(
        replace("refresh_hz = 500", "refersh_hz = 500"),
        "matrix.refersh_hz",
        "unknown key (did you mean 'refresh_hz'?)",
        id="typo-key",
    ),
    pytest.param(
        replace('radio_ce = "PC5"', 'radio_cee = "PC5"'),
        "scanner.pins.radio_cee",
        "unknown key",
        id="typo-pin",
    ),
    pytest.param(lambda t: t + "\n[extras]\nfoo = 1\n", "extras", "unknown key", id="unknown-table"),
    pytest.param(
        set_key("matrix", "rows", '"16"'),
        "matrix.rows",
        "expected an integer, got a string ('16')",
        id="str-for-int",
    ),
    pytest.param(
        set_key("robot", "sensor_count", "8.0"), "robot.sensor_count", "expected an integer", id="float-int"
    ),
    pytest.param(
        set_key("radio", "channel", "true"), "radio.channel", "got a boolean (true)", id="bool-for-int"
    ),
    pytest.param(
        set_key("matrix", "pitch_mm", '"20"'), "matrix.pitch_mm", "expected a number", id="str-for-float"
    ),
    pytest.param(
        set_key("scanner.pins", "decoder_e3", "4"),
        "scanner.pins.decoder_e3",
        "expected a pin name",
        id="int-for-pin",
    ),
    pytest.param(
        set_key("scanner.pins", "bus", '"PD2"'),
        "scanner.pins.bus",
        "expected an array of pin",
        id="str-for-pins",
    ),
    pytest.param(
        set_key("matrix", "pitch_mm", "-20.0"), "matrix.pitch_mm", "must be > 0, got -20.0", id="negative"
    ),
    pytest.param(set_key("matrix", "refresh_hz", "0"), "matrix.refresh_hz", "must be > 0, got 0", id="zero"),
    pytest.param(
        set_key("robot.ldr", "gamma", "nan"), "robot.ldr.gamma", "must be a finite number", id="nan"
    ),
    pytest.param(
        set_key("radio", "channel", "126"), "radio.channel", "must be in 0..125, got 126", id="channel"
    ),
    pytest.param(
        set_key("matrix", "refresh_tolerance", "1.5"),
        "matrix.refresh_tolerance",
        "between 0 and 1",
        id="tolerance",
    ),
    pytest.param(
        set_key("optics", "led_half_angle_deg", "90.0"),
        "optics.led_half_angle_deg",
        "between 0 and 90",
        id="beam",
    ),
    pytest.param(
        set_key("radio", "auto_retransmit_delay_us", "600"),
        "radio.auto_retransmit_delay_us",
        "must be a multiple of 250 in 250..4000",
        id="ard-step",
    ),
    pytest.param(
        set_key("scanner", "mcu", '"atmega32u4"'), "scanner.mcu", "unknown MCU 'atmega32u4'", id="mcu"
    ),
    pytest.param(
        set_key("scanner", "bootloader_bytes", "600"), "scanner.bootloader_bytes",
        "600 is not a atmega328p boot section size (0 for none, or one of 512, 1024, 2048, 4096)",
        id="bootloader-size",
    ),
    pytest.param(
        set_key("scanner", "flash_headroom_bytes", "-1"), "scanner.flash_headroom_bytes",
        "must be >= 0, got -1", id="flash-headroom-negative",
    ),
    pytest.param(
        set_key("scanner", "flash_headroom_bytes", "32256"), "scanner.flash_headroom_bytes",
        "32256 leaves no flash for the firmware (32256 B below the bootloader on atmega328p)",
        id="flash-headroom-all",
    ),
    pytest.param(
        set_key("robot", "ram_headroom_bytes", "2048"), "robot.ram_headroom_bytes",
        "2048 leaves no RAM for the firmware (2048 B on atmega328p)", id="ram-headroom-all",
    ),
    pytest.param(
        set_key("robot", "package", '"qfn28"'), "robot.package", "unknown package 'qfn28'", id="package"
    ),
    pytest.param(
        set_key("scanner.pins", "radio_ce", '"PB6"'),
        "scanner.pins.radio_ce",
        "PB6 is not a usable pin of atmega328p in package pdip28",
        id="crystal-pin",
    ),
    pytest.param(
        set_key("robot.pins", "servo_left", '"PC6"'),
        "robot.pins.servo_left",
        "PC6 is not a usable pin",
        id="reset-pin",
    ),
    pytest.param(
        set_key("scanner.pins", "decoder_e3", '"ADC6"'),
        "scanner.pins.decoder_e3",
        "ADC6 is not a usable pin of atmega328p in package pdip28",
        id="adc6-on-pdip28",
    ),
    pytest.param(
        set_key("robot", "package", '"pdip28"'),
        "robot.pins.ldr[6]",
        "ADC6 is not a usable pin of atmega328p in package pdip28",
        id="ldr-adc6-on-pdip28",
    ),
    pytest.param(
        set_key("robot.pins", "servo_left", '"PE0"'),
        "robot.pins.servo_left",
        "PE0 is not a usable pin",
        id="no-port-e",
    ),
    pytest.param(
        set_key("scanner.pins", "radio_csn", '"D10"'),
        "scanner.pins.radio_csn",
        "'D10' is not a pin name",
        id="d10",
    ),
    pytest.param(
        set_key("scanner.pins", "radio_ce", '"PC4"'),
        "scanner.pins.radio_ce",
        "PC4 is already used by scanner.pins.decoder_e3",
        id="shared-pin",
    ),
    pytest.param(
        replace('"PB0", "PB1"]', '"PB0", "PB0"]'),
        "scanner.pins.bus[7]",
        "PB0 is already used by scanner.pins.bus[6]",
        id="shared-bus-pin",
    ),
    pytest.param(
        set_key("robot.pins", "servo_left", '"PC0"'),
        "robot.pins.servo_left",
        "PC0 is already used by robot.pins.ldr[0]",
        id="shared-with-adc",
    ),
    pytest.param(
        set_key("robot.pins", "radio_ce", '"ADC6"'),
        "robot.pins.radio_ce",
        "ADC6 is analog-only",
        id="digital-on-adc6",
    ),
    pytest.param(
        set_key("robot.pins", "radio_ce", '"ADC5"'),
        "robot.pins.radio_ce",
        "ADC5 names an ADC input; name the digital pin of radio_ce as PC5",
        id="digital-named-adc",
    ),
    pytest.param(
        set_key("scanner.pins", "uart_rx", '"PD1"'),
        "scanner.pins.uart_rx",
        "PD1 is not the RXD pin of atmega328p (RXD is PD0)",
        id="uart-rx",
    ),
    pytest.param(
        set_key("scanner.pins", "uart_tx", '"PD3"'), "scanner.pins.uart_tx", "not the TXD pin", id="uart-tx"
    ),
    pytest.param(
        edits(set_key("robot.pins", "spi_sck", '"PB3"'), set_key("robot.pins", "spi_mosi", '"PB5"')),
        "robot.pins.spi_sck",
        "PB3 is not the SCK pin of atmega328p (SCK is PB5)",
        id="spi-sck",
    ),
    pytest.param(
        set_key("scanner.pins", "spi_miso", '"PB1"'),
        "scanner.pins.spi_miso",
        "not the MISO pin",
        id="spi-miso",
    ),
    pytest.param(
        set_key("robot.pins", "radio_irq", '"PD4"'),
        "robot.pins.radio_irq",
        "PD4 is not the INT0 or INT1 pin of atmega328p (INT0 is PD2, INT1 is PD3)",
        id="irq-not-int",
    ),
    pytest.param(
        replace('"ADC3"', '"PD3"'),
        "robot.pins.ldr[3]",
        "PD3 is not an ADC input, but ldr is analog",
        id="ldr-not-adc",
    ),
    pytest.param(
        set_key("robot", "sensor_count", "7"),
        "robot.sensor_count",
        "is 7, but robot.pins.ldr lists 8 LDR inputs",
        id="ldr-count",
    ),
    pytest.param(
        replace('"PB0", "PB1"]', '"PB0"]'),
        "scanner.pins.bus",
        "has 7 pins; the 74HC574 latches take 8 data bits",
        id="bus-width",
    ),
    pytest.param(
        replace('"PC2", "PC3"]', '"PC2"]'),
        "scanner.pins.latch_cp",
        "has 3 clock pins for 4 [[matrix.latch]] entries",
        id="latch-clocks",
    ),
    pytest.param(
        set_key("matrix", "decoder_phases", "4"),
        "matrix.decoder_phases",
        "is 4, but 3 decoder_address_bus_bits select 8 outputs",
        id="decoder-phases",
    ),
    pytest.param(
        set_key("matrix", "decoder_address_bus_bits", "[0, 1, 8]"),
        "matrix.decoder_address_bus_bits[2]",
        "must be in 0..7",
        id="decoder-bit-off-bus",
    ),
    pytest.param(
        set_key("matrix", "column_offsets", "[0, 0]"),
        "matrix.column_offsets",
        "duplicate",
        id="offsets-duplicate",
    ),
    pytest.param(
        set_key("matrix", "rows", "12"),
        "matrix.rows",
        "rows x cols = 12 x 16 = 192, but 4 latches x 8 outputs x 8 decoder phases = 256",
        id="grid-size",
    ),
    pytest.param(
        set_key("matrix.latch", "row_base", "12", 3),
        "matrix.latch[3].row_base",
        "12..19 is outside the grid 0..15",
        id="latch-outside-grid",
    ),
    pytest.param(
        set_key("matrix.latch", "row_base", "0", 3),
        "matrix.latch[3]",
        "overlaps matrix.latch[2]",
        id="latch-overlap",
    ),
    pytest.param(
        set_key("matrix", "column_offsets", "[0, 4]"),
        "matrix.latch[0].col_base",
        "decoder phase 0 sinks 2 of the latch's columns 0..7 (column_offsets [0, 4])",
        id="column-offsets",
    ),
    pytest.param(
        set_key("radio", "data_rate_kbps", "500"),
        "radio.data_rate_kbps",
        "must be one of 250, 1000, 2000, got 500",
        id="data-rate",
    ),
    pytest.param(
        set_key("radio", "scanner_address", '"4C4C5343"'),
        "radio.scanner_address",
        "'4C4C5343' has 8 hex digits; address_width 5 needs 10",
        id="address-length",
    ),
    pytest.param(
        set_key("radio", "robot_address", '"4C4C52423G"'),
        "radio.robot_address",
        "must be a hex string",
        id="not-hex",
    ),
    pytest.param(
        set_key("scanner", "f_cpu_hz", "24000000"),
        "scanner.f_cpu_hz",
        "24000000 Hz is above the atmega328p maximum of 20000000 Hz at vcc_mv = 5000",
        id="f-cpu",
    ),
    pytest.param(
        # Datasheet figure "Maximum Frequency vs. VCC": 10 MHz at 2.7 V rising linearly to 20 MHz at 4.5 V.
        edits(*(set_key("robot", key, "3300") for key in ("vcc_mv", "avcc_mv", "aref_mv"))),
        "robot.f_cpu_hz",
        "maximum of 13333333 Hz at vcc_mv = 3300",
        id="f-cpu-at-3v3",
    ),
    pytest.param(
        set_key("scanner", "vcc_mv", "6000"),
        "scanner.vcc_mv",
        "6000 mV is outside the atmega328p operating range 1800..5500 mV",
        id="vcc",
    ),
    pytest.param(set_key("robot", "avcc_mv", "4500"), "robot.avcc_mv", "allowed for AVCC", id="avcc"),
    pytest.param(set_key("robot", "aref_mv", "5200"), "robot.aref_mv", "ADC reference range", id="aref"),
    pytest.param(
        set_key("robot.ldr", "divider", '"ldr-to-vcc"'),
        "robot.ldr.divider",
        "must be one of 'ldr-to-gnd', 'ldr-to-avcc', got 'ldr-to-vcc'",
        id="divider",
    ),
    pytest.param(
        set_key("robot", "sensor_radius_mm", "60.0"),
        "robot.sensor_radius_mm",
        "outside a robot",
        id="sensor-ring",
    ),
    pytest.param(set_key("board", "revision", '"rev a"'), "board.revision", "must be letters", id="revision"),
    pytest.param(set_key("scanner.pulls", "decoder_e3", '"down-10k"'), "scanner.pulls.decoder_e3",
                 "expected one of 'down', 'up', got a string ('down-10k')", id="pull-value"),
    pytest.param(set_key("scanner.pulls", "decoder_e3", '"down"\ndecoder_e4 = "down"'),
                 "scanner.pulls.decoder_e4", "did you mean 'decoder_e3'?", id="pull-signal"),
    pytest.param(set_key("matrix", "latch_oe", '"PD2"'), "matrix.latch_oe",
                 "must be one of 'gnd', 'vcc', got 'PD2'", id="latch-oe"),
    pytest.param(drop_key("matrix", "decoder_e2"), "matrix.decoder_e2", "missing required key",
                 id="decoder-e2"),
    pytest.param(set_key("robot.drive", "tau_ms", "0.0"), "robot.drive.tau_ms", "must be > 0",
                 id="servo-tau"),
    pytest.param(set_key("robot.drive", "dead_band_us", "600"), "robot.drive.dead_band_us",
                 "must be below full_speed_offset_us", id="dead-band"),
    pytest.param(set_key("robot.drive", "full_speed_offset_us", "900"), "robot.drive.full_speed_offset_us",
                 "outside the pulse range", id="full-speed"),
    pytest.param(set_key("robot.drive", "frame_us", "12000"), "robot.drive.frame_us",
                 "outside frame_min_us..frame_max_us", id="servo-frame"),
    pytest.param(set_key("robot.drive", "wheel_base_mm", "120.0"), "robot.drive.wheel_base_mm",
                 "wider than the robot", id="wheel-base"),
    pytest.param(set_key("robot.drive", "silence_timeout_ms", "30"), "robot.drive.silence_timeout_ms",
                 "shorter than two servo frames", id="silence"),
]


@pytest.mark.parametrize(("edit", "key", "reason"), MALFORMED)
def test_malformed_board_is_rejected(tmp_path: Path, edit: Edit, key: str | None, reason: str) -> None:
    text = edit(REV_A)
    assert text != REV_A
    path = tmp_path / "rev-x.toml"
    path.write_text(text)
    with pytest.raises(BoardError) as caught:
        load_board(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {key}: " if key else f"{path}: "), message
    assert reason in message, message
    assert isinstance(caught.value, ValueError)


def test_rev_a_scalars_match_the_file() -> None:
    board = load_board("rev-a")
    assert (board.revision, board.description) == (RAW["board"]["revision"], RAW["board"]["description"])
    sections: dict[str, Any] = {
        "scanner": board.scanner,
        "robot": board.robot,
        "matrix": board.matrix,
        "optics": board.optics,
        "radio": board.radio,
        "timing": board.timing,
    }
    sections["robot.ldr"] = board.ldr
    sections["robot.drive"] = board.drive
    for name, section in sections.items():
        table = RAW["robot"][name.split(".")[1]] if name.startswith("robot.") else RAW[name]
        for key, value in table.items():
            if isinstance(value, dict) or key == "latch":
                continue
            expected = tuple(value) if isinstance(value, list) else value
            assert getattr(section, key) == expected, f"{name}.{key}"


def test_rev_a_pins_and_latches_match_the_file() -> None:
    board = load_board("rev-a")
    for role, controller in (("scanner", board.scanner), ("robot", board.robot)):
        expected = {k: tuple(v) if isinstance(v, list) else v for k, v in RAW[role]["pins"].items()}
        assert controller.pins == expected
    latches = [(latch.row_base, latch.col_base) for latch in board.matrix.latches]
    assert latches == [(latch["row_base"], latch["col_base"]) for latch in RAW["matrix"]["latch"]]


def test_rev_a_matrix_wiring_is_the_design() -> None:
    # docs/architecture.md "Reference revision rev-a": latch 0 drives rows 0-7 in columns 0-7,
    # latch 1 rows 8-15 in columns 0-7, latch 2 rows 0-7 in columns 8-15, latch 3 rows 8-15 in
    # columns 8-15; decoder output Yj switches on columns j and j + 8.
    matrix = load_board("rev-a").matrix
    quadrant = {0: (0, 0), 1: (8, 0), 2: (0, 8), 3: (8, 8)}
    lit = {}
    for latch, (row0, col0) in quadrant.items():
        for bit in range(8):
            for phase in range(8):
                lit[(latch, bit, phase)] = matrix.led(latch, bit, phase)
                assert lit[(latch, bit, phase)] == (row0 + bit, col0 + phase)
    assert sorted(lit.values()) == [(row, col) for row in range(16) for col in range(16)]


def test_rev_a_is_loaded_by_name_or_path_with_its_bytes() -> None:
    assert "rev-a" in board_names()
    by_name, by_path = load_board("rev-a"), load_board(REV_A_PATH)
    assert by_name == by_path
    assert by_name.path == REV_A_PATH.resolve()
    assert by_name.source_bytes == REV_A_PATH.read_bytes()
    assert by_name.data == RAW


def test_unknown_revision_lists_the_known_ones() -> None:
    with pytest.raises(BoardError, match=r"fixtures/boards/rev-zz\.toml: no such board file .*rev-a"):
        load_board("rev-zz")
