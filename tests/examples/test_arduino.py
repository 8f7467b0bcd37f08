"""The Arduino example sketches (examples/arduino/), built with Debian's arduino-core-avr and
arduino-mk as a user would build them, run on the bench.

Oracles: the board file (the sketches' pin tables and radio settings, read from their source and
mapped to MCU pins through the Arduino core's own variant tables), the requests themselves (the LEDs
lit are the ones asked for, and no other ever), the bench's clock (millis/micros, the send period),
the ADC transfer function of the ATmega328P datasheet (§24.7: ADC = Vin * 1024 / Vref) applied to the
divider voltage of each LDR, and the packets on the air against what the sketch printed.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ledloc.board import Board
from ledloc.board.wiring import matrix_map
from ledloc.build import ARDUINO_EXAMPLES, ARDUINO_MK, build_arduino_example
from ledloc.emu.serial import EmulatedSerial
from ledloc.runs.bringup import make_bench

pytestmark = pytest.mark.emulator_only

VARIANTS = ARDUINO_MK.parent / "hardware" / "arduino" / "avr" / "variants"
ROBOT_BAUD = 57_600       # the robot sketch's Serial.begin
SEND_S = 0.020            # its SEND_MS
SETTLE_S = 0.3            # ten LDR time constants and more (rev-a: 20 / 30 ms)
REFRESH_S = 0.016         # two of the scanner sketch's refreshes (8 phases x 1 ms)
MICROS_PER_MILLIS = 1000


@pytest.fixture(scope="module", autouse=True)
def rev_a_only(board: Board) -> None:
    if board.revision != "rev-a":
        pytest.skip("the example sketches are wired for rev-a, the paper's rig")


@pytest.fixture(scope="module")
def sketches() -> dict[str, Path]:
    return {name: build_arduino_example(name) for name in ("ledloc_scanner", "ledloc_robot")}


# -- the sketches' tables against the board file ------------------------------------------------------
def arduino_pins() -> dict[str, str]:
    """Arduino pin name ("2", "A4") -> MCU pin ("PD2", "PC4"; A6/A7: "ADC6"/"ADC7"), from the core's
    variant tables (variants/standard/pins_arduino.h)."""
    text = (VARIANTS / "standard" / "pins_arduino.h").read_text()
    ports = re.findall(r"\bP([BCD])\b", text.split("digital_pin_to_port_PGM[] = {")[1].split("};")[0])
    bits = re.findall(r"_BV\((\d)\)", text.split("digital_pin_to_bit_mask_PGM[] = {")[1].split("};")[0])
    pins = {str(n): f"P{port}{bit}" for n, (port, bit) in enumerate(zip(ports, bits, strict=True))}
    for name, number in re.findall(r"#define PIN_(A\d)\s+\((\d+)\)", text):
        pins[name] = pins.get(number, f"ADC{name[1]}")  # A6, A7: analog only
    return pins


def table(sketch: str, name: str) -> list[str]:
    source = (ARDUINO_EXAMPLES / sketch / f"{sketch}.ino").read_text()
    found = re.search(rf"const uint8_t {name}(?:\[\d+\])? = \{{?([^;}}]*)\}}?;", source)
    assert found, f"{sketch}.ino has no table {name}"
    return [item.strip() for item in found.group(1).split(",")]


def test_the_scanner_sketch_is_wired_as_the_board_file(board: Board) -> None:
    pins, mcu = arduino_pins(), board.scanner.pins
    assert [pins[p] for p in table("ledloc_scanner", "BUS")] == list(mcu["bus"])
    assert [pins[p] for p in table("ledloc_scanner", "LATCH_CP")] == list(mcu["latch_cp"])
    assert [pins[p] for p in table("ledloc_scanner", "DECODER_E3")] == [mcu["decoder_e3"]]
    latches = board.matrix.latches
    assert [int(v) for v in table("ledloc_scanner", "LATCH_ROW_BASE")] == [la.row_base for la in latches]
    assert [int(v) for v in table("ledloc_scanner", "LATCH_COL_BASE")] == [la.col_base for la in latches]
    assert board.matrix.decoder_address_bus_bits == (0, 1, 2)


def test_the_robot_sketch_is_wired_as_the_board_file(board: Board) -> None:
    pins, mcu, radio = arduino_pins(), board.robot.pins, board.radio
    analog = [int(name.removeprefix("A")) for name in table("ledloc_robot", "LDR")]  # An reads ADCn
    assert analog == [board.robot.mcu_spec.adc_channel(p) for p in mcu["ldr"]]
    for name, signal in (("RADIO_CSN", "radio_csn"), ("RADIO_CE", "radio_ce"), ("RADIO_IRQ", "radio_irq")):
        assert [pins[p] for p in table("ledloc_robot", name)] == [mcu[signal]], name
    assert table("ledloc_robot", "RADIO_CHANNEL") == [str(radio.channel)]
    address = bytes(int(b, 16) for b in table("ledloc_robot", "SCANNER_ADDRESS"))
    assert address == bytes(reversed(bytes.fromhex(radio.scanner_address)))


# -- the scanner sketch ------------------------------------------------------------------------------
def lit_leds(bitmaps: list[bytes]) -> set[int]:
    return {i for bitmap in bitmaps for i in range(len(bitmap) * 8) if bitmap[i // 8] >> (i % 8) & 1}


def test_the_scanner_sketch_lights_what_it_is_asked_and_nothing_else(board: Board, sketches) -> None:
    """On the strict bench (a latch clocked with its data, or a decoder race, would stop it), through
    the interrupt-driven Serial at the board file's rate: the LEDs asked for light, no other ever."""
    with make_bench(board, {"scanner": sketches["ledloc_scanner"]}) as bench:
        port = EmulatedSerial(bench=bench, board="scanner", baudrate=board.scanner.uart_baud)
        assert port.read_until(b"\n") == b"READY ledloc_scanner\r\n"
        asked = [(3, 12), (9, 1), (15, 15)]
        for r, c in asked:
            port.write(f"LED {r} {c}\n".encode())
            assert port.read_until(b"\n") == f"OK LED {r} {c}\r\n".encode()
        bench.matrix_forget()
        bench.run_for(REFRESH_S)
        _, bitmaps = bench.matrix_timeline()
        want = {r * board.matrix.cols + c for r, c in asked}
        assert lit_leds(bitmaps) == want
        # each lit alone in its decoder phase's columns: its anode and sink nets as the board wires them
        nets = matrix_map(board)
        assert all(len({nets[i][1] for i in lit_leds([b])}) <= 1 for b in bitmaps), "two phases at once"
        port.write(b"CLEAR\nBOGUS\n")
        assert port.read_until(b"\n") == b"OK CLEAR\r\n"
        assert port.read_until(b"\n") == b"ERR BOGUS\r\n"


