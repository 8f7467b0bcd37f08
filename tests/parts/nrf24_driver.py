"""A small nRF24L01+ driver for the conformance tests, written from the Nordic nRF24L01+ Product
Specification v1.0 ("PS" below) only, that drives a radio part through its bench IRQs.

SPI (PS §8.3.1 and §8.3.2): a command starts when CSN falls; the command word goes in MSBit first and
data bytes LSByte first; the chip shifts STATUS out on MISO while the command word shifts in. On the
bench a byte on `SPI_IN` is one byte from the master and `SPI_OUT`, read right after it, is the byte
the chip shifted out during it; raises with no run in between happen in the same CPU cycle of the host
board (an infinitely fast SPI). CE is a level, IRQ is active low.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import IntEnum

from ledloc.emu.bench import Bench

HOST = "host"  # the idle test board the radio parts live on (tests/parts/conftest.py)


# -- PS §8.3.1 Table 20 "Command set for the nRF24L01+ SPI" ---------------------------------------
R_REGISTER = 0x00          # 000A AAAA: 1 to 5 data bytes out, LSByte first
W_REGISTER = 0x20          # 001A AAAA: 1 to 5 data bytes in, LSByte first
REGISTER_MASK = 0x1F
R_RX_PAYLOAD = 0x61
W_TX_PAYLOAD = 0xA0
FLUSH_TX = 0xE1
FLUSH_RX = 0xE2
REUSE_TX_PL = 0xE3
R_RX_PL_WID = 0x60
W_ACK_PAYLOAD = 0xA8       # 1010 1PPP: PPP = pipe
W_TX_PAYLOAD_NOACK = 0xB0
NOP = 0xFF
ACTIVATE = 0x50            # nRF24L01 (non-plus) only; followed by 0x73
ACTIVATE_KEY = 0x73
FILLER = NOP               # what the master shifts in while it reads data bytes


class Reg(IntEnum):
    """PS §9.1 Table 28 "Register map of nRF24L01+" (addresses)."""

    CONFIG = 0x00
    EN_AA = 0x01
    EN_RXADDR = 0x02
    SETUP_AW = 0x03
    SETUP_RETR = 0x04
    RF_CH = 0x05
    RF_SETUP = 0x06
    STATUS = 0x07
    OBSERVE_TX = 0x08
    RPD = 0x09
    RX_ADDR_P0 = 0x0A
    RX_ADDR_P1 = 0x0B
    RX_ADDR_P2 = 0x0C
    RX_ADDR_P3 = 0x0D
    RX_ADDR_P4 = 0x0E
    RX_ADDR_P5 = 0x0F
    TX_ADDR = 0x10
    RX_PW_P0 = 0x11
    RX_PW_P1 = 0x12
    RX_PW_P2 = 0x13
    RX_PW_P3 = 0x14
    RX_PW_P4 = 0x15
    RX_PW_P5 = 0x16
    FIFO_STATUS = 0x17
    DYNPD = 0x1C
    FEATURE = 0x1D


ADDRESS_REGISTERS = (Reg.RX_ADDR_P0, Reg.RX_ADDR_P1, Reg.TX_ADDR)  # 5 bytes wide (Table 28)

# CONFIG
MASK_RX_DR = 1 << 6
MASK_TX_DS = 1 << 5
MASK_MAX_RT = 1 << 4
EN_CRC = 1 << 3
CRCO = 1 << 2
PWR_UP = 1 << 1
PRIM_RX = 1 << 0
# STATUS
RX_DR = 1 << 6
TX_DS = 1 << 5
MAX_RT = 1 << 4
FLAGS = RX_DR | TX_DS | MAX_RT
RX_P_NO_SHIFT = 1
RX_P_NO_MASK = 0b111 << RX_P_NO_SHIFT
RX_P_NO_EMPTY = 0b111
STATUS_TX_FULL = 1 << 0
# FIFO_STATUS
TX_REUSE = 1 << 6
FIFO_TX_FULL = 1 << 5
TX_EMPTY = 1 << 4
RX_FULL = 1 << 1
RX_EMPTY = 1 << 0
# RF_SETUP
CONT_WAVE = 1 << 7
RF_DR_LOW = 1 << 5
PLL_LOCK = 1 << 4
RF_DR_HIGH = 1 << 3
RF_PWR_0DBM = 0b11 << 1
RATE_BITS = {250: RF_DR_LOW, 1000: 0, 2000: RF_DR_HIGH}  # [RF_DR_LOW, RF_DR_HIGH]: 10, 00, 01
# FEATURE
EN_DPL = 1 << 2
EN_ACK_PAY = 1 << 1
EN_DYN_ACK = 1 << 0

# -- timing: PS §6.1.7 Table 16 "Operational timing of nRF24L01+" -----------------------------------
TPD2STBY_S = 1.5e-3        # power down -> standby (internal crystal oscillator)
TSTBY2A_S = 130e-6         # standby -> TX or RX mode (TX/RX settling)
THCE_S = 10e-6             # minimum CE high to start a transmission
NS = 1_000_000_000


def on_air_ns(address_width: int, payload_len: int, crc_bytes: int, rate_kbps: int) -> float:
    """Time on air of an Enhanced ShockBurst packet: PS §7.3 Figure 5 (1 byte preamble, 3-5 byte address,
    9 bit packet control field, 0-32 byte payload, 1-2 byte CRC) sent at the air data rate."""
    bits = 8 * (1 + address_width + payload_len + crc_bytes) + 9
    return bits * NS / (rate_kbps * 1000)


def ard_ns(ard: int) -> int:
    """SETUP_RETR.ARD (Table 28): '0000' 250 µs, '0001' 500 µs ... '1111' 4000 µs."""
    return 250_000 * (ard + 1)


def pipe_address(pipe: int, p1: bytes, lsbyte: int, p0: bytes) -> bytes:
    """PS §7.6 Figure 13: pipe 0 has its own 5-byte address; pipes 2-5 share pipe 1's 4 upper bytes."""
    if pipe == 0:
        return p0
    if pipe == 1:
        return p1
    return bytes([lsbyte]) + p1[1:]


