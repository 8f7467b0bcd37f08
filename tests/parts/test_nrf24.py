"""nRF24L01+ (2.4 GHz transceiver with Enhanced ShockBurst) against its datasheet: the Nordic nRF24L01+
Product Specification v1.0 ("PS"), and docs/parts.md ("nrf24") where the
PS leaves a choice open.

The radios live on the idle host board and are driven through their IRQs (tests/parts/nrf24_driver.py):
SPI bytes on SPI_IN/SPI_OUT, CSN, CE, and the IRQ pin. All radios on a bench share one air. Times are
the host board's (16 MHz: 62.5 ns a cycle), so "within 1 µs" is far coarser than the bench's clock.

Where the PS can be read two ways the test says which reading it takes, or accepts both and says so:
- ARD (Table 28 SETUP_RETR, §7.4.2) is "the time from the end of a transmitted packet to when a
  retransmit starts"; whether the 130 µs TX settling (Tstby2a) that follows the return to TX mode is
  inside it is not said, so a retransmission may start on air ARD or ARD + 130 µs after the end of the
  previous try (the same for every try).
- PLOS_CNT: Table 28 says "count lost packets"; §7.4.2 says both counters are incremented "each time a
  packet is lost" but also that PLOS_CNT "counts the total number of retransmissions since the last
  channel change". The register table is taken: one per lost packet (MAX_RT).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ledloc import build
from ledloc.board.description import Board
from ledloc.emu.air import Air
from ledloc.emu.bench import Bench, BoardImage, StrictModeViolation, to_ns

from .nrf24_driver import (
    ADDRESS_REGISTERS,
    CONT_WAVE,
    CRCO,
    EN_ACK_PAY,
    EN_CRC,
    EN_DPL,
    EN_DYN_ACK,
    FIFO_TX_FULL,
    FLAGS,
    HOST,
    MASK_MAX_RT,
    MASK_RX_DR,
    MASK_TX_DS,
    MAX_RT,
    NS,
    PLL_LOCK,
    PWR_UP,
    R_REGISTER,
    RATE_BITS,
    RF_PWR_0DBM,
    RX_DR,
    RX_EMPTY,
    RX_FULL,
    RX_P_NO_EMPTY,
    RX_P_NO_MASK,
    RX_P_NO_SHIFT,
    STATUS_TX_FULL,
    TPD2STBY_S,
    TSTBY2A_S,
    TX_DS,
    TX_EMPTY,
    TX_REUSE,
    Radio,
    Reg,
    ard_ns,
    on_air_ns,
    pipe_address,
)

pytestmark = pytest.mark.emulator_only

EXAMPLES = 10
PTX, PRX = "ptx", "prx"
RATES = [250, 1000, 2000]
TOL_NS = 1000                          # "within 1 µs"
STARTUP_S = TPD2STBY_S + 50e-6         # power down -> standby-I, with a margin
LISTEN_S = TSTBY2A_S + 20e-6           # standby-I -> RX mode, with a margin
POLL_S = 5e-6
TIMEOUT_S = 0.1
TSTBY2A_NS = round(TSTBY2A_S * NS)
RESET_P0 = bytes([0xE7] * 5)
RESET_P1 = bytes([0xC2] * 5)

# PS §9.1 Table 28: reset values (multi-byte registers LSByte first; P2..P5 hold only their LSByte).
RESET = [
    (Reg.CONFIG, b"\x08"), (Reg.EN_AA, b"\x3f"), (Reg.EN_RXADDR, b"\x03"), (Reg.SETUP_AW, b"\x03"),
    (Reg.SETUP_RETR, b"\x03"), (Reg.RF_CH, b"\x02"), (Reg.RF_SETUP, b"\x0e"), (Reg.STATUS, b"\x0e"),
    (Reg.OBSERVE_TX, b"\x00"), (Reg.RPD, b"\x00"),
    (Reg.RX_ADDR_P0, RESET_P0), (Reg.RX_ADDR_P1, RESET_P1),
    (Reg.RX_ADDR_P2, b"\xc3"), (Reg.RX_ADDR_P3, b"\xc4"),
    (Reg.RX_ADDR_P4, b"\xc5"), (Reg.RX_ADDR_P5, b"\xc6"),
    (Reg.TX_ADDR, RESET_P0),
    *[(Reg(Reg.RX_PW_P0 + p), b"\x00") for p in range(6)],
    (Reg.FIFO_STATUS, b"\x11"), (Reg.DYNPD, b"\x00"), (Reg.FEATURE, b"\x00"),
]
reg_id = lambda reg: Reg(reg).name  # noqa: E731


# -- fixtures ----------------------------------------------------------------------------------------
def lenient_image(board: Board, elf: Path) -> BoardImage:
    """The idle host board, as tests/parts/conftest.py makes it."""
    mcu = board.scanner
    return BoardImage(name=HOST, elf=elf, mcu=mcu.mcu, f_cpu_hz=mcu.f_cpu_hz, revision=board.revision,
                      role="scanner", vcc_mv=mcu.vcc_mv, avcc_mv=mcu.vcc_mv, aref_mv=mcu.vcc_mv)


@pytest.fixture(scope="session")
def new_radios(new_bench: Callable[..., Bench]) -> Callable[..., AbstractContextManager[list[Radio]]]:
    """`with new_radios("a", "b") as (a, b):` radios on a fresh (strict) bench, one per hypothesis example."""

    @contextmanager
    def make(*names: str, seed: int | None = None) -> Iterator[list[Radio]]:
        with new_bench(seed) as bench:
            for name in names:
                bench.add_part(HOST, "nrf24", name)
            yield [Radio(bench, name) for name in names]

    return make


@pytest.fixture
def radio(new_radios) -> Iterator[Radio]:
    with new_radios("radio0") as (part,):
        yield part


@pytest.fixture
def pair(new_radios) -> Iterator[tuple[Radio, Radio]]:
    """(PTX, PRX) on one bench, both at their reset values."""
    with new_radios(PTX, PRX) as (ptx, prx):
        yield ptx, prx


@pytest.fixture
def lenient_radio(board: Board, firmware: dict[str, Path], ledloc_settings) -> Iterator[Radio]:
    """A radio on a non-strict bench: unmodelled use is logged and counted, and the bench runs on."""
    with Bench([lenient_image(board, build.test_image(board, "idle"))], seed=ledloc_settings.seed,
               strict=False) as bench:
        Air.attach(bench)
        bench.add_part(HOST, "nrf24", "radio0")
        yield Radio(bench, "radio0")


# -- helpers -----------------------------------------------------------------------------------------
def run_until(bench: Bench, done: Callable[[], object], timeout_s: float = TIMEOUT_S, what: str = "") -> None:
    end = bench.now_ns + to_ns(timeout_s)
    while not done():
        if bench.now_ns >= end:
            raise AssertionError(f"not within {timeout_s * 1e3:g} ms: {what}")
        bench.run_for(POLL_S)


def until_irq(radio: Radio, timeout_s: float = TIMEOUT_S) -> None:
    run_until(radio.bench, lambda: radio.irq() == 0, timeout_s, f"{radio.name} IRQ low")


def flag_set(status: int, flag: int) -> bool:
    return bool(status & flag)


def rx_p_no(status: int) -> int:
    return (status & RX_P_NO_MASK) >> RX_P_NO_SHIFT


def assert_clean(*radios: Radio) -> None:
    for r in radios:
        assert r.violations() == 0, f"{r.name} reported unmodelled use or a violation: {r.log_lines()}"


def falling_edges(trace: list[tuple[int, int]], after_ns: int = 0) -> list[int]:
    edges, level = [], 1
    for t, value in trace:
        if value == 0 and level != 0 and t >= after_ns:
            edges.append(t)
        level = value
    return edges


def link(ptx: Radio, prx: Radio, *, rate: int = 2000, crc: int = 2, address: bytes | None = None,
         width: int | None = None, dpl: bool = False, ack_pay: bool = False, retr: int | None = None,
         ptx_feature: int = 0) -> None:
    """Configure an Enhanced ShockBurst link PTX -> PRX pipe 0 (PS §7.4.1, §7.3.4 DPL, §7.4.1 ACK
    payload), power both up (Tpd2stby) and put the PRX in RX mode (CE high, Tstby2a). At 250 kbps the
    reset ARD (250 µs) is shorter than Tstby2a + an empty ACK on air, so ARD = 500 µs (§7.4.2, Table 18)."""
    if retr is None and rate == 250:
        retr = 1 << 4 | 3
    feature = (EN_DPL if dpl else 0) | (EN_ACK_PAY if ack_pay else 0)
    dynpd = 0x01 if dpl else None
    ptx.setup(rate_kbps=rate, crc_bytes=crc, address=address, retr=retr, feature=feature | ptx_feature,
              dynpd=dynpd)
    prx.setup(prim_rx=True, rate_kbps=rate, crc_bytes=crc, address=address, feature=feature, dynpd=dynpd)
    if width is not None:
        prx.write(Reg.RX_PW_P0, width)
    ptx.bench.run_for(STARTUP_S)
    prx.ce(1)
    prx.bench.run_for(LISTEN_S)


def transmit(ptx: Radio, payload: bytes, no_ack: bool = False, timeout_s: float = TIMEOUT_S) -> int:
    """W_TX_PAYLOAD then a CE pulse (PS §6.1.5): runs until the PTX's IRQ; returns its STATUS."""
    ptx.tx_payload(payload, no_ack)
    ptx.pulse_ce()
    until_irq(ptx, timeout_s)
    return ptx.status()


