"""The radio medium of the emulated bench, seen from Python: the fault plan, the packets that went
on the air, and injection of packets from outside (python-can's send: see ledloc.emu.canbus).
"""

from __future__ import annotations

import ctypes
import math
import threading
from collections.abc import Callable
from ctypes import c_char, c_char_p, c_double, c_int, c_size_t, c_uint8, c_uint16, c_uint64, c_void_p
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ledloc.board import firmware

from . import capi as emu

if TYPE_CHECKING:
    from ledloc.emu.bench import Bench

MAX_ADDRESS: int = firmware.facts()["air_max_address"]  # air_packet.h
MAX_PAYLOAD: int = firmware.facts()["air_max_payload"]
DROPPED, CORRUPTED, DELAYED, MUTED, BURST = 1, 2, 4, 8, 16  # enum lle_air_fate


class PacketStruct(ctypes.Structure):
    """lle_air_packet_t"""

    _fields_ = [("channel", c_uint8), ("rate_kbps", c_uint16), ("address_width", c_uint8),
                ("address", c_uint8 * MAX_ADDRESS), ("pid", c_uint8), ("no_ack", c_uint8),
                ("crc_bytes", c_uint8), ("crc_ok", c_uint8), ("ack", c_uint8), ("len", c_uint8),
                ("payload", c_uint8 * MAX_PAYLOAD)]


class RecordStruct(ctypes.Structure):
    """lle_air_record_t"""

    _fields_ = [("number", c_uint64), ("start_ns", c_uint64), ("end_ns", c_uint64), ("from_", c_char * 32),
                ("fate", c_uint8), ("packet", PacketStruct)]


emu.declare({
    "lle_air_set_faults": (c_int, [c_void_p, c_double, c_double, c_uint64]),
    "lle_air_drop_packets": (c_int, [c_void_p, emu.u64p, c_size_t]),
    "lle_air_set_bursts": (c_int, [c_void_p, c_double, c_double, c_double]),
    "lle_air_set_muted": (c_int, [c_void_p, c_char_p, c_int]),
    "lle_air_inject": (c_int, [c_void_p, ctypes.POINTER(PacketStruct)]),
    "lle_air_trace": (c_size_t, [c_void_p, ctypes.POINTER(RecordStruct), c_size_t, c_size_t]),
    "lle_air_record_size": (c_size_t, []),
    "lle_air_airtime_ns": (c_uint64, [ctypes.POINTER(PacketStruct)]),
})


@dataclass(frozen=True)
class Packet:
    """One Enhanced ShockBurst packet (address bytes LSByte first, as in TX_ADDR)."""

    channel: int
    rate_kbps: int
    address: bytes
    payload: bytes
    pid: int = 0
    no_ack: bool = False
    ack: bool = False
    crc_ok: bool = True
    crc_bytes: int = 2

    def to_struct(self) -> PacketStruct:
        if not 3 <= len(self.address) <= MAX_ADDRESS or len(self.payload) > MAX_PAYLOAD:
            raise ValueError("address must be 3..5 bytes and the payload at most 32")
        s = PacketStruct(channel=self.channel, rate_kbps=self.rate_kbps, address_width=len(self.address),
                         pid=self.pid & 3, no_ack=int(self.no_ack), crc_bytes=self.crc_bytes,
                         crc_ok=int(self.crc_ok), ack=int(self.ack), len=len(self.payload))
        s.address[: len(self.address)] = list(self.address)
        s.payload[: len(self.payload)] = list(self.payload)
        return s

    @classmethod
    def from_struct(cls, s: PacketStruct) -> Packet:
        return cls(channel=s.channel, rate_kbps=s.rate_kbps, address=bytes(s.address[: s.address_width]),
                   payload=bytes(s.payload[: s.len]), pid=s.pid, no_ack=bool(s.no_ack), ack=bool(s.ack),
                   crc_ok=bool(s.crc_ok), crc_bytes=s.crc_bytes)


@dataclass(frozen=True)
class AirRecord:
    number: int
    start_ns: int
    end_ns: int
    sender: str
    fate: int
    packet: Packet

    @property
    def dropped(self) -> bool:
        return bool(self.fate & DROPPED)


