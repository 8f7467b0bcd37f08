"""The board file, turned into parts and wires on the emulated bench.

The emulator's parts know nothing of a board: this module reads the board description and puts
the display chips on the scanner (four 74HC574 latches on the data bus, each clocked by its CP pin;
the 74HC138 whose address hangs on the bus and whose E3 is a scanner pin; the LED matrix, whose
anode and sink nets are the latches' outputs and the decoder's outputs). Nothing here writes a pin
number: every one comes from the board file.
"""

from __future__ import annotations

from ledloc.board.description import PULLS, TIES, Board
from ledloc.board.wiring import LATCH_BITS, anode_net, matrix_map
from ledloc.emu.air import Air
from ledloc.emu.bench import Bench
from ledloc.emu.vcd import Signal

DECODER = "decoder"
MATRIX = "matrix"


def latch_name(k: int) -> str:
    return f"latch{k}"


def _pulls(board: Board, signal: str, inputs: list[str]) -> str:
    """Part config words for the board file's pull resistor on a scanner signal's nets, which reach
    these inputs of a part: "pull_cp=0" ..."""
    pull = board.scanner.pulls.get(signal)
    return " ".join(f"pull_{name.lower()}={PULLS[pull]}" for name in inputs) if pull else ""


def wire_display(bench: Bench, board: Board, scanner: str = "scanner") -> None:
    """Add the latches, the decoder and the matrix to the scanner board and wire them; the inputs
    that are no scanner pin are tied as [matrix] says, with the pull resistors of [scanner.pulls]."""
    m = board.matrix
    pins = board.scanner.pins
    bus = pins["bus"]
    address = [f"A{a}" for a in range(len(m.decoder_address_bus_bits))]
    for k in range(len(m.latches)):
        latch = latch_name(k)
        config = " ".join(filter(None, (_pulls(board, "bus", [f"D{bit}" for bit in range(len(bus))]),
                                        _pulls(board, "latch_cp", ["CP"]))))
        bench.add_part(scanner, "hc574", latch, config)
        for bit, pin in enumerate(bus):
            bench.connect(f"{scanner}.{pin}", f"{latch}.D{bit}")
        bench.connect(f"{scanner}.{pins['latch_cp'][k]}", f"{latch}.CP")
        bench.irq_raise(f"{latch}.OE", TIES[m.latch_oe])
    config = " ".join(filter(None, (f"e1={TIES[m.decoder_e1]} e2={TIES[m.decoder_e2]}",
                                    _pulls(board, "bus", address), _pulls(board, "decoder_e3", ["E3"]))))
    bench.add_part(scanner, "hc138", DECODER, config)
    for a, bus_bit in enumerate(m.decoder_address_bus_bits):
        bench.connect(f"{scanner}.{bus[bus_bit]}", f"{DECODER}.A{a}")
    bench.connect(f"{scanner}.{pins['decoder_e3']}", f"{DECODER}.E3")
    led_map = ",".join(f"{a}:{s}" for a, s in matrix_map(board))
    bench.add_part(scanner, "matrix", MATRIX, f"rows={m.rows} cols={m.cols} map={led_map}")
    for k in range(len(m.latches)):
        for bit in range(LATCH_BITS):
            bench.connect(f"{latch_name(k)}.Q{bit}", f"{MATRIX}.ANODE{anode_net(k, bit)}")
    for phase in range(m.decoder_phases):
        bench.connect(f"{DECODER}.Y{phase}", f"{MATRIX}.SINK{phase}")


def display_signals(board: Board, scanner: str = "scanner") -> list[Signal]:
    """What a display VCD shows: the data bus, each latch clock, the decoder enable and address,
    and the column lines (the decoder outputs)."""
    m = board.matrix
    pins = board.scanner.pins
    signals = [Signal("bus", tuple(f"{scanner}.{p}" for p in pins["bus"]))]
    signals += [Signal(f"CP{k}", (f"{scanner}.{p}",)) for k, p in enumerate(pins["latch_cp"])]
    signals.append(Signal("E3", (f"{scanner}.{pins['decoder_e3']}",)))
    address = tuple(f"{DECODER}.A{a}" for a in range(len(m.decoder_address_bus_bits)))
    signals.append(Signal("address", address))
    signals += [Signal(f"Y{j}", (f"{DECODER}.Y{j}",)) for j in range(m.decoder_phases)]
    return signals


RADIO_OF = {"scanner": "scanner_radio", "robot": "robot_radio"}  # role -> its nRF24L01+ part
# board signal -> radio input
RADIO_INPUTS = (("radio_csn", "CSN"), ("radio_ce", "CE"), ("spi_sck", "SCK"), ("spi_mosi", "MOSI"))


def wire_radios(bench: Bench, board: Board) -> None:
    """An nRF24L01+ on each board: the SPI master's bytes (and, for bit-banged drivers, the SPI
    pins), CSN and CE from the board's pins, the IRQ line to the pin the board file names; the air
    between them attached as bench.air."""
    Air.attach(bench)
    controllers = {c.role: c for c in board.controllers}
    for role, radio in RADIO_OF.items():
        if role not in bench.boards:  # a one-board bench: the other radio is absent
            continue
        pins = controllers[role].pins
        bench.add_part(role, "nrf24", radio)
        bench.connect(f"{role}.SPI_OUTPUT", f"{radio}.SPI_IN")
        bench.connect(f"{radio}.SPI_OUT", f"{role}.SPI_INPUT")
        for signal, irq in RADIO_INPUTS:
            bench.connect(f"{role}.{pins[signal]}", f"{radio}.{irq}")
        bench.connect(f"{radio}.MISO", f"{role}.{pins['spi_miso']}")
        if "radio_irq" in pins:
            bench.connect(f"{radio}.IRQ", f"{role}.{pins['radio_irq']}")


RADIO_PIN_SIGNALS = ("radio_csn", "radio_ce", "spi_sck", "spi_mosi", "spi_miso", "radio_irq")


def radio_signals(board: Board, roles: tuple[str, ...] = ("scanner", "robot")) -> list[Signal]:
    """What a radio VCD shows, per board of `roles`: the nRF24L01+ pins the board file names (CSN, CE,
    SCK, MOSI, MISO, IRQ; SCK, MOSI and MISO derived from the SPI bytes, ledloc.emu.spi) and the SPI
    bytes each way (simavr's SPI IRQs carry one byte per transfer)."""
    signals = []
    for c in (c for c in board.controllers if c.role in roles):
        for pin in RADIO_PIN_SIGNALS:
            if pin in c.pins:
                spi = pin.removeprefix("spi_") if pin.startswith("spi_") else ""
                signals.append(Signal(f"{c.role}_{pin}", (f"{c.role}.{c.pins[pin]}",), spi=spi))
        signals.append(Signal(f"{c.role}_spi_out", (f"{c.role}.SPI_OUTPUT",), value_bits=8))
        signals.append(Signal(f"{c.role}_spi_in", (f"{c.role}.SPI_INPUT",), value_bits=8))
    return signals