# -- registers ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("reg", "value"), RESET, ids=[reg_id(r) for r, _ in RESET])
def test_reset_value(radio, reg, value):
    """PS Table 28 reset values, read with R_REGISTER (LSByte first, §8.3.1)."""
    reply = radio.command(R_REGISTER | reg, reads=len(value))
    assert reply.data == value, f"{Reg(reg).name} = {reply.data.hex()}, reset value {value.hex()}"
    assert reply.status == 0x0E, "STATUS shifted out during the command word: reset 0x0E"
    assert_clean(radio)


@settings(max_examples=EXAMPLES, deadline=None)
@given(reg=st.sampled_from(ADDRESS_REGISTERS), value=st.binary(min_size=5, max_size=5))
def test_multi_byte_register_round_trip(new_radios, reg, value):
    """W_REGISTER then R_REGISTER of a 5-byte address, LSByte first both ways (§8.3.1)."""
    with new_radios("radio0") as (radio,):
        radio.write(reg, value)
        assert radio.read(reg, 5) == value
        others = [r for r in ADDRESS_REGISTERS if r != reg]
        assert [radio.read(r, 5) for r in others] == [dict(RESET)[r] for r in others]
        assert_clean(radio)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("reg", ADDRESS_REGISTERS, ids=reg_id)
def test_short_write_keeps_the_upper_bytes(radio, reg, n):
    """A W_REGISTER with fewer data bytes than the register writes the low bytes only (bytes go in LSByte
    first, §8.3.1; docs/parts.md: "a short write leaves the upper bytes as they were")."""
    new = bytes([0x11 * (i + 1) for i in range(n)])
    radio.write(reg, new)
    assert radio.read(reg, 5) == new + dict(RESET)[reg][n:]
    assert_clean(radio)


WRITABLE = {  # values the PS allows in each single-byte register (Table 28)
    Reg.CONFIG: st.integers(0, 0x7F).map(lambda v: v | EN_CRC),  # EN_CRC forced high while EN_AA != 0
    Reg.EN_AA: st.integers(0, 0x3F),
    Reg.EN_RXADDR: st.integers(0, 0x3F),
    Reg.SETUP_AW: st.integers(1, 3),                             # '00' is illegal
    Reg.SETUP_RETR: st.integers(0, 0xFF),
    Reg.RF_CH: st.integers(0, 0x7F),
    # RF_DR_LOW/RF_DR_HIGH '11' is reserved, CONT_WAVE and PLL_LOCK are test modes; bit 0 reads back
    # as written (docs/parts.md: drivers verify the write by reading it back).
    Reg.RF_SETUP: st.tuples(st.sampled_from(sorted(RATE_BITS.values())), st.integers(0, 3), st.integers(0, 1))
                    .map(lambda t: t[0] | t[1] << 1 | t[2]),
    **{Reg(Reg.RX_ADDR_P2 + p): st.integers(0, 0xFF) for p in range(4)},
    **{Reg(Reg.RX_PW_P0 + p): st.integers(0, 32) for p in range(6)},
    Reg.DYNPD: st.integers(0, 0x3F),
    Reg.FEATURE: st.integers(0, 0x07),
}
WRITES = st.sampled_from(sorted(WRITABLE)).flatmap(lambda reg: st.tuples(st.just(reg), WRITABLE[reg]))