class Air:
    """bench.air: the fault plan, the trace, injection."""

    @classmethod
    def attach(cls, bench: Bench) -> Air:
        """The bench's air seen from Python, attached as bench.air (run around every run)."""
        air = cls(bench)
        bench.attach("air", air)
        return air

    def __init__(self, bench: Bench):
        self._bench = bench
        if bench._lib.lle_air_record_size() != ctypes.sizeof(RecordStruct):
            raise emu.EmulatorLibraryError("lle_air_record_t and ledloc.emu.air.RecordStruct differ: rebuild")
        self._read = 0
        self._published = 0
        self._subscribers: list[Callable[[AirRecord], None]] = []
        self._pending: list[Packet] = []
        self._lock = threading.Lock()

    # -- observers (python-can buses): called after each run with the packets it put on the air --
    def subscribe(self, callback: Callable[[AirRecord], None]) -> None:
        self._published = len(self.records()) if not self._subscribers else self._published
        self._subscribers.append(callback)

    def unsubscribe(self, callback: Callable[[AirRecord], None]) -> None:
        self._subscribers.remove(callback)

    def inject_later(self, packet: Packet) -> None:
        """Inject at the start of the bench's next run (for threads other than the one running it)."""
        with self._lock:
            self._pending.append(packet)

    def before_run(self) -> None:
        with self._lock:
            pending, self._pending = self._pending, []
        for packet in pending:
            self.inject(packet)

    def after_run(self) -> None:
        if not self._subscribers:
            return
        records = self.records(self._published)
        self._published += len(records)
        for record in records:
            for callback in self._subscribers:
                callback(record)

    def set_faults(self, drop: float = 0.0, corrupt: float = 0.0, delay_s: float = 0.0) -> None:
        """Each packet is dropped / corrupted with these probabilities (seeded by the bench seed)
        and delivered delay_s late."""
        b = self._bench
        b._check(b._lib.lle_air_set_faults(b._h, drop, corrupt, round(delay_s * 1e9)))

    def set_bursts(self, p_enter: float, p_leave: float, loss_in_burst: float) -> None:
        """Bursty loss (Gilbert-Elliott, seeded by the bench seed): per packet the channel goes
        good -> bad with p_enter and bad -> good with p_leave; in the bad state a packet is lost with
        loss_in_burst, on top of set_faults' drop. Lost in the long run: p_enter / (p_enter + p_leave)
        of the packets times loss_in_burst, in bad runs of 1 / p_leave packets on average. All
        zeros: off."""
        b = self._bench
        b._check(b._lib.lle_air_set_bursts(b._h, p_enter, p_leave, loss_in_burst))

    def mute(self, radio_part: str, muted: bool = True) -> None:
        """A muted radio (robot absent, out of range, powered off) is neither heard nor hears: its
        packets are traced DROPPED | MUTED and nothing is delivered to it. muted=False brings it back."""
        b = self._bench
        b._check(b._lib.lle_air_set_muted(b._h, radio_part.encode(), int(muted)))

    def drop_packets(self, numbers: list[int]) -> None:
        """Drop exactly these packets (numbered from 1 as they go on the air)."""
        b = self._bench
        arr = (c_uint64 * len(numbers))(*numbers)
        b._check(b._lib.lle_air_drop_packets(b._h, arr, len(numbers)))

    def inject(self, packet: Packet) -> None:
        """Put a packet on the air now, from no radio of the bench."""
        b = self._bench
        b._check(b._lib.lle_air_inject(b._h, ctypes.byref(packet.to_struct())))

    def records(self, first: int = 0) -> list[AirRecord]:
        """Every packet that went on the air, from record `first` on."""
        b = self._bench
        out: list[AirRecord] = []
        buf = (RecordStruct * 256)()
        while True:
            n = b._lib.lle_air_trace(b._h, buf, first + len(out), len(buf))
            out += [AirRecord(r.number, r.start_ns, r.end_ns, r.from_.decode(), r.fate,
                              Packet.from_struct(r.packet)) for r in buf[:n]]
            if n < len(buf):
                return out

    def new_records(self) -> list[AirRecord]:
        """Records not returned by an earlier call of new_records."""
        recs = self.records(self._read)
        self._read += len(recs)
        return recs

    @staticmethod
    def airtime_s(packet: Packet) -> float:
        return emu.library().lle_air_airtime_ns(ctypes.byref(packet.to_struct())) / 1e9


def expected_retransmissions(loss: float, auto_retransmit_count: int) -> float:
    """The retry model of one Enhanced ShockBurst request when the air drops each packet with
    probability ``loss``: a try succeeds when the packet and its ACK both get through, q = (1 - loss)^2;
    the chip tries at most 1 + ARC times (nRF24L01+ Product Specification §7.4.2), so a request that
    gets through took E[tries] = (1 - (1 - q)^n) / q tries on average, n = 1 + ARC, and E[tries] - 1
    of them were retransmissions. Requests re-sent by the scanner after a whole exchange failed come on
    top (they matter from ~50 % loss)."""
    q = (1.0 - loss) ** 2
    if q == 0.0:
        return math.inf
    tries = 1 + auto_retransmit_count
    return (1.0 - (1.0 - q) ** tries) / q - 1.0