@dataclass(frozen=True)
class Reply:
    """What the chip shifted out: STATUS during the command word, then one byte per data byte."""

    status: int
    data: bytes


class Radio:
    """One nRF24L01+ part on a bench, driven over its IRQs."""

    def __init__(self, bench: Bench, name: str):
        self.bench = bench
        self.name = name
        self.drive("CSN", 1)  # idle: no command in progress
        self.drive("CE", 0)

    # -- pins ------------------------------------------------------------------------------------
    def pin(self, irq: str) -> str:
        return f"{self.name}.{irq}"

    def drive(self, irq: str, level: int) -> None:
        self.bench.irq_raise(self.pin(irq), level)

    def level(self, irq: str) -> int:
        return self.bench.irq_value(self.pin(irq))

    def irq(self) -> int:
        """The IRQ pin: 0 (active) while an unmasked flag is set."""
        return self.level("IRQ")

    def ce(self, level: int) -> int:
        """Drive CE; returns the host board's time of the edge (ns)."""
        self.drive("CE", level)
        return self.bench.board_now_ns(HOST)

    def pulse_ce(self, seconds: float = THCE_S) -> int:
        """CE high for `seconds` (Thce, Table 16, by default); returns the time of the rising edge."""
        t = self.ce(1)
        self.bench.run_for(seconds)
        self.ce(0)
        return t

    # -- SPI -------------------------------------------------------------------------------------
    def transfer(self, mosi: Iterable[int]) -> bytes:
        """One SPI command: CSN low, each byte shifted in (and what came out read), CSN high."""
        miso = bytearray()
        self.drive("CSN", 0)
        for byte in mosi:
            self.drive("SPI_IN", byte & 0xFF)
            miso.append(self.level("SPI_OUT") & 0xFF)
        self.drive("CSN", 1)
        return bytes(miso)

    def command(self, opcode: int, data: Iterable[int] = (), reads: int = 0) -> Reply:
        """A command word, then the data bytes in (or `reads` filler bytes for a read)."""
        out = self.transfer([opcode, *data, *([FILLER] * reads)])
        return Reply(out[0], out[1:])

    def read(self, reg: int, width: int = 1) -> bytes:
        return self.command(R_REGISTER | (reg & REGISTER_MASK), reads=width).data

    def reg(self, reg: int) -> int:
        return self.read(reg)[0]

    def write(self, reg: int, data: int | bytes | Iterable[int]) -> int:
        """W_REGISTER; returns the STATUS shifted out during the command word."""
        payload = [data] if isinstance(data, int) else list(data)
        return self.command(W_REGISTER | (reg & REGISTER_MASK), payload).status

    def nop(self) -> int:
        return self.command(NOP).status

    def status(self) -> int:
        return self.nop()

    def fifo_status(self) -> int:
        return self.reg(Reg.FIFO_STATUS)

    def observe_tx(self) -> tuple[int, int]:
        """(PLOS_CNT, ARC_CNT) from OBSERVE_TX."""
        value = self.reg(Reg.OBSERVE_TX)
        return value >> 4, value & 0x0F

    def clear(self, flags: int = FLAGS) -> int:
        """Write 1s to the STATUS flags to clear them; returns the STATUS from before."""
        return self.write(Reg.STATUS, flags)

    def tx_payload(self, payload: bytes, no_ack: bool = False) -> int:
        return self.command(W_TX_PAYLOAD_NOACK if no_ack else W_TX_PAYLOAD, payload).status

    def ack_payload(self, pipe: int, payload: bytes) -> int:
        return self.command(W_ACK_PAYLOAD | (pipe & 0b111), payload).status

    def rx_payload(self, width: int) -> Reply:
        return self.command(R_RX_PAYLOAD, reads=width)

    def rx_width(self) -> int:
        return self.command(R_RX_PL_WID, reads=1).data[0]

    def flush_tx(self) -> int:
        return self.command(FLUSH_TX).status

    def flush_rx(self) -> int:
        return self.command(FLUSH_RX).status

    def reuse_tx(self) -> int:
        return self.command(REUSE_TX_PL).status

    def activate(self) -> Reply:
        return self.command(ACTIVATE, [ACTIVATE_KEY])

    # -- configuration ---------------------------------------------------------------------------
    def setup(self, *, prim_rx: bool = False, pwr_up: bool = True, crc_bytes: int = 2, rate_kbps: int = 2000,
              address: bytes | None = None, channel: int | None = None, retr: int | None = None,
              en_aa: int | None = None, feature: int | None = None, dynpd: int | None = None,
              config_extra: int = 0) -> None:
        """Write the registers a driver writes before it uses the radio (PS §9.1 Table 28). `address`
        sets TX_ADDR and RX_ADDR_P0 alike (PS §7.4.1: the PTX receives its ACK on pipe 0) and SETUP_AW."""
        if address is not None:
            self.write(Reg.SETUP_AW, len(address) - 2)  # '01' 3 bytes, '10' 4, '11' 5
            self.write(Reg.TX_ADDR, address)
            self.write(Reg.RX_ADDR_P0, address)
        if channel is not None:
            self.write(Reg.RF_CH, channel)
        if retr is not None:
            self.write(Reg.SETUP_RETR, retr)
        if en_aa is not None:
            self.write(Reg.EN_AA, en_aa)
        if feature is not None:
            self.write(Reg.FEATURE, feature)
        if dynpd is not None:
            self.write(Reg.DYNPD, dynpd)
        self.write(Reg.RF_SETUP, RATE_BITS[rate_kbps] | RF_PWR_0DBM)
        config = EN_CRC | (CRCO if crc_bytes == 2 else 0) | config_extra
        config |= (PWR_UP if pwr_up else 0) | (PRIM_RX if prim_rx else 0)
        self.write(Reg.CONFIG, config)

    def violations(self) -> int:
        return self.bench.part_violations(self.name)

    def log_lines(self) -> list[str]:
        """The bench log lines about this radio since the last read (reading drains the log)."""
        return [line for line in self.bench.log().splitlines() if self.name in line]