@settings(max_examples=EXAMPLES, deadline=None)
@given(st.lists(WRITES, min_size=1, max_size=12))
def test_single_byte_registers_read_back_what_was_written(new_radios, writes):
    with new_radios("radio0") as (radio,):
        expect = {reg: value[0] for reg, value in RESET if len(value) == 1}
        for reg, value in writes:
            radio.write(reg, value)
            expect[reg] = value
        for reg in sorted(WRITABLE):
            assert radio.reg(reg) == expect[reg], f"{Reg(reg).name}: wrote {expect[reg]:#04x}"
        assert_clean(radio)


# -- STATUS: shifted out before the command, write 1 to clear, the IRQ pin -----------------------------
def set_tx_ds(ptx: Radio, prx: Radio, config_extra: int = 0) -> Radio:
    """TX_DS: a NO_ACK packet sent (W_TX_PAYLOAD_NOACK, §7.3.3.3; Table 28 TX_DS "asserted when packet
    transmitted on TX")."""
    ptx.setup(feature=EN_DYN_ACK, config_extra=config_extra)
    ptx.bench.run_for(STARTUP_S)
    ptx.tx_payload(b"\x5a\xa5", no_ack=True)
    ptx.pulse_ce()
    run_until(ptx.bench, lambda: ptx.status() & TX_DS, what="TX_DS")
    return ptx


def set_max_rt(ptx: Radio, prx: Radio, config_extra: int = 0) -> Radio:
    """MAX_RT: no receiver, ARC = 1 (§7.4.2)."""
    ptx.setup(retr=0x01, config_extra=config_extra)
    ptx.bench.run_for(STARTUP_S)
    ptx.tx_payload(b"\x5a\xa5")
    ptx.pulse_ce()
    run_until(ptx.bench, lambda: ptx.status() & MAX_RT, what="MAX_RT")
    return ptx


def set_rx_dr(ptx: Radio, prx: Radio, config_extra: int = 0) -> Radio:
    """RX_DR on the PRX: a packet received on pipe 0 (Table 28 RX_DR "asserted when new data arrives RX
    FIFO")."""
    ptx.setup()
    prx.setup(prim_rx=True, config_extra=config_extra)
    prx.write(Reg.RX_PW_P0, 2)
    ptx.bench.run_for(STARTUP_S)
    prx.ce(1)
    prx.bench.run_for(LISTEN_S)
    ptx.tx_payload(b"\x5a\xa5")
    ptx.pulse_ce()
    run_until(prx.bench, lambda: prx.status() & RX_DR, what="RX_DR on the PRX")
    run_until(ptx.bench, lambda: ptx.status() & TX_DS, what="TX_DS on the PTX")
    return prx


SETTERS = [pytest.param(RX_DR, set_rx_dr, MASK_RX_DR, id="RX_DR"),
           pytest.param(TX_DS, set_tx_ds, MASK_TX_DS, id="TX_DS"),
           pytest.param(MAX_RT, set_max_rt, MASK_MAX_RT, id="MAX_RT")]


@pytest.mark.parametrize(("flag", "setter", "mask"), SETTERS)
def test_status_shifted_out_is_the_value_before_the_command(pair, flag, setter, mask):
    """§8.3.1: STATUS is shifted out while the command word shifts in, so the W_REGISTER that clears a flag
    returns STATUS with the flag still set (docs/parts.md: drivers read MAX_RT from that reply)."""
    radio = setter(*pair)
    before = radio.clear(flag)
    assert flag_set(before, flag), f"the clearing write returned STATUS {before:#04x} without the flag"
    after = radio.nop()
    assert not flag_set(after, flag), f"NOP after the clear returned STATUS {after:#04x}"
    assert_clean(*pair)


@pytest.mark.parametrize(("flag", "setter", "mask"), SETTERS)
def test_status_flags_are_write_one_to_clear(pair, flag, setter, mask):
    """Table 28 STATUS: RX_DR, TX_DS, MAX_RT "write 1 to clear bit"; writing 0 leaves them."""
    radio = setter(*pair)
    for value in (0x00, FLAGS & ~flag, RX_P_NO_MASK | STATUS_TX_FULL):
        radio.write(Reg.STATUS, value)
        assert flag_set(radio.nop(), flag), f"writing {value:#04x} to STATUS cleared the flag"
        assert radio.irq() == 0
    radio.write(Reg.STATUS, flag)
    assert not flag_set(radio.nop(), flag)
    assert radio.irq() == 1, "IRQ still active with every flag clear"
    assert_clean(*pair)


@pytest.mark.parametrize("masked", [False, True], ids=["unmasked", "masked"])
@pytest.mark.parametrize(("flag", "setter", "mask"), SETTERS)
def test_irq_pin_is_the_or_of_the_unmasked_flags(pair, flag, setter, mask, masked):
    """§8.5 and Table 28 CONFIG MASK_*: the IRQ pin is active low on an unmasked flag; a masked flag
    is still set in STATUS but "not reflected on the IRQ pin"."""
    radio = setter(*pair, config_extra=mask if masked else 0)
    assert flag_set(radio.nop(), flag)
    assert radio.irq() == (1 if masked else 0)
    radio.clear()
    assert radio.irq() == 1
    assert_clean(*pair)


# -- FIFOs -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("empty_by", ["read", "flush"])
def test_rx_p_no_is_7_when_the_rx_fifo_is_empty(pair, empty_by):
    """Table 28 STATUS RX_P_NO: "111: RX FIFO Empty"; otherwise the pipe of the payload on top."""
    ptx, prx = pair
    assert rx_p_no(prx.status()) == RX_P_NO_EMPTY, "at reset the RX FIFO is empty"
    set_rx_dr(ptx, prx)
    status = prx.status()
    assert rx_p_no(status) == 0 and not prx.fifo_status() & RX_EMPTY
    before = prx.rx_payload(2).status if empty_by == "read" else prx.flush_rx()
    assert rx_p_no(before) == 0, "STATUS shifted out is the value before the command (§8.3.1)"
    assert rx_p_no(prx.status()) == RX_P_NO_EMPTY
    assert prx.fifo_status() & RX_EMPTY
    assert_clean(ptx, prx)