def test_the_scanner_sketchs_millis_and_micros_keep_the_bench_time(board: Board, sketches) -> None:
    with make_bench(board, {"scanner": sketches["ledloc_scanner"]}) as bench:
        port = EmulatedSerial(bench=bench, board="scanner", baudrate=board.scanner.uart_baud)
        port.read_until(b"\n")
        bench.run_for(0.1)
        asked_ns = bench.now_ns
        port.write(b"PING\n")
        reply = bench.uart_read_timed("scanner") or []
        while not reply or reply[-1][1] != ord("\n"):
            assert bench.run_until_uart("scanner", 1, 0.01), "no PONG"
            reply += bench.uart_read_timed("scanner")
        words = bytes(b for _, b in reply).split()
        assert words[0] == b"PONG"
        millis, micros = int(words[1]), int(words[2])
        # read after the request was sent, before the reply's last byte was written
        assert asked_ns / 1000 <= micros <= reply[-1][0] / 1000, (asked_ns, micros, reply[-1][0])
        assert 0 <= micros - millis * MICROS_PER_MILLIS < 2 * MICROS_PER_MILLIS


# -- the robot sketch --------------------------------------------------------------------------------
def adc_code(volts_mv: float, aref_mv: int) -> int:
    """ATmega328P §24.7: ADC = Vin * 1024 / Vref (10 bits); the sketch sends it >> 2."""
    return min(1023, int(volts_mv * 1024 / aref_mv)) >> 2