@pytest.mark.parametrize("powered", [False, True], ids=["power-down", "standby-I"])
def test_tx_fifo_is_full_after_three_payloads_and_flush_tx_empties_it(radio, powered):
    """§8.4: the TX FIFO holds 3 payloads; STATUS TX_FULL and FIFO_STATUS TX_FULL/TX_EMPTY (Table 28).
    The SPI and FIFOs work in power down too (§6.1.2)."""
    radio.setup(pwr_up=powered)
    radio.bench.run_for(STARTUP_S)
    for n in range(1, 4):
        before = radio.tx_payload(bytes([n] * 8))
        assert not before & STATUS_TX_FULL, "STATUS shifted out before the write: not full yet"
        full = n == 3
        assert bool(radio.status() & STATUS_TX_FULL) == full, f"STATUS TX_FULL after {n} payloads"
        fifo = radio.fifo_status()
        assert bool(fifo & FIFO_TX_FULL) == full, f"FIFO_STATUS {fifo:#04x} after {n} payloads"
        assert not fifo & TX_EMPTY
    before = radio.flush_tx()
    assert before & STATUS_TX_FULL
    assert not radio.status() & STATUS_TX_FULL
    fifo = radio.fifo_status()
    assert fifo & TX_EMPTY and not fifo & FIFO_TX_FULL, f"FIFO_STATUS {fifo:#04x} after FLUSH_TX"
    assert_clean(radio)


def test_rx_fifo_holds_three_payloads_in_order_and_drops_a_fourth(pair):
    """§8.4: 3-level RX FIFO, read first in first out; FIFO_STATUS RX_FULL (Table 28); a packet that
    finds it full is not stored (docs/parts.md). NO_ACK packets, so no retransmission interferes."""
    ptx, prx = pair
    link(ptx, prx, width=4, ptx_feature=EN_DYN_ACK)
    sent = [bytes([0x10 * (k + 1)] * 4) for k in range(4)]
    for k, payload in enumerate(sent):
        assert transmit(ptx, payload, no_ack=True) & TX_DS
        ptx.clear()
        prx.bench.run_for(20e-6)
        assert bool(prx.fifo_status() & RX_FULL) == (k >= 2), f"RX_FULL after {k + 1} packets"
    got = [prx.rx_payload(4).data for _ in range(3)]
    assert got == sent[:3]
    assert prx.fifo_status() & RX_EMPTY, "the fourth packet found the FIFO full and must be gone"
    assert_clean(ptx, prx)


# -- Enhanced ShockBurst: delivery, pipes, ACK payload, dynamic payload length ------------------------
@settings(max_examples=EXAMPLES, deadline=None)
@given(payload=st.binary(min_size=1, max_size=32), rate=st.sampled_from(RATES), dpl=st.booleans(),
       crc=st.sampled_from([1, 2]), address=st.binary(min_size=3, max_size=5))
def test_a_payload_is_delivered_and_acknowledged(new_radios, payload, rate, dpl, crc, address):
    """§7.4.1 / §7.8.1 Figure 18: the PRX asserts RX_DR and holds the payload, the PTX asserts TX_DS when the
    ACK arrives; IRQ is low on both (§8.5)."""
    with new_radios(PTX, PRX) as (ptx, prx):
        link(ptx, prx, rate=rate, crc=crc, address=address, width=None if dpl else len(payload), dpl=dpl)
        status = transmit(ptx, payload)
        assert status & TX_DS and not status & MAX_RT, f"PTX STATUS {status:#04x}"
        assert ptx.fifo_status() & TX_EMPTY, "an ACKed payload leaves the TX FIFO"
        status = prx.status()
        assert status & RX_DR and rx_p_no(status) == 0, f"PRX STATUS {status:#04x}"
        assert ptx.irq() == 0 and prx.irq() == 0
        if dpl:
            assert prx.rx_width() == len(payload)
        assert prx.rx_payload(len(payload)).data == payload
        assert prx.fifo_status() & RX_EMPTY, "the payload leaves the RX FIFO when it has been read"
        assert_clean(ptx, prx)


@pytest.mark.parametrize("pipe", range(6))
def test_each_pipe_receives_on_its_own_address(pair, pipe):
    """§7.6 MultiCeiver, Figure 13: pipes 0 and 1 have 5-byte addresses, pipes 2-5 their own LSByte and
    pipe 1's upper bytes; RX_P_NO tells the pipe; the ACK goes to the pipe's address (§7.6)."""
    ptx, prx = pair
    address = pipe_address(pipe, RESET_P1, 0xC1 + pipe, RESET_P0)  # reset addresses: Table 28
    ptx.setup(address=address)
    prx.setup(prim_rx=True)
    prx.write(Reg.EN_RXADDR, 0x3F)
    prx.write(Reg.RX_PW_P0 + pipe, 3)
    ptx.bench.run_for(STARTUP_S)
    prx.ce(1)
    prx.bench.run_for(LISTEN_S)
    assert transmit(ptx, b"\x01\x02\x03") & TX_DS
    status = prx.status()
    assert status & RX_DR and rx_p_no(status) == pipe, f"PRX STATUS {status:#04x}"
    assert prx.rx_payload(3).data == b"\x01\x02\x03"
    assert_clean(ptx, prx)


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("ack", [b"\x42", b"ack payload", bytes(range(32))], ids=["1", "11", "32"])
def test_ack_payload_sets_tx_ds_and_rx_dr_together(pair, rate, ack):
    """§7.4.1 and §7.8.4 Figure 21: with EN_DPL|EN_ACK_PAY (and DPL_P0 on both, §7.3.4) the ACK carries the
    payload written with W_ACK_PAYLOAD; the PTX asserts TX_DS and RX_DR together and reads it on pipe 0.
    ARD is long enough for the ACK packet (§7.4.2, Table 18 at 250 kbps)."""
    ptx, prx = pair
    ard = 5 if rate == 250 else 1  # 1500 µs / 500 µs
    link(ptx, prx, rate=rate, dpl=True, ack_pay=True, retr=ard << 4 | 3)
    prx.ack_payload(0, ack)
    irq = ptx.bench.watch(ptx.pin("IRQ"))
    status = transmit(ptx, b"ping")
    assert status & TX_DS and status & RX_DR, f"PTX STATUS {status:#04x}: TX_DS and RX_DR together"
    assert len(falling_edges(ptx.bench.watch_trace(irq))) == 1, "one IRQ for both flags"
    assert rx_p_no(status) == 0
    assert ptx.rx_width() == len(ack)
    assert ptx.rx_payload(len(ack)).data == ack
    assert prx.status() & RX_DR
    assert prx.rx_width() == 4 and prx.rx_payload(4).data == b"ping"
    assert_clean(ptx, prx)


@settings(max_examples=EXAMPLES, deadline=None)
@given(lengths=st.lists(st.integers(1, 32), min_size=1, max_size=3), rate=st.sampled_from(RATES))
def test_dynamic_payload_width_is_the_sent_length(new_radios, lengths, rate):
    """§7.3.4 Dynamic Payload Length: R_RX_PL_WID gives the width of the payload on top of the RX FIFO."""
    with new_radios(PTX, PRX) as (ptx, prx):
        link(ptx, prx, rate=rate, dpl=True)
        payloads = [bytes((n + k) & 0xFF for k in range(n)) for n in lengths]
        for payload in payloads:
            assert transmit(ptx, payload) & TX_DS
            ptx.clear()
        for payload in payloads:
            assert prx.rx_width() == len(payload)
            assert prx.rx_payload(len(payload)).data == payload
        assert prx.fifo_status() & RX_EMPTY
        assert_clean(ptx, prx)


# -- auto retransmission and MAX_RT ------------------------------------------------------------------
RETRIES = [(0, 1), (0, 3), (1, 2), (3, 1), (15, 2), (2, 15)]  # (ARD, ARC)
retry_id = "ARD={}-ARC={}".format


def max_rt_bounds_ns(ard: int, arc: int, t_oa: float) -> tuple[float, float]:
    """MAX_RT comes after the first try and ARC retries, each at least ARD after the end of the one before
    (§7.4.2), and each try at most ARD + 2 Tstby2a + an ACK window (250 µs, 500 µs at 250 kbps: §7.4.2)
    long: a loose upper bound."""
    low = TSTBY2A_NS + (arc + 1) * t_oa + arc * ard_ns(ard)
    high = TSTBY2A_NS + (arc + 1) * (t_oa + ard_ns(ard) + 2 * TSTBY2A_NS + 500_000)
    return low, high


@pytest.mark.parametrize(("ard", "arc"), RETRIES, ids=[retry_id(*r) for r in RETRIES])
def test_no_receiver_ends_in_max_rt_after_arc_retransmits(radio, ard, arc):
    """§7.4.2 and §7.8.7: no ACK -> ARC retransmits, then MAX_RT; the payload stays in the TX FIFO;
    OBSERVE_TX ARC_CNT = ARC and PLOS_CNT counts the lost packet (Table 28). A new packet resets ARC_CNT."""
    payload = b"\x33" * 8
    radio.setup(rate_kbps=1000, retr=ard << 4 | arc, feature=EN_DYN_ACK)
    radio.bench.run_for(STARTUP_S)
    irq = radio.bench.watch(radio.pin("IRQ"))
    radio.tx_payload(payload)
    t_ce = radio.pulse_ce()
    low, high = max_rt_bounds_ns(ard, arc, on_air_ns(5, len(payload), 2, 1000))
    until_irq(radio, high / NS + 1e-3)
    status = radio.status()
    assert status & MAX_RT and not status & TX_DS, f"STATUS {status:#04x}"
    (t_max_rt,) = falling_edges(radio.bench.watch_trace(irq))
    assert low - TOL_NS <= t_max_rt - t_ce <= high, f"MAX_RT {(t_max_rt - t_ce) / 1e3:.1f} µs after CE"
    assert radio.observe_tx() == (1, arc), "OBSERVE_TX (PLOS_CNT, ARC_CNT)"
    assert not radio.fifo_status() & TX_EMPTY, "after MAX_RT the payload is NOT removed from the TX FIFO"
    radio.clear(MAX_RT)
    radio.flush_tx()
    assert transmit(radio, b"\x44", no_ack=True) & TX_DS
    assert radio.observe_tx() == (1, 0), "ARC_CNT is reset when a new packet starts; PLOS_CNT stays"
    assert_clean(radio)


def ptx_packets(bench: Bench, name: str, first: int = 0) -> list:
    return [r for r in bench.air.records(first) if r.sender == name]


@pytest.mark.parametrize(("ard", "arc"), RETRIES, ids=[retry_id(*r) for r in RETRIES])
def test_retransmits_go_on_air_at_ard_intervals_and_stop_at_max_rt(radio, ard, arc):
    """§7.4.2: a retransmit ARD after the end of the previous try (+ Tstby2a: see the module docstring),
    ARC of them, the same packet (PID unchanged, §7.3.3.2); then nothing is sent until MAX_RT is cleared
    (Table 28: "must be cleared to enable further communication"), and a CE toggle starts a new sequence
    of the same packet (§7.8.7)."""
    bench, payload, t_oa = radio.bench, b"\x5c" * 8, on_air_ns(5, 8, 2, 1000)
    radio.setup(rate_kbps=1000, retr=ard << 4 | arc)
    bench.run_for(STARTUP_S)
    radio.tx_payload(payload)
    t_ce = radio.pulse_ce()
    until_irq(radio, max_rt_bounds_ns(ard, arc, t_oa)[1] / NS + 1e-3)
    tries = ptx_packets(bench, radio.name)
    assert len(tries) == arc + 1, f"{len(tries)} packets on air, want 1 + ARC = {arc + 1}"
    assert {(r.packet.payload, r.packet.pid) for r in tries} == {(payload, tries[0].packet.pid)}
    assert abs(tries[0].start_ns - t_ce - TSTBY2A_NS) <= TOL_NS, "first try: Tstby2a after CE"
    for r in tries:
        assert abs(r.end_ns - r.start_ns - t_oa) <= TOL_NS, "time on air"
    gaps = [b.start_ns - a.end_ns for a, b in zip(tries, tries[1:], strict=False)]
    readings = [ard_ns(ard), ard_ns(ard) + TSTBY2A_NS]
    assert any(all(abs(g - want) <= TOL_NS for g in gaps) for want in readings), (
        f"gaps between tries {[g / 1e3 for g in gaps]} µs: want all ARD or all ARD + 130 µs")
    seen = len(bench.air.records())
    bench.run_for(10e-3)
    radio.pulse_ce()
    bench.run_for(10e-3)
    assert ptx_packets(bench, radio.name, seen) == [], "sent while MAX_RT was set"
    assert radio.status() & MAX_RT and radio.irq() == 0
    radio.clear(MAX_RT)
    bench.run_for(10e-3)
    assert ptx_packets(bench, radio.name, seen) == [], "sent after MAX_RT was cleared with CE low"
    radio.pulse_ce()
    until_irq(radio, max_rt_bounds_ns(ard, arc, t_oa)[1] / NS + 1e-3)
    again = ptx_packets(bench, radio.name, seen)
    assert len(again) == arc + 1 and {r.packet.payload for r in again} == {payload}
    assert radio.observe_tx() == (2, arc)
    assert_clean(radio)