def robot_lines(port: EmulatedSerial, count: int) -> list[list[int]]:
    """The next `count` whole TX lines the robot sketch prints, from now on."""
    port.reset_input_buffer()
    port.read_until(b"\n")  # what is left of the line being printed
    lines = []
    for _ in range(count):
        line = port.read_until(b"\n").decode()
        assert line.startswith("TX "), line
        lines.append([int(w) for w in line.split()[1:]])
    return lines


def test_the_robot_sketch_reads_its_ldrs_and_sends_them(board: Board, sketches) -> None:
    """analogRead, the SPI library, attachInterrupt and Serial at 57600 on the robot alone (its radio
    talks to nobody: no auto-ACK asked): every packet carries the LDRs' ADC codes, 20 ms apart."""
    def at_57600(bench):  # the host port opened before the sketch says anything
        bench.set_uart_line("robot", ROBOT_BAUD)

    with make_bench(board, {"robot": sketches["ledloc_robot"]}, before_boot=at_57600) as bench:
        bench.light.set_ambient(50.0)
        port = EmulatedSerial(bench=bench, board="robot", baudrate=ROBOT_BAUD)
        assert port.read_until(b"\n") == b"READY ledloc_robot\r\n"
        bench.run_for(SETTLE_S)
        lines = robot_lines(port, 3)
        want = [adc_code(bench.light.voltage_mv(k), board.robot.aref_mv)
                for k in range(board.robot.sensor_count)]
        packets = [p for p in bench.air.records() if list(p.packet.payload) in [line[1:] for line in lines]]
        assert [n for n, *_ in lines] == list(range(lines[0][0], lines[0][0] + 3)), "TX_DS counted by the IRQ"
        for line in lines:
            assert all(abs(got - w) <= 1 for got, w in zip(line[1:], want, strict=True)), (line, want)
        radio = board.radio
        for p in packets:
            assert p.sender == "robot_radio" and p.packet.channel == radio.channel
            assert p.packet.address == bytes(reversed(bytes.fromhex(radio.scanner_address)))
        assert len(packets) >= len(lines), "every printed reading went on the air"
        gaps = [(b.start_ns - a.start_ns) / 1e9 for a, b in zip(packets, packets[1:], strict=False)]
        assert gaps and all(abs(g - SEND_S) < 0.0015 for g in gaps), gaps


def test_the_sketches_together_the_robot_sees_the_led_the_scanner_lights(board: Board, sketches) -> None:
    """Both sketches on the full bench: the scanner sketch lights the LED under LDR 0, and the robot
    sketch's readings fall to their dividers' codes (rev-a's divider: more light reads lower), LDR 0's
    by far the most."""
    def at_57600(bench):
        bench.set_uart_line("robot", ROBOT_BAUD)

    images = {"scanner": sketches["ledloc_scanner"], "robot": sketches["ledloc_robot"]}
    with make_bench(board, images, before_boot=at_57600) as bench:
        robot = board.robot
        bench.light.set_pose(5.0, 8.0, 0.0)  # LDR 0 on +x, sensor_radius 2.25 pitch: over LED (8, 7)
        scanner = EmulatedSerial(bench=bench, board="scanner", baudrate=board.scanner.uart_baud)
        scanner.read_until(b"\n")
        port = EmulatedSerial(bench=bench, board="robot", baudrate=ROBOT_BAUD)
        port.read_until(b"\n")
        bench.run_for(SETTLE_S)
        (dark,) = robot_lines(port, 1)
        scanner.write(b"LED 8 7\n")
        assert scanner.read_until(b"\n") == b"OK LED 8 7\r\n"
        bench.run_for(SETTLE_S)
        (lit,) = robot_lines(port, 1)
        want = [adc_code(bench.light.voltage_mv(k), robot.aref_mv) for k in range(robot.sensor_count)]
        assert all(abs(got - w) <= 1 for got, w in zip(lit[1:], want, strict=True)), (lit, want)
        darker = [d - g for d, g in zip(dark[1:], lit[1:], strict=True)]
        assert darker[0] > 2 * max(darker[1:]), f"LDR 0 is over the LED: {darker}"