def test_plos_cnt_counts_lost_packets_saturates_at_15_and_resets_on_rf_ch_write(radio):
    """Table 28 OBSERVE_TX PLOS_CNT: "Count lost packets. The counter is overflow protected to 15 ...
    reset by writing to RF_CH"."""
    radio.setup(rate_kbps=2000, retr=0x01)
    radio.bench.run_for(STARTUP_S)
    radio.tx_payload(b"\x77")
    for lost in range(1, 18):
        radio.pulse_ce()
        until_irq(radio)
        assert radio.clear(MAX_RT) & MAX_RT
        assert radio.observe_tx() == (min(lost, 15), 1), f"after {lost} lost packets"
    radio.write(Reg.RF_CH, 40)
    assert radio.observe_tx()[0] == 0
    assert_clean(radio)


# -- duplicates: PID and CRC equal -> discarded, still ACKed -------------------------------------------
def test_duplicate_after_a_lost_ack_is_acked_but_not_delivered_twice(pair):
    """§7.8.3 Figure 20 (lost ACK): the PTX retransmits the same packet, the PRX sees a copy of the
    previous one (same PID and CRC, §7.3.3.2), discards it and ACKs it; the PTX gets TX_DS."""
    ptx, prx = pair
    bench = ptx.bench
    link(ptx, prx, width=6, retr=1 << 4 | 3)
    bench.air.drop_packets([2])  # packet 1: the data, packet 2: its ACK
    ptx.tx_payload(b"unique")
    ptx.pulse_ce()
    until_irq(prx)
    assert prx.clear(RX_DR) & RX_DR
    assert prx.rx_payload(6).data == b"unique"
    until_irq(ptx)
    status = ptx.status()
    assert status & TX_DS and not status & MAX_RT, f"PTX STATUS {status:#04x}"
    assert ptx.observe_tx()[1] == 1, "one retransmission (ARC_CNT)"
    assert not prx.status() & RX_DR, "the copy must not assert RX_DR"
    assert prx.fifo_status() & RX_EMPTY, "the copy must not reach the RX FIFO"
    data = ptx_packets(bench, PTX)
    acks = ptx_packets(bench, PRX)
    assert len(data) == 2 and data[0].packet.pid == data[1].packet.pid
    assert len(acks) == 2 and acks[0].dropped and not acks[1].dropped, "the copy is ACKed"
    assert_clean(ptx, prx)


def test_reused_payload_is_acked_each_time_but_delivered_once(pair):
    """Table 20 REUSE_TX_PL "reuse last transmitted payload" and §7.4.2: after REUSE_TX_PL each CE pulse
    retransmits the last payload; it is not a new packet from the SPI, so its PID stays (§7.3.3.2) and
    the PRX discards the copies but ACKs them (TX_DS each time). TX_REUSE (FIFO_STATUS, Table 28) is set by
    REUSE_TX_PL and reset by FLUSH_TX."""
    ptx, prx = pair
    link(ptx, prx, width=5)
    assert transmit(ptx, b"again") & TX_DS
    ptx.clear()
    assert prx.clear(RX_DR) & RX_DR
    assert prx.rx_payload(5).data == b"again"
    ptx.reuse_tx()
    assert ptx.fifo_status() & TX_REUSE
    for attempt in range(1, 4):
        ptx.pulse_ce()
        until_irq(ptx)
        status = ptx.clear()
        assert status & TX_DS and not status & MAX_RT, f"reuse {attempt}: PTX STATUS {status:#04x}"
        assert not prx.status() & RX_DR and prx.fifo_status() & RX_EMPTY, f"copy {attempt} delivered"
    sent = ptx_packets(ptx.bench, PTX)
    assert len(sent) == 4, f"{len(sent)} data packets on air: the first and 3 reuses"
    assert {(r.packet.payload, r.packet.pid) for r in sent} == {(b"again", sent[0].packet.pid)}, "same PID"
    ptx.flush_tx()
    fifo = ptx.fifo_status()
    assert not fifo & TX_REUSE and fifo & TX_EMPTY, f"FIFO_STATUS {fifo:#04x} after FLUSH_TX"
    assert transmit(ptx, b"fresh") & TX_DS, "a new payload (new PID) is delivered"
    assert prx.rx_payload(5).data == b"fresh"
    assert_clean(ptx, prx)


# -- timing ------------------------------------------------------------------------------------------
TIMING = [(rate, aw, n, crc) for rate in RATES for aw, n, crc in [(5, 32, 2), (3, 1, 1), (4, 10, 2)]]
timing_id = "{}k-aw{}-{}B-crc{}".format


@pytest.mark.parametrize("mode", ["noack", "en_aa_off"])
@pytest.mark.parametrize(("rate", "aw", "n", "crc"), TIMING, ids=[timing_id(*c) for c in TIMING])
def test_tx_ds_comes_tx_settling_plus_time_on_air_after_ce(radio, rate, aw, n, crc, mode):
    """Table 16 Tstby2a = 130 µs, then the packet (§7.3: preamble, AW address bytes, 9-bit packet control
    field, payload, CRC) at the air data rate; with no ACK awaited, TX_DS is asserted when the packet has
    been sent (Table 28 TX_DS). EN_AA off with ARC != 0 keeps the Enhanced ShockBurst packet format (§7.9:
    ShockBurst needs EN_AA = 0x00 and ARC = 0)."""
    bench = radio.bench
    address = bytes([0xA5, 0x3C, 0x96, 0x0F, 0xE1][:aw])
    radio.setup(rate_kbps=rate, crc_bytes=crc, address=address, feature=EN_DYN_ACK,
                en_aa=0x00 if mode == "en_aa_off" else None)
    bench.run_for(STARTUP_S)
    radio.tx_payload(bytes(range(n)), no_ack=mode == "noack")
    irq = bench.watch(radio.pin("IRQ"))
    t_ce = radio.pulse_ce()
    until_irq(radio)
    (t_irq,) = falling_edges(bench.watch_trace(irq))
    want = TSTBY2A_NS + on_air_ns(aw, n, crc, rate)
    got = t_irq - t_ce
    assert abs(got - want) <= TOL_NS, f"IRQ {got / 1e3:.2f} µs after CE, want {want / 1e3:.2f}"
    assert radio.status() & TX_DS
    assert_clean(radio)


@pytest.mark.parametrize(("rate", "aw", "n", "crc"), TIMING, ids=[timing_id(*c) for c in TIMING])
def test_packet_is_on_air_tx_settling_after_ce_for_its_time_on_air(radio, rate, aw, n, crc):
    """The same rule seen on the air: the packet starts Tstby2a after CE rises and lasts its time on air."""
    bench = radio.bench
    radio.setup(rate_kbps=rate, crc_bytes=crc, address=bytes([0xC3, 0x5A, 0x69, 0x96, 0x3C][:aw]),
                feature=EN_DYN_ACK)
    bench.run_for(STARTUP_S)
    radio.tx_payload(bytes([0xAA] * n), no_ack=True)
    t_ce = radio.pulse_ce()
    until_irq(radio)
    (record,) = ptx_packets(bench, radio.name)
    assert abs(record.start_ns - t_ce - TSTBY2A_NS) <= TOL_NS
    assert abs(record.end_ns - record.start_ns - on_air_ns(aw, n, crc, rate)) <= TOL_NS
    assert record.packet.rate_kbps == rate and record.packet.payload == bytes([0xAA] * n)
    assert_clean(radio)


def power_up_and_pulse(radio: Radio, pulse_start_s: float) -> tuple[int, int]:
    """PWR_UP written at t0 (the command takes effect when CSN rises), a 10 µs CE pulse pulse_start_s
    later; returns (t0, CE rising edge) in ns."""
    bench = radio.bench
    radio.setup(pwr_up=False, feature=EN_DYN_ACK, rate_kbps=2000)
    radio.tx_payload(b"\x0f" * 4, no_ack=True)
    radio.write(Reg.CONFIG, EN_CRC | CRCO | PWR_UP)
    t0 = bench.now_ns
    bench.run_until_ns(t0 + to_ns(pulse_start_s))
    return t0, radio.pulse_ce()


@pytest.mark.parametrize("pulse_end_us", [500, 1498], ids=["0.5ms", "2us-early"])
def test_ce_pulse_before_the_crystal_has_started_does_not_transmit(radio, pulse_end_us):
    """Table 16 Tpd2stby = 1.5 ms: PWR_UP leads to standby-I only after the start-up (§6.1.7, Figure 4);
    a CE pulse that is over before then finds the chip not yet in standby, and CE is a level, so nothing
    is sent. Once in standby, a new pulse sends the payload (it was kept)."""
    bench = radio.bench
    power_up_and_pulse(radio, pulse_end_us * 1e-6 - 10e-6)
    bench.run_for(5e-3)
    assert radio.irq() == 1 and not radio.status() & TX_DS, "transmitted before the 1.5 ms start-up"
    assert not radio.fifo_status() & TX_EMPTY
    radio.pulse_ce()
    until_irq(radio)
    assert radio.status() & TX_DS
    assert_clean(radio)


def test_ce_pulse_just_after_the_start_up_transmits_on_time(radio):
    """Table 16 Tpd2stby = 1.5 ms then Tstby2a = 130 µs: a pulse 2 µs after the start-up has ended sends the
    packet, TX_DS at CE + 130 µs + time on air."""
    bench = radio.bench
    irq = bench.watch(radio.pin("IRQ"))
    _, t_ce = power_up_and_pulse(radio, TPD2STBY_S + 2e-6)
    until_irq(radio)
    (t_irq,) = falling_edges(bench.watch_trace(irq))
    want = TSTBY2A_NS + on_air_ns(5, 4, 2, 2000)
    assert abs(t_irq - t_ce - want) <= TOL_NS, f"IRQ {(t_irq - t_ce) / 1e3:.2f} µs after CE"
    assert_clean(radio)


def test_power_down_does_not_transmit(radio):
    """§6.1.2: in power down the radio is off (SPI and registers alive): CE does nothing."""
    radio.setup(pwr_up=False, feature=EN_DYN_ACK)
    radio.tx_payload(b"\x01", no_ack=True)
    radio.ce(1)
    radio.bench.run_for(5e-3)
    radio.ce(0)
    assert radio.irq() == 1 and not radio.status() & TX_DS
    assert not radio.fifo_status() & TX_EMPTY
    assert_clean(radio)


@pytest.mark.parametrize(("lead_us", "received"), [(20, True), (-20, False)], ids=["listening", "settling"])
def test_prx_listens_only_after_rx_settling(pair, lead_us, received):
    """Table 16 Tstby2a: the PRX is in RX mode 130 µs after CE rises (§6.1.4). A packet sent while it is
    still settling (here: over 20 µs before it listens) is not received; one that starts 20 µs after it
    listens is."""
    ptx, prx = pair
    bench = ptx.bench
    ptx.setup(feature=EN_DYN_ACK)
    prx.setup(prim_rx=True)
    prx.write(Reg.RX_PW_P0, 4)
    bench.run_for(STARTUP_S)
    t_oa = on_air_ns(5, 4, 2, 2000)
    ptx.tx_payload(b"\x12\x34\x56\x78", no_ack=True)
    if received:  # PRX CE 20 µs before the PTX's: it listens 20 µs before the packet starts
        prx.ce(1)
        bench.run_for(lead_us * 1e-6)
        ptx.pulse_ce()
    else:  # PRX CE t_oa + 20 µs after the PTX's: it listens 20 µs after the packet has ended
        ptx.ce(1)
        bench.run_for((t_oa + 20_000) / NS)
        prx.ce(1)
        ptx.ce(0)
    bench.run_for(2e-3)
    assert bool(prx.status() & RX_DR) == received
    assert bool(prx.fifo_status() & RX_EMPTY) != received
    assert_clean(ptx, prx)


# -- ACTIVATE and unmodelled features ----------------------------------------------------------------
def test_activate_is_accepted_as_a_no_op(radio):
    """ACTIVATE 0x50 0x73 is an nRF24L01 (non-plus) command; drivers send it to probe the chip
    (docs/parts.md): the nRF24L01+ model takes it as a no-op, logs nothing, and changes no register. A
    second ACTIVATE (on the non-plus chip it toggles the features) is a no-op as well."""
    for _ in range(2):
        radio.log_lines()
        reply = radio.activate()
        assert reply.status == 0x0E, "STATUS is shifted out during the command word (§8.3.1)"
        radio.bench.run_for(10e-6)
        assert radio.log_lines() == [] and radio.violations() == 0
        for reg, value in RESET:
            assert radio.read(reg, len(value)) == value, f"{Reg(reg).name} changed by ACTIVATE"
        assert radio.violations() == 0


def test_an_unmodelled_feature_is_logged_and_counted(lenient_radio):
    """RF_SETUP PLL_LOCK without CONT_WAVE (Table 28: forced PLL lock, a test signal) is not modelled: the
    model says so in the log under its name and counts it (DESIGN: "unmodelled features log loudly")."""
    radio = lenient_radio
    radio.log_lines()
    radio.write(Reg.RF_SETUP, RATE_BITS[2000] | RF_PWR_0DBM | PLL_LOCK)
    radio.bench.run_for(10e-6)
    assert radio.violations() >= 1
    assert radio.log_lines(), "the unmodelled feature must be logged under the radio's name"


def test_strict_mode_stops_the_bench_on_unmodelled_use(radio):
    """DESIGN: "a strict mode fails the test". On the default, strict bench the same unmodelled write
    ends the run with an error naming the radio, instead of carrying on with a wrong model."""
    radio.write(Reg.RF_SETUP, RATE_BITS[2000] | RF_PWR_0DBM | PLL_LOCK)
    with pytest.raises(StrictModeViolation, match="part 'radio0' was used in a way it does not model"):
        radio.bench.run_for(10e-6)


# -- received power detector (§6.4) and the constant carrier (Appendix C) ------------------------------
RPD_WINDOW_S = 40e-6  # Tdelay_AGC


def listen(radio: Radio, channel: int) -> None:
    """A PRX on `channel`, CE high, through Tstby2a."""
    radio.setup(prim_rx=True, channel=channel)
    radio.bench.run_for(STARTUP_S)
    radio.ce(1)
    radio.bench.run_for(LISTEN_S)


def carrier(radio: Radio, channel: int) -> None:
    """Appendix C: PWR_UP, PRIM_RX = 0, CONT_WAVE and PLL_LOCK, RF_CH, then CE high."""
    radio.setup(channel=channel)
    radio.write(Reg.RF_SETUP, RATE_BITS[2000] | RF_PWR_0DBM | CONT_WAVE | PLL_LOCK)
    radio.bench.run_for(STARTUP_S)
    radio.ce(1)


@pytest.mark.parametrize(("on", "listened", "rpd"), [(40, 40, 1), (40, 41, 0)], ids=["same-channel", "other"])
def test_rpd_sees_a_constant_carrier_on_its_channel_only(new_radios, on, listened, rpd):
    with new_radios("tx", "rx") as (tx, rx):
        carrier(tx, on)
        listen(rx, listened)
        assert rx.reg(Reg.RPD) == rpd
        assert_clean(tx, rx)


def test_rpd_is_latched_at_the_end_of_the_receive_period(new_radios):
    """CE low ends the receive period: RPD keeps what it was then (§6.4), the carrier may go."""
    with new_radios("tx", "rx") as (tx, rx):
        carrier(tx, 7)
        listen(rx, 7)
        rx.ce(0)
        tx.ce(0)
        rx.bench.run_for(LISTEN_S)
        assert rx.reg(Reg.RPD) == 1
        listen(rx, 7)  # a new receive period with no carrier: RPD follows the air again
        rx.bench.run_for(RPD_WINDOW_S)
        assert rx.reg(Reg.RPD) == 0


def test_rpd_sees_another_radios_packets_while_they_are_on_the_air(new_radios):
    """A PRX on another address still sees the power of a packet on its channel; after it (and
    Tdelay_AGC) RPD falls back to 0."""
    with new_radios(PTX, PRX) as (ptx, prx):
        link(ptx, prx)
        prx.write(Reg.RX_ADDR_P0, b"\x01\x02\x03\x04\x05")  # not for it: no valid packet to latch
        ptx.tx_payload(bytes(32))
        ptx.pulse_ce()
        seen = []
        run_until(ptx.bench, lambda: seen.append(prx.reg(Reg.RPD)) or ptx.irq() == 0, what="the PTX done")
        assert 1 in seen, "RPD never saw the packet"
        prx.bench.run_for(2 * RPD_WINDOW_S)
        assert prx.reg(Reg.RPD) == 0


def test_rpd_is_latched_by_a_valid_packet(pair):
    ptx, prx = pair
    link(ptx, prx, width=4)
    assert transmit(ptx, b"ping") & TX_DS
    prx.bench.run_for(LISTEN_S)
    assert prx.reg(Reg.RPD) == 1, "a valid packet latches RPD for the receive period"
    assert_clean(ptx, prx)


def test_setup_aw_00_gives_two_byte_addresses_as_real_chips(new_radios):
    """Table 28 calls SETUP_AW = 00 illegal; real chips use 2-byte addresses (the channel scanners and
    sniffers that rely on it): a 2-byte link delivers, said once in the log, no failure (strict bench)."""
    with new_radios(PTX, PRX) as (ptx, prx):
        link(ptx, prx, address=b"\xe7\xe7", width=2)
        assert transmit(ptx, b"hi") & TX_DS
        assert prx.rx_payload(2).data == b"hi"
        assert any("SETUP_AW = 00" in line for line in prx.log_lines())
        sent = ptx.bench.air.records()[0]
        assert sent.packet.address == b"\xe7\xe7"
        assert sent.end_ns - sent.start_ns == pytest.approx(on_air_ns(2, 2, 2, 2000), abs=1)


def test_a_short_payload_read_deletes_the_payload(pair):
    """Table 20: "Payload is deleted from FIFO after it is read", however much of it was clocked."""
    ptx, prx = pair
    link(ptx, prx, dpl=True)
    assert transmit(ptx, b"abcdef") & TX_DS
    assert prx.rx_payload(2).data == b"ab"
    assert prx.fifo_status() & RX_EMPTY
    assert any("read 2 of the 6-byte payload" in line for line in prx.log_lines())


def test_a_payload_read_past_its_length_reads_it_and_pads(pair):
    """RF24-style drivers read their buffer's size with DPL: the payload, then undefined bytes (0 here);
    the payload is gone, and the strict bench goes on."""
    ptx, prx = pair
    link(ptx, prx, dpl=True)
    assert transmit(ptx, b"abc") & TX_DS
    assert prx.rx_payload(8).data == b"abc" + bytes(5)
    prx.bench.run_for(POLL_S)
    assert prx.fifo_status() & RX_EMPTY


def test_payload_width_of_an_empty_fifo_is_reported(lenient_radio):
    """R_RX_PL_WID is defined for the payload on top of the RX FIFO only, like R_RX_PAYLOAD: on an empty
    FIFO both are reported (and read 0 / 0xFF)."""
    lenient_radio.write(Reg.FEATURE, EN_DPL)
    lenient_radio.log_lines()
    assert lenient_radio.rx_width() == 0
    assert any("R_RX_PL_WID with the RX FIFO empty" in line for line in lenient_radio.log_lines())
